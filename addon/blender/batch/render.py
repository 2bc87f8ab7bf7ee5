"""Headless batch renders for the CLI's ``render``: models x frequencies x frames with the
software rasterizer or one of Blender's engines (Cycles, EEVEE, Workbench).

A ``RenderJob`` binds what one ``render`` command renders; the caller checks
the input and makes it, for the run in one process and for each task on a farm alike.

Every file is written by Blender (``addon/blender/reading/colour.py``): EXR as linear 32-bit float
RGBA, PNG as 8 bits through the scene's colour management (view transform, look, exposure,
gamma, display device), with ``view_transform`` overriding the scene's view transform.
The software engine's images go through a float Image and ``save_render`` (EXR alpha: the
coverage). Blender's engines render the models' node-group materials
(``applying.apply``; for ``flat`` and ``gouraud`` after the software pass,
``software_pass.shade``), write through Blender's render output and put the original
materials back afterwards. Every file goes to a temporary name first and is renamed.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Callable, Mapping

from ...core import models as model_files
from ...core.frequencies import SOFTWARE as SOFTWARE_FREQUENCIES
from ...core.imageio import write_png
from ..reading import colour as colour_io
from . import compare as bc
from ..backends import software_pass


@dataclass(frozen=True)
class RenderJob:
    """One ``render`` command: a file per (frame, model, frequency), in the order of
    ``cells()``. Made once, after its input is checked (by the command line's parser)."""

    scene: Any                   # the bpy Scene, opened
    objects: tuple               # its mesh objects that are rendered
    models: tuple                # model ids
    frequencies: tuple           # flat, gouraud, phong (and flat_normal for Blender's engines)
    frames: tuple                # frame numbers (a tuple, or a range kept as one)
    engine: str                  # software, cycles, eevee or workbench
    path_for: Callable[..., Path]  # the output naming: (model=, frequency=, engine=, frame=)
    suffix: str                  # ".png" or ".exr", the pattern's
    samples: int | None = None   # Cycles / EEVEE samples per pixel (None: the scene's)
    params: Mapping = field(default_factory=dict)  # {parameter: value} over each look
    camera: Any = None           # a camera object (None: the scene's)
    view_transform: str | None = None  # for PNG (None: the scene's colour management)
    shadows: bool | None = None  # as software_pass.shade
    report: Callable[[str], None] = bc.progress  # one progress line per file
    label: str = ""              # the file's name, for the command's report

    def __post_init__(self):  # the job's own lists cannot change either: tuples, read-only params
        for name in ("objects", "models", "frequencies", "frames"):
            value = getattr(self, name)  # a range of frames stays one: counted, not built
            object.__setattr__(self, name, value if isinstance(value, range) else tuple(value))
        object.__setattr__(self, "params", MappingProxyType(dict(self.params or {})))

    def cells(self) -> list:
        """(frame, model, frequency) of every file, in the order they are rendered."""
        return [(t, m, f) for t in self.frames for m in self.models for f in self.frequencies]

    def path(self, model: str, frequency: str, frame: int) -> Path:
        return self.path_for(model=model, frequency=frequency, engine=self.engine, frame=frame)


def _shown_as(suffix, view) -> str:
    """What a row's file holds: linear values (EXR) or the view it was shown through."""
    return "linear" if suffix == ".exr" else view.label()


def _software(job: RenderJob) -> list:
    rows = []
    registry = model_files.registry(colorbands=True)
    scene, params = job.scene, dict(job.params)
    view = colour_io.view_settings(scene, job.view_transform)
    shown_as = _shown_as(job.suffix, view)
    for frame in job.frames:
        scene.frame_set(frame)
        data = bc.SceneData(scene, job.objects, job.camera, job.shadows)
        for model_id in job.models:
            for frequency in job.frequencies:
                image, covered, _, seconds, bad = bc.software_render(
                    data, registry[model_id], frequency, params)
                path = job.path(model_id, frequency, frame)
                if job.suffix == ".exr":
                    colour_io.write_exr(path, image, covered, scene)
                else:
                    write_png(path, colour_io.display({"x": image}, scene, view)["x"])
                rows.append({"model": model_id, "frequency": frequency, "frame": frame,
                             "path": str(path), "seconds": seconds, "bad": bad,
                             "view": shown_as})
                job.report(f"{path}: {seconds * 1e3:.1f} ms")
    return rows


def _blender(job: RenderJob) -> list:
    try:
        from ..backends import applying
    except ImportError as exc:
        raise RuntimeError(f"node-group materials are not available: {exc}") from None
    scene, objects, params, engine = job.scene, job.objects, dict(job.params), job.engine
    saved = bc.Saved()
    rows = []
    # The looks before any cell: once a cell's materials are applied, the slots hold the
    # generated materials, whose look is not the user's (a later flat or gouraud cell would
    # shade with the default grey, and differ from the same cell rendered on its own).
    looks = {obj.name: bc.look_of(obj) for obj in objects}
    try:
        saved.set(scene.render, "engine", bc.engine_id(engine))
        if job.camera is not None:
            saved.set(scene, "camera", job.camera)
        if job.samples:
            if engine == "cycles":
                saved.set(scene.cycles, "samples", int(job.samples))
            elif engine == "eevee":
                saved.set(scene.eevee, "taa_render_samples", int(job.samples))
        bc.set_output_format(saved, scene, "OPEN_EXR" if job.suffix == ".exr" else "PNG")
        view = colour_io.view_settings(scene, job.view_transform)
        if job.suffix == ".png" and job.view_transform:
            colour_io.applied(saved, scene, view)
        shown_as = _shown_as(job.suffix, view)
        for frame in job.frames:
            scene.frame_set(frame)
            for model_id in job.models:
                for frequency in job.frequencies:
                    if frequency in SOFTWARE_FREQUENCIES:
                        model = model_files.registry(colorbands=True)[model_id]
                        for obj in objects:  # each with its own look, as the software engine
                            own = bc.cell_params(model, looks[obj.name], params)
                            shaded = software_pass.shade([obj], model_id, frequency,
                                                         params=own, scene=scene,
                                                         shadows=job.shadows)
                            if getattr(shaded, "errors", None):
                                raise ValueError(shaded.errors[0])
                    # flat / gouraud show the colours just shaded per object's look
                    applying.apply(objects, model_id, frequency, params or None, scene=scene,
                                    shadows=job.shadows, backend="software")
                    path = job.path(model_id, frequency, frame)
                    start = time.perf_counter()
                    bc.render_still(scene, path)
                    seconds = time.perf_counter() - start
                    rows.append({"model": model_id, "frequency": frequency, "frame": frame,
                                 "path": str(path), "seconds": seconds, "view": shown_as})
                    job.report(f"{path}: {seconds:.2f} s")
    finally:
        try:
            applying.revert(objects)
        finally:
            saved.restore()
    return rows


def render_jobs(job: RenderJob) -> list:
    """Render every file of ``job``; returns one row per file written, in the order of
    ``job.cells()``. shadows: as ``software_pass.shade`` (the software engine and the
    software pass; per pixel the node groups' OSL shadow nodes, which only Cycles on the
    CPU with OSL runs)."""
    return _software(job) if job.engine == "software" else _blender(job)
