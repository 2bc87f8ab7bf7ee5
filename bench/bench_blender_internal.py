"""Blender Internal (2.79): how closely the numpy pass follows the independent float64
restatement of shadeoutput.c (tests/core/bi_reference.py), per shader pair, in float64 and
float32, as a fraction of the brightest value (2.79 defaults and the tests' variant).

    .venv-bpy5.3/bin/python bench/bench_blender_internal.py

The node groups' per-pixel agreement with the numpy pass in Cycles is printed by
    .venv-bpy5.3/bin/python -m pytest tests/blender/test_nodes.py -k blender_internal -s
"""

import itertools
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.core import test_blender_internal as t  # noqa: E402


def main():
    print("| diffuse | specular | defaults f64 | defaults f32 | variant f64 | variant f32 |")
    print("|---|---|---:|---:|---:|---:|")
    worst = {}
    for diffuse, specular in itertools.product(t.DIFFUSE, t.SPECULAR):
        cells = []
        for variant in (False, True):
            params = {"diffuse_shader": diffuse, "specular_shader": specular,
                      **(t.VARIANT if variant else {})}
            want = t.expected(params)
            peak = np.abs(want).max()
            for dtype in (np.float64, np.float32):
                error = float(np.abs(t.shaded(params, dtype) - want).max() / peak)
                cells.append(f"{error:.1e}")
                key = (dtype.__name__,)
                worst[key] = max(worst.get(key, 0.0), error)
        print(f"| {diffuse} | {specular} | " + " | ".join(cells) + " |")
    for (name,), error in worst.items():
        print(f"worst {name}: {error:.2e} of the peak")


if __name__ == "__main__":
    main()
