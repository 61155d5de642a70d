"""Benchmark sweeps: every planner on every scene for every seed, on a local process pool or on Ray.

:func:`run_bench` runs the sweep of a config's ``bench`` section and returns one
:class:`BenchRun` per query; :func:`write_bench_outputs` writes ``results.csv`` (one row per run),
``summary.json`` (per planner and scene: success rate, median and 90th-percentile planning time,
trajectory duration, grasp quality, the physics verdict's nominal and robust hold rates, each hold
test's rate and, with a second engine, the engines' agreement), PNG plots (success rate, planning-time
distribution, grasp quality) and one benchmark log per scene in OMPL's format
(``ompl/<scene>_<robot>.log``), which OMPL's ``ompl_benchmark_statistics.py`` turns into an SQLite
database for Planner Arena.

Every scene of the sweep is loaded and checked in the calling process before the first run (bad
input fails in seconds); each worker process then loads a scene and builds its problem once and
reuses it for every seed and planner. With ``bench: {engine: ray}`` the runs are Ray tasks (a new
local cluster, or the cluster ``$RAY_ADDRESS`` names; see :mod:`graspplan.distributed`), on
actors set up once by the same initializer as the pool's workers.

Generated entries (``{generate: FAMILY, split, count, robot}``) are expanded first: scenes are
generated seed after seed and kept when the feasibility oracle (:mod:`graspplan.experiment.oracle`)
accepts them (:func:`expand_generated`). The report groups runs by family (a scene file's family is
its name) and robot (:func:`summarize_families`): success, planning time, physics hold and the
failure taxonomy of the runs that did not end in a held grasp.
The workers keep out of the command's signal handling and are
stopped when it is interrupted (:func:`graspplan.signals.worker_pool`); a worker whose process dies
mid-task (a signal, a crash in a C library) ends the sweep with a
:class:`~graspplan.errors.WorkerDied` naming the query or seed it was on
(:func:`graspplan.distributed.task_runner`), the other workers stopped.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import logging
import os
import platform
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from graspplan.atomic import atomic_path, write_text_atomic
from graspplan.distributed import task_runner
from graspplan.errors import InputError, WorkerDied
from graspplan.experiment.config import ExperimentConfig, scene_path
from graspplan.planning.result import PlanStats, PlanStatus

log = logging.getLogger(__name__)

ProgressCallback = Callable[[int, int], None]
"""Called as progress(done, total) after each finished run."""

PLOTS = ("success_rate.png", "planning_time.png", "grasp_quality.png")
OUTPUTS = ("results.csv", "summary.json", *PLOTS, "ompl", "scenes")
"""What a bench writes into its output directory (the OMPL logs go in the ``ompl`` folder)."""

OMPL_PLANNER_NAMES = {"grasp_rrt": "geometric_GraspRRT", "ranked_rrtconnect": "geometric_RankedGraspsRRTConnect"}
STATUS_ENUM = tuple(status.value for status in PlanStatus)


@dataclass(frozen=True)
class BenchCase:
    """One query of a sweep: planner, scene file, robot (None: the scene's), seed, pre-shape (None:
    the config's), and for a generated scene its family and split (None for a scene file)."""

    planner: str
    scene: str
    robot: str | None
    seed: int
    preshape: str | None = None
    family: str | None = None
    split: str | None = None


@dataclass(frozen=True)
class BenchRun:
    """The outcome of one query.

    Attributes:
        planner, scene (scene name), robot, seed: what ran.
        status: PlanStatus value; solved: status is "solved".
        planning_time_s: planner wall-clock time [s].
        path_length: joint-space length of the whole path [rad] (nan when unsolved).
        trajectory_s: duration of the timed trajectory [s] (nan when unsolved).
        epsilon: Ferrari-Canny epsilon of the grasp (nan when unsolved).
        score: the grasp's combined score (nan when unsolved).
        tree_size, collision_checks, grasp_hypotheses, grasps_evaluated, iterations: planner statistics.
        physics: "held", "failed" or "" (not validated).
        physics_reason: the verdict's reason ("" when not validated).
        lift_hold, gravity_6dir, shake, transport: each hold test's outcome: "held", "failed",
            "not_run" or "" (not validated, or an earlier rule failed).
        worst_slip_m, worst_rotation_deg: the largest slip [m] and rotation [deg] in the hand over
            the hold tests run (nan when none ran).
        push_m: the object's displacement before the hand closed [m] (nan when not validated).
        penetration_m: the deepest penetration found [m] (nan when not validated).
        robust_hold_rate: share of the perturbed trials held (nan without trials).
        compare_physics: the second engine's verdict, "held", "failed" or "" (none).
        message: the reason for an unsolved status.
        family: the generated scene's family, or the scene's name for a scene file (runs are
            grouped by family and robot in the report).
        split: the object split of a generated scene ("" for a scene file).
        failure: why the run did not end in a held grasp: a planner failure
            (:data:`graspplan.planning.result.FAILURES`), "physics_failed" (solved, dropped in
            physics: see ``physics_reason``), or "" (solved and held, or solved and not validated).
        approaches_unreachable, approaches_blocked, closings_failed, closings_weak, lifts_blocked,
            grasp_goals: where the planner's grasp attempts ended (PlanStats).
    """

    planner: str
    scene: str
    robot: str
    seed: int
    status: str
    solved: bool
    planning_time_s: float
    path_length: float
    trajectory_s: float
    epsilon: float
    score: float
    tree_size: int
    collision_checks: int
    grasp_hypotheses: int
    grasps_evaluated: int
    iterations: int
    physics: str
    physics_reason: str
    lift_hold: str
    gravity_6dir: str
    shake: str
    transport: str
    worst_slip_m: float
    worst_rotation_deg: float
    push_m: float
    penetration_m: float
    robust_hold_rate: float
    compare_physics: str
    message: str
    family: str = ""
    split: str = ""
    failure: str = ""
    approaches_unreachable: int = 0
    approaches_blocked: int = 0
    closings_failed: int = 0
    closings_weak: int = 0
    lifts_blocked: int = 0
    grasp_goals: int = 0


COLUMNS = tuple(f.name for f in dataclasses.fields(BenchRun))
STATS_COLUMNS = tuple(f.name for f in dataclasses.fields(PlanStats) if f.name in COLUMNS)
"""The columns a run copies from its plan's :class:`~graspplan.planning.result.PlanStats`: every
field of it (the planner statistics and where the grasp attempts ended), in PlanStats' order."""


def _sweep_entries(config: ExperimentConfig, generated: tuple[GeneratedScenes, ...] | None = ()
                   ) -> list[tuple[str, str, str | None, str | None, str | None, str | None]]:
    """(key path of the entry, resolved scene file, robot, pre-shape, family, split) of each scene of
    the sweep, in entry order. Generated entries give their feasible scenes from ``generated``
    (:func:`expand_generated`, in the config's order); with ``generated`` None they are left out
    (for checks before the expansion), otherwise it must cover every generated entry."""
    bench = config.bench
    if not bench.scenes:
        return [("", str(scene_path(config.scene, config.source).resolve()), config.robot, None, None, None)]
    expanded = iter(() if generated is None else generated)
    out = []
    for i, e in enumerate(bench.scenes):
        where = f"bench.scenes[{i}]"
        if e.generate is None:
            out.append((where, str(scene_path(e.scene, config.source, f"{where}.scene").resolve()), e.robot,
                        e.preshape, None, None))
        elif generated is not None:
            g = next(expanded, None)
            if g is None:
                raise ValueError(f"{where}: generated entry not expanded (call expand_generated first)")
            out += [(where, str(path), e.robot, e.preshape, g.family, g.split) for path in g.feasible]
    return out


def bench_cases(config: ExperimentConfig, generated: tuple[GeneratedScenes, ...] = ()) -> list[BenchCase]:
    """The sweep of ``config.bench``, ordered entry-major (then scene, planner, seed). Generated
    entries come from ``generated`` (:func:`expand_generated`, in the order of the config's)."""
    bench = config.bench
    return [BenchCase(planner, scene, robot, seed, preshape, family, split)
            for _, scene, robot, preshape, family, split in _sweep_entries(config, generated)
            for planner in bench.planners for seed in bench.seed_list]


def _with_preshape(config: ExperimentConfig, preshape: str | None) -> ExperimentConfig:
    if preshape is None:
        return config
    return config.model_copy(update={"planner": config.planner.model_copy(update={"preshape": preshape})})


def check_sweep_robots(config: ExperimentConfig) -> None:
    """Every entry's robot exists, and a generated entry's pre-shape is one of its robot's (checked
    before any scene is generated: generating and the oracle take minutes). InputError naming the
    config and the entry (``bench.scenes[i].robot`` / ``.preshape``)."""
    from graspplan.errors import ConfigError
    from graspplan.robot import load_robot
    from graspplan.robot.registry import spec_path_of

    for i, e in enumerate(config.bench.scenes):
        where = f"bench.scenes[{i}]"
        if e.robot is None:
            continue
        try:
            spec_path_of(e.robot)
        except InputError as exc:
            raise type(exc)(exc.message, source=config.source, field=f"{where}.robot") from None
        if e.generate is not None and e.preshape is not None:
            hand = load_robot(e.robot).hand
            if e.preshape not in hand.preshapes:
                raise ConfigError(f"unknown pre-shape {e.preshape!r}; available: {', '.join(hand.preshapes)} "
                                  f"(hand '{hand.name}')", source=config.source, field=f"{where}.preshape")

def prepare_sweep(config: ExperimentConfig, cache_dir: str | os.PathLike | None = None,
                  generated: tuple[GeneratedScenes, ...] = ()) -> dict[tuple, Any]:
    """Load every scene of the sweep with its robot and build its planning problem with its
    pre-shape, in this process, before any run: bad input anywhere in the sweep (an unknown robot or
    pre-shape, a scene file that cannot be loaded, a start in collision, a target out of reach)
    raises here, within seconds, not after the runs of the scenes before it.

    Generated entries are checked with the scenes ``generated`` holds (:func:`expand_generated`).

    Returns:
        The prepared experiments (without rankings) by ``(scene file, robot, pre-shape)``.

    Raises:
        InputError: naming the config and the sweep entry (``bench.scenes[i].robot``,
            ``.preshape``, ``.scene``), or the scene file and its field at fault.
    """
    from graspplan.errors import ConfigError
    from graspplan.experiment.pipeline import prepare

    check_sweep_robots(config)
    prepared = {}
    for where, scene, robot, preshape, _, _ in _sweep_entries(config, generated):
        key = (scene, robot, preshape)
        if key in prepared:
            continue
        try:
            prepared[key] = prepare(_with_preshape(config, preshape), robot=robot, scene_file=scene,
                                    cache_dir=cache_dir)
        except ConfigError as exc:
            if preshape is None or exc.field != "planner.preshape":
                raise
            raise ConfigError(exc.message, source=config.source, field=f"{where}.preshape") from None
    log.info("bench: %d scene setups loaded and checked", len(prepared))
    return prepared


# -- generated scenes -------------------------------------------------------------------------

@dataclass(frozen=True)
class SeedVerdict:
    """The oracle's answer for one generated scene: its seed, file, and FeasibilityVerdict fields
    (feasible, reason, wall_s, shortcut)."""

    seed: int
    scene: str
    feasible: bool
    reason: str
    wall_s: float
    shortcut: bool


@dataclass(frozen=True)
class GeneratedScenes:
    """A ``generate`` entry of a sweep, expanded.

    Attributes:
        family, split, robot: what was asked for.
        verdicts: the oracle's answer per seed tried, in seed order (up to the count-th feasible).
        feasible: the scene files kept (the first ``count`` feasible), in seed order.
    """

    family: str
    split: str
    robot: str
    verdicts: tuple[SeedVerdict, ...]
    feasible: tuple[Path, ...]

    @property
    def tried(self) -> int:
        return len(self.verdicts)

    def to_dict(self) -> dict:
        return {"family": self.family, "split": self.split, "robot": self.robot, "tried": self.tried,
                "feasible": len(self.feasible), "verdicts": [dataclasses.asdict(v) for v in self.verdicts]}


def _generate_and_check(config: ExperimentConfig, family: str, split: str, robot: str, preshape: str | None,
                        seed: int, scenes_dir: str, cache_dir) -> SeedVerdict:
    """Generate one scene, write it under scenes_dir/<robot>/ and ask the oracle about it."""
    from graspplan.experiment.oracle import check_feasible
    from graspplan.scene.generate import generate_scene, write_scene

    scene = generate_scene(family, seed, robot=robot, split=split)
    path = write_scene(scene, Path(scenes_dir) / Path(robot).stem / f"{scene.name}.yaml")
    verdict = check_feasible(path, _with_preshape(config, preshape), robot=robot, oracle=config.bench.oracle,
                             cache_dir=cache_dir)
    return SeedVerdict(seed, str(path.resolve()), verdict.feasible, verdict.reason, verdict.wall_s, verdict.shortcut)


def _oracle_job(job: tuple) -> SeedVerdict:
    return _generate_and_check(_worker_config, *job, _worker_cache.get("cache_dir"))


class _EntrySeeds:
    """The seeds of one generated entry as they are checked: a seed is handed out only if the
    search in seed order would check it whatever the answers still pending say (fewer than
    ``count`` feasible answers, counting every pending one as feasible), so checking several at
    once never asks about a seed the sequential search would not, and keeps the same scenes."""

    def __init__(self, entry):
        self.entry = entry
        self._seeds = list(entry.seeds)
        self._next = 0
        self._answers: dict[int, SeedVerdict] = {}
        self.pending = 0

    def next_seed(self) -> int | None:
        """The next seed to check now, or None (enough answers pending or feasible, or no seed left)."""
        feasible = sum(v.feasible for v in self._answers.values())
        if self._next >= len(self._seeds) or feasible + self.pending >= self.entry.count:
            return None
        self._next += 1
        self.pending += 1
        return self._seeds[self._next - 1]

    def record(self, verdict: SeedVerdict) -> None:
        self.pending -= 1
        self._answers[verdict.seed] = verdict

    def verdicts(self) -> list[SeedVerdict]:
        """The answers in seed order, up to the count-th feasible."""
        out: list[SeedVerdict] = []
        for seed in self._seeds:
            if seed not in self._answers or sum(v.feasible for v in out) >= self.entry.count:
                break
            out.append(self._answers[seed])
        return out


def _check_seeds(states: list[_EntrySeeds], runner, capacity: int, scenes_dir, progress: ProgressCallback | None,
                 total: int) -> None:
    """Keep ``capacity`` questions in flight over all entries (the first entry that has a seed to
    check gets the free worker) until no entry has one: a slow scene holds up one worker only.
    ``runner`` takes the questions one at a time (``submit`` / ``next_done``, see
    :func:`graspplan.distributed.task_runner`).

    Raises:
        WorkerDied: a worker's process died while it checked a seed (named in the message).
    """
    asked: dict[int, tuple[int, tuple]] = {}  # ticket -> (entry index, job)
    done = 0
    while True:
        while len(asked) < capacity:
            question = next(((tag, seed) for tag, state in enumerate(states)
                             if (seed := state.next_seed()) is not None), None)
            if question is None:
                break
            tag, seed = question
            entry = states[tag].entry
            job = (entry.generate, entry.split, entry.robot, entry.preshape, seed, str(scenes_dir))
            asked[runner.submit(_oracle_job, job)] = (tag, job)
        if not asked:
            return
        ticket, verdict = runner.next_done()
        tag, job = asked.pop(ticket)
        if isinstance(verdict, WorkerDied):
            family, split, robot, _, seed, _ = job
            raise verdict.during(f"checking {family} ({split}) seed {seed} for {robot}") from None
        if isinstance(verdict, BaseException):
            raise verdict
        states[tag].record(verdict)
        done += 1
        if progress:
            progress(done, total)


def expand_generated(config: ExperimentConfig, scenes_dir: str | os.PathLike, *, workers: int | None = None,
                     cache_dir: str | os.PathLike | None = None,
                     progress: ProgressCallback | None = None) -> tuple[GeneratedScenes, ...]:
    """Generate the scenes of every ``generate`` entry of ``config.bench`` into ``scenes_dir`` and
    keep, per entry, the first ``count`` the feasibility oracle accepts, trying seeds in order.

    ``workers`` questions are answered at once, over all entries, a worker taking the next
    question as soon as it is free (:class:`_EntrySeeds`: only seeds the search in seed order would
    check; the oracle's answers are cached, so a rerun pays only for new scenes); the scenes kept
    do not depend on the worker count. ``progress(done, total)`` counts scenes checked against the
    most the entries may need.
    """
    entries = [e for e in config.bench.scenes if e.generate is not None]
    if not entries:
        return ()
    workers = config.bench.workers if workers is None else workers
    total = sum(len(e.seeds) for e in entries)
    states = [_EntrySeeds(e) for e in entries]
    # a pool worker gets the log level of this process; with one worker, this process answers
    initargs = (config, cache_dir) + ((logging.getLogger().getEffectiveLevel(),) if workers > 1 else ())
    with task_runner("pool", workers=workers, initializer=_init_worker, initargs=initargs) as runner:
        _check_seeds(states, runner, workers, scenes_dir, progress, total)
    out = []
    for state in states:
        entry, verdicts = state.entry, state.verdicts()
        feasible = tuple(Path(v.scene) for v in verdicts if v.feasible)
        if len(feasible) < entry.count:
            log.warning("bench: only %d of %d %s scenes for %s were feasible in %d seeds", len(feasible),
                        entry.count, entry.generate, entry.robot, len(verdicts))
        out.append(GeneratedScenes(entry.generate, entry.split, entry.robot, tuple(verdicts), feasible))
    return tuple(out)


def feasibility_summary(generated: tuple[GeneratedScenes, ...]) -> dict | None:
    """The feasible fraction over all generated scenes checked, and per entry; None without any."""
    if not generated:
        return None
    tried = sum(g.tried for g in generated)
    feasible = sum(len(g.feasible) for g in generated)
    return {"feasible_fraction": feasible / tried if tried else None, "tried": tried, "feasible": feasible,
            "entries": [g.to_dict() for g in generated]}


# -- running ----------------------------------------------------------------------------------

_worker_config: ExperimentConfig | None = None
_worker_cache: dict = {}


def _init_worker(config: ExperimentConfig, cache_dir, log_level: int | None = None,
                 prepared: dict | None = None) -> None:
    """Set up a worker process. Pool workers get the parent's log level (their records reach
    stderr formatted as the parent's) and their C libraries' output muted."""
    global _worker_config
    if log_level is not None:
        logging.basicConfig(level=log_level, format="%(levelname)s %(name)s: %(message)s")
        from graspplan.experiment.quiet import quiet_cli

        quiet_cli()  # OMPL's log off, pybullet imported without its banner
        with open(os.devnull, "w") as devnull:  # the parent's stdout is for its summary
            os.dup2(devnull.fileno(), 1)
    _worker_config = config
    _worker_cache.clear()
    _worker_cache.update(prepared or {})
    _worker_cache["cache_dir"] = cache_dir


def _prepared(case: BenchCase):
    """The case's prepared experiment, built once per worker (with the ranking once the baseline needs it)."""
    from graspplan.experiment.pipeline import prepare, with_grasp_prior, with_ranking

    key = (case.scene, case.robot, case.preshape)
    cache_dir = _worker_cache.get("cache_dir")
    prepared = _worker_cache.get(key)
    if prepared is None:
        prepared = prepare(_with_preshape(_worker_config, case.preshape), robot=case.robot, scene_file=case.scene,
                           cache_dir=cache_dir)
    if case.planner == "ranked_rrtconnect":
        prepared = with_ranking(prepared, cache_dir)
    elif case.planner == "grasp_rrt":
        prepared = with_grasp_prior(prepared, cache_dir)
    _worker_cache[key] = prepared
    return prepared


def run_case(case: BenchCase) -> BenchRun:
    """Run one query in this process (with the worker's config)."""
    from graspplan.experiment.outputs import validate_plan
    from graspplan.experiment.pipeline import run_planner

    prepared = _prepared(case)
    result = run_planner(prepared, case.planner, seed=case.seed)
    nan = float("nan")
    config = _worker_config
    verdict = compared = None
    if result.solved and config.bench.validate_physics:
        physics = config.physics
        verdict = validate_plan(prepared.scene, result, engine=physics.engine, trials=physics.trials,
                                timing=config.timing, squeeze=physics.squeeze)
        if physics.compare_engine is not None:
            compared = validate_plan(prepared.scene, result, engine=physics.compare_engine, timing=config.timing,
                                     squeeze=physics.squeeze)
    grasp, stats = result.grasp, result.stats
    path = result.path
    return BenchRun(
        planner=case.planner, scene=prepared.scene.name, robot=prepared.scene.robot.name, seed=case.seed,
        status=result.status.value, solved=result.solved,
        path_length=float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if result.solved else nan,
        trajectory_s=result.trajectory.duration if result.trajectory is not None else nan,
        epsilon=grasp.epsilon if grasp is not None else nan, score=grasp.score if grasp is not None else nan,
        **physics_columns(verdict, compared), message=result.message, family=case.family or prepared.scene.name,
        split=case.split or "",
        failure=result.failure or ("physics_failed" if verdict is not None and not verdict.success else ""),
        **{name: getattr(stats, name) for name in STATS_COLUMNS})


def _outcome(verdict) -> str:
    return "" if verdict is None else ("held" if verdict.success else "failed")


def physics_columns(verdict, compared=None) -> dict:
    """The physics fields of a BenchRun from a verdict (None: not validated) and the second
    engine's verdict (None: no second engine)."""
    from graspplan.sim import HOLD_TESTS

    nan = float("nan")
    tests = {name: "" for name in HOLD_TESTS}
    if verdict is not None:
        tests.update({t.name: "held" if t.held else ("not_run" if not t.ran else "failed") for t in verdict.tests})
    rate = None if verdict is None else verdict.robust_hold_rate
    return dict(
        physics=_outcome(verdict), physics_reason="" if verdict is None else verdict.reason, **tests,
        worst_slip_m=nan if verdict is None else verdict.worst_slip_m,
        worst_rotation_deg=nan if verdict is None else verdict.worst_rotation_deg,
        push_m=nan if verdict is None else verdict.push_m,
        penetration_m=nan if verdict is None else verdict.penetration_m,
        robust_hold_rate=nan if rate is None else rate, compare_physics=_outcome(compared))


def _case_name(case: BenchCase) -> str:
    """The query in words, e.g. "grasp_rrt on tabletop_development_0003.yaml for panda_gripper, seed 2"."""
    return (f"{case.planner} on {Path(case.scene).name}" + (f" for {case.robot}" if case.robot else "") +
            f", seed {case.seed}")


@dataclass(frozen=True)
class BenchOutcome:
    """The runs of a sweep (in case order), their wall-clock time [s] and time limit [s], the
    generated entries' expansion and its wall-clock time [s] (generation and oracle)."""

    runs: tuple[BenchRun, ...]
    wall_s: float
    time_limit: float
    generated: tuple[GeneratedScenes, ...] = ()
    expand_s: float = 0.0


def run_bench(config: ExperimentConfig, *, workers: int | None = None, progress: ProgressCallback | None = None,
              cache_dir: str | os.PathLike | None = None, scenes_dir: str | os.PathLike | None = None,
              oracle_progress: ProgressCallback | None = None) -> BenchOutcome:
    """Run the sweep of ``config.bench``: on ``workers`` processes (default the config's), or in this
    process when workers is 1 (``engine: ray``: as Ray tasks, ``workers`` the CPUs of a local
    cluster). Results do not depend on the worker count or the engine.

    Generated entries are expanded first (:func:`expand_generated`) into ``scenes_dir`` (default
    ``<cache>/generated``), reporting to ``oracle_progress``, after a check of their robots and
    pre-shapes; then every scene of the sweep is loaded and checked (:func:`prepare_sweep`), so bad
    input raises before the first run; in this process the runs reuse what that built.
    ``progress`` follows the runs."""
    workers = config.bench.workers if workers is None else workers
    if scenes_dir is None:
        from graspplan.grasps.cache import resolve_cache_dir

        scenes_dir = resolve_cache_dir(cache_dir) / "generated"
    check_sweep_robots(config)
    t_expand = time.perf_counter()
    generated = expand_generated(config, scenes_dir, workers=workers, cache_dir=cache_dir, progress=oracle_progress)
    expand_s = time.perf_counter() - t_expand
    cases = bench_cases(config, generated)
    engine = config.bench.engine
    if engine == "pool":
        workers = min(workers, len(cases))  # no idle process; one: the runs in this process
    log.info("bench: %d runs on %s", len(cases), f"{workers} worker processes" if workers > 1 else "this process")
    t0 = time.perf_counter()
    prepared = prepare_sweep(config, cache_dir, generated)
    runs: list[BenchRun | None] = [None] * len(cases)
    done = 0
    if engine == "pool" and workers <= 1:
        _init_worker(config, cache_dir, prepared=prepared)
        for i, case in enumerate(cases):
            runs[i] = run_case(case)
            done += 1
            if progress:
                progress(done, len(cases))
    else:
        del prepared  # workers build their own (scenes hold fcl and pybullet objects that do not pickle)
        initargs = (config, cache_dir, logging.getLogger().getEffectiveLevel())
        with task_runner(engine, workers=workers, limit=len(cases), initializer=_init_worker,
                         initargs=initargs) as run:
            for i, result in run(run_case, cases):
                if isinstance(result, WorkerDied):
                    raise result.during(f"running {_case_name(cases[i])}") from None
                if isinstance(result, BaseException):
                    raise result
                runs[i] = result
                done += 1
                if progress:
                    progress(done, len(cases))
    return BenchOutcome(tuple(runs), time.perf_counter() - t0, float(config.time_limit), generated, expand_s)


# -- summary ----------------------------------------------------------------------------------

def _median(values: list[float]) -> float | None:
    return float(np.median(values)) if values else None


def _mean(values: list[float]) -> float | None:
    return float(np.mean(values)) if values else None


def _rate(values: list[bool]) -> float | None:
    return sum(values) / len(values) if values else None


def summarize(runs: tuple[BenchRun, ...]) -> dict:
    """Per planner, per "scene/robot": runs, success_rate, median_s, p90_s (planning time over all
    runs, unsolved ones at their time), median trajectory duration, path length and epsilon over
    solved runs; over validated runs (None if none): physics_success_rate (the nominal verdict's
    hold rate), robust_hold_rate (the mean of the runs' robust hold rates, over runs with perturbed
    trials), test_hold_rates (each hold test's share held among the runs that reached it) and
    engine_agreement (share of runs where the second engine gave the same verdict)."""
    summary: dict = {}
    for run in runs:
        summary.setdefault(run.planner, {}).setdefault(f"{run.scene}/{run.robot}", []).append(run)
    out: dict = {}
    for planner, by_scene in summary.items():
        out[planner] = {}
        for key, group in by_scene.items():
            solved = [r for r in group if r.solved]
            times = [r.planning_time_s for r in group]
            validated = [r for r in group if r.physics]
            out[planner][key] = {
                "runs": len(group),
                "success_rate": len(solved) / len(group),
                "median_s": float(np.median(times)),
                "p90_s": float(np.percentile(times, 90)),
                "trajectory_s": _median([r.trajectory_s for r in solved]),
                "path_length": _median([r.path_length for r in solved]),
                "quality": _median([r.epsilon for r in solved]),
                "physics_success_rate": _rate([r.physics == "held" for r in validated]),
                "robust_hold_rate": _mean([r.robust_hold_rate for r in validated
                                                     if np.isfinite(r.robust_hold_rate)]),
                "test_hold_rates": {name: _rate([getattr(r, name) == "held" for r in validated if getattr(r, name)])
                                    for name in ("lift_hold", "gravity_6dir", "shake", "transport")},
                "engine_agreement": _rate([r.compare_physics == r.physics for r in validated if r.compare_physics]),
            }
    return out


def group_key(run: BenchRun) -> str:
    """The report's group of a run: "family/robot" (a scene file's family is its scene name)."""
    return f"{run.family or run.scene}/{run.robot}"


def reason_kind(reason: str) -> str:
    """A physics reason without its numbers, for counting ("object slipped 0.012 m relative to the
    palm" -> "object slipped"): the text before the first digit, colon, parenthesis or semicolon."""
    for i, char in enumerate(reason):
        if char.isdigit() or char in ":(;":
            return reason[:i].strip() or reason
    return reason.strip()


def summarize_families(runs: tuple[BenchRun, ...]) -> dict:
    """Per planner, per "family/robot" (:func:`group_key`):

    - runs, scenes: queries and distinct scenes;
    - success_rate: solved / runs; median_s: planning time over all runs [s];
    - hold_rate: held / validated solved runs (the nominal verdict; None when none was validated);
      held_rate: held / runs (success and hold together); robust_hold_rate: the mean of the runs'
      robust hold rates over runs with perturbed trials (None without trials, ``physics.trials: 1``);
      engine_agreement: share of validated runs where the second engine gave the same verdict
      (None without ``physics.compare_engine``);
    - failures: runs per :attr:`BenchRun.failure` (planner failures and "physics_failed");
      physics_failures: failed verdicts per :func:`reason_kind`.
    """
    groups: dict = {}
    for run in runs:
        groups.setdefault(run.planner, {}).setdefault(group_key(run), []).append(run)
    out: dict = {}
    for planner, by_group in groups.items():
        out[planner] = {}
        for key, group in by_group.items():
            validated = [r for r in group if r.solved and r.physics]
            held = sum(r.physics == "held" for r in validated)
            failures: dict[str, int] = {}
            for r in group:
                if r.failure:
                    failures[r.failure] = failures.get(r.failure, 0) + 1
            physics: dict[str, int] = {}
            for r in validated:
                if r.physics != "held":
                    kind = reason_kind(r.physics_reason)
                    physics[kind] = physics.get(kind, 0) + 1
            out[planner][key] = {
                "runs": len(group),
                "scenes": len({r.scene for r in group}),
                "success_rate": sum(r.solved for r in group) / len(group),
                "median_s": float(np.median([r.planning_time_s for r in group])),
                "hold_rate": held / len(validated) if validated else None,
                "held_rate": held / len(group) if validated else None,
                "robust_hold_rate": _mean([r.robust_hold_rate for r in validated if np.isfinite(r.robust_hold_rate)]),
                "engine_agreement": _rate([r.compare_physics == r.physics for r in validated if r.compare_physics]),
                "failures": dict(sorted(failures.items(), key=lambda kv: -kv[1])),
                "physics_failures": dict(sorted(physics.items(), key=lambda kv: -kv[1])),
            }
    return out


def results_csv(runs: tuple[BenchRun, ...]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(COLUMNS)
    for run in runs:
        writer.writerow([getattr(run, name) for name in COLUMNS])
    return buffer.getvalue()


# -- OMPL benchmark log ---------------------------------------------------------------------------

_OMPL_PROPERTIES = (  # (OMPL property "name TYPE", BenchRun -> value)
    ("time REAL", lambda r: r.planning_time_s),
    ("solved BOOLEAN", lambda r: int(r.solved)),
    ("status ENUM", lambda r: STATUS_ENUM.index(r.status)),
    ("seed INTEGER", lambda r: r.seed),
    ("graph states INTEGER", lambda r: r.tree_size),
    ("collision checks INTEGER", lambda r: r.collision_checks),
    ("grasp hypotheses INTEGER", lambda r: r.grasp_hypotheses),
    ("grasps evaluated INTEGER", lambda r: r.grasps_evaluated),
    ("iterations INTEGER", lambda r: r.iterations),
    ("solution length REAL", lambda r: r.path_length),
    ("trajectory duration REAL", lambda r: r.trajectory_s),
    ("grasp epsilon REAL", lambda r: r.epsilon),
    ("grasp score REAL", lambda r: r.score),
    ("physics success BOOLEAN", lambda r: {"held": 1, "failed": 0}.get(r.physics, float("nan"))),
)


def _log_value(value) -> str:
    if isinstance(value, float) and not np.isfinite(value):
        return "nan"
    return repr(float(value)) if isinstance(value, float) else str(value)


def ompl_log(runs: list[BenchRun], *, experiment: str, time_limit: float, total_s: float, setup: str) -> str:
    """One experiment (one scene and robot) as an OMPL benchmark log (the format of
    ``ompl::tools::Benchmark::saveResultsToStream``)."""
    from graspplan import __version__

    planners = list(dict.fromkeys(r.planner for r in runs))
    lines = [
        f"graspplan version {__version__}",
        f"Experiment {experiment.replace(' ', '_')}",
        f"Running on {socket.gethostname() or 'localhost'}",
        f"Starting at {datetime.now(timezone.utc).strftime('%Y-%m-%d %H:%M:%S')}",
        "<<<|", setup.rstrip("\n"), "|>>>",
        "<<<|", f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores", "|>>>",
        "0 is the random seed",
        f"{time_limit!r} seconds per run",
        "0 MB per run",
        f"{max(sum(r.planner == p for r in runs) for p in planners)} runs per planner",
        f"{total_s!r} seconds spent to collect the data",
        "1 enum types",
        "|".join(("status",) + STATUS_ENUM),
        f"{len(planners)} planners",
    ]
    for planner in planners:
        mine = [r for r in runs if r.planner == planner]
        lines += [OMPL_PLANNER_NAMES[planner], "0 common properties", f"{len(_OMPL_PROPERTIES)} properties for each run"]
        lines += [name for name, _ in _OMPL_PROPERTIES]
        lines.append(f"{len(mine)} runs")
        lines += ["".join(f"{_log_value(value(r))}; " for _, value in _OMPL_PROPERTIES) for r in mine]
        lines.append(".")
    return "\n".join(lines) + "\n"


# -- plots --------------------------------------------------------------------------------------

def _figure(width: float = 7.0, height: float = 4.0):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(figure)
    return figure


def _save(figure, path: Path) -> None:
    with atomic_path(path) as tmp:
        figure.savefig(tmp, format="png", dpi=110)


def _plot_groups(runs: tuple[BenchRun, ...]):
    """(group keys, planners, runs per (planner, key), bar width, group positions (k,), tick labels)."""
    keys = list(dict.fromkeys(group_key(r) for r in runs))
    planners = list(dict.fromkeys(r.planner for r in runs))
    groups = {(p, k): [r for r in runs if r.planner == p and group_key(r) == k] for p in planners for k in keys}
    width = 0.8 / len(planners)
    x = np.arange(len(keys))
    labels = [k.replace("/", "\n") for k in keys]  # family over robot: long names would overlap
    return keys, planners, groups, width, x, labels


def success_figure(runs: tuple[BenchRun, ...]):
    """The success plot as a matplotlib Figure: per family and robot and per planner, the share of
    runs solved (light bar) and, inside it, the share whose grasp held in physics (dark bar), so a
    planner that solves every run but drops every object reads as such. Labels are family over
    robot on two lines, the figure 1.4 inches wide per group, so that they do not overlap."""
    keys, planners, groups, width, x, labels = _plot_groups(runs)
    figure = _figure(width=max(7.0, 1.4 * len(keys)))
    ax = figure.add_subplot()
    validated = any(r.physics for r in runs)
    for i, planner in enumerate(planners):
        position = x + (i - (len(planners) - 1) / 2) * width
        solved = [np.mean([r.solved for r in groups[planner, k]]) if groups[planner, k] else 0.0 for k in keys]
        ax.bar(position, solved, width, color=f"C{i}", alpha=0.35 if validated else 1.0,
               label=f"{planner} solved")
        if validated:
            held = [np.mean([r.physics == "held" for r in groups[planner, k]]) if groups[planner, k] else 0.0
                    for k in keys]
            ax.bar(position, held, width * 0.6, color=f"C{i}", label=f"{planner} held in physics")
    ax.set_xticks(x, labels)
    ax.set_ylim(0, 1.25)  # room for the legend above the bars
    ax.set_ylabel("share of runs")
    ax.legend(loc="upper center", ncol=2 * len(planners) if validated else len(planners), fontsize="small")
    return figure


def write_plots(runs: tuple[BenchRun, ...], out_dir: Path) -> list[Path]:
    """success_rate.png (:func:`success_figure`), planning_time.png and grasp_quality.png
    (matplotlib, Agg, no display), one group of bars per family (a scene file's family is its
    scene) and robot; none when there are no runs (no generated scene was feasible)."""
    if not runs:
        return []
    keys, planners, groups, width, x, labels = _plot_groups(runs)
    paths = []

    figure = success_figure(runs)
    paths.append(out_dir / "success_rate.png")
    _save(figure, paths[-1])

    for name, ylabel, value, solved_only in (
            ("planning_time.png", "planning time [s]", lambda r: r.planning_time_s, False),
            ("grasp_quality.png", "grasp epsilon (Ferrari-Canny, L1)", lambda r: r.epsilon, True)):
        figure = _figure(width=max(7.0, 1.4 * len(keys)))
        ax = figure.add_subplot()
        for i, planner in enumerate(planners):
            data = [[value(r) for r in groups[planner, k] if r.solved or not solved_only] for k in keys]
            positions = x + (i - (len(planners) - 1) / 2) * width
            kept = [(p, d) for p, d in zip(positions, data) if d]
            if kept:
                parts = ax.boxplot([d for _, d in kept], positions=[p for p, _ in kept], widths=width * 0.8,
                                   patch_artist=True, manage_ticks=False)
                for box in parts["boxes"]:
                    box.set_facecolor(f"C{i}")
            ax.plot([], [], color=f"C{i}", linewidth=8, label=planner)
        ax.set_xticks(x, labels)
        ax.set_ylabel(ylabel)
        ax.legend()
        paths.append(out_dir / name)
        _save(figure, paths[-1])
    return paths


def write_bench_outputs(outcome: BenchOutcome, out_dir: str | os.PathLike, *, setup: str = "") -> list[Path]:
    """Write results.csv, summary.json, the plots and the OMPL logs into ``out_dir``; return the paths.

    Each file is written atomically; if any fails, those already written are removed again.
    """
    out = Path(out_dir)
    runs = outcome.runs
    paths = [out / "results.csv", out / "summary.json"]
    try:
        write_text_atomic(paths[0], results_csv(runs))
        summary = {"runs": len(runs), "wall_s": outcome.wall_s, "time_limit_s": outcome.time_limit,
                   "planners": summarize(runs), "families": summarize_families(runs)}
        generated = feasibility_summary(outcome.generated)
        if generated is not None:
            summary["generated"] = {**generated, "expand_s": outcome.expand_s}
        write_text_atomic(paths[1], json.dumps(summary, indent=1) + "\n")
        paths += write_plots(runs, out)
        for key in dict.fromkeys((r.scene, r.robot) for r in runs):
            mine = [r for r in runs if (r.scene, r.robot) == key]
            paths.append(out / "ompl" / f"{key[0]}_{key[1]}.log")
            write_text_atomic(paths[-1], ompl_log(mine, experiment=f"{key[0]}_{key[1]}",
                                                  time_limit=outcome.time_limit, total_s=outcome.wall_s, setup=setup))
    except BaseException:
        for path in paths:
            path.unlink(missing_ok=True)
        raise
    return paths
