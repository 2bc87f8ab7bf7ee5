"""Shared by the whole suite."""

import signal

# A shell without job control starts a background job with SIGINT ignored (POSIX), and
# Python then leaves it ignored; the suite presses Ctrl+C (tests/core/test_interrupts.py,
# the command line's interrupted renders in subprocesses). Give the session Python's own
# handler back: its subprocesses then start with the default, as under a terminal.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
