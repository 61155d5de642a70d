"""Contacts files: a grasp to analyse, as YAML.

```yaml
center_of_mass: [0, 0, 0]        # optional, default origin
torque_scale: 0.05               # optional, metres
cone_edges: 8                    # optional
external_wrench: [0, 0, -4.9, 0, 0, 0]   # optional; 3 numbers in 2D
min_normal_force: 0.0            # optional, newtons
contacts:                        # 2D or 3D follows from the length of position
  - {position: [0.05, 0, 0], normal: [-1, 0, 0], model: point_friction, friction: 0.5}
```

Every problem comes back as a :class:`~graspplan.errors.ConfigError` or
:class:`~graspplan.errors.ContactError` naming the file and the key, e.g.
``grasp.yaml: contacts[2].normal: must be a non-zero finite 3-vector``.

Ranges: coordinates within +-100 m, friction in [0, 10], torsional friction in [0, 0.1] m,
torque_scale in [1e-4, 100] m, forces and torques within +-1e6 (N, N m), at most MAX_CONTACTS
contacts and cone_edges in [3, 16] (:data:`graspplan.ranges.MAX_CONE_EDGES`); the exact L-inf
epsilon (``epsilon_linf``) takes at most MAX_LINF_CONTACTS contacts.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable
from dataclasses import dataclass

from typing import Annotated

from pydantic import AfterValidator, ConfigDict, Field

from graspplan.errors import ConfigError, ContactError, InputError
from graspplan.grasp.analysis import GraspAnalysis, analyze
from graspplan.grasp.contact import Contact
from graspplan.ranges import MAX_CONE_EDGES, MAX_COORDINATE_M, MAX_FRICTION, MAX_TORSIONAL_FRICTION_M
from graspplan.schema import StrictModel, load_yaml_model

# Force [N] and torque [N m] components of loads: a hand holds newtons, not meganewtons.
MAX_LOAD = 1e6
# The wrench-space hull is over contacts x cone_edges points: 64 soft fingers at 16 edges take
# about 20 s on a loaded 2-core machine.
MAX_CONTACTS = 64
# epsilon_linf enumerates choices of faces of up to six contacts' polytopes: 4 soft fingers at 8
# cone edges already take two minutes, 6 point contacts two and a half.
MAX_LINF_CONTACTS = 4


def _at_most(limit: float):
    """A check that a finite number's magnitude is at most ``limit``. Non-finite values, lengths and
    signs are left to :class:`Contact` and :func:`analyze`, whose messages say what a grasp needs."""
    def check(value: float) -> float:
        if math.isfinite(value) and abs(value) > limit:
            raise ValueError(f"expected a magnitude of at most {limit:g}, got {value!r}")
        return value

    return AfterValidator(check)


Coordinate = Annotated[float, _at_most(MAX_COORDINATE_M)]
Load = Annotated[float, _at_most(MAX_LOAD)]


class _ContactsModel(StrictModel):
    # finiteness is checked by Contact and analyze (see _at_most)
    model_config = ConfigDict(allow_inf_nan=True)  # merged into StrictModel's config


class ContactEntry(_ContactsModel):
    """One contact as written in the file (checked further by :class:`Contact`)."""

    position: list[Coordinate]
    normal: list[Coordinate]
    model: str
    friction: Annotated[float, _at_most(MAX_FRICTION)] = 0.0
    torsional_friction: Annotated[float, _at_most(MAX_TORSIONAL_FRICTION_M)] = 0.0


class ContactsFile(_ContactsModel):
    """Schema of a contacts file."""

    center_of_mass: list[Coordinate] | None = None
    torque_scale: Annotated[float, _at_most(MAX_COORDINATE_M)] | None = None
    cone_edges: Annotated[int, Field(le=MAX_CONE_EDGES)] = 8
    external_wrench: list[Load] | None = None
    min_normal_force: Annotated[float, _at_most(MAX_LOAD)] = 0.0
    contacts: Annotated[list[ContactEntry], Field(max_length=MAX_CONTACTS)]


@dataclass(frozen=True, eq=False)
class GraspProblem:
    """A grasp read from a contacts file, ready for :func:`~graspplan.grasp.analysis.analyze`."""

    source: str
    contacts: tuple[Contact, ...]
    center_of_mass: tuple[float, ...] | None
    torque_scale: float | None
    cone_edges: int
    external_wrench: tuple[float, ...] | None
    min_normal_force: float

    def analyze(self, metrics: Iterable[str] | None = None) -> GraspAnalysis:
        """Analyse the grasp; input errors name this file."""
        metrics = None if metrics is None else tuple(metrics)
        if metrics is not None and "epsilon_linf" in metrics and len(self.contacts) > MAX_LINF_CONTACTS:
            raise ConfigError(f"epsilon_linf takes at most {MAX_LINF_CONTACTS} contacts (its exact computation grows "
                              f"combinatorially), this grasp has {len(self.contacts)}", source=self.source,
                              field="contacts")
        try:
            return analyze(
                self.contacts,
                center_of_mass=self.center_of_mass,
                torque_scale=self.torque_scale,
                cone_edges=self.cone_edges,
                external_wrench=self.external_wrench,
                min_normal_force=self.min_normal_force,
                metrics=metrics,
            )
        except InputError as exc:  # name the file; a bad parameter in a file is a ConfigError
            kind = ContactError if isinstance(exc, ContactError) else ConfigError
            raise kind(exc.message, source=self.source, field=exc.field) from None


def _optional_tuple(values: list[float] | None) -> tuple[float, ...] | None:
    return None if values is None else tuple(values)


def _check_coefficients_used(entry: ContactEntry) -> None:
    """A coefficient the model ignores is most likely a mistake in a hand-written file."""
    if entry.model == "frictionless" and entry.friction > 0.0:
        raise ContactError("a frictionless contact takes no friction; use model point_friction", field="friction")
    if entry.model in ("frictionless", "point_friction") and entry.torsional_friction > 0.0:
        raise ContactError("only a soft_finger contact takes torsional_friction", field="torsional_friction")


def load_contacts_file(path: str | os.PathLike) -> GraspProblem:
    """Read and validate a contacts file.

    Raises:
        ConfigError: missing file, broken YAML, unknown key, wrong type.
        ContactError: an invalid contact, naming ``contacts[i].<field>``.
    """
    data = load_yaml_model(ContactsFile, path)
    contacts = []
    for index, entry in enumerate(data.contacts):
        try:
            _check_coefficients_used(entry)
            contacts.append(Contact(**entry.model_dump()))
        except ContactError as exc:
            raise ContactError(exc.message, source=path, field=f"contacts[{index}].{exc.field}") from None
    return GraspProblem(
        source=str(path),
        contacts=tuple(contacts),
        center_of_mass=_optional_tuple(data.center_of_mass),
        torque_scale=data.torque_scale,
        cone_edges=data.cone_edges,
        external_wrench=_optional_tuple(data.external_wrench),
        min_normal_force=data.min_normal_force,
    )

