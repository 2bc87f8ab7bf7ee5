"""Blender glue for comparing looks: collect a scene's objects, lights and camera; render
cells with the software rasterizer; render the reference with Cycles; measure run time
against error over tessellation levels. The pure parts are in ``core.metrics``, ``core.lobes``,
``core.plots``, ``core.sheet`` and ``core.report``.

The look of an object is its first material's Principled BSDF (Base Color, Roughness, IOR;
defaults 0.8 grey, 0.5, 1.45 when it has none). Every model's parameters are derived from
it by ``core.looks.params_from_look``, the mapping Apply uses too (Base Color -> ``diffuse``;
Roughness r -> Beckmann ``roughness`` m = r^2, or ``shininess`` 2/r^4 - 2 for Blinn-Phong
and a quarter of that for Phong, Walter et al. 2007; Blender Internal's 2.79 inputs), and
the reference is a fresh Principled BSDF with the same Base Color, Roughness and IOR
(Metallic 0), path traced by Cycles under the scene's real lights. An object with Own
Settings keeps the parameters it set for a model in that model's cells (a row of spheres,
one Blender Internal shader pair each). ``params`` given by the user change the cells only.
"""

from __future__ import annotations

import math
import sys
import tempfile
import time
from pathlib import Path
from typing import NamedTuple

import bpy
import numpy as np

from ...core import models as model_files
from ...core.imageio import write_png, write_text
from ...core.lobes import LOBE_ANGLES, lobe_curves
from ...core.metrics import error_metrics, heat_map
from ...core.plots import polar_plot_image, polar_svg
from ...core.report import report_html, report_json
from ...core.sheet import compose_sheet
from ...core import looks
from ...core.looks import Look
from ...core.looks import params_from_look  # noqa: F401  (the one mapping; re-exported)
from ...core.explorer import write_explorer
from ...core import shadows as core_shadows
from ...core.frequencies import RENDERED
from ...core.raster import render
from ...core.tracing import TracedScene
from ..reading import colour as colour_io
from ..reading import scene as scene_io
from ..reading.colour import set_output_format  # noqa: F401  (bc.set_output_format)
from ..backends import applying
from ..backends.materials import material_look
from ..ui.properties import own_params
from ..reading import occluders, versions
from ..reading.saved import Saved
from .still_render import EXACT_CYCLES, reference_material, render_still  # noqa: F401
from ..reading.camera import camera_from_object, meshes_from_scene
from ...core.numerics import REFERENCE_SAMPLES  # noqa: E402  (compare.REFERENCE_SAMPLES)

#: A look when an object has no Principled BSDF.
DEFAULT_LOOK = looks.DEFAULT_LOOK

#: Pixels whose Cycles alpha is above this count as covered.
COVERED_ALPHA = 0.5


def progress(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


ENGINES = {"cycles": "CYCLES", "workbench": "BLENDER_WORKBENCH"}


def engine_id(engine: str) -> str:
    return versions.eevee_engine() if engine == "eevee" else ENGINES[engine]


# --------------------------------------------------------------------------- the scene

def renderable_meshes(scene):
    return [o for o in scene.objects if o.type == "MESH" and not o.hide_render]


def pick_objects(scene, names=None):
    """The named objects (all renderable meshes when ``names`` is empty). An unknown or
    non-mesh name raises ValueError listing the meshes there are."""
    meshes = renderable_meshes(scene)
    if not names:
        if not meshes:
            raise ValueError("the scene has no mesh to render")
        return meshes
    by_name = {o.name: o for o in meshes}
    unknown = [n for n in names if n not in by_name]
    if unknown:
        raise ValueError(f"no mesh named {', '.join(map(repr, unknown))} in the scene "
                         f"(meshes: {', '.join(sorted(by_name)) or 'none'})")
    return [by_name[n] for n in names]


def _first_material(obj):
    """The first slot's user material (behind a material Apply made: its original)."""
    slots = (applying.original_material(obj, i) for i in range(len(obj.material_slots)))
    return next((m for m in slots if m is not None), None)


def look_of(obj) -> dict:
    """{'base_color', 'roughness', 'ior', 'specular', 'specular_tint', 'material', 'own'}:
    see the module docstring; 'own' holds the parameters the object's Own Settings set,
    per model (properties.own_params)."""
    material = _first_material(obj)
    own = {"own": own_params(obj)}  # an object's Own Settings win over its material's look
    # No material: the default look (the reference needs a whole Principled look), where
    # Apply keeps the model's defaults. Parts a material's look leaves open (None) do too.
    look = {**DEFAULT_LOOK, **{k: v for k, v in (material_look(material) or {}).items()
                               if v is not None}}
    return {**look, "material": material.name if material else None, **own}


def cell_params(model, look: dict, extra: dict | None, fit: bool = False) -> dict:
    """The look's parameters for ``model`` with the user's ``extra`` ones that the model
    has on top, validated (ValueError on a bad value). fit: the parameters fitted to the
    look's Principled BSDF as Cycles renders it (``fitting.look_params``; ``extra`` held)
    instead of the rule's."""
    if fit:  # the models with their ramps off: a fit varies no band setting
        from . import fitting

        base = model_files.without_colorbands(model)
        banded = sorted(k for k in extra or {} if k in model.inputs and k not in base.inputs)
        if banded:
            raise ValueError(f"a fit takes the models with their ramps off: leave out "
                             f"{', '.join(banded)} (or the fit)")
        model.resolve({k: v for k, v in (extra or {}).items() if k in model.inputs})
        return fitting.look_params(base, look, extra)
    params = params_from_look(model, look)
    own = look.get("own", {}).get(model.id, {})  # its bands too (the full models)
    params.update({k: v for k, v in own.items() if k in model.inputs})
    params.update({k: v for k, v in (extra or {}).items() if k in model.inputs})
    model.resolve(params)
    return params


class SceneData:
    """What the renders need, read once: camera, lights, world-space meshes and looks."""

    def __init__(self, scene, objects, camera_object=None, shadows=None):
        self.scene = scene
        self.objects = list(objects)
        self.shadows = shadows  # None: the scene's; True: every light casts; False: none
        camera_object = camera_object or scene.camera
        if camera_object is None:
            raise ValueError("the scene has no camera (give --camera NAME)")
        self.camera_object = camera_object
        self.refresh()

    def refresh(self):
        scene = self.scene
        depsgraph = bpy.context.evaluated_depsgraph_get()
        self.camera = camera_from_object(self.camera_object, scene)
        self.lights, self.skipped_lights = scene_io.scene_lights(scene, shadows=self.shadows)
        names = [o.name for o in self.objects]
        by_name = {m.name: m for m in meshes_from_scene(scene, depsgraph)}
        self.meshes = [by_name[n] for n in names if n in by_name]
        # the cells' shadow casters: the chosen objects that cast (the reference hides
        # every other object), built once per frame
        casting = {o.name for o in self.objects if occluders.casts_shadow(o)}
        self.caster = None
        if any(light.casts_shadow for light in self.lights):
            self.caster = core_shadows.caster_of([m for m in self.meshes if m.name in casting])
        self.looks = [look_of(o) for o in self.objects if o.name in by_name]
        self.names = [m.name for m in self.meshes]


def world_color(scene) -> tuple:
    """The world's constant color (a Background node's Color x Strength, else the world's
    color; black without a world): what the traced rays see where they leave the scene."""
    world = scene.world
    if world is None:
        return (0.0, 0.0, 0.0)
    # Blender 5 worlds always use nodes (reading use_nodes is deprecated there)
    tree = world.node_tree if versions.has("nodes_always") or world.use_nodes else None
    for node in (tree.nodes if tree is not None else ()):
        if node.type == "BACKGROUND" and not node.inputs["Color"].is_linked:
            strength = float(node.inputs["Strength"].default_value)
            return tuple(float(c) * strength for c in node.inputs["Color"].default_value[:3])
    return tuple(float(c) for c in world.color)


class Cell(NamedTuple):
    """One software cell: image (h, w, 3) float32 linear, covered (h, w) bool, index (h, w)
    int32 (the mesh seen, -1 for none), seconds, and bad: pixels the core made black."""

    image: np.ndarray
    covered: np.ndarray
    index: np.ndarray
    seconds: float
    bad: int


def software_render(data: SceneData, model, frequency: str, extra_params=None,
                    fit: bool = False) -> Cell:
    """One cell: each object rendered with its own parameters, composited by depth."""
    cam = data.camera
    h, w = cam.resolution_y, cam.resolution_x
    params = [cell_params(model, look, extra_params, fit) for look in data.looks]
    bound = [Look(model, p) for p in params]  # each object's, bound once for its renders
    start = time.perf_counter()
    image = np.zeros((h, w, 3), np.float32)
    depth = np.full((h, w), np.inf, np.float32)
    index = np.full((h, w), -1, np.int32)
    bad = 0
    traced = None
    if model.traced and frequency == "phong":  # Whitted, Hall: their rays, in this scene
        traced = TracedScene(data.meshes, model, data.lights, bound,
                             world=world_color(data.scene), shadow_caster=data.caster)
    for k, mesh in enumerate(data.meshes):
        frame = render([mesh], cam, bound[k], data.lights, None, frequency, buffers=True,
                       shadow_caster=data.caster, traced=traced)
        nearer = frame.coverage & (frame.depth < depth)
        image[nearer] = frame.image[nearer]
        depth[nearer] = frame.depth[nearer]
        index[nearer] = k
        bad += frame.bad
    return Cell(image, index >= 0, index, time.perf_counter() - start, bad)


# --------------------------------------------------------------------------- reference

#: The comparison's references: what Cycles renders the chosen objects with.
REFERENCES = {
    "direct": "direct light only (bounces 0), each light casting as the cells' shadows do",
    "full": "path tracing with indirect light and the scene's own shadows",
}


def render_reference(data: SceneData, samples: int = REFERENCE_SAMPLES, reference="direct"):
    """Cycles path tracing of the chosen objects, each with a Principled BSDF from its look,
    under the scene's lights: (image (h, w, 3) linear, alpha (h, w), seconds). Denoiser off,
    pixel-centre filter (as the rasterizer samples), Standard view, 32-bit EXR read back.
    reference 'direct': no bounces and each light's Cast Shadow set as the cells' lights
    (``data.lights``); 'full': today's path tracing. Everything changed in the file is put
    back afterwards."""
    if reference not in REFERENCES:
        raise ValueError(f"reference must be one of {', '.join(REFERENCES)}; got {reference!r}")
    scene = data.scene
    saved = Saved()
    made, slot_materials = [], []
    chosen = {o.name for o in data.objects}
    try:
        for obj in scene.objects:
            if obj.type in ("MESH", "CURVE", "SURFACE", "FONT", "META") and obj.name not in chosen:
                saved.set(obj, "hide_render", True)
        for obj, look in zip(data.objects, data.looks):
            material = reference_material(look, f"sm_reference {obj.name}")
            made.append(material)
            if len(obj.material_slots) == 0:
                obj.data.materials.append(material)
                slot_materials.append((obj, None, None))
            else:
                for index, slot in enumerate(obj.material_slots):
                    slot_materials.append((obj, index, slot.material))
                    slot.material = material
        saved.set(scene.render, "engine", "CYCLES")
        cycles = scene.cycles
        for name, value in (*EXACT_CYCLES, ("samples", int(samples))):
            saved.set(cycles, name, value)
        if reference == "direct":
            saved.set(cycles, "max_bounces", 0)
            casting = {light.name: light.casts_shadow for light in data.lights}
            for obj in scene.objects:
                if obj.type == "LIGHT" and obj.name in casting:
                    saved.set(obj.data, "use_shadow", casting[obj.name])
        saved.set(scene.render, "film_transparent", True)
        saved.set(scene.view_settings, "view_transform", "Standard")
        saved.set(scene.view_settings, "look", "None")
        set_output_format(saved, scene, "OPEN_EXR")
        with tempfile.TemporaryDirectory(prefix="sm_reference_") as folder:
            path = Path(folder) / "reference.exr"
            start = time.perf_counter()
            render_still(scene, path)
            seconds = time.perf_counter() - start
            rgba = colour_io.read_image(path)  # read by Blender
            rgb, alpha = rgba[..., :3], rgba[..., 3]
    finally:
        for obj, index, material in reversed(slot_materials):
            if index is None:
                obj.data.materials.pop()
            else:
                obj.material_slots[index].material = material
        for material in made:
            bpy.data.materials.remove(material)
        saved.restore()
    return rgb.astype(np.float32), alpha, seconds


# --------------------------------------------------------------------------- compare

def compare(scene, objects, models, frequencies, out_dir, *, samples=REFERENCE_SAMPLES,
            params=None, heat_maps=True, incidence=45.0, camera_object=None,
            file_label="", view_transform=None, linear_exr=False, report=progress,
            shadows=None, reference="direct", fit=False) -> dict:
    """The comparison sheet: writes sheet.png, report.html, report.json and the model
    explorer of the compared models (explorer.html, linked from the report) into
    ``out_dir`` and returns the report (also holding the paths). The cells and the
    reference are shown through the scene's colour management (``view_transform``
    overrides its view transform); errors are linear. ``linear_exr`` also writes each
    cell and the reference into ``out_dir/cells`` as a linear float EXR (alpha: coverage)
    next to its display PNG. The cells and the reference are rendered here, in this
    process; ``addon.farm`` renders them on Dask workers instead; both hand them to
    ``assemble``. shadows: the cells' (None: the scene's, True, False; see
    ``api.shade``); reference: ``REFERENCES``; fit: every cell uses the
    parameters fitted to its object's look (cell_params), not the rule's."""
    models = resolve_models(models)
    colour_io.view_settings(scene, view_transform)  # a bad name fails before renders
    data = SceneData(scene, objects, camera_object, shadows)
    if not data.meshes:
        raise ValueError("none of the chosen objects has geometry to render")
    cam = data.camera
    report(f"reference: Cycles, {samples} samples, {cam.resolution_x} x {cam.resolution_y} px, "
           f"objects {', '.join(data.names)}")
    reference_kind = reference
    reference, alpha, ref_seconds = render_reference(data, samples, reference_kind)
    report(f"reference: {ref_seconds:.2f} s")
    ref_covered = alpha > COVERED_ALPHA
    cells, total = {}, len(models) * len(frequencies)
    for model in models:
        for frequency in frequencies:
            cell = software_render(data, model, frequency, params, fit)
            entry = cell_entry(model.id, frequency, cell,
                               reference, ref_covered)
            cells[(model.id, frequency)] = entry
            report(f"[{len(cells)}/{total}] {model.id} {frequency}: "
                   f"{entry['seconds'] * 1e3:.1f} ms, RMSE {entry['rmse']:.4f}, "
                   f"max {entry['max']:.3f}")
    return assemble(data, models, frequencies, cells, reference, alpha, ref_seconds, out_dir,
                    samples=samples, params=params, heat_maps=heat_maps, incidence=incidence,
                    file_label=file_label, view_transform=view_transform,
                    linear_exr=linear_exr, report=report,
                    shadows=shadows, reference_kind=reference_kind, fit=fit)


def resolve_models(models) -> list:
    """Model ids or models -> models (the registry's full models, colour bands and all:
    the rasterizer, the lobes and the explorer carry them)."""
    return [model_files.lookup(m, colorbands=True) for m in models]


def cell_entry(model_id: str, frequency: str, cell: Cell, reference, ref_covered) -> dict:
    """A cell of the report: its Cell's time, black pixels and errors against the reference
    over the pixels covered in both; 'image', 'mask' and 'covered' are kept for the sheet
    and the EXR files."""
    mask = cell.covered & ref_covered
    metrics = error_metrics(cell.image, reference, mask)
    return {"model": model_id, "frequency": frequency, "seconds": cell.seconds,
            "bad": cell.bad, **metrics, "image": cell.image, "mask": mask,
            "covered": cell.covered}


def failed_entry(model_id: str, frequency: str, error: str) -> dict:
    """A cell that could not be rendered: shown as FAILED in the sheet, with ``error`` in
    the report (no time, no errors)."""
    return {"model": model_id, "frequency": frequency, "seconds": None, "bad": 0,
            "rmse": None, "max": None, "pixels": 0, "error": error}


def assemble(data: SceneData, models, frequencies, cells: dict, reference, alpha,
             ref_seconds, out_dir, *, samples=REFERENCE_SAMPLES, params=None, heat_maps=True,
             incidence=45.0, file_label="", view_transform=None, linear_exr=False,
             reference_error=None, extra=None, report=progress, shadows=None,
             reference_kind="direct", fit=False) -> dict:
    """The sheet, the HTML and the JSON (and with ``linear_exr`` the cells' files) from
    rendered parts, the same for a run in this process and a job on a farm: writes them
    into ``out_dir`` and returns the report.

    cells     : {(model id, frequency): cell_entry(...) or failed_entry(...)}
    reference : (h, w, 3) float32 linear, alpha (h, w); ref_seconds (None if it failed,
                then ``reference_error`` says why and the reference is black)
    extra     : more top-level keys for the report (a farm job's tasks and failures)
    shadows, reference_kind : what the cells and the reference used (recorded)
    """
    models = resolve_models(models)
    out_dir = Path(out_dir)
    scene, cam = data.scene, data.camera
    view = colour_io.view_settings(scene, view_transform)
    ref_covered = alpha > COVERED_ALPHA
    rendered = {k: c for k, c in cells.items() if "image" in c}
    heat = None
    finite = [c["rmse"] for c in rendered.values() if math.isfinite(c["rmse"])]
    heat_scale = 4.0 * max(finite) if finite and max(finite) > 0 else 1.0
    if heat_maps:
        heat = {k: heat_map(c["image"], reference, c["mask"], heat_scale)
                for k, c in rendered.items()}
    first_look = data.looks[0]
    lobe_models = {m.id: (m, cell_params(m, first_look, params, fit)) for m in models}
    curves = lobe_curves(lobe_models, incidence)
    polar = polar_plot_image(curves, incidence, min(cam.resolution_x, 360))
    title = f"SHADING MODELS: {file_label or 'scene'}"
    report(f"display: {view.label()} (Blender's colour management)")
    shown = colour_io.display({"reference": reference,
                               **{k: c["image"] for k, c in rendered.items()}}, scene, view)
    reference_label = (f"REFERENCE: CYCLES {samples} SPP, {reference_kind.upper()}",
                       f"{ref_seconds:.2f} S, PRINCIPLED BSDF" if reference_error is None
                       else f"FAILED: {reference_error}")
    sheet = compose_sheet(cells, reference, models=[m.id for m in models],
                          frequencies=list(frequencies), title=title,
                          reference_label=reference_label, polar=polar, heat_maps=heat,
                          view=view, displayed=shown, heat_scale=heat_scale)
    result = {
        "scene": {"file": file_label, "objects": data.names,
                  "lights": [l.name for l in data.lights],
                  "skipped_lights": [list(s) for s in data.skipped_lights],
                  "camera": data.camera_object.name,
                  "resolution": [cam.resolution_x, cam.resolution_y],
                  "blender": bpy.app.version_string},
        "looks": {n: {k: v for k, v in look.items()} for n, look in zip(data.names, data.looks)},
        "shadows": {None: "scene", True: "on", False: "off"}[shadows],
        "reference": {"kind": reference_kind, "description": REFERENCES[reference_kind],
                      "engine": "CYCLES", "samples": int(samples), "seconds": ref_seconds,
                      "denoising": False, "filter_width": 0.01,
                      "file": "linear 32-bit float OpenEXR", "pixels": int(ref_covered.sum()),
                      **({"error": reference_error} if reference_error is not None else {})},
        "view": {**view.as_dict(), **colour_io.view_extras(scene), "label": view.label(),
                 "source": f"Blender {bpy.app.version_string} colour management, "
                           "Image.save_render",
                 "config": str(colour_io.config_path())},
        "fitted_params": bool(fit),
        "cells": [{k: v for k, v in c.items() if k not in ("image", "mask", "covered")}
                  for c in cells.values()],
        "lobes": {"incidence_degrees": incidence, "object": data.names[0],
                  "angles_degrees": [float(a) for a in LOBE_ANGLES],
                  "values": {k: [float(x) for x in v] for k, (_, v) in curves.items()}},
        "heat_map_scale": heat_scale if heat_maps else None,
        "notes": [
            "Cells: the software rasterizer; time is the render of the cell (all objects).",
            f"Reference ({reference_kind}): Cycles, Principled BSDF from each object's look, "
            f"{REFERENCES[reference_kind]}, denoiser off, filter width 0.01 px.",
            f"Cells: shadows {'from each light' if shadows is None else ('on' if shadows else 'off')};"
            " Whitted and Hall per pixel trace their mirror and refracted rays (depth 2).",
            "Errors: RMSE and maximum of the linear RGB difference over pixels covered in "
            "both the cell and the reference.",
            f"Display: every image through {view.label()}, by Blender's own colour "
            "management (as its render result shows them); errors stay linear.",
            f"Difference heat maps: largest channel of |cell - reference| / {heat_scale:.4g}."
            if heat_maps else "Difference heat maps: off (--no-heatmaps).",
        ],
        **(extra or {}),
    }
    images = {"sheet": sheet, **shown}
    if heat:
        images.update({("heat", *k): v for k, v in heat.items()})
    out_dir.mkdir(parents=True, exist_ok=True)
    files = {"sheet": str(out_dir / "sheet.png"), "html": str(out_dir / "report.html"),
             "json": str(out_dir / "report.json"), "explorer": str(out_dir / "explorer.html")}
    result["files"] = files
    if linear_exr:
        files["cells"] = write_cells(out_dir / "cells", scene, rendered,
                                     None if reference_error else reference, alpha, shown)
    write_png(files["sheet"], sheet)
    write_explorer(out_dir, models, report)
    write_text(files["html"], report_html(result, images, polar_svg(curves, incidence)))
    write_text(files["json"], report_json(result))
    return result


def write_cells(folder, scene, cells, reference, alpha, shown) -> dict:
    """``reference.exr`` and ``{model}_{frequency}.exr`` (linear 32-bit float RGBA, written
    by Blender; alpha: Cycles' alpha, the cell's coverage) and the same names in .png (the
    display values, as on the sheet) in ``folder`` (the reference's only when it is not
    None: a reference that failed has no file). Returns {name: [exr, png]}."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    linear = {"reference": (reference, alpha)} if reference is not None else {}
    linear.update({f"{m}_{f}": (c["image"], c["covered"]) for (m, f), c in cells.items()})
    keys = {"reference": "reference", **{f"{m}_{f}": (m, f) for m, f in cells}}
    written = {}
    for name, (rgb, a) in linear.items():
        exr, png = folder / f"{name}.exr", folder / f"{name}.png"
        colour_io.write_exr(exr, rgb, a, scene)
        write_png(png, shown[keys[name]])
        written[name] = [str(exr), str(png)]
    return written


def open_sheet_image(path, context=None):
    """Load (or reload) the sheet as a Blender Image and show it in an Image Editor if the
    screen has one. Returns the Image."""
    image = bpy.data.images.load(str(path), check_existing=True)
    image.reload()
    screen = getattr(context, "screen", None) if context is not None else None
    for area in getattr(screen, "areas", []):
        if area.type == "IMAGE_EDITOR":
            area.spaces.active.image = image
            break
    return image


# --------------------------------------------------------------------------- time vs error

def _add_subdivision(objects, level):
    mods = []
    for obj in objects:
        mod = obj.modifiers.new("sm_tessellation", "SUBSURF")
        mod.levels = mod.render_levels = level
        mods.append((obj, mod))
    return mods


def _remove(mods):
    for obj, mod in mods:
        obj.modifiers.remove(mod)


def time_vs_error(scene, objects, models, frequencies=RENDERED, levels=range(6), *,
                  reference_level=None, repeats=3, params=None, camera_object=None,
                  report=progress) -> dict:
    """For each model, frequency and Subdivision Surface level, the best-of-``repeats``
    software render time and the error against the per-pixel render of the same model at
    ``reference_level`` (default: one above the highest level), over all objects and per
    object. Returns {'rows': [...], 'per_object': [...], ...}."""
    models = resolve_models(models)
    levels = list(levels)
    reference_level = max(levels) + 1 if reference_level is None else int(reference_level)
    objects = list(objects)

    def frame_at(level):
        mods = _add_subdivision(objects, level) if level > 0 else []
        try:
            data = SceneData(scene, objects, camera_object)
            faces = sum(m.face_count for m in data.meshes)
        finally:
            _remove(mods)
        return data, faces

    report(f"reference: per pixel at Subdivision level {reference_level}")
    ref_data, ref_faces = frame_at(reference_level)
    references = {}
    for model in models:
        image, covered, index, _, _ = software_render(ref_data, model, "phong", params)
        references[model.id] = (image, covered, index)
    rows, per_object = [], []
    for level in levels:
        data, faces = frame_at(level)
        for model in models:
            ref_image, ref_covered, ref_index = references[model.id]
            for frequency in frequencies:
                best = math.inf
                for _ in range(max(1, repeats)):
                    image, covered, index, seconds, _ = software_render(data, model, frequency,
                                                                     params)
                    best = min(best, seconds)
                both = covered & ref_covered
                metrics = error_metrics(image, ref_image, both)
                rows.append({"model": model.id, "frequency": frequency, "level": level,
                             "faces": faces, "seconds": best, **metrics})
                for k, name in enumerate(data.names):
                    mask = both & (index == k) & (ref_index == k)
                    own = cell_params(model, data.looks[k], params)
                    t0 = math.inf
                    for _ in range(max(1, repeats)):
                        t = time.perf_counter()
                        render([data.meshes[k]], data.camera, model, data.lights, own, frequency)
                        t0 = min(t0, time.perf_counter() - t)
                    per_object.append({"object": name, "model": model.id,
                                       "frequency": frequency, "level": level,
                                       "faces": data.meshes[k].face_count, "seconds": t0,
                                       **error_metrics(image, ref_image, mask)})
                report(f"level {level} ({faces} faces) {model.id} {frequency}: "
                       f"{best * 1e3:.2f} ms, RMSE {metrics['rmse']:.5f}")
    return {"scene": {"objects": [o.name for o in objects],
                      "resolution": [ref_data.camera.resolution_x, ref_data.camera.resolution_y],
                      "blender": bpy.app.version_string},
            "reference": {"frequency": "phong", "level": reference_level, "faces": ref_faces},
            "repeats": repeats, "rows": rows, "per_object": per_object}


def pick_cheapest(per_object, max_error: float) -> list:
    """Per object and model: the fastest (frequency, level) whose RMSE is under
    ``max_error``, with why: [{'object', 'model', 'picked' (row or None), 'reason'}]."""
    picks = []
    keys = []
    for row in per_object:
        key = (row["object"], row["model"])
        if key not in keys:
            keys.append(key)
    for obj, model in keys:
        rows = [r for r in per_object if r["object"] == obj and r["model"] == model]
        good = [r for r in rows if r["pixels"] and r["rmse"] < max_error]
        if not good:
            best = min((r for r in rows if r["pixels"]), key=lambda r: r["rmse"], default=None)
            reason = (f"nothing measured is under {max_error:g}: the best is "
                      f"{best['frequency']} at level {best['level']} with RMSE "
                      f"{best['rmse']:.5f}" if best else "the object covers no pixel")
            picks.append({"object": obj, "model": model, "picked": None, "reason": reason})
            continue
        pick = min(good, key=lambda r: r["seconds"])
        faster = [r for r in rows if r["seconds"] < pick["seconds"] and r["pixels"]]
        why = (f"the fastest of {len(good)} settings under RMSE {max_error:g}: "
               f"{pick['seconds'] * 1e3:.2f} ms, RMSE {pick['rmse']:.5f}")
        if faster:
            worst_fast = min(faster, key=lambda r: r["rmse"])
            why += (f"; the {len(faster)} faster settings miss it (best of them: "
                    f"{worst_fast['frequency']} at level {worst_fast['level']}, RMSE "
                    f"{worst_fast['rmse']:.5f})")
        picks.append({"object": obj, "model": model, "picked": pick, "reason": why})
    return picks
