"""The software pass's memory of its last pass per object: what each result depended on,
so an unchanged object is reported 'cached' and not recomputed (software_pass's module
docstring says what counts as unchanged)."""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass

from ...core.looks import Look
from ..reading import handlers, occluders
from .pass_report import ObjectReport, report_copy

@dataclass
class Entry:
    """What an object's last pass depended on: the pass's shared inputs (``scene``: model,
    frequency, parameters, lights, view), the object's transform and mesh, the geometry
    versions, the handlers' epoch; and its report."""

    scene: tuple
    matrix: object  # mathutils.Matrix, a copy
    mesh: int
    versions: tuple
    epoch: int
    report: ObjectReport
    cached: ObjectReport | None = None  # the report of a cache hit, made once


last_scene_key = [()]


def scene_key(key: tuple) -> tuple:
    """``key``, or the equal key of the previous pass: so each object compares its entry's
    key by identity (one comparison of lights and parameters per pass, not per object)."""
    if key != last_scene_key[0]:
        last_scene_key[0] = key
    return last_scene_key[0]


entries: dict[tuple, Entry] = {}

last_look: list = [None]  # (model, a deep copy of params, their Look)


def look_of(model, params) -> Look:
    """Look(model, params), reusing the last pass's when both are the same (validating
    took 5 us of the 40 us a pass of one unchanged object takes)."""
    last = last_look[0]
    try:
        same = last is not None and last[0] is model and bool(last[1] == params)
    except (TypeError, ValueError):  # values that do not compare to one bool (arrays)
        same = False
    if same:
        return last[2]
    look = Look(model, params)
    last_look[0] = (model, kept(params), look)
    return look


IMMUTABLE = (bool, int, float, str)


def kept(params):
    """A copy of ``params`` the caller's later edits cannot change: a plain copy of a dict
    of numbers, strings and tuples of numbers (what sliders give; 1 us), else a deep one
    (15 us)."""
    if isinstance(params, dict) and all(
            isinstance(v, IMMUTABLE) or (type(v) is tuple and all(isinstance(c, IMMUTABLE)
                                                                  for c in v))
            for v in params.values()):
        return dict(params)
    return copy.deepcopy(params)


def clear_cache():
    entries.clear()
    occluders.clear_cache()



def unchanged(entry: Entry, obj, pointer: int, scene_key: tuple, epoch: int) -> bool:
    """True when nothing the entry's result depends on has changed (see the module doc).
    An object that was valid then and is unchanged is still valid (its mesh is the same
    local datablock), unless its mesh is in Edit Mode now: the miss then validates it."""
    if entry.epoch != epoch or not (entry.scene is scene_key or entry.scene == scene_key):
        return False
    mesh = obj.data
    if (mesh is None or mesh.as_pointer() != entry.mesh or entry.matrix != obj.matrix_world
            or mesh.is_editmode):
        return False
    # The attribute is still there under its name: its type and domain cannot change in
    # place, only by removing it and adding another, which the depsgraph reports as a
    # geometry update (the versions; measured on 4.2 and 5.0), while a rename is not
    # reported at all, hence the lookup (0.5 us of an object's 3)
    return (entry.versions == handlers.geometry_versions_of(pointer, entry.mesh)
            and mesh.attributes.get(entry.report.attribute) is not None)


def cached_report(entry: Entry, checked: float) -> ObjectReport:
    """The report of an object found unchanged: its last pass's, marked cached (a copy of
    a template made once per entry)."""
    if entry.cached is None:
        done = entry.report
        entry.cached = report_copy(
            done, status="cached",
            reason=(f"unchanged since the last pass: not recomputed, saving about "
                    f"{done.seconds * 1e3:.2f} ms"))
    return report_copy(entry.cached, seconds=time.perf_counter() - checked)
