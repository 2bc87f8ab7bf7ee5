"""The command line's ``shade`` of one file: the software pass on the open file's meshes,
then the file saved (the caller has checked the input and opened the file)."""

from __future__ import annotations

from . import files
from ..backends import software_pass


def shade_and_save(scene, objects, model: str, frequency: str, target, *, params=None,
                   shadows=None):
    """Shade ``objects`` (``software_pass.shade``) and save the file to ``target``. Returns
    the pass's ShadeReport; ``files.Failed`` when the pass refused (its first error) or the
    file could not be saved, and then nothing is written."""
    result = software_pass.shade(objects, model, frequency, params=params, scene=scene,
                                 shadows=shadows)
    errors = list(getattr(result, "errors", []))
    if errors:
        raise files.Failed(errors[0])
    files.save_copy(target)
    return result


def report_of(result) -> list:
    """One entry per object of a ShadeReport, as ``shade --json`` prints them."""
    return [{"object": o.name, "status": o.status, "reason": getattr(o, "reason", ""),
             "seconds": o.seconds, "bad": o.bad} for o in getattr(result, "objects", [])]
