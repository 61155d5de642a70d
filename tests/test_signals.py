"""graspplan.signals: interruptions raise, clean-up is not cut short, landing waits, pools stop."""

import ctypes
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from graspplan import signals


def test_a_signal_in_the_block_raises_interrupted_and_later_ones_wait_for_the_clean_up():
    previous = signal.getsignal(signal.SIGTERM)
    with pytest.raises(signals.Interrupted) as info:
        with signals.handled():
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)  # interrupted at once
    assert info.value.exit_code == 143 and info.value.name == "SIGTERM"
    assert signal.getsignal(signal.SIGTERM) is previous  # restored


def test_after_the_first_signal_further_ones_are_ignored_and_it_stays_recorded():
    with signals.handled():
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(5)
        except signals.Interrupted:
            os.kill(os.getpid(), signal.SIGINT)  # a second Ctrl-C during the clean-up: ignored
            time.sleep(0.05)
        assert signals.received().exit_code == 130
        with pytest.raises(signals.Interrupted):  # even if a library swallowed the exception
            signals.check()


def test_a_deferred_signal_is_acted_on_as_the_section_ends():
    done = []
    with pytest.raises(signals.Interrupted):
        with signals.handled():
            with signals.deferred():
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(0.05)
                done.append("the section ran to its end")
            time.sleep(5)
    assert done == ["the section ran to its end"]


def test_after_finish_a_signal_interrupts_nothing():
    with signals.handled():
        signals.finish()
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.05)
    assert signals.received() is None


def swallow_a_ctrl_c() -> None:
    """A Ctrl-C that arrives while a ctypes callback runs (as rtree's bulk loading does inside
    trimesh): ctypes reports the callback's exception as unraisable and drops it."""

    @ctypes.CFUNCTYPE(None)
    def callback():
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(5)  # interrupted at once, inside the callback

    callback()


def test_an_interruption_a_ctypes_callback_drops_is_recorded_and_not_printed(capfd):
    with signals.handled():
        swallow_a_ctrl_c()  # returns: the exception went nowhere
        assert signals.received().name == "SIGINT"
    assert capfd.readouterr().err == ""


def test_other_unraisable_errors_still_reach_the_previous_hook(monkeypatch):
    reported = []

    def hook(report):
        reported.append(report.exc_value)

    monkeypatch.setattr(sys, "unraisablehook", hook)

    @ctypes.CFUNCTYPE(None)
    def failing():
        raise ValueError("a real error in a callback")

    with signals.handled():
        failing()
        swallow_a_ctrl_c()
        assert signals.received() is not None
    assert [str(error) for error in reported] == ["a real error in a callback"]
    assert sys.unraisablehook is hook and signals.received() is None  # restored, and forgotten after the block


POOL = textwrap.dedent("""
    import multiprocessing, sys, time
    from graspplan import signals

    signals.ignore_interrupts_if_spawned()  # as graspplan.cli does when a spawned worker imports it

    def nap(seconds):
        time.sleep(seconds)
        return seconds

    if __name__ == "__main__":
        with signals.handled():
            try:
                with signals.worker_pool(2, context=multiprocessing.get_context(sys.argv[1])) as pool:
                    print(*(p.pid for p in pool._pool), flush=True)
                    pool.map(nap, [60, 60])
            except signals.Interrupted as exc:
                print("stopped", exc.name, flush=True)
                sys.exit(exc.exit_code)
""")


@pytest.mark.parametrize("method", ["fork", "spawn"])
def test_ctrl_c_to_the_process_group_stops_the_pool_without_a_traceback(tmp_path, method):
    script = tmp_path / "pool.py"
    script.write_text(POOL)
    proc = subprocess.Popen([sys.executable, str(script), method], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    workers = [int(pid) for pid in proc.stdout.readline().split()]
    time.sleep(3.0)  # the workers are inside their task
    os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C at a terminal does: every process of the group gets it
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and out.strip() == "stopped SIGINT"
    assert "Traceback" not in err and err == ""
    for pid in workers:  # terminated, not waited for (their tasks would take a minute)
        assert not os.path.exists(f"/proc/{pid}") or open(f"/proc/{pid}/stat").read().split()[2] == "Z"


def _report_set_up(barrier, reports) -> None:
    """A pool initializer (importable): reports this worker's SIGINT handler, then waits for the others."""
    reports.put((os.getpid(), signal.getsignal(signal.SIGINT) == signal.SIG_IGN))
    barrier.wait()


@pytest.mark.parametrize("method", ["fork", "spawn"])
def test_a_pools_initializer_may_take_the_contexts_barrier_and_queue_and_runs_after_the_signal_set_up(method):
    # a spawned worker's initializer is pickled as the worker is spawned, which multiprocessing's
    # synchronisation objects require, and unpickled only once SIGINT is ignored
    import multiprocessing

    context = multiprocessing.get_context(method)
    reports = context.SimpleQueue()
    with signals.worker_pool(2, _report_set_up, (context.Barrier(2), reports), context) as pool:
        pids = {p.pid for p in pool._pool}
        assert sorted(pool.map(abs, [-1, -2])) == [1, 2]
    seen = dict(reports.get() for _ in range(2))
    assert set(seen) == pids and all(seen.values())  # both set up (past the barrier), SIGINT ignored in each
