"""What the physics verdict reports: one result per hold test, the perturbed trials, the verdict.

All are frozen dataclasses with ``to_dict`` / ``from_dict`` (plain JSON values, for plan.json and
bench tables); ``from_dict`` refuses a missing or unknown key with an :class:`InputError` naming the
source and the key path.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

from graspplan.errors import InputError
from graspplan.sim.world import Penetration

HELD = "held"

LIFT_HOLD, GRAVITY_6DIR, SHAKE, TRANSPORT = "lift_hold", "gravity_6dir", "shake", "transport"
HOLD_TESTS = (LIFT_HOLD, GRAVITY_6DIR, SHAKE, TRANSPORT)
"""The hold tests, in the order they run; ``held`` needs the first two (rule 9)."""


def _check_keys(cls, data, source, field: str) -> None:
    names = {f.name for f in fields(cls)}
    if not isinstance(data, dict) or set(data) != names:
        got = sorted(data) if isinstance(data, dict) else type(data).__name__
        raise InputError(f"expected keys {sorted(names)}, got {got}", source=source, field=field)


@dataclass(frozen=True)
class HoldTest:
    """The outcome of one hold test.

    Attributes:
        name: one of :data:`HOLD_TESTS`.
        ran: False when the test could not run (e.g. nothing was held after the lift, or the
            transport leaves the arm's reach); ``reason`` says why, and ``held`` is False.
        held: the object stayed within the test's limits in the palm frame at every step of every part.
        reason: "held", or why not (the first part that failed and by how much).
        t_start_s: when the test starts on the clock of :attr:`PhysicsVerdict.moments` [s]: every
            test starts from the same state after the lift, and the clock runs them one after
            the other (each from that state), as the replay shows them.
        simulated_s: simulated time the test ran, all parts together [s].
        worst_slip_m: largest displacement of the object's centre of mass in the palm frame from
            its reference pose, over every step of every part [m].
        worst_rotation_deg: largest rotation of the object in the palm frame from its reference
            pose, over every step of every part [deg].
        parts: how many parts the test has (6 gravity directions, 3 shake axes, else 1).
        parts_held: how many of them held.
        failed_parts: the parts that did not hold ("+x", ... for gravity directions, "x", ... for
            shake axes, the test's name for a one-part test).
    """

    name: str
    ran: bool
    held: bool
    reason: str
    t_start_s: float
    simulated_s: float
    worst_slip_m: float
    worst_rotation_deg: float
    parts: int
    parts_held: int
    failed_parts: tuple[str, ...] = ()

    def to_dict(self) -> dict:
        return {**asdict(self), "failed_parts": list(self.failed_parts)}

    @classmethod
    def from_dict(cls, data: dict, *, source=None, field: str = "physics.tests") -> HoldTest:
        _check_keys(cls, data, source, field)
        return cls(**{**data, "failed_parts": tuple(data["failed_parts"])})


@dataclass(frozen=True)
class Trial:
    """One perturbed rerun of the verdict (rule 10).

    Attributes:
        held: the perturbed grasp was judged held (lift_hold and gravity_6dir).
        reason: "held" or why not.
        shift_m: (dx, dy) horizontal shift of the object [m].
        turn_deg: turn of the object about the vertical through its centre of mass [deg].
        friction_scale: factor on the object's friction (lateral and torsional).
        mass_scale: factor on the object's mass.
    """

    held: bool
    reason: str
    shift_m: tuple[float, float]
    turn_deg: float
    friction_scale: float
    mass_scale: float

    def to_dict(self) -> dict:
        return {**asdict(self), "shift_m": list(self.shift_m)}

    @classmethod
    def from_dict(cls, data: dict, *, source=None, field: str = "physics.trials") -> Trial:
        _check_keys(cls, data, source, field)
        return cls(**{**data, "shift_m": tuple(data["shift_m"])})


@dataclass(frozen=True)
class PhysicsVerdict:
    """The outcome of a physics validation (see :mod:`graspplan.sim.validate` for the rules).

    Attributes:
        success: the grasp is held: nothing failed before the lift, and lift_hold and
            gravity_6dir held (shake and transport are reported beside it).
        reason: "held", or the first rule that failed and why.
        engine: the physics engine that judged ("pybullet" or "mujoco").
        penetration_m: the deepest overlap found by the penetration checks (before anything moves
            and at the grasp moment), as a positive depth [m]; 0 when none exceeded the tolerance.
        penetration: the pair of that overlap, "body_a / body_b" ("" when none).
        push_m: largest displacement of the object's centre of mass from its settled pose before
            the fingers close [m].
        push_deg: largest rotation of the object from its settled pose before the fingers close [deg].
        lift_height_m: rise of the object's origin from its settled pose to the end of the lift [m].
        palm_lift_m: rise of the palm from the grasp moment to the end of the lift [m].
        n_contacts: hand-object contact points at the end of lift_hold (or when the run stopped).
        n_touching_links: hand links touching the object then.
        tests: the hold tests run (in :data:`HOLD_TESTS` order); empty when an earlier rule failed.
        moments: (name, simulated time [s]) of each phase start: "settle", "trajectory", "close",
            "grasp", then each hold test; the replay page marks them.
        simulated_s: simulated time of the whole run [s].
        trials: the perturbed reruns (empty when none were asked for).
    """

    success: bool
    reason: str
    engine: str
    penetration_m: float
    penetration: str
    push_m: float
    push_deg: float
    lift_height_m: float
    palm_lift_m: float
    n_contacts: int
    n_touching_links: int
    tests: tuple[HoldTest, ...]
    moments: tuple[tuple[str, float], ...]
    simulated_s: float
    trials: tuple[Trial, ...] = ()

    def test(self, name: str) -> HoldTest | None:
        """The result of hold test ``name``, or None if it was not reached."""
        return next((t for t in self.tests if t.name == name), None)

    @property
    def robust_hold_rate(self) -> float | None:
        """Share of the perturbed trials judged held (None without trials)."""
        return sum(t.held for t in self.trials) / len(self.trials) if self.trials else None

    @property
    def worst_slip_m(self) -> float:
        """Largest slip over the hold tests run [m] (nan when none ran)."""
        return max((t.worst_slip_m for t in self.tests if t.ran), default=math.nan)

    @property
    def worst_rotation_deg(self) -> float:
        """Largest rotation in the hand over the hold tests run [deg] (nan when none ran)."""
        return max((t.worst_rotation_deg for t in self.tests if t.ran), default=math.nan)

    def plan_moments(self, trajectory) -> tuple[tuple[str, float], ...]:
        """:attr:`moments` on the clock of the plan's ``trajectory`` [s] (its replay): the settle
        phase and the grip dwell, which the plan does not have, take no time there; the hold tests
        follow the trajectory's end one after the other, as on the verdict's clock."""
        moments = dict(self.moments)
        t_settle = moments.get("trajectory", 0.0)
        t_closed = float(trajectory.t[trajectory.segment("close").end])
        dwell = moments.get("grasp", t_settle + t_closed) - (t_settle + t_closed)
        first_test = min((t.t_start_s for t in self.tests), default=math.inf)
        out = []
        for name, t in self.moments:
            if name == "settle":
                continue
            if t >= first_test:
                t_plan = trajectory.duration + t - first_test
            elif t <= t_settle + t_closed:
                t_plan = max(t - t_settle, 0.0)
            else:  # the dwell collapses onto the end of "close"
                t_plan = max(t - t_settle - dwell, t_closed)
            out.append((name, t_plan))
        return tuple(out)

    def to_dict(self) -> dict:
        """Plain JSON-ready values (for plan.json and bench tables)."""
        data = {f.name: getattr(self, f.name) for f in fields(self)}
        data["tests"] = [t.to_dict() for t in self.tests]
        data["moments"] = [[name, t] for name, t in self.moments]
        data["trials"] = [t.to_dict() for t in self.trials]
        return data

    @classmethod
    def from_dict(cls, data: dict, *, source=None) -> PhysicsVerdict:
        """Inverse of :meth:`to_dict`; a missing or unknown key raises :class:`InputError`
        naming ``source`` (e.g. the plan.json file)."""
        _check_keys(cls, data, source, "physics")
        try:
            tests = tuple(HoldTest.from_dict(t, source=source, field=f"physics.tests[{i}]")
                          for i, t in enumerate(data["tests"]))
            trials = tuple(Trial.from_dict(t, source=source, field=f"physics.trials[{i}]")
                           for i, t in enumerate(data["trials"]))
            moments = tuple((str(name), float(t)) for name, t in data["moments"])
        except (TypeError, ValueError) as exc:
            raise InputError(f"malformed verdict: {exc}", source=source, field="physics") from None
        return cls(**{**data, "tests": tests, "trials": trials, "moments": moments})


def penetration_summary(found: tuple[Penetration, ...]) -> tuple[float, str]:
    """(depth [m] > 0, "body_a / body_b") of the deepest penetration, (0, "") if none."""
    if not found:
        return 0.0, ""
    deepest = min(found, key=lambda p: p.distance_m)
    return -deepest.distance_m, f"{deepest.body_a} / {deepest.body_b}"
