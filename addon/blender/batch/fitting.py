"""Blender glue for "Match my material": measure a material's Principled BSDF with Cycles
over the direction set of ``core.fitting`` and fit a model to what Cycles rendered.

The measurement renders, in a scene of its own that is removed afterwards, a smooth UV
sphere carrying a fresh Principled BSDF with every unlinked input, the distribution and
the subsurface method copied from the user's node (a linked input, a texture say, takes
its socket's own value, and is named in the report). Per phase angle one render: a sun
of angle 0, an orthographic camera, no world (black), Cycles on the CPU with 1 sample,
no denoising, no adaptive sampling, seed 0, a pixel-centre filter and no bounces (direct
light only). A sun of angle 0 is a delta light, so its direct light is evaluated, not
sampled: one sample is exact. The sphere casts no shadows (``visible_shadow``), so the
faceted mesh does not shadow itself near the terminator.

Measurements are cached in memory per Blender version, copied BSDF settings and
direction set, so fitting several models to one material renders it once.
"""

from __future__ import annotations

import tempfile
from collections import OrderedDict
from pathlib import Path

import bpy
import numpy as np

from ...core import fitting, frequencies, imageio
from ...core.console import captured_output
from ...core import models as model_files
from ..reading import mesh_io
from ..reading.colour import set_output_format
from ...core.looks import params_from_look
from .still_render import EXACT_CYCLES, reference_material, render_still
from ..backends.materials import ensure_nodes, principled_node as principled_of
from ..reading.saved import Saved
from ..backends import applying

#: Measured materials kept in memory (each a few hundred KB).
CACHE_SIZE = 32
#: Pixels whose Cycles alpha is above this count as the sphere's.
FULLY_COVERED_ALPHA = 0.999
#: Node properties of the Principled BSDF that change what it renders.
NODE_PROPERTIES = ("distribution", "subsurface_method")

_cache: "OrderedDict[tuple, fitting.Samples]" = OrderedDict()
_fits: dict = {}




def _plain(value):
    """A socket value as plain, hashable Python: a tuple of floats, a float, a bool (a
    Boolean socket takes only True/False from Blender 5.2 on, where the Principled BSDF
    gained one), or a string."""
    if isinstance(value, (bool, str)):
        return value
    try:
        return tuple(float(v) for v in value)
    except TypeError:
        return float(value)


def bsdf_settings(bsdf) -> tuple:
    """(settings, linked): the node's input values by position and its rendering properties
    (hashable, the cache's key), and the names of the inputs something is linked to."""
    values = tuple((i.identifier, _plain(i.default_value)) for i in bsdf.inputs
                   if hasattr(i, "default_value"))
    props = tuple((p, getattr(bsdf, p)) for p in NODE_PROPERTIES if hasattr(bsdf, p))
    linked = [i.name for i in bsdf.inputs if i.is_linked]
    return (values, props), linked


def object_from_arrays(name, positions, corner_verts, face_offsets, collection=None,
                       smooth=True):
    """A new mesh object from core arrays (positions (v, 3), corner_verts (c,),
    face_offsets (f + 1,)), linked into ``collection`` (default: the context scene's)."""
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(positions))
    mesh.vertices.foreach_set("co", np.asarray(positions, np.float32).ravel())
    mesh.loops.add(len(corner_verts))
    mesh.loops.foreach_set("vertex_index", np.asarray(corner_verts, np.int32))
    mesh.polygons.add(len(face_offsets) - 1)
    mesh.polygons.foreach_set("loop_start", np.asarray(face_offsets[:-1], np.int32))
    mesh.update()
    mesh.polygons.foreach_set("use_smooth", np.full(len(face_offsets) - 1, smooth))
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    (collection or bpy.context.scene.collection).objects.link(obj)
    return obj


def _copy_settings(bsdf, settings) -> None:
    values, props = settings
    by_identifier = {i.identifier: i for i in bsdf.inputs}
    for identifier, value in values:
        socket = by_identifier.get(identifier)
        if socket is not None and hasattr(socket, "default_value"):
            socket.default_value = value
    for name, value in props:
        setattr(bsdf, name, value)


def _render_sphere(settings, dset: fitting.DirectionSet, report=None):
    """Cycles' images of the sphere, one per phase angle: (phases, h, w, 3) linear, the
    alpha coverage (phases, h, w) bool and Blender's vertex normals (v, 3)."""
    scene = bpy.data.scenes.new("sm_fit_measure")
    made = []  # (collection, datablock) to remove, in reverse
    try:
        positions, corner_verts, face_offsets, _ = dset.sphere()
        sphere = object_from_arrays("sm_fit_sphere", positions, corner_verts, face_offsets,
                                     scene.collection)
        made += [(bpy.data.objects, sphere), (bpy.data.meshes, sphere.data)]
        sphere.visible_shadow = False
        material = bpy.data.materials.new("sm_fit_material")
        made.append((bpy.data.materials, material))
        ensure_nodes(material)
        bsdf = principled_of(material)
        _copy_settings(bsdf, settings)
        sphere.data.materials.append(material)
        camera_data = bpy.data.cameras.new("sm_fit_camera")
        made.append((bpy.data.cameras, camera_data))
        cam = dset.camera()
        camera_data.type = "ORTHO"
        camera_data.ortho_scale = cam.ortho_scale
        camera_data.clip_start, camera_data.clip_end = cam.clip_start, cam.clip_end
        camera = bpy.data.objects.new("sm_fit_camera", camera_data)
        made.insert(0, (bpy.data.objects, camera))
        camera.location = tuple(cam.world_from_camera[:3, 3])
        scene.collection.objects.link(camera)
        scene.camera = camera
        sun_data = bpy.data.lights.new("sm_fit_sun", "SUN")
        made.append((bpy.data.lights, sun_data))
        sun_data.energy = dset.sun_strength
        sun_data.angle = 0.0
        sun_data.color = (1.0, 1.0, 1.0)
        sun = bpy.data.objects.new("sm_fit_sun", sun_data)
        made.insert(0, (bpy.data.objects, sun))
        scene.collection.objects.link(sun)
        scene.world = None
        render = scene.render
        render.engine = "CYCLES"
        render.resolution_x = render.resolution_y = dset.resolution
        render.resolution_percentage = 100
        render.film_transparent = True
        scene.view_settings.view_transform = "Standard"
        cycles = scene.cycles
        for name, value in (*EXACT_CYCLES, ("samples", 1), ("seed", 0),
                            ("use_animated_seed", False), ("max_bounces", 0)):
            setattr(cycles, name, value)
        saved = Saved()
        set_output_format(saved, scene, "OPEN_EXR")
        images, coverage = [], []
        with tempfile.TemporaryDirectory(prefix="sm_fit_") as folder:
            for k, g in enumerate(dset.phase_degrees):
                if report is not None:
                    report(f"measuring: Cycles render {k + 1} of {len(dset.phase_degrees)} "
                           f"(sun at {g:g} degrees from the view)")
                sun.rotation_euler = (0.0, float(np.radians(g)), 0.0)
                path = Path(folder) / f"phase_{k}.exr"
                with captured_output():  # Blender's "Saved:" lines: progress says enough
                    render_still(scene, path)
                rgb, alpha = imageio.exr_rgba(imageio.read_exr(path))
                images.append(np.asarray(rgb, np.float64))
                coverage.append(alpha > FULLY_COVERED_ALPHA if alpha is not None
                                else np.ones(rgb.shape[:2], bool))
        vertex_normals = mesh_io.read_vertex_normals(sphere.data)
        return np.stack(images), np.stack(coverage), vertex_normals
    finally:
        bpy.data.scenes.remove(scene)
        for collection, block in made:
            try:
                collection.remove(block)
            except (ReferenceError, RuntimeError):
                pass


def measure(material, dset: fitting.DirectionSet = fitting.DirectionSet(), *, report=None):
    """(samples, linked): what Cycles renders of ``material``'s Principled BSDF over the
    direction set (see the module doc), cached; ``linked`` names the inputs that were
    linked in the user's material (their socket values were used). ValueError when the
    material has no Principled BSDF."""
    bsdf = principled_of(material)
    if bsdf is None:
        name = material.name if material is not None else "None"
        raise ValueError(f"material {name!r} has no Principled BSDF to match")
    settings, linked = bsdf_settings(bsdf)
    key = (bpy.app.version, settings, dset.key)
    samples = _cache.get(key)
    if samples is None:
        images, coverage, vertex_normals = _render_sphere(settings, dset, report)
        samples = fitting.samples_from_images(dset, images, coverage, vertex_normals)
        _cache[key] = samples
        if len(_cache) > CACHE_SIZE:
            _cache.popitem(last=False)
    else:
        _cache.move_to_end(key)
    return samples, linked


def fit_material(material, model, *, fixed=None, dset=fitting.DirectionSet(), start=None,
                 report=None) -> fitting.FitResult:
    """Fit ``model`` (an id or Model) to ``material``; the start is the rule
    (``materials.params_from_material``) unless ``start`` is given. Fits are cached like
    the measurements (per material setting, model file, start and fixed parameters)."""
    from ..backends import materials

    model = model_files.lookup(model)
    if fixed:
        model.resolve(fixed)  # a bad name or value: ValueError before any render
    samples, linked = measure(material, dset, report=report)
    if start is None:
        start = materials.params_from_material(model, material)
    key = (id(samples), model.id, model.path, repr(sorted((fixed or {}).items())),
           repr(sorted(start.items())))
    cached = _fits.get(key)
    if cached is not None and cached[0] is samples and cached[1] is model:
        return cached[2]
    result = fitting.fit(model, samples, start, fixed=fixed, progress=report)
    if linked:
        result.message += (f"; linked inputs ({', '.join(linked)}) were measured at their "
                           "socket values")
    _fits[key] = (samples, model, result)
    if len(_fits) > CACHE_SIZE:
        _fits.pop(next(iter(_fits)))
    return result


def progress_steps(model, dset=fitting.DirectionSet()) -> int:
    """How many progress messages a fit of ``model`` sends: one per render, one per choice."""
    choices = 1
    for name in fitting.fitted_inputs(model):
        spec = model.inputs[name]
        choices *= len(spec.choices) if spec.type == "enum" else 2 if spec.type == "bool" else 1
    return len(dset.phase_degrees) + choices


def look_params(model, look: dict, extra=None) -> dict:
    """The fitted parameters of ``model`` for a comparison look (the reference's Principled
    BSDF from Base Color, Roughness and IOR), the user's ``extra`` ones held fixed; the
    start is the comparison's rule (``core.looks.params_from_look``)."""
    fixed = {k: v for k, v in (extra or {}).items() if k in model.inputs}
    material = reference_material(look, "sm_fit_look")
    try:
        result = fit_material(material, model, fixed=fixed or None,
                              start=params_from_look(model, look))
    finally:
        bpy.data.materials.remove(material)
    return dict(result.params)


# --------------------------------------------------------------------------- api.fit

class FitReport:
    """The fit of one model to each distinct material (by name) of what was given.

    ``params``, ``error_before``, ``error_after`` (relative RMSE over the direction set),
    ``matched`` and ``message`` are those of the first material; ``report[name]`` gives
    a material's :class:`~..core.fitting.FitResult`, ``report.fits`` all of them in order;
    ``skipped`` lists (name, why) of what could not be fitted."""

    def __init__(self, model_id: str, frequency: str, fits: dict, skipped: list):
        self.model, self.frequency, self.fits, self.skipped = model_id, frequency, fits, skipped

    def _first(self) -> fitting.FitResult:
        if not self.fits:
            raise ValueError("nothing was fitted: " + "; ".join(f"{n}: {w}" for n, w in self.skipped))
        return next(iter(self.fits.values()))

    def __getitem__(self, name) -> fitting.FitResult:
        return self.fits[name]

    params = property(lambda self: self._first().params)
    error_before = property(lambda self: self._first().error_before)
    error_after = property(lambda self: self._first().error_after)
    matched = property(lambda self: self._first().matched)
    message = property(lambda self: self._first().message)

    def as_dict(self) -> dict:
        return {"model": self.model, "frequency": self.frequency,
                "materials": {name: {"params": r.params, "fitted": r.fitted,
                                     "start": r.start, "error_before": r.error_before,
                                     "error_after": r.error_after, "rmse_before": r.rmse_before,
                                     "rmse_after": r.rmse_after, "matched": r.matched,
                                     "message": r.message, "samples": r.samples,
                                     "seconds": r.seconds,
                                     "by_phase": {f"{g:g}": {"relative_rmse": e, "share": w}
                                                  for g, (e, w) in r.by_phase.items()}}
                              for name, r in self.fits.items()},
                "skipped": [list(s) for s in self.skipped]}

    def __str__(self) -> str:
        lines = [f"{name}: {r.message}" for name, r in self.fits.items()]
        lines += [f"{name}: skipped ({why})" for name, why in self.skipped]
        return "\n".join(lines)


def materials_of(objects_or_material) -> tuple:
    """(materials, skipped): a Material alone, or the distinct original materials (before
    any ``apply``) in the slots of the objects (as ``api.shade`` takes them)."""
    from ..reading import scene as scene_io

    if isinstance(objects_or_material, bpy.types.Material):
        return [objects_or_material], []
    found, skipped = {}, []
    for obj in scene_io.usable_or_raise(objects_or_material):
        slots = range(len(getattr(obj, "material_slots", [])))
        originals = [applying.original_material(obj, i) for i in slots
                     if obj.material_slots[i].material is not None]
        if not originals:
            skipped.append((obj.name, "has no material"))
        for material in originals:
            if material is not None:
                found.setdefault(material.name_full, material)
    return list(found.values()), skipped


def fit(objects_or_material, model, *, frequency: str = "phong", params_fixed=None,
        report=None) -> FitReport:
    """See ``api.fit``."""
    from ..backends import materials as mats

    frequencies.check(frequency)
    model = model_files.lookup(model)
    if params_fixed:
        model.resolve(params_fixed)
    found, skipped = materials_of(objects_or_material)
    fitted = []
    for material in found:
        if principled_of(material) is None:
            skipped.append((material.name, "has no Principled BSDF"))
            continue
        # every material's starting rule checked before the first render (a NaN Roughness
        # is refused naming its material, not after six Cycles renders of the others)
        start = mats.params_from_material(model, material)
        start.update(params_fixed or {})
        try:
            model.resolve(start)
        except ValueError as exc:
            cause = mats.look_problem(mats.material_look(material)) or str(exc)
            raise ValueError(f"material {material.name}: {cause}; nothing was rendered") from None
        fitted.append(material)
    fits = {}
    for material in fitted:
        fits[material.name] = fit_material(material, model, fixed=params_fixed, report=report)
    return FitReport(model.id, frequency, fits, skipped)
