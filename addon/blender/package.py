"""The extension's module name as Blender knows it: ``bl_ext.<repo>.shading_models`` when
installed as an extension, ``addon`` when run from the source tree. Preferences are keyed
by it (``bl_idname``, ``context.preferences.addons[...]``)."""

ADDON_PACKAGE = __package__.rsplit(".", 2)[0] if __package__.count(".") >= 2 else "addon"
