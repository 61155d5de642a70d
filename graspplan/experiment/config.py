"""Experiment configs: one YAML file names the scene, robot, planner, ranking, timing and outputs.

A config may start from others with ``extends: base.yaml`` (or a list of files, later ones winning):
each named file is read first (relative to the file naming it, recursively, cycles refused), and
the mappings are deep-merged, the extending file's values overriding (lists and scalars are
replaced, mappings merged key by key). Scene paths (``scene``, ``bench.scenes[i].scene``) are
resolved relative to the file that names them; a bare name such as ``tabletop_clutter`` is a
shipped scene in ``envs/scenes/``. Any error names the file that set the offending key, the key
path and what was expected.

Planner parameter sections mirror the planners' own frozen parameter dataclasses
(:class:`~graspplan.planning.grasp_rrt.GraspRRTParams`,
:class:`~graspplan.planning.baseline.BaselineParams`): their fields, types and defaults are read
from the dataclass, so the schema cannot drift from the planner; the dataclass's own checks run at
load time.
"""

from __future__ import annotations

import dataclasses
import functools
import os
import typing
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, PrivateAttr, ValidationError, create_model, model_validator

from graspplan.errors import ConfigError
from graspplan.grasps.params import RankingParams, SynthesisParams
from graspplan.planning.baseline import BaselineParams
from graspplan.planning.cartesian import StepLimits
from graspplan.planning.grasp_rrt import GraspRRTParams
from graspplan.ranges import field_range
from graspplan.scene.generate import FAMILIES
from graspplan.scene.pools import SPLITS
from graspplan.schema import (StrictModel, check_input_file, check_named_file, first_error_location, read_yaml,
                              validation_error)
from graspplan.sim.engines import DEFAULT_ENGINE, ENGINES

SCENES_DIR = Path(__file__).resolve().parents[2] / "envs" / "scenes"
PLANNERS = ("grasp_rrt", "ranked_rrtconnect")
PlannerName = Literal["grasp_rrt", "ranked_rrtconnect"]
EngineName = Literal[tuple(ENGINES)]
# Set from the config's top level (lift_height) or fixed (lift straight up), not per planner.
_PLANNER_OWNED = ("lift_height", "lift_direction")


# -- planner sections generated from the planners' parameter dataclasses ---------------------------

def _yaml_type(annotation: Any) -> Any:
    """The YAML-side type of a dataclass field: tuples come from YAML as lists."""
    if typing.get_origin(annotation) is tuple:
        args = typing.get_args(annotation)
        return typing.Annotated[list[args[0]], Field(min_length=len(args), max_length=len(args))]
    if dataclasses.is_dataclass(annotation):
        return section_model(annotation)
    return annotation


def _to_params(cls: type, values: dict[str, Any]) -> Any:
    """Build dataclass ``cls`` from a section's values (nested sections and lists converted)."""
    hints = typing.get_type_hints(cls)
    kwargs = {}
    for name, value in values.items():
        if dataclasses.is_dataclass(hints[name]):
            value = _to_params(hints[name], dict(value))
        elif typing.get_origin(hints[name]) is tuple:
            value = tuple(value)
        kwargs[name] = value
    return cls(**kwargs)


@functools.cache
def section_model(cls: type, exclude: tuple[str, ...] = (), name: str | None = None) -> type[StrictModel]:
    """A strict pydantic model with the fields, types, defaults and ranges (:mod:`graspplan.ranges`)
    of frozen dataclass ``cls`` (minus ``exclude``); validating it also runs ``cls``'s own checks
    (``__post_init__``).

    ``name`` (default ``<cls>Section``) must be the name the model is bound to in this module, so
    that configs pickle (bench workers receive theirs that way)."""
    hints = typing.get_type_hints(cls)
    fields: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if f.name in exclude:
            continue
        default = f.default
        if default is dataclasses.MISSING and f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        if default is dataclasses.MISSING:
            raise TypeError(f"{cls.__name__}.{f.name} has no default; every planner parameter needs one")
        if dataclasses.is_dataclass(default):
            default = section_model(type(default))(**dataclasses.asdict(default))
        elif isinstance(default, tuple):
            default = list(default)
        kind = _yaml_type(hints[f.name])
        bounds = field_range(f)
        if bounds is not None:
            kind = typing.Annotated[kind, Field(**bounds.field_kwargs())]
        fields[f.name] = (kind, default)

    def _check(self):
        _to_params(cls, dict(self))  # raises ValueError with the dataclass's message
        return self

    return create_model(name or f"{cls.__name__}Section", __base__=StrictModel, __module__=__name__,
                        __validators__={"_check": model_validator(mode="after")(_check)}, **fields)


def params_from_section(cls: type, section: StrictModel, **fixed: Any) -> Any:
    """The dataclass ``cls`` for a validated section, plus the ``fixed`` fields."""
    return _to_params(cls, {**dict(section), **fixed})


GraspRRTSection = section_model(GraspRRTParams, _PLANNER_OWNED, "GraspRRTSection")
BaselineSection = section_model(BaselineParams, _PLANNER_OWNED, "BaselineSection")
StepLimitsSection = section_model(StepLimits)


# -- the schema ---------------------------------------------------------------------------------

class PlannerConfig(StrictModel):
    """Which planner runs, with what parameters.

    Attributes:
        name: "grasp_rrt" or "ranked_rrtconnect".
        preshape: the hand pre-shape the arm moves with (a name of ``hand.preshapes``); None keeps
            the hand as in the scene's start configuration.
        grasp_rrt: Grasp-RRT parameters (fields of GraspRRTParams but the lift).
        ranked_rrtconnect: baseline parameters (fields of BaselineParams but the lift).
    """

    name: PlannerName = "grasp_rrt"
    preshape: str | None = None
    grasp_rrt: GraspRRTSection = Field(default_factory=GraspRRTSection)  # type: ignore[valid-type]
    ranked_rrtconnect: BaselineSection = Field(default_factory=BaselineSection)  # type: ignore[valid-type]


# Timed trajectories are sampled at control_rate_hz over their whole duration (samples = duration x
# rate, and plan.json holds them all); these bounds keep a trajectory of a few seconds within what a
# robot controller uses, and graspplan.timing refuses a trajectory of more than MAX_SAMPLES anyway.
ControlRate = Annotated[float, Field(ge=10.0, le=10_000.0)]
VelocityLimit = Annotated[float, Field(ge=1e-3, le=100.0)]       # rad/s (m/s)
AccelerationLimit = Annotated[float, Field(ge=1e-3, le=1e4)]     # rad/s^2
JerkLimit = Annotated[float, Field(ge=1e-2, le=1e6)]             # rad/s^3
Scale = Annotated[float, Field(ge=0.01, le=1.0)]


class TimingConfig(StrictModel):
    """Time parameterisation limits.

    The robot's joint velocity and acceleration limits (URDF and robot spec) are scaled by the
    ``*_scale`` factors; jerk limits are ``jerk_per_acceleration`` [1/s] times the acceleration
    limits. The ``*_limits`` mappings (joint name -> value, SI units) replace single joints' values.

    Attributes:
        control_rate_hz: sampling rate of the timed trajectory [Hz], in [10, 10000]: below 10 Hz
            the samples are too far apart for the collision re-check of the timed motion, above
            10 kHz a trajectory of seconds holds more samples than any controller needs.
        velocity_scale, acceleration_scale: fractions of the robot's limits, in [0.01, 1] (a
            smaller one stretches a motion of a second into minutes of samples).
        jerk_per_acceleration: jerk limit over acceleration limit [1/s], in [0.1, 1000].
        velocity_limits, acceleration_limits, jerk_limits: per-joint values [rad/s^k or m/s^k]:
            velocities in [1e-3, 100], accelerations in [1e-3, 1e4], jerks in [1e-2, 1e6].
        max_deviation: how far toppra's rounded transit corners may leave the planned path
            (joint-space distance, rad), in [1e-6, 1]; the timed samples are re-checked for
            collisions anyway.
    """

    control_rate_hz: ControlRate = 100.0
    velocity_scale: Scale = 1.0
    acceleration_scale: Scale = 1.0
    jerk_per_acceleration: Annotated[float, Field(ge=0.1, le=1000.0)] = 10.0
    velocity_limits: dict[str, VelocityLimit] = Field(default_factory=dict)
    acceleration_limits: dict[str, AccelerationLimit] = Field(default_factory=dict)
    jerk_limits: dict[str, JerkLimit] = Field(default_factory=dict)
    max_deviation: Annotated[float, Field(ge=1e-6, le=1.0)] = 0.01


class OutputsConfig(StrictModel):
    """What ``graspplan run`` writes besides plan.json and trajectory.csv.

    Attributes:
        replay: write replay.html (meshcat, self-contained).
        validate: replay the plan in pybullet physics and store the verdict in plan.json.
    """

    replay: bool = True
    validate_physics: bool = Field(default=False, alias="validate")


# Each trial is a simulation of the whole plan and its hold tests (seconds each); a bench multiplies
# them by its runs. 1,000 trials put a robust rate within about 3% already.
MAX_TRIALS = 1000


class PhysicsConfig(StrictModel):
    """The physics verdict of ``graspplan run`` and ``graspplan bench`` (:mod:`graspplan.sim.validate`).

    Attributes:
        engine: the engine that judges: "pybullet" or "mujoco".
        compare_engine: a second engine that judges every plan of a bench too (its nominal
            verdict); the summary reports how often the two nominal verdicts agree. None: no
            second judge.
        trials: runs per plan: the nominal one and trials - 1 with the object perturbed (the
            robust hold rate), in [1, MAX_TRIALS].
        squeeze: how the simulated hand squeezes: "plan", with the efforts its finger forces take
            (the plan's ``grasp.actuator_efforts``), or "limits", with the actuators' effort limits.
    """

    engine: EngineName = DEFAULT_ENGINE  # type: ignore[valid-type]
    compare_engine: EngineName | None = None  # type: ignore[valid-type]
    trials: int = Field(default=1, ge=1, le=MAX_TRIALS)
    squeeze: Literal["plan", "limits"] = "plan"

    @model_validator(mode="after")
    def _two_engines(self):
        if self.compare_engine == self.engine:
            raise ValueError(f"compare_engine must differ from engine ({self.engine!r}) to be a second judge")
        return self


class BenchScene(StrictModel):
    """One entry of a sweep: a scene file (or shipped scene name), or generated scenes, with a
    robot overriding the scene's and a hand pre-shape overriding ``planner.preshape`` (hands differ
    in their pre-shapes).

    Generated scenes (``generate: FAMILY``): ``count`` scenes of the family for the robot, drawn
    from the ``split`` of the object pools (required: the splits are never mixed), that the
    feasibility oracle (``bench.oracle``) finds feasible; seeds ``first_seed``, ``first_seed + 1``,
    ... are tried in order, at most ``max_seeds`` of them (default ``3 * count``), and the first
    ``count`` feasible ones are kept. The robot is required (objects are scaled for its hand).

    Attributes:
        scene: a scene file or shipped scene name (give this or ``generate``).
        generate: a family of :data:`graspplan.scene.generate.FAMILIES`.
        split: "development" or "evaluation" (with ``generate``).
        count, first_seed, max_seeds: how many feasible scenes, from which seeds (with ``generate``).
        robot, preshape: as above.
    """

    scene: str | None = Field(default=None, min_length=1)
    generate: Literal[FAMILIES] | None = None  # type: ignore[valid-type]
    split: Literal[SPLITS] | None = None  # type: ignore[valid-type]
    count: int = Field(default=20, ge=1)
    first_seed: int = Field(default=0, ge=0)
    max_seeds: int | None = Field(default=None, ge=1)
    robot: str | None = None
    preshape: str | None = None

    @model_validator(mode="after")
    def _scene_or_generated(self) -> BenchScene:
        if (self.scene is None) == (self.generate is None):
            raise ValueError("give exactly one of 'scene' or 'generate'")
        if self.generate is None:
            given = [k for k in ("split", "max_seeds") if getattr(self, k) is not None]
            given += [k for k in ("count", "first_seed") if k in self.model_fields_set]
            if given:
                raise ValueError(f"{', '.join(given)}: only with 'generate'")
        else:
            if self.split is None:
                raise ValueError("'generate' needs 'split' (development or evaluation)")
            if self.robot is None:
                raise ValueError("'generate' needs 'robot' (objects are scaled for its hand)")
            if self.max_seeds is not None and self.max_seeds < self.count:
                raise ValueError(f"max_seeds {self.max_seeds} is below count {self.count}")
        return self

    @property
    def seeds(self) -> range:
        """The seeds a generated entry may try, in order."""
        return range(self.first_seed, self.first_seed + (self.max_seeds or 3 * self.count))


# Seeds feed numpy's and OMPL's generators; 32 bits are what OMPL keeps of them.
Seed = Annotated[int, Field(ge=0, le=2**32 - 1)]
# A sweep runs scenes x planners x seeds queries of up to time_limit each, and results.csv and the
# OMPL logs hold one row per query: 10,000 seeds are days of planning already.
MAX_SEEDS = 10_000
SeedCount = Annotated[int, Field(ge=1, le=MAX_SEEDS)]
SeedList = Annotated[list[Seed], Field(min_length=1, max_length=MAX_SEEDS)]
MAX_BENCH_SCENES = 100
# Each worker is a process holding its own scenes and planners (a few hundred MB).
MAX_WORKERS = 64
# A query that needs more than an hour is not one to wait for; bench multiplies it by its runs.
MAX_TIME_LIMIT_S = 3600.0
# The lift is a chain of Cartesian steps of the arm; an arm reaches about a metre.
MAX_LIFT_M = 1.0


class OracleConfig(StrictModel):
    """The feasibility oracle of generated scenes (:mod:`graspplan.experiment.oracle`).

    Attributes:
        time_limit: planning budget per scene [s], summed over its searches.
        max_validations: physics verdicts tried (on distinct grasps) before a scene is given up.
        synthesis: the large grasp set it searches: about three times the default set's
            hypotheses (half again as many surface rays and rolls, and a third stand-off, so that
            fingertips can close on a low object without the palm on it).
        shortcut_hypotheses: hypotheses of the large set (a seeded subsample) searched first; a
            plan that holds among them is the answer, otherwise the whole large set is searched.
            None, or at least the large set's surface-ray hypotheses alone (``n_normal *
            n_rolls * len(standoffs)``, or its ``max_hypotheses``): no shortcut (the subsample
            would not be a strict one).
    """

    time_limit: float = Field(default=30.0, gt=0, le=MAX_TIME_LIMIT_S)
    max_validations: int = Field(default=6, ge=1, le=1000)
    synthesis: SynthesisParams = Field(default_factory=lambda: SynthesisParams(
        n_normal=96, n_rolls=6, standoffs=[0.0, 0.01, 0.025]))
    shortcut_hypotheses: int | None = Field(default=512, ge=1)


class BenchConfig(StrictModel):
    """The sweep of ``graspplan bench``: every planner on every scene for every seed.

    Attributes:
        planners: planner names.
        scenes: scenes (with robots), at most MAX_BENCH_SCENES; empty: the config's own scene and
            robot.
        seeds: a count n in [1, MAX_SEEDS] (seeds 0..n-1) or an explicit list of at most
            MAX_SEEDS seeds in [0, 2^32 - 1].
        workers: local worker processes, in [1, MAX_WORKERS] (with the Ray engine: the CPUs of a
            local cluster).
        engine: "pool" (local processes) or "ray" (a new local Ray cluster, or the one
            ``$RAY_ADDRESS`` names).
        validate: replay each solved plan in physics.
        oracle: the feasibility oracle deciding which generated scenes count.
    """

    planners: list[PlannerName] = Field(default_factory=lambda: list(PLANNERS), min_length=1, max_length=len(PLANNERS))
    scenes: list[BenchScene] = Field(default_factory=list, max_length=MAX_BENCH_SCENES)
    seeds: SeedCount | SeedList = 10
    workers: int = Field(default=2, ge=1, le=MAX_WORKERS)
    engine: Literal["pool", "ray"] = "pool"
    validate_physics: bool = Field(default=False, alias="validate")
    oracle: OracleConfig = Field(default_factory=OracleConfig)

    @property
    def seed_list(self) -> tuple[int, ...]:
        return tuple(range(self.seeds)) if isinstance(self.seeds, int) else tuple(self.seeds)


class GraspSourceConfig(StrictModel):
    """Where the grasps the planners start from come from.

    Attributes:
        source: "synthesis" (the target's grasp set, synthesised with ``synthesis`` and cached) or
            "database" (grasps transferred to the target from the most similar objects of a grasp
            database, :class:`graspplan.db.GraspDatabase`): the ranked baseline plans to them and
            Grasp-RRT tries them as its first grasp hypotheses.
        db: the database file (relative to the config file naming it); required with "database".
        k: similar objects to take grasps from.
        grasps_per_object: best stored grasps taken from each.
    """

    source: Literal["synthesis", "database"] = "synthesis"
    db: str | None = Field(default=None, min_length=1)
    k: int = Field(default=5, ge=1, le=100)
    grasps_per_object: int = Field(default=4, ge=1, le=100)

    @model_validator(mode="after")
    def _db_with_database(self):
        if self.source == "database" and self.db is None:
            raise ValueError("source 'database' needs db: the grasp database file")
        return self


class ExperimentConfig(StrictModel):
    """An experiment: a scene, a robot, a planner and its parameters, timing and outputs.

    Attributes:
        scene: scene file (absolute once loaded) or shipped scene name (``envs/scenes/<name>.yaml``).
        robot: a registered robot overriding the scene's (e.g. panda_barrett); None: the scene's.
        planner: planner name and parameters.
        synthesis: grasp-set parameters (the baseline plans to the ranked grasp set).
        grasps: where the planners' grasps come from (synthesis, or a grasp database).
        ranking: ranking parameters; its weights and clearance scale also score Grasp-RRT's grasps.
        timing: time-parameterisation limits.
        lift_height: height the object is lifted after closing [m], in [0, MAX_LIFT_M] (0: no lift).
        seed: seed of ``graspplan run``, in [0, 2^32 - 1].
        time_limit: planning time budget [s], in (0, MAX_TIME_LIMIT_S].
        outputs: what ``graspplan run`` writes.
        physics: the physics verdict (engine, second engine, trials).
        bench: the sweep of ``graspplan bench``.
    """

    scene: str = Field(min_length=1)
    robot: str | None = Field(default=None, min_length=1)
    planner: PlannerConfig = Field(default_factory=PlannerConfig)
    synthesis: SynthesisParams = Field(default_factory=SynthesisParams)
    grasps: GraspSourceConfig = Field(default_factory=GraspSourceConfig)
    ranking: RankingParams = Field(default_factory=RankingParams)
    timing: TimingConfig = Field(default_factory=TimingConfig)
    lift_height: float = Field(default=0.1, ge=0, le=MAX_LIFT_M)
    seed: Seed = 0
    time_limit: float = Field(default=5.0, gt=0, le=MAX_TIME_LIMIT_S)
    outputs: OutputsConfig = Field(default_factory=OutputsConfig)
    physics: PhysicsConfig = Field(default_factory=PhysicsConfig)
    bench: BenchConfig = Field(default_factory=BenchConfig)

    _source: Path | None = PrivateAttr(default=None)

    @property
    def source(self) -> Path | None:
        """The config file this was loaded from (None when built in code)."""
        return self._source

    @property
    def scene_path(self) -> Path:
        return scene_path(self.scene, self._source)

    def grasp_rrt_params(self) -> GraspRRTParams:
        return params_from_section(GraspRRTParams, self.planner.grasp_rrt, lift_height=self.lift_height)

    def baseline_params(self) -> BaselineParams:
        return params_from_section(BaselineParams, self.planner.ranked_rrtconnect, lift_height=self.lift_height)


def available_scenes() -> tuple[str, ...]:
    """Names of the shipped scenes (envs/scenes/*.yaml)."""
    return tuple(sorted(p.stem for p in SCENES_DIR.glob("*.yaml")))


def _is_path(value: str) -> bool:
    return value.endswith((".yaml", ".yml")) or "/" in value or os.sep in value


def scene_path(scene: str, source: str | os.PathLike | None = None, field: str = "scene") -> Path:
    """The file of ``scene``: a path (relative ones against the working directory) or a shipped
    scene name; ConfigError (naming ``source`` and ``field``) for an unknown name or missing file."""
    if _is_path(scene):
        return check_named_file(scene, source=source, field=field, what="scene file")
    path = SCENES_DIR / f"{scene}.yaml"
    if len(scene) > 200 or not path.is_file():
        raise ConfigError(f"unknown scene {scene!r}; shipped scenes: {', '.join(available_scenes())} "
                          "(or give a path to a .yaml file)", source=source, field=field)
    return path


# -- loading: extends, deep merge, provenance -------------------------------------------------------

Provenance = dict[tuple, Path]


def _resolve_scene_paths(data: dict, base_dir: Path) -> None:
    """Make the scene paths (and the grasp database path) a file names absolute (relative to that
    file), in place."""
    if isinstance(data.get("scene"), str) and _is_path(data["scene"]):
        data["scene"] = str((base_dir / data["scene"]).resolve())
    grasps = data.get("grasps")
    if isinstance(grasps, dict) and isinstance(grasps.get("db"), str) and grasps["db"]:
        grasps["db"] = str((base_dir / grasps["db"]).resolve())
    scenes = data.get("bench", {}).get("scenes") if isinstance(data.get("bench"), dict) else None
    if isinstance(scenes, list):
        for entry in scenes:
            if isinstance(entry, dict) and isinstance(entry.get("scene"), str) and _is_path(entry["scene"]):
                entry["scene"] = str((base_dir / entry["scene"]).resolve())


def deep_merge(base: dict, override: dict, source: Path, provenance: Provenance, prefix: tuple = ()) -> dict:
    """``base`` updated by ``override`` (mappings merged recursively, other values replaced);
    ``provenance`` records which file set each key path."""
    out = dict(base)
    for key, value in override.items():
        path = prefix + (key,)
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value, source, provenance, path)
        else:
            out[key] = value
            for known in [p for p in provenance if p[: len(path)] == path]:
                del provenance[known]  # the whole subtree now comes from this file
        provenance[path] = source
    return out


def _read_merged(path: Path, stack: tuple[Path, ...], provenance: Provenance) -> dict:
    path = path.resolve()
    if path in stack:
        chain = " -> ".join(str(p) for p in (*stack, path))
        raise ConfigError(f"'extends' cycle: {chain}", source=stack[-1], field="extends")
    data = read_yaml(path)
    if data is None:
        raise ConfigError("file is empty", source=path)
    if not isinstance(data, dict):
        raise ConfigError(f"expected a mapping of keys at the top level, got {type(data).__name__}", source=path)
    data = dict(data)
    extends = data.pop("extends", [])
    parents = [extends] if isinstance(extends, str) else extends
    if not isinstance(parents, list) or not all(isinstance(p, str) and p for p in parents):
        raise ConfigError(f"expected a file name or a list of file names, got {extends!r}", source=path,
                          field="extends")
    merged: dict = {}
    for i, parent in enumerate(parents):
        parent_path = path.parent / parent
        check_named_file(parent_path, source=path, field="extends" if isinstance(extends, str) else f"extends[{i}]",
                         what="file")
        merged = deep_merge(merged, _read_merged(parent_path, (*stack, path), provenance), path, {}, ())
    _resolve_scene_paths(data, path.parent)
    return deep_merge(merged, data, path, provenance)


def _origin(loc: tuple, provenance: Provenance, default: Path) -> Path:
    """The file that set the longest prefix of key path ``loc``."""
    for n in range(len(loc), 0, -1):
        if tuple(loc[:n]) in provenance:
            return provenance[tuple(loc[:n])]
    return default


def load_config(path: str | os.PathLike) -> ExperimentConfig:
    """Read an experiment config (resolving ``extends``) and validate it.

    Raises:
        ConfigError: missing file, broken YAML, an ``extends`` cycle, an unknown key, a wrong type
            or value, an unknown scene; naming the file, the key path and what was expected.
    """
    from graspplan.robot.registry import check_robot_name

    path = check_input_file(path, error=ConfigError)
    provenance: Provenance = {}
    data = _read_merged(path, (), provenance)
    try:
        config = ExperimentConfig.model_validate(data)
    except ValidationError as exc:
        loc = first_error_location(exc, data)
        raise validation_error(exc, _origin(loc, provenance, path), data) from None
    config._source = path
    scene_path(config.scene, _origin(("scene",), provenance, path), "scene")
    check_robot_name(config.robot, source=_origin(("robot",), provenance, path), field="robot")
    for i, entry in enumerate(config.bench.scenes):
        origin = _origin(("bench", "scenes"), provenance, path)
        if entry.scene is not None:
            scene_path(entry.scene, origin, f"bench.scenes[{i}].scene")
        check_robot_name(entry.robot, source=origin, field=f"bench.scenes[{i}].robot")
    return config


__all__ = ["PLANNERS", "BenchConfig", "BenchScene", "ExperimentConfig", "GraspSourceConfig", "OracleConfig",
           "OutputsConfig", "PhysicsConfig", "PlannerConfig", "TimingConfig", "available_scenes", "deep_merge",
           "load_config", "scene_path", "section_model"]
