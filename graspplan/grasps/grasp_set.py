"""GraspSet: the grasps synthesised for one (object mesh, hand, parameters), in the object frame.

Poses are stored as ``T_obj_palm`` (the frame the hand's kinematics hangs from, what
``Hand.close_until_contact`` takes); ``T_obj_tcp = T_obj_palm @ T_palm_tcp`` is derived, its z axis
being the approach direction. Contacts are stored flat with offsets (grasp ``i`` owns rows
``contact_offsets[i]:contact_offsets[i + 1]``), positions on the object surface and unit inward
normals, both in the object frame.

Serialisation: :meth:`GraspSet.save_npz` / :meth:`GraspSet.load_npz` round-trip exactly (the cache
format); :meth:`GraspSet.to_dict` gives a JSON-ready description for people and other tools.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, fields, replace
from pathlib import Path

import numpy as np

from graspplan.atomic import atomic_path
from graspplan.errors import InputError

FORMAT_VERSION = 1
QUALITY_FIELDS = ("epsilon_l1", "volume", "min_singular_value", "isotropy")
_ARRAY_FIELDS = (
    "T_obj_palm",
    "u",
    "preshape",
    "approach_obj",
    "roll",
    "standoff",
    "source",
    "hypothesis_index",
    "force_closure",
    *QUALITY_FIELDS,
    "contact_offsets",
    "contact_p_obj",
    "contact_n_obj",
    "contact_link",
)


@dataclass(frozen=True)
class GraspContact:
    """One contact of a stored grasp, object frame: position [m], unit inward normal, touching link."""

    p_obj: np.ndarray
    n_obj: np.ndarray
    link: str


@dataclass(frozen=True)
class Grasp:
    """One grasp of a :class:`GraspSet` (a view, built on demand by :meth:`GraspSet.grasp`).

    Attributes:
        index: row in the set.
        T_obj_palm, T_obj_tcp: (4, 4) hand poses in the object frame.
        preshape: the pre-shape the hand closed from.
        u: (n_actuated,) closed hand coordinates.
        contacts: the contacts, object frame.
        force_closure: verdict of the grasp-analysis core with the set's contact model.
        quality: quality measures by name (:data:`QUALITY_FIELDS`).
    """

    index: int
    T_obj_palm: np.ndarray
    T_obj_tcp: np.ndarray
    preshape: str
    u: np.ndarray
    contacts: tuple[GraspContact, ...]
    force_closure: bool
    quality: dict[str, float]


@dataclass(frozen=True)
class GraspSet:
    """Grasps of one object by one hand, object frame. Row ``i`` of every array is grasp ``i``.

    Attributes:
        hand_name, robot_name: the hand and the robot model it was loaded from.
        T_palm_tcp: (4, 4) the hand's grasp-centre frame in its palm frame.
        preshape_names: names indexed by ``preshape``.
        link_names: names indexed by ``contact_link``.
        contact_model, friction, torsional_friction: how contacts were analysed (friction unit-free,
            torsional friction [m]).
        center_of_mass: (3,) object frame [m], the torque reference of the quality measures.
        torque_scale: [m] torques are divided by (one value for the whole set, so quality measures
            of different grasps compare: the object's largest vertex distance from the centre of mass).
        key: content hash of (mesh, hand, parameters) the set was built from ("" if uncached).
        params: the synthesis parameters as JSON-ready data.
        n_hypotheses: how many hypotheses were evaluated.
        rejections: (reason, count) pairs for the hypotheses that did not become grasps.
        reason: why the set is empty ("" when it is not).
        T_obj_palm: (n, 4, 4); u: (n, n_actuated); preshape: (n,) int; approach_obj: (n, 3) unit;
        roll: (n,) [rad]; standoff: (n,) [m]; source: (n,) int (see hypotheses.SOURCES);
        hypothesis_index: (n,) row of the hypothesis each grasp came from;
        force_closure: (n,) bool; epsilon_l1, volume, min_singular_value, isotropy: (n,) float;
        contact_offsets: (n + 1,) int; contact_p_obj, contact_n_obj: (m, 3); contact_link: (m,) int.
    """

    hand_name: str
    robot_name: str
    T_palm_tcp: np.ndarray
    preshape_names: tuple[str, ...]
    link_names: tuple[str, ...]
    contact_model: str
    friction: float
    torsional_friction: float
    center_of_mass: np.ndarray
    torque_scale: float
    key: str
    params: dict
    n_hypotheses: int
    rejections: tuple[tuple[str, int], ...]
    reason: str
    T_obj_palm: np.ndarray
    u: np.ndarray
    preshape: np.ndarray
    approach_obj: np.ndarray
    roll: np.ndarray
    standoff: np.ndarray
    source: np.ndarray
    hypothesis_index: np.ndarray
    force_closure: np.ndarray
    epsilon_l1: np.ndarray
    volume: np.ndarray
    min_singular_value: np.ndarray
    isotropy: np.ndarray
    contact_offsets: np.ndarray
    contact_p_obj: np.ndarray
    contact_n_obj: np.ndarray
    contact_link: np.ndarray

    def __len__(self) -> int:
        return len(self.T_obj_palm)

    @property
    def T_obj_tcp(self) -> np.ndarray:
        """(n, 4, 4) grasp-centre poses in the object frame; z axis = approach direction."""
        return self.T_obj_palm @ self.T_palm_tcp

    def contacts_of(self, index: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(p_obj (k, 3), n_obj (k, 3), link index (k,)) of grasp ``index``."""
        start, stop = self.contact_offsets[index], self.contact_offsets[index + 1]
        return self.contact_p_obj[start:stop], self.contact_n_obj[start:stop], self.contact_link[start:stop]

    def grasp(self, index: int) -> Grasp:
        """Grasp ``index`` as a :class:`Grasp`."""
        if not 0 <= index < len(self):
            raise IndexError(f"grasp index {index} out of range for a set of {len(self)}")
        p, n, link = self.contacts_of(index)
        return Grasp(
            index=index,
            T_obj_palm=self.T_obj_palm[index],
            T_obj_tcp=self.T_obj_palm[index] @ self.T_palm_tcp,
            preshape=self.preshape_names[self.preshape[index]],
            u=self.u[index],
            contacts=tuple(GraspContact(p[k], n[k], self.link_names[link[k]]) for k in range(len(p))),
            force_closure=bool(self.force_closure[index]),
            quality={name: float(getattr(self, name)[index]) for name in QUALITY_FIELDS},
        )

    def grasp_dict(self, index: int) -> dict:
        """JSON-ready description of grasp ``index`` (object frame)."""
        g = self.grasp(index)
        return {
            "index": g.index,
            "T_obj_tcp": g.T_obj_tcp.tolist(),
            "T_obj_palm": g.T_obj_palm.tolist(),
            "preshape": g.preshape,
            "u": g.u.tolist(),
            "approach_obj": self.approach_obj[index].tolist(),
            "standoff": float(self.standoff[index]),
            "force_closure": g.force_closure,
            "quality": g.quality,
            "contacts": [{"p_obj": c.p_obj.tolist(), "n_obj": c.n_obj.tolist(), "link": c.link} for c in g.contacts],
        }

    def summary_dict(self) -> dict:
        """The set's metadata, JSON-ready."""
        return {
            "format_version": FORMAT_VERSION,
            "hand_name": self.hand_name,
            "robot_name": self.robot_name,
            "T_palm_tcp": self.T_palm_tcp.tolist(),
            "preshape_names": list(self.preshape_names),
            "link_names": list(self.link_names),
            "contact_model": self.contact_model,
            "friction": self.friction,
            "torsional_friction": self.torsional_friction,
            "center_of_mass": self.center_of_mass.tolist(),
            "torque_scale": self.torque_scale,
            "key": self.key,
            "params": self.params,
            "n_hypotheses": self.n_hypotheses,
            "rejections": dict(self.rejections),
            "reason": self.reason,
            "n_grasps": len(self),
        }

    def to_dict(self) -> dict:
        """Metadata plus every grasp, JSON-ready."""
        return {**self.summary_dict(), "grasps": [self.grasp_dict(i) for i in range(len(self))]}

    def save_npz(self, path: str | os.PathLike) -> None:
        """Write the set to ``path`` (.npz) atomically; :meth:`load_npz` reads it back exactly."""
        arrays = {name: getattr(self, name) for name in _ARRAY_FIELDS}
        meta = self.summary_dict()
        with atomic_path(path) as tmp, tmp.open("wb") as stream:
            np.savez(stream, meta=np.array(json.dumps(meta)), **arrays)

    @classmethod
    def load_npz(cls, path: str | os.PathLike) -> GraspSet:
        """Read a set written by :meth:`save_npz`. A file of another format version is an InputError."""
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as data:
                meta = json.loads(str(data["meta"]))
                arrays = {name: data[name] for name in _ARRAY_FIELDS}
        except (OSError, KeyError, ValueError) as exc:
            raise InputError(f"not a readable grasp set ({exc})", source=path) from None
        if meta.get("format_version") != FORMAT_VERSION:
            raise InputError(
                f"grasp set format {meta.get('format_version')} (expected {FORMAT_VERSION})", source=path
            )
        return cls(
            hand_name=meta["hand_name"],
            robot_name=meta["robot_name"],
            T_palm_tcp=np.asarray(meta["T_palm_tcp"], float),
            preshape_names=tuple(meta["preshape_names"]),
            link_names=tuple(meta["link_names"]),
            contact_model=meta["contact_model"],
            friction=float(meta["friction"]),
            torsional_friction=float(meta["torsional_friction"]),
            center_of_mass=np.asarray(meta["center_of_mass"], float),
            torque_scale=float(meta["torque_scale"]),
            key=meta["key"],
            params=meta["params"],
            n_hypotheses=int(meta["n_hypotheses"]),
            rejections=tuple((str(k), int(v)) for k, v in meta["rejections"].items()),
            reason=meta["reason"],
            **arrays,
        )

    def subset(self, index: np.ndarray) -> GraspSet:
        """The grasps at ``index`` (int array, in that order), contacts re-packed; metadata kept."""
        index = np.asarray(index, dtype=np.int64)
        counts = np.diff(self.contact_offsets)[index]
        ranges = [np.arange(self.contact_offsets[i], self.contact_offsets[i + 1]) for i in index]
        rows = np.concatenate(ranges).astype(np.int64) if ranges else np.zeros(0, dtype=np.int64)
        per_grasp_fields = _ARRAY_FIELDS[: _ARRAY_FIELDS.index("contact_offsets")]
        per_grasp = {name: getattr(self, name)[index] for name in per_grasp_fields}
        return replace(
            self,
            **per_grasp,
            contact_offsets=np.concatenate([[0], np.cumsum(counts)]).astype(np.int64),
            contact_p_obj=self.contact_p_obj[rows],
            contact_n_obj=self.contact_n_obj[rows],
            contact_link=self.contact_link[rows],
        )

    def equals(self, other: GraspSet) -> bool:
        """True if every field of ``other`` is identical (arrays compared exactly)."""
        for f in fields(self):
            a, b = getattr(self, f.name), getattr(other, f.name)
            if isinstance(a, np.ndarray):
                if a.shape != b.shape or a.dtype != b.dtype or not np.array_equal(a, b):
                    return False
            elif a != b:
                return False
        return True
