"""What a fused, compiled kernel would give the numpy pass: a measurement for a decision.

    .venv-bpy5.3/bin/python bench/bench_fused_kernel.py [--numba-path DIR] [--cc gcc]
        [--march x86-64 x86-64-v3] [--points 1000000] [--repeat 7] [--json out.json]

Neither numba nor a C compiler is a dependency of this project, and nothing else uses
them. For numba, put it in a folder of its own, outside the venv and the extension:

    .venv-bpy5.3/bin/python -m pip install --target /tmp/nb --no-deps numba==0.60.0 llvmlite==0.43.0

Issue 14's remaining targets (1M points: Lambert at most 2x the floor, Blinn-Phong with 4
lights at most 5x) are bounded by numpy running one pass over memory per operation (see
docs/software-pass.md, "What bounds the 1M and 100 x 10k targets"). This script measures
the other way: Lambert with one point light and Blinn-Phong (the bundled defaults) with
four, written by hand as one loop over the points that reads a point's position and normal
once and writes its RGBA once, with the pass's rule for bad points (a non-finite input or
colour, or a zero normal, is black), single-threaded like the pass's default. Side by side
in one run, on a smooth UV sphere of --points points (object space, unit normals, the
pass's 1M case):

  numpy    core.shading.shade_points into an RGBA buffer (32k-point chunks, the pass's)
  numba    the loop compiled by numba (--numba-path; its compile time printed apart);
           Blinn-Phong also branch-free ("bf": no branch in the loop, so LLVM could
           vectorize it; a point exactly at a light is then black instead of lit)
  C        the branch-free loop in C, compiled by --cc for each --march (x86-64: SSE2;
           x86-64-v3: AVX2), -O3 with -ffp-contract=off so that it rounds as numpy does
           (no fused multiply-adds), loaded with ctypes
  copy     copying the positions and normals once (what any kernel must read)
and the largest difference from numpy on lit points (relative), the points made black by
each. Times are the minimum of --repeat runs. Prints a table, then JSON.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import math
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from addon.core import Light, View, bundled, shading  # noqa: E402
from addon.core.looks import Look  # noqa: E402
from addon.core.primitives import uv_sphere  # noqa: E402

LIGHT_POSITIONS = [(4.0, 1.0, 6.0), (-4.0, 3.0, 2.0), (1.0, -5.0, 3.0), (0.0, 4.0, -4.0)]
CAMERA = (0.0, -8.0, 1.0)
PASS_CHUNK = 32768  # software_pass.PASS_CHUNK (not imported: that module needs bpy)


def kernels(njit):
    """(lambert, blinn_phong, blinn_phong_branch_free), compiled by ``njit``. Arguments:
    P, N (n, 3) float32, lights (k, 3) float32 positions, intensity (k,) float32 (each
    light's radiant intensity, divided by r^2 per point), camera (3,) float32, kd, ks
    float32, out (n, 4) float32 (alpha left as it is). Each returns its bad point count."""

    @njit(fastmath=False, error_model="numpy", inline="always")
    def store(out, i, value, position_sum, normal_length2):
        """The pass's rule for a point: black (and 1 returned) where the colour or the
        position is not finite or the normal is zero; the colour into RGB."""
        if not (np.isfinite(value) and normal_length2 > 0 and np.isfinite(normal_length2)
                and np.isfinite(position_sum)):
            value = np.float32(0.0)
            bad = 1
        else:
            bad = 0
        out[i, 0] = value
        out[i, 1] = value
        out[i, 2] = value
        return bad

    @njit(fastmath=False, error_model="numpy")
    def lambert(P, N, lights, intensity, kd, out):
        bad = 0
        for i in range(P.shape[0]):
            px, py, pz = P[i, 0], P[i, 1], P[i, 2]
            nx, ny, nz = N[i, 0], N[i, 1], N[i, 2]
            value = np.float32(0.0)
            for j in range(lights.shape[0]):
                dx, dy, dz = lights[j, 0] - px, lights[j, 1] - py, lights[j, 2] - pz
                r2 = dx * dx + dy * dy + dz * dz
                inverse = np.float32(1.0) / np.sqrt(r2) if r2 > 0 else np.float32(0.0)
                nl = nx * (dx * inverse) + ny * (dy * inverse) + nz * (dz * inverse)
                e = intensity[j] / r2 if r2 > 0 else np.float32(0.0)
                value += kd * max(nl, np.float32(0.0)) * e
            bad += store(out, i, value, px + py + pz, nx * nx + ny * ny + nz * nz)
        return bad

    @njit(fastmath=False, error_model="numpy")
    def blinn_phong(P, N, lights, intensity, camera, kd, ks, out):
        bad = 0
        for i in range(P.shape[0]):
            px, py, pz = P[i, 0], P[i, 1], P[i, 2]
            nx, ny, nz = N[i, 0], N[i, 1], N[i, 2]
            vx, vy, vz = camera[0] - px, camera[1] - py, camera[2] - pz
            vl = np.sqrt(vx * vx + vy * vy + vz * vz)
            vi = np.float32(1.0) / vl if vl > 0 else np.float32(0.0)
            vx, vy, vz = vx * vi, vy * vi, vz * vi
            value = np.float32(0.0)
            for j in range(lights.shape[0]):
                dx, dy, dz = lights[j, 0] - px, lights[j, 1] - py, lights[j, 2] - pz
                r2 = dx * dx + dy * dy + dz * dz
                inverse = np.float32(1.0) / np.sqrt(r2) if r2 > 0 else np.float32(0.0)
                lx, ly, lz = dx * inverse, dy * inverse, dz * inverse
                nl = nx * lx + ny * ly + nz * lz
                hx, hy, hz = lx + vx, ly + vy, lz + vz
                hl = np.sqrt(hx * hx + hy * hy + hz * hz)
                hi = np.float32(1.0) / hl if hl > 0 else np.float32(0.0)
                nh = max(nx * (hx * hi) + ny * (hy * hi) + nz * (hz * hi), np.float32(0.0))
                lobe = nh * nh  # nh^32, as the lowering squares integer powers
                lobe = lobe * lobe
                lobe = lobe * lobe
                lobe = lobe * lobe
                lobe = lobe * lobe
                spec = ks * lobe if nl > 0 else np.float32(0.0)
                e = intensity[j] / r2 if r2 > 0 else np.float32(0.0)
                value += (kd * max(nl, np.float32(0.0)) + spec) * e
            bad += store(out, i, value, px + py + pz, nx * nx + ny * ny + nz * nz)
        return bad

    @njit(fastmath=False, error_model="numpy")
    def blinn_phong_branch_free(P, N, lights, intensity, camera, kd, ks, out):
        """blinn_phong without a branch in the loop (so LLVM may vectorize it): a point at
        a light's or the camera's position is counted bad (black), where the pass's x/0 = 0
        gives it a colour; the other points as blinn_phong."""
        bad = 0
        zero = np.float32(0.0)
        for i in range(P.shape[0]):
            px, py, pz = P[i, 0], P[i, 1], P[i, 2]
            nx, ny, nz = N[i, 0], N[i, 1], N[i, 2]
            vx, vy, vz = camera[0] - px, camera[1] - py, camera[2] - pz
            vi = np.float32(1.0) / np.sqrt(vx * vx + vy * vy + vz * vz)
            vx, vy, vz = vx * vi, vy * vi, vz * vi
            value = zero
            for j in range(lights.shape[0]):
                dx, dy, dz = lights[j, 0] - px, lights[j, 1] - py, lights[j, 2] - pz
                r2 = dx * dx + dy * dy + dz * dz
                inverse = np.float32(1.0) / np.sqrt(r2)
                lx, ly, lz = dx * inverse, dy * inverse, dz * inverse
                nl = nx * lx + ny * ly + nz * lz
                hx, hy, hz = lx + vx, ly + vy, lz + vz
                hi = np.float32(1.0) / np.sqrt(hx * hx + hy * hy + hz * hz)
                nh = max(nx * (hx * hi) + ny * (hy * hi) + nz * (hz * hi), zero)
                lobe = nh * nh
                lobe = lobe * lobe
                lobe = lobe * lobe
                lobe = lobe * lobe
                lobe = lobe * lobe
                gate = np.float32(nl > 0)
                value += (kd * max(nl, zero) + ks * lobe * gate) * (intensity[j] / r2)
            nn = nx * nx + ny * ny + nz * nz
            good = np.isfinite(value) & (nn > 0) & np.isfinite(nn) & np.isfinite(px + py + pz)
            value = value if good else zero
            bad += 1 - good
            out[i, 0] = value
            out[i, 1] = value
            out[i, 2] = value
        return bad

    return lambert, blinn_phong, blinn_phong_branch_free


C_SOURCE = r"""
#include <math.h>
#include <stdint.h>
static inline float clamp0(float x) { return x < 0.0f ? 0.0f : x; }  /* NaN stays NaN */
static inline int64_t store(float *out, int64_t i, float value, float position_sum,
                            float normal_length2) {
  int good = isfinite(value) & (normal_length2 > 0.0f) & isfinite(normal_length2)
             & isfinite(position_sum);
  value = good ? value : 0.0f;
  out[4 * i] = value; out[4 * i + 1] = value; out[4 * i + 2] = value;
  return !good;
}
int64_t lambert(int64_t n, const float *restrict P, const float *restrict N,
                const float *restrict L, const float *restrict I, float kd,
                float *restrict out) {
  int64_t bad = 0;
  for (int64_t i = 0; i < n; i++) {
    float px = P[3 * i], py = P[3 * i + 1], pz = P[3 * i + 2];
    float nx = N[3 * i], ny = N[3 * i + 1], nz = N[3 * i + 2];
    float dx = L[0] - px, dy = L[1] - py, dz = L[2] - pz;
    float r2 = dx * dx + dy * dy + dz * dz;
    float inverse = 1.0f / sqrtf(r2);
    float nl = nx * (dx * inverse) + ny * (dy * inverse) + nz * (dz * inverse);
    bad += store(out, i, kd * clamp0(nl) * (I[0] / r2), px + py + pz,
                 nx * nx + ny * ny + nz * nz);
  }
  return bad;
}
#define LIGHTS 4
int64_t blinn_phong(int64_t n, const float *restrict P, const float *restrict N,
                    const float *restrict L, const float *restrict I,
                    const float *restrict camera, float kd, float ks, float *restrict out) {
  int64_t bad = 0;
  for (int64_t i = 0; i < n; i++) {
    float px = P[3 * i], py = P[3 * i + 1], pz = P[3 * i + 2];
    float nx = N[3 * i], ny = N[3 * i + 1], nz = N[3 * i + 2];
    float vx = camera[0] - px, vy = camera[1] - py, vz = camera[2] - pz;
    float vi = 1.0f / sqrtf(vx * vx + vy * vy + vz * vz);
    vx *= vi; vy *= vi; vz *= vi;
    float value = 0.0f;
    for (int j = 0; j < LIGHTS; j++) {  /* a constant count: unrolled, vectorized over i */
      float dx = L[3 * j] - px, dy = L[3 * j + 1] - py, dz = L[3 * j + 2] - pz;
      float r2 = dx * dx + dy * dy + dz * dz;
      float inverse = 1.0f / sqrtf(r2);
      float lx = dx * inverse, ly = dy * inverse, lz = dz * inverse;
      float nl = nx * lx + ny * ly + nz * lz;
      float hx = lx + vx, hy = ly + vy, hz = lz + vz;
      float hi = 1.0f / sqrtf(hx * hx + hy * hy + hz * hz);
      float nh = clamp0(nx * (hx * hi) + ny * (hy * hi) + nz * (hz * hi));
      float lobe = nh * nh; lobe *= lobe; lobe *= lobe; lobe *= lobe; lobe *= lobe;
      float spec = nl > 0.0f ? ks * lobe : 0.0f;
      value += (kd * clamp0(nl) + spec) * (I[j] / r2);
    }
    bad += store(out, i, value, px + py + pz, nx * nx + ny * ny + nz * nz);
  }
  return bad;
}
"""


def c_kernels(compiler, march, folder):
    """(lambert, blinn_phong) of C_SOURCE compiled for ``march``, called like the numba
    kernels (numpy arrays and float32 scalars; the light count of blinn_phong is 4)."""
    source = Path(folder) / "kernels.c"
    source.write_text(C_SOURCE)
    library = Path(folder) / f"kernels-{march}.so"
    subprocess.run([compiler, "-O3", f"-march={march}", "-ffp-contract=off", "-fno-math-errno",
                    "-fno-trapping-math", "-shared", "-fPIC", "-o", str(library), str(source)],
                   check=True)
    dll = ctypes.CDLL(str(library))
    dll.lambert.restype = dll.blinn_phong.restype = ctypes.c_int64
    pointer = ctypes.c_void_p

    def arrays(*values):
        return [v.ctypes.data_as(pointer) if isinstance(v, np.ndarray) else ctypes.c_float(v)
                for v in values]

    def lambert(P, N, lights, intensity, kd, out):
        return dll.lambert(ctypes.c_int64(len(P)), *arrays(P, N, lights, intensity, kd, out))

    def blinn_phong(P, N, lights, intensity, camera, kd, ks, out):
        assert len(lights) == 4
        return dll.blinn_phong(ctypes.c_int64(len(P)),
                               *arrays(P, N, lights, intensity, camera, kd, ks, out))

    return lambert, blinn_phong


def best(function, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        function()
        times.append(time.perf_counter() - t)
    return min(times)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--numba-path",
                        help="the folder numba and llvmlite were installed into (--target)")
    parser.add_argument("--cc", help="a C compiler (gcc, clang) for the C kernels")
    parser.add_argument("--march", nargs="+", default=["x86-64", "x86-64-v3"],
                        help="the C kernels' targets (-march=)")
    parser.add_argument("--points", type=int, default=1_000_000)
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--json")
    args = parser.parse_args(argv)
    if not args.numba_path and not args.cc:
        parser.error("give --numba-path, --cc or both: there is nothing to compare else")
    backends = []  # (label, lambert, blinn_phong, blinn_phong branch-free or None)
    versions = {"numpy": np.__version__, "machine": platform.machine()}
    if args.numba_path:
        sys.path.insert(0, args.numba_path)
        import numba  # noqa: PLC0415 (optional: only this measurement uses it)
        versions["numba"] = numba.__version__
        backends.append(("numba", *kernels(numba.njit)))
    folder = tempfile.TemporaryDirectory()
    if args.cc:
        versions["cc"] = subprocess.run([args.cc, "--version"], capture_output=True,
                                        text=True).stdout.splitlines()[0]
        for march in args.march:
            backends.append((f"C {march}", *c_kernels(args.cc, march, folder.name), None))

    rings = max(3, int(round(math.sqrt(args.points / 2))))
    positions = uv_sphere(max(3, int(round(args.points / rings))), rings)[0].astype(np.float32)
    normals = (positions / np.linalg.norm(positions, axis=1, keepdims=True)).astype(np.float32)
    n = len(positions)
    models = bundled()
    view = View(position=CAMERA)
    rows = []
    for model, count in (("lambert", 1), ("blinn_phong", 4)):
        lights = tuple(Light("POINT", 1000.0, position=p, name=f"l{k}")
                       for k, p in enumerate(LIGHT_POSITIONS[:count]))
        look = Look(models[model])
        places = np.array([light.position for light in lights], np.float32)
        intensity = np.array([light.intensity for light in lights], np.float32)
        params = dict(look.params)
        kd = np.float32(params["diffuse"][0] / math.pi)
        ks = np.float32(params["specular"][0]) if model == "blinn_phong" else None
        camera = np.array(CAMERA, np.float32)
        reference = np.ones((n, 4), np.float32)

        def run_numpy():
            return shading.shade_points(look, positions, normals, lights, view,
                                        unit_normals=True, out=reference, chunk=PASS_CHUNK)

        result = run_numpy()
        lit = reference[:, 0] > 1e-6 * reference[:, 0].max()
        numpy_seconds = best(run_numpy, args.repeat)
        copy_seconds = best(lambda: (positions.copy(), normals.copy()), args.repeat)
        for label, lambert, blinn_phong, branch_free in backends:
            variants = [(label, lambert if model == "lambert" else blinn_phong)]
            if model == "blinn_phong" and branch_free is not None:
                variants.append((f"{label} bf", branch_free))
            for name, kernel in variants:
                fused = np.ones((n, 4), np.float32)
                arguments = ((positions, normals, places, intensity, kd, fused)
                             if model == "lambert" else
                             (positions, normals, places, intensity, camera, kd, ks, fused))
                t = time.perf_counter()
                fused_bad = kernel(*arguments)
                compile_seconds = time.perf_counter() - t
                difference = float(np.max(np.abs(fused[lit, :3] - reference[lit, :3])
                                          / reference[lit, :3]))
                seconds = best(lambda: kernel(*arguments), args.repeat)
                rows.append({"model": model, "lights": count, "kernel": name, "points": n,
                             "numpy_ms": numpy_seconds * 1e3, "fused_ms": seconds * 1e3,
                             "copy_ms": copy_seconds * 1e3,
                             "numpy_over_fused": numpy_seconds / seconds,
                             "first_call_s": compile_seconds,
                             "max_relative_difference": difference,
                             "black_numpy": int(len(result.bad_rows)),
                             "black_fused": int(fused_bad), "lit_points": int(lit.sum())})
    folder.cleanup()
    print(", ".join(f"{k} {v}" for k, v in versions.items()) + f"; {n} points, single thread")
    print(f"{'model':>14} | {'kernel':>14} | {'numpy ms':>9} | {'kernel ms':>9} | "
          f"{'copy ms':>8} | {'numpy/kernel':>12} | {'1st call s':>10} | {'max rel diff':>12} | "
          f"black")
    for r in rows:
        print(f"{r['model'] + ' ' + str(r['lights']):>14} | {r['kernel']:>14} | "
              f"{r['numpy_ms']:9.2f} | {r['fused_ms']:9.2f} | {r['copy_ms']:8.2f} | "
              f"{r['numpy_over_fused']:12.2f} | {r['first_call_s']:10.2f} | "
              f"{r['max_relative_difference']:12.1e} | {r['black_numpy']} / {r['black_fused']}")
    result = {**versions, "rows": rows}
    print(json.dumps(result, indent=1))
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
