"""Headless Chromium for the tests and benchmarks that check pages in a real browser.

Chromium runs with a fresh profile, no network services, no GPU. Pages log nothing on
success, so every console line (an uncaught error included) is returned to the caller,
parsed from Chromium's ``--enable-logging=stderr`` output.

    dom, console = dump_dom(url)            the page's DOM after load, and its console lines
    console = screenshot(url, path, size)   a PNG of the page
    dom, console = capture(url, path, size) both, from one page load
"""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest

CHROMIUM = shutil.which("chromium") or ("/usr/bin/chromium" if Path("/usr/bin/chromium").exists()
                                        else None)

FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--hide-scrollbars", "--enable-logging=stderr", "--v=0")

needs_chromium = pytest.mark.skipif(
    CHROMIUM is None, reason="Chromium is not installed (apt-get install -y chromium); the "
                             "page is not checked in a browser")

_CONSOLE = re.compile(r":CONSOLE[^\]]*\] (.*)$")


def run(url: str, *args: str, timeout: float = 120) -> tuple[str, list[str]]:
    """Open ``url`` with ``args``: (stdout, console lines)."""
    if CHROMIUM is None:
        raise RuntimeError("Chromium is not installed (apt-get install -y chromium)")
    with tempfile.TemporaryDirectory(prefix="sm_chromium_") as profile:
        result = subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}", *args, url],
                                capture_output=True, text=True, timeout=timeout)
    console = [m[1] for m in map(_CONSOLE.search, result.stderr.splitlines()) if m]
    return result.stdout, console


def dump_dom(url: str, *args: str, timeout: float = 120) -> tuple[str, list[str]]:
    """The DOM after the page's load event (scripts run synchronously are done)."""
    return run(url, "--dump-dom", *args, timeout=timeout)


def screenshot(url: str, path, size=(1200, 1400), *args: str, timeout: float = 120) -> list[str]:
    """Write a PNG of the page at ``size`` (width, height) to ``path``; the console lines."""
    return capture(url, path, size, *args, timeout=timeout)[1]


def capture(url: str, path, size=(1200, 1400), *args: str,
            timeout: float = 120) -> tuple[str, list[str]]:
    """A screenshot as ``screenshot`` and the DOM as ``dump_dom``, from one page load."""
    return run(url, "--dump-dom", f"--window-size={size[0]},{size[1]}", f"--screenshot={path}",
               *args, timeout=timeout)
