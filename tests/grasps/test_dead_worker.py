"""Grasp-set synthesis on two workers whose process for one chunk dies (SIGKILL, as the OOM killer
or a segfault in a C library ends it) raises :class:`~graspplan.errors.WorkerDied` naming the
hypotheses of that chunk, instead of waiting forever for them, and stops the other worker.

The chunk of 4 hypotheses (the last, 40-43 of 44 in chunks of 8) kills its worker; the others are
evaluated as usual, by the worker's evaluator.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import time

import pytest

from graspplan.errors import WorkerDied
from graspplan.grasps import SynthesisParams, build_grasp_set, synthesis
from tests.deadline import deadline

GUARD_S = 180


def evaluate_or_die_on_the_short_chunk(hyps):
    if len(hyps) == 4:
        os.kill(os.getpid(), signal.SIGKILL)
    return synthesis._WORKER.evaluate(hyps)


def test_a_worker_that_dies_on_a_chunk_ends_the_synthesis(barrett, box_mesh, monkeypatch):
    monkeypatch.setattr(synthesis, "_evaluate_in_worker", evaluate_or_die_on_the_short_chunk)
    params = SynthesisParams(seed=3, n_normal=24, box_step=None, max_hypotheses=44, chunk_size=8)
    with deadline(GUARD_S, "grasp synthesis after a worker died"):
        with pytest.raises(WorkerDied) as raised:
            build_grasp_set(barrett, box_mesh, params, workers=2)
    assert raised.value.exitcode == -signal.SIGKILL
    assert str(raised.value).endswith(
        f"died (signal 9, SIGKILL) while evaluating grasp hypotheses 40-43 of 44 for hand '{barrett.hand.name}'")
    stop = time.monotonic() + 30
    while multiprocessing.active_children() and time.monotonic() < stop:
        time.sleep(0.1)
    assert multiprocessing.active_children() == []
