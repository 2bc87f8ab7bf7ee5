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
OUTER = {"api", "cli", "jobs", "output_patterns", "farm", "command", "__init__", "__main__", "cli_parser"}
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
    names = _imports(core_file, "def f():\n    import bpy\n    from ..blender.backends import nodes\n"
                                "    from .. import cli\n")
    assert {"bpy", "addon.blender.backends.nodes", "addon.cli"} <= names
    assert _add_on_layer("addon.blender.backends.nodes") == "blender"
    assert _add_on_layer("addon.cli") == "outer"
    assert _add_on_layer("addon.ADDON_PACKAGE") is None  # the package's own constant
    glue = _imports(ADDON / "blender" / "probe.py", "from ..core import ir\nfrom .backends import nodes\n")
    assert {"addon.core.ir", "addon.blender.backends.nodes"} <= glue


# -- the import graph: no cycles, no private names across modules ------------------------

def _module_name(path: Path) -> str:
    parts = ("addon",) + path.relative_to(ADDON).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for p in FILES}


def _edges(path: Path, source: str | None = None) -> dict:
    """{module of the add-on this file imports: the names it takes from it}. ``from P
    import x`` is an edge to P.x where that is a module, else to P (taking x); lazy imports
    inside functions count."""
    package = ("addon",) + path.relative_to(ADDON).parent.parts
    source = path.read_text(encoding="utf-8") if source is None else source
    found: dict = {}
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name in MODULES:
                    found.setdefault(alias.name, set())
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                module = ".".join(package[:len(package) - node.level + 1]
                                  + ((node.module,) if node.module else ()))
            else:
                module = node.module or ""
            for alias in node.names:
                full = f"{module}.{alias.name}"
                if full in MODULES:
                    found.setdefault(full, set())
                elif module in MODULES:
                    found.setdefault(module, set()).add(alias.name)
    return found


def _cycles(graph: dict) -> list:
    """The strongly connected components of more than one module (Tarjan), sorted."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(found)


GRAPH = {name: set(_edges(path)) - {name} for name, path in MODULES.items()}


def test_no_import_cycle_among_the_add_ons_modules():
    cycles = _cycles(GRAPH)
    assert not cycles, "import cycles: " + "; ".join(" <-> ".join(c) for c in cycles)


#: Which of the glue's sub-packages each may import (besides itself): reading Blender needs
#: no backend, a backend reads Blender but knows no panel or job (docs/architecture.md).
GLUE_MAY_IMPORT = {"reading": set(), "backends": {"reading"},
                   "ui": {"reading", "backends", "batch"}, "batch": {"reading", "backends", "ui"}}
#: The one edge against that order: the pass's default thread count is a user preference.
GLUE_EXCEPTIONS = {("addon.blender.backends.software_pass", "addon.blender.ui.preferences")}


def _glue_package(module: str) -> str | None:
    parts = module.split(".")
    return parts[2] if parts[:2] == ["addon", "blender"] and len(parts) > 3 else None


def _glue_order_breaks(graph: dict) -> list:
    return sorted((a, b) for a, targets in graph.items() for b in targets
                  if (pa := _glue_package(a)) and (pb := _glue_package(b)) and pa != pb
                  and pb not in GLUE_MAY_IMPORT[pa] and (a, b) not in GLUE_EXCEPTIONS)


def test_the_glue_packages_import_in_order():
    assert set(GLUE_MAY_IMPORT) == {p.name for p in (ADDON / "blender").iterdir()
                                    if (p / "__init__.py").exists()}
    assert not _glue_order_breaks(GRAPH)


def test_the_glue_order_check_sees_a_backend_importing_a_panel():
    graph = {k: set(v) for k, v in GRAPH.items()}
    graph["addon.blender.backends.nodes"].add("addon.blender.ui.panels")
    assert _glue_order_breaks(graph) == [("addon.blender.backends.nodes",
                                          "addon.blender.ui.panels")]


def test_the_cycle_check_finds_a_cycle_through_a_lazy_import():
    # program imports operations; a lazy import back, inside a function, closes a cycle
    assert "addon.core.operations" in GRAPH["addon.core.program"]
    lazy = _edges(ADDON / "core" / "operations.py", "def f():\n    from . import program\n")
    assert lazy == {"addon.core.program": set()}
    graph = {k: set(v) for k, v in GRAPH.items()}
    graph["addon.core.operations"] |= set(lazy)
    assert any({"addon.core.operations", "addon.core.program"} <= set(c)
               for c in _cycles(graph))


def _private_uses(path: Path, source: str | None = None) -> list:
    """Private names (``_x``) this file takes from another module of the add-on: imported
    by name, or read as ``module._x`` off an imported module."""
    source = path.read_text(encoding="utf-8") if source is None else source
    used = [f"{module}.{name}" for module, names in _edges(path, source).items()
            for name in names if name.startswith("_") and not name.startswith("__")]
    package = ("addon",) + path.relative_to(ADDON).parent.parts
    bound = {}  # local name -> add-on module it is bound to
    tree = ast.parse(source)
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            base = ".".join(package[:len(package) - node.level + 1]
                            + ((node.module,) if node.module else ())) if node.level \
                else (node.module or "")
            for alias in node.names:
                if f"{base}.{alias.name}" in MODULES:
                    bound[alias.asname or alias.name] = f"{base}.{alias.name}"
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name in MODULES and alias.asname:
                    bound[alias.asname] = alias.name
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) \
                and node.value.id in bound and node.attr.startswith("_") \
                and not node.attr.startswith("__"):
            used.append(f"{bound[node.value.id]}.{node.attr}")
    return sorted(set(used))


def test_the_private_check_sees_imports_and_attributes():
    probe = ADDON / "blender" / "probe.py"
    assert _private_uses(probe, "from .backends import nodes\nnodes._sync_interface(1)\n") == \
        ["addon.blender.backends.nodes._sync_interface"]
    assert _private_uses(probe, "from ..core.raster import _pixel_normals\n") == \
        ["addon.core.raster._pixel_normals"]
    assert _private_uses(probe, "from .backends import nodes\nnodes.__name__\n") == []


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ADDON)))
def test_no_private_name_is_used_from_another_module(path):
    private = _private_uses(path)
    assert not private, f"uses private names {private}: make them public or move them"


def test_the_farm_does_not_import_the_command_line():
    """cli imports farm (lazily, for --workers / --scheduler); farm takes what it needs
    from jobs, so there is no cycle between the two."""
    assert not {n for n in _imports(ADDON / "farm.py") if n.startswith("addon.cli")}
    assert "addon.jobs" in _imports(ADDON / "farm.py")


# -- sizes and the test tree --------------------------------------------------------------

#: A module a newcomer reads in one sitting, a function that does one job (issue 26).
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 100


def _long_functions(source: str) -> list:
    return [(node.name, node.end_lineno - node.lineno + 1)
            for node in ast.walk(ast.parse(source))
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
            and node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES]


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ADDON)))
def test_modules_and_functions_stay_short(path):
    source = path.read_text(encoding="utf-8")
    assert source.count("\n") <= MAX_MODULE_LINES, f"{source.count(chr(10))} lines"
    assert not _long_functions(source)


def test_the_length_check_sees_a_long_function():
    body = "".join(f"    x{i} = {i}\n" for i in range(MAX_FUNCTION_LINES))
    assert _long_functions(f"def f():\n{body}") == [("f", MAX_FUNCTION_LINES + 1)]
    assert _long_functions("def g():\n    return 1\n") == []


TESTS = ADDON.parent / "tests"
#: Modules without behaviour of their own to test: package markers, entry points that only
#: hand over to a tested function, constants and page text (numerics: the tolerances;
#: package: the extension's name; explorer_page: the explorer's HTML and script, run by the
#: browser tests of test_explorer*).
NO_BEHAVIOUR = {"__init__", "__main__", "numerics", "package", "explorer_page"}
def test_every_module_has_a_test_file_named_after_it():
    tested = {p.stem.removeprefix("test_") for p in TESTS.rglob("test_*.py")}
    missing = sorted(str(p.relative_to(ADDON)) for p in FILES
                     if p.stem not in NO_BEHAVIOUR and p.stem not in tested)
    assert not missing, f"no tests/**/test_<module>.py for {missing}"
