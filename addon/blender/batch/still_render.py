"""One Cycles still, as the comparison's reference and the fit's measurement render it:
the one table of Cycles settings that makes a render exact and repeatable, the Principled
material a look stands for, and the render itself written atomically. Used by
``compare`` (the reference), ``fitting`` (Match my material) and ``render``."""

from __future__ import annotations

import sys

import bpy

from ...core import interrupts
from ...core.console import captured_output
from ...core.imageio import staged
from ..backends.materials import ensure_nodes, principled_node
from ..reading.saved import Saved

#: Cycles settings for exact, repeatable direct light: the CPU, no denoiser (it moves even
#: a constant emission), no adaptive sampling, a pixel-centre filter (as the rasterizer
#: samples) and no sample clamping. The caller adds its samples and bounces.
EXACT_CYCLES = (("device", "CPU"), ("use_denoising", False), ("use_adaptive_sampling", False),
                ("filter_width", 0.01), ("sample_clamp_direct", 0.0),
                ("sample_clamp_indirect", 0.0))


def render_still(scene, path) -> None:
    """Render the scene's current frame with its engine and write ``path`` atomically.

    Ctrl+C during the render is held (``interrupts.deferred``) and raised when it returns,
    with nothing kept: raised inside Cycles' Python callback it would be printed as a
    traceback, end the render early as if it had finished (a partial image) and leak
    Blender's memory. The bpy module gives no way to stop the render itself (no break flag,
    no cancel hook reachable from Python), so the command stops when this render ends."""
    with staged(path) as inner:
        saved = Saved()
        try:
            saved.set(scene.render, "filepath", str(inner))
            saved.set(scene.render, "use_file_extension", False)
            try:
                with interrupts.deferred(), captured_output() as blender_said:
                    bpy.ops.render.render(write_still=True, scene=scene.name)
            finally:  # Blender's lines ("Saved: ...") go to stderr, unless interrupted:
                if not interrupts.requested():  # then "interrupted" is the one line
                    sys.stderr.write(blender_said.text)
            interrupts.check()  # a Ctrl+C swallowed inside the render: keep nothing
        finally:
            saved.restore()


def reference_material(look: dict, name: str):
    """A new material whose Principled BSDF has the look's Base Color, Roughness and IOR
    (not metallic): what Cycles renders for a comparison look."""
    material = bpy.data.materials.new(name)
    ensure_nodes(material)
    bsdf = principled_node(material)
    bsdf.inputs["Base Color"].default_value = (*look["base_color"], 1.0)
    bsdf.inputs["Roughness"].default_value = look["roughness"]
    bsdf.inputs["IOR"].default_value = look["ior"]
    bsdf.inputs["Metallic"].default_value = 0.0
    return material
