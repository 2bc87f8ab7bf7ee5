"""The extension's module name as Blender knows it: ``bl_ext.<repo>.shading_models`` when
installed as an extension, ``addon`` when run from the source tree. Preferences are keyed
by it (``bl_idname``, ``context.preferences.addons[...]``)."""

#: The package holding ``addon`` (the extension's own), or ``addon`` itself from the source tree.
_ADDON = __package__.rpartition(".blender.ui")[0]
ADDON_PACKAGE = _ADDON.rpartition(".")[0] or _ADDON
