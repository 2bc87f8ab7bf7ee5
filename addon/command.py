"""``blender -b [FILE] -c shading_models ...``: the same argparse entry as ``python -m addon``.

It joins Blender (its command registry) and the command line, so it sits beside ``cli`` in
the outer layer: the glue in ``addon.blender`` never imports the command line."""

import bpy

from . import cli

COMMAND = "shading_models"
_handle = None


def _run(argv):
    return cli.main(argv)


def register():
    global _handle
    _handle = bpy.utils.register_cli_command(COMMAND, _run)


def unregister():
    global _handle
    if _handle is not None:
        bpy.utils.unregister_cli_command(_handle)
        _handle = None
