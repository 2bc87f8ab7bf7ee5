"""Run time against error: every model, every frequency, Subdivision Surface levels 0 to 5
of a sample, against the per-pixel render of the same model at level 6. Prints the table,
the Pareto front and ratios; writes the table, the data and the plots.

    .venv-bpy5.3/bin/python bench/bench_time_vs_error.py [--output docs/images] [--sample NAME]
    python bench/bench_time_vs_error.py --plot-only docs/images/time_vs_error.json
        (any Python with matplotlib, see requirements/bench.txt: a second, matplotlib plot)

The measuring run needs only the bpy module; the plot it writes (time_vs_error.png) is the
add-on's own, matplotlib-free one. matplotlib is a bench-and-docs-only dependency.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))


def measure(args) -> Path:
    from addon import cli

    out = Path(args.output)
    argv = ["bench", "--time-vs-error", str(REPO / "sample_blends" / f"{args.sample}.blend"),
            "--levels", args.levels, "--repeats", str(args.repeats), "--output", str(out),
            "--max-error", str(args.max_error), "--quiet"]
    if args.models:
        argv += ["--models", args.models]
    if args.resolution:
        argv += ["--resolution", args.resolution]
    start = time.perf_counter()
    code = cli.main(argv)
    if code:
        raise SystemExit(code)
    report_path = out / "time_vs_error.json"
    report = json.loads(report_path.read_text())
    import bpy
    import numpy

    report["machine"] = {"date": time.strftime("%Y-%m-%d"), "cpus": _cpus(),
                         "processor": platform.processor() or platform.machine(),
                         "python": platform.python_version(), "numpy": numpy.__version__,
                         "blender": bpy.app.version_string,
                         "wall_seconds": time.perf_counter() - start}
    report_path.write_text(json.dumps(report, indent=2))
    summarize(report)
    return report_path


def _cpus():
    import os

    return os.cpu_count()


def summarize(report) -> None:
    from addon.cli import markdown_table, pick_line
    from addon.core.plots import pareto_front

    print(markdown_table(report))
    machine = report.get("machine", {})
    print(f"machine: {machine}")
    for model in dict.fromkeys(r["model"] for r in report["rows"]):
        rows = [r for r in report["rows"] if r["model"] == model]
        front = [rows[i] for i in pareto_front([(r["seconds"], r["rmse"]) for r in rows])]
        print(f"{model}: Pareto front " + ", ".join(
            f"{r['frequency']}@{r['level']} ({r['seconds'] * 1e3:.1f} ms, {r['rmse']:.4f})"
            for r in front))
        # How much time each frequency needs to reach the per-pixel error at level 0.
        target = next(r["rmse"] for r in rows if r["frequency"] == "phong" and r["level"] == 0)
        base = next(r["seconds"] for r in rows if r["frequency"] == "phong" and r["level"] == 0)
        for frequency in ("flat", "gouraud"):
            good = [r for r in rows if r["frequency"] == frequency and r["rmse"] <= target]
            if good:
                best = min(good, key=lambda r: r["seconds"])
                print(f"    {frequency} reaches per-pixel level-0 RMSE {target:.4f} at level "
                      f"{best['level']}: {best['seconds'] / base:.1f}x its time")
            else:
                print(f"    {frequency} never reaches per-pixel level-0 RMSE {target:.4f} "
                      f"(levels {rows[0]['level']}-{rows[-1]['level']})")
    for pick in report.get("picks", []):
        print(pick_line(pick))


def plot_with_matplotlib(report_path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    report = json.loads(Path(report_path).read_text())
    models = list(dict.fromkeys(r["model"] for r in report["rows"]))
    columns = min(3, len(models))
    rows_n = math.ceil(len(models) / columns)
    fig, axes = plt.subplots(rows_n, columns, figsize=(4.2 * columns, 3.4 * rows_n),
                             squeeze=False)
    labels = {"flat": "flat", "gouraud": "Gouraud", "phong": "per pixel"}
    for ax, model in zip(axes.flat, models):
        rows = [r for r in report["rows"] if r["model"] == model]
        for frequency in dict.fromkeys(r["frequency"] for r in rows):
            pts = [(r["seconds"] * 1e3, max(r["rmse"], 1e-7), r["level"]) for r in rows
                   if r["frequency"] == frequency]
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=labels[frequency])
            for t, e, level in pts:
                ax.annotate(str(level), (t, e), fontsize=7, xytext=(3, 3),
                            textcoords="offset points")
        from addon.core.plots import pareto_front

        front = [rows[i] for i in pareto_front([(r["seconds"], r["rmse"]) for r in rows])]
        ax.plot([r["seconds"] * 1e3 for r in front], [max(r["rmse"], 1e-7) for r in front],
                "k--", lw=0.8, marker="o", mfc="none", ms=10, label="Pareto front")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(model)
        ax.set_xlabel("time (ms)")
        ax.set_ylabel("RMSE (linear)")
        ax.grid(True, which="both", lw=0.3)
    for ax in list(axes.flat)[len(models):]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=8)
    machine = report.get("machine", {})
    fig.suptitle(f"Run time against error, levels 0-5 (numbers: Subdivision level); "
                 f"{machine.get('blender', '')}, {machine.get('date', '')}", fontsize=10)
    fig.tight_layout()
    out = Path(report_path).with_name("time_vs_error_matplotlib.png")
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", default=str(REPO / "docs" / "images"))
    parser.add_argument("--sample", default="gouraud_highlight")
    parser.add_argument("--models", help="model ids, comma-separated (default: all)")
    parser.add_argument("--levels", default="0-5")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--resolution", help="WxH (default: the sample's)")
    parser.add_argument("--max-error", type=float, default=0.01)
    parser.add_argument("--plot-only", metavar="JSON",
                        help="only draw the matplotlib plot of an earlier run's JSON")
    args = parser.parse_args(argv)
    if args.plot_only:
        plot_with_matplotlib(Path(args.plot_only))
        return
    report_path = measure(args)
    try:
        plot_with_matplotlib(report_path)
    except ImportError:
        print("matplotlib is not installed: only the built-in plot was written "
              "(pip install -r requirements/bench.txt for the second one)")


if __name__ == "__main__":
    main()
