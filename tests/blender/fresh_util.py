"""The start of a script run in a fresh Blender process on a saved file, as a render farm
opens it: script auto-run off, the extension absent (shared by test_materials.py and
test_geometry_nodes.py). The script's last two arguments are the file and an output."""

OPEN_WITHOUT_EXTENSION = """
import sys, json, bpy
import numpy as np
blend, out = sys.argv[-2:]
bpy.context.preferences.filepaths.use_scripts_auto_execute = False
bpy.ops.wm.open_mainfile(filepath=blend)
assert not any("shading_models" in a.module for a in bpy.context.preferences.addons)
assert "addon" not in sys.modules
"""
