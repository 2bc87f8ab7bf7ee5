"""The software pass inside Blender: shade evaluated meshes under the scene's lights and
camera, store the result as color attributes, and skip what has not changed.

    report = shade(objects, "blinn_phong", "gouraud", params={"shininess": 64})

Per object:
  1. validate (a mesh object, with faces, its mesh data writable, a usable transform);
  2. the evaluated mesh (modifiers applied) is read in bulk (``mesh_io``);
  3. positions, normals and centroids go to world space (``core.transform``, from
     ``matrix_world``; normals with the inverse transpose, which keeps them outward under
     negative scale too);
  4. the core shades the points (``core.shading``) with the pass's look (the model and its
     parameters, validated once), per point only with the lights that can reach it (the
     core leaves a spot light out at points outside its cone);
  5. colors are written as FLOAT_COLOR attributes on the original mesh:
       sm_gouraud  POINT domain, or CORNER where the mesh has split normals
       sm_flat     CORNER domain, one color per face
Where the modifiers change the topology (Subdivision), see
``reading.evaluated_mesh.topology_source``.

An object whose mesh (depsgraph geometry updates, see ``handlers``), transform, lights,
camera, model and parameters are unchanged since its last pass is reported 'cached' and
not recomputed. Nothing here raises for bad input: every problem is a line in the report.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

import bpy

from ...core import frequencies, geometry, models as model_files, shading
from ...core import shadows as core_shadows
from ...core.raycast import OwnFaces
from ...core.transform import Transform, degenerate_reason
from ..reading import evaluated_mesh, handlers, mesh_io, occluders, scene as scene_io
from ..ui import preferences
from . import pass_cache
from .pass_report import ObjectReport, ShadeReport, Skip

ATTRIBUTES = frequencies.ATTRIBUTES

#: Points per chunk of the core's evaluation. Measured at 1M points (bpy 5.0.1, this
#: machine): Lambert 35.5 / 31.5 / 23.5 / 23.7 ms and Blinn-Phong with 4 lights 81.5 / 70.6
#: / 70.4 / 66.9 ms for chunks of 8k / 16k / 32k / 64k; the core's default is 16k.
PASS_CHUNK = 32768

#: Points per chunk when the chunks run on threads. Each thread needs the GIL between
#: operations, so short ones contend for it: measured at 1M points on this machine's two
#: free cores, 2 threads on 32k chunks were no faster (Lambert 15.3 -> 14.4 ms, Blinn-Phong
#: with 4 lights 57.9 -> 61.1), on 128k chunks 1.65x / 1.31x faster (9.2 / 44.2 ms); with
#: the other core busy, threads lose (docs/software-pass.md).
THREADED_CHUNK = 131072

#: An object of at least this many points under a rotation and a translation (no scale,
#: no mirror) is shaded on its own, in its own space: its lights and viewer are brought
#: there instead of its points to world space (core ``Transform.rigid``; the placement is
#: a run-time uniform of the compiled program, so nothing compiles again). The transform
#: costs 8-10 ns a point here (10 ms at 1M) and a core call of its own 65-180 us (Lambert
#: with 1 light, Blinn-Phong with 4): from one chunk up, the own call is the cheaper.
OWN_SPACE_POINTS = PASS_CHUNK


# --------------------------------------------------------------------------------------
# Geometry in world space
# --------------------------------------------------------------------------------------

def _world_transform(matrix) -> Transform:
    """The core's Transform of ``matrix_world``; its 3x3 inverse and determinant come from
    ``mathutils`` (under 1 us an object; numpy's ``linalg`` took 10-30 us for the same)."""
    linear = matrix.to_3x3()
    # as numpy arrays, row by row: numpy reads a mathutils Matrix element by element
    # (5 us for a 4x4, against 1.5 us by its rows' tuples), the same float32 values
    world = Transform(np.array([tuple(row) for row in matrix], np.float64),
                      inverse=np.array([tuple(row) for row in linear.inverted_safe()],
                                       np.float64),
                      determinant=linear.determinant())
    if world.degenerate:  # the real cause: zero, not finite, or beyond float32
        raise Skip(degenerate_reason(matrix)
                   or "its transform has zero scale on some axis (nothing to shade)")
    return world


def _corner_colors(face_rgba, face_offsets) -> np.ndarray:
    """(c, 4) RGBA: each face's color on each of its corners."""
    sizes = np.diff(face_offsets)
    if len(sizes) and sizes[0] == sizes[-1] and np.all(sizes == sizes[0]):
        return np.repeat(face_rgba, int(sizes[0]), axis=0)
    return np.repeat(face_rgba, sizes, axis=0)


#: Points up to which the pass keeps its RGBA buffer between passes (32 MiB): a fresh
#: buffer of 1M points costs 0.4-1.3 ms of page faults and the alpha column's strided
#: write, 5-10 % of a Lambert pass; a larger pass allocates its own each time.
RGBA_KEPT_POINTS = 1 << 21

#: [the kept buffer (alpha 1 in every row: the core writes columns 0-2), whether this
#: pass has handed it out already]
_rgba: list = [None, False]


def _rgba_buffer(n) -> np.ndarray:
    """(n, 4) float32 with alpha 1 for one core call: the first call of a pass takes rows
    of the kept buffer (see RGBA_KEPT_POINTS), the others a buffer of their own (all of a
    pass's colours are written into Blender after its last call; ``_shade_jobs`` hands the
    kept one out again at the next pass)."""
    kept, taken = _rgba
    if not taken and kept is not None and len(kept) >= n:
        _rgba[1] = True
        return kept[:n]
    out = np.empty((n, 4), np.float32)
    out[:, 3] = 1.0
    if not taken and n <= RGBA_KEPT_POINTS:
        _rgba[:] = [out, True]
    return out


# --------------------------------------------------------------------------------------
# Lights per point
# --------------------------------------------------------------------------------------

def _shade_points(look, positions, normals, lights, view, offsets, unit_normals=False,
                  rows=False, caster=None, visibility_cache=None, threads=1, own=None):
    """Shade a batch of objects' points: the one place the pass calls the core.

    positions, normals: (n, 3) float32 world space, or with ``rows`` (3, n), the objects
    one after the other; offsets: (k + 1,) int, object j owns rows offsets[j]:offsets[j + 1].
    The core leaves each spot light out at the points outside its cone (``cull_spots``).
    Returns (rgba (n, 4) float32, bad (k,) int: points made black per object, notes: per
    object a list of (light, reason) for the spots it was dropped at, operations (k,) int:
    per point of the largest program that shaded some of the object's points, the core's
    timings: compile, formula, store). With a
    caster, each casting light's term is multiplied by its shadow rays' visibility
    (``_visibility``), each light's taken from ``visibility_cache`` where it and the
    points are unchanged; own: the points' own faces, never their occluders
    (``_own_faces``).
    """
    n, k = int(offsets[-1]), len(offsets) - 1
    visibility = _visibility(caster, look, positions, normals, lights, view, unit_normals,
                             rows, visibility_cache, own)
    rgba = _rgba_buffer(n)
    chunk = PASS_CHUNK if threads == 1 else THREADED_CHUNK
    result = shading.shade_points(look, positions, normals, lights, view, chunk=chunk,
                                  out=rgba, unit_normals=unit_normals, rows=rows,
                                  visibility=visibility, cull_spots=True, threads=threads)

    def per_object(points):
        """(k,) how many of these (sorted) rows fall in each object."""
        return np.bincount(np.searchsorted(offsets, points, side="right") - 1, minlength=k)

    bad = per_object(result.bad_rows) if len(result.bad_rows) else np.zeros(k, np.int64)
    operations = np.zeros(k, np.int64)
    for points, count in result.groups:
        used = slice(None) if points is None else per_object(points) > 0
        operations[used] = np.maximum(operations[used], count)
    notes = [[] for _ in range(k)]
    for index, outside in result.outside.items():
        missed = per_object(np.flatnonzero(outside))
        for j in np.flatnonzero(missed):
            notes[j].append((lights[index].name, f"outside its cone at {missed[j]} of "
                                                 f"{offsets[j + 1] - offsets[j]} points"))
    return rgba, bad, notes, operations, result.timings


# --------------------------------------------------------------------------------------
# The pass
# --------------------------------------------------------------------------------------

def _validate(obj):
    """``obj`` is an Object (``scene.objects_from`` saw to that): can its mesh be written?"""
    if obj.type != "MESH":
        raise Skip(f"not a mesh ({obj.type.lower()} object)")
    mesh = obj.data
    if mesh is None:
        raise Skip("has no mesh data")
    if mesh.library is not None:
        raise Skip(f"its mesh '{mesh.name}' is linked from the library "
                   f"'{mesh.library.filepath}' and cannot be written; make it local first")
    if getattr(mesh, "is_editmode", False):
        raise Skip("is in Edit Mode: leave Edit Mode so its mesh can be written")


@dataclass
class _Job:
    """One object read and ready to shade (object space); its points join a batch."""

    obj: object
    report: ObjectReport
    transform: Transform
    data: dict
    count: int  # points to shade
    seconds: float  # spent on it so far
    key: tuple = ()
    matrix: object = None
    colors: np.ndarray | None = None  # (count, 4) RGBA, a view of the batch's buffer


def _prepare(obj, model, frequency, depsgraph, topology=False) -> _Job:
    """Validate what needs the mesh, evaluate it and read it (object space); topology: see
    ``evaluated_mesh.read_arrays``."""
    started = time.perf_counter()
    report = ObjectReport(obj.name, "done", model=model.id, frequency=frequency,
                          attribute=ATTRIBUTES[frequency])
    transform = _world_transform(obj.matrix_world)
    evaluated_object = obj.evaluated_get(depsgraph)
    t = time.perf_counter()
    evaluated = evaluated_object.to_mesh()
    try:
        report.timings["evaluate"] = time.perf_counter() - t
        if len(evaluated.polygons) == 0 and any(m.type == "NODES" and m.show_render
                                                for m in obj.modifiers):
            # The colors live on the object's own mesh, which instances do not have.
            raise Skip("its Geometry Nodes output has no mesh faces of its own (instances "
                       "are not shaded): end the node tree with a Realize Instances node")
        if len(evaluated.polygons) == 0:
            raise Skip("its mesh has no faces (nothing to shade)")
        data, timings = evaluated_mesh.read_arrays(obj, evaluated, frequency, topology)
    finally:
        evaluated_object.to_mesh_clear()
    report.timings.update(timings)
    if data["note"]:
        report.notes.append(data["note"])
    if len(obj.data.polygons) == 0:
        raise Skip("its mesh has no faces (nothing to shade)")
    if frequency == "flat":
        count = len(data["face_offsets"]) - 1
    elif data["domain"] == "POINT":
        count = len(data["positions"])
    else:
        count = len(data["corner_verts"])
    return _Job(obj, report, transform, data, count, time.perf_counter() - started)


def _local(job, frequency):
    """The job's points and normals in object space, (count, 3) float32 each."""
    data = job.data
    if frequency == "flat":
        return (geometry.face_centroids(data["positions"], data["corner_verts"],
                                        data["face_offsets"], np.float32),
                data["face_normals"])
    if data["domain"] == "POINT":
        return data["positions"], data["vertex_normals"]
    return data["positions"][data["corner_verts"]], data["corner_normals"]


def _batch(jobs, frequency):
    """(points, normals, offsets, rows) of the jobs one after the other in world space:
    (3, n) float32 component rows (rows True), or for one object that does not move its
    own (n, 3) arrays, uncopied; offsets (k + 1,) int64."""
    offsets, total = [0], 0
    for job in jobs:
        total += job.count
        offsets.append(total)
    offsets = np.array(offsets, np.int64)
    if len(jobs) == 1 and jobs[0].transform.identity:
        return (*_local(jobs[0], frequency), offsets, False)
    points, normals = _rows("points", int(offsets[-1])), _rows("normals", int(offsets[-1]))
    for job, start, stop in zip(jobs, offsets[:-1], offsets[1:]):
        local_points, local_normals = _local(job, frequency)
        job.transform.points(local_points, points[:, start:stop], rows=True)
        job.transform.normals(local_normals, normals[:, start:stop], rows=True)
    return points, normals, offsets, True


#: name -> a kept flat float32 buffer for a batch's (3, n) world-space rows, reused by every
#: batch (each is shaded before the next is made; the shadow rays' cache keeps digests of
#: the points, not the arrays): 2 x 12 MB of fresh pages a pass of 1M points otherwise.
#: Up to RGBA_KEPT_POINTS points (24 MiB each).
_kept_rows: dict = {}


def _rows(name: str, n: int) -> np.ndarray:
    """(3, n) float32, C-contiguous: the kept buffer ``name``'s first 3n floats."""
    kept = _kept_rows.get(name)
    if kept is None or len(kept) < 3 * n:
        kept = np.empty(3 * n, np.float32)
        if n > RGBA_KEPT_POINTS:
            return kept.reshape(3, n)
        _kept_rows[name] = kept
    return kept[:3 * n].reshape(3, n)


def _own_faces(group, frequency, caster):
    """The own-face rule's input for a batch of jobs (``core.shadows.own_faces``, each
    object found in the caster by its name), or None. A job whose mesh the caster holds
    with other faces (a modifier changed the topology) gets no rule: its rays start from
    owner -1, which every face may block."""
    owners, keys, sample = [], [], 0
    for job in group:
        data = job.data
        face_offsets = data.get("face_offsets")  # Gouraud: read when a caster exists
        if face_offsets is None:
            own = None
        elif frequency == "flat":
            own = core_shadows.own_faces(caster, job.obj.name, face_offsets)
        else:
            corner_verts = data["corner_verts"]
            samples = (np.arange(job.count) if data["domain"] == "POINT" else corner_verts)
            own = core_shadows.own_faces(caster, job.obj.name, face_offsets, corner_verts,
                                         samples=samples, sample_offset=sample)
            sample += len(data["positions"])
        owners.append(own.owner if own is not None else np.full(job.count, -1, np.int64))
        if own is not None:
            keys.append(own.keys)
    if not keys:
        return None
    return OwnFaces(np.concatenate(owners), np.sort(np.concatenate(keys)), caster.face_count)


def _visibility(caster, look, positions, normals, lights, view, unit_normals, rows,
                cache=None, own=None):
    """{light index: (n,) float32} of a batch's points (``core.shadows``); {} without a
    caster. The rows (3, n) layout is read through a transposed view."""
    if caster is None:
        return {}
    if rows:
        positions, normals = positions.T, normals.T
    return core_shadows.visibility(caster, look, positions, normals, lights, view,
                                   unit_normals=unit_normals, cache=cache, own=own)


def _in_own_space(job, look, caster) -> bool:
    """Shade this job alone in its own space (see OWN_SPACE_POINTS)? Not with shadow rays
    (they are traced in world space) nor for a model that reads P itself."""
    return (caster is None and job.count >= OWN_SPACE_POINTS and job.transform.rigid
            and shading.frame_invariant(look.model))


def _shade_jobs(jobs, look, frequency, lights, light_notes, view, caster=None,
                visibility_cache=None, threads=1):
    """Shade the prepared objects in as few core calls as possible: a large object under a
    rigid transform alone in its own space (``_in_own_space``), the others in one world-
    space batch per kind of normals (unit or not), since every object of a pass shares the
    look, lights and view. Fills each job's colors and report; the shade and transform
    times of a batch are shared out by points."""
    groups: dict[bool, list] = {}
    _rgba[1] = False  # the last pass's colours are written: its buffer is free again
    for job in jobs:
        if _in_own_space(job, look, caster):
            t = time.perf_counter()
            points, normals = _local(job, frequency)
            offsets = np.array([0, job.count], np.int64)
            shaded = _shade_points(look, points, normals,
                                   [job.transform.local_light(light) for light in lights],
                                   job.transform.local_view(view), offsets, unit_normals=True,
                                   threads=threads)
            _fill([job], offsets, shaded, 0.0, time.perf_counter() - t, lights, light_notes,
                  caster, "object")
            continue
        groups.setdefault(job.transform.keeps_unit_normals, []).append(job)
    for unit_normals, group in groups.items():
        t = time.perf_counter()
        points, normals, offsets, rows = _batch(group, frequency)
        transformed = time.perf_counter() - t
        t = time.perf_counter()
        own = _own_faces(group, frequency, caster) if caster is not None else None
        shaded = _shade_points(look, points, normals, lights, view, offsets,
                               unit_normals=unit_normals, rows=rows, caster=caster,
                               visibility_cache=visibility_cache, threads=threads, own=own)
        _fill(group, offsets, shaded, transformed, time.perf_counter() - t, lights,
              light_notes, caster, "world")


def _fill(group, offsets, shaded, transformed, seconds, lights, light_notes, caster, space):
    """Each job's colors (a view of the batch's buffer) and report from one core call."""
    rgba, bad, notes, operations, core = shaded
    total = max(int(offsets[-1]), 1)
    for j, job in enumerate(group):
        share = job.count / total
        report = job.report
        report.timings["transform"] = transformed * share
        report.timings["shade"] = seconds * share
        for step, spent in core.items():  # the shade's parts: compile, formula, store
            report.timings[step] = spent * share
        if caster is not None:  # the shade time includes the shadow rays
            report.timings["shadows"] = seconds * share
            report.shadow_rays = job.count * sum(light.casts_shadow for light in lights)
        job.seconds += (transformed + seconds) * share
        report.points, report.bad = job.count, int(bad[j])
        report.operations = int(operations[j])
        report.lights_used = [light.name for light in lights]
        report.lights_skipped = list(light_notes) + notes[j]
        report.batch, report.space = len(group), space
        job.colors = rgba[offsets[j]:offsets[j + 1]]


def _write(job, frequency):
    t = time.perf_counter()
    data, report = job.data, job.report
    colors = job.colors
    if frequency == "flat":
        colors = _corner_colors(colors, data["face_offsets"])
    mesh_io.write_color_attribute(job.obj.data, report.attribute, data["domain"], colors)
    report.timings["write"] = time.perf_counter() - t
    report.domain = data["domain"]
    report.count = len(colors)
    report.seconds = job.seconds + report.timings["write"]


def shade(objects, model="blinn_phong", frequency="gouraud", *, params=None, scene=None,
          use_cache=True, shadows=None, threads=None) -> ShadeReport:
    """Shade ``objects`` and store the colors; see the module docstring. Never raises for
    bad input: problems are in ``report.errors`` (nothing changed) or per object.

    shadows: None follows the scene (each light's Cast Shadow), True makes every light
    cast, False is the classic formula alone (see ``occluders`` for what blocks light).
    threads: how many threads run the core's chunks (the colors are the same bit for
    bit); None takes the Numpy Pass Threads preference (1 without preferences)."""
    started = time.perf_counter()
    report = ShadeReport()
    objects = scene_io.objects_from(objects)  # TypeError for what is not objects or names
    model, look, scene = _pass_input(report, model, frequency, params, shadows, threads, scene)
    if report.errors:
        report.objects = [ObjectReport(getattr(o, "name", str(o)), "skipped",
                                       reason="the pass did not run (see errors)")
                          for o in objects]
        report.seconds = time.perf_counter() - started
        return report
    state = _scene_state(report, scene, shadows)
    # the look compares the formula's Exprs themselves (interned, kept alive by it), not
    # id(model), which a reloaded model could reuse
    scene_key = pass_cache.scene_key((look, frequency, tuple(state.lights),
                                      tuple(state.light_notes), state.view,
                                      state.caster_version))
    epoch = handlers.epoch()
    jobs = _jobs_to_shade(report, objects, model, frequency, state, scene_key, epoch,
                          use_cache)
    written = _shade_and_write(jobs, look, frequency, state, scene_key, epoch, use_cache,
                               threads)
    # our own writes are geometry updates: evaluate them now, without counting them
    if written:
        t = time.perf_counter()
        with handlers.ignoring():
            state.view_layer.update()
        report.timings["sync"] = time.perf_counter() - t
    for job in written:
        pass_cache.entries[job.key].versions = (handlers.geometry_version(job.obj),
                                    handlers.geometry_version(job.obj.data))
    report.seconds = time.perf_counter() - started
    return report


def _pass_input(report, model, frequency, params, shadows, threads, scene):
    """The whole pass's input checked once: (model, look, scene); each problem is a line
    in ``report.errors`` (then nothing runs)."""
    try:  # a model, something shaped like one (a test's stand-in), or an id
        if not (hasattr(model, "radiance") and hasattr(model, "resolve")):
            model = model_files.lookup(model, colorbands=True)  # the full model: bands too
    except ValueError as exc:
        report.errors.append(str(exc))
    try:
        frequencies.check(frequency, frequencies.SOFTWARE)
    except ValueError as exc:
        report.errors.append(f"{exc} (per-pixel shading is done by the node group, not "
                             f"the software pass)")
    look = None
    if not report.errors:
        try:
            look = pass_cache.look_of(model, params)  # validated here, once for the whole pass
        except (TypeError, ValueError) as exc:
            report.errors.append(str(exc))
    if scene_io.check_shadows(shadows):
        report.errors.append(scene_io.check_shadows(shadows))
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)
                                or threads < 1):
        report.errors.append(f"threads must be a whole number of at least 1; got {threads!r}")
    scene = scene or bpy.context.scene
    if scene is None:
        report.errors.append("no scene to take lights and camera from")
    return model, look, scene


@dataclass
class _SceneState:
    """The scene as the pass reads it, once: evaluated, its lights, casters and view."""
    view_layer: object
    depsgraph: object
    lights: list
    light_notes: list
    caster: object
    caster_version: int
    view: object


def _scene_state(report, scene, shadows) -> _SceneState:
    handlers.ensure_installed()
    t = time.perf_counter()
    context_scene = bpy.context.scene
    view_layer = bpy.context.view_layer if scene == context_scene else scene.view_layers[0]
    view_layer.update()  # reports pending changes to the handler, evaluates modifiers
    depsgraph = view_layer.depsgraph
    report.timings["depsgraph"] = time.perf_counter() - t
    lights, light_notes = scene_io.scene_lights(scene, view_layer, shadows)
    if not lights:
        report.warnings.append("the scene has no light that contributes: ambient only")
    caster, caster_version = None, 0
    if any(light.casts_shadow for light in lights):
        t = time.perf_counter()
        caster, caster_version = occluders.scene_caster(depsgraph)
        report.timings["casters"] = time.perf_counter() - t
    view, camera_note = scene_io.scene_view(scene)
    if camera_note:
        report.warnings.append(camera_note)
    return _SceneState(view_layer, depsgraph, lights, light_notes, caster, caster_version,
                       view)


def _jobs_to_shade(report, objects, model, frequency, state, scene_key, epoch, use_cache):
    """Per object: validate, report the unchanged from the cache, read the rest into jobs."""
    jobs = []
    seen = set()
    for obj in objects:
        if isinstance(obj, scene_io.Unusable):
            report.objects.append(ObjectReport(obj.label, "skipped", reason=obj.reason))
            continue
        checked = time.perf_counter()
        try:
            if not isinstance(obj, scene_io.OBJECT):
                _validate(obj)  # says what it is instead
            pointer = obj.as_pointer()
            if pointer in seen:
                continue
            seen.add(pointer)
            key = (pointer, frequency)
            entry = pass_cache.entries.get(key) if use_cache else None
            if entry is not None and pass_cache.unchanged(entry, obj, pointer, scene_key, epoch):
                report.objects.append(pass_cache.cached_report(entry, checked))
                continue
            _validate(obj)
            matrix = obj.matrix_world
            job = _prepare(obj, model, frequency, state.depsgraph,
                           topology=state.caster is not None)
            job.key, job.matrix = key, matrix.copy()
            jobs.append(job)
            report.objects.append(job.report)
        except Skip as exc:
            report.objects.append(ObjectReport(getattr(obj, "name", str(obj)), "skipped",
                                               reason=str(exc)))
        except Exception as exc:  # a failure on one object must not stop the others
            report.objects.append(ObjectReport(getattr(obj, "name", str(obj)), "skipped",
                                               reason=f"failed: {type(exc).__name__}: {exc}"))
            pass_cache.entries.pop((getattr(obj, "as_pointer", lambda: 0)(), frequency), None)
    return jobs


def _shade_and_write(jobs, look, frequency, state, scene_key, epoch, use_cache, threads):
    """Shade the jobs together, write each; returns the jobs written (a failed batch
    writes none of its objects, a failed write only that object)."""
    try:
        # use_cache=False recomputes everything, the shadow rays of unchanged lights too
        if jobs:  # (the preference read only when there is something to shade)
            _shade_jobs(jobs, look, frequency, state.lights, state.light_notes, state.view,
                        state.caster, occluders.visibility_cache if use_cache else None,
                        preferences.pass_threads() if threads is None else threads)
    except Exception as exc:  # the batch failed: none of its objects is written
        for job in jobs:
            _fail(job, exc)
        jobs = []
    written = []
    for job in jobs:
        try:
            _write(job, frequency)
            pass_cache.entries[job.key] = pass_cache.Entry(
                scene_key, job.matrix, job.obj.data.as_pointer(), None, epoch, job.report)
            written.append(job)
        except Exception as exc:
            _fail(job, exc)
    return written


def _fail(job, exc):
    report = job.report
    report.status, report.reason = "skipped", f"failed: {type(exc).__name__}: {exc}"
    pass_cache.entries.pop(job.key, None)
