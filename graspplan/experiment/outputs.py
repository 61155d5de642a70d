"""The files of a run: plan.json, trajectory.csv and replay.html, and reading plan.json back.

plan.json is the PlanResult's ``to_dict`` (so ``PlanResult.from_dict`` reads it directly) plus the
keys that say where it belongs: ``format``, ``scene`` (absolute path of the scene file), ``robot``
(the registered robot), ``config`` (the experiment config, or null) and ``physics`` (the
:class:`~graspplan.sim.PhysicsVerdict` when validated, else null). Every file is written under a
temporary name and renamed, so a failed run never leaves a file that looks complete.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from graspplan.atomic import write_text_atomic
from graspplan.errors import InputError
from graspplan.planning.result import PlanResult

PLAN_FORMAT = "graspplan-plan/1"
PLAN_FILE, TRAJECTORY_FILE, REPLAY_FILE = "plan.json", "trajectory.csv", "replay.html"
_EXTRA_KEYS = ("format", "scene", "robot", "config", "physics")


@dataclass(frozen=True, eq=False)
class PlanFile:
    """A plan.json read back.

    Attributes:
        result: the PlanResult (with its trajectory when solved).
        scene: the scene file.
        robot: the registered robot name it was planned for.
        config: the experiment config file, or None.
        physics: the physics verdict, or None when not validated.
        path: the plan.json file.
    """

    result: PlanResult
    scene: Path
    robot: str
    config: Path | None
    physics: Any
    path: Path | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": PLAN_FORMAT,
            "scene": str(self.scene),
            "robot": self.robot,
            "config": None if self.config is None else str(self.config),
            "physics": None if self.physics is None else self.physics.to_dict(),
            **self.result.to_dict(),
        }


def plan_json(plan: PlanFile) -> str:
    """The JSON text of a plan file (keys in a fixed order, floats exact)."""
    return json.dumps(plan.to_dict(), indent=1) + "\n"


def write_plan(plan: PlanFile, path: str | os.PathLike) -> Path:
    write_text_atomic(path, plan_json(plan))
    return Path(path)


def read_plan(path: str | os.PathLike) -> PlanFile:
    """Read a plan.json; InputError naming the file for a missing file or malformed content."""
    from graspplan.sim import PhysicsVerdict

    path = Path(path)
    if not path.is_file():
        raise InputError("file not found" if not path.exists() else "not a file", source=path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"invalid JSON: {exc}", source=path) from None
    if not isinstance(data, dict) or data.get("format") != PLAN_FORMAT:
        raise InputError(f"not a graspplan plan file (expected \"format\": \"{PLAN_FORMAT}\")", source=path)
    try:
        result = PlanResult.from_dict({k: v for k, v in data.items() if k not in _EXTRA_KEYS})
        physics = None if data["physics"] is None else PhysicsVerdict.from_dict(data["physics"], source=path)
        return PlanFile(result=result, scene=Path(data["scene"]), robot=str(data["robot"]),
                        config=None if data["config"] is None else Path(data["config"]), physics=physics, path=path)
    except InputError as exc:
        raise InputError(exc.message, source=path, field=exc.field) from None
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"malformed plan: {type(exc).__name__}: {exc}", source=path) from None


def remove_outputs(out_dir: str | os.PathLike) -> None:
    """Delete the run files of an earlier run in ``out_dir`` so none can be mistaken for this run's."""
    for name in (PLAN_FILE, TRAJECTORY_FILE, REPLAY_FILE):
        Path(out_dir, name).unlink(missing_ok=True)


def grasp_contacts(scene, result: PlanResult):
    """The hand's contacts (graspplan.robot.HandContact) closing at the plan's grasp, recomputed
    deterministically with the planner's own closing test."""
    from graspplan.planning.scene_problem import RobotPlanningModel

    model = RobotPlanningModel(scene.robot)
    x_grasp = model.x_of(result.grasp.q_grasp)
    closing = scene.hand.close_until_contact(model.palm_pose(x_grasp), x_grasp[model.n_arm:], scene.target.mesh,
                                             np.asarray(scene.target.T_world_obj, dtype=float))
    return closing.contacts


def write_replay(scene, result: PlanResult, path: str | os.PathLike, physics=None) -> Path:
    """replay.html of a solved plan: robot, objects, the object carried from the grasp on, contacts
    with friction cones (half-angle atan(mu)); with a physics verdict, its phases and the start of
    each hold test marked on the page's timeline (the tests follow the plan's end)."""
    from graspplan.viz import GraspReplay, ReplayMarker, grasp_time, robot_replay_scene, write_replay_html

    if result.trajectory is None:
        raise InputError(f"plan status {result.status.value}: there is no timed trajectory to replay",
                         field="trajectory")
    trajectory = result.trajectory
    grasp = None
    if result.grasp is not None:
        grasp = GraspReplay.from_hand_contacts(scene.target.name, grasp_time(trajectory),
                                               grasp_contacts(scene, result), scene.target.friction)
    markers = ()
    if physics is not None:
        outcome = {t.name: "held" if t.held else ("not run" if not t.ran else "failed") for t in physics.tests}
        markers = tuple(ReplayMarker(t, f"{name} ({outcome[name]})" if name in outcome else name)
                        for name, t in physics.plan_moments(trajectory))
    replay = robot_replay_scene(scene.robot, trajectory, (scene.target, *scene.obstacles), grasp, markers=markers)
    return write_replay_html(replay, path)


def validate_plan(scene, result: PlanResult, *, engine: str = "pybullet", trials: int = 1, timing=None,
                  source=None):
    """The physics verdict (graspplan.sim.PhysicsVerdict) of a solved plan's timed trajectory.

    Args:
        scene: the plan's scene.
        result: a solved plan.
        engine: "pybullet" or "mujoco".
        trials: runs, the nominal one and trials - 1 perturbed, drawn from the plan's seed.
        timing: the plan's :class:`~graspplan.experiment.config.TimingConfig`: the transport test
            moves at its velocity and acceleration scales (None: the robot's full limits).
        source: the plan's file, named by errors in the plan.
    """
    from graspplan.sim import ValidationParams, validate_grasp

    if result.trajectory is None:
        raise InputError(f"plan status {result.status.value}: there is no timed trajectory to validate",
                         field="trajectory")
    scales = {} if timing is None else {"velocity_scale": timing.velocity_scale,
                                        "acceleration_scale": timing.acceleration_scale}
    params = ValidationParams(engine=engine, **scales)
    return validate_grasp(scene, result.trajectory, params=params, trials=trials,
                          seed=0 if result.seed is None else result.seed, source=source)


def load_plan_scene(plan: PlanFile):
    """The scene a plan file was planned in (its scene file, its robot)."""
    from graspplan.scene import load_scene

    if not plan.scene.is_file():
        raise InputError(f"the plan's scene file {plan.scene} does not exist", source=plan.path, field="scene")
    scene = load_scene(plan.scene, robot=plan.robot)
    if tuple(scene.robot.joint_names) != plan.result.joint_names:
        raise InputError(f"the plan's joints do not match robot '{plan.robot}'", source=plan.path,
                         field="joint_names")
    return scene
