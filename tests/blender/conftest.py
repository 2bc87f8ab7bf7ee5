"""Fixtures for tests on the bpy wheel (a real Blender, headless)."""

import pytest

bpy = pytest.importorskip("bpy")

# The Cycles add-on reads OSL scripts through the wheel's own oslquery, which needs the
# wheel's own OpenImageIO: put that folder first on sys.path before any test module imports
# PyPI's OpenImageIO (test_colour does at import), as Blender itself has it (docs/shadows.md).
from addon.blender.backends import osl_shadows  # noqa: E402

osl_shadows.ensure_oslquery()


@pytest.fixture(autouse=True)
def factory_scene():
    """Every test starts from Blender's factory scene (cube, light, camera) and leaves no
    node groups or materials behind for the next one."""
    bpy.ops.wm.read_homefile(app_template="", use_factory_startup=True)
    yield
    for group in list(bpy.data.node_groups):
        bpy.data.node_groups.remove(group)


@pytest.fixture
def registered():
    """The add-on registered from the source tree, and unregistered afterwards."""
    import addon

    addon.register()
    yield addon
    addon.unregister()


@pytest.fixture
def add_cube():
    """``add_cube(name, location)``: a new 2 m cube object of that name (a mesh of its own)."""
    def add(name, location=(0.0, 0.0, 0.0)):
        bpy.ops.mesh.primitive_cube_add(location=location)
        bpy.context.object.name = name
        return bpy.context.object
    return add
