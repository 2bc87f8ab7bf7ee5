"""What Blender prints to the process's stdout and stderr ("Read blend:", "Saved:", its own
error lines): held back so that a command says one clear line of its own
(``captured_output``), or sent to stderr so that stdout carries only a report
(``stdout_to_stderr``)."""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile


class Captured:
    """The text written while captured; ``last_line`` for an error message."""

    text = ""

    @property
    def last_line(self) -> str:
        lines = [line.strip() for line in self.text.splitlines() if line.strip()]
        return lines[-1] if lines else ""


@contextlib.contextmanager
def captured_output():
    """Send file descriptors 1 and 2 (C code writes there, below Python's sys.stdout) to a
    temporary file for the duration; ``Captured.text`` has what was written. Where the
    descriptors cannot be duplicated (an embedded console) nothing is captured."""
    captured = Captured()
    try:
        sys.stdout.flush()
        sys.stderr.flush()
        saved = (os.dup(1), os.dup(2))
    except (OSError, ValueError, AttributeError):
        yield captured
        return
    with tempfile.TemporaryFile() as sink:
        try:
            os.dup2(sink.fileno(), 1)
            os.dup2(sink.fileno(), 2)
            yield captured
        finally:
            for stream in (sys.stdout, sys.stderr):
                try:
                    stream.flush()
                except (OSError, ValueError):
                    pass
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)
            sink.seek(0)
            captured.text = sink.read().decode("utf-8", "replace")


@contextlib.contextmanager
def stdout_to_stderr():
    """Send what is written to file descriptor 1 (Blender's own "Read blend" and "Saved"
    lines) to stderr for the duration, so stdout carries only the report (``--json``)."""
    try:
        sys.stdout.flush()
        saved = os.dup(1)
    except (OSError, ValueError, AttributeError):
        yield
        return
    try:
        os.dup2(2, 1)
        yield
    finally:
        try:
            sys.stdout.flush()
        except (OSError, ValueError):
            pass
        os.dup2(saved, 1)
        os.close(saved)
