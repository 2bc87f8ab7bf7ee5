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

import argparse
import functools
import json
import math
import os
import re
import string
import sys
import time
from pathlib import Path

import numpy as np

from .core import Light, View, budget, models as model_files, primitives, shade_flat, shade_gouraud
from .core import interrupts
from .core.frequencies import ALIASES as FREQUENCY_ALIASES, FLAT_NORMAL, RENDERED
from .core.frequencies import SOFTWARE as SOFTWARE_FREQUENCIES

PROG = "shading_models"
REPO = Path(__file__).resolve().parents[1]
SAMPLES = REPO / "sample_blends"
MAIN_SAMPLE = SAMPLES / "lookdev.blend"
BENCH_SAMPLE = SAMPLES / "gouraud_highlight.blend"
MAIN_OUTPUT = Path("out")
RENDER_FREQUENCIES = RENDERED
ENGINES = ("software", "cycles", "eevee", "workbench")
#: The reference's samples per pixel (blender.compare.REFERENCE_SAMPLES; that module needs
#: bpy): about 17 s of Cycles for the lookdev sample here, so the main command takes ~20 s.
REFERENCE_SAMPLES = 128
#: A render job writing more files than this asks for --yes (a typo in --frames is common).
MAX_OUTPUTS = 10_000
#: Subdivision levels bench accepts (each level is 4x the faces).
MAX_LEVEL = 10


class CliError(Exception):
    """One line for the user, and the exit code (2: bad usage, 1: failed)."""

    def __init__(self, message: str, code: int = 2):
        super().__init__(message)
        self.code = code


def progress(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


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
    for model in model_files.registry():
        for frequency in SOFTWARE_FREQUENCIES:
            start = time.perf_counter()
            if frequency == "flat":
                result = shade_flat(model, positions, corner_verts, face_offsets, lights, view)
            else:
                result = shade_gouraud(model, positions, normals, lights, view)
            seconds = time.perf_counter() - start
            rows.append({"model": model.id, "frequency": frequency,
                         "elements": len(result.colors), "operations": result.operations,
                         "seconds": seconds, "bad": result.bad,
                         "max_radiance": float(result.colors.max()),
                         "mean_radiance": float(result.colors.mean())})
    if args.json:
        print(json.dumps({"scene": "built-in UV sphere, 3 lights", "results": rows}, indent=2))
        return 0
    print(f"Software pass on the built-in scene: UV sphere with {len(positions)} vertices, "
          f"{len(face_offsets) - 1} faces; lights: {', '.join(l.name for l in lights)}")
    print(f"{'model':<14}{'frequency':<10}{'elements':>9}{'ops/pt':>8}{'ms':>9}"
          f"{'mean':>9}{'max':>9}{'bad':>5}")
    for r in rows:
        print(f"{r['model']:<14}{r['frequency']:<10}{r['elements']:>9}{r['operations']:>8}"
              f"{r['seconds'] * 1e3:>9.2f}{r['mean_radiance']:>9.4f}{r['max_radiance']:>9.4f}"
              f"{r['bad']:>5}")
    return 0


def _models(args) -> int:
    registry = model_files.registry()
    if args.json:
        listing = {m.id: {"name": m.name, "year": m.year, "summary": m.summary,
                          "path": m.path,
                          "inputs": {n: {"type": i.type, "default": i.default}
                                     for n, i in m.inputs.items()}}
                   for m in registry}
        print(json.dumps(listing, indent=2, default=list))
        return 0
    width = max((len(n) for m in registry for n in m.inputs), default=0) + 2
    for m in registry:
        print(f"{m.id} ({m.name}, {m.year}): {m.summary}")
        for name, spec in m.inputs.items():
            print(f"    {name:<{width}}{spec.type:<7}default {spec.default!r}")
    return 0


# --------------------------------------------------------------------------- validation

def _split(values) -> list:
    """'a,b' 'c' -> ['a', 'b', 'c'] (lists may be given comma-separated or repeated)."""
    out = []
    for value in values or []:
        out.extend(v.strip() for v in str(value).split(",") if v.strip())
    return out


def parse_models(values, default=None) -> list:
    registry = model_files.registry()
    names = _split(values) or list(default or [m.id for m in registry])
    if names == ["all"]:
        names = [m.id for m in registry]
    return _known_once(names, [m.id for m in registry], "model", "--models")


def parse_frequencies(values, valid=RENDER_FREQUENCIES, default=RENDER_FREQUENCIES) -> list:
    names = [FREQUENCY_ALIASES.get(n, n) for n in _split(values)] or list(default)
    return _known_once(names, valid, "frequency", "--frequencies")


def _known_once(names, valid, kind: str, option: str) -> list:
    """``names`` if each is one of ``valid`` and none is given twice; else a CliError."""
    unknown = [n for n in names if n not in valid]
    if unknown:
        plural = "frequencies" if kind == "frequency" else f"{kind}s"
        raise CliError(f"unknown {kind} {', '.join(map(repr, unknown))} "
                       f"(valid {plural}: {', '.join(valid)})")
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise CliError(f"{option}: {', '.join(map(repr, twice))} given more than once")
    return names


def _value(text: str):
    lowered = text.strip().lower()
    if lowered in ("true", "yes", "on"):
        return True
    if lowered in ("false", "no", "off"):
        return False
    parts = [p for p in re.split(r"[,\s]+", text.strip()) if p]
    try:
        numbers = [float(p) for p in parts]
    except ValueError:
        return text.strip()
    return numbers[0] if len(numbers) == 1 else tuple(numbers)


def parse_params(values, models) -> dict:
    """--param NAME=VALUE (repeatable): numbers, colours 'r,g,b', true/false or a choice,
    checked against every chosen model that has that parameter."""
    registry = model_files.registry()
    params = {}
    for item in values or []:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise CliError(f"--param {item!r}: expected NAME=VALUE, e.g. shininess=64")
        owners = [registry[m] for m in models if name in registry[m].inputs]
        if not owners:
            raise CliError(f"--param {name}: none of the models {', '.join(models)} has a "
                           f"parameter {name!r}")
        value = _value(text)
        for model in owners:
            try:
                model.inputs[name].validate(value)
            except (TypeError, ValueError) as exc:
                raise CliError(f"--param {name}={text}: {exc}") from None
        params[name] = value
    return params


def parse_resolution(text):
    if text is None:
        return None
    match = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if not match or not (0 < int(match[1]) <= 16384 and 0 < int(match[2]) <= 16384):
        raise CliError(f"--resolution {text!r}: expected WIDTHxHEIGHT, e.g. 640x480")
    return int(match[1]), int(match[2])


def parse_frames(text):
    if text is None:
        return None
    match = re.fullmatch(r"\s*(-?\d+)\s*(?:[-:]\s*(-?\d+)\s*)?", text)
    if not match:
        raise CliError(f"--frames {text!r}: expected a frame or a range, e.g. 1-24")
    start = int(match[1])
    end = int(match[2]) if match[2] is not None else start
    if end < start:
        raise CliError(f"--frames {text!r}: the range ends before it starts")
    return list(range(start, end + 1))


def parse_levels(text):
    match = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", text or "")
    if not match:
        raise CliError(f"--levels {text!r}: expected a level or a range, e.g. 0-5")
    start = int(match[1])
    end = int(match[2]) if match[2] is not None else start
    if end < start or end > 7:
        raise CliError(f"--levels {text!r}: levels go from 0 to at most 7")
    return list(range(start, end + 1))


def positive(kind):
    def check(text):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not value > 0:
            raise argparse.ArgumentTypeError(f"{text!r} must be positive")
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{text!r} must be finite")
        return value
    return check


def within(low, high, kind=float):
    """An argparse type: a number in [low, high] (NaN and infinities refused)."""
    def check(text):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not low <= value <= high:  # also false for NaN
            raise argparse.ArgumentTypeError(f"{text!r} must be within [{low}, {high}]")
        return value
    return check


def check_memory(estimate: int, args, what: str) -> None:
    """Refuse (exit 2, with the estimate) a job whose memory estimate exceeds the budget."""
    try:
        budget.check(estimate, budget.budget_bytes(args.max_memory), what,
                     "give --max-memory GB to raise it" if args.max_memory is None
                     else "--max-memory")
    except budget.OverBudget as exc:
        raise CliError(str(exc)) from None


#: Folders this run created, removed again (when still empty) if the run fails.
_created_folders: list = []


def _remove_created_folders() -> None:
    for folder in sorted(set(_created_folders), key=lambda p: len(p.parts), reverse=True):
        try:
            folder.rmdir()  # only if empty: a complete file is never removed
        except OSError:
            pass
    _created_folders.clear()


def writable_folder(path) -> Path:
    """Create ``path`` (a folder) if needed and check a file can be made in it."""
    path = Path(path)
    try:
        missing = [p for p in (path, *path.parents) if not p.exists()]
        path.mkdir(parents=True, exist_ok=True)
        _created_folders.extend(missing)
        probe = path / f".sm_probe_{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise CliError(f"cannot write to {path}: {exc.strerror or exc}", 1) from None
    return path


# --------------------------------------------------------------------------- file and scene

def need_bpy(what: str):
    try:
        with interrupts.deferred():  # Ctrl+C inside Blender's start-up breaks it
            import bpy
    except ImportError:
        raise CliError(f"{what} needs Blender's bpy module: run it with the bpy wheel "
                       f"(e.g. .venv-bpy5.3/bin/python -m addon ...) or as "
                       f"blender -b FILE -c {PROG} ...", 1) from None
    return bpy


def open_file(path, default=None):
    """Open the .blend ``path``; with none given, keep the file Blender has open (blender -b
    FILE -c ...) or open ``default``. Returns (scene, label)."""
    need_bpy("this command")
    from .blender import files

    current = files.current_path()
    if path is None and current is not None:
        return files.current_scene(), current.name
    if path is None and default is None:
        raise CliError(f"give a .blend file (or run as blender -b FILE -c {PROG} ...)")
    path = Path(path if path is not None else default)
    if path.is_dir():
        raise CliError(f"{path} is a folder: give a .blend file")
    if not path.is_file():
        raise CliError(f"no such file: {path}")
    try:
        return files.open_file(path), path.name
    except files.Failed as exc:
        raise CliError(str(exc), 1) from None


def scene_parts(args, scene):
    """(objects, camera) of the job's --objects and --camera in ``scene``; --resolution, when
    given, becomes the scene's (addon.blender.job_scene)."""
    resolution = parse_resolution(getattr(args, "resolution", None))
    from .blender import job_scene

    try:
        return job_scene.scene_parts(scene, _split(args.objects), getattr(args, "camera", None),
                                     resolution)
    except ValueError as exc:
        raise CliError(str(exc)) from None


def check_view_transform(args, scene) -> None:
    """--view-transform must be one of this Blender's for the scene's display (exit 2)."""
    from .blender import job_scene

    try:
        job_scene.check_view_transform(scene, getattr(args, "view_transform", None))
    except ValueError as exc:
        raise CliError(str(exc)) from None


def _print_json(report) -> None:
    from .core.report import report_json

    print(report_json(report))


# --------------------------------------------------------------------------- explore

def _explore(args) -> int:
    from .core.explorer import write_explorer

    registry = model_files.registry()  # with the user's models of --models-dir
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
    params = parse_params(args.param, models)
    scene, label = open_file(args.file, MAIN_SAMPLE if args.file is None else None)
    objects, camera = scene_parts(args, scene)
    from .blender import compare as bc, job_scene

    width, height = job_scene.resolution(scene)
    check_memory(budget.render_bytes(width, height, cells=len(models) * len(frequencies) + 1),
                 args, f"a {width}x{height} comparison of {len(models) * len(frequencies)} cells")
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
    params = parse_params(args.param, [model])
    scene, label = open_file(args.file)
    from .blender import compare as bc
    from .blender import fitting

    try:
        objects = bc.pick_objects(scene, _split(args.objects))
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

OUTPUT_TOKENS = ("model", "frequency", "engine", "frame")
#: A plain format spec: fill/align and a width of at most two digits ({frame:04d}, {model:>8}).
_PLAIN_SPEC = re.compile(r"(?:.?[<>^])?0?\d{0,2}d?")


def _check_tokens(pattern: str) -> None:
    """Only the documented tokens, no attribute or index access, plain specs only."""
    usage = (f"(tokens: {{model}}, {{frequency}}, {{engine}}, {{frame}} with a plain width "
             "such as {frame:04d}, or # for the frame)")
    try:
        fields = list(string.Formatter().parse(pattern))
    except ValueError as exc:
        raise CliError(f"--output {pattern!r}: {exc} {usage}") from None
    for _, name, spec, conversion in fields:
        if name is None:
            continue
        if name not in OUTPUT_TOKENS or conversion or not _PLAIN_SPEC.fullmatch(spec or ""):
            shown = "{" + name + (f"!{conversion}" if conversion else "") + \
                    (f":{spec}" if spec else "") + "}"
            raise CliError(f"--output {pattern!r}: {shown} is not allowed {usage}")
        if spec and spec.endswith("d") and name != "frame":
            raise CliError(f"--output {pattern!r}: {{{name}:{spec}}} is not a number {usage}")


def _output_path(pattern: str, **tokens) -> Path:
    """One output's path; ``pattern`` was checked once by ``_check_tokens``."""
    frame = tokens["frame"]
    text = re.sub(r"#+", lambda m: f"{frame:0{len(m.group())}d}", pattern)
    return Path(text.format(**tokens))


def _check_pattern(pattern, models, frequencies, frames, engine):
    suffix = Path(pattern).suffix.lower()
    if suffix not in (".png", ".exr"):
        raise CliError(f"--output {pattern!r}: the file name must end in .png or .exr")
    names = {_output_path(pattern, model=m, frequency=f, engine=engine, frame=t)
             for m in models for f in frequencies for t in frames}
    if len(names) < len(models) * len(frequencies) * len(frames):
        raise CliError(f"--output {pattern!r}: several renders would share a file name; "
                       "put {model}, {frequency} and # (the frame) in the pattern")
    return suffix


def render_job(args):
    """Check a render job and open its scene (nothing is rendered): the job as
    ``addon.blender.render.RenderJob``. A farm worker calls this for its one cell, the
    client for the whole job."""
    need_bpy(args.command)
    models = parse_models(args.models, default=["blinn_phong"])
    valid = RENDER_FREQUENCIES + ((FLAT_NORMAL,) if args.engine != "software" else ())
    frequencies = parse_frequencies(args.frequencies, valid, default=["phong"])
    params = parse_params(args.param, models)
    _check_tokens(args.output)
    scene, label = open_file(args.file)
    frames = parse_frames(args.frames) or [scene.frame_current]
    objects, camera = scene_parts(args, scene)
    from .blender import job_scene
    from .blender.render import RenderJob

    width, height = job_scene.resolution(scene)
    check_memory(budget.render_bytes(width, height), args, f"a {width}x{height} render")
    outputs = len(models) * len(frequencies) * len(frames)
    if outputs > MAX_OUTPUTS and not args.yes:
        raise CliError(f"this job would write {outputs} files (models x frequencies x "
                       f"frames); more than {MAX_OUTPUTS} needs --yes")
    check_view_transform(args, scene)
    suffix = _check_pattern(args.output, models, frequencies, frames, args.engine)
    say = progress if not args.quiet else (lambda message: None)
    job = RenderJob(scene=scene, objects=objects, models=models, frequencies=frequencies,
                    frames=frames, engine=args.engine,
                    path_for=functools.partial(_output_path, args.output), suffix=suffix,
                    samples=args.samples, params=params, camera=camera,
                    view_transform=args.view_transform,
                    shadows=SHADOW_CHOICES[getattr(args, "shadows", "scene")], report=say,
                    label=label)
    say(f"render: {outputs} file(s): {len(models)} model(s) x {len(frequencies)} "
        f"frequency(ies) x {len(frames)} frame(s), {width}x{height}, engine {args.engine}")
    for folder in {job.path(m, f, t).parent for t, m, f in job.cells()}:
        writable_folder(folder if str(folder) else ".")
    return job


def _render(args) -> int:
    job = render_job(args)
    if on_farm(args):
        rows = farm_module().render(args, job)
    else:
        from .blender import render as br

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
    for name in files:  # every file checked before any is shaded
        if name is not None and not Path(name).exists():
            raise CliError(f"no such file: {name}")
    say = progress if not args.quiet else (lambda m: None)
    if on_farm(args):
        reports = farm_module().shade(args, files, say)
    else:
        reports = [shade_file(args, name) for name in files]
    if args.json:
        _print_json(reports[0] if len(reports) == 1 else {"files": reports})
    else:
        for entry in reports:
            if entry.get("error"):
                print(f"{entry['file']}: FAILED: {entry['error']}")
            else:
                print(entry.pop("summary", ""))
                print(f"Saved {entry['saved']}")
    ok = [e for e in reports if not e.get("error")
          and any(o["status"] in ("done", "cached") for o in e["objects"])]
    return 0 if len(ok) == len(reports) else 1


def shade_file(args, path) -> dict:
    """The software pass on one file's meshes, then the file saved (over itself or to
    --output): the report of that file (as --json prints it, with 'summary' text)."""
    models = parse_models([args.model])
    frequency = parse_frequencies([args.frequency], SOFTWARE_FREQUENCIES)[0]
    params = parse_params(args.param, models)
    scene, label = open_file(path)
    from .blender import files

    target = Path(args.output) if args.output else files.current_path()
    if target.suffix != ".blend":
        raise CliError(f"--output {str(target)!r}: the file name must end in .blend")
    writable_folder(target.parent)
    objects, _ = scene_parts(args, scene)
    try:
        from .blender import shade_job
    except ImportError as exc:
        raise CliError(f"the software pass is not available: {exc}", 1) from None
    try:
        result = shade_job.shade_and_save(scene, objects, models[0], frequency, target,
                                          params=params, shadows=SHADOW_CHOICES[args.shadows])
    except files.Failed as exc:
        raise CliError(str(exc), 1) from None
    report = {"file": label, "saved": str(target), "model": models[0],
              "frequency": frequency, "objects": shade_job.report_of(result),
              "warnings": list(getattr(result, "warnings", []))}
    if not args.json:
        report["summary"] = str(result)
    return report


# --------------------------------------------------------------------------- bench

def _bench(args) -> int:
    need_bpy(args.command)
    if not args.time_vs_error:
        raise CliError("bench needs --time-vs-error (the only benchmark so far)")
    models = parse_models(args.models)
    frequencies = parse_frequencies(args.frequencies)
    params = parse_params(args.param, models)
    levels = parse_levels(args.levels)
    if args.max_error is not None and not (args.max_error > 0 and math.isfinite(args.max_error)):
        raise CliError(f"--max-error {args.max_error}: must be a positive finite number")
    scene, label = open_file(args.file, BENCH_SAMPLE if args.file is None else None)
    objects, camera = scene_parts(args, scene)
    from .blender import compare as bc, job_scene
    from .core.imageio import write_png, write_text
    from .core.plots import error_time_plot
    from .core.report import report_json

    deepest = max(levels[-1] + 1 if args.reference_level is None else args.reference_level,
                  levels[-1])
    faces = job_scene.face_count(objects)
    check_memory(budget.subdivision_bytes(faces, deepest), args,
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

#: --shadows on the command line -> the API's shadows choice
SHADOW_CHOICES = {"scene": None, "on": True, "off": False}


def _shadows_option(sub):
    sub.add_argument("--shadows", choices=tuple(SHADOW_CHOICES), default="scene",
                     help="scene: each light's Cast Shadow and each object's shadow "
                          "visibility (default); on: every light casts; off: the classic "
                          "formula alone")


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


def _farm_options(sub, cell):
    farm = sub.add_mutually_exclusive_group()
    farm.add_argument("--scheduler", metavar="ADDRESS",
                      help=f"run each {cell} as a task on a running Dask scheduler, e.g. "
                           "tcp://farm:8786 (workers need the files at the same paths: "
                           "docs/farm.md)")
    farm.add_argument("--workers", type=within(1, 256, int), metavar="N",
                      help=f"run each {cell} as a task on N local worker processes")


def _common(sub, file_help="the .blend file", nargs="?"):
    sub.add_argument("file", nargs=nargs, help=file_help)
    sub.add_argument("--objects", action="append", metavar="NAMES",
                     help="mesh objects, comma-separated (default: every renderable mesh)")
    sub.add_argument("--param", action="append", metavar="NAME=VALUE",
                     help="a model parameter, e.g. shininess=64 or diffuse=0.8,0.2,0.1")
    sub.add_argument("--json", action="store_true", help="print a machine-readable report")
    sub.add_argument("--quiet", action="store_true", help="no progress on stderr")
    sub.add_argument("--max-memory", type=positive(float), metavar="GB",
                     help=f"memory budget of the job (default: {budget.DEFAULT_FRACTION:.0%} "
                          "of the memory available when it starts)")


def parser() -> argparse.ArgumentParser:
    top = argparse.ArgumentParser(
        prog=PROG, description="Classic shading models, headless. With no arguments: the "
                               "comparison sheet of sample_blends/lookdev.blend into out/.")
    top.add_argument("--models-dir", action="append", metavar="DIR", default=[],
                     help="a folder of your own model .toml files, loaded beside the bundled "
                          "ones (repeatable; give it before the command)")
    sub = top.add_subparsers(dest="command")

    compare = sub.add_parser("compare", help="the comparison sheet: models x frequencies "
                                             "next to a Cycles reference")
    _common(compare, "the .blend file (default: the open file, else sample_blends/lookdev.blend)")
    compare.add_argument("--models", action="append", help="model ids (default: all)")
    compare.add_argument("--frequencies", action="append",
                         help="flat, gouraud, phong (per pixel); default: all three")
    compare.add_argument("--samples", type=positive(int), default=REFERENCE_SAMPLES,
                         help=f"Cycles samples per pixel of the reference (default "
                              f"{REFERENCE_SAMPLES})")
    compare.add_argument("--resolution", metavar="WxH", help="override the scene's resolution")
    compare.add_argument("--camera", help="camera object (default: the scene's)")
    compare.add_argument("--heatmaps", action=argparse.BooleanOptionalAction, default=True,
                         help="difference heat maps next to the cells (default: on)")
    compare.add_argument("--view-transform", help="show the sheet through this view transform "
                         "(default: the scene's colour management, e.g. AgX, Filmic, Standard)")
    compare.add_argument("--linear-exr", action="store_true", help="also write each cell and "
                         "the reference as a linear float EXR (and its PNG) into OUTPUT/cells")
    compare.add_argument("--fit", action="store_true",
                         help="each cell uses the model's parameters fitted to the object's "
                              "look as Cycles renders it, not the starting rule's")
    compare.add_argument("--incidence", type=within(0.0, 90.0), default=45.0,
                         help="angle of incidence of the polar lobe plot, degrees (default 45)")
    compare.add_argument("--output", default=str(MAIN_OUTPUT), help="output folder (default out/)")
    _farm_options(compare, "cell and the reference")
    _shadows_option(compare)
    compare.add_argument("--reference", choices=("direct", "full"), default="direct",
                         help="direct: the same Principled BSDF, lights and shadows, no "
                              "indirect light (default: a cell's error is its model); full: "
                              "path tracing with indirect light")
    compare.set_defaults(run=_compare)

    render = sub.add_parser("render", help="render models x frequencies x frames")
    _common(render)
    render.add_argument("--models", action="append", help="model ids (default blinn_phong)")
    render.add_argument("--frequencies", action="append",
                        help="flat, gouraud, phong (per pixel); flat_normal for the Blender "
                             "engines; default phong")
    render.add_argument("--engine", choices=ENGINES, default="software")
    render.add_argument("--resolution", metavar="WxH")
    render.add_argument("--samples", type=positive(int), help="Cycles / EEVEE samples")
    render.add_argument("--camera", help="camera object (default: the scene's)")
    render.add_argument("--frames", metavar="A-B", help="frame or range (default: current)")
    render.add_argument("--view-transform", help="for PNG output (default: the scene's colour "
                        "management; EXR is always linear)")
    render.add_argument("--yes", action="store_true",
                        help=f"allow a job of more than {MAX_OUTPUTS} files")
    render.add_argument("--output", default="out/{model}_{frequency}_####.png",
                        help="file pattern with {model} {frequency} {engine} {frame} or #### "
                             "(.png or .exr; default out/{model}_{frequency}_####.png)")
    _farm_options(render, "file (model x frequency x frame)")
    _shadows_option(render)
    render.set_defaults(run=_render)

    shade = sub.add_parser("shade", help="the software pass on a file's meshes; save the file")
    _common(shade, "the .blend file(s): each is shaded and saved over itself", nargs="*")
    shade.add_argument("--model", default="blinn_phong")
    shade.add_argument("--frequency", default="gouraud", help="flat or gouraud")
    shade.add_argument("--output", help="save to this .blend instead of over the file")
    _farm_options(shade, "file")
    _shadows_option(shade)
    shade.set_defaults(run=_shade)

    bench = sub.add_parser("bench", help="benchmarks: --time-vs-error")
    _common(bench, "the .blend file (default: the open file, else "
                   "sample_blends/gouraud_highlight.blend)")
    bench.add_argument("--time-vs-error", action="store_true",
                       help="time and error for each model, frequency and tessellation level")
    bench.add_argument("--models", action="append", help="model ids (default: all)")
    bench.add_argument("--frequencies", action="append")
    bench.add_argument("--levels", default="0-5", help="Subdivision Surface levels (0-5)")
    bench.add_argument("--reference-level", type=within(0, MAX_LEVEL, int),
                       help="level of the per-pixel reference (default: highest level + 1)")
    bench.add_argument("--repeats", type=positive(int), default=3, help="best of N timings")
    bench.add_argument("--max-error", type=float, metavar="E",
                       help="pick, per object, the cheapest setting with RMSE under E")
    bench.add_argument("--resolution", metavar="WxH")
    bench.add_argument("--camera")
    bench.add_argument("--output", default="out/bench", help="output folder (default out/bench)")
    bench.set_defaults(run=_bench)

    fit = sub.add_parser("fit", help="fit a model to each material's Principled BSDF as "
                                     "Cycles renders it")
    _common(fit)
    fit.add_argument("--model", required=True, help="the model id to fit")
    fit.set_defaults(run=_fit)

    models = sub.add_parser("models", help="list the models and their parameters")
    models.add_argument("--json", action="store_true")
    models.set_defaults(run=_models)

    explore = sub.add_parser("explore", help="the model explorer: sliders, lobes, a lit "
                                             "sphere and albedo in one HTML page")
    explore.add_argument("--models", action="append", help="model ids (default: all)")
    explore.add_argument("--out", "--output", dest="out", default=str(MAIN_OUTPUT),
                         help="output folder (default out/)")
    explore.add_argument("--json", action="store_true", help="print a machine-readable report")
    explore.set_defaults(run=_explore)

    sphere = sub.add_parser("shade-sphere", help="the software pass of every model on a "
                                                 "built-in UV sphere, timed (no Blender)")
    sphere.add_argument("--json", action="store_true", help="print a machine-readable report")
    sphere.set_defaults(run=_shade_sphere)

    demo = sub.add_parser("demo", help="what make demo runs: the comparison sheet of "
                                       "sample_blends/lookdev.blend into out/ (as no command)")
    demo.set_defaults(run=_main_command)
    return top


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
    _created_folders.clear()
    with interrupts.handled():
        code = _run(argv)
    if code:
        _remove_created_folders()
    _created_folders.clear()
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
            parser().print_usage(sys.stderr)
            return 2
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
