"""Browser replays of plans: meshcat scenes written as self-contained static HTML."""

from graspplan.viz.replay import (
    Camera,
    PoseTrack,
    ReplayBody,
    ReplayScene,
    ReplayVisual,
    contact_visuals,
    default_camera,
    friction_cone_mesh,
    replay_html,
    write_replay_html,
)

__all__ = [
    "Camera",
    "PoseTrack",
    "ReplayBody",
    "ReplayScene",
    "ReplayVisual",
    "contact_visuals",
    "default_camera",
    "friction_cone_mesh",
    "replay_html",
    "write_replay_html",
]
