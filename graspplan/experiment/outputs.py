"""The files of a run: plan.json, trajectory.csv and replay.html, and reading plan.json back.

plan.json is the PlanResult's ``to_dict`` (so ``PlanResult.from_dict`` reads it directly) plus the
keys that say where it belongs: ``format``, ``scene`` (absolute path of the scene file), ``robot``
(the registered robot), ``config`` (the experiment config, or null), ``scene_sha256`` and
``robot_sha256`` (content hashes of the scene and the robot it was planned with, see
:mod:`graspplan.scene.digest`) and ``physics`` (the :class:`~graspplan.sim.PhysicsVerdict` when
validated, else null). The files are written by ``graspplan run`` into one output directory
(:func:`graspplan.atomic.output_dir`), so they land together or not at all.

A plan file is checked in full when it is read, before anything is done with it: its structure
and types against :class:`PlanSchema` (every number finite and in range, a string is never a
number), by :func:`read_plan`; then against the scene and robot it names, by
:func:`load_plan_scene`: both content hashes must match (a plan of another or a changed scene or
robot is refused), the joints must be the robot's and every joint value within its limits.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, create_model

from graspplan.atomic import write_text_atomic
from graspplan.errors import InputError
from graspplan.planning.result import SEGMENT_NAMES, PlanResult, PlanStats, PlanStatus
from graspplan.robot.spec import MAX_JOINT
from graspplan.schema import StrictModel, check_input_file, describe_os_error, key_path, parse_model
from graspplan.timing.sampling import MAX_SAMPLES

PLAN_FORMAT = "graspplan-plan/2"
PLAN_FILE, TRAJECTORY_FILE, REPLAY_FILE = "plan.json", "trajectory.csv", "replay.html"
RUN_OUTPUTS = (PLAN_FILE, TRAJECTORY_FILE, REPLAY_FILE)
_EXTRA_KEYS = ("format", "scene", "robot", "config", "scene_sha256", "robot_sha256", "physics")
# Joint values may leave their limits by rounding only.
JOINT_LIMIT_TOL = 1e-6


@dataclass(frozen=True, eq=False)
class PlanFile:
    """A plan.json read back (or about to be written).

    Attributes:
        result: the PlanResult (with its trajectory when solved).
        scene: the scene file.
        robot: the registered robot name it was planned for.
        config: the experiment config file, or None.
        scene_sha256, robot_sha256: content hashes of the scene and robot it was planned with.
        physics: the physics verdict, or None when not validated.
        path: the plan.json file.
    """

    result: PlanResult
    scene: Path
    robot: str
    config: Path | None
    scene_sha256: str
    robot_sha256: str
    physics: Any
    path: Path | None = None

    @classmethod
    def of(cls, result: PlanResult, scene, config: str | os.PathLike | None = None, physics=None) -> PlanFile:
        """The plan file of ``result``, planned in loaded ``scene`` (its file, robot and hashes)."""
        from graspplan.scene.digest import robot_digest, scene_digest

        return cls(result, Path(scene.path).resolve(), scene.robot.name,
                   None if config is None else Path(config).resolve(), scene_digest(scene),
                   robot_digest(scene.robot), physics)

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": PLAN_FORMAT,
            "scene": str(self.scene),
            "robot": self.robot,
            "config": None if self.config is None else str(self.config),
            "scene_sha256": self.scene_sha256,
            "robot_sha256": self.robot_sha256,
            "physics": None if self.physics is None else self.physics.to_dict(),
            **self.result.to_dict(),
        }


def plan_json(plan: PlanFile) -> str:
    """The JSON text of a plan file (keys in a fixed order, floats exact)."""
    return json.dumps(plan.to_dict(), indent=1) + "\n"


def write_plan(plan: PlanFile, path: str | os.PathLike) -> Path:
    write_text_atomic(path, plan_json(plan))
    return Path(path)


# -- the plan file's schema -------------------------------------------------------------------------

# Bounds of a plan's numbers: joint values within MAX_JOINT (the robot's limits are checked later),
# velocities and accelerations within the largest limits a config may set, times within a day.
# Sizes: a plan never has more than 64 joints, and a trajectory no more than graspplan.timing's
# MAX_SAMPLES samples per segment.
MAX_JOINTS = 64
MAX_ROWS = len(SEGMENT_NAMES) * MAX_SAMPLES
JointRow = Annotated[list[Annotated[float, Field(ge=-MAX_JOINT, le=MAX_JOINT)]], Field(min_length=1,
                                                                                       max_length=MAX_JOINTS)]
Rows = Annotated[list[JointRow], Field(min_length=1, max_length=MAX_ROWS)]
Digest = Annotated[str, Field(pattern=r"^[0-9a-f]{64}$")]


def _bounded_rows(limit: float) -> Any:
    row = Annotated[list[Annotated[float, Field(ge=-limit, le=limit)]], Field(min_length=1, max_length=MAX_JOINTS)]
    return Annotated[list[row], Field(min_length=1, max_length=MAX_ROWS)]


def _vectors(limit: float) -> Any:
    """(k, 3) rows of numbers in [-limit, limit]."""
    row = Annotated[list[Annotated[float, Field(ge=-limit, le=limit)]], Field(min_length=3, max_length=3)]
    return Annotated[list[row], Field(max_length=1000)]


class _Segment(StrictModel):
    name: Literal[SEGMENT_NAMES]  # type: ignore[valid-type]
    waypoints: Rows
    attached: bool


class _Grasp(StrictModel):
    q_grasp: JointRow
    q_closed: JointRow
    T_world_tcp: Annotated[list[Annotated[list[Annotated[float, Field(ge=-1e3, le=1e3)]],
                                          Field(min_length=4, max_length=4)]], Field(min_length=4, max_length=4)]
    n_contacts: Annotated[int, Field(ge=0, le=1000)]
    force_closure: bool
    epsilon: Annotated[float, Field(ge=0.0, le=1e3)]
    score: Annotated[float, Field(ge=-1e6, le=1e6)]
    scores: dict[str, Annotated[float, Field(ge=-1e6, le=1e6)]]
    # the planned contacts and the forces the fingers apply (GraspChoice's force fields; absent in
    # older plans): points [m], unit normals, forces [N], joint torques and actuator efforts [N m or N]
    contact_points: _vectors(1e3) | None = None
    contact_normals: _vectors(1.0 + 1e-6) | None = None
    contact_forces: _vectors(1e6) | None = None
    joint_torques: Annotated[list[Annotated[float, Field(ge=-1e6, le=1e6)]], Field(max_length=MAX_JOINTS)] | None = None
    actuator_efforts: Annotated[list[Annotated[float, Field(ge=0.0, le=1e6)]], Field(max_length=MAX_JOINTS)] | None = None


# PlanStats: its fields, each a count or a time >= 0, of the type its default has.
_Stats = create_model("_Stats", __base__=StrictModel, **{
    f.name: (Annotated[type(f.default), Field(ge=0)], ...) for f in fields(PlanStats)})


class _TimedSegment(StrictModel):
    label: str
    start: Annotated[int, Field(ge=0)]
    end: Annotated[int, Field(ge=0)]


class _Trajectory(StrictModel):
    t: Annotated[list[Annotated[float, Field(ge=0.0, le=86_400.0)]], Field(min_length=1, max_length=MAX_ROWS)]
    q: Rows
    qd: _bounded_rows(100.0)
    qdd: _bounded_rows(1e4)
    segments: Annotated[list[_TimedSegment], Field(min_length=1, max_length=16)]
    max_deviation: Annotated[float, Field(ge=0.0, le=10.0)]


class PlanSchema(StrictModel):
    """The structure of plan.json (PlanFile.to_dict), every number finite and in a range."""

    format: Literal[PLAN_FORMAT]  # type: ignore[valid-type]
    scene: str = Field(min_length=1)
    robot: str = Field(min_length=1)
    config: str | None
    scene_sha256: Digest
    robot_sha256: Digest
    physics: dict[str, Any] | None
    status: Literal[tuple(s.value for s in PlanStatus)]  # type: ignore[valid-type]
    planner: str
    joint_names: Annotated[list[str], Field(min_length=1, max_length=MAX_JOINTS)]
    segments: Annotated[list[_Segment], Field(max_length=len(SEGMENT_NAMES))]
    grasp: _Grasp | None
    stats: _Stats  # type: ignore[valid-type]
    seed: Annotated[int, Field(ge=0)] | None
    message: str
    trajectory: _Trajectory | None


def _non_finite(value: Any, path: tuple = ()) -> tuple | None:
    """The key path of the first non-finite number in JSON data, or None."""
    if isinstance(value, float) and not np.isfinite(value):
        return path
    items = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
    for key, item in items:
        found = _non_finite(item, (*path, key))
        if found is not None:
            return found
    return None


def read_plan(path: str | os.PathLike) -> PlanFile:
    """Read a plan.json and check its structure, types and numbers (not yet against its scene:
    :func:`load_plan_scene`); InputError naming the file and the key otherwise."""
    from graspplan.sim import PhysicsVerdict

    path = check_input_file(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"invalid JSON: {exc}", source=path) from None
    except OSError as exc:
        raise InputError(f"cannot read the file: {describe_os_error(exc)}", source=path) from None
    if not isinstance(data, dict) or not str(data.get("format", "")).startswith("graspplan-plan/"):
        raise InputError(f"not a graspplan plan file (expected \"format\": \"{PLAN_FORMAT}\")", source=path)
    if data["format"] != PLAN_FORMAT:
        raise InputError(f"plan format {data['format']!r} is not {PLAN_FORMAT!r}: written by another version of "
                         "graspplan; plan again", source=path, field="format")
    schema = parse_model(PlanSchema, data, source=path)
    if schema.physics is not None and (bad := _non_finite(schema.physics, ("physics",))) is not None:
        raise InputError("Input should be a finite number", source=path, field=key_path(bad))
    try:
        result = PlanResult.from_dict({k: v for k, v in data.items() if k not in _EXTRA_KEYS})
        physics = None if schema.physics is None else PhysicsVerdict.from_dict(schema.physics, source=path)
    except InputError as exc:
        raise InputError(exc.message, source=path, field=exc.field) from None
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"malformed plan: {exc}", source=path) from None
    return PlanFile(result=result, scene=Path(schema.scene), robot=schema.robot,
                    config=None if schema.config is None else Path(schema.config), scene_sha256=schema.scene_sha256,
                    robot_sha256=schema.robot_sha256, physics=physics, path=path)


def _joint_values(result: PlanResult) -> list[tuple[str, np.ndarray]]:
    """(key path, joint rows (m, n)) of the joint vectors a plan holds besides its trajectory (whose
    limits :func:`graspplan.sim.validate.check_plan` checks with its coupling and start)."""
    rows = [(f"segments[{i}].waypoints", s.waypoints) for i, s in enumerate(result.segments)]
    if result.grasp is not None:
        rows += [("grasp.q_grasp", result.grasp.q_grasp[None, :]), ("grasp.q_closed", result.grasp.q_closed[None, :])]
    return rows


def _check_joint_limits(plan: PlanFile, robot) -> None:
    lower, upper = np.asarray(robot.lower, dtype=float), np.asarray(robot.upper, dtype=float)
    for where, values in _joint_values(plan.result):
        outside = (values < lower - JOINT_LIMIT_TOL) | (values > upper + JOINT_LIMIT_TOL)
        if outside.any():
            row, column = (int(i) for i in np.argwhere(outside)[0])
            index = f"[{row}][{column}]" if values.shape[0] > 1 or not where.startswith("grasp") else f"[{column}]"
            value, low, high = float(values[row, column]), lower[column], upper[column]
            raise InputError(f"{value!r} is outside the limits [{low:.6g}, {high:.6g}] of joint "
                             f"{robot.joint_names[column]}", source=plan.path, field=where + index)


def load_plan_scene(plan: PlanFile):
    """The scene a plan file was planned in (its scene file, its robot), after checking that the
    plan belongs to it: the robot's joints, the trajectory starting at the scene's start and keeping
    the hand's coupling, every joint value within its limits, the same content hashes. InputError
    naming the plan file and the key otherwise."""
    from graspplan.errors import GraspPlanError
    from graspplan.scene import load_scene
    from graspplan.scene.digest import robot_digest, scene_digest
    from graspplan.sim.validate import check_plan

    try:
        check_input_file(plan.scene, what="scene file")
    except InputError as exc:
        raise InputError(f"the plan's scene file {plan.scene}: {exc.message}", source=plan.path,
                         field="scene") from None
    try:
        scene = load_scene(plan.scene, robot=plan.robot)
    except GraspPlanError as exc:
        raise InputError(f"the plan's scene cannot be loaded: {exc}", source=plan.path, field="scene") from None
    if tuple(scene.robot.joint_names) != plan.result.joint_names:
        raise InputError(f"the plan's joints do not match robot '{plan.robot}'", source=plan.path,
                         field="joint_names")
    if plan.result.trajectory is not None:  # the trajectory's joints, limits, coupling and start (rule 1)
        check_plan(scene, plan.result.trajectory, source=plan.path)
    _check_joint_limits(plan, scene.robot)  # the other joint vectors
    if robot_digest(scene.robot) != plan.robot_sha256:
        raise InputError(f"robot '{plan.robot}' is not the one this plan was made with (its spec or URDF changed, "
                         "or the plan was edited); plan again", source=plan.path, field="robot_sha256")
    if scene_digest(scene) != plan.scene_sha256:
        raise InputError(f"the scene in {plan.scene} is not the one this plan was made in (the file changed, or "
                         "the plan was edited); plan again", source=plan.path, field="scene_sha256")
    return scene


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
    with friction cones (half-angle atan(mu)) and the contact forces as arrows (when the plan has
    them; plans without them get their contacts recomputed); with a physics verdict, its phases and
    the start of each hold test marked on the page's timeline (the tests follow the plan's end)."""
    from graspplan.viz import GraspReplay, ReplayMarker, grasp_time, robot_replay_scene, write_replay_html

    if result.trajectory is None:
        raise InputError(f"plan status {result.status.value}: there is no timed trajectory to replay",
                         field="trajectory")
    trajectory = result.trajectory
    grasp, choice = None, result.grasp
    if choice is not None and choice.contact_points is not None:  # the plan's own contacts and forces
        grasp = GraspReplay(scene.target.name, grasp_time(trajectory), choice.contact_points, choice.contact_normals,
                            scene.target.friction, f_world=choice.contact_forces)
    elif choice is not None:
        grasp = GraspReplay.from_hand_contacts(scene.target.name, grasp_time(trajectory),
                                               grasp_contacts(scene, result), scene.target.friction)
    markers = ()
    if physics is not None:
        outcome = {t.name: "held" if t.held else ("not run" if not t.ran else "failed") for t in physics.tests}
        markers = tuple(ReplayMarker(t, f"{name} ({outcome[name]})" if name in outcome else name)
                        for name, t in physics.plan_moments(trajectory))
    replay = robot_replay_scene(scene.robot, trajectory, (scene.target, *scene.obstacles), grasp, markers=markers)
    return write_replay_html(replay, path)


SQUEEZE_MODES = ("plan", "limits")
"""How the simulated hand squeezes: "plan", with the efforts of the plan's finger forces
(``GraspChoice.actuator_efforts`` through :func:`graspplan.grasps.finger_forces.squeeze_effort`;
the actuators' limits for a plan without them); "limits", with the actuators' effort limits."""


def validate_plan(scene, result: PlanResult, *, engine: str = "pybullet", trials: int = 1, timing=None,
                  squeeze: str = "plan", source=None):
    """The physics verdict (graspplan.sim.PhysicsVerdict) of a solved plan's timed trajectory.

    Args:
        scene: the plan's scene.
        result: a solved plan.
        engine: "pybullet" or "mujoco".
        trials: runs, the nominal one and trials - 1 perturbed, drawn from the plan's seed.
        timing: the plan's :class:`~graspplan.experiment.config.TimingConfig`: the transport test
            moves at its velocity and acceleration scales (None: the robot's full limits).
        squeeze: one of :data:`SQUEEZE_MODES`.
        source: the plan's file, named by errors in the plan.
    """
    from graspplan.grasps.finger_forces import squeeze_effort
    from graspplan.sim import ValidationParams, actuator_effort_limits, validate_grasp

    if result.trajectory is None:
        raise InputError(f"plan status {result.status.value}: there is no timed trajectory to validate",
                         field="trajectory")
    scales = {} if timing is None else {"velocity_scale": timing.velocity_scale,
                                        "acceleration_scale": timing.acceleration_scale}
    if squeeze not in SQUEEZE_MODES:
        raise InputError(f"expected one of {', '.join(SQUEEZE_MODES)}, got {squeeze!r}", field="squeeze")
    efforts = None if result.grasp is None else result.grasp.actuator_efforts
    effort = None
    if squeeze == "plan" and efforts is not None:
        effort = squeeze_effort(efforts, actuator_effort_limits(scene.robot))
    params = ValidationParams(engine=engine, **scales)
    return validate_grasp(scene, result.trajectory, params=params, squeeze_effort=effort, trials=trials,
                          seed=0 if result.seed is None else result.seed, source=source)

