"""Shading Models, the Blender add-on.

``addon.core`` is pure numpy and imports without Blender; bpy is imported only by the glue
modules in ``addon.blender``, which ``register()`` loads (imported there, not here, so that
``import addon`` and the command line work without Blender) in the order of
``glue_modules()`` and ``unregister()`` removes in reverse. See docs/architecture.md.
"""

#: The add-on's module name as Blender knows it (``bl_ext.<repo>.shading_models`` when
#: installed as an extension); preferences are keyed by it.
from .blender.ui.package import ADDON_PACKAGE  # noqa: E402, F401

_registered = []


def glue_modules() -> tuple:
    """The glue modules, each with register() and unregister(), in registration order:
    preferences and the settings first (the panels and operators read them)."""
    from . import command
    from .blender.reading import handlers
    from .blender.ui import live, operators, panels, preferences, properties

    return (preferences, properties, operators, panels, handlers, live, command)


def register():
    """Register every glue module. Registering again first unregisters, so it never raises
    "already registered"; if one module fails, what was registered is removed again."""
    unregister()
    try:
        for module in glue_modules():
            module.register()
            _registered.append(module)
    except Exception:
        unregister()
        raise


def unregister():
    """Unregister what register() registered, in reverse. Safe to call at any time."""
    while _registered:
        module = _registered.pop()
        try:
            module.unregister()
        except Exception as exc:  # keep going: the rest must still be removed
            print(f"Shading Models: unregistering {module.__name__} failed: {exc}")
