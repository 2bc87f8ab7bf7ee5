"""Draw the Shading Models panel as text, from the panel's real draw() code.

    .venv-bpy5.3/bin/python docs/tools/panel_sketch.py docs/panel.txt

The bpy module has no window to take a screenshot of, so this records what draw_shading()
asks the layout for (labels, properties with their current values, buttons) on the
look-development sample with Suzanne selected. tests/blender/test_docs.py checks that the
sketch in the README is this script's output.
"""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

import bpy  # noqa: E402

import addon  # noqa: E402
from addon.blender.ui import panels  # noqa: E402

WIDTH = 44


class TextLayout:
    """Just enough of UILayout to write what draw_shading() draws, one line per item;
    a row's items share a line."""

    def __init__(self, lines, boxed=False, row=None):
        self.lines, self.boxed, self.row_cells = lines, boxed, row

    def _emit(self, text):
        if self.row_cells is not None:
            self.row_cells.append(text)
        else:
            self.lines.append(("| " if self.boxed else "") + text)

    def box(self):
        self.lines.append("+" + "-" * (WIDTH - 2))
        return TextLayout(self.lines, boxed=True)

    def column(self, **_):
        return TextLayout(self.lines, self.boxed)

    def row(self, **_):
        cells = []
        self.lines.append((self.boxed, cells))  # joined when the sketch is written
        return TextLayout(self.lines, self.boxed, cells)

    def label(self, text="", **_):
        self._emit(text)

    def prop(self, data, path, text=None, **_):
        rna = data.bl_rna.properties[path]
        value = getattr(data, path)
        if rna.type == "ENUM":
            shown = f"[{rna.enum_items[value].name} v]"
        elif rna.type == "BOOLEAN":
            shown = "[x]" if value else "[ ]"
        elif rna.type == "FLOAT" and rna.array_length == 3:
            shown = "(" + ", ".join(f"{v:.2f}" for v in value) + ")"
        elif rna.type == "FLOAT":
            shown = f"{value:.3g}"
        else:
            shown = str(value)
        name = rna.name if text is None else text
        self._emit(f"{name}: {shown}" if name else shown)

    def operator(self, idname, text=None, **_):
        category, name = idname.split(".")
        cls = getattr(bpy.types, f"{category.upper()}_OT_{name}")
        self._emit(f"( {text or cls.bl_label} )")


def sketch() -> str:
    """The panel as drawn for Suzanne selected in sample_blends/lookdev.blend."""
    addon.register()
    try:
        bpy.ops.wm.open_mainfile(filepath=str(ROOT / "sample_blends" / "lookdev.blend"),
                                 load_ui=False)
        scene = bpy.context.scene
        suzanne = scene.objects["Suzanne"]

        class Context:
            selected_objects = [suzanne]
            active_object = suzanne

        Context.scene = scene
        lines = ["Shading Models  (3D Viewport > Sidebar > Shading Models)"]
        panels.draw_shading(TextLayout(lines), Context)
        out = [("| " if line[0] else "") + "  ".join(line[1]) if isinstance(line, tuple)
               else line for line in lines]
        return "\n".join(out) + "\n"
    finally:
        addon.unregister()


if __name__ == "__main__":
    text = sketch()
    if len(sys.argv) > 1:
        Path(sys.argv[1]).write_text(text)
    else:
        sys.stdout.write(text)
