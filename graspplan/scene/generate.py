"""Scene families generated from a seed: tabletop, shelf, bin and wall, from the object pools.

:func:`generate_scene` makes one scene of a family for a robot, drawing its objects from one split
of the pools (:mod:`graspplan.scene.pools`; the caller names the split, objects of the other are
never drawn); :meth:`GeneratedScene.to_yaml` is an ordinary scene file (the schema of
:mod:`graspplan.scene.schema`) that a user can open and edit. The same family, seed, split and
robot always give the same scene.

Families (lengths in metres; the robot's base at the origin, a table top at z = 0 where there is
a table):

- ``tabletop``: a target and 3 to 8 other objects on a table, the others within 25 cm of it.
- ``shelf``: a compartment (boards and walls) 18 to 35 cm high, 25 to 40 cm deep and 35 to 60 cm
  wide, its floor 5 to 45 cm high, its open side 35 to 50 cm from the base and turned up to 0.3 rad
  from facing it; the target and 0 to 3 neighbours on its floor.
- ``bin``: a bin on the table (walls 6 to 15 cm, inside 16 to 32 cm square, 1 cm thick) with the
  target and 0 to 5 others on its floor.
- ``wall``: the target 3 to 8 cm from a wall (2 cm thick, 30 to 60 cm long, 20 to 40 cm high) or a
  larger box (15 to 30 cm sides) on the table, and 0 to 2 other objects.

Every object from the pools is:

- graspable in principle by the hand under test: scaled so that its smallest width across a
  horizontal axis, as it rests, is a fraction (``WIDTH_FRACTION``) of the widest aperture of the
  hand's pre-shapes (:func:`graspplan.robot.aperture.widest_aperture`), at least
  ``MIN_HEIGHT_FRACTION`` of that aperture tall (and ``MIN_HEIGHT_M``), and at most
  ``MAX_EXTENT_M`` long. (Generator version 1 drew 35-75% of the aperture and 3 cm tall: on the
  development split the oracle then found no plan for 6 of 6 tabletop scenes with the three-finger
  hand, whose fingers could not close on such small, low objects above the table.);
- resting in a stable pose: a mesh in one of trimesh's stable poses whose centre of mass lies
  inside its support polygon by at least a ``MIN_TIP_ANGLE_RAD`` tipping angle; a box on a face,
  a cylinder upright or on its side, a capsule on its side, a sphere as it is; then a random yaw;
  its lowest point ``RESTING_CLEARANCE_M`` above its support (see there);
- apart from everything: at least ``MIN_GAP_M`` from every other object, board and wall, and from
  the robot in its start configuration with any pre-shape; only its support is nearer;
- reachable: its centre within the arm's sampled reach (less ``REACH_MARGIN_M``) and inverse
  kinematics placing the tcp there from above or from the side.

Static structure (table, boards, walls) only touches (boards and walls share faces, never volume).
The target gets a mass from its volume (``DENSITY_KG_M3``, within ``MASS_RANGE_KG``), a friction
coefficient in ``FRICTION_RANGE`` and the soft-pad torsional friction of the shipped scenes; the
other objects are static obstacles, as in the shipped scenes.
"""

from __future__ import annotations

import functools
import logging
import math
from dataclasses import dataclass, field
from typing import Any

import fcl
import numpy as np
import trimesh
import yaml
from scipy.spatial import ConvexHull

from graspplan.errors import InputError, KinematicsError, SceneError
from graspplan.robot.geometry import LinkShape, fcl_geometry, fcl_transform, primitive_mesh
from graspplan.scene.geometry import MESH_COLLISION_MARGIN_M, distance, fcl_object_geometry
from graspplan.scene.objects import Primitive, SceneObject, build_object
from graspplan.scene.shapes import enclosing_sphere
from graspplan.scene.pools import SPLITS, PoolEntry, check_split, get_entry, pool_entries
from graspplan.scene.schema import ObjectSpec, SceneSpec
from graspplan.schema import parse_model

log = logging.getLogger(__name__)

FAMILIES = ("tabletop", "shelf", "bin", "wall")
# Written into each scene file's header; raise it when the same seed changes meaning. 3: every pool
# object rests RESTING_CLEARANCE_M above its support (version 2 rested it on the support exactly).
GENERATOR_VERSION = 3

WIDTH_FRACTION = (0.5, 0.85)  # graspable width / the hand's widest aperture
MIN_WIDTH_M = 0.02  # no object is narrower than this (a finger must find something to hold)
MIN_HEIGHT_FRACTION = 0.5  # of the aperture: fingers as long as the hand is wide close above the support
MIN_HEIGHT_M = 0.03  # and never lower than the shipped tabletop's block
MAX_EXTENT_M = 0.25
MIN_GAP_M = 0.005
# Every pool object's lowest point is this far above its support [m]. pybullet simulates a mesh as
# convex hulls grown by its 1 mm collision margin (MESH_COLLISION_MARGIN_M; primitives exactly), so
# a mesh resting exactly on its support starts 1 mm inside it there: the physics verdict's "no
# penetration before anything moves" (1 mm tolerance) then read it as 0.9979-1.0010 mm deep, a
# failure whenever the pose's rounding to 1 um lowered it (35 of 160 development scenes,
# panda_gripper, generator version 2), and the first step pushed it up by 1 mm. At 1 mm the grown hulls touch the support; primitives,
# and meshes in MuJoCo (no margin), settle 1 mm; the shipped mug stands 1 mm above its table too.
RESTING_CLEARANCE_M = MESH_COLLISION_MARGIN_M
MIN_TIP_ANGLE_RAD = math.radians(10.0)
REACH_MARGIN_M = 0.15
DENSITY_KG_M3 = 400.0
MASS_RANGE_KG = (0.05, 0.5)
FRICTION_RANGE = (0.5, 0.9)
TORSIONAL_FRICTION_M = 0.005  # soft pads, as in the shipped scenes
# Which pool an object comes from, before the entry is drawn uniformly within it (random shapes
# dominate; the few named meshes or the primitives make up the rest of their split).
POOL_WEIGHTS = {"random_urdfs": 0.7, "named": 0.3, "primitives": 0.3}

TABLE_EXTENTS = (0.8, 1.2, 0.04)
TABLE_CENTRE = (0.65, 0.0, -0.02)
# Where objects may stand on the table (x, y ranges in the world) and where a target may be.
TABLE_REGION = ((0.30, 0.85), (-0.45, 0.45))
TARGET_REGION = ((0.35, 0.70), (-0.30, 0.30))
CLUTTER_RADIUS_M = 0.25

_ROUND = 6  # decimals written to the scene file (1 um, 1 urad)
_PLACEMENT_TRIES = 60
_OBJECT_TRIES = 40
_SCENE_ATTEMPTS = 30


class _Retry(Exception):
    """This attempt at a scene failed (something did not fit); the next one starts afresh."""


@dataclass(frozen=True, eq=False)
class PlacedObject:
    """One object of a generated scene.

    Attributes:
        name: its name in the scene file.
        role: "target", "object" (another pool object) or "structure" (table, boards, walls).
        entry: the pool entry id (None for structure).
        scale: the entry's scale (1 for structure).
        spec: its scene-file mapping (name, geometry, pose, mass, friction).
        obj: the object as a scene loads it (built from ``spec``).
    """

    name: str
    role: str
    entry: str | None
    scale: float
    spec: dict
    obj: SceneObject


@dataclass(frozen=True, eq=False)
class GeneratedScene:
    """A generated scene.

    Attributes:
        family, seed, split: what was asked for.
        robot: the robot name (or spec path) the scene names and its objects were scaled for.
        aperture_m: the hand's widest aperture [m]; aperture_preshape: its pre-shape.
        target: the target; obstacles: structure first, then the other pool objects.
        layout: the family's drawn parameters (e.g. a shelf compartment's height) [m, rad].
    """

    family: str
    seed: int
    split: str
    robot: str
    aperture_m: float
    aperture_preshape: str
    target: PlacedObject
    obstacles: tuple[PlacedObject, ...]
    layout: dict = field(default_factory=dict)

    @property
    def name(self) -> str:
        return scene_name(self.family, self.split, self.seed)

    @property
    def objects(self) -> tuple[PlacedObject, ...]:
        """The target, then the obstacles."""
        return (self.target, *self.obstacles)

    def spec(self) -> dict:
        """The scene-file mapping (validated against the scene schema)."""
        data = {
            "name": self.name,
            "robot": self.robot,
            "base": {"xyz": [0.0, 0.0, 0.0], "rpy": [0.0, 0.0, 0.0]},
            "target": self.target.spec,
            "obstacles": [o.spec for o in self.obstacles],
        }
        parse_model(SceneSpec, data, source=self.name)
        return data

    def to_yaml(self) -> str:
        """The scene file's text: a comment header saying how it was made, then the scene."""
        entries = ", ".join(f"{o.name} = {o.entry} x {o.scale:.5g}" for o in self.objects if o.entry)
        layout = ", ".join(f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}" for k, v in self.layout.items())
        header = [
            f"# Generated by graspplan generate (generator version {GENERATOR_VERSION}): family {self.family}, "
            f"seed {self.seed}, {self.split} split,",
            f"# for {self.robot} (widest pre-shape '{self.aperture_preshape}' holds {self.aperture_m:.3f} m).",
            f"# Layout: {layout}." if layout else "# Layout: a table.",
            f"# Pool entries: {entries}.",
            "# Lengths in m, angles in rad, masses in kg; edit freely (the file is an ordinary scene).",
        ]
        body = yaml.safe_dump(self.spec(), sort_keys=False, default_flow_style=None, width=110)
        return "\n".join(header) + "\n" + body


def scene_name(family: str, split: str, seed: int) -> str:
    """The name (and file stem) of a generated scene, e.g. ``tabletop_development_0007``."""
    return f"{family}_{split}_{seed:04d}"


# -- checking the request -----------------------------------------------------------------------

def check_family(family: str, field: str = "family") -> str:
    if family not in FAMILIES:
        raise InputError(f"unknown family {family!r}; families: {', '.join(FAMILIES)}", field=field)
    return family


def check_seed(seed: Any, field: str = "seed") -> int:
    """``seed`` as an int >= 0 (an int, or a string of digits), else InputError."""
    if isinstance(seed, str) and seed.strip().isdigit():
        seed = int(seed)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"expected an integer >= 0, got {seed!r}", field=field)
    return int(seed)


# -- geometry helpers ---------------------------------------------------------------------------

def _rotation(angle: float, axis) -> np.ndarray:
    """(3, 3) rotation by ``angle`` [rad] about a unit axis (3,)."""
    return trimesh.transformations.rotation_matrix(angle, axis)[:3, :3]


def _rz(angle: float) -> np.ndarray:
    return _rotation(angle, [0.0, 0.0, 1.0])


def _rx(angle: float) -> np.ndarray:
    return _rotation(angle, [1.0, 0.0, 0.0])


def _ry(angle: float) -> np.ndarray:
    return _rotation(angle, [0.0, 1.0, 0.0])


def _pose_spec(T: np.ndarray) -> dict:
    """{"xyz", "rpy"} of a (4, 4) transform, rounded for the file."""
    rpy = trimesh.transformations.euler_from_matrix(T, axes="sxyz")
    return {"xyz": [round(float(v), _ROUND) + 0.0 for v in T[:3, 3]],
            "rpy": [round(float(v), _ROUND) + 0.0 for v in rpy]}


def tip_angle(mesh: trimesh.Trimesh, R: np.ndarray, center_of_mass: np.ndarray) -> float:
    """How far a mesh resting on a horizontal plane, rotated by R (3, 3), must tip before it falls
    [rad]: the angle, seen from the centre of mass (3,), object frame, from the vertical to the
    nearest edge of its support polygon (0 when the centre is outside it or the support is an edge
    or a point)."""
    vertices = np.asarray(mesh.convex_hull.vertices, dtype=float) @ R.T
    com = R @ np.asarray(center_of_mass, dtype=float)
    z_min = vertices[:, 2].min()
    support = vertices[vertices[:, 2] <= z_min + 1e-4 * float(np.ptp(vertices, axis=0).max()), :2]
    if len(support) < 3:
        return 0.0
    try:
        hull = ConvexHull(support)
    except Exception:  # qhull: collinear support (a line contact)
        return 0.0
    # hull.equations: a x + b y + c <= 0 inside, (a, b) unit
    margin = float(np.min(-(hull.equations[:, :2] @ com[:2] + hull.equations[:, 2])))
    if margin <= 0:
        return 0.0
    return math.atan2(margin, com[2] - z_min)


@functools.lru_cache(maxsize=512)
def stable_rotations(entry: PoolEntry) -> tuple[tuple[np.ndarray, float], ...]:
    """The entry's resting orientations as (R_support_obj (3, 3), weight), before a yaw.

    Meshes: trimesh's stable poses with their probabilities, kept when the tipping angle is at
    least MIN_TIP_ANGLE_RAD. Primitives: a box on each pair of faces, a cylinder upright. Spheres,
    capsules and cylinders on their side have none: their support is a point or a line, so they
    roll at the slightest push (pybullet lets a capsule or a cylinder lying still drift by
    centimetres within a second), and a capsule upright topples; the generator never places them
    (they stay in the pool for other uses, such as a grasp database).
    Raises SceneError for a mesh that cannot be loaded (see :meth:`PoolEntry.mesh`).
    """
    if entry.primitive is not None:
        options = {"box": [np.eye(3), _rx(math.pi / 2), _ry(math.pi / 2)], "cylinder": [np.eye(3)]}
        rotations = options.get(entry.primitive.kind, [])
        return tuple((R, 1.0 / len(rotations)) for R in rotations)
    mesh = entry.mesh()
    transforms, probabilities = trimesh.poses.compute_stable_poses(mesh)
    kept = [(np.array(T[:3, :3]), float(p)) for T, p in zip(transforms, probabilities)
            if tip_angle(mesh, T[:3, :3], mesh.center_mass) >= MIN_TIP_ANGLE_RAD]
    total = sum(p for _, p in kept)
    return tuple((R, p / total) for R, p in kept) if total > 0 else ()


@dataclass(frozen=True, eq=False)
class _Body:
    """A placed shape for the gap tests: its fcl object and a bounding sphere (world centre (3,),
    radius [m]) that spares fcl the pairs far apart."""

    fcl_object: fcl.CollisionObject
    centre: np.ndarray
    radius: float

    @classmethod
    def of(cls, obj: SceneObject, T_world_obj: np.ndarray, geometry: fcl.CollisionGeometry | None = None) -> _Body:
        """The body of a scene object placed at T_world_obj (its fcl geometry built unless given)."""
        centre, radius = enclosing_sphere("mesh", (), obj.mesh.vertices)
        geometry = fcl_object_geometry(obj) if geometry is None else geometry
        return cls(fcl.CollisionObject(geometry, fcl_transform(T_world_obj)),
                   T_world_obj[:3, :3] @ centre + T_world_obj[:3, 3], radius)

    @classmethod
    def of_shape(cls, shape: LinkShape, T_world_shape: np.ndarray) -> _Body:
        """The body of a robot collision shape at T_world_shape."""
        centre, radius = enclosing_sphere(shape.kind, shape.params, shape.mesh.vertices)
        return cls(fcl.CollisionObject(fcl_geometry(shape), fcl_transform(T_world_shape)),
                   T_world_shape[:3, :3] @ centre + T_world_shape[:3, 3], radius)

    def apart(self, other: _Body, gap: float) -> bool:
        """Whether the two are at least ``gap`` [m] apart."""
        if float(np.linalg.norm(self.centre - other.centre)) - self.radius - other.radius >= gap:
            return True
        return distance(self.fcl_object, other.fcl_object) >= gap


# -- the robot: aperture, start configurations, reach ---------------------------------------------

class _RobotContext:
    """What placement needs of the robot: its aperture, its shapes at the start configurations and
    a reachability test."""

    def __init__(self, robot_name: str):
        from graspplan.grasps.ranking import reach_model
        from graspplan.robot import load_robot
        from graspplan.robot.aperture import widest_aperture

        self.name = robot_name
        self.robot = load_robot(robot_name)
        self.aperture = widest_aperture(self.robot)
        reach = reach_model(self.robot)
        T = np.asarray(self.robot.T_world_base, dtype=float)
        self.p_shoulder = T[:3, :3] @ reach.p_base_shoulder + T[:3, 3]
        self.reach_m = reach.radius - REACH_MARGIN_M
        self.start_shapes = self._start_shapes()

    def _start_shapes(self) -> list[_Body]:
        """Every robot shape at q_home with each of the hand's pre-shapes."""
        robot = self.robot
        out = []
        for u in robot.hand.preshapes.values():
            q = np.array(robot.q_home, dtype=float)
            q[robot.hand_indices] = robot.hand.expand(u)
            T_links = robot.link_transforms(q)
            out += [_Body.of_shape(s, T_links[s.link_index] @ s.T_link_shape) for s in robot.collision_shapes]
        return out

    def clear_of_start(self, body: _Body) -> bool:
        """Whether the body keeps MIN_GAP_M from the robot at its start, with any pre-shape."""
        return all(body.apart(s, MIN_GAP_M) for s in self.start_shapes)

    def reachable(self, p_world: np.ndarray) -> bool:
        """The point (3,) within the reach radius (less the margin), and IK placing the tcp there
        pointing down or horizontally away from the base (any roll) converging."""
        return reachable(self.robot, p_world, self.p_shoulder, self.reach_m)


def reach_orientations(robot, p_world: np.ndarray) -> list[np.ndarray]:
    """Candidate tcp orientations (3, 3) at p_world (3,): approach (z) straight down, and
    horizontal away from the base, each at four rolls."""
    out = []
    base = np.asarray(robot.T_world_base, dtype=float)[:3, 3]
    horizontal = np.asarray(p_world, dtype=float) - base
    horizontal[2] = 0.0
    horizontal = horizontal / max(float(np.linalg.norm(horizontal)), 1e-9)
    for z in (np.array([0.0, 0.0, -1.0]), horizontal):
        x0 = np.cross(z, [0.0, 0.0, 1.0]) if abs(z[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        x0 = x0 / np.linalg.norm(x0)
        for roll in np.arange(4) * math.pi / 2:
            x = math.cos(roll) * x0 + math.sin(roll) * np.cross(z, x0)
            out.append(np.column_stack([x, np.cross(z, x), z]))
    return out


def reachable(robot, p_world: np.ndarray, p_shoulder: np.ndarray, reach_m: float) -> bool:
    """Whether the arm reaches p_world (3,): within ``reach_m`` of the shoulder, and IK (seeded,
    no collision test) puts the tcp there in one of :func:`reach_orientations`."""
    p_world = np.asarray(p_world, dtype=float)
    if float(np.linalg.norm(p_world - p_shoulder)) > reach_m:
        return False
    rng = np.random.default_rng(0)  # reachability is a property of the point
    for R in reach_orientations(robot, p_world):
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, p_world
        try:
            robot.ik(T, rng=rng, restarts=3)
            return True
        except KinematicsError:
            continue
    return False


# -- objects from the pool -------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class _Candidate:
    """A pool entry drawn at a scale and a resting orientation, not yet placed.

    Attributes:
        entry, scale: the entry and its scale.
        R_support_obj: (3, 3) its orientation on the support, yaw included.
        vertices: (k, 3) hull vertices of the scaled, rotated mesh (object origin at 0) [m].
        depth: how far the object reaches below its origin, exactly (a primitive's own shape, not
            its mesh's facets, so that a cylinder on its side rests on its support without being
            pushed up by it) [m]; height: its full height [m].
        volume: [m^3].
        obj: the scaled object in its own frame (T_world_obj = I), as a scene would build it.
        geometry: its fcl geometry (shared by every placement tried).
    """

    entry: PoolEntry
    scale: float
    R_support_obj: np.ndarray
    vertices: np.ndarray
    depth: float
    height: float
    volume: float
    obj: SceneObject
    geometry: fcl.CollisionGeometry


def primitive_depth(primitive: Primitive, R: np.ndarray) -> float:
    """How far a primitive centred on its origin reaches down (along world -z) when rotated by R
    (3, 3) [m], from its exact shape (not its mesh's facets)."""
    p = primitive.params
    if primitive.kind == "box":
        return 0.5 * float(np.abs(R[2, :]) @ np.asarray(p))
    if primitive.kind == "sphere":
        return p[0]
    axis_z = abs(float(R[2, 2]))  # the axis (object z) against the vertical
    if primitive.kind == "cylinder":
        return p[0] * math.sqrt(max(0.0, 1.0 - axis_z**2)) + 0.5 * p[1] * axis_z
    return p[0] + 0.5 * p[1] * axis_z  # capsule


def scaled_object(entry: PoolEntry, scale: float) -> SceneObject:
    """The entry at ``scale`` as a scene object in its own frame (T_world_obj = I)."""
    if entry.primitive is not None:
        primitive = Primitive(entry.primitive.kind, tuple(scale * p for p in entry.primitive.params))
        mesh, com = primitive_mesh(primitive.kind, primitive.params), np.zeros(3)
    else:
        primitive, mesh = None, entry.mesh().apply_scale(scale)
        com = np.asarray(mesh.center_mass, dtype=float)
    return SceneObject(name=entry.name, mesh=mesh, T_world_obj=np.eye(4), mass=0.0, friction=0.5,
                       torsional_friction=0.0, center_of_mass=com, source=entry.id, primitive=primitive)


class _Draw:
    """Draws pool objects of one split, scaled for the hand."""

    def __init__(self, split: str, aperture_m: float, rng: np.random.Generator, fixed_target: PoolEntry | None):
        self.rng = rng
        self.aperture = aperture_m
        self.fixed_target = fixed_target
        by_pool: dict[str, list[PoolEntry]] = {}
        for e in pool_entries(split):
            by_pool.setdefault(e.pool, []).append(e)
        self.pools = sorted(by_pool)
        weights = np.array([POOL_WEIGHTS[p] for p in self.pools])
        self.weights = weights / weights.sum()
        self.by_pool = by_pool
        lo = max(WIDTH_FRACTION[0], MIN_WIDTH_M / aperture_m)
        self.fraction = (lo, WIDTH_FRACTION[1])
        self.min_height = max(MIN_HEIGHT_M, MIN_HEIGHT_FRACTION * aperture_m)

    def candidate(self, target: bool = False) -> _Candidate:
        for _ in range(_OBJECT_TRIES):
            if target and self.fixed_target is not None:
                entry = self.fixed_target
            else:
                pool = self.pools[int(self.rng.choice(len(self.pools), p=self.weights))]
                entry = self.by_pool[pool][int(self.rng.integers(len(self.by_pool[pool])))]
            try:
                rotations = stable_rotations(entry)
            except SceneError as exc:
                if target and self.fixed_target is not None:
                    raise
                log.debug("pool entry %s skipped: %s", entry.id, exc)
                continue
            if not rotations:
                if target and self.fixed_target is not None:
                    raise SceneError(f"pool entry {entry.id} has no stable resting pose", field="target")
                continue
            k = int(self.rng.choice(len(rotations), p=[w for _, w in rotations]))
            R = _rz(float(self.rng.uniform(0.0, 2.0 * math.pi))) @ rotations[k][0]
            width = float(self.rng.uniform(*self.fraction)) * self.aperture
            scale = entry.scale_for_width(width, R)
            obj = scaled_object(entry, scale)
            vertices = np.asarray(obj.mesh.convex_hull.vertices, dtype=float) @ R.T
            extent = np.ptp(vertices, axis=0)
            depth = -float(vertices[:, 2].min()) if obj.primitive is None else primitive_depth(obj.primitive, R)
            height = float(extent[2]) if obj.primitive is None else 2.0 * depth  # primitives: centred
            if height < self.min_height or extent.max() > MAX_EXTENT_M:
                continue
            return _Candidate(entry, scale, R, vertices, depth, height, float(obj.mesh.volume), obj,
                              fcl_object_geometry(obj))
        raise _Retry("no pool object fitted the hand")


# -- building a scene -----------------------------------------------------------------------------

@dataclass(frozen=True)
class _Support:
    """A horizontal rectangle objects stand on: T_world_support (4, 4) at its centre, z up; half
    sizes (2,) [m]; the structure it belongs to (the one object a resting object may touch)."""

    T_world_support: np.ndarray
    half: np.ndarray
    owner: str


class _Builder:
    """Places structure and pool objects one by one, checking each against all placed before."""

    def __init__(self, family: str, seed: int, split: str, robot: _RobotContext, rng: np.random.Generator,
                 fixed_target: PoolEntry | None):
        self.family, self.seed, self.split = family, seed, split
        self.robot, self.rng = robot, rng
        self.draw = _Draw(split, robot.aperture.width_m, rng, fixed_target)
        self.placed: list[tuple[PlacedObject, _Body]] = []
        self.layout: dict = {}
        self.counts: dict[str, int] = {}

    # structure
    def box(self, name: str, extents, T_world_box: np.ndarray) -> PlacedObject:
        spec = {"name": name, "primitive": {"type": "box", "extents": [round(float(e), _ROUND) for e in extents]},
                "pose": _pose_spec(T_world_box)}
        placed = self._placed(name, "structure", None, 1.0, spec)
        self.placed.append((placed, _Body.of(placed.obj, placed.obj.T_world_obj)))
        return placed

    def table(self) -> _Support:
        T = np.eye(4)
        T[:3, 3] = TABLE_CENTRE
        self.box("table", TABLE_EXTENTS, T)
        T_top = np.eye(4)
        T_top[:3, 3] = (TABLE_CENTRE[0], TABLE_CENTRE[1], TABLE_CENTRE[2] + TABLE_EXTENTS[2] / 2)
        return _Support(T_top, np.array(TABLE_EXTENTS[:2]) / 2, "table")

    def structure_clear_of_robot(self) -> None:
        """_Retry unless every structure but the table keeps clear of the robot's start."""
        for placed, body in self.placed:
            if placed.role == "structure" and placed.name != "table" and not self.robot.clear_of_start(body):
                raise _Retry(f"{placed.name} is in the robot's way at the start")

    def _placed(self, name: str, role: str, entry: str | None, scale: float, spec: dict) -> PlacedObject:
        model = parse_model(ObjectSpec, spec, source=name)
        return PlacedObject(name, role, entry, scale, spec, build_object(model, source=name))

    def _name(self, entry: PoolEntry) -> str:
        """The entry's short name; a repeat gets _2, _3, ..."""
        k = self.counts.get(entry.name, 0) + 1
        self.counts[entry.name] = k
        return entry.name if k == 1 else f"{entry.name}_{k}"

    # pool objects
    def place(self, support: _Support, role: str, region=None, fits=None) -> PlacedObject:
        """Draw and place a pool object on ``support`` (in ``region``: a function (rng) -> xy in
        the support frame, default anywhere on it); ``fits(candidate, T_world_obj)`` may refuse a
        pose. Raises _Retry when nothing fits."""
        for _ in range(_OBJECT_TRIES):
            candidate = self.draw.candidate(target=role == "target")
            for _ in range(_PLACEMENT_TRIES):
                xy = self.rng.uniform(-support.half, support.half) if region is None else region(self.rng)
                placed = self._try(candidate, support, np.asarray(xy, dtype=float), role, fits)
                if placed is not None:
                    return placed
        raise _Retry(f"no {role} fitted on {support.owner}")

    def _try(self, c: _Candidate, support: _Support, xy: np.ndarray, role: str, fits,
             accept=None) -> PlacedObject | None:
        """Place candidate c at xy (2,) on the support if it fits: within the support, passing
        ``fits(c, T_world_obj)``, apart from everything placed (but its support), clear of the
        robot's start, passing ``accept(fcl object)``, and reachable; None otherwise. The cheap
        tests come first."""
        footprint = c.vertices[:, :2] + xy
        if np.any(np.abs(footprint) > support.half - MIN_GAP_M):
            return None
        T_support_obj = np.eye(4)
        T_support_obj[:3, :3] = c.R_support_obj
        T_support_obj[:3, 3] = (xy[0], xy[1], c.depth + RESTING_CLEARANCE_M)
        T_world_obj = support.T_world_support @ T_support_obj
        if fits is not None and not fits(c, T_world_obj):
            return None
        centre = T_world_obj[:3, :3] @ c.obj.center_of_mass + T_world_obj[:3, 3]
        if float(np.linalg.norm(centre - self.robot.p_shoulder)) > self.robot.reach_m:
            return None
        body = _Body.of(c.obj, T_world_obj, c.geometry)
        if not all(placed.name == support.owner or body.apart(other, MIN_GAP_M) for placed, other in self.placed):
            return None
        if not self.robot.clear_of_start(body):
            return None
        if accept is not None and not accept(body):
            return None
        if not self.robot.reachable(centre):
            return None
        name = self._name(c.entry)
        spec = {"name": name, **c.entry.geometry(c.scale), "pose": _pose_spec(T_world_obj)}
        if role == "target":
            spec["mass"] = round(float(np.clip(DENSITY_KG_M3 * c.volume, *MASS_RANGE_KG)), 4)
            spec["friction"] = round(float(self.rng.uniform(*FRICTION_RANGE)), 3)
            spec["torsional_friction"] = TORSIONAL_FRICTION_M
        placed = self._placed(name, role, c.entry.id, c.scale, spec)
        self.placed.append((placed, _Body.of(placed.obj, placed.obj.T_world_obj)))
        return placed

    def scene(self) -> GeneratedScene:
        objects = [p for p, _ in self.placed]
        target = next(p for p in objects if p.role == "target")
        obstacles = tuple(p for p in objects if p.role == "structure") + tuple(p for p in objects if p.role == "object")
        return GeneratedScene(self.family, self.seed, self.split, self.robot.name, self.robot.aperture.width_m,
                              self.robot.aperture.preshape, target, obstacles, dict(self.layout))


def _world_region(support: _Support, x_range, y_range):
    """A sampler of support-frame points (2,) whose world x, y lie in the given ranges."""
    T_support_world = np.linalg.inv(support.T_world_support)

    def sample(rng: np.random.Generator) -> np.ndarray:
        p = np.array([rng.uniform(*x_range), rng.uniform(*y_range), support.T_world_support[2, 3], 1.0])
        return (T_support_world @ p)[:2]

    return sample


def _near(support: _Support, centre_world: np.ndarray, radius: float):
    """A sampler of support-frame points within ``radius`` of a world point (horizontally)."""
    T_support_world = np.linalg.inv(support.T_world_support)
    c = (T_support_world @ np.array([centre_world[0], centre_world[1], support.T_world_support[2, 3], 1.0]))[:2]

    def sample(rng: np.random.Generator) -> np.ndarray:
        r, a = radius * math.sqrt(rng.uniform()), rng.uniform(0.0, 2.0 * math.pi)
        return c + r * np.array([math.cos(a), math.sin(a)])

    return sample


def _tabletop(b: _Builder) -> None:
    table = b.table()
    target = b.place(table, "target", _world_region(table, *TARGET_REGION))
    n = int(b.rng.integers(3, 9))
    b.layout["others"] = n
    p = target.obj.T_world_obj[:3, 3]
    for _ in range(n):
        b.place(table, "object", _near(table, p, CLUTTER_RADIUS_M), fits=_within_table)


def _within_table(c: _Candidate, T_world_obj: np.ndarray) -> bool:
    p = T_world_obj[:3, 3]
    (x0, x1), (y0, y1) = TABLE_REGION
    return x0 <= p[0] <= x1 and y0 <= p[1] <= y1


def _shelf(b: _Builder) -> None:
    rng = b.rng
    height, depth, width = rng.uniform(0.18, 0.35), rng.uniform(0.25, 0.40), rng.uniform(0.35, 0.60)
    floor_z, front_m = rng.uniform(0.05, 0.45), rng.uniform(0.35, 0.50)
    bearing, turn = rng.uniform(-0.5, 0.5), rng.uniform(-0.3, 0.3)
    yaw = bearing + turn
    t = 0.02
    b.layout.update(height=height, depth=depth, width=width, floor_z=floor_z, front=front_m, bearing=bearing, yaw=yaw)
    # compartment frame: origin at the floor's top centre, x into the shelf (the open side at -x)
    T_world_shelf = np.eye(4)
    T_world_shelf[:3, :3] = _rz(yaw)
    T_world_shelf[:3, 3] = (front_m * np.array([math.cos(bearing), math.sin(bearing), 0.0])
                            + depth / 2 * np.array([math.cos(yaw), math.sin(yaw), 0.0]) + [0.0, 0.0, floor_z])

    def at(x, y, z) -> np.ndarray:
        T = np.eye(4)
        T[:3, 3] = (x, y, z)
        return T_world_shelf @ T

    b.box("shelf_floor", (depth, width, t), at(0.0, 0.0, -t / 2))
    b.box("shelf_top", (depth, width, t), at(0.0, 0.0, height + t / 2))
    b.box("shelf_left", (depth, t, height + 2 * t), at(0.0, width / 2 + t / 2, height / 2))
    b.box("shelf_right", (depth, t, height + 2 * t), at(0.0, -width / 2 - t / 2, height / 2))
    b.box("shelf_back", (t, width + 2 * t, height + 2 * t), at(depth / 2 + t / 2, 0.0, height / 2))
    b.structure_clear_of_robot()
    floor = _Support(T_world_shelf, np.array([depth / 2, width / 2]), "shelf_floor")
    fits = _below(floor_z + height - 0.03)
    b.place(floor, "target", fits=fits)
    n = int(rng.integers(0, 4))
    b.layout["others"] = n
    for _ in range(n):
        b.place(floor, "object", fits=fits)


def _below(z_max: float):
    """A pose filter: the object's top at most z_max [m] (under a shelf's ceiling, with room)."""
    def fits(c: _Candidate, T_world_obj: np.ndarray) -> bool:
        return T_world_obj[2, 3] + c.height - c.depth <= z_max
    return fits


def _bin(b: _Builder) -> None:
    rng = b.rng
    table = b.table()
    wall_h, size_x, size_y = rng.uniform(0.06, 0.15), rng.uniform(0.16, 0.32), rng.uniform(0.16, 0.32)
    x, y, yaw = rng.uniform(0.40, 0.65), rng.uniform(-0.25, 0.25), rng.uniform(-math.pi / 4, math.pi / 4)
    t = 0.01
    b.layout.update(wall_height=wall_h, inside_x=size_x, inside_y=size_y, yaw=yaw)
    T_world_bin = table.T_world_support @ _transform(_rz(yaw), (x - table.T_world_support[0, 3],
                                                                  y - table.T_world_support[1, 3], 0.0))

    def at(px, py, pz) -> np.ndarray:
        return T_world_bin @ _transform(np.eye(3), (px, py, pz))

    b.box("bin_floor", (size_x + 2 * t, size_y + 2 * t, t), at(0.0, 0.0, t / 2))
    b.box("bin_wall_front", (t, size_y + 2 * t, wall_h), at(-size_x / 2 - t / 2, 0.0, t + wall_h / 2))
    b.box("bin_wall_back", (t, size_y + 2 * t, wall_h), at(size_x / 2 + t / 2, 0.0, t + wall_h / 2))
    b.box("bin_wall_left", (size_x, t, wall_h), at(0.0, size_y / 2 + t / 2, t + wall_h / 2))
    b.box("bin_wall_right", (size_x, t, wall_h), at(0.0, -size_y / 2 - t / 2, t + wall_h / 2))
    b.structure_clear_of_robot()
    floor = _Support(at(0.0, 0.0, t), np.array([size_x / 2, size_y / 2]), "bin_floor")
    b.place(floor, "target")
    n = int(rng.integers(0, 6))
    b.layout["others"] = n
    for _ in range(n):
        b.place(floor, "object")


def _transform(R: np.ndarray, p) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


WALL_GAP_RANGE_M = (0.03, 0.08)


def _wall(b: _Builder) -> None:
    rng = b.rng
    table = b.table()
    kind = "wall" if rng.uniform() < 0.5 else "box"
    if kind == "wall":
        extents = np.array([0.02, rng.uniform(0.30, 0.60), rng.uniform(0.20, 0.40)])
    else:
        extents = rng.uniform(0.15, 0.30, size=3)
    x, y, yaw = rng.uniform(0.45, 0.75), rng.uniform(-0.30, 0.30), rng.uniform(-math.pi, math.pi)
    gap = rng.uniform(*WALL_GAP_RANGE_M)
    b.layout.update(kind=kind, length=float(extents[1]), height=float(extents[2]), gap=gap)
    T_world_wall = _transform(_rz(yaw), (x, y, extents[2] / 2))
    b.box(kind, extents, T_world_wall)
    b.structure_clear_of_robot()
    # the target stands beside one of the vertical faces (local +-x or +-y), ``gap`` from it
    face = int(rng.integers(4))
    axis, sign = face % 2, (1.0 if face < 2 else -1.0)
    normal_local = np.zeros(3)
    normal_local[axis] = sign
    normal_world = T_world_wall[:3, :3] @ normal_local
    half = extents / 2
    lateral_local = np.zeros(3)
    lateral_local[1 - axis] = 1.0
    lateral_world = T_world_wall[:3, :3] @ lateral_local
    face_centre = T_world_wall[:3, 3] + half[axis] * normal_world
    face_centre[2] = 0.0

    wall_body = b.placed[-1][1]

    def gap_in_range(body: _Body) -> bool:
        return WALL_GAP_RANGE_M[0] <= distance(body.fcl_object, wall_body.fcl_object) <= WALL_GAP_RANGE_M[1]

    for _ in range(_OBJECT_TRIES):
        c = b.draw.candidate(target=True)
        # in the world, with the object's origin at 0: its extent toward the face
        reach_toward = float(np.max(-(c.vertices @ normal_world)))  # the hull reaches this far toward the wall
        for _ in range(_PLACEMENT_TRIES):
            s = rng.uniform(-half[1 - axis], half[1 - axis])
            p = face_centre + (gap + reach_toward) * normal_world + s * lateral_world
            xy = (np.linalg.inv(table.T_world_support) @ np.array([p[0], p[1], 0.0, 1.0]))[:2]
            placed = b._try(c, table, xy, "target", None, gap_in_range)
            if placed is not None:
                break
        else:
            continue
        break
    else:
        raise _Retry("no target fitted beside the wall")
    n = int(rng.integers(0, 3))
    b.layout["others"] = n
    for _ in range(n):
        b.place(table, "object", _world_region(table, *TABLE_REGION))


_FAMILY_BUILDERS = {"tabletop": _tabletop, "shelf": _shelf, "bin": _bin, "wall": _wall}


def generate_scene(family: str, seed: int, *, robot: str = "panda_gripper", split: str = "development",
                   target: str | None = None) -> GeneratedScene:
    """Generate one scene (see the module docstring).

    Args:
        family: one of :data:`FAMILIES`.
        seed: integer >= 0; the same (family, seed, split, robot, target) give the same scene.
        robot: a registered robot name or a robot spec path; objects are scaled for its hand and
            the scene names it.
        split: "development" or "evaluation": the only split objects are drawn from.
        target: a pool entry id to use as the target (it must belong to ``split``); None draws it.

    Raises:
        InputError: unknown family or split, a seed that is not an integer >= 0, an unknown pool
            entry or one of the other split, a hand whose aperture no object fits.
        RobotError: an unknown robot.
        SceneError: the named target cannot be used (a mesh that does not load, no stable pose),
            or no scene could be made (nothing fitted in any attempt).
    """
    family = check_family(family)
    seed = check_seed(seed)
    split = check_split(split)
    fixed = None if target is None else get_entry(target, split, field="target")
    context = _robot_context(robot)
    aperture = context.aperture
    if WIDTH_FRACTION[1] * aperture.width_m < MIN_WIDTH_M:
        raise InputError(
            f"the hand of '{robot}' holds at most {aperture.width_m:.3f} m (pre-shape '{aperture.preshape}'); "
            f"the generator's objects are at least {MIN_WIDTH_M} m wide at up to {WIDTH_FRACTION[1]:.0%} of the "
            "aperture, so none fits", field="robot")
    if fixed is not None:
        stable_rotations(fixed)  # a target that cannot be used fails now, with its own reason
    rng = np.random.default_rng([seed, FAMILIES.index(family), SPLITS.index(split)])
    reasons = []
    for attempt in range(_SCENE_ATTEMPTS):
        builder = _Builder(family, seed, split, context, rng, fixed)
        try:
            _FAMILY_BUILDERS[family](builder)
        except _Retry as exc:
            reasons.append(str(exc))
            log.debug("%s seed %d attempt %d: %s", family, seed, attempt, exc)
            continue
        return builder.scene()
    raise SceneError(f"no {family} scene fitted in {_SCENE_ATTEMPTS} attempts (last: {reasons[-1]})",
                     field="family")


@functools.lru_cache(maxsize=8)
def _robot_context(robot: str) -> _RobotContext:
    return _RobotContext(robot)


def write_scene(scene: GeneratedScene, path) -> Any:
    """Write the scene file (atomically) and return its path."""
    from pathlib import Path

    from graspplan.atomic import write_text_atomic

    write_text_atomic(path, scene.to_yaml())
    return Path(path)
