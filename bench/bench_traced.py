"""Traced parameters (no Blender): per point, the program found for a parameter value
against the program compiled with that value folded in, and what a parameter change costs
a core call.

    .venv-bpy5.3/bin/python bench/bench_traced.py [--points 1000000] [--rounds 7]

Per model, 4 point lights, unit normals, new parameters (every float and colour a little
off its default, Blinn-Phong-like shininess fractional) found in the cache of programs:
  traced ms   the program's run over --points points (32k chunks, as the pass), its
              constants the parameters' values computed at run time (0-d uniforms)
  folded ms   the program a fresh compile with those values folded in as constants builds
              (the same steps: tests/core/test_traced_parameters.py), run the same way
  ratio       traced / folded, medians of --rounds alternated runs
  lookup us   shading._program for a new value of the same shape: the structure's key,
              the uniform values, the guards (median of 200)
  light us    the same for the lights' power and colour changed instead (their settings
              are traced too; before, a light's energy changed compiled the program)
  compile ms  the same with the cache emptied first (what every new value cost before)
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from addon.core import Light, View, bundled, shading  # noqa: E402
from addon.core.looks import Look  # noqa: E402
from addon.core.program import Lowering, compile_shortest  # noqa: E402

LIGHTS = tuple(Light("POINT", 1000.0, position=p) for p in
               [(4.0, 1.0, 6.0), (-4.0, 3.0, 2.0), (1.0, -5.0, 3.0), (0.0, 4.0, -4.0)])
VIEW = View(position=(7.0, -7.0, 5.0))


def nudged(model, factor):
    params = {}
    for name, spec in model.inputs.items():
        if spec.type == "float" and spec.default != 0:
            params[name] = min(max(spec.default * factor + 1e-3 * factor, spec.min),
                               0.999 * spec.max)
        elif spec.type == "color" and any(spec.default):
            params[name] = tuple(min(c * factor, 0.999 * spec.max) if c else 0.0
                                 for c in spec.default)
    return params


def folded_program(look):
    uniforms = shading.placement(LIGHTS, VIEW)
    zeros = {k: tuple(0.0 if c == 0 else None for c in v) for k, v in uniforms.items()}
    expression = shading.radiance_expression(look, LIGHTS, VIEW, placed=False)

    def lower(rewrites):
        lowering = Lowering(varying=shading.VARYING, unit=("normal",), rewrites=rewrites,
                            uniform=zeros)
        normal = shading.ir.inp("normal", shading.ir.VECTOR)
        return [*lowering.lower(expression), *lowering.lower(shading.ir.make("dot", normal, normal))]
    return compile_shortest(lower), uniforms


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=1_000_000)
    ap.add_argument("--rounds", type=int, default=7)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    n = args.points
    normals = rng.normal(size=(n, 3)).astype(np.float32)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    inputs = {"P": 2 * normals, "normal": normals}
    print(f"numpy {np.__version__}, {n} points, 4 point lights, unit normals")
    print("| model | steps | traced ms | folded ms | traced / folded | lookup us | light us "
          "| compile ms |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for model in bundled():
        options = {"with_normal_length": True, "unit_normals": True}
        shading._program(Look(model, nudged(model, 1.01)), LIGHTS, VIEW, **options)
        look = Look(model, nudged(model, 1.02))
        traced, values = shading._program(look, LIGHTS, VIEW, **options)
        folded, uniforms = folded_program(look)
        times = {"traced": [], "folded": []}
        for _ in range(args.rounds):
            for name, run in (("traced", lambda: traced.run(inputs, n, np.float32, 32768,
                                                            values=values)),
                              ("folded", lambda: folded.run(inputs, n, np.float32, 32768,
                                                            uniforms=uniforms))):
                start = time.perf_counter()
                run()
                times[name].append(time.perf_counter() - start)
        median = {k: float(np.median(v)) for k, v in times.items()}
        lookups = []
        for i in range(200):
            value = Look(model, nudged(model, 1.02 + 1e-4 * i))
            start = time.perf_counter()
            shading._program(value, LIGHTS, VIEW, **options)
            lookups.append(time.perf_counter() - start)
        light_lookups = []
        for i in range(200):
            lights = tuple(Light("POINT", 1000.0 + i, color=(1.0, 0.9 - 1e-4 * i, 0.8),
                                 position=light.position) for light in LIGHTS)
            start = time.perf_counter()
            shading._program(look, lights, VIEW, **options)
            light_lookups.append(time.perf_counter() - start)
        compiles = []
        for i in range(3):
            shading._programs.clear()
            start = time.perf_counter()
            shading._program(Look(model, nudged(model, 1.03 + 1e-4 * i)), LIGHTS, VIEW, **options)
            compiles.append(time.perf_counter() - start)
        print(f"| {model.id} | {len(traced.steps)} | {median['traced'] * 1e3:.2f} | "
              f"{median['folded'] * 1e3:.2f} | {median['traced'] / median['folded']:.3f} | "
              f"{np.median(lookups) * 1e6:.0f} | {np.median(light_lookups) * 1e6:.0f} | "
              f"{np.median(compiles) * 1e3:.1f} |", flush=True)


if __name__ == "__main__":
    main()
