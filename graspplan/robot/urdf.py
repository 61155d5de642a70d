"""Reading URDF files into plain data, and assembling an arm URDF with a hand URDF mounted on it.

Only the parts graspplan needs are read: the link tree, joint origins, axes, limits and mimic
couplings, and the collision and visual geometry of each link. Mesh file names are resolved the way pybullet resolves
them (``package://`` stripped, relative to the URDF's folder or one of its ancestors), so the
numpy model and pybullet see the same files.
"""

from __future__ import annotations

import hashlib
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from graspplan.atomic import write_text_atomic
from graspplan.errors import RobotError

MOVABLE_JOINT_TYPES = ("revolute", "continuous", "prismatic")
SUPPORTED_JOINT_TYPES = (*MOVABLE_JOINT_TYPES, "fixed")
PRIMITIVE_TAGS = ("box", "sphere", "cylinder", "capsule")


@dataclass(frozen=True, eq=False)
class UrdfGeometry:
    """One ``<collision>`` or ``<visual>`` element of a link.

    Attributes:
        kind: "box" | "sphere" | "cylinder" | "capsule" | "mesh".
        params: box: full extents (x, y, z); sphere: (r,); cylinder/capsule: (r, length along z);
            mesh: ().
        mesh_path: absolute path of the mesh file (kind "mesh" only).
        scale: (3,) mesh scale (ones for primitives).
        T_link_geom: (4, 4) pose of the geometry in the link frame.
        rgba: (4,) colour of a visual (from its material), None when the URDF gives none.
    """

    kind: str
    params: tuple[float, ...]
    mesh_path: Path | None
    scale: np.ndarray
    T_link_geom: np.ndarray
    rgba: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class UrdfLink:
    name: str
    collisions: tuple[UrdfGeometry, ...]
    visuals: tuple[UrdfGeometry, ...]


@dataclass(frozen=True)
class UrdfMimic:
    """A ``<mimic>`` coupling: this joint = ``multiplier`` * ``joint`` + ``offset`` (rad or m)."""

    joint: str
    multiplier: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True, eq=False)
class UrdfJoint:
    """A joint. ``T_parent_joint`` (4, 4) is the joint (= child link) frame at zero joint value;
    ``mimic`` the joint it follows, if the URDF couples it to another (pybullet ignores this)."""

    name: str
    kind: str
    parent: str
    child: str
    T_parent_joint: np.ndarray
    axis: np.ndarray
    lower: float
    upper: float
    velocity: float
    effort: float
    mimic: UrdfMimic | None = None


@dataclass(frozen=True, eq=False)
class UrdfRobot:
    """A parsed URDF: links in file order, joints in file order, and the root link."""

    path: Path
    name: str
    links: tuple[UrdfLink, ...]
    joints: tuple[UrdfJoint, ...]
    root: str

    def link(self, name: str) -> UrdfLink:
        for link in self.links:
            if link.name == name:
                return link
        raise RobotError(f"no link '{name}'; links: {', '.join(link.name for link in self.links)}", source=self.path)


def transform_from_xyz_rpy(xyz: np.ndarray, rpy: np.ndarray) -> np.ndarray:
    """URDF origin -> (4, 4): fixed-axis roll, pitch, yaw, i.e. R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    T = np.eye(4)
    T[:3, :3] = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    T[:3, 3] = xyz
    return T


def parse_floats(text: str | None, n: int, source: Path, field: str, default: str | None = None) -> np.ndarray:
    """The ``n`` finite numbers of a whitespace-separated URDF/MJCF attribute, shape (n,); a missing
    attribute takes ``default`` or is a RobotError naming ``source`` and ``field``."""
    if text is None:
        if default is None:
            raise RobotError(f"missing attribute (expected {n} numbers)", source=source, field=field)
        text = default
    try:
        values = np.array([float(v) for v in text.split()], dtype=float)
    except ValueError:
        raise RobotError(f"expected {n} numbers, got {text!r}", source=source, field=field) from None
    if values.shape != (n,) or not np.all(np.isfinite(values)):
        raise RobotError(f"expected {n} finite numbers, got {text!r}", source=source, field=field)
    return values


def parse_origin(elem: ET.Element | None, source: Path, field: str) -> np.ndarray:
    """The (4, 4) transform of an ``<origin xyz rpy>`` element (identity when absent)."""
    if elem is None:
        return np.eye(4)
    xyz = parse_floats(elem.get("xyz"), 3, source, f"{field}.origin.xyz", default="0 0 0")
    rpy = parse_floats(elem.get("rpy"), 3, source, f"{field}.origin.rpy", default="0 0 0")
    return transform_from_xyz_rpy(xyz, rpy)


def resolve_mesh_path(filename: str, urdf_dir: Path) -> Path | None:
    """Find a mesh file as pybullet does: strip ``package://``/``file://``, try the URDF's folder
    and then each of its ancestors (so ``package://<pkg>/...`` works when ``<pkg>`` is an
    ancestor folder). Returns None when no such file exists."""
    for prefix in ("package://", "file://"):
        if filename.startswith(prefix):
            filename = filename[len(prefix):]
    candidate = Path(filename)
    if candidate.is_absolute():
        return candidate if candidate.is_file() else None
    for folder in (urdf_dir, *urdf_dir.parents):
        if (folder / candidate).is_file():
            return (folder / candidate).resolve()
    return None


def _materials(root: ET.Element, source: Path) -> dict[str, np.ndarray]:
    out = {}
    for mat in root.findall("material"):
        color = mat.find("color")
        if mat.get("name") and color is not None:
            out[mat.get("name")] = parse_floats(color.get("rgba"), 4, source, f"material[{mat.get('name')}].rgba")
    return out


def _geometry(elem: ET.Element, source: Path, field: str, materials: dict[str, np.ndarray]) -> UrdfGeometry:
    T_link_geom = parse_origin(elem.find("origin"), source, field)
    geom = elem.find("geometry")
    if geom is None or len(geom) == 0:
        raise RobotError("missing <geometry>", source=source, field=field)
    shape = geom[0]
    scale = np.ones(3)
    mesh_path = None
    if shape.tag == "box":
        params = tuple(parse_floats(shape.get("size"), 3, source, f"{field}.box.size"))
    elif shape.tag == "sphere":
        params = tuple(parse_floats(shape.get("radius"), 1, source, f"{field}.sphere.radius"))
    elif shape.tag in ("cylinder", "capsule"):
        r = parse_floats(shape.get("radius"), 1, source, f"{field}.{shape.tag}.radius")[0]
        length = parse_floats(shape.get("length"), 1, source, f"{field}.{shape.tag}.length")[0]
        params = (float(r), float(length))
    elif shape.tag == "mesh":
        filename = shape.get("filename")
        if not filename:
            raise RobotError("mesh without a filename", source=source, field=f"{field}.mesh.filename")
        mesh_path = resolve_mesh_path(filename, source.parent)
        if mesh_path is None:
            raise RobotError(f"mesh file not found: {filename}", source=source, field=f"{field}.mesh.filename")
        if shape.get("scale") is not None:
            scale = parse_floats(shape.get("scale"), 3, source, f"{field}.mesh.scale")
        params = ()
    else:
        raise RobotError(f"unsupported geometry <{shape.tag}>; expected one of box, sphere, cylinder, capsule, mesh",
                         source=source, field=field)
    if any(p <= 0 for p in params) or np.any(scale == 0):
        raise RobotError(f"geometry sizes must be positive, got {params}", source=source, field=field)
    rgba = None
    mat = elem.find("material")
    if mat is not None:
        color = mat.find("color")
        if color is not None:
            rgba = parse_floats(color.get("rgba"), 4, source, f"{field}.material.color.rgba")
        else:
            rgba = materials.get(mat.get("name", ""))
    kind = "mesh" if shape.tag == "mesh" else shape.tag
    return UrdfGeometry(kind, tuple(float(p) for p in params), mesh_path, scale, T_link_geom, rgba)


def _mimic(elem: ET.Element | None, source: Path, field: str) -> UrdfMimic | None:
    if elem is None:
        return None
    if not elem.get("joint"):
        raise RobotError("<mimic> without a joint", source=source, field=f"{field}.mimic.joint")
    multiplier = parse_floats(elem.get("multiplier"), 1, source, f"{field}.mimic.multiplier", default="1")[0]
    offset = parse_floats(elem.get("offset"), 1, source, f"{field}.mimic.offset", default="0")[0]
    return UrdfMimic(elem.get("joint"), float(multiplier), float(offset))


def parse_urdf(path: str | os.PathLike) -> UrdfRobot:
    """Parse a URDF file. Raises RobotError naming the file and element for anything malformed."""
    path = Path(path).resolve()
    if not path.is_file():
        raise RobotError("URDF file not found", source=path)
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise RobotError(f"invalid XML: {exc}", source=path) from None
    if root.tag != "robot":
        raise RobotError(f"root element is <{root.tag}>, expected <robot>", source=path)
    materials = _materials(root, path)
    links = []
    for elem in root.findall("link"):
        name = elem.get("name")
        if not name:
            raise RobotError("link without a name", source=path, field="link")
        field = f"link[{name}]"
        collisions = tuple(_geometry(c, path, f"{field}.collision[{i}]", materials)
                           for i, c in enumerate(elem.findall("collision")))
        visuals = tuple(_geometry(v, path, f"{field}.visual[{i}]", materials)
                        for i, v in enumerate(elem.findall("visual")))
        links.append(UrdfLink(name, collisions, visuals))
    link_names = {link.name for link in links}
    if len(link_names) != len(links):
        raise RobotError("duplicate link names", source=path, field="link")
    joints = []
    for elem in root.findall("joint"):
        name = elem.get("name") or ""
        field = f"joint[{name}]"
        kind = elem.get("type")
        if kind not in SUPPORTED_JOINT_TYPES:
            raise RobotError(f"joint type {kind!r} not supported; expected one of {', '.join(SUPPORTED_JOINT_TYPES)}",
                             source=path, field=f"{field}.type")
        parent, child = elem.find("parent"), elem.find("child")
        if parent is None or child is None:
            raise RobotError("joint needs <parent> and <child>", source=path, field=field)
        parent_name, child_name = parent.get("link"), child.get("link")
        for role, link_name in (("parent", parent_name), ("child", child_name)):
            if link_name not in link_names:
                raise RobotError(f"unknown {role} link {link_name!r}", source=path, field=f"{field}.{role}")
        axis = parse_floats((elem.find("axis").get("xyz") if elem.find("axis") is not None else None), 3,
                       path, f"{field}.axis.xyz", default="1 0 0")
        lower, upper, velocity, effort = -np.inf, np.inf, np.inf, np.inf
        if kind in MOVABLE_JOINT_TYPES:
            norm = np.linalg.norm(axis)
            if norm < 1e-9:
                raise RobotError("zero joint axis", source=path, field=f"{field}.axis.xyz")
            axis = axis / norm
            limit = elem.find("limit")
            if kind != "continuous":
                if limit is None:
                    raise RobotError("revolute/prismatic joint without <limit>", source=path, field=f"{field}.limit")
                lower = float(parse_floats(limit.get("lower"), 1, path, f"{field}.limit.lower", default="0")[0])
                upper = float(parse_floats(limit.get("upper"), 1, path, f"{field}.limit.upper", default="0")[0])
                if lower > upper:
                    raise RobotError(f"lower {lower} > upper {upper}", source=path, field=f"{field}.limit")
            if limit is not None:
                # an absent bound is no bound (many URDFs give only the position range)
                if limit.get("velocity") is not None:
                    velocity = float(parse_floats(limit.get("velocity"), 1, path, f"{field}.limit.velocity")[0])
                if limit.get("effort") is not None:
                    effort = float(parse_floats(limit.get("effort"), 1, path, f"{field}.limit.effort")[0])
        joints.append(UrdfJoint(name, kind, parent_name, child_name, parse_origin(elem.find("origin"), path, field),
                                axis, lower, upper, velocity, effort, _mimic(elem.find("mimic"), path, field)))
    movable = {j.name for j in joints if j.kind in MOVABLE_JOINT_TYPES}
    for joint in joints:
        if joint.mimic is not None and (joint.mimic.joint not in movable or joint.mimic.joint == joint.name):
            raise RobotError(f"mimics {joint.mimic.joint!r}, which is not another movable joint",
                             source=path, field=f"joint[{joint.name}].mimic.joint")
    children = [j.child for j in joints]
    if len(set(children)) != len(children):
        raise RobotError("a link is the child of two joints (not a tree)", source=path, field="joint")
    roots = [link.name for link in links if link.name not in children]
    if len(roots) != 1:
        raise RobotError(f"expected one root link, found {roots}", source=path)
    return UrdfRobot(path, root.get("name", path.stem), tuple(links), tuple(joints), roots[0])


def _absolutise_meshes(root: ET.Element, urdf_path: Path) -> None:
    for mesh in root.iter("mesh"):
        resolved = resolve_mesh_path(mesh.get("filename", ""), urdf_path.parent)
        if resolved is None:
            raise RobotError(f"mesh file not found: {mesh.get('filename')}", source=urdf_path, field="mesh.filename")
        mesh.set("filename", str(resolved))


def _read_xml(path: Path) -> ET.Element:
    if not path.is_file():
        raise RobotError("URDF file not found", source=path)
    try:
        return ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise RobotError(f"invalid XML: {exc}", source=path) from None


def assemble_urdf(arm_path: Path, *, remove_links: tuple[str, ...], hand_path: Path, mount_link: str,
                  mount_xyz: tuple[float, ...], mount_rpy: tuple[float, ...], name: str, cache_dir: Path,
                  hand_joint_damping: float | None = None) -> Path:
    """Write ``arm_path`` minus ``remove_links`` (and the joints touching them) plus ``hand_path``
    mounted on ``mount_link`` by a fixed joint, with absolute mesh paths, to ``cache_dir``.
    ``hand_joint_damping`` (if given) replaces the damping of every movable hand joint's
    ``<dynamics>`` (its friction is kept).

    The file name carries a hash of the content, so concurrent loads agree and stale files are
    never reused. Returns the path of the assembled URDF.
    """
    arm, hand = _read_xml(arm_path), _read_xml(hand_path)
    _absolutise_meshes(arm, arm_path)
    _absolutise_meshes(hand, hand_path)
    arm_links = {e.get("name") for e in arm.findall("link")}
    for link_name in remove_links:
        if link_name not in arm_links:
            raise RobotError(f"cannot remove unknown link {link_name!r}", source=arm_path, field="remove_links")
    if mount_link not in arm_links - set(remove_links):
        raise RobotError(f"mount link {mount_link!r} is not a link of the arm", source=arm_path, field="mount_link")
    for elem in list(arm):
        if elem.tag == "link" and elem.get("name") in remove_links:
            arm.remove(elem)
        elif elem.tag == "joint" and ({elem.find("parent").get("link"), elem.find("child").get("link")}
                                      & set(remove_links)):
            arm.remove(elem)
    hand_children = {e.find("child").get("link") for e in hand.findall("joint")}
    hand_roots = [e.get("name") for e in hand.findall("link") if e.get("name") not in hand_children]
    if len(hand_roots) != 1:
        raise RobotError(f"expected one root link, found {hand_roots}", source=hand_path)
    clash = arm_links & {e.get("name") for e in hand.findall("link")}
    if clash:
        raise RobotError(f"link names used by both arm and hand: {sorted(clash)}", source=hand_path)
    if hand_joint_damping is not None:
        for joint in hand.findall("joint"):
            if joint.get("type") in MOVABLE_JOINT_TYPES:
                dynamics = joint.find("dynamics")
                if dynamics is None:
                    dynamics = ET.SubElement(joint, "dynamics")
                dynamics.set("damping", repr(float(hand_joint_damping)))
    for elem in hand:
        arm.append(elem)
    mount = ET.SubElement(arm, "joint", name=f"{mount_link}_to_{hand_roots[0]}", type="fixed")
    ET.SubElement(mount, "parent", link=mount_link)
    ET.SubElement(mount, "child", link=hand_roots[0])
    ET.SubElement(mount, "origin", xyz=" ".join(repr(float(v)) for v in mount_xyz),
                  rpy=" ".join(repr(float(v)) for v in mount_rpy))
    arm.set("name", name)
    text = ET.tostring(arm, encoding="unicode")
    digest = hashlib.sha256(text.encode()).hexdigest()[:12]
    out = cache_dir / f"{name}-{digest}.urdf"
    if not out.is_file():
        write_text_atomic(out, '<?xml version="1.0"?>\n' + text + "\n")
    return out


def default_cache_dir() -> Path:
    """Folder for assembled URDFs: $GRASPPLAN_CACHE or $XDG_CACHE_HOME/graspplan (~/.cache/graspplan)."""
    base = os.environ.get("GRASPPLAN_CACHE")
    if base:
        return Path(base) / "urdf"
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "graspplan" / "urdf"
