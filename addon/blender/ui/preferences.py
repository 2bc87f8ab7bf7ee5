"""Add-on preferences: defaults for new objects and a folder of the user's own models."""

import bpy

from .package import ADDON_PACKAGE
from .properties import FREQUENCY_ITEMS


def current():
    """The extension's preferences, or None where it is not registered (the bpy module
    used as a library, a command line run)."""
    addon = bpy.context.preferences.addons.get(ADDON_PACKAGE)
    return getattr(addon, "preferences", None)


#: Meshes with more vertices are not re-shaded live (the preference's default).
LIVE_VERTEX_LIMIT = 200_000


def live_vertex_limit() -> int:
    """The Live Vertex Limit preference (LIVE_VERTEX_LIMIT where there are no preferences)."""
    prefs = current()
    return int(prefs.live_vertex_limit) if prefs is not None else LIVE_VERTEX_LIMIT


def pass_threads() -> int:
    """The Numpy Pass Threads preference (1 where there are no preferences)."""
    prefs = current()
    return int(prefs.pass_threads) if prefs is not None else 1


def reload_models(_self=None, _context=None):
    """Read the model files again (the bundled ones and the user's folder) and rebuild the
    settings generated from them; values already set in the file are kept (they are stored
    by name)."""
    from . import properties

    properties.unregister()
    properties.register()


def model_items(_self=None, _context=None):
    """Enum items for the models; kept in a module global as Blender requires."""
    from . import library

    global _MODEL_ITEMS
    _MODEL_ITEMS = library.model_items()
    return _MODEL_ITEMS


_MODEL_ITEMS = []


class SM_AddonPreferences(bpy.types.AddonPreferences):
    bl_idname = ADDON_PACKAGE

    default_model: bpy.props.EnumProperty(
        name="Default Model", items=model_items,
        description="The shading model new objects start with")
    default_frequency: bpy.props.EnumProperty(
        name="Default Frequency", items=FREQUENCY_ITEMS, default="gouraud",
        description="Where the model is evaluated: per face, per vertex or per pixel")
    live_by_default: bpy.props.BoolProperty(
        name="Live Mode in New Scenes", default=False,
        description="Start new scenes with live mode on")
    live_vertex_limit: bpy.props.IntProperty(
        name="Live Vertex Limit", default=LIVE_VERTEX_LIMIT, min=0,
        description="Meshes with more vertices are not re-shaded live (bake them instead)")
    pass_threads: bpy.props.IntProperty(
        name="Numpy Pass Threads", default=1, min=1, max=16,
        description="Threads the flat and Gouraud software pass runs its chunks on. "
                    "Measured on a 2-core machine: see docs/software-pass.md; keep 1 where "
                    "the other cores are busy (rendering, other jobs)")
    user_models_folder: bpy.props.StringProperty(
        name="Your Models", subtype="DIR_PATH", update=reload_models,
        description="A folder of your own model .toml files, loaded beside the bundled ones")

    def draw(self, _context):
        layout = self.layout
        layout.prop(self, "default_model")
        layout.prop(self, "default_frequency")
        layout.prop(self, "live_by_default")
        layout.prop(self, "live_vertex_limit")
        layout.prop(self, "pass_threads")
        layout.prop(self, "user_models_folder")
        layout.operator("wm.sm_write_asset_library", icon="ASSET_MANAGER")
        from . import library

        errors = library.registry().errors
        if errors:
            box = layout.box()
            box.label(text=f"{len(errors)} model file(s) not loaded:", icon="ERROR")
            for error in errors:
                box.label(text=str(error))


classes = (SM_AddonPreferences,)

register, unregister = bpy.utils.register_classes_factory(classes)
