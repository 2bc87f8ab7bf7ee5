"""float32 against float64 on many well-conditioned random points, per model.

    .venv-bpy5.3/bin/python bench/bench_precision.py [--points 200000] [--json]

'Well-conditioned' is defined in tests/core/test_stability.py (no point near a kink of
max(0, .), lights at least 0.1 away). Prints the largest and the 99.9th-percentile relative
error, relative to each point's brightest channel.
"""

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from addon.core import Light, View, bundled, shade_points  # noqa: E402
from tests.core.test_stability import relative_error, well_conditioned  # noqa: E402

CASES = {
    "lambert": {},
    "phong": {"shininess": 32.0},
    "blinn_phong": {"shininess": 32.0},
    "cook_torrance": {"roughness": 0.3},
    "cook_torrance (m = 0.1, modern, schlick)": {"roughness": 0.1, "normalization": "modern",
                                                  "fresnel": "schlick"},
}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=200_000)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    rng = np.random.default_rng(2026)
    P = rng.uniform(-10, 10, (args.points, 3)).astype(np.float32)
    N = rng.normal(size=(args.points, 3)).astype(np.float32)
    lights = [Light("POINT", 2000.0, position=(12.0, -8.0, 15.0)),
              Light("SUN", 3.0, direction=(-0.3, 0.4, -1.0)),
              Light("AREA", 3000.0, position=(-15.0, 10.0, 12.0), direction=(1.0, -0.5, -1.0))]
    view = View(position=(5.0, -25.0, 10.0))
    rows = []
    for label, params in CASES.items():
        model = bundled()[label.split(" ")[0]]
        ok = well_conditioned(P.astype(np.float64), N.astype(np.float64), lights, view, 0)
        f32 = shade_points(model, P, N, lights, view, params).colors
        f64 = shade_points(model, P.astype(np.float64), N.astype(np.float64), lights, view,
                           params, dtype=np.float64).colors
        err = relative_error(f32[ok].astype(np.float64), f64[ok])
        rows.append({"model": label, "points": int(ok.sum()), "max": float(err.max()),
                     "p99.9": float(np.percentile(err, 99.9)),
                     "median": float(np.median(err))})
    if args.json:
        print(json.dumps(rows, indent=2))
        return
    print(f"{'model':<42}{'points':>9}{'max rel':>11}{'p99.9':>11}{'median':>11}")
    for r in rows:
        print(f"{r['model']:<42}{r['points']:>9}{r['max']:>11.2e}{r['p99.9']:>11.2e}"
              f"{r['median']:>11.2e}")


if __name__ == "__main__":
    main()
