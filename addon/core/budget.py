"""Memory a job will need, estimated from its inputs before it starts, and the budget it
must fit in. A job over budget is refused with the estimate instead of growing until the
machine swaps (docs/limits.md).

The constants were measured on this project's sample scenes with the bpy 5.0.1 wheel
(peak resident memory of ``python -m addon ...`` at two sizes, the difference divided by
the size difference): see docs/limits.md for the commands.
"""

from __future__ import annotations

import os

#: A bpy process with a small scene open, before any job (measured: 280-310 MB).
BASE_BYTES = 320 * 1024**2
#: Per pixel of one render: the software rasterizer's buffers (measured 232 B/px) and
#: Cycles' (82 B/px): the larger, rounded up.
BYTES_PER_PIXEL = 250
#: Per pixel of each comparison cell kept for the sheet (linear image, coverage, display).
BYTES_PER_CELL_PIXEL = 40
#: Per face of a subdivided mesh while it is shaded and rendered (measured ~1.5 KB at
#: level 5 of a 128-face sphere).
BYTES_PER_FACE = 1600
#: Per face corner of the scene's meshes (evaluated, modifiers applied) while a job holds
#: them: Blender's own mesh, the world-space copy, normals and the rasterizer's triangles.
#: Measured: a 250k and a 1M quad grid (1M and 4M corners) at 64x48, peak 0.93 -> 2.39 GB
#: (render) and 1.04 -> 2.49 GB (compare, one cell): 488 and 493 bytes a corner.
BYTES_PER_CORNER = 512
#: The default budget: this fraction of the memory available when the job starts.
DEFAULT_FRACTION = 0.5


class OverBudget(ValueError):
    """A job whose estimate exceeds the budget: the message has both numbers."""


def available_bytes() -> int:
    """Memory available now (Linux: MemAvailable), else the physical memory."""
    try:
        with open("/proc/meminfo") as info:
            for line in info:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 8 * 1024**3


def budget_bytes(max_gigabytes: float | None = None) -> int:
    """The budget: ``max_gigabytes`` when given, else DEFAULT_FRACTION of what is available."""
    if max_gigabytes is not None:  # finite and bounded: checked by the command line
        return int(max_gigabytes * 1024**3)
    return int(available_bytes() * DEFAULT_FRACTION)


def render_bytes(width: int, height: int, cells: int = 0, corners: int = 0) -> int:
    """One render of width x height at a time, plus ``cells`` images kept for a sheet, of
    a scene whose meshes have ``corners`` face corners in all."""
    pixels = int(width) * int(height)
    return (BASE_BYTES + pixels * (BYTES_PER_PIXEL + cells * BYTES_PER_CELL_PIXEL)
            + int(corners) * BYTES_PER_CORNER)


def subdivision_bytes(faces: int, level: int, corners: int = 0) -> int:
    """A mesh of ``faces`` faces subdivided ``level`` times (each level makes 4 of each),
    in a scene whose meshes have ``corners`` face corners in all."""
    return (BASE_BYTES + int(faces) * 4 ** int(level) * BYTES_PER_FACE
            + int(corners) * BYTES_PER_CORNER)


def gigabytes(n: int) -> str:
    return f"{n / 1024**3:.1f} GB"


def check(estimate: int, budget: int, what: str, raise_with: str) -> None:
    """OverBudget when ``estimate`` > ``budget``; ``raise_with`` says how to raise it."""
    if estimate > budget:
        raise OverBudget(f"{what} needs about {gigabytes(estimate)} of memory, more than the "
                         f"budget of {gigabytes(budget)} ({raise_with})")
