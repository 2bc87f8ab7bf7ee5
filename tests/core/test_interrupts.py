"""Ctrl+C for the command line: raised at once outside ``deferred``, recorded inside it and
raised when it ends; the handler installed only for the duration, and not at all where
SIGINT is ignored or off the main thread."""

import os
import signal
import threading
import time

import pytest

from addon.core import interrupts


def press_ctrl_c():
    os.kill(os.getpid(), signal.SIGINT)
    for _ in range(100):  # the handler runs in the main thread between bytecodes
        time.sleep(0.001)


def test_ctrl_c_is_raised_at_once_outside_a_deferred_block():
    before = signal.getsignal(signal.SIGINT)
    with pytest.raises(KeyboardInterrupt):
        with interrupts.handled():
            press_ctrl_c()
            pytest.fail("Ctrl+C was not raised")
    assert signal.getsignal(signal.SIGINT) is before
    assert not interrupts.requested()


def test_ctrl_c_inside_a_deferred_block_is_raised_when_it_ends():
    reached = []
    with interrupts.handled():
        with pytest.raises(KeyboardInterrupt):
            with interrupts.deferred():
                press_ctrl_c()
                reached.append(interrupts.requested())
        assert reached == [True]  # the block went on to its end
        with pytest.raises(KeyboardInterrupt):  # and a later safe point still sees it
            interrupts.check()
    assert not interrupts.requested()  # handled() ends by forgetting it
    interrupts.check()  # nothing to raise


def test_nothing_is_installed_where_sigint_is_ignored():
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with interrupts.handled():
            assert signal.getsignal(signal.SIGINT) == signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, previous)


def test_off_the_main_thread_handled_is_a_no_op():
    seen = []

    def worker():
        with interrupts.handled():
            seen.append(signal.getsignal(signal.SIGINT))

    before = signal.getsignal(signal.SIGINT)
    thread = threading.Thread(target=worker)
    thread.start()
    thread.join()
    assert seen == [before]
