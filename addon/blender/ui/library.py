"""The models the add-on offers, in Blender: the core's one registry (``models.registry()``, its
full form with the colour bands:
bundled models, the preference's folder, folders added by ``api.add_models_dir`` or the
CLI's ``--models-dir``), fed with the preference's folder.

A broken user file is in ``errors`` (shown in the preferences, the CLI and the API) and
every other model still loads; a model Blender refuses to register is dropped with its
reason (``rejected``), so registration never fails because of a user's file.
"""

from __future__ import annotations

import zlib

import bpy

from .package import ADDON_PACKAGE
from ...core import models

PREFERENCES_SOURCE = "preferences"
#: Folders added for the running Blender: api.add_models_dir and the CLI's --models-dir.
SESSION_SOURCE = "session"


def user_folder() -> str:
    addon = bpy.context.preferences.addons.get(ADDON_PACKAGE)
    prefs = getattr(addon, "preferences", None)
    return bpy.path.abspath(prefs.user_models_folder) if prefs and prefs.user_models_folder else ""


def reload() -> models.Registry:
    """Read the model files again, the preference's folder included. A folder that does not
    exist is an error in the registry, not an exception."""
    folder = user_folder()
    try:
        return models.set_user_folders(PREFERENCES_SOURCE, [folder] if folder else [])
    except ValueError as exc:
        reg = models.set_user_folders(PREFERENCES_SOURCE, [])
        error = models.ModelError(folder, str(exc).split(": ", 1)[-1])
        for each in (reg, registry()):
            each.errors.append(error)
        return reg


def registry() -> models.Registry:
    """The full models, colour bands and all: the settings, the panel, apply and the
    software pass carry a band (``models.registry(colorbands=True)``)."""
    return models.registry(colorbands=True)


def reject(model, exc: Exception) -> None:
    """Drop ``model`` from what the add-on offers, keeping why."""
    message = str(exc).strip().splitlines()
    models.reject(model.id, models.ModelError(
        model.path, f"Blender cannot register its settings: {message[-1] if message else exc}"))


#: The model new scenes start with (the first item of every model menu, so it is also the
#: default of the preferences' dynamic menu); the others follow in the registry's order.
DEFAULT_MODEL = "blinn_phong"
#: The A/B toggle's second model in new scenes (when it is there; else the second item).
DEFAULT_MODEL_B = "cook_torrance"

#: A .blend file stores a model menu's choice as the item's number. The first six bundled
#: models keep the numbers they had when items were numbered by position (files saved
#: then still open with their choice); every other model gets a number from its id, so
#: adding a model file (blender_internal sorts before blinn_phong) never changes what a
#: saved scene chose.
LEGACY_NUMBERS = {"blinn_phong": 0, "cook_torrance": 1, "hall": 2, "lambert": 3, "phong": 4,
                  "whitted": 5}


def item_number(model_id: str) -> int:
    return LEGACY_NUMBERS.get(model_id, 1024 + zlib.crc32(model_id.encode()) % (1 << 30))


def model_items():
    """EnumProperty items (id, name, one-line tooltip, number): DEFAULT_MODEL, then the
    registry's order; numbers from item_number."""
    ordered = sorted(registry(), key=lambda m: m.id != DEFAULT_MODEL)
    return [(m.id, m.name, f"{m.name} ({m.year}): {m.summary}" if m.year else m.summary,
             item_number(m.id)) for m in ordered]
