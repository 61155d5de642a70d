"""A replay scene (named meshes moving along pose tracks) written as a self-contained meshcat page.

The page is meshcat's ``Visualizer.static_html()``: the viewer's JavaScript and every drawing
command inlined, so it opens offline from ``file://`` with no server. meshcat builds that page in
a local server process (127.0.0.1); :func:`replay_html` starts one, sends the scene, takes the page
and shuts the server down again before returning, whatever happens.

Motion is a meshcat animation (``set_animation``), sampled on a uniform grid at ``scene.fps``: the
page opens playing it once, then holds the last frame; the "Animations" panel (Open Controls) has
play / pause / reset (which plays it again) and a time slider.
Each body is a group node ``/meshcat/replay/<body>`` whose pose (and visibility) the animation
drives; its meshes are children of that node, so commands may arrive in any order.
"""

from __future__ import annotations

import contextlib
import io
from html import escape as html_escape
import logging
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation, Slerp

from graspplan import signals
from graspplan.atomic import write_text_atomic
from graspplan.errors import InputError, ReplayError
from graspplan.tolerances import TOL

log = logging.getLogger(__name__)

ROOT = "replay"
DEFAULT_RGBA = (0.7, 0.7, 0.75, 1.0)
CONTACT_RGBA = (0.9, 0.1, 0.1, 1.0)
CONE_RGBA = (1.0, 0.55, 0.0, 0.45)
FORCE_RGBA = (0.1, 0.35, 0.9, 1.0)
FORCE_SCALE_M_PER_N = 0.01  # contact force arrows: 1 cm per newton
# Characters a body name may have: it becomes one element of a meshcat path.
BODY_NAME_CHARS = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-.")
# Vertical field of view of meshcat's default camera [deg].
VIEWER_FOV_DEG = 75.0
# Seconds to wait for one answer of the meshcat server before giving up on it.
SERVER_TIMEOUT_S = 60.0


def check_transforms(T, name: str, *, source: str = "replay") -> np.ndarray:
    """Validate rigid transforms of shape (4, 4) or (k, 4, 4) and return them as float64."""
    T = np.asarray(T, dtype=float)
    if T.ndim not in (2, 3) or T.shape[-2:] != (4, 4):
        raise InputError(f"expected shape (4, 4) or (k, 4, 4), got {T.shape}", source=source, field=name)
    Ts = T.reshape(-1, 4, 4)
    if not np.all(np.isfinite(Ts)):
        raise InputError("transform has non-finite entries", source=source, field=name)
    if np.max(np.abs(Ts[:, 3] - [0.0, 0.0, 0.0, 1.0]), initial=0.0) > TOL.rotation:
        raise InputError("last row of a transform must be [0, 0, 0, 1]", source=source, field=name)
    R = Ts[:, :3, :3]
    err = np.abs(np.einsum("kji,kjl->kil", R, R) - np.eye(3))
    if np.max(err, initial=0.0) > TOL.rotation or np.any(np.linalg.det(R) < 0):
        raise InputError("rotation block is not a proper rotation matrix", source=source, field=name)
    return T


def body_name(name: str) -> str:
    """``name`` as a valid body name: characters outside :data:`BODY_NAME_CHARS` become ``_``."""
    return "".join(c if c in BODY_NAME_CHARS else "_" for c in name)


def check_rgba(rgba, name: str = "rgba") -> np.ndarray:
    """Validate a colour (r, g, b, a), each in [0, 1]; return it as a float64 (4,) array."""
    rgba = np.asarray(rgba, dtype=float)
    if rgba.shape != (4,) or not np.all((rgba >= 0.0) & (rgba <= 1.0)):
        raise InputError(f"expected 4 values in [0, 1], got {rgba.tolist()}", source="replay", field=name)
    return rgba


@dataclass(frozen=True, eq=False)
class ReplayVisual:
    """One coloured triangle mesh rigidly attached to a body.

    Attributes:
        mesh: the mesh in the body frame [m] (scale and placement already applied).
        rgba: (4,) colour and opacity in [0, 1].
    """

    mesh: trimesh.Trimesh
    rgba: np.ndarray

    def __post_init__(self):
        if len(self.mesh.faces) == 0:
            raise InputError("mesh has no faces", source="replay", field="mesh")
        object.__setattr__(self, "rgba", check_rgba(self.rgba))

    @classmethod
    def from_mesh(cls, mesh: trimesh.Trimesh, *, rgba=DEFAULT_RGBA, scale=(1.0, 1.0, 1.0),
                  T_body_mesh=None) -> ReplayVisual:
        """A visual from a mesh in its own frame: scaled per axis, then placed by ``T_body_mesh`` (4, 4)."""
        scale = np.broadcast_to(np.asarray(scale, dtype=float), (3,))
        if not np.all(scale > 0.0):
            raise InputError(f"scale must be positive, got {scale.tolist()}", source="replay", field="scale")
        T = np.eye(4) if T_body_mesh is None else check_transforms(T_body_mesh, "T_body_mesh")
        # Geometry only: the visual is coloured by rgba, and trimesh would copy a textured material
        # (its image) once per piece when shading. Processing merges the vertices a file split at
        # texture seams, so the shading is continuous across them.
        placed = trimesh.Trimesh(vertices=mesh.vertices, faces=mesh.faces)
        placed.apply_transform(T @ np.diag([*scale, 1.0]))
        return cls(placed, rgba)

    @classmethod
    def from_file(cls, path: str | os.PathLike, *, rgba=DEFAULT_RGBA, scale=(1.0, 1.0, 1.0),
                  T_body_mesh=None) -> ReplayVisual:
        """A visual from a mesh file trimesh can read (OBJ, STL, DAE, ...), in metres as the robot's own
        meshes are read (a declared unit is converted), see :meth:`from_mesh`."""
        from graspplan.robot.geometry import load_mesh

        path = Path(path)
        if not path.is_file():
            raise InputError("mesh file not found", source=path, field="mesh_path")
        return cls.from_mesh(load_mesh(path, np.ones(3)), rgba=rgba, scale=scale, T_body_mesh=T_body_mesh)


@dataclass(frozen=True, eq=False)
class PoseTrack:
    """World poses of a body over time, interpolated in between and held beyond the ends.

    Attributes:
        t: (k,) strictly increasing sample times [s].
        T_world_body: (k, 4, 4) poses at those times.
    """

    t: np.ndarray
    T_world_body: np.ndarray

    def __post_init__(self):
        t = np.asarray(self.t, dtype=float).reshape(-1)
        T = check_transforms(self.T_world_body, "T_world_body").reshape(-1, 4, 4)
        if len(t) == 0 or len(t) != len(T):
            raise InputError(f"need one pose per time, got {len(t)} times and {len(T)} poses",
                             source="replay", field="T_world_body")
        if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0.0):
            raise InputError("times must be finite and strictly increasing", source="replay", field="t")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "T_world_body", T)

    @classmethod
    def fixed(cls, T_world_body) -> PoseTrack:
        """A body that does not move."""
        return cls(np.zeros(1), np.asarray(T_world_body, dtype=float)[None])

    @property
    def is_fixed(self) -> bool:
        return len(self.t) == 1

    def sample(self, t_query) -> np.ndarray:
        """(m, 4, 4) poses at times ``t_query`` (m,) [s]: translation linear, rotation slerp."""
        t_query = np.clip(np.asarray(t_query, dtype=float).reshape(-1), self.t[0], self.t[-1])
        T = np.tile(np.eye(4), (len(t_query), 1, 1))
        if self.is_fixed:
            T[:] = self.T_world_body[0]
            return T
        for axis in range(3):
            T[:, axis, 3] = np.interp(t_query, self.t, self.T_world_body[:, axis, 3])
        T[:, :3, :3] = Slerp(self.t, Rotation.from_matrix(self.T_world_body[:, :3, :3]))(t_query).as_matrix()
        return T


@dataclass(frozen=True, eq=False)
class ReplayBody:
    """A named rigid body: its meshes and its pose track.

    Attributes:
        name: unique in the scene; letters, digits, ``_``, ``-``, ``.`` (it becomes a meshcat path).
        visuals: the meshes, in the body frame.
        track: the body's world poses over time.
        visible_from: time [s] from which the body is shown (0: always).
    """

    name: str
    visuals: tuple[ReplayVisual, ...]
    track: PoseTrack
    visible_from: float = 0.0

    def __post_init__(self):
        if not self.name or not set(self.name) <= BODY_NAME_CHARS:
            raise InputError(f"body name {self.name!r} must be non-empty and use only letters, digits, _ - .",
                             source="replay", field="name")
        object.__setattr__(self, "visuals", tuple(self.visuals))
        if not self.visuals:
            raise InputError(f"body {self.name!r} has no visuals", source="replay", field="visuals")
        if not np.isfinite(self.visible_from) or self.visible_from < 0.0:
            raise InputError(f"visible_from must be >= 0 s, got {self.visible_from}", source="replay",
                             field="visible_from")


@dataclass(frozen=True)
class Camera:
    """Where the viewer starts looking from (the user can orbit from there).

    Attributes:
        target: (3,) world point the camera looks at and orbits around [m].
        position: (3,) world position of the camera [m].
    """

    target: np.ndarray
    position: np.ndarray

    def __post_init__(self):
        for name in ("target", "position"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (3,) or not np.all(np.isfinite(value)):
                raise InputError(f"expected 3 finite numbers, got {value.tolist()}", source="replay",
                                 field=f"camera.{name}")
            object.__setattr__(self, name, value)
        if np.linalg.norm(self.position - self.target) < TOL.surface_m:
            raise InputError("camera position and target coincide", source="replay", field="camera")


@dataclass(frozen=True)
class ReplayMarker:
    """A named moment of the replay (e.g. where a physics test starts): time t_s [s], label."""

    t_s: float
    label: str

    def __post_init__(self):
        if not (np.isfinite(self.t_s) and self.t_s >= 0.0):
            raise InputError(f"marker time must be >= 0 s, got {self.t_s}", source="replay", field="markers.t_s")
        if not self.label:
            raise InputError("a marker needs a label", source="replay", field="markers.label")


@dataclass(frozen=True, eq=False)
class ReplayScene:
    """Bodies moving over time, to be written as an animated meshcat page.

    Attributes:
        bodies: the bodies, names unique.
        fps: animation frame rate [1/s]; tracks are resampled on this grid.
        camera: the initial view; None frames all bodies (see :func:`default_camera`).
        markers: named moments, listed on the page; the one the animation has reached is shown
            in bold. The animation runs at least up to the last one.
    """

    bodies: tuple[ReplayBody, ...]
    fps: float = 30.0
    camera: Camera | None = None
    markers: tuple[ReplayMarker, ...] = ()

    def __post_init__(self):
        object.__setattr__(self, "bodies", tuple(self.bodies))
        names = [b.name for b in self.bodies]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise InputError(f"duplicate body names: {', '.join(duplicates)}", source="replay", field="bodies")
        if not self.bodies:
            raise InputError("a replay needs at least one body", source="replay", field="bodies")
        if not np.isfinite(self.fps) or self.fps <= 0.0:
            raise InputError(f"fps must be positive, got {self.fps}", source="replay", field="fps")

    @property
    def duration(self) -> float:
        """Time [s] of the last track sample, visibility change or marker."""
        return max(max(max(b.track.t[-1], b.visible_from) for b in self.bodies),
                   max((m.t_s for m in self.markers), default=0.0))

    def frame_times(self) -> np.ndarray:
        """(m,) animation sample times [s], see :func:`frame_times`."""
        return frame_times(self.duration, self.fps)

    @property
    def is_animated(self) -> bool:
        return any(not b.track.is_fixed or b.visible_from > 0.0 for b in self.bodies)

    def world_bounds(self) -> np.ndarray:
        """(2, 3) axis-aligned box [m] holding every mesh at every frame."""
        times = self.frame_times()
        corners = []
        for body in self.bodies:
            T = body.track.sample(times)
            for visual in body.visuals:
                box = trimesh.bounds.corners(visual.mesh.bounds)
                corners.append(np.einsum("kij,cj->kci", T[:, :3, :3], box).reshape(-1, 3)
                               + np.repeat(T[:, :3, 3], len(box), axis=0))
        points = np.concatenate(corners)
        return np.stack([points.min(axis=0), points.max(axis=0)])


def frame_times(duration: float, fps: float) -> np.ndarray:
    """(m,) times 0, 1/fps, 2/fps, ... [s] up to ``duration``, which is always the last one."""
    t = np.arange(int(np.floor(duration * fps)) + 1) / fps
    return t if t[-1] >= duration - TOL.zero else np.append(t, duration)


DEFAULT_VIEW = np.array([1.0, 0.6, 0.7]) / np.linalg.norm([1.0, 0.6, 0.7])
"""Unit direction from the scene towards the default camera: from the front right, above."""
FRAMING_MARGIN = 1.1
"""Framed points stay this factor inside the field of view."""


def default_camera(scene: ReplayScene) -> Camera:
    """Look at the centre of the scene's bounds from :data:`DEFAULT_VIEW`, close enough that every
    mesh at every frame stays in view (see :func:`framing_camera`)."""
    lo, hi = scene.world_bounds()
    return framing_camera(0.5 * (lo + hi), DEFAULT_VIEW, trimesh.bounds.corners(np.stack([lo, hi])))


def framing_camera(target, direction, points, *, fov_deg: float = VIEWER_FOV_DEG,
                   min_distance: float = 0.1) -> Camera:
    """A camera looking at ``target`` (3,) from along ``direction`` (3,; from the target towards the
    camera), as close as it can be with all ``points`` (m, 3) [m] in its field of view.

    The field of view is the vertical one, ``fov_deg`` [deg], on both image axes (a landscape
    window sees more across), each point :data:`FRAMING_MARGIN` inside it; the camera's up is
    world z, as in the viewer (``direction`` within 85 degrees of the vertical then).
    """
    target = np.asarray(target, dtype=float)
    backward = np.asarray(direction, dtype=float)
    backward = backward / np.linalg.norm(backward)
    forward = -backward
    right = np.cross(forward, [0.0, 0.0, 1.0])
    if np.linalg.norm(right) < np.sin(np.radians(5.0)):
        raise InputError(f"view direction {backward.tolist()} is within 5 degrees of the vertical", source="replay",
                         field="camera")
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    q = np.asarray(points, dtype=float).reshape(-1, 3) - target
    tan_half = np.tan(np.radians(fov_deg / 2.0)) / FRAMING_MARGIN
    # A point q (relative to the target) is at depth d + q.forward from a camera d behind the target;
    # it is in view when its offsets across, |q.right| and |q.up|, are at most tan_half times that.
    across = np.maximum(np.abs(q @ right), np.abs(q @ up))
    distance = max(float(np.max(across / tan_half - q @ forward, initial=0.0)), min_distance)
    return Camera(target=target, position=target + distance * backward)


def body_poses_at(scene: ReplayScene, t: float) -> dict[str, np.ndarray]:
    """World pose (4, 4) of every body shown at time ``t`` [s], by name."""
    return {b.name: b.track.sample([t])[0] for b in scene.bodies if b.visible_from <= t}


OCCLUDER_HULL_POINTS = 300
"""Occluders are convex hulls of at most this many of each visual's vertices (coarse, cheap rays)."""


def _hull_planes(points: np.ndarray) -> np.ndarray | None:
    """Planes (f, 4) of the convex hull of points (m, 3): rows (n, o) with n.x <= o inside; None
    for a flat or degenerate point set (it hides nothing worth a camera choice)."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        equations = ConvexHull(points).equations  # n.x + c <= 0 inside, n unit
    except (QhullError, ValueError):
        return None
    planes = np.column_stack([equations[:, :3], -equations[:, 3]])
    return np.unique(np.round(planes, 12), axis=0)  # one row per facet, not per triangle of it


def _rays_hit(planes: np.ndarray, origins: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Which rays origins (m, 3) + t direction (3,), t > 0, enter the convex polytope ``planes`` (f, 4), (m,)."""
    normals, offsets = planes[:, :3], planes[:, 3]
    rate = normals @ direction  # (f,): how fast the ray nears each plane's outside
    slack = offsets[None, :] - origins @ normals.T  # (m, f): >= 0 on the inside of each plane
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = slack / rate[None, :]
    enter = np.max(np.where(rate < 0.0, bound, 0.0), axis=1, initial=0.0)
    leave = np.min(np.where(rate > 0.0, bound, np.inf), axis=1, initial=np.inf)
    parallel_outside = np.any((rate == 0.0)[None, :] & (slack < 0.0), axis=1)
    return (enter <= leave) & ~parallel_outside


def visible_fraction(scene: ReplayScene, body: str, t: float, directions, *, samples: int = 200,
                     rng: np.random.Generator | None = None) -> np.ndarray:
    """How much of body ``body`` a far camera sees at time ``t`` [s] from each view direction.

    Args:
        directions: (k, 3) unit directions from the body towards the camera.
        samples: surface points of the body tested.
        rng: draws the surface points (default: seeded with 0, the same answer every time).

    Returns:
        (k,) fractions in [0, 1] of the surface points that face the camera and whose ray towards
        it misses every other body shown at ``t`` (each visual replaced by the convex hull of at
        most :data:`OCCLUDER_HULL_POINTS` of its vertices).
    """
    rng = np.random.default_rng(0) if rng is None else rng
    directions = np.asarray(directions, dtype=float).reshape(-1, 3)
    poses = body_poses_at(scene, t)
    by_name = {b.name: b for b in scene.bodies}
    if body not in poses:
        raise InputError(f"no body {body!r} shown at t = {t} s", source="replay", field="body")
    mesh = trimesh.util.concatenate([v.mesh for v in by_name[body].visuals])
    points, faces = trimesh.sample.sample_surface(mesh, samples, seed=rng)
    T = poses[body]
    normals = mesh.face_normals[faces] @ T[:3, :3].T
    points = points @ T[:3, :3].T + T[:3, 3] + TOL.surface_m * normals  # just off the surface
    occluders = []
    for name, T_other in poses.items():
        if name == body:
            continue
        for visual in by_name[name].visuals:
            vertices = visual.mesh.vertices[:: max(1, len(visual.mesh.vertices) // OCCLUDER_HULL_POINTS)]
            planes = _hull_planes(vertices @ T_other[:3, :3].T + T_other[:3, 3])
            if planes is not None:
                occluders.append(planes)
    seen = np.zeros(len(directions))
    for k, d in enumerate(directions):
        origins = points[normals @ d > 0.0]
        hidden = np.zeros(len(origins), dtype=bool)
        for planes in occluders:
            hidden[~hidden] = _rays_hit(planes, origins[~hidden], d)
        seen[k] = np.count_nonzero(~hidden) / samples
    return seen


def friction_cone_mesh(p, n, mu: float, *, height: float = 0.03, sections: int = 24) -> trimesh.Trimesh:
    """The friction cone of a contact as a closed mesh, in the frame ``p`` and ``n`` are given in [m].

    The cone has its apex at ``p`` (3,) and half-angle ``atan(mu)`` about the inward unit normal
    ``n`` (3,); it is drawn opening outward (along ``-n``, ``height`` long) so that it stays
    visible outside the object: the forces the finger can apply are the directions from the base
    towards the apex.
    """
    p, n = np.asarray(p, dtype=float), np.asarray(n, dtype=float)
    norm = np.linalg.norm(n)
    if p.shape != (3,) or n.shape != (3,) or norm < TOL.zero:
        raise InputError("contact needs a point (3,) and a non-zero normal (3,)", source="replay", field="contacts")
    if not np.isfinite(mu) or mu < 0.0:
        raise InputError(f"friction coefficient must be >= 0, got {mu}", source="replay", field="mu")
    # A frictionless contact gets a thin needle so that its direction still shows.
    radius = max(height * mu, 0.02 * height)
    cone = trimesh.creation.cone(radius=radius, height=height, sections=sections)  # base z=0, apex z=h
    # Flip so the apex sits at the origin and the base at z = +height, then turn z onto -n.
    cone.apply_transform(trimesh.transformations.translation_matrix([0.0, 0.0, height])
                         @ trimesh.transformations.reflection_matrix([0, 0, 0], [0, 0, 1]))
    T = trimesh.geometry.align_vectors([0.0, 0.0, 1.0], -n / norm)
    T[:3, 3] = p
    cone.apply_transform(T)
    return cone


def force_arrow_mesh(p, f, *, metres_per_newton: float = FORCE_SCALE_M_PER_N, radius: float = 0.0015) -> trimesh.Trimesh:
    """An arrow for the force f (3,) [N] a finger applies at p (3,) [m]: its head at p, its tail
    ``metres_per_newton * |f|`` back along f (outside the object it pushes on)."""
    p, f = np.asarray(p, dtype=float), np.asarray(f, dtype=float)
    length = metres_per_newton * float(np.linalg.norm(f))
    head = min(4.0 * radius, 0.5 * length)
    shaft = trimesh.creation.cylinder(radius=radius, height=max(length - head, 1e-6), sections=12)
    shaft.apply_translation([0.0, 0.0, -head - 0.5 * (length - head)])
    tip = trimesh.creation.cone(radius=2.0 * radius, height=max(head, 1e-6), sections=12)  # base z=0, apex z=h
    tip.apply_translation([0.0, 0.0, -head])
    arrow = trimesh.util.concatenate([shaft, tip])
    if length > TOL.zero:
        T = trimesh.geometry.align_vectors([0.0, 0.0, 1.0], f / np.linalg.norm(f))
        arrow.apply_transform(T)
    arrow.apply_translation(p)
    return arrow


def contact_visuals(p_body, n_body, mu: float, *, f_body=None, point_radius: float = 0.004, cone_height: float = 0.03,
                    point_rgba=CONTACT_RGBA, cone_rgba=CONE_RGBA, force_rgba=FORCE_RGBA) -> tuple[ReplayVisual, ...]:
    """Visuals for contacts given in a body frame: a sphere at each point and its friction cone,
    and with ``f_body`` (m, 3) [N] the force each finger applies there as an arrow
    (:func:`force_arrow_mesh`).

    Args:
        p_body: (m, 3) contact points [m].
        n_body: (m, 3) inward unit normals (the direction the finger pushes).
        mu: Coulomb friction coefficient, the cone half-angle is ``atan(mu)``.
    """
    p_body = np.asarray(p_body, dtype=float).reshape(-1, 3)
    n_body = np.asarray(n_body, dtype=float).reshape(-1, 3)
    forces = None if f_body is None else np.asarray(f_body, dtype=float).reshape(-1, 3)
    if len(p_body) != len(n_body) or (forces is not None and len(forces) != len(p_body)):
        raise InputError(f"{len(p_body)} contact points but {len(n_body)} normals"
                         + ("" if forces is None else f" and {len(forces)} forces"), source="replay", field="contacts")
    visuals = []
    for k, (p, n) in enumerate(zip(p_body, n_body)):
        dot = trimesh.creation.icosphere(subdivisions=2, radius=point_radius)
        dot.apply_translation(p)
        visuals.append(ReplayVisual(dot, point_rgba))
        visuals.append(ReplayVisual(friction_cone_mesh(p, n, mu, height=cone_height), cone_rgba))
        if forces is not None and np.linalg.norm(forces[k]) > TOL.zero:
            visuals.append(ReplayVisual(force_arrow_mesh(p, forces[k]), force_rgba))
    return tuple(visuals)


def replay_html(scene: ReplayScene) -> str:
    """The scene as one self-contained HTML page (meshcat viewer inlined, animation included)."""
    import meshcat.animation
    import meshcat.geometry as mg

    camera = scene.camera or default_camera(scene)
    with _meshcat_visualizer() as vis:
        root = vis[ROOT]
        for body in scene.bodies:
            node = root[body.name]
            for i, visual in enumerate(body.visuals):
                node[f"visual_{i}"].set_object(*_meshcat_mesh(visual, mg))
            node.set_transform(body.track.sample([0.0])[0])
        # meshcat's grid lies in a fixed plane that is rarely the scene's floor: it floated above
        # every replay, seen at a grazing angle. The objects show the scale well enough.
        vis["/Grid"].set_property("visible", False)
        if scene.is_animated:
            vis.set_animation(_animation(scene, meshcat.animation), play=True, repetitions=1)
        html = _with_markers(_with_camera(vis.static_html(), camera), scene.markers)
    log.debug("replay page: %d bodies, %.2f s, %d bytes", len(scene.bodies), scene.duration, len(html))
    return html


def write_replay_html(scene: ReplayScene, path: str | os.PathLike) -> Path:
    """Write the replay page to ``path`` atomically (never a half-written file); return the path."""
    html = replay_html(scene)
    write_text_atomic(path, html)
    return Path(path)


def _meshcat_mesh(visual: ReplayVisual, mg):
    # Split vertices at sharp edges so the viewer's computed vertex normals give flat faces there.
    shaded = visual.mesh.smooth_shaded
    r, g, b, a = visual.rgba
    color = (int(round(255 * r)) << 16) | (int(round(255 * g)) << 8) | int(round(255 * b))
    material = mg.MeshPhongMaterial(color=color, opacity=float(a), transparent=bool(a < 1.0))
    return mg.TriangularMeshGeometry(shaded.vertices, shaded.faces), material


def _with_camera(html: str, camera: Camera) -> str:
    """The page with a script that places the camera and the orbit target.

    meshcat 0.3 has no command for the orbit target, so a short script sets it on the page's
    ``viewer``. The camera's parent frame in the page is three.js's y-up world, where world
    (x, y, z) is (x, z, -y).
    """
    marker = '<script id="embedded-json"></script>'
    if marker not in html:
        raise ReplayError("unexpected meshcat page layout: cannot place the camera (is meshcat 0.3.x installed?)")
    (px, py, pz), (tx, ty, tz) = (np.asarray(v, dtype=float).tolist() for v in (camera.position, camera.target))
    script = (f"<script>viewer.camera.position.set({px!r}, {pz!r}, {-py!r}); "
              f"viewer.controls.target.set({tx!r}, {tz!r}, {-ty!r}); viewer.set_dirty();</script>")
    return html.replace(marker, script + marker, 1)


def _with_markers(html: str, markers: tuple[ReplayMarker, ...]) -> str:
    """The page with the markers listed in a corner; a script polls the animation's clock
    (``viewer.animator.time`` [s]) and shows the marker reached in bold."""
    if not markers:
        return html
    marker = '<script id="embedded-json"></script>'
    items = "".join(f'<li data-t="{m.t_s!r}">{m.t_s:.2f} s {html_escape(m.label)}</li>' for m in markers)
    block = (
        '<div id="graspplan-markers" style="position:fixed;left:8px;bottom:8px;z-index:10;padding:4px 8px;'
        'background:rgba(255,255,255,0.85);font:12px sans-serif"><ul style="margin:0;padding-left:16px">'
        f"{items}</ul></div><script>setInterval(function () {{"
        "var t = viewer.animator.time, items = document.querySelectorAll('#graspplan-markers li'), now = -1;"
        "items.forEach(function (li, i) {{ if (parseFloat(li.dataset.t) <= t + 1e-9) now = i; }});"
        "items.forEach(function (li, i) {{ li.style.fontWeight = i === now ? 'bold' : 'normal'; }});"
        "}}, 100);</script>")
    return html.replace(marker, block + marker, 1)


def _animation(scene: ReplayScene, meshcat_animation):
    """A meshcat Animation: position, quaternion and visibility keys per body at ``scene.fps``."""
    times = scene.frame_times()
    frames = (times * scene.fps).tolist()  # meshcat keys are frame numbers; the clip's fps scales them
    animation = meshcat_animation.Animation(default_framerate=scene.fps)
    for body in scene.bodies:
        tracks = {}
        if not body.track.is_fixed:
            T = body.track.sample(times)
            quat = Rotation.from_matrix(T[:, :3, :3]).as_quat()  # (x, y, z, w), three.js order
            # Keep consecutive quaternions in the same hemisphere so interpolation takes the short way.
            flips = np.cumprod(np.where(np.sum(quat[1:] * quat[:-1], axis=1) < 0.0, -1.0, 1.0))
            quat[1:] *= flips[:, None]
            tracks["position"] = meshcat_animation.AnimationTrack(
                "position", "vector3", list(frames), T[:, :3, 3].tolist())
            tracks["quaternion"] = meshcat_animation.AnimationTrack(
                "quaternion", "quaternion", list(frames), quat.tolist())
        if body.visible_from > 0.0:
            tracks["visible"] = meshcat_animation.AnimationTrack(
                "visible", "bool", [0.0, body.visible_from * scene.fps], [False, True])
        if tracks:
            animation.clips[_body_path(body.name)] = meshcat_animation.AnimationClip(tracks=tracks, fps=scene.fps)
    return animation


def _body_path(name: str):
    """The meshcat path of a body's node, as the page's scene tree names it."""
    from meshcat.path import Path as MeshcatPath

    return MeshcatPath(("meshcat", ROOT, name))


@contextlib.contextmanager
def _meshcat_visualizer() -> Iterator:
    """A meshcat Visualizer with its own server process, which is killed and reaped on exit."""
    import meshcat
    import zmq

    # meshcat prints the viewer URL (and server errors) to stdout; the library must not.
    captured = io.StringIO()
    with contextlib.ExitStack() as stop:
        # SIGINT and SIGTERM wait until the server is started and its shutdown registered: a server
        # started but not yet known here would outlive the process (it runs in a session of its own)
        with signals.deferred():
            try:
                with contextlib.redirect_stdout(captured):
                    vis = meshcat.Visualizer()
            except Exception as exc:  # the server failed to start (RuntimeError, or a zmq error)
                raise ReplayError(f"could not start the meshcat server: {exc} {captured.getvalue().strip()}") from exc
            window = vis.window
            stop.callback(_stop_server, window)
        socket = window.zmq_socket
        socket.setsockopt(zmq.RCVTIMEO, int(SERVER_TIMEOUT_S * 1000))
        socket.setsockopt(zmq.SNDTIMEO, int(SERVER_TIMEOUT_S * 1000))
        try:
            yield vis
        except zmq.ZMQError as exc:
            raise ReplayError(f"the meshcat server did not answer: {exc}") from exc


def _stop_server(window) -> None:
    """Close the connection to a meshcat server and kill and reap its process."""
    window.zmq_socket.close(linger=0)
    window.server_proc.kill()
    window.server_proc.communicate()  # reap it and close its pipes

