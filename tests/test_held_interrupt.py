"""Ctrl-C held off while a campaign journals and counts a case (uvpilot.campaign.held_interrupt), in a
process with other threads, where blocking SIGINT in the main thread does not hold it off."""

from __future__ import annotations

import os
import signal
import socket
import threading

import pytest

from uvpilot.campaign.held_interrupt import held_interrupt


@pytest.fixture
def default_sigint():
    """Python's own SIGINT handler (KeyboardInterrupt) for the test, whatever the suite was started with:
    a shell starts a background job with SIGINT ignored, and Python then keeps it ignored."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


@pytest.fixture
def ignored_sigint():
    """SIGINT ignored, as in a job a shell started in the background."""
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    yield
    signal.signal(signal.SIGINT, previous)


@pytest.fixture
def sigint():
    """Ctrl-C as a campaign gets it: a process with another thread that leaves SIGINT unblocked (started
    before any test blocks it: a thread inherits its creator's mask), as ProcessPoolExecutor's queue thread.
    The function returns once the signal's C handler has run, in whichever thread the kernel chose (it
    writes to the wakeup socket); Python acts on it at the main thread's next instruction."""
    stop = threading.Event()
    t = threading.Thread(target=stop.wait)
    t.start()
    r, w = socket.socketpair()
    w.setblocking(False)
    r.settimeout(60.0)  # a signal no handler caught writes nothing: fail then, do not hang
    old_fd = signal.set_wakeup_fd(w.fileno())

    def send() -> None:
        os.kill(os.getpid(), signal.SIGINT)
        assert r.recv(1) == bytes([signal.SIGINT])

    yield send
    signal.set_wakeup_fd(old_fd)
    r.close()
    w.close()
    stop.set()
    t.join()


def test_an_interrupt_in_the_block_is_raised_when_the_block_ends(default_sigint, sigint):
    steps = []
    with pytest.raises(KeyboardInterrupt):
        with held_interrupt():
            steps.append("journalled")
            sigint()
            steps.append("counted")
        steps.append("after")  # never: the held interrupt is raised as the block ends
    assert steps == ["journalled", "counted"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # the handler is put back


def test_without_an_interrupt_the_block_runs_and_nothing_is_raised(default_sigint):
    with held_interrupt():
        x = sum(range(10))
    assert x == 45 and signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_blocking_the_signal_in_the_main_thread_does_not_hold_it_off(default_sigint, sigint):
    # why held_interrupt replaces the handler: the mask the campaign used before let this through
    steps = []
    held = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        with pytest.raises(KeyboardInterrupt):
            steps.append("journalled")
            sigint()
            steps.append("counted")
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, held)
    assert steps == ["journalled"]


def test_an_ignored_interrupt_stays_ignored_after_the_block(ignored_sigint, sigint):
    # a campaign started in the background: the block still runs whole, and the signal it noted is
    # raised into the handler that was there, which ignores it
    steps = []
    with held_interrupt():
        steps.append("journalled")
        sigint()
        steps.append("counted")
    steps.append("after")
    assert steps == ["journalled", "counted", "after"]
    assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
