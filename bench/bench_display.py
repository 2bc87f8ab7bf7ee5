"""Benchmark of the sheet's display step: N linear images of W x H through a view transform,
three ways side by side in one run.

    .venv-bpy5.3/bin/python bench/bench_display.py [--size 320x240] [--count 19] [--view AgX]

- Blender: ``addon.blender.reading.colour.display`` (the images stacked into float Images, saved by
  ``Image.save_render`` as 8-bit PNG through the view, read back by Blender): what the
  sheet uses.
- OCIO: ``addon.core.colour.to_display`` with OpenColorIO's Python bindings and Blender's
  config, image by image (the core's path without Blender).
- sRGB curve: the hand-written Standard curve, image by image (what the sheet used before;
  it can show Standard only).

Prints the best of ``--repeats`` runs of each in ms and their ratios, and the largest
difference between the Blender and the OCIO results in levels of 255.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import bpy  # noqa: E402
import numpy as np  # noqa: E402

from addon.blender.reading import colour as bcol  # noqa: E402
from addon.core import colour  # noqa: E402


def best(fn, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - start)
    return min(times), result


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", default="320x240", help="W x H of each image")
    parser.add_argument("--count", type=int, default=19, help="images (a 6 x 3 sheet + reference)")
    parser.add_argument("--view", default="AgX", help="view transform for Blender and OCIO")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    w, h = (int(v) for v in args.size.lower().split("x"))
    rng = np.random.default_rng(0)
    images = {k: (rng.random((h, w, 3)) * 4).astype(np.float32) for k in range(args.count)}
    scene = bpy.context.scene
    view = colour.ViewSettings(args.view)
    config = bcol.config_path()
    t_blender, by_blender = best(lambda: bcol.display(images, scene, view), args.repeats)
    rows = [("Blender save_render", t_blender)]
    if colour.ocio() is not None:
        t_ocio, by_ocio = best(lambda: {k: colour.to_display(v, view, config)
                                        for k, v in images.items()}, args.repeats)
        rows.append(("OCIO bindings", t_ocio))
        apart = max(int(np.abs(by_blender[k].astype(int) - by_ocio[k]).max()) for k in images)
    else:
        apart = None
    t_curve, _ = best(lambda: {k: colour.to_display(v) for k, v in images.items()},
                      args.repeats)
    rows.append(("sRGB curve (Standard)", t_curve))
    print(f"bpy {bpy.app.version_string}: {args.count} images of {w} x {h}, view {args.view}, "
          f"best of {args.repeats}")
    print("| path | ms | / Blender |")
    print("|---|---:|---:|")
    for name, seconds in rows:
        print(f"| {name} | {seconds * 1e3:.0f} | {seconds / t_blender:.2f} |")
    if apart is not None:
        print(f"Blender vs OCIO bindings: at most {apart} level(s) of 255 apart")
    return 0


if __name__ == "__main__":
    sys.exit(main())
