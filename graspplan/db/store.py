"""The grasp database on disk: one SQLite file (Python's ``sqlite3``), its schema and its one writer.

Tables (lengths in metres, arrays as little-endian float64 blobs, row-major):

- ``schema_version(version)``: one row, :data:`SCHEMA_VERSION`. The file's ``application_id``
  header field is :data:`APPLICATION_ID`, so another program's SQLite file is told apart at once.
- ``objects``: one row per object mesh, unique by ``mesh_sha256`` (the scaled mesh's vertices and
  faces, as the grasp-set cache hashes them): ``source`` (pool id or mesh file), ``scale``, vertex
  and face counts, principal ``extent_1..3`` (descending), mass properties per unit density
  (``volume``, centre of mass ``com_x/y/z``, the inertia tensor about it), the principal frame
  ``T_obj_principal`` and the shape ``descriptor`` (see :mod:`graspplan.db.descriptor`).
- ``grasp_sets``: one row per (object, hand, synthesis parameters) that was built, unique by its
  ``job_key``: what the grasps were analysed with (contact model, friction, torque scale), the
  hypothesis count and rejection counts, the build time and the worker that built it. A row
  exists only together with all of its grasps (same transaction), so it marks the object done.
- ``grasps``: one row per grasp, in the object frame: ``T_obj_palm`` (4 x 4), ``preshape``, the
  closed hand coordinates ``u``, approach direction, roll, standoff, its ``contacts`` (k x 6:
  position, inward unit normal) and their ``contact_links``, ``force_closure``, ``epsilon_l1``,
  ``volume``, ``min_singular_value``, ``isotropy`` and ``physics`` (a physics verdict where one was
  computed, else NULL). Indexed by (object, hand, epsilon) for "the best grasps of this object".
- ``failures``: jobs that could not be built (a mesh that does not load, an exception in the
  task), with the reason; a rerun skips them as it skips finished objects.

The file is in WAL mode and every object lands in one transaction (``BEGIN IMMEDIATE`` ...
``COMMIT``): a build killed at any moment leaves every committed object complete and nothing of
the one in flight. Opening checks the header, the application id, the schema version (a newer or
older one is refused, there are no migrations yet) and ``PRAGMA quick_check``; a file that fails any
of these is an :class:`~graspplan.errors.InputError` naming it, and so is any SQLite error while
reading it later (a corruption the check did not reach).
"""

from __future__ import annotations

import json
import logging
import os
import sqlite3
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from graspplan.errors import InputError
from graspplan.grasps.grasp_set import QUALITY_FIELDS, GraspSet
from graspplan.grasps.hypotheses import SOURCES

log = logging.getLogger(__name__)

SCHEMA_VERSION = 1
APPLICATION_ID = 0x47504442  # "GPDB"
_SQLITE_MAGIC = b"SQLite format 3\x00"

_SCHEMA = """
CREATE TABLE schema_version (version INTEGER NOT NULL);
CREATE TABLE objects (
    id INTEGER PRIMARY KEY,
    mesh_sha256 TEXT NOT NULL UNIQUE,
    source TEXT NOT NULL,
    scale REAL NOT NULL,
    n_vertices INTEGER NOT NULL,
    n_faces INTEGER NOT NULL,
    extent_1 REAL NOT NULL,
    extent_2 REAL NOT NULL,
    extent_3 REAL NOT NULL,
    volume REAL NOT NULL,
    com_x REAL NOT NULL,
    com_y REAL NOT NULL,
    com_z REAL NOT NULL,
    inertia BLOB NOT NULL,
    T_obj_principal BLOB NOT NULL,
    descriptor BLOB NOT NULL,
    descriptor_version INTEGER NOT NULL
);
CREATE TABLE grasp_sets (
    id INTEGER PRIMARY KEY,
    job_key TEXT NOT NULL UNIQUE,
    object_id INTEGER NOT NULL REFERENCES objects(id),
    hand TEXT NOT NULL,
    hand_name TEXT NOT NULL,
    params TEXT NOT NULL,
    contact_model TEXT NOT NULL,
    friction REAL NOT NULL,
    torsional_friction REAL NOT NULL,
    torque_scale REAL NOT NULL,
    T_palm_tcp BLOB NOT NULL,
    preshape_names TEXT NOT NULL,
    link_names TEXT NOT NULL,
    n_actuated INTEGER NOT NULL,
    n_hypotheses INTEGER NOT NULL,
    n_grasps INTEGER NOT NULL,
    rejections TEXT NOT NULL,
    reason TEXT NOT NULL,
    build_s REAL NOT NULL,
    worker TEXT NOT NULL,
    created TEXT NOT NULL
);
CREATE INDEX grasp_sets_by_hand ON grasp_sets(hand, object_id);
CREATE TABLE grasps (
    id INTEGER PRIMARY KEY,
    set_id INTEGER NOT NULL REFERENCES grasp_sets(id),
    object_id INTEGER NOT NULL REFERENCES objects(id),
    hand TEXT NOT NULL,
    T_obj_palm BLOB NOT NULL,
    preshape TEXT NOT NULL,
    u BLOB NOT NULL,
    approach BLOB NOT NULL,
    roll REAL NOT NULL,
    standoff REAL NOT NULL,
    source TEXT NOT NULL,
    hypothesis_index INTEGER NOT NULL,
    contacts BLOB NOT NULL,
    contact_links TEXT NOT NULL,
    force_closure INTEGER NOT NULL,
    epsilon_l1 REAL NOT NULL,
    volume REAL NOT NULL,
    min_singular_value REAL NOT NULL,
    isotropy REAL NOT NULL,
    physics TEXT
);
CREATE INDEX grasps_by_object ON grasps(object_id, hand, epsilon_l1 DESC);
CREATE TABLE failures (
    job_key TEXT PRIMARY KEY,
    source TEXT NOT NULL,
    hand TEXT NOT NULL,
    reason TEXT NOT NULL,
    created TEXT NOT NULL
);
"""


@dataclass(frozen=True)
class ObjectRecord:
    """What the database stores about an object (its ``objects`` row).

    Attributes:
        mesh_sha256: content hash of the scaled mesh (vertices and faces).
        source: pool entry id (e.g. "random_urdfs/042") or mesh file path.
        scale: the scale applied to the source mesh.
        n_vertices, n_faces: mesh size.
        extents: (3,) principal extents [m], descending.
        volume: [m^3]; center_of_mass: (3,) object frame [m]; inertia: (3, 3) inertia tensor about
            the centre of mass per unit density [m^5].
        T_obj_principal: (4, 4) principal frame in the object frame.
        descriptor: (DESCRIPTOR_LENGTH,) the shape descriptor vector.
        descriptor_version: the descriptor's version (vectors of two versions never compare).
    """

    mesh_sha256: str
    source: str
    scale: float
    n_vertices: int
    n_faces: int
    extents: np.ndarray
    volume: float
    center_of_mass: np.ndarray
    inertia: np.ndarray
    T_obj_principal: np.ndarray
    descriptor: np.ndarray
    descriptor_version: int


@dataclass(frozen=True)
class StoredObject:
    """An ``objects`` row read back: its row id and its record."""

    id: int
    record: ObjectRecord


@dataclass(frozen=True)
class SetInfo:
    """How a grasp set was made (the ``grasp_sets`` columns besides the grasp data)."""

    job_key: str
    hand: str
    build_s: float
    worker: str


@dataclass(frozen=True)
class StoreCounts:
    """Row counts: objects, grasp sets and grasps per hand, failures."""

    objects: int
    grasp_sets: dict[str, int]
    grasps: dict[str, int]
    failures: int


def _blob(array) -> bytes:
    return np.ascontiguousarray(array, dtype="<f8").tobytes()


def _array(blob: bytes, shape: tuple[int, ...]) -> np.ndarray:
    return np.frombuffer(blob, dtype="<f8").reshape(shape).astype(float)


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


class GraspStore:
    """An open grasp database file.

    Args:
        path: the .db file.
        create: create it (with the schema) if it does not exist or is empty; else it must exist.
        readonly: open for reading only (queries).

    Raises:
        InputError: missing file (without ``create``), not an SQLite file, a foreign SQLite
            database, another schema version, a corrupted file.
    """

    def __init__(self, path: str | os.PathLike, *, create: bool = False, readonly: bool = False):
        self.path = Path(path)
        if create and not self.path.exists():
            self.path.parent.mkdir(parents=True, exist_ok=True)
        elif not (create and self.path.is_file() and self.path.stat().st_size == 0):
            self._check_header()
        uri = f"file:{self.path.resolve()}?mode={'ro' if readonly else 'rwc'}"
        try:
            self._conn = sqlite3.connect(uri, uri=True, isolation_level=None, check_same_thread=False)
        except sqlite3.Error as exc:
            raise InputError(f"cannot open the grasp database ({exc})", source=self.path) from None
        try:
            if create and self._is_blank():
                self._create()
            else:
                self._check_schema()
            self._conn.execute("PRAGMA foreign_keys = ON")
        except BaseException:
            self._conn.close()
            raise

    # -- opening ------------------------------------------------------------------------------

    def _check_header(self) -> None:
        if not self.path.is_file():
            what = "no such file" if not self.path.exists() else "not a file"
            raise InputError(f"{what} (expected a grasp database made by graspplan db build)", source=self.path)
        with self.path.open("rb") as stream:
            head = stream.read(len(_SQLITE_MAGIC))
        if head != _SQLITE_MAGIC:
            raise InputError("not a grasp database: not an SQLite file", source=self.path)

    def _is_blank(self) -> bool:
        """True for a file without any table (new, or left by a build killed while creating it)."""
        try:
            return self._conn.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()[0] == 0
        except sqlite3.Error as exc:
            raise self._error(exc) from None

    def _create(self) -> None:
        try:
            self._conn.execute("PRAGMA journal_mode = WAL")  # not allowed inside a transaction
            self._conn.executescript(f"BEGIN IMMEDIATE; {_SCHEMA} INSERT INTO schema_version (version) VALUES "
                                     f"({SCHEMA_VERSION}); PRAGMA application_id = {APPLICATION_ID}; COMMIT;")
        except sqlite3.Error as exc:
            raise self._error(exc) from None
        log.info("created grasp database %s (schema %d)", self.path, SCHEMA_VERSION)

    def _check_schema(self) -> None:
        try:
            app_id = self._conn.execute("PRAGMA application_id").fetchone()[0]
            if app_id != APPLICATION_ID:
                raise InputError(f"not a grasp database: a foreign SQLite database (application id {app_id:#x}, "
                                 f"expected {APPLICATION_ID:#x})", source=self.path)
            row = self._conn.execute("SELECT version FROM schema_version").fetchone()
            if row is None:
                raise InputError("not a grasp database: no schema version", source=self.path)
            version = int(row[0])
            if version > SCHEMA_VERSION:
                raise InputError(f"grasp database schema version {version} is newer than this graspplan's "
                                 f"({SCHEMA_VERSION}); use a newer graspplan", source=self.path)
            if version < SCHEMA_VERSION:
                raise InputError(f"grasp database schema version {version} is older than this graspplan's "
                                 f"({SCHEMA_VERSION}); rebuild it with graspplan db build", source=self.path)
            check = self._conn.execute("PRAGMA quick_check").fetchone()[0]
            if check != "ok":
                raise InputError(f"corrupted grasp database ({check})", source=self.path)
        except sqlite3.Error as exc:
            raise self._error(exc) from None

    def _error(self, exc: sqlite3.Error) -> InputError:
        return InputError(f"corrupted or unreadable grasp database ({exc})", source=self.path)

    @contextmanager
    def _reading(self) -> Iterator[sqlite3.Connection]:
        try:
            yield self._conn
        except sqlite3.Error as exc:
            raise self._error(exc) from None

    @contextmanager
    def _write(self) -> Iterator[sqlite3.Connection]:
        """One transaction: committed if the block succeeds, rolled back otherwise."""
        try:
            self._conn.execute("BEGIN IMMEDIATE")
        except sqlite3.Error as exc:
            raise self._error(exc) from None
        try:
            yield self._conn
        except BaseException:
            self._conn.execute("ROLLBACK")
            raise
        try:
            self._conn.execute("COMMIT")
        except sqlite3.Error as exc:
            raise self._error(exc) from None

    def close(self) -> None:
        self._conn.close()

    def __enter__(self) -> GraspStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- writing (the build's one writer) ------------------------------------------------------

    def add_grasp_set(self, record: ObjectRecord, grasp_set: GraspSet, info: SetInfo) -> int:
        """Store an object (if new), its grasp set for ``info.hand`` and every grasp, in one
        transaction; returns the grasp set's row id. A job key already stored is an error."""
        g = grasp_set
        try:
            with self._write() as conn:
                object_id = self._object_id(conn, record)
                cursor = conn.execute(
                    "INSERT INTO grasp_sets (job_key, object_id, hand, hand_name, params, contact_model, friction, "
                    "torsional_friction, torque_scale, T_palm_tcp, preshape_names, link_names, n_actuated, "
                    "n_hypotheses, n_grasps, rejections, reason, build_s, worker, created) "
                    "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    (info.job_key, object_id, info.hand, g.hand_name, json.dumps(g.params, sort_keys=True),
                     g.contact_model, g.friction, g.torsional_friction, g.torque_scale, _blob(g.T_palm_tcp),
                     json.dumps(list(g.preshape_names)), json.dumps(list(g.link_names)), int(g.u.shape[1]),
                     g.n_hypotheses, len(g),
                     json.dumps(dict(g.rejections), sort_keys=True), g.reason, info.build_s, info.worker, _now()))
                set_id = int(cursor.lastrowid)
                conn.executemany(
                    "INSERT INTO grasps (set_id, object_id, hand, T_obj_palm, preshape, u, approach, roll, standoff, "
                    "source, hypothesis_index, contacts, contact_links, force_closure, epsilon_l1, volume, "
                    "min_singular_value, isotropy, physics) "
                    "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, NULL)",
                    self._grasp_rows(set_id, object_id, info.hand, g))
        except sqlite3.Error as exc:
            raise self._error(exc) from None
        return set_id

    @staticmethod
    def _object_id(conn: sqlite3.Connection, r: ObjectRecord) -> int:
        row = conn.execute("SELECT id FROM objects WHERE mesh_sha256 = ?", (r.mesh_sha256,)).fetchone()
        if row is not None:
            return int(row[0])
        cursor = conn.execute(
            "INSERT INTO objects (mesh_sha256, source, scale, n_vertices, n_faces, extent_1, extent_2, extent_3, "
            "volume, com_x, com_y, com_z, inertia, T_obj_principal, descriptor, descriptor_version) "
            "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (r.mesh_sha256, r.source, float(r.scale), int(r.n_vertices), int(r.n_faces),
             *(float(e) for e in r.extents), float(r.volume), *(float(c) for c in r.center_of_mass),
             _blob(r.inertia), _blob(r.T_obj_principal), _blob(r.descriptor), int(r.descriptor_version)))
        return int(cursor.lastrowid)

    @staticmethod
    def _grasp_rows(set_id: int, object_id: int, hand: str, g: GraspSet) -> Iterable[tuple]:
        for i in range(len(g)):
            p, n, link = g.contacts_of(i)
            yield (set_id, object_id, hand, _blob(g.T_obj_palm[i]), g.preshape_names[g.preshape[i]], _blob(g.u[i]),
                   _blob(g.approach_obj[i]), float(g.roll[i]), float(g.standoff[i]), SOURCES[g.source[i]],
                   int(g.hypothesis_index[i]), _blob(np.hstack([p, n])),
                   json.dumps([g.link_names[k] for k in link]), int(g.force_closure[i]),
                   *(float(getattr(g, name)[i]) for name in QUALITY_FIELDS))

    def add_failure(self, job_key: str, source: str, hand: str, reason: str) -> None:
        """Record a job that could not be built (one transaction)."""
        try:
            with self._write() as conn:
                conn.execute("INSERT OR REPLACE INTO failures (job_key, source, hand, reason, created) "
                             "VALUES (?, ?, ?, ?, ?)", (job_key, source, hand, reason, _now()))
        except sqlite3.Error as exc:
            raise self._error(exc) from None

    # -- reading ------------------------------------------------------------------------------

    def done_jobs(self) -> set[str]:
        """Job keys already built or recorded as failed."""
        with self._reading() as conn:
            rows = conn.execute("SELECT job_key FROM grasp_sets UNION SELECT job_key FROM failures").fetchall()
        return {r[0] for r in rows}

    def hands(self) -> tuple[str, ...]:
        """The hands (robot names) with at least one grasp set, sorted."""
        with self._reading() as conn:
            return tuple(r[0] for r in conn.execute("SELECT DISTINCT hand FROM grasp_sets ORDER BY hand"))

    def counts(self) -> StoreCounts:
        with self._reading() as conn:
            objects = conn.execute("SELECT COUNT(*) FROM objects").fetchone()[0]
            sets = dict(conn.execute("SELECT hand, COUNT(*) FROM grasp_sets GROUP BY hand").fetchall())
            grasps = dict(conn.execute("SELECT hand, SUM(n_grasps) FROM grasp_sets GROUP BY hand").fetchall())
            failures = conn.execute("SELECT COUNT(*) FROM failures").fetchone()[0]
        return StoreCounts(int(objects), sets, {k: int(v) for k, v in grasps.items()}, int(failures))

    def failures(self) -> list[tuple[str, str, str]]:
        """(source, hand, reason) of every failed job, by source."""
        with self._reading() as conn:
            return [tuple(r) for r in conn.execute("SELECT source, hand, reason FROM failures ORDER BY source, hand")]

    def searchable(self, hand: str, descriptor_version: int) -> tuple[np.ndarray, np.ndarray]:
        """(object ids (n,), descriptor vectors (n, d)) of the objects with at least one grasp for
        ``hand``, by object id."""
        with self._reading() as conn:
            rows = conn.execute(
                "SELECT o.id, o.descriptor FROM objects o WHERE o.descriptor_version = ? AND EXISTS "
                "(SELECT 1 FROM grasp_sets s WHERE s.object_id = o.id AND s.hand = ? AND s.n_grasps > 0) "
                "ORDER BY o.id", (descriptor_version, hand)).fetchall()
        if not rows:
            return np.zeros(0, dtype=np.int64), np.zeros((0, 0))
        ids = np.array([r[0] for r in rows], dtype=np.int64)
        return ids, np.stack([np.frombuffer(r[1], dtype="<f8") for r in rows]).astype(float)

    def object(self, object_id: int) -> StoredObject:
        with self._reading() as conn:
            r = conn.execute(
                "SELECT mesh_sha256, source, scale, n_vertices, n_faces, extent_1, extent_2, extent_3, volume, "
                "com_x, com_y, com_z, inertia, T_obj_principal, descriptor, descriptor_version FROM objects "
                "WHERE id = ?", (int(object_id),)).fetchone()
        if r is None:
            raise InputError(f"no object with id {object_id}", source=self.path)
        return StoredObject(int(object_id), ObjectRecord(
            mesh_sha256=r[0], source=r[1], scale=float(r[2]), n_vertices=int(r[3]), n_faces=int(r[4]),
            extents=np.array(r[5:8], float), volume=float(r[8]), center_of_mass=np.array(r[9:12], float),
            inertia=_array(r[12], (3, 3)), T_obj_principal=_array(r[13], (4, 4)),
            descriptor=np.frombuffer(r[14], dtype="<f8").astype(float), descriptor_version=int(r[15])))

    def objects_by_source(self) -> dict[str, list[int]]:
        """Object row ids per source (a source appears once per scale it was built at)."""
        with self._reading() as conn:
            out: dict[str, list[int]] = {}
            for object_id, source in conn.execute("SELECT id, source FROM objects ORDER BY id"):
                out.setdefault(source, []).append(int(object_id))
        return out

    def grasp_sets(self) -> list[tuple[int, str, str]]:
        """(object row id, object source, hand) of every grasp set, in the order they were stored."""
        with self._reading() as conn:
            return [(int(i), source, hand) for i, source, hand in conn.execute(
                "SELECT s.object_id, o.source, s.hand FROM grasp_sets s JOIN objects o ON o.id = s.object_id "
                "ORDER BY s.id")]

    def best_grasps(self, object_id: int, hand: str, limit: int | None = None) -> GraspSet:
        """The grasps of object ``object_id`` by ``hand``, highest epsilon_l1 first (ties by row), at
        most ``limit``; as a :class:`GraspSet` in the object frame (its set's metadata; for an object
        with several sets of that hand, the first set's metadata describes them all)."""
        with self._reading() as conn:
            meta = conn.execute(
                "SELECT hand_name, params, contact_model, friction, torsional_friction, torque_scale, T_palm_tcp, "
                "preshape_names, link_names, n_hypotheses, rejections, reason, job_key, hand, n_actuated FROM grasp_sets "
                "WHERE object_id = ? AND hand = ? ORDER BY id LIMIT 1", (int(object_id), hand)).fetchone()
            if meta is None:
                raise InputError(f"object {object_id} has no grasps for hand {hand!r}", source=self.path)
            rows = conn.execute(
                "SELECT T_obj_palm, preshape, u, approach, roll, standoff, source, hypothesis_index, contacts, "
                "contact_links, force_closure, epsilon_l1, volume, min_singular_value, isotropy FROM grasps "
                "WHERE object_id = ? AND hand = ? ORDER BY epsilon_l1 DESC, id LIMIT ?",
                (int(object_id), hand, -1 if limit is None else int(limit))).fetchall()
            com = conn.execute("SELECT com_x, com_y, com_z FROM objects WHERE id = ?", (int(object_id),)).fetchone()
        return _grasp_set(meta, rows, np.array(com, float))


def _grasp_set(meta: tuple, rows: list[tuple], center_of_mass: np.ndarray) -> GraspSet:
    preshape_names = tuple(json.loads(meta[7]))
    link_names = tuple(json.loads(meta[8]))
    contacts = [_array(r[8], (-1, 6)) for r in rows]
    links = [[link_names.index(name) for name in json.loads(r[9])] for r in rows]
    counts = np.array([len(c) for c in contacts], dtype=np.int64)
    n = len(rows)
    stacked = np.concatenate(contacts) if n else np.zeros((0, 6))
    return GraspSet(
        hand_name=meta[0], robot_name=meta[13], T_palm_tcp=_array(meta[6], (4, 4)), preshape_names=preshape_names,
        link_names=link_names, contact_model=meta[2], friction=float(meta[3]), torsional_friction=float(meta[4]),
        center_of_mass=center_of_mass, torque_scale=float(meta[5]), key=meta[12], params=json.loads(meta[1]),
        n_hypotheses=int(meta[9]), rejections=tuple(sorted(json.loads(meta[10]).items())), reason=meta[11],
        T_obj_palm=np.array([_array(r[0], (4, 4)) for r in rows]).reshape(-1, 4, 4),
        u=np.array([_array(r[2], (-1,)) for r in rows]).reshape(n, int(meta[14])),
        preshape=np.array([preshape_names.index(r[1]) for r in rows], dtype=np.int64),
        approach_obj=np.array([_array(r[3], (3,)) for r in rows]).reshape(-1, 3),
        roll=np.array([r[4] for r in rows], float), standoff=np.array([r[5] for r in rows], float),
        source=np.array([SOURCES.index(r[6]) for r in rows], dtype=np.int64),
        hypothesis_index=np.array([r[7] for r in rows], dtype=np.int64),
        force_closure=np.array([bool(r[10]) for r in rows], dtype=bool),
        epsilon_l1=np.array([r[11] for r in rows], float), volume=np.array([r[12] for r in rows], float),
        min_singular_value=np.array([r[13] for r in rows], float), isotropy=np.array([r[14] for r in rows], float),
        contact_offsets=np.concatenate([[0], np.cumsum(counts)]).astype(np.int64),
        contact_p_obj=stacked[:, :3].copy(), contact_n_obj=stacked[:, 3:].copy(),
        contact_link=np.array([k for ks in links for k in ks], dtype=np.int64),
    )
