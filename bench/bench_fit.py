"""The fit's cost (no Blender): per model, a fit to the model's own rendering over the
direction set, and one Jacobian's p + 1 evaluations two ways side by side: one program with
the parameters as run-time inputs (what the fit does) against a program compiled per
parameter vector with the values folded in.

    .venv-bpy5.3/bin/python bench/bench_fit.py [--repeats 5] [--json]
    .venv-bpy5.3/bin/python bench/bench_fit.py --material [--rounds 3]

--material: every bundled model fitted to one glossy material (Cook-Torrance's rendering,
specular 0.6, roughness 0.2, IOR 1.6, over the direction set, as a Principled BSDF's
measurement would be), the fit's wall time per model, the median of --rounds (run it from
another tree of the project for a "before": it imports the core next to it).
"""

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from addon.core import fit_coordinates, fitting, models  # noqa: E402

CASES = {
    "lambert": {"diffuse": (0.2, 0.5, 0.7)},
    "phong": {"specular": (0.2, 0.2, 0.2), "shininess": 30.0},
    "blinn_phong": {"specular": (0.2, 0.2, 0.2), "shininess": 80.0},
    "cook_torrance": {"specular": (0.6, 0.6, 0.6), "roughness": 0.2, "ior": 1.6},
}


def best(function, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def material_fits(rounds: int) -> None:
    registry = models.registry()
    samples = fitting.synthetic_samples(registry["cook_torrance"], {
        "specular": (0.6, 0.6, 0.6), "roughness": 0.2, "ior": 1.6})
    print(f"numpy {np.__version__}; every model fitted to Cook-Torrance (specular 0.6, "
          f"roughness 0.2, IOR 1.6), {len(samples)} samples; median of {rounds} rounds")
    print("| model | fit (s) | evaluations | relative RMSE after |")
    print("|---|---:|---:|---:|")
    for model in models.bundled():
        times, result = [], None
        for _ in range(rounds):
            start = time.perf_counter()
            result = fitting.fit(model, samples, {})
            times.append(time.perf_counter() - start)
        print(f"| {model.id} | {sorted(times)[len(times) // 2]:.2f} | {result.evaluations} | "
              f"{result.error_after:.4f} |", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--material", action="store_true")
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    if args.material:
        material_fits(args.rounds)
        return
    registry = models.registry()
    rows = []
    for model_id, truth in CASES.items():
        model = registry[model_id]
        samples = fitting.synthetic_samples(model, truth)
        resolved = model.resolve(truth)
        free = fitting._float_inputs(model, fitting.fitted_inputs(model))
        evaluate = fitting._Evaluator(model, resolved, free, samples)
        x = fit_coordinates.vector(model, resolved, free)
        vectors = np.repeat(x[None], len(x) + 1, axis=0)
        stacked = best(lambda: evaluate(vectors), args.repeats)

        def folded():
            for k, v in enumerate(vectors):  # a new value each time: no program cache hit
                params = {**resolved, **fit_coordinates.unpack(model, v * (1 + 1e-9 * (k + 1)), free)}
                fitting.evaluate(model, params, samples)
        single = best(folded, args.repeats)
        start = time.perf_counter()
        result = fitting.fit(model, samples, {})
        seconds = time.perf_counter() - start
        rows.append({"model": model_id, "samples": len(samples), "parameters": len(x),
                     "jacobian_stacked_ms": stacked * 1e3, "jacobian_per_vector_ms": single * 1e3,
                     "ratio": single / stacked, "fit_seconds": seconds,
                     "evaluations": result.evaluations, "error_after": result.error_after})
    if args.json:
        print(json.dumps(rows, indent=2))
        return
    print("| model | samples | parameters | Jacobian, varying parameters (ms) | compiled per vector (ms) "
          "| ratio | fit (s) | evaluations | relative RMSE after |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['model']} | {r['samples']} | {r['parameters']} | "
              f"{r['jacobian_stacked_ms']:.1f} | {r['jacobian_per_vector_ms']:.1f} | "
              f"{r['ratio']:.2f}x | {r['fit_seconds']:.2f} | {r['evaluations']} | "
              f"{r['error_after']:.1e} |")


if __name__ == "__main__":
    main()
