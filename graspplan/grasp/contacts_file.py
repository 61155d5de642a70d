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
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass

from graspplan.errors import ConfigError, ContactError, InputError
from graspplan.grasp.analysis import GraspAnalysis, analyze
from graspplan.grasp.contact import Contact
from graspplan.schema import StrictModel, load_yaml_model


class ContactEntry(StrictModel):
    """One contact as written in the file (checked further by :class:`Contact`)."""

    position: list[float]
    normal: list[float]
    model: str
    friction: float = 0.0
    torsional_friction: float = 0.0


class ContactsFile(StrictModel):
    """Schema of a contacts file."""

    center_of_mass: list[float] | None = None
    torque_scale: float | None = None
    cone_edges: int = 8
    external_wrench: list[float] | None = None
    min_normal_force: float = 0.0
    contacts: list[ContactEntry]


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

