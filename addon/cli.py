"""The command line: ``python -m addon ...`` (with or without the bpy module) and
``blender -b [FILE] -c shading_models ...``.

    (no arguments)   the comparison sheet of sample_blends/lookdev.blend into out/
    demo             the same (what ``make demo`` runs)
    compare          the comparison sheet: software cells next to a Cycles reference
    render           headless renders: models x frequencies x frames, any engine
    shade            the software pass on a file's meshes, then save the file
    fit              fit a model to each material's Principled BSDF (--param holds one)
    bench            --time-vs-error: time and error over frequencies and tessellation
    models           the models and their parameters
    explore          the model explorer: one self-contained HTML page (no Blender needed)
    shade-sphere     the software pass on a built-in UV sphere, timed (no Blender needed)

Exit codes: 0 done, 1 failed (a render or a write went wrong), 2 bad usage (an unknown
command, option, model or frequency, a bad parameter value, a file that does not exist).
Every problem is one line on stderr; progress goes to stderr; ``--json`` prints a
machine-readable report on stdout. Files are written under a temporary name and renamed
into place, so a failure leaves nothing half-written.

This module parses and checks the input and dispatches; the work in Blender is in
``addon.blender`` (``files``, ``job_scene``, ``render``, ``shade_job``, ``compare``,
``fitting``), imported inside the commands that need it, so ``models``, ``explore`` and
``shade-sphere`` run without bpy.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from .core import Light, View, budget, models as model_files, primitives, shade_flat, shade_gouraud
from .core import interrupts
from .core.frequencies import SOFTWARE as SOFTWARE_FREQUENCIES
from .jobs import (PROG, SHADOW_CHOICES, CliError, check_memory, check_view_transform, need_bpy,
                   object_names, open_file, parse_frequencies, parse_levels, parse_models,
                   parse_params, progress, render_job, scene_parts, shade_file, writable_folder)
from . import cli_parser, jobs
from .cli_parser import (ENGINES, MAIN_OUTPUT, MAX_LEVEL,  # noqa: F401  (cli.X: docs/tools)
                         RENDER_FREQUENCIES)

REPO = Path(__file__).resolve().parents[1]
SAMPLES = REPO / "sample_blends"
MAIN_SAMPLE = SAMPLES / "lookdev.blend"
BENCH_SAMPLE = SAMPLES / "gouraud_highlight.blend"


# --------------------------------------------------------------------------- shade-sphere, models

def _sphere_scene():
    """The built-in scene: a UV sphere lit by a key point light, a sun and a spot."""
    positions, corner_verts, face_offsets, normals = primitives.uv_sphere(64, 32)
    lights = [
        Light("POINT", 1000.0, (1.0, 0.95, 0.9), position=(4.0, -4.0, 5.0), name="Key"),
        Light("SUN", 1.0, (0.6, 0.7, 1.0), direction=(1.0, 1.0, -0.5), name="Sky"),
        Light("SPOT", 800.0, position=(-3.0, -3.0, 3.0), direction=(1.0, 1.0, -1.0),
              name="Rim"),
    ]
    view = View(position=(0.0, -6.0, 2.0))
    return positions, corner_verts, face_offsets, normals, lights, view


def _shade_sphere(args) -> int:
    positions, corner_verts, face_offsets, normals, lights, view = _sphere_scene()
    rows = []

    def shade(model, frequency):
        """(result, seconds) of one call."""
        start = time.perf_counter()
        if frequency == "flat":
            result = shade_flat(model, positions, corner_verts, face_offsets, lights, view)
        else:
            result = shade_gouraud(model, positions, normals, lights, view)
        return result, time.perf_counter() - start

    for model in model_files.registry():
        for frequency in SOFTWARE_FREQUENCIES:
            # The first call of a model under these lights compiles its program (kept in
            # the cache, shared by flat and Gouraud); the second only shades. Printed apart,
            # so a compile is not read as the frequency's cost.
            result, first = shade(model, frequency)
            result, seconds = shade(model, frequency)
            rows.append({"model": model.id, "frequency": frequency,
                         "elements": len(result.colors), "operations": result.operations,
                         "seconds": seconds, "compile_seconds": max(first - seconds, 0.0),
                         "bad": result.bad,
                         "max_radiance": float(result.colors.max()),
                         "mean_radiance": float(result.colors.mean())})
    if args.json:
        print(json.dumps({"scene": "built-in UV sphere, 3 lights", "results": rows}, indent=2))
        return 0
    print(f"Software pass on the built-in scene: UV sphere with {len(positions)} vertices, "
          f"{len(face_offsets) - 1} faces; lights: {', '.join(l.name for l in lights)}")
    print("shade ms: a call with the program compiled; compile ms: what the first call "
          "took more (once per model and lights, shared by flat and Gouraud)")
    width = max(len("model"), *(len(r["model"]) for r in rows)) + 2
    print(f"{'model':<{width}}{'frequency':<10}{'elements':>9}{'ops/pt':>8}{'shade ms':>10}"
          f"{'compile ms':>12}{'mean':>9}{'max':>9}{'bad':>5}")
    for r in rows:
        print(f"{r['model']:<{width}}{r['frequency']:<10}{r['elements']:>9}"
              f"{r['operations']:>8}{r['seconds'] * 1e3:>10.2f}"
              f"{r['compile_seconds'] * 1e3:>12.2f}{r['mean_radiance']:>9.4f}"
              f"{r['max_radiance']:>9.4f}{r['bad']:>5}")
    return 0


def _finite(value):
    """A bound as JSON can hold it: None for an unbounded side."""
    return None if value is None or math.isinf(value) else value


def _bounds_text(spec) -> str:
    """'one of a, b', 'range 0 to 1 (slider to 1)', or '' for a bool or unbounded number."""
    if spec.type == "enum":
        return "one of " + ", ".join(spec.choices)
    if spec.type == "bool":
        return ""
    low, high = _finite(spec.min), _finite(spec.max)
    if low is None and high is None:
        return ""
    text = f"range {'-inf' if low is None else f'{low:g}'} to {'inf' if high is None else f'{high:g}'}"
    if spec.soft_max is not None and spec.soft_max != spec.max:
        text += f" (slider to {spec.soft_max:g})"
    return text


def _models(args) -> int:
    """Every model and, per parameter, its type, default, range or choices and the one-line
    description its model file gives (``nodegroups/*.toml``)."""
    registry = model_files.registry()
    if args.json:
        listing = {m.id: {"name": m.name, "year": m.year, "summary": m.summary,
                          "path": m.path,
                          "inputs": {n: {"type": i.type, "default": i.default,
                                         "description": i.description,
                                         "min": _finite(i.min), "max": _finite(i.max),
                                         "soft_max": i.soft_max,
                                         "choices": list(i.choices)}
                                     for n, i in m.inputs.items()}}
                   for m in registry}
        print(json.dumps(listing, indent=2, default=list))
        return 0
    width = max((len(n) for m in registry for n in m.inputs), default=0) + 2
    for m in registry:
        print(f"{m.id} ({m.name}, {m.year}): {m.summary}")
        for name, spec in m.inputs.items():
            bounds = _bounds_text(spec)
            print(f"    {name:<{width}}{spec.type:<7}default {spec.default!r}"
                  + (f"; {bounds}" if bounds else ""))
            if spec.description:
                print(f"    {'':<{width}}{spec.description}")
    return 0


def _print_json(report) -> None:
    from .core.report import report_json

    print(report_json(report))


# --------------------------------------------------------------------------- explore

def _explore(args) -> int:
    from .core.explorer import write_explorer

    # the full models, bands and all (the page's band editor), with --models-dir's
    registry = model_files.registry(colorbands=True)
    models = [registry[m] for m in parse_models(args.models)]
    path = write_explorer(writable_folder(args.out), models, progress)
    if args.json:
        print(json.dumps({"explorer": str(path), "models": [m.id for m in models]}))
    else:
        print(f"Model explorer of {', '.join(m.id for m in models)}: {path}")
    return 0


# --------------------------------------------------------------------------- compare

def _compare(args) -> int:
    need_bpy(args.command)
    models = parse_models(args.models)
    frequencies = parse_frequencies(args.frequencies)
    params = parse_params(args.param, models, colorbands=not args.fit)  # a fit: ramps off
    scene, label = open_file(args.file, MAIN_SAMPLE if args.file is None else None)
    params = jobs.resolve_band_references(params, models, label)
    objects, camera = scene_parts(args, scene)
    from .blender.batch import compare as bc, job_scene

    jobs.check_looks(objects, models, params)
    width, height = job_scene.resolution(scene)
    check_memory(budget.render_bytes(width, height, cells=len(models) * len(frequencies) + 1,
                                     corners=job_scene.scene_corners(scene)),
                 args, f"a {width}x{height} comparison of {len(models) * len(frequencies)} "
                       "cells")
    check_view_transform(args, scene)
    out = writable_folder(args.output)  # only now: a failure above leaves no folder behind

    start = time.perf_counter()
    say = progress if not args.quiet else (lambda m: None)
    if on_farm(args):
        report = farm_module().compare(args, scene, objects, camera, models, frequencies,
                                       params, out, label, say)
    else:
        report = bc.compare(scene, objects, models, frequencies, out, samples=args.samples,
                            params=params, heat_maps=args.heatmaps, incidence=args.incidence,
                            camera_object=camera, file_label=label,
                            view_transform=args.view_transform, linear_exr=args.linear_exr,
                            report=say, shadows=SHADOW_CHOICES[args.shadows],
                            reference=args.reference, fit=args.fit)
    report["seconds"] = time.perf_counter() - start
    if args.json:
        _print_json(report)
    else:
        files = report["files"]
        for cell in report["cells"]:
            if cell.get("error"):
                print(f"warning: {cell['model']} {cell['frequency']}: failed: "
                      f"{cell['error']}", file=sys.stderr)
            if cell.get("bad"):
                print(f"warning: {cell['model']} {cell['frequency']}: {cell['bad']} pixels "
                      "black (non-finite values or a zero normal)", file=sys.stderr)
        print(f"Comparison sheet of {label}: {files['sheet']}")
        print(f"Report: {files['html']} and {files['json']} "
              f"({len(report['cells'])} cells, {report['seconds']:.1f} s)")
    failed = [c for c in report["cells"] if c.get("error")] + \
        ([report["reference"]] if report["reference"].get("error") else [])
    return 1 if failed else 0


def _main_command(_args=None) -> int:
    """No arguments, or ``demo``: the comparison sheet of the look-development sample into
    out/."""
    args = parser().parse_args(["compare", "--output", str(MAIN_OUTPUT)])
    need_bpy("the main command (the comparison sheet of sample_blends/lookdev.blend)")
    return _compare(args)


# --------------------------------------------------------------------------- fit

def _fit(args) -> int:
    need_bpy(args.command)
    try:
        model = model_files.registry()[args.model]
    except ValueError as exc:
        raise CliError(str(exc)) from None
    params = parse_params(args.param, [model.id])
    scene, label = open_file(args.file)
    from .blender.batch import compare as bc
    from .blender.batch import fitting

    try:
        objects = bc.pick_objects(scene, object_names(args))
        jobs.check_looks(objects, [model], params)  # a NaN Roughness: before any render
        report = fitting.fit(objects, model, params_fixed=params or None,
                             report=progress if not args.quiet else None)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if args.json:
        print(json.dumps({"file": label, **report.as_dict()}, indent=2, default=list))
        return 0
    for name, why in report.skipped:
        print(f"warning: {name}: skipped ({why})", file=sys.stderr)
    for name, result in report.fits.items():
        print(f"{name}: {result.message}")
        for key in result.fitted:
            value = result.params[key]
            shown = ", ".join(f"{v:.4g}" for v in value) if isinstance(value, tuple) else (
                f"{value:.4g}" if isinstance(value, float) else str(value))
            print(f"  {key} = {shown}")
    return 0 if report.fits else 1


# --------------------------------------------------------------------------- render

def _render(args) -> int:
    job = render_job(args)
    if on_farm(args):
        rows = farm_module().render(args, job)
    else:
        from .blender.batch import render as br

        rows = br.render_jobs(job)
    report = {"file": job.label, "engine": job.engine, "renders": rows}
    if args.json:
        _print_json(report)
    else:
        for row in rows:
            if row.get("error"):
                print(f"{row['path']}  ({row['model']}, {row['frequency']}, frame "
                      f"{row['frame']}) FAILED: {row['error']}")
                continue
            bad = f", {row['bad']} black pixels" if row.get("bad") else ""
            print(f"{row['path']}  ({row['model']}, {row['frequency']}, frame {row['frame']}, "
                  f"{row['seconds']:.2f} s{bad})")
    return 1 if any(row.get("error") for row in rows) else 0


# --------------------------------------------------------------------------- shade

def _shade(args) -> int:
    need_bpy(args.command)
    files = list(args.file or [None])
    if len(files) > 1 and args.output:
        raise CliError("--output names one .blend: give one file with it (several files "
                       "are each saved over themselves)")
    twice = sorted({f for f in files if files.count(f) > 1})
    if twice:
        raise CliError(f"{', '.join(map(repr, twice))} given more than once")
    # Every file checked completely (it opens, its objects, something to shade, its target
    # writable) before any is shaded: a bad second file leaves the first one untouched.
    for name in files:
        try:
            jobs.shade_target(args, name)
        except CliError as exc:
            if len(files) > 1:
                raise CliError(f"{name}: {exc}; no file was shaded", exc.code) from None
            raise
    say = progress if not args.quiet else (lambda m: None)
    if on_farm(args):
        reports = farm_module().shade(args, files, say)
    else:
        reports = []
        for name in files:  # a failure now (a save) is that file's row; the others go on
            try:
                reports.append(shade_file(args, name))
            except CliError as exc:
                if len(files) == 1:
                    raise
                reports.append({"file": Path(name).name, "error": str(exc)})
    if args.json:
        _print_json(reports[0] if len(reports) == 1 else {"files": reports})
    else:
        for entry in reports:
            if entry.get("error"):
                print(f"{entry['file']}: FAILED (not saved): {entry['error']}")
            else:
                print(entry.pop("summary", ""))
                print(f"Saved {entry['saved']}")
    ok = [e for e in reports if not e.get("error")
          and any(o["status"] in ("done", "cached") for o in e["objects"])]
    return 0 if len(ok) == len(reports) else 1


# --------------------------------------------------------------------------- bench

def _bench(args) -> int:
    need_bpy(args.command)
    if not args.time_vs_error:
        raise CliError("bench needs --time-vs-error (the only benchmark so far)")
    models = parse_models(args.models)
    frequencies = parse_frequencies(args.frequencies)
    params = parse_params(args.param, models, colorbands=True)
    levels = parse_levels(args.levels)
    scene, label = open_file(args.file, BENCH_SAMPLE if args.file is None else None)
    params = jobs.resolve_band_references(params, models, label)
    objects, camera = scene_parts(args, scene)
    from .blender.batch import compare as bc, job_scene
    from .core.imageio import write_png, write_text
    from .core.plots import error_time_plot
    from .core.report import report_json

    jobs.check_looks(objects, models, params)  # a NaN Roughness: before any render
    deepest = max(levels[-1] + 1 if args.reference_level is None else args.reference_level,
                  levels[-1])
    faces = job_scene.face_count(objects)
    check_memory(budget.subdivision_bytes(faces, deepest, job_scene.scene_corners(scene)), args,
                 f"subdividing {faces} faces {deepest} times")
    out = writable_folder(args.output)  # only now: a failure above leaves no folder behind

    report = bc.time_vs_error(scene, objects, models, frequencies, levels,
                              reference_level=args.reference_level, repeats=args.repeats,
                              params=params, camera_object=camera,
                              report=progress if not args.quiet else (lambda m: None))
    report["scene"]["file"] = label
    if args.max_error is not None:
        report["max_error"] = args.max_error
        report["picks"] = bc.pick_cheapest(report["per_object"], args.max_error)
    plots = {}
    for model in models:
        series = {f: [(r["seconds"], r["rmse"], r["level"]) for r in report["rows"]
                      if r["model"] == model and r["frequency"] == f] for f in frequencies}
        plots[model] = error_time_plot(series, f"{model}: RMSE AGAINST TIME, LEVELS "
                                               f"{levels[0]}-{levels[-1]}")
    sheet = np.concatenate(list(plots.values()), axis=0)
    files = {"plot": str(out / "time_vs_error.png"), "json": str(out / "time_vs_error.json"),
             "table": str(out / "time_vs_error.md")}
    report["files"] = files
    write_png(files["plot"], sheet)
    write_text(files["table"], markdown_table(report))
    write_text(files["json"], report_json(report))
    if args.json:
        _print_json(report)
    else:
        print(markdown_table(report))
        for pick in report.get("picks", []):
            print(pick_line(pick))
        print(f"Plot: {files['plot']}; table: {files['table']}; data: {files['json']}")
    return 0


def markdown_table(report) -> str:
    from .core.plots import pareto_front
    from .core.report import FREQUENCY_LABELS

    lines = ["| model | frequency | level | faces | time (ms) | RMSE | max | Pareto |",
             "|---|---|---|---|---|---|---|---|"]
    for model in dict.fromkeys(r["model"] for r in report["rows"]):
        rows = [r for r in report["rows"] if r["model"] == model]
        front = set(pareto_front([(r["seconds"], r["rmse"]) for r in rows]))
        for k, r in enumerate(rows):
            lines.append(f"| {model} | {FREQUENCY_LABELS.get(r['frequency'], r['frequency'])} | "
                         f"{r['level']} | {r['faces']} | {r['seconds'] * 1e3:.2f} | "
                         f"{r['rmse']:.5f} | {r['max']:.4f} | {'yes' if k in front else ''} |")
    return "\n".join(lines) + "\n"


def pick_line(pick) -> str:
    p = pick["picked"]
    if p is None:
        return f"{pick['object']} ({pick['model']}): no pick; {pick['reason']}"
    return (f"{pick['object']} ({pick['model']}): {p['frequency']} at level {p['level']} "
            f"because it is {pick['reason']}")


# --------------------------------------------------------------------------- the parser

def on_farm(args) -> bool:
    """--scheduler or --workers: the job's cells run as tasks on Dask (addon.farm)."""
    return bool(getattr(args, "scheduler", None) or getattr(args, "workers", None))


#: Options the farm's tasks do not carry yet (they came with shadows and fitting): with
#: --scheduler or --workers they are refused rather than silently ignored.
LOCAL_ONLY_OPTIONS = (("shadows", "scene"), ("reference", "direct"), ("fit", False))


def check_farm_options(args) -> None:
    if not on_farm(args):
        return
    given = [f"--{name}" for name, default in LOCAL_ONLY_OPTIONS
             if getattr(args, name, default) != default]
    if given:
        raise CliError(f"{', '.join(given)} run in this process only for now: leave out "
                       "--scheduler / --workers")


def farm_module():
    """addon.farm, which needs Dask (requirements/farm.txt)."""
    try:
        from . import farm
    except ImportError as exc:
        raise CliError(f"--scheduler and --workers need Dask ({exc}): "
                       "pip install -r requirements/farm.txt (or make farm)") from None
    return farm


def parser():
    """The command line's parser (``cli_parser.build``) with this module's handlers."""
    return cli_parser.build({"bench": _bench, "compare": _compare, "explore": _explore, "fit": _fit, "main_command": _main_command, "models": _models, "render": _render, "shade": _shade, "shade_sphere": _shade_sphere})


def main(argv=None) -> int:
    """``argv`` None: a standalone process (``python -m addon``), sys.argv is read."""
    return _main(list(sys.argv[1:] if argv is None else argv))


def use_models_dirs(folders) -> None:
    """--models-dir DIR...: load the folders (exit 2 if one is not a folder). Each model
    file that does not load, from these or the preference's folder, is one warning line
    (file:line: reason); the other models are used."""
    try:
        registry = (model_files.set_user_folders("session", folders) if folders
                    else model_files.registry())
    except ValueError as exc:
        raise CliError(f"--models-dir: {exc}") from None
    for error in registry.errors:
        print(f"{PROG}: warning: model file not loaded: {error}", file=sys.stderr)


def _main(argv) -> int:
    jobs.created_folders.clear()
    with interrupts.handled():
        code = _run(argv)
    if code:
        jobs.remove_created_folders()
    jobs.created_folders.clear()
    return code


def _run(argv) -> int:
    try:
        if not argv:
            return _main_command()
        try:
            args = parser().parse_args(argv)
        except SystemExit as exc:  # argparse exits 2 on bad usage, 0 on --help
            return int(exc.code or 0)
        if not hasattr(args, "run"):
            raise CliError(f"give a command (see {PROG} --help)")
        use_models_dirs(args.models_dir)
        check_farm_options(args)
        return args.run(args)
    except CliError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return exc.code
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 1
    except (ValueError, KeyError, OSError, RuntimeError) as exc:
        message = str(exc).strip().splitlines()
        print(f"{PROG}: {type(exc).__name__}: {message[-1] if message else ''}", file=sys.stderr)
        return 1
