"""The Ctrl-C machinery of ``simulation._interrupt`` in this process (no subprocess)."""

from __future__ import annotations

import os
import signal
import threading

import pytest

from tavc_sched.simulation.batch import _interrupt


@pytest.fixture(autouse=True)
def python_default_handler():
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def test_a_ctrl_c_while_workers_start_is_delivered_when_they_have_started():
    reached = []
    with pytest.raises(KeyboardInterrupt):
        with _interrupt.sigint_blocked():
            os.kill(os.getpid(), signal.SIGINT)
            reached.append("the end of the block")  # not cut short
    assert reached == ["the end of the block"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_a_ctrl_c_taken_by_another_thread_is_deferred_too():
    # A thread started before the block (a BLAS pool's, say) does not block SIGINT; the
    # signal sent to it still runs Python's handler in the main thread, which must not
    # raise in the middle of starting a worker.
    go, done = threading.Event(), threading.Event()
    other = threading.Thread(target=lambda: (go.wait(10), done.set()), daemon=True)
    other.start()
    reached = []
    with pytest.raises(KeyboardInterrupt):
        with _interrupt.sigint_blocked():
            signal.pthread_kill(other.ident, signal.SIGINT)
            go.set()
            done.wait(10)
            for _ in range(10_000):  # bytecodes at which a handler would run
                pass
            reached.append("the end of the block")
    assert reached == ["the end of the block"]


def test_after_the_first_ctrl_c_the_next_ones_do_nothing():
    _interrupt.install_handler()
    with pytest.raises(KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(10_000):
            pass
    assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    os.kill(os.getpid(), signal.SIGINT)  # ignored: nothing is raised


def test_a_process_that_ignores_sigint_keeps_ignoring_it():
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a shell's background job
    _interrupt.install_handler()
    assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    with _interrupt.sigint_blocked():
        pass
    assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
