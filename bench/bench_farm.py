"""Jobs on Dask (addon.farm) against the run in one process, side by side in one run.

    .venv-bpy5.3/bin/python bench/bench_farm.py [--resolution 320x240] [--samples 16]

Prints, for the render job of the issue (6 models x 3 frequencies x 4 frames of
sample_blends/lookdev.blend, software engine) and for the comparison sheet of the same file
(18 cells and a Cycles reference): the wall time of the command in one process, with
--workers 1 and with --workers 2; the fixed cost of a farm job (a 1-file job: cluster start,
Blender started in the workers); the overhead per task (the 72-file job less the 1-file job,
farm against one process, per file); and, from the farm's own progress lines, the time of
the reference task, of the cell tasks and of assembling the sheet, the HTML and the JSON.
Every number is a wall-clock time on this machine with whatever else it runs.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SAMPLE = REPO / "sample_blends" / "lookdev.blend"
#: The six classic models (the job of issue 16: 6 models x 3 frequencies x 4 frames).
MODELS = "lambert,phong,blinn_phong,whitted,cook_torrance,hall"
FREQUENCIES = "flat,gouraud,phong"


def timed(args) -> tuple:
    """(wall seconds, the CompletedProcess) of ``python -m addon ARGS``."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    start = time.perf_counter()
    result = subprocess.run([sys.executable, "-m", "addon", *map(str, args)], cwd=REPO,
                            env=env, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    if result.returncode != 0:
        raise SystemExit(f"{' '.join(map(str, args))} failed:\n{result.stderr}")
    return seconds, result


def task_times(stderr: str) -> dict:
    """{'task name': seconds} from the farm's '[k/n] NAME: S s on HOST:PID' lines."""
    return {m[1]: float(m[2]) for m in re.finditer(r"^\[\d+/\d+\] (.+?): ([\d.]+) s on ",
                                                    stderr, re.M)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--resolution", default="320x240")
    parser.add_argument("--samples", type=int, default=16, help="the reference's samples")
    parser.add_argument("--repeats", type=int, default=2,
                        help="render runs per configuration, interleaved; the best is shown")
    options = parser.parse_args()
    out = Path(tempfile.mkdtemp(prefix="bench_farm_"))
    render = ["render", SAMPLE, "--models", MODELS, "--frequencies", FREQUENCIES,
              "--resolution", options.resolution, "--quiet", "--json"]
    one = ["render", SAMPLE, "--models", "lambert", "--frequencies", "flat",
           "--resolution", options.resolution, "--quiet"]
    configs = {"one process": [], "--workers 1": ["--workers", "1"],
               "--workers 2": ["--workers", "2"]}
    best = {label: [float("inf"), float("inf"), []] for label in configs}
    for repeat in range(options.repeats):
        for label, farm in configs.items():
            tag = f"{label.replace(' ', '').replace('-', '')}_{repeat}"
            full, result = timed([*render, "--frames", "1-4", "--output",
                                  out / tag / "{model}_{frequency}_####.png", *farm])
            single, _ = timed([*one, "--output", out / tag / "one.png", *farm])
            rows = json.loads(result.stdout)["renders"]
            inside = [r["task_seconds"] - r["seconds"] for r in rows if r.get("task_seconds")]
            entry = best[label]
            entry[0], entry[1] = min(entry[0], full), min(entry[1], single)
            entry[2] = entry[2] or inside
            print(f"render 72 files, {label:<12}: {full:6.2f} s   (1 file: {single:5.2f} s)",
                  flush=True)
    base_full, base_one, _ = best["one process"]
    print(f"\n| render job (72 files), best of {options.repeats} | wall (s) | vs one process | "
          "1-file job (s) | overhead per task (ms) | of it in the worker, median (ms) |")
    print("|---|---|---|---|---|---|")
    for label, (full, single, inside) in best.items():
        per_task = ((full - single) - (base_full - base_one)) / 71 * 1e3
        print(f"| {label} | {full:.2f} | {base_full / full:.2f}x | {single:.2f} | "
              f"{'' if label == 'one process' else f'{per_task:.0f}'} | "
              f"{f'{statistics.median(inside) * 1e3:.0f}' if inside else ''} |")

    compare = ["compare", SAMPLE, "--models", MODELS, "--samples", options.samples,
               "--resolution", options.resolution]
    local, _ = timed([*compare, "--output", out / "compare_local", "--quiet"])
    farm2, result = timed([*compare, "--output", out / "compare_farm", "--workers", "2"])
    stderr = result.stderr
    times = task_times(stderr)
    cells = [s for name, s in times.items() if name != "reference"]
    assembled = re.search(r"assembled in ([\d.]+) s", stderr)
    print(f"\n| compare (18 cells + reference, {options.samples} spp) | seconds |")
    print("|---|---|")
    print(f"| one process, wall | {local:.2f} |")
    print(f"| --workers 2, wall | {farm2:.2f} |")
    print(f"| reference task | {times.get('reference', float('nan')):.2f} |")
    print(f"| cell tasks: sum / mean / max | {sum(cells):.2f} / "
          f"{sum(cells) / max(1, len(cells)):.3f} / {max(cells, default=0):.2f} |")
    print(f"| assembling sheet + HTML + JSON (client) | "
          f"{float(assembled[1]) if assembled else float('nan'):.2f} |")
    print(f"\nfiles in {out}")


if __name__ == "__main__":
    main()
