"""The timed joint trajectory every planner returns: samples at a control rate, in labelled segments."""

from __future__ import annotations

import io
import math
import os
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from graspplan.atomic import atomic_path
from graspplan.errors import InputError
from graspplan.timing.validation import as_float_array

if TYPE_CHECKING:
    from scipy.interpolate import CubicHermiteSpline

CSV_MAGIC = "# graspplan trajectory v1"
_LABEL_FORBIDDEN = set(",;:\n\r#")


class Segment(NamedTuple):
    """A labelled run of samples ``start..end`` (both inclusive) of a :class:`Trajectory`.

    Consecutive segments share their junction sample: ``segments[i].end == segments[i + 1].start``.
    """

    label: str
    start: int
    end: int


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Joint positions, velocities and accelerations sampled at increasing times.

    Attributes:
        t: sample times in s, shape (k,), ``t[0] == 0`` and strictly increasing.
        q: joint positions in rad (revolute) or m (prismatic), shape (k, n).
        qd: joint velocities in rad/s or m/s, shape (k, n).
        qdd: joint accelerations in rad/s^2 or m/s^2, shape (k, n).
        segments: labelled parts ("transit", "approach", "close", "lift", ...) covering all samples
            in order; see :class:`Segment`.
        max_deviation: upper bound, in joint-space Euclidean distance (rad/m mixed as given), on how
            far the motion (between samples too) strays from the piecewise-linear path it was timed
            along; 0 for motions exactly on it.

    The arrays are stored as read-only float64 copies.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    segments: tuple[Segment, ...]
    max_deviation: float = 0.0

    def __post_init__(self) -> None:
        source = "Trajectory"
        t = _frozen_array(self.t, "t", source)
        q = _frozen_array(self.q, "q", source)
        if t.ndim != 1 or t.size < 1:
            raise InputError(f"expected shape (k,) with k >= 1, got {t.shape}", source=source, field="t")
        if q.ndim != 2 or q.shape[0] != t.size or q.shape[1] < 1:
            raise InputError(f"expected shape ({t.size}, n), got {q.shape}", source=source, field="q")
        arrays = {"t": t, "q": q}
        for name in ("qd", "qdd"):
            arrays[name] = _frozen_array(getattr(self, name), name, source)
            if arrays[name].shape != q.shape:
                raise InputError(f"expected shape {q.shape}, got {arrays[name].shape}", source=source, field=name)
        for name, array in arrays.items():
            if not np.all(np.isfinite(array)):
                raise InputError("expected finite values", source=source, field=name)
        if t[0] != 0.0 or np.any(np.diff(t) <= 0.0):
            raise InputError("expected t[0] == 0 and strictly increasing times", source=source, field="t")
        deviation = float(self.max_deviation)
        if not math.isfinite(deviation) or deviation < 0.0:
            raise InputError(f"expected a finite number >= 0, got {self.max_deviation!r}", source=source,
                             field="max_deviation")
        for name, array in arrays.items():
            object.__setattr__(self, name, array)
        object.__setattr__(self, "segments", _check_segments(self.segments, t.size))
        object.__setattr__(self, "max_deviation", deviation)

    @classmethod
    def at_rest(cls, q: np.ndarray, label: str) -> Trajectory:
        """A single-sample trajectory holding configuration ``q`` (shape (n,)) at rest."""
        q = np.asarray(q, dtype=np.float64)[None, :]
        zeros = np.zeros_like(q)
        return cls(t=[0.0], q=q, qd=zeros, qdd=zeros, segments=(Segment(label, 0, 0),))

    @property
    def duration(self) -> float:
        """Time of the last sample in s."""
        return float(self.t[-1])

    @property
    def dof(self) -> int:
        """Number of joints n."""
        return int(self.q.shape[1])

    def segment(self, label: str) -> Segment:
        """The first segment called ``label``."""
        for segment in self.segments:
            if segment.label == label:
                return segment
        known = ", ".join(s.label for s in self.segments)
        raise InputError(f"no segment {label!r}. Available segments: {known}", source="Trajectory",
                         field="segments")

    def sample(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Interpolate the state at time(s) ``t`` in s, each within ``[0, duration]``.

        Positions use cubic Hermite interpolation on (q, qd), velocities cubic Hermite on (qd, qdd)
        and accelerations linear interpolation, so each is consistent with its neighbours' samples.

        Returns:
            (q, qd, qdd), each shape (n,) for a scalar ``t`` or (m, n) for ``t`` of shape (m,).
        """
        times = np.asarray(t, dtype=np.float64)
        if times.ndim > 1 or not np.all(np.isfinite(times)):
            raise InputError("expected a finite time or a 1-d array of times", source="Trajectory.sample",
                             field="t")
        if np.any(times < 0.0) or np.any(times > self.duration):
            raise InputError(f"expected times within [0, {self.duration!r}] s", source="Trajectory.sample",
                             field="t")
        if self.t.size == 1:
            shape = times.shape + (self.dof,)
            return tuple(np.broadcast_to(a[0], shape).copy() for a in (self.q, self.qd, self.qdd))
        q_spline, qd_spline = self._splines
        qdd = np.stack([np.interp(times, self.t, column) for column in self.qdd.T], axis=-1)
        return q_spline(times), qd_spline(times), qdd

    @cached_property
    def _splines(self) -> tuple[CubicHermiteSpline, CubicHermiteSpline]:
        # Imported here: scipy.interpolate takes about a second to import, and only sampling needs it.
        from scipy.interpolate import CubicHermiteSpline

        return CubicHermiteSpline(self.t, self.q, self.qd), CubicHermiteSpline(self.t, self.qd, self.qdd)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready mapping (lists of floats); :meth:`from_dict` reads it back exactly."""
        return {
            "t": self.t.tolist(),
            "q": self.q.tolist(),
            "qd": self.qd.tolist(),
            "qdd": self.qdd.tolist(),
            "segments": [{"label": s.label, "start": s.start, "end": s.end} for s in self.segments],
            "max_deviation": self.max_deviation,
        }

    @classmethod
    def from_dict(cls, data: Any, *, source: str | os.PathLike | None = None) -> Trajectory:
        """Build a trajectory from :meth:`to_dict` output; InputError names the bad key."""
        if not isinstance(data, dict):
            raise InputError(f"expected a mapping, got {type(data).__name__}", source=source)
        keys = {"t", "q", "qd", "qdd", "segments", "max_deviation"}
        if set(data) != keys:
            missing, extra = sorted(keys - set(data)), sorted(set(data) - keys)
            raise InputError(f"expected keys {sorted(keys)}; missing {missing}, unknown {extra}", source=source)
        segments = data["segments"]
        if not isinstance(segments, list):
            raise InputError("expected a list of {label, start, end}", source=source, field="segments")
        parsed = []
        for i, entry in enumerate(segments):
            if not isinstance(entry, dict) or set(entry) != {"label", "start", "end"}:
                raise InputError("expected a mapping with keys label, start, end", source=source,
                                 field=f"segments[{i}]")
            parsed.append(Segment(entry["label"], entry["start"], entry["end"]))
        try:
            return cls(t=data["t"], q=data["q"], qd=data["qd"], qdd=data["qdd"], segments=tuple(parsed),
                       max_deviation=data["max_deviation"])
        except InputError as exc:
            raise InputError(exc.message, source=source, field=exc.field) from None

    def to_csv(self, path: str | os.PathLike) -> None:
        """Write the samples as CSV (atomically), one row per sample: t, q*, qd*, qdd*.

        Segments and ``max_deviation`` go in ``#`` header lines; floats are written with 17
        significant digits so :meth:`from_csv` reads back the identical trajectory.
        """
        n = self.dof
        columns = ["t"] + [f"{kind}{j}" for kind in ("q", "qd", "qdd") for j in range(n)]
        segments = ";".join(f"{s.label}:{s.start}:{s.end}" for s in self.segments)
        buffer = io.StringIO()
        buffer.write(f"{CSV_MAGIC}\n# max_deviation={self.max_deviation!r}\n# segments={segments}\n")
        buffer.write(",".join(columns) + "\n")
        np.savetxt(buffer, np.column_stack([self.t, self.q, self.qd, self.qdd]), fmt="%.17g", delimiter=",")
        with atomic_path(path) as tmp:
            tmp.write_text(buffer.getvalue(), encoding="utf-8")

    @classmethod
    def from_csv(cls, path: str | os.PathLike) -> Trajectory:
        """Read a file written by :meth:`to_csv`; InputError names the file and what is wrong."""
        path = Path(path)
        if not path.is_file():
            raise InputError("file not found", source=path)
        lines = path.read_text(encoding="utf-8").splitlines()
        if len(lines) < 5 or lines[0] != CSV_MAGIC:
            raise InputError(f"not a graspplan trajectory CSV (first line must be {CSV_MAGIC!r})", source=path)
        header = {}
        for line in lines[1:3]:
            key, sep, value = line.removeprefix("# ").partition("=")
            if not line.startswith("# ") or not sep:
                raise InputError(f"expected a '# key=value' header line, got {line!r}", source=path)
            header[key] = value
        if set(header) != {"max_deviation", "segments"}:
            raise InputError(f"expected header keys max_deviation and segments, got {sorted(header)}", source=path)
        columns = lines[3].split(",")
        n = (len(columns) - 1) // 3
        expected = ["t"] + [f"{kind}{j}" for kind in ("q", "qd", "qdd") for j in range(n)]
        if columns != expected or n < 1:
            raise InputError(f"expected columns t, q0.., qd0.., qdd0.., got {lines[3]!r}", source=path)
        try:
            data = np.loadtxt(lines[4:], delimiter=",", ndmin=2, dtype=np.float64)
            max_deviation = float(header["max_deviation"])
            segments = []
            for item in header["segments"].split(";"):
                label, start, end = item.split(":")
                segments.append(Segment(label, int(start), int(end)))
        except ValueError as exc:
            raise InputError(f"unreadable value: {exc}", source=path) from None
        if data.shape[1] != 1 + 3 * n:
            raise InputError(f"expected {1 + 3 * n} values per row, got {data.shape[1]}", source=path)
        try:
            return cls(t=data[:, 0], q=data[:, 1:1 + n], qd=data[:, 1 + n:1 + 2 * n], qdd=data[:, 1 + 2 * n:],
                       segments=tuple(segments), max_deviation=max_deviation)
        except InputError as exc:
            raise InputError(exc.message, source=path, field=exc.field) from None


def _frozen_array(value: Any, name: str, source: str) -> np.ndarray:
    array = as_float_array(value, name, source)
    array.flags.writeable = False
    return array


def _check_segments(segments: Any, k: int) -> tuple[Segment, ...]:
    """Segments must tile samples 0..k-1 in order, consecutive ones sharing their junction sample."""
    source, field = "Trajectory", "segments"
    try:
        parsed = tuple(Segment(*segment) for segment in segments)
    except TypeError:
        raise InputError("expected a sequence of (label, start, end)", source=source, field=field) from None
    if not parsed:
        raise InputError("expected at least one segment", source=source, field=field)
    previous_end = 0
    for i, (label, start, end) in enumerate(parsed):
        if not isinstance(label, str) or not label or _LABEL_FORBIDDEN & set(label):
            raise InputError(f"label {label!r}: expected a non-empty string without any of ,;:#", source=source,
                             field=f"segments[{i}]")
        if not all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in (start, end)):
            raise InputError("start and end must be integers", source=source, field=f"segments[{i}]")
        if start != previous_end or end < start:
            raise InputError(f"({start}, {end}): expected start == {previous_end} (previous end) and end >= start",
                             source=source, field=f"segments[{i}]")
        previous_end = end
    if previous_end != k - 1:
        raise InputError(f"last segment ends at {previous_end}, expected the last sample {k - 1}", source=source,
                         field=field)
    return tuple(Segment(label, int(start), int(end)) for label, start, end in parsed)
