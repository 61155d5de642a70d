"""OMPL process-wide settings: log level and seeding.

Facts about the ``ompl`` 2.x PyPI package (nanobind bindings) this module designs around:

- OMPL logs through its own handler at Info level by default; :func:`quiet_ompl` lowers it.
- Every OMPL RNG (one per planner, sampler and path simplifier) takes its seed from a process-wide
  seed generator when it is constructed. ``RNG.setSeed`` re-seeds that generator; after the first
  RNG exists OMPL logs an error ("Changing seed now will not lead to deterministic sampling") but
  still re-seeds it, so objects constructed *afterwards* get the same seeds again.
  :func:`seed_ompl` therefore re-seeds with the message silenced, and callers construct every OMPL
  planner and simplifier of a query after calling it (tests check same seed, same path).
- nanobind prints "leaked instances" at interpreter exit for OMPL objects still alive then; the
  module exposes no ``set_leak_warnings``. graspplan keeps OMPL objects local to one query and never
  stores a Python callable that refers back to an OMPL object inside OMPL (a reference cycle through
  C++ that Python's GC cannot break), so nothing is alive at exit.
- ``ProblemDefinition.getStartState(i)`` hands its state to Python with ownership (freeing it twice:
  a crash); read start states through ``Planner.getPlannerInputStates().nextStart()`` instead.
"""

from __future__ import annotations

import numpy as np
from ompl import util as ou

_LEVELS = {
    "debug": ou.LOG_DEBUG,
    "info": ou.LOG_INFO,
    "warn": ou.LOG_WARN,
    "error": ou.LOG_ERROR,
    "none": ou.LOG_NONE,
}


def quiet_ompl(level: str = "warn") -> None:
    """Set OMPL's log level: one of debug, info, warn, error, none."""
    try:
        ou.setLogLevel(_LEVELS[level])
    except KeyError:
        raise ValueError(f"OMPL log level {level!r}: expected one of {', '.join(_LEVELS)}") from None


def ompl_seed_from(seed: int) -> int:
    """Map a config seed (any int >= 0) to OMPL's seed: a non-zero 32-bit integer (0 means 'random')."""
    return int(np.random.SeedSequence(seed).generate_state(1, dtype=np.uint32)[0]) or 1


def seed_ompl(seed: int) -> None:
    """Re-seed OMPL's seed generator from ``seed``; construct the query's OMPL objects after this."""
    previous = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)  # the "already started" error is expected: see the module docstring
    try:
        ou.RNG.setSeed(ompl_seed_from(seed))
    finally:
        ou.setLogLevel(previous)
