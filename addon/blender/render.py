"""Headless batch renders for the CLI's ``render``: models x frequencies x frames with the
software rasterizer or one of Blender's engines (Cycles, EEVEE, Workbench).

Every file is written by Blender (``addon/blender/colour.py``): EXR as linear 32-bit float
RGBA, PNG as 8 bits through the scene's colour management (view transform, look, exposure,
gamma, display device), with ``view_transform`` overriding the scene's view transform.
The software engine's images go through a float Image and ``save_render`` (EXR alpha: the
coverage). Blender's engines render the models' node-group materials
(``materials.apply``; for ``flat`` and ``gouraud`` after the software pass, ``api.shade``),
write through Blender's render output and put the original materials back afterwards.
Every file goes to a temporary name first and is renamed.
"""

from __future__ import annotations

import time

from ..core import models as model_files
from ..core.frequencies import SOFTWARE as SOFTWARE_FREQUENCIES
from ..core.imageio import write_png
from . import colour as colour_io
from . import compare as bc


def _shown_as(suffix, view) -> str:
    """What a row's file holds: linear values (EXR) or the view it was shown through."""
    return "linear" if suffix == ".exr" else view.label()


def _software(scene, objects, models, frequencies, frames, path_for, suffix, params,
              camera_object, view_transform, report, shadows=None):
    rows = []
    registry = model_files.registry()
    view = colour_io.view_settings(scene, view_transform)
    shown_as = _shown_as(suffix, view)
    for frame in frames:
        scene.frame_set(frame)
        data = bc.SceneData(scene, objects, camera_object, shadows)
        for model_id in models:
            for frequency in frequencies:
                image, covered, _, seconds, bad = bc.software_render(
                    data, registry[model_id], frequency, params)
                path = path_for(model=model_id, frequency=frequency, engine="software",
                                frame=frame)
                if suffix == ".exr":
                    colour_io.write_exr(path, image, covered, scene)
                else:
                    write_png(path, colour_io.display({"x": image}, scene, view)["x"])
                rows.append({"model": model_id, "frequency": frequency, "frame": frame,
                             "path": str(path), "seconds": seconds, "bad": bad,
                             "view": shown_as})
                report(f"{path}: {seconds * 1e3:.1f} ms")
    return rows


def _blender(scene, objects, models, frequencies, frames, engine, path_for, suffix, samples,
             params, camera_object, view_transform, report, shadows=None):
    try:
        from . import materials
    except ImportError as exc:
        raise RuntimeError(f"node-group materials are not available: {exc}") from None
    saved = bc.Saved()
    rows = []
    # The looks before any cell: once a cell's materials are applied, the slots hold the
    # generated materials, whose look is not the user's (a later flat or gouraud cell would
    # shade with the default grey, and differ from the same cell rendered on its own).
    looks = {obj.name: bc.look_of(obj) for obj in objects}
    try:
        saved.set(scene.render, "engine", bc.engine_id(engine))
        if camera_object is not None:
            saved.set(scene, "camera", camera_object)
        if samples:
            if engine == "cycles":
                saved.set(scene.cycles, "samples", int(samples))
            elif engine == "eevee":
                saved.set(scene.eevee, "taa_render_samples", int(samples))
        bc.set_output_format(saved, scene, "OPEN_EXR" if suffix == ".exr" else "PNG")
        view = colour_io.view_settings(scene, view_transform)
        if suffix == ".png" and view_transform:
            colour_io.applied(saved, scene, view)
        shown_as = _shown_as(suffix, view)
        for frame in frames:
            scene.frame_set(frame)
            for model_id in models:
                for frequency in frequencies:
                    if frequency in SOFTWARE_FREQUENCIES:
                        from ..api import shade

                        model = model_files.registry()[model_id]
                        for obj in objects:  # each with its own look, as the software engine
                            own = bc.cell_params(model, looks[obj.name], params)
                            shaded = shade([obj], model_id, frequency, params=own, scene=scene,
                                           shadows=shadows)
                            if getattr(shaded, "errors", None):
                                raise ValueError(shaded.errors[0])
                    # flat / gouraud show the colours just shaded per object's look
                    materials.apply(objects, model_id, frequency, params or None, scene=scene,
                                    shadows=shadows, backend="software")
                    path = path_for(model=model_id, frequency=frequency, engine=engine,
                                    frame=frame)
                    start = time.perf_counter()
                    bc.render_still(scene, path)
                    seconds = time.perf_counter() - start
                    rows.append({"model": model_id, "frequency": frequency, "frame": frame,
                                 "path": str(path), "seconds": seconds, "view": shown_as})
                    report(f"{path}: {seconds:.2f} s")
    finally:
        try:
            materials.revert(objects)
        finally:
            saved.restore()
    return rows


def render_jobs(scene, objects, models, frequencies, frames, engine, path_for, *, suffix,
                samples=None, params=None, camera_object=None, view_transform=None,
                report=bc.progress, shadows=None) -> list:
    """Render every (frame, model, frequency); returns one row per file written.
    shadows: as ``api.shade`` (the software engine and the software pass; per pixel the
    node groups' OSL shadow nodes, which only Cycles on the CPU with OSL runs)."""
    if engine == "software":
        return _software(scene, objects, models, frequencies, frames, path_for, suffix,
                         params, camera_object, view_transform, report, shadows)
    return _blender(scene, objects, models, frequencies, frames, engine, path_for, suffix,
                    samples, params, camera_object, view_transform, report, shadows)
