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
local cluster, or the cluster ``$RAY_ADDRESS`` names; see :mod:`graspplan.distributed`), each
worker set up once per config in the same way.
"""

from __future__ import annotations

import concurrent.futures
import csv
import dataclasses
import io
import json
import logging
import multiprocessing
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
from graspplan.errors import InputError
from graspplan.experiment.config import ExperimentConfig, scene_path
from graspplan.planning.result import PlanStatus

log = logging.getLogger(__name__)

ProgressCallback = Callable[[int, int], None]
"""Called as progress(done, total) after each finished run."""

OMPL_PLANNER_NAMES = {"grasp_rrt": "geometric_GraspRRT", "ranked_rrtconnect": "geometric_RankedGraspsRRTConnect"}
STATUS_ENUM = tuple(status.value for status in PlanStatus)


@dataclass(frozen=True)
class BenchCase:
    """One query of a sweep: planner, scene file, robot (None: the scene's), seed, pre-shape (None:
    the config's)."""

    planner: str
    scene: str
    robot: str | None
    seed: int
    preshape: str | None = None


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


COLUMNS = tuple(f.name for f in dataclasses.fields(BenchRun))


def _sweep_entries(config: ExperimentConfig) -> list[tuple[str, str, str | None, str | None]]:
    """(key path of the entry, resolved scene file, robot, pre-shape) of each scene of the sweep."""
    bench = config.bench
    if not bench.scenes:
        return [("", str(scene_path(config.scene, config.source).resolve()), config.robot, None)]
    return [(f"bench.scenes[{i}]", str(scene_path(e.scene, config.source, f"bench.scenes[{i}].scene").resolve()),
             e.robot, e.preshape) for i, e in enumerate(bench.scenes)]


def bench_cases(config: ExperimentConfig) -> list[BenchCase]:
    """The sweep of ``config.bench``, ordered scene-major (then planner, then seed)."""
    bench = config.bench
    return [BenchCase(planner, scene, robot, seed, preshape) for _, scene, robot, preshape in _sweep_entries(config)
            for planner in bench.planners for seed in bench.seed_list]


def _with_preshape(config: ExperimentConfig, preshape: str | None) -> ExperimentConfig:
    if preshape is None:
        return config
    return config.model_copy(update={"planner": config.planner.model_copy(update={"preshape": preshape})})


def prepare_sweep(config: ExperimentConfig, cache_dir: str | os.PathLike | None = None) -> dict[tuple, Any]:
    """Load every scene of the sweep with its robot and build its planning problem with its
    pre-shape, in this process, before any run: bad input anywhere in the sweep (an unknown robot or
    pre-shape, a scene file that cannot be loaded, a start in collision, a target out of reach)
    raises here, within seconds, not after the runs of the scenes before it.

    Returns:
        The prepared experiments (without rankings) by ``(scene file, robot, pre-shape)``.

    Raises:
        InputError: naming the config and the sweep entry (``bench.scenes[i].robot``,
            ``.preshape``, ``.scene``), or the scene file and its field at fault.
    """
    from graspplan.errors import ConfigError
    from graspplan.experiment.pipeline import prepare
    from graspplan.robot.registry import spec_path_of

    entries = _sweep_entries(config)
    for where, _, robot, _ in entries:
        if robot is not None and where:
            try:
                spec_path_of(robot)
            except InputError as exc:
                raise type(exc)(exc.message, source=config.source, field=f"{where}.robot") from None
    prepared = {}
    for where, scene, robot, preshape in entries:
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
    from graspplan.experiment.pipeline import prepare, with_ranking

    key = (case.scene, case.robot, case.preshape)
    cache_dir = _worker_cache.get("cache_dir")
    prepared = _worker_cache.get(key)
    if prepared is None:
        prepared = prepare(_with_preshape(_worker_config, case.preshape), robot=case.robot, scene_file=case.scene,
                           cache_dir=cache_dir)
    if case.planner == "ranked_rrtconnect":
        prepared = with_ranking(prepared, cache_dir)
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
                                timing=config.timing)
        if physics.compare_engine is not None:
            compared = validate_plan(prepared.scene, result, engine=physics.compare_engine, timing=config.timing)
    grasp, stats = result.grasp, result.stats
    path = result.path
    return BenchRun(
        planner=case.planner, scene=prepared.scene.name, robot=prepared.scene.robot.name, seed=case.seed,
        status=result.status.value, solved=result.solved, planning_time_s=stats.planning_time_s,
        path_length=float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if result.solved else nan,
        trajectory_s=result.trajectory.duration if result.trajectory is not None else nan,
        epsilon=grasp.epsilon if grasp is not None else nan, score=grasp.score if grasp is not None else nan,
        tree_size=stats.tree_size, collision_checks=stats.collision_checks, grasp_hypotheses=stats.grasp_hypotheses,
        grasps_evaluated=stats.grasps_evaluated, iterations=stats.iterations, **physics_columns(verdict, compared),
        message=result.message)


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


@dataclass(frozen=True)
class BenchOutcome:
    """The runs of a sweep (in case order) and its wall-clock time [s]."""

    runs: tuple[BenchRun, ...]
    wall_s: float
    time_limit: float


def _run_case_on_ray(job: tuple[ExperimentConfig, Any, BenchCase]) -> BenchRun:
    """One query as a Ray task: (config, cache_dir, case). A Ray worker runs many tasks; it is set up
    for a config the first time it sees it."""
    config, cache_dir, case = job
    if _worker_config != config or _worker_cache.get("cache_dir") != cache_dir:
        _init_worker(config, cache_dir)
    return run_case(case)


def run_bench(config: ExperimentConfig, *, workers: int | None = None, progress: ProgressCallback | None = None,
              cache_dir: str | os.PathLike | None = None) -> BenchOutcome:
    """Run the sweep of ``config.bench``: on ``workers`` processes (default the config's), or in this
    process when workers is 1 (``engine: ray``: as Ray tasks, ``workers`` the CPUs of a local
    cluster). Results do not depend on the worker count or the engine.

    Every scene of the sweep is loaded and checked first (:func:`prepare_sweep`), so bad input
    raises before the first run; in this process the runs reuse what that built."""
    cases = bench_cases(config)
    workers = config.bench.workers if workers is None else workers
    t0 = time.perf_counter()
    prepared = prepare_sweep(config, cache_dir)
    runs: list[BenchRun | None] = [None] * len(cases)
    done = 0
    if config.bench.engine == "ray":
        from graspplan.distributed import task_runner

        del prepared  # Ray workers build their own, as pool workers do
        with task_runner("ray", workers=workers) as run:
            for i, result in run(_run_case_on_ray, [(config, cache_dir, case) for case in cases]):
                if isinstance(result, BaseException):
                    raise result
                runs[i] = result
                done += 1
                if progress:
                    progress(done, len(cases))
    elif workers <= 1:
        _init_worker(config, cache_dir, prepared=prepared)
        for i, case in enumerate(cases):
            runs[i] = run_case(case)
            done += 1
            if progress:
                progress(done, len(cases))
    else:
        del prepared  # workers build their own (scenes hold fcl and pybullet objects that do not pickle)
        # spawn: workers start clean (no forked OMPL or pybullet state, no inherited threads)
        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(workers, mp_context=context, initializer=_init_worker,
                                                    initargs=(config, cache_dir, logging.getLogger().getEffectiveLevel())) as pool:
            futures = {pool.submit(run_case, case): i for i, case in enumerate(cases)}
            try:
                for future in concurrent.futures.as_completed(futures):
                    runs[futures[future]] = future.result()
                    done += 1
                    if progress:
                        progress(done, len(cases))
            except BaseException:
                for future in futures:
                    future.cancel()
                raise
    return BenchOutcome(tuple(runs), time.perf_counter() - t0, float(config.time_limit))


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


def write_plots(runs: tuple[BenchRun, ...], out_dir: Path) -> list[Path]:
    """success_rate.png, planning_time.png and grasp_quality.png (matplotlib, Agg, no display)."""
    keys = list(dict.fromkeys(f"{r.scene}/{r.robot}" for r in runs))
    planners = list(dict.fromkeys(r.planner for r in runs))
    groups = {(p, k): [r for r in runs if r.planner == p and f"{r.scene}/{r.robot}" == k] for p in planners for k in keys}
    width = 0.8 / len(planners)
    x = np.arange(len(keys))
    labels = [k.replace("/", "\n") for k in keys]  # scene over robot: long names would overlap
    paths = []

    figure = _figure(width=max(7.0, 1.4 * len(keys)))
    ax = figure.add_subplot()
    for i, planner in enumerate(planners):
        rates = [np.mean([r.solved for r in groups[planner, k]]) if groups[planner, k] else 0.0 for k in keys]
        ax.bar(x + (i - (len(planners) - 1) / 2) * width, rates, width, label=planner)
    ax.set_xticks(x, labels)
    ax.set_ylim(0, 1.2)  # room for the legend above the bars
    ax.set_ylabel("success rate")
    ax.legend(loc="upper center", ncol=len(planners))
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
                   "planners": summarize(runs)}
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
