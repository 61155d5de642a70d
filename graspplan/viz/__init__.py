"""Browser replays of plans: meshcat scenes written as self-contained static HTML."""

from graspplan.viz.replay import (
    Camera,
    PoseTrack,
    ReplayBody,
    ReplayMarker,
    ReplayScene,
    ReplayVisual,
    contact_visuals,
    default_camera,
    frame_times,
    friction_cone_mesh,
    replay_html,
    write_replay_html,
)
from graspplan.viz.robot_replay import GraspReplay, frame_visuals, grasp_time, robot_pose_scene, robot_replay_scene

__all__ = [
    "Camera",
    "GraspReplay",
    "PoseTrack",
    "ReplayBody",
    "ReplayMarker",
    "ReplayScene",
    "ReplayVisual",
    "contact_visuals",
    "default_camera",
    "frame_times",
    "frame_visuals",
    "friction_cone_mesh",
    "grasp_time",
    "replay_html",
    "robot_pose_scene",
    "robot_replay_scene",
    "write_replay_html",
]
