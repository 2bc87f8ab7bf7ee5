"""The layers import in one direction only (docs/architecture.md):

    core      numpy in, numpy out: never bpy, mathutils, the blender package, the command
              line or the API
    blender   the glue: may import core; never the command line (cli, farm), the API, or
              the farm's Dask
    outer     api, cli, farm, command, __init__: may import both

Read from the source with ``ast`` (imports inside functions count too), so a lazy import
cannot hide an edge."""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

ADDON = Path(__file__).resolve().parents[2] / "addon"
OUTER = {"api", "cli", "farm", "command", "__init__", "__main__"}
#: Modules outside the add-on that only the Blender glue (and the outer layer) may use.
BLENDER_ONLY = {"bpy", "mathutils", "bmesh", "gpu", "bl_math", "idprop", "bpy_extras"}
FARM_ONLY = {"distributed", "dask"}
#: What the core may import besides the standard library and itself (the colour libraries
#: are optional: the core works without them).
CORE_THIRD_PARTY = {"numpy", "PyOpenColorIO", "OpenImageIO"}


def _layer(path: Path) -> str:
    parts = path.relative_to(ADDON).with_suffix("").parts
    if parts[0] in ("core", "blender"):
        return parts[0]
    return "outer"


def _imports(path: Path, source: str | None = None) -> set:
    """Absolute names imported by ``path`` (or by ``source`` as if it were that file):
    'bpy', 'addon.core.ir', 'addon.cli', ..."""
    package = ("addon",) + path.relative_to(ADDON).parent.parts
    source = path.read_text(encoding="utf-8") if source is None else source
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - node.level + 1]
                module = ".".join(base + ((node.module,) if node.module else ()))
            else:
                module = node.module
            found.add(module)
            found.update(f"{module}.{alias.name}" for alias in node.names)
    return found


def _add_on_layer(name: str) -> str | None:
    parts = name.split(".")
    if parts[0] != "addon" or len(parts) == 1:
        return None
    if parts[1] in ("core", "blender"):
        return parts[1]
    return "outer" if parts[1] in OUTER else None


FILES = sorted(ADDON.rglob("*.py"))


def test_every_module_is_checked():
    assert {_layer(p) for p in FILES} == {"core", "blender", "outer"}
    assert len([p for p in FILES if _layer(p) == "core"]) > 20


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ADDON)))
def test_imports_point_inwards(path):
    layer = _layer(path)
    names = _imports(path)
    if layer == "core":
        forbidden = {n for n in names if n.split(".")[0] in BLENDER_ONLY | FARM_ONLY
                     or _add_on_layer(n) in ("blender", "outer")}
        assert not forbidden, f"the core imports {sorted(forbidden)}"
        outside = {n.split(".")[0] for n in names} - set(sys.stdlib_module_names) \
            - CORE_THIRD_PARTY - {"addon"}
        assert not outside, f"the core imports {sorted(outside)} (not numpy or the stdlib)"
    elif layer == "blender":
        forbidden = {n for n in names if n.split(".")[0] in FARM_ONLY
                     or _add_on_layer(n) == "outer"}
        assert not forbidden, f"the Blender glue imports {sorted(forbidden)}"


def test_the_check_sees_lazy_and_relative_imports():
    core_file = ADDON / "core" / "probe.py"  # never written: the source is given
    names = _imports(core_file, "def f():\n    import bpy\n    from ..blender import nodes\n"
                                "    from .. import cli\n")
    assert {"bpy", "addon.blender.nodes", "addon.cli"} <= names
    assert _add_on_layer("addon.blender.nodes") == "blender"
    assert _add_on_layer("addon.cli") == "outer"
    assert _add_on_layer("addon.ADDON_PACKAGE") is None  # the package's own constant
    glue = _imports(ADDON / "blender" / "probe.py", "from ..core import ir\nfrom . import nodes\n")
    assert {"addon.core.ir", "addon.blender.nodes"} <= glue
