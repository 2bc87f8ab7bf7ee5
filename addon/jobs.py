"""The command line's input, checked once, and the jobs made from it: shared by ``cli`` (a
run in one process) and ``farm`` (the client, and each task on its worker), so a task is
checked by exactly the code that checked the whole job, and ``farm`` never imports ``cli``.

Every number from outside goes through ``whole`` or ``number`` (ranges: docs/limits.md):
integers within what Blender and Python accept, frames within Blender's frame range,
memory budgets finite and positive. A bad value is a ``CliError``: one line, exit 2,
raised before anything is opened or written. Frame ranges stay ``range`` objects, counted
and never built, so a typo such as 1-100000000000 is refused without allocating.
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import os
import re
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from . import output_patterns
from .core import budget, interrupts, models as model_files
from .core.frequencies import ALIASES as FREQUENCY_ALIASES, FLAT_NORMAL, RENDERED
from .core.frequencies import SOFTWARE as SOFTWARE_FREQUENCIES

PROG = "shading_models"
RENDER_FREQUENCIES = RENDERED

#: Blender's frame range (Scene.frame_current's hard limits, MINAFRAME / MAXFRAME): a frame
#: outside it is clamped by frame_set, so every later frame would render as the last one.
FRAME_MIN, FRAME_MAX = -1048574, 1048574
#: Cycles' samples per pixel go up to 2^24 (scene.cycles.samples' hard maximum); EEVEE's
#: property takes more, but the same cap holds for both (one rule per option).
MAX_SAMPLES = 2**24
#: --repeats: best of at most this many timings.
MAX_REPEATS = 1000
#: --max-memory in GB: a budget beyond a pebibyte cannot be meant (and 1e308 overflows).
MAX_MEMORY_GB = 1024.0**2
#: Longest digit string read as an integer: Python refuses int() of over 4300 digits with
#: its own message, and nothing here needs more than 20.
MAX_DIGITS = 20
#: A render job writing more files than this asks for --yes (a typo in --frames is common).
MAX_OUTPUTS = 10_000
#: --workers: local worker processes.
MAX_WORKERS = 256
#: Largest image side (--resolution).
MAX_SIDE = 16384


class CliError(Exception):
    """One line for the user, and the exit code (2: bad usage, 1: failed)."""

    def __init__(self, message: str, code: int = 2):
        super().__init__(message)
        self.code = code


def progress(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


# --------------------------------------------------------------------------- numbers

_WHOLE = re.compile(r"[+-]?\d{1,%d}" % MAX_DIGITS)


def whole(option: str, text, low: int, high: int) -> int:
    """``text`` as an integer in [low, high], else CliError naming ``option``."""
    shown = str(text).strip()
    if not _WHOLE.fullmatch(shown) or not low <= int(shown) <= high:
        raise CliError(f"{option} {str(text)[:40]!r}: expected a whole number from {low} "
                       f"to {high}")
    return int(shown)


def number(option: str, text, low: float, high: float, *, above_low: bool = False) -> float:
    """``text`` as a finite float in [low, high] (``above_low``: (low, high]), else
    CliError naming ``option``; NaN, infinities and overflowing text are refused."""
    try:
        value = float(str(text).strip())
    except ValueError:
        value = math.nan
    inside = (value > low if above_low else value >= low) and value <= high  # NaN: False
    if not (inside and math.isfinite(value)):
        if math.isinf(high):
            shown = f"above {_plain(low)}" if above_low else f"of at least {_plain(low)}"
        else:
            shown = (f"within ({_plain(low)}, {_plain(high)}]" if above_low else
                     f"within [{_plain(low)}, {_plain(high)}]")
        raise CliError(f"{option} {str(text)[:40]!r}: expected a finite number {shown}")
    return value


def _plain(bound: float) -> str:
    return str(int(bound)) if math.isfinite(bound) and bound == int(bound) else f"{bound:g}"


def as_type(check, *bounds, **keywords):
    """``check`` (whole or number) as an argparse type: the parser's one line names the
    option, so the message here is the rest of it."""
    def parse(text):
        try:
            return check("", text, *bounds, **keywords)
        except CliError as exc:
            raise argparse.ArgumentTypeError(str(exc).strip()) from None
    parse.__name__ = check.__name__  # argparse names the type in some messages
    return parse


def parse_resolution(text):
    if text is None:
        return None
    match = re.fullmatch(r"\s*(\d{1,%d})\s*[xX]\s*(\d{1,%d})\s*" % (MAX_DIGITS, MAX_DIGITS),
                         text)
    if not match or not (0 < int(match[1]) <= MAX_SIDE and 0 < int(match[2]) <= MAX_SIDE):
        raise CliError(f"--resolution {text[:40]!r}: expected WIDTHxHEIGHT, each from 1 to "
                       f"{MAX_SIDE}, e.g. 640x480")
    return int(match[1]), int(match[2])


def parse_frames(text):
    """'A' or 'A-B' (or 'A:B') -> range(A, B + 1), within Blender's frame range; None
    when not given. A range, never a list: a million frames cost nothing to count."""
    if text is None:
        return None
    digits = r"-?\d{1,%d}" % MAX_DIGITS
    match = re.fullmatch(rf"\s*({digits})\s*(?:[-:]\s*({digits})\s*)?", text)
    if not match:
        raise CliError(f"--frames {text[:40]!r}: expected a frame or a range, e.g. 1-24")
    start = int(match[1])
    end = int(match[2]) if match[2] is not None else start
    if not (FRAME_MIN <= start <= FRAME_MAX and FRAME_MIN <= end <= FRAME_MAX):
        raise CliError(f"--frames {text[:40]!r}: Blender's frames go from {FRAME_MIN} to "
                       f"{FRAME_MAX}")
    if end < start:
        raise CliError(f"--frames {text!r}: the range ends before it starts")
    return range(start, end + 1)


#: --levels: the deepest Subdivision level bench renders (each level is 4x the faces).
HIGHEST_LEVEL = 7


def parse_levels(text, highest: int = HIGHEST_LEVEL):
    match = re.fullmatch(r"\s*(\d{1,%d})\s*(?:-\s*(\d{1,%d})\s*)?" % (MAX_DIGITS, MAX_DIGITS),
                         text or "")
    if not match:
        raise CliError(f"--levels {str(text)[:40]!r}: expected a level or a range, e.g. 0-5")
    start = int(match[1])
    end = int(match[2]) if match[2] is not None else start
    if end < start or end > highest:
        raise CliError(f"--levels {text!r}: levels go from 0 to at most {highest}")
    return list(range(start, end + 1))


def check_memory(estimate: int, args, what: str) -> None:
    """Refuse (exit 2, with the estimate) a job whose memory estimate exceeds the budget."""
    try:
        budget.check(estimate, budget.budget_bytes(args.max_memory), what,
                     "give --max-memory GB to raise it" if args.max_memory is None
                     else "--max-memory")
    except budget.OverBudget as exc:
        raise CliError(str(exc)) from None


# --------------------------------------------------------------------------- names

def split(values) -> list:
    """'a,b' 'c' -> ['a', 'b', 'c'] (lists may be given comma-separated or repeated)."""
    out = []
    for value in values or []:
        out.extend(v.strip() for v in str(value).split(",") if v.strip())
    return out


def object_names(args) -> list:
    """--objects A,B (comma-separated, repeatable) and --object NAME (one exact name,
    repeatable: a name with a comma or spaces at its ends), in the order given."""
    names = split(getattr(args, "objects", None)) + list(getattr(args, "object", None) or [])
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise CliError(f"--objects: {', '.join(map(repr, twice))} given more than once")
    return names


def parse_models(values, default=None) -> list:
    registry = model_files.registry()
    names = split(values) or list(default or [m.id for m in registry])
    if names == ["all"]:
        names = [m.id for m in registry]
    return _known_once(names, [m.id for m in registry], "model", "--models")


def parse_frequencies(values, valid=RENDER_FREQUENCIES, default=RENDER_FREQUENCIES) -> list:
    names = [FREQUENCY_ALIASES.get(n, n) for n in split(values)] or list(default)
    return _known_once(names, valid, "frequency", "--frequencies")


def _known_once(names, valid, kind: str, option: str) -> list:
    """``names`` if each is one of ``valid`` and none is given twice; else a CliError."""
    unknown = [n for n in names if n not in valid]
    if unknown:
        plural = "frequencies" if kind == "frequency" else f"{kind}s"
        raise CliError(f"unknown {kind} {', '.join(repr(n[:60]) for n in unknown)} "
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


#: The commands whose looks carry a colour band: the software pass, the node groups,
#: the rasterizer's cells. A fit (``fit``, ``compare --fit``) takes the models with their
#: ramps off.
BAND_COMMANDS = ("shade", "render", "compare", "bench")
#: The longest band text read (32 stops of [position, [r, g, b, a]] fit in under 3 KB).
MAX_BAND_TEXT = 16 * 1024
BAND_EXAMPLE = "'[[0,[0,0,0,1]],[0.5,[1,1,1,1]]]'"


@dataclass(frozen=True)
class BandReference:
    """A band to read from a ColorRamp node of the job's file, ``@MATERIAL:NODE`` (a
    material's node, else a node group's): ``resolve_band_references`` reads it once the
    file is open."""
    name: str  # the parameter
    owner: str  # the material or node group
    node: str
    text: str  # as given

    def where(self) -> str:
        return f"--param {self.name}={self.text[:80]}"


def _band_value(name: str, text: str):
    """A colour band's --param text: JSON stops, or ``@MATERIAL:NODE`` (a BandReference)."""
    text = text.strip()
    if text.startswith("@"):
        owner, sep, node = text[1:].rpartition(":")
        if not (sep and owner and node):
            raise CliError(f"--param {name}={text[:60]}: expected @MATERIAL:NODE, a ColorRamp "
                           f"node of the file, e.g. {name}='@Material:Color Ramp'")
        return BandReference(name, owner, node, text)
    if len(text) > MAX_BAND_TEXT:
        raise CliError(f"--param {name}: {len(text)} characters; a colour band is at most "
                       f"{MAX_BAND_TEXT}")
    try:
        return json.loads(text)
    except (ValueError, RecursionError) as exc:
        why = f"{exc.msg} at character {exc.pos}" if isinstance(exc, json.JSONDecodeError) \
            else "nested too deeply"
        raise CliError(f"--param {name}={text[:60]}: not a colour band ({why}): expected "
                       f"JSON stops [[position, [r, g, b, a]], ...], e.g. {name}={BAND_EXAMPLE}, "
                       f"or @MATERIAL:NODE") from None


def parse_params(values, models, colorbands: bool = False) -> dict:
    """--param NAME=VALUE (repeatable): numbers, colours 'r,g,b', true/false or a choice,
    checked against every chosen model (ids) that has that parameter. colorbands (the
    BAND_COMMANDS): the full models, whose colour bands are given as JSON stops or
    ``@MATERIAL:NODE`` (a BandReference, read by ``resolve_band_references``)."""
    registry = model_files.registry(colorbands=colorbands)
    ids = [m if isinstance(m, str) else m.id for m in models]
    params = {}
    for item in values or []:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise CliError(f"--param {item[:60]!r}: expected NAME=VALUE, e.g. shininess=64")
        owners = [registry[m] for m in ids if name in registry[m].inputs]
        if not owners:
            full = model_files.registry(colorbands=True)
            if not colorbands and any(name in full[m].inputs for m in ids if m in full):
                raise CliError(f"--param {name[:60]}: colour bands and their settings reach "
                               f"{', '.join(BAND_COMMANDS[:-1])} and {BAND_COMMANDS[-1]}, "
                               "not a fit (fit, compare --fit: the models with their ramps "
                               "off)")
            raise CliError(f"--param {name[:60]}: none of the models {', '.join(ids)} has a "
                           f"parameter {name[:60]!r}")
        band = any(m.inputs[name].type == "colorband" for m in owners)
        value = _band_value(name, text) if band else _value(text)
        if isinstance(value, BandReference):
            params[name] = value
            continue
        for model in owners:
            try:
                checked = model.inputs[name].validate(value)
            except (TypeError, ValueError) as exc:
                raise CliError(f"--param {name}={text[:60]}: {exc}") from None
        params[name] = checked if band else value  # a band in its canonical form
    return params


def resolve_band_references(params: dict, models, label: str = "the file") -> dict:
    """``params`` with each ``@MATERIAL:NODE`` band read from the open file's ColorRamp
    node (``blender.reading.colour_bands``): the stops, and the node's interpolation as
    the band's ``<band>_interpolation`` unless that was given too. A missing material or
    node, a node that is no ColorRamp or a band the model refuses is one CliError."""
    references = {n: v for n, v in params.items() if isinstance(v, BandReference)}
    if not references:
        return params
    bpy = need_bpy("a band read from a ColorRamp node")
    from .blender.reading import colour_bands

    registry = model_files.registry(colorbands=True)
    owners = [registry[m if isinstance(m, str) else m.id] for m in models]
    resolved = dict(params)
    for name, ref in references.items():
        holder = bpy.data.materials.get(ref.owner)
        tree = holder.node_tree if holder is not None else bpy.data.node_groups.get(ref.owner)
        if tree is None:
            raise CliError(f"{ref.where()}: {label} has no material or node group "
                           f"{ref.owner[:60]!r}")
        node = tree.nodes.get(ref.node)
        if node is None or node.bl_idname != colour_bands.NODE_IDNAME:
            ramps = [n.name for n in tree.nodes if n.bl_idname == colour_bands.NODE_IDNAME]
            raise CliError(f"{ref.where()}: {ref.owner[:60]!r} has no ColorRamp node "
                           f"{ref.node[:60]!r} (its ColorRamp nodes: "
                           f"{', '.join(map(repr, ramps)) or 'none'})")
        try:
            band, interpolation = colour_bands.read(node.color_ramp)
            for model in owners:
                if name in model.inputs:
                    band = model.inputs[name].validate(band)
        except ValueError as exc:
            raise CliError(f"{ref.where()}: {exc}") from None
        resolved[name] = band
        for model in owners:
            setting = colour_bands.interpolation_input(model, name)
            if setting is not None and setting not in params:
                resolved[setting] = interpolation
    return resolved


# --------------------------------------------------------------------------- folders

#: Folders this run created, removed again (when still empty) if the run fails.
created_folders: list = []


def remove_created_folders() -> None:
    for folder in sorted(set(created_folders), key=lambda p: len(p.parts), reverse=True):
        try:
            folder.rmdir()  # only if empty: a complete file is never removed
        except OSError:
            pass
    created_folders.clear()


def writable_folder(path) -> Path:
    """Create ``path`` (a folder) if needed and check a file can be made in it (with a
    fresh, unique probe file: a file of the user's is never touched)."""
    path = Path(path)
    try:
        missing = [p for p in (path, *path.parents) if not p.exists()]
        path.mkdir(parents=True, exist_ok=True)
        created_folders.extend(missing)
        handle, probe = tempfile.mkstemp(prefix=".sm_probe_", dir=path)
        os.close(handle)
        os.unlink(probe)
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
    from .blender.batch import files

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


def scene_parts(args, scene, say=None, keep_skipped=False):
    """(objects, camera) of the job's --objects / --object and --camera in ``scene``;
    --resolution, when given, becomes the scene's (addon.blender.batch.job_scene). Objects with
    nothing to render (no faces, a degenerate transform) are left out with a warning line
    each (``say``; stderr unless --quiet); none left is a CliError."""
    resolution = parse_resolution(getattr(args, "resolution", None))
    from .blender.batch import job_scene

    try:
        objects, camera, skipped = job_scene.scene_parts(
            scene, object_names(args), getattr(args, "camera", None), resolution,
            keep_skipped)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if say is None:
        say = progress if not getattr(args, "quiet", False) else (lambda m: None)
    for name, why in skipped:
        say(f"warning: {name}: skipped: {why}")
    return objects, camera


def check_view_transform(args, scene) -> None:
    """--view-transform must be one of this Blender's for the scene's display (exit 2)."""
    from .blender.batch import job_scene

    try:
        job_scene.check_view_transform(scene, getattr(args, "view_transform", None))
    except ValueError as exc:
        raise CliError(str(exc)) from None


# --------------------------------------------------------------------------- render

def _pattern(check, *arguments):
    try:
        return check(*arguments)
    except output_patterns.PatternError as exc:
        raise CliError(str(exc)) from None


def render_job(args, check_folders: bool = True):
    """Check a render job and open its scene (nothing is rendered): the job as
    ``addon.blender.batch.render.RenderJob``. A farm worker calls this for its one cell, the
    client for the whole job; the client alone makes and probes the output folders
    (``check_folders``): a worker killed mid-probe would leave its probe file there."""
    need_bpy(args.command)
    models = parse_models(args.models, default=["blinn_phong"])
    valid = RENDER_FREQUENCIES + ((FLAT_NORMAL,) if args.engine != "software" else ())
    frequencies = parse_frequencies(args.frequencies, valid, default=["phong"])
    params = parse_params(args.param, models, colorbands=True)
    held = _pattern(output_patterns.check_tokens, args.output)
    frames = parse_frames(args.frames)
    if frames is not None:  # counted before the file is opened: nothing is built
        outputs = len(models) * len(frequencies) * len(frames)
        if outputs > MAX_OUTPUTS and not args.yes:
            raise CliError(f"this job would write {outputs} files (models x frequencies x "
                           f"frames); more than {MAX_OUTPUTS} needs --yes")
    say = progress if not args.quiet else (lambda message: None)
    scene, label = open_file(args.file)
    frames = frames if frames is not None else range(scene.frame_current,
                                                     scene.frame_current + 1)
    params = resolve_band_references(params, models, label)
    objects, camera = scene_parts(args, scene, say)
    from .blender.batch import job_scene
    from .blender.batch.render import RenderJob

    check_looks(objects, models, params)
    width, height = job_scene.resolution(scene)
    check_memory(budget.render_bytes(width, height, corners=job_scene.scene_corners(scene)),
                 args, f"a {width}x{height} render")
    outputs = len(models) * len(frequencies) * len(frames)
    check_view_transform(args, scene)
    suffix = _pattern(output_patterns.check_pattern, args.output, held, models, frequencies,
                      frames, args.engine)
    job = RenderJob(scene=scene, objects=objects, models=models, frequencies=frequencies,
                    frames=frames, engine=args.engine,
                    path_for=functools.partial(output_patterns.output_path, args.output),
                    suffix=suffix,
                    samples=args.samples, params=params, camera=camera,
                    view_transform=args.view_transform,
                    shadows=SHADOW_CHOICES[getattr(args, "shadows", "scene")], report=say,
                    label=label)
    say(f"render: {outputs} file(s): {len(models)} model(s) x {len(frequencies)} "
        f"frequency(ies) x {len(frames)} frame(s), {width}x{height}, engine {args.engine}")
    folder_part = str(Path(args.output).parent)
    if "{" in folder_part or "#" in folder_part:  # folders per cell: each made (one pass)
        folders = {job.path(m, f, t).parent for t in frames for m in models
                   for f in frequencies}
    else:
        folders = {Path(folder_part)}
    for folder in folders if check_folders else ():
        writable_folder(folder if str(folder) else ".")
    return job


def check_looks(objects, models, params) -> None:
    """Every object's look gives every model valid parameters, before any render: a NaN
    Roughness is one line naming the object, the material and the input (exit 2)."""
    from .blender.batch import compare as bc
    from .blender.backends import materials

    registry = model_files.registry(colorbands=True)  # an object's own bands checked too
    for obj in objects:
        look = bc.look_of(obj)
        where = f"{obj.name}, material {look['material']}" if look.get("material") \
            else obj.name
        problem = materials.look_problem(look)
        if problem:
            raise CliError(f"{where}: {problem}; nothing was rendered")
        for model in models:
            model = registry[model] if isinstance(model, str) else model
            try:
                bc.cell_params(model, look, params)
            except ValueError as exc:
                raise CliError(f"{where}: {model.id}: {exc}; nothing was rendered") from None


#: --shadows on the command line -> the API's shadows choice
SHADOW_CHOICES = {"scene": None, "on": True, "off": False}


# --------------------------------------------------------------------------- shade

def shade_target(args, path):
    """Check one file of a ``shade`` job completely (its options, the file opens, it has
    something to shade, its target can be written) without writing anything: (models,
    frequency, params, scene, label, objects, target)."""
    models = parse_models([args.model])
    frequency = parse_frequencies([args.frequency], SOFTWARE_FREQUENCIES)[0]
    params = parse_params(args.param, models, colorbands=True)
    scene, label = open_file(path)
    params = resolve_band_references(params, models, label)
    from .blender.batch import files

    target = Path(args.output) if args.output else files.current_path()
    if target.suffix != ".blend":
        raise CliError(f"--output {str(target)!r}: the file name must end in .blend")
    objects, _ = scene_parts(args, scene, say=lambda m: None, keep_skipped=True)
    writable_folder(target.parent)
    return models, frequency, params, scene, label, objects, target


def shade_file(args, path) -> dict:
    """The software pass on one file's meshes, then the file saved (over itself or to
    --output): the report of that file (as --json prints it, with 'summary' text)."""
    models, frequency, params, scene, label, objects, target = shade_target(args, path)
    from .blender.batch import files

    try:
        from .blender.batch import shade_job
    except ImportError as exc:
        raise CliError(f"the software pass is not available: {exc}", 1) from None
    try:
        result = shade_job.shade_and_save(scene, objects, models[0], frequency, target,
                                          params=params,
                                          shadows=SHADOW_CHOICES[args.shadows])
    except files.Failed as exc:
        raise CliError(str(exc), 1) from None
    report = {"file": label, "saved": str(target), "model": models[0],
              "frequency": frequency, "objects": shade_job.report_of(result),
              "warnings": list(getattr(result, "warnings", []))}
    if not args.json:
        report["summary"] = str(result)
    return report
