"""The scene YAML schema (``envs/scenes/*.yaml``).

A scene names the robot, the pose of its base, one target object and any number of obstacles.
Every object has exactly one geometry: a mesh file with a scale, or a primitive. Lengths are metres,
angles radians, masses kilograms. Poses are ``xyz`` plus ``rpy`` (roll, pitch, yaw about the fixed
x, y, z axes, i.e. R = Rz(yaw) Ry(pitch) Rx(roll)), mapping object to world coordinates.

Example::

    name: tabletop_clutter
    robot: panda_gripper
    base: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
    target:
      name: mug
      mesh: {path: "pybullet_data:objects/mug_col.obj", scale: 1.0}
      pose: {xyz: [0.55, 0.0, 0.45], rpy: [0, 0, 0]}
      mass: 0.3
      friction: 0.8
    obstacles:
      - name: table
        primitive: {type: box, extents: [0.8, 1.2, 0.05]}
        pose: {xyz: [0.55, 0, 0.4]}
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from graspplan.ranges import (MAX_ANGLE_RAD, MAX_COORDINATE_M, MAX_FRICTION, MAX_MASS_KG, MAX_SIZE_M,
                              MAX_TORSIONAL_FRICTION_M, MIN_SIZE_M)
from graspplan.schema import StrictModel

Coordinate = Annotated[float, Field(ge=-MAX_COORDINATE_M, le=MAX_COORDINATE_M)]
Angle = Annotated[float, Field(ge=-MAX_ANGLE_RAD, le=MAX_ANGLE_RAD)]
Size = Annotated[float, Field(ge=MIN_SIZE_M, le=MAX_SIZE_M)]
# A mesh's scale converts its file's unit to metres (0.001 for millimetres, 0.015 for pybullet's
# random blobs); the scaled mesh must then be a valid object size (checked when it is loaded).
Scale = Annotated[float, Field(ge=1e-6, le=1e4)]
# Each obstacle takes part in the pairwise start-overlap check (surface samples tested against
# every other object) and in every collision query of the planners.
MAX_OBSTACLES = 256


Xyz = Annotated[list[Coordinate], Field(min_length=3, max_length=3)]
Rpy = Annotated[list[Angle], Field(min_length=3, max_length=3)]
Sizes3 = Annotated[list[Size], Field(min_length=3, max_length=3)]
Scales3 = Annotated[list[Scale], Field(min_length=3, max_length=3)]


class PoseSpec(StrictModel):
    """A rigid transform: translation ``xyz`` [m], each within +-MAX_COORDINATE_M, and fixed-axis
    ``rpy`` [rad], each within one turn either way."""

    xyz: Xyz = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    rpy: Rpy = Field(default_factory=lambda: [0.0, 0.0, 0.0])


class MeshSpec(StrictModel):
    """A mesh file and its scale (one factor, or one per axis, each in [1e-6, 1e4]).

    ``path`` is relative to the scene file, absolute, or ``pybullet_data:<path>`` inside the
    installed pybullet_data package. ``convex_hull: true`` makes the object its mesh's convex hull
    on purpose (for a mesh known not to be watertight, without the warning that guess gets).
    """

    path: str = Field(min_length=1)
    scale: Scale | Scales3 = 1.0
    convex_hull: bool = False


class BoxSpec(StrictModel):
    type: Literal["box"]
    extents: Sizes3  # full side lengths [m]


class SphereSpec(StrictModel):
    type: Literal["sphere"]
    radius: Size


class CylinderSpec(StrictModel):
    type: Literal["cylinder"]
    radius: Size
    height: Size  # along the object's z axis, centred on the origin


class CapsuleSpec(StrictModel):
    type: Literal["capsule"]
    radius: Size
    height: Size  # length of the cylindrical part along z (total = height + 2 radius)


PrimitiveSpec = Annotated[
    BoxSpec | SphereSpec | CylinderSpec | CapsuleSpec, Field(discriminator="type")
]


class ObjectSpec(StrictModel):
    """One object: geometry (``mesh`` xor ``primitive``), pose and physical properties.

    Sizes are in [MIN_SIZE_M, MAX_SIZE_M] = [0.1 mm, 100 m]. ``mass`` [kg] is in [0, 1000]; 0
    means static (obstacles), the target needs a positive mass. ``friction`` (Coulomb, unit-free)
    is in [0, 10], ``torsional_friction`` [m] in [0, 0.1] (see :mod:`graspplan.ranges`).
    """

    name: str = Field(min_length=1)
    mesh: MeshSpec | None = None
    primitive: PrimitiveSpec | None = None
    pose: PoseSpec = Field(default_factory=PoseSpec)
    mass: Annotated[float, Field(ge=0.0, le=MAX_MASS_KG)] = 0.0
    friction: Annotated[float, Field(ge=0.0, le=MAX_FRICTION)] = 0.5
    torsional_friction: Annotated[float, Field(ge=0.0, le=MAX_TORSIONAL_FRICTION_M)] = 0.0

    @model_validator(mode="after")
    def _one_geometry(self) -> ObjectSpec:
        if (self.mesh is None) == (self.primitive is None):
            raise ValueError("give exactly one of 'mesh' or 'primitive'")
        return self


class TargetSpec(ObjectSpec):
    """The object to grasp: like an obstacle but it must have a mass."""

    mass: Annotated[float, Field(gt=0.0, le=MAX_MASS_KG)]


class SceneSpec(StrictModel):
    """A whole scene file (at most MAX_OBSTACLES obstacles)."""

    name: str = Field(min_length=1)
    robot: str = Field(min_length=1)
    base: PoseSpec = Field(default_factory=PoseSpec)
    q_start: list[float] | None = Field(default=None, max_length=64)  # (n_dof,) rad/m; default: the robot's q_home
    target: TargetSpec
    obstacles: list[ObjectSpec] = Field(default_factory=list, max_length=MAX_OBSTACLES)

    @model_validator(mode="after")
    def _unique_names(self) -> SceneSpec:
        names = [self.target.name] + [o.name for o in self.obstacles]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise ValueError(f"object names must be unique, repeated: {', '.join(duplicates)}")
        return self
