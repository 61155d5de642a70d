"""Documented ranges of numeric parameters, shared by frozen dataclasses and the file schemas.

A dataclass field declared as ``step_size: float = ranged(0.3, gt=0, le=math.pi, why="...")``
carries its range in its metadata. :func:`check_ranges`, called from ``__post_init__``, checks
every such field (a finite number of the field's type inside the range), and
:func:`graspplan.experiment.config.section_model` gives the config section the same range, so a
YAML value out of range is refused at load with its key path and the range in the message.

A keyword argument of a function or class that is not a dataclass field has its :class:`Range`
declared here by name (e.g. :data:`FRICTION_MARGIN`) and checked with :func:`check_value`.

``why`` says where an upper bound comes from when it guards memory or time (a count, a rate, a
resolution) rather than physics.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass
from typing import Any

from graspplan.errors import InputError

# Physical bounds shared by the file schemas (scenes, robot specs, contacts files, parameters).
MAX_COORDINATE_M = 100.0
"""Positions [m]: an arm's workspace is a few metres; 100 m still catches millimetres given as metres."""
MIN_SIZE_M = 1e-4
"""Object sizes [m]: a tenth of a millimetre is below any feature the collision tolerances resolve."""
MAX_SIZE_M = 100.0
"""Object sizes [m], as MAX_COORDINATE_M."""
MAX_ANGLE_RAD = 2 * math.pi
"""Angles [rad] of poses: one turn either way."""
MAX_MASS_KG = 1000.0
"""Masses [kg]: a hand lifts a few kilograms; 1000 kg is room for heavy movable obstacles."""
MAX_FRICTION = 10.0
"""Coulomb coefficients: real materials stay below about 2; 10 is room for soft rubber."""
MAX_TORSIONAL_FRICTION_M = 0.1
"""Soft-finger torsional coefficients [m]: about the radius of a finger's contact patch."""
MAX_CONE_EDGES = 16
"""Sides of the pyramid standing in for a friction cone: 16 are within 2% of the cone (cos(pi/16)),
and the wrench-space hull, over contacts x cone_edges points in up to 6 dimensions, grows steeply
with them (8 soft fingers: 3 s at 8 edges, 40 s at 32 on a loaded 2-core machine)."""


@dataclass(frozen=True)
class Range:
    """Bounds of a number: ``ge``/``gt`` below, ``le``/``lt`` above (None: unbounded that side).

    Attributes:
        why: the reason for the bounds, when it is not the quantity's physics.
        integer: the number is an integer (also implied by an integer default).
    """

    ge: float | None = None
    gt: float | None = None
    le: float | None = None
    lt: float | None = None
    why: str = ""
    integer: bool = False

    def field_kwargs(self) -> dict[str, float]:
        """The bounds as pydantic ``Field`` keyword arguments."""
        return {name: getattr(self, name) for name in ("ge", "gt", "le", "lt") if getattr(self, name) is not None}

    def contains(self, value: float) -> bool:
        return (math.isfinite(value)
                and (self.ge is None or value >= self.ge) and (self.gt is None or value > self.gt)
                and (self.le is None or value <= self.le) and (self.lt is None or value < self.lt))

    def describe(self) -> str:
        """The range in words, e.g. ``a finite number in (0, 3.14159]``, ``an integer in [1, 100]``."""
        low = f"[{self.ge:g}" if self.ge is not None else (f"({self.gt:g}" if self.gt is not None else "(-inf")
        high = f"{self.le:g}]" if self.le is not None else (f"{self.lt:g})" if self.lt is not None else "inf)")
        return f"{'an integer' if self.integer else 'a finite number'} in {low}, {high}"


FRICTION_MARGIN = Range(ge=0.0, lt=1.0)
"""Share of the friction held back when finger forces are planned (the forces are solved with the
friction times 1 - margin): 0 plans up to the cones' edges; 1 would plan with no friction at all."""
FRICTION_SCALE = Range(gt=0.0, le=1.0)
"""Factor on every contact's friction the finger forces are solved with (1 - FRICTION_MARGIN):
above 1 would plan forces outside the friction cones; 0 leaves no friction to hold with."""


def ranged(default: Any, *, ge: float | None = None, gt: float | None = None, le: float | None = None,
           lt: float | None = None, why: str = "", integer: bool = False) -> Any:
    """A dataclass field with ``default`` and a documented range (see the module docstring). A
    default of None makes None a valid value too (e.g. "no limit")."""
    integer = integer or (isinstance(default, int) and not isinstance(default, bool))
    return dataclasses.field(default=default, metadata={"range": Range(ge, gt, le, lt, why, integer)})


def field_range(field: dataclasses.Field) -> Range | None:
    """The range a dataclass field was declared with, or None."""
    return field.metadata.get("range")


def _admits(bounds: Range, value: Any) -> bool:
    """``value`` is a number of the range's type (an integer if it is one; never a bool) inside it."""
    kind = numbers.Integral if bounds.integer else numbers.Real
    return not isinstance(value, bool) and isinstance(value, kind) and bounds.contains(value)


def check_ranges(obj: Any) -> None:
    """ValueError naming the first ranged field of dataclass instance ``obj`` whose value is not a
    finite number of its declared type inside its range."""
    for field in dataclasses.fields(obj):
        bounds = field_range(field)
        if bounds is None:
            continue
        value = getattr(obj, field.name)
        if value is None and field.default is None:
            continue
        if not _admits(bounds, value):
            none = " or None" if field.default is None else ""
            raise ValueError(f"{field.name}: expected {bounds.describe()}{none}, got {value!r}")


def check_value(value: Any, bounds: Range, *, field: str, source: str | None = None) -> float:
    """``value`` as a float (an int for an integer range) if it is a finite number of the range's
    type inside ``bounds``.

    Raises:
        InputError: naming ``source`` and ``field``, the range expected and the value given.
    """
    if not _admits(bounds, value):
        raise InputError(f"expected {bounds.describe()}, got {value!r}", source=source, field=field)
    return int(value) if bounds.integer else float(value)
