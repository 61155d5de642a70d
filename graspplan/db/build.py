"""Building the grasp database: every object of a pool for every hand, tasks on Ray, one writer.

The driver (the process calling :func:`build_database`) makes one job per (object, hand), skips
the jobs the database already holds (finished or recorded as failed: a rerun resumes), and hands
the rest to a task runner (:mod:`graspplan.distributed`: Ray by default, or the local process
pool), whose workers load the build's robots once as they start (:func:`load_build_robots`), on
either engine. Each task loads its object's mesh, measures it (content hash, shape descriptor, principal
frame, mass properties) and synthesises its grasp set (:func:`graspplan.grasps.build_grasp_set`,
one process per task). Results stream back to the driver, the database's only writer, which
stores each object with all of its grasps in one transaction as it arrives.

A job's key is a hash of what determines its result: the mesh (its file's bytes, or a primitive's
parameters), the scale, the hand (:func:`graspplan.grasps.cache.hand_fingerprint`), the synthesis
parameters and the synthesis, descriptor and schema versions; never a path, so one mesh found twice
is built once. A job whose mesh cannot be used (does not load, is not watertight, has no volume)
is recorded in the ``failures`` table with the reason and the build goes on; an unexpected error in
a task (a crashed worker) is reported in the summary and not recorded, so a rerun tries it again.

The database's synthesis parameters (:data:`DATABASE_SYNTHESIS`) are leaner than a single scene's
(fewer rays, one standoff): a database holds many objects, and a query re-checks every grasp it
transfers on the query mesh anyway.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from graspplan.db.sources import ObjectSource
from graspplan.errors import GraspPlanError, InputError
from graspplan.grasps.params import SynthesisParams

log = logging.getLogger(__name__)

DATABASE_SYNTHESIS = SynthesisParams(n_normal=48, box_step=None, n_rolls=4, standoffs=[0.0])


@dataclass(frozen=True)
class BuildJob:
    """One task: an object for one hand (robot name), with its key and synthesis parameters."""

    key: str
    source: ObjectSource
    robot: str
    params: SynthesisParams


@dataclass(frozen=True)
class BuildResult:
    """What a task sends back: the object's record and grasp set, or why there is none.

    Attributes:
        job: the job.
        record: the object's measurements (None on failure).
        grasp_set: its grasp set (None on failure).
        reason: why the job failed ("" when it did not).
        build_s: the task's wall time [s].
        cpu_s: the CPU time of the task's process during it [s] (all its threads).
        worker: where it ran (:func:`graspplan.distributed.worker_identity`).
    """

    job: BuildJob
    record: object | None
    grasp_set: object | None
    reason: str
    build_s: float
    cpu_s: float
    worker: str


@dataclass(frozen=True)
class BuildProgress:
    """Progress of a build: jobs done (built, failed or errored) of ``total`` in this run, grasps
    stored so far in this run, seconds since the first job was submitted."""

    done: int
    total: int
    grasps: int
    elapsed_s: float


@dataclass(frozen=True)
class BuildSummary:
    """The outcome of :func:`build_database`.

    Attributes:
        path: the database file.
        engine: "ray" or "pool".
        jobs: (object, hand) jobs asked for; skipped: already in the database.
        built: stored now; failed: recorded as failed now (reasons in ``failures``).
        errors: messages of tasks that raised unexpectedly (not recorded: a rerun retries them).
        grasps: grasps stored now.
        wall_s: seconds from the first submission to the last result, the workers up and set up.
        connect_s: seconds to connect to (or start) the Ray cluster, 0 for the pool.
        startup_s: seconds to start the workers and load the robots in each (before the first
            submission).
        workers: worker processes the tasks ran on.
        task_s: (wall, CPU) seconds of each task that came back (built or failed), in completion
            order (:class:`BuildResult`).
        failures: (source, hand, reason) of the jobs that failed now.
    """

    path: Path
    engine: str
    jobs: int
    skipped: int
    built: int
    failed: int
    errors: tuple[str, ...]
    grasps: int
    wall_s: float
    connect_s: float
    startup_s: float
    workers: int
    task_s: tuple[tuple[float, float], ...]
    failures: tuple[tuple[str, str, str], ...]

    @property
    def objects_per_min(self) -> float:
        """Jobs finished now (built or failed) per minute of ``wall_s`` (start-up not counted)."""
        return 60.0 * (self.built + self.failed) / self.wall_s if self.wall_s > 0 else 0.0

    @property
    def objects_per_min_with_startup(self) -> float:
        """Jobs finished now per minute of the whole build: connecting, starting the workers, the tasks."""
        total = self.connect_s + self.startup_s + self.wall_s
        return 60.0 * (self.built + self.failed) / total if total > 0 else 0.0


def job_key(source: ObjectSource, robot, params: SynthesisParams) -> str:
    """Hex SHA-256 of everything that determines a job's result (see the module docstring)."""
    from graspplan.db.descriptor import DESCRIPTOR_VERSION
    from graspplan.db.store import SCHEMA_VERSION
    from graspplan.grasps.cache import hand_fingerprint
    from graspplan.grasps.synthesis import SYNTHESIS_VERSION

    payload = {
        "versions": [SCHEMA_VERSION, DESCRIPTOR_VERSION, SYNTHESIS_VERSION],
        "mesh": source.digest,
        "primitive": source.primitive,
        "convex_hull": source.convex_hull,
        "scale": round(float(source.scale), 12),
        "hand": hand_fingerprint(robot),
        "params": params.cache_dict(),
    }
    return hashlib.sha256(json.dumps(payload, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def object_record(source: ObjectSource, mesh: trimesh.Trimesh):
    """The database's measurements of a loaded object mesh (:class:`~graspplan.db.store.ObjectRecord`)."""
    from graspplan.db.descriptor import DESCRIPTOR_VERSION, shape_descriptor
    from graspplan.db.store import ObjectRecord
    from graspplan.grasps.cache import mesh_digest

    descriptor = shape_descriptor(mesh)
    return ObjectRecord(
        mesh_sha256=mesh_digest(mesh), source=source.source, scale=float(source.scale),
        n_vertices=len(mesh.vertices), n_faces=len(mesh.faces), extents=descriptor.extents,
        volume=float(mesh.volume), center_of_mass=np.asarray(mesh.center_mass, float),
        inertia=np.asarray(mesh.moment_inertia, float), T_obj_principal=descriptor.frame.T_obj_principal,
        descriptor=descriptor.vector(), descriptor_version=DESCRIPTOR_VERSION)


def load_build_robots(robots: Sequence[str]) -> None:
    """A build worker's set-up: load its robots once (:func:`graspplan.robot.load_robot` keeps
    them for the process), so that no task pays for parsing meshes and starting pybullet."""
    from graspplan.robot import load_robot

    for name in robots:
        load_robot(name)


def build_one(job: BuildJob) -> BuildResult:
    """The task: load, measure and synthesise one object for one hand (in whatever process runs it).
    A mesh that cannot be used comes back as a failure with its reason, not as an exception."""
    from graspplan.distributed import worker_identity
    from graspplan.grasps.synthesis import ObjectModel, build_grasp_set
    from graspplan.robot import load_robot

    t0, cpu0 = time.perf_counter(), time.process_time()
    try:
        mesh = job.source.load()
        obj = ObjectModel.from_mesh(mesh)  # watertight, with volume
        record = object_record(job.source, obj.mesh)
        grasp_set = build_grasp_set(load_robot(job.robot), obj, job.params, key=job.key)
    except GraspPlanError as exc:
        record = grasp_set = None
        reason = str(exc)
    else:
        reason = ""
    return BuildResult(job, record, grasp_set, reason, time.perf_counter() - t0, time.process_time() - cpu0,
                       worker_identity())


def plan_jobs(sources: Sequence[ObjectSource], robots: Sequence[str], params: SynthesisParams) -> list[BuildJob]:
    """One job per (source, robot), source-major; robots loaded here (RobotError for an unknown
    one, naming ``--hands``); duplicate keys (one mesh found twice) kept once."""
    from graspplan.robot import load_robot

    if not robots:
        raise InputError("expected at least one hand (a robot name such as panda_barrett)", field="--hands")
    loaded = []
    for name in robots:
        try:
            loaded.append(load_robot(name))
        except InputError as exc:
            raise type(exc)(exc.message, source=exc.source, field=exc.field or "--hands") from None
    jobs, seen = [], set()
    for source in sources:
        for robot in loaded:
            key = job_key(source, robot, params)
            if key not in seen:
                seen.add(key)
                jobs.append(BuildJob(key, source, robot.name, params))
    return jobs


def build_database(
    db_path: str | os.PathLike,
    sources: Sequence[ObjectSource],
    robots: Sequence[str],
    params: SynthesisParams = DATABASE_SYNTHESIS,
    *,
    engine: str = "ray",
    address: str | None = None,
    workers: int = 2,
    progress: Callable[[BuildProgress], None] | None = None,
) -> BuildSummary:
    """Build (or resume building) the grasp database at ``db_path``.

    Args:
        db_path: the database file (created if missing).
        sources: the objects.
        robots: robot names whose hands to build grasps for.
        params: synthesis parameters (part of each job's key).
        engine: "ray" (local cluster, or ``address`` / ``$RAY_ADDRESS``) or "pool".
        address: a Ray cluster to join.
        workers: CPUs of a local Ray cluster, or pool processes.
        progress: called after each job with a :class:`BuildProgress`.

    Raises:
        InputError: an unknown hand, a database file that is not one of ours (or is newer), a Ray
            address that does not answer.
    """
    from graspplan.db.store import GraspStore, SetInfo
    from graspplan.distributed import check_address, check_engine, task_runner

    check_engine(engine, "--engine")
    if engine == "ray":
        check_address(address)  # one that does not answer: refused before the robots are loaded
    jobs = plan_jobs(sources, robots, params)
    with GraspStore(db_path, create=True) as store:
        done_keys = store.done_jobs()
        todo = [j for j in jobs if j.key not in done_keys]
        log.info("db build: %d jobs, %d already in %s, %d to do on %s", len(jobs), len(jobs) - len(todo), db_path,
                 len(todo), engine)
        built = failed = grasps = 0
        errors: list[str] = []
        failures: list[tuple[str, str, str]] = []
        task_s: list[tuple[float, float]] = []
        wall = connect = startup = 0.0
        n_workers = 0
        if todo:
            hands = sorted({j.robot for j in todo})
            with task_runner(engine, address=address, workers=workers, limit=len(todo),
                             initializer=load_build_robots, initargs=(hands,)) as run:
                connect, startup, n_workers = run.connect_s, run.startup_s, run.workers
                log.info("db build: %d workers on %s up in %.1f s (+ %.1f s to connect)", n_workers, engine,
                         startup, connect)
                if progress:
                    progress(BuildProgress(0, len(todo), 0, 0.0))
                t0 = time.perf_counter()
                for n, (i, result) in enumerate(run(build_one, todo), start=1):
                    job = todo[i]
                    if isinstance(result, BaseException):
                        errors.append(f"{job.source.source} / {job.robot}: {type(result).__name__}: {result}")
                        log.warning("db build: task failed unexpectedly: %s", errors[-1])
                    elif result.reason:
                        store.add_failure(job.key, job.source.source, job.robot, result.reason)
                        failures.append((job.source.source, job.robot, result.reason))
                        failed += 1
                    else:
                        store.add_grasp_set(result.record, result.grasp_set,
                                            SetInfo(job.key, job.robot, result.build_s, result.worker))
                        built += 1
                        grasps += len(result.grasp_set)
                    if not isinstance(result, BaseException):
                        task_s.append((result.build_s, result.cpu_s))
                    if progress:
                        progress(BuildProgress(n, len(todo), grasps, time.perf_counter() - t0))
                wall = time.perf_counter() - t0
    return BuildSummary(Path(db_path), engine, len(jobs), len(jobs) - len(todo), built, failed, tuple(errors), grasps,
                        wall, connect, startup, n_workers, tuple(task_s), tuple(failures))
