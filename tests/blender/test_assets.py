"""ui.assets: the node groups as an asset library .blend, the open file left as it was.
(The library's contents in full: test_nodes.py.)"""

from pathlib import Path

import bpy
import pytest

from addon.blender.backends import nodes
from addon.blender.ui import assets
from addon.core import bundled


def test_library_groups_are_each_models_group_its_traced_group_and_the_software_pass():
    whitted, lambert = bundled()["whitted"], bundled()["lambert"]
    found = [(group.name, tag) for group, _, tag in assets.library_groups([lambert, whitted])]
    assert [tag for _, tag in found] == ["lambert", "whitted", "whitted", "software_pass"]
    assert found[-1][0] == "SM Software Pass"
    descriptions = [d for _, d, _ in assets.library_groups([whitted])]
    assert descriptions[1] == f"{whitted.name}: weights of the traced rays"


def test_writing_keeps_the_users_own_asset_marks_and_groups(tmp_path):
    lambert, phong = bundled()["lambert"], bundled()["phong"]
    mine = nodes.ensure_group(lambert)
    mine.asset_mark()
    mine.asset_data.description = "my note"
    before = {g.name for g in bpy.data.node_groups}
    path = assets.write_library(tmp_path / "library.blend", [lambert, phong])
    assert path == tmp_path / "library.blend" and path.is_file()
    assert {g.name for g in bpy.data.node_groups} == before  # phong's group made and removed
    assert mine.asset_data is not None  # the user's mark stays (its data: the test below)
    catalogs = (tmp_path / "blender_assets.cats.txt").read_text()
    assert f"{assets.CATALOG_ID}:{assets.CATALOG_PATH}:" in catalogs
    with bpy.data.libraries.load(str(path), assets_only=True) as (data_from, _):
        names = set(data_from.node_groups)
    assert {nodes.group_name(lambert), nodes.group_name(phong), "SM Software Pass"} <= names


@pytest.fixture
def asset_libraries():
    libraries = bpy.context.preferences.filepaths.asset_libraries
    before = len(libraries)
    yield libraries
    while len(libraries) > before:
        bpy.ops.preferences.asset_library_remove(index=len(libraries) - 1)


def test_the_library_folder_is_registered_once(tmp_path, asset_libraries):
    first = assets.register_library(tmp_path)
    assert first.name == assets.LIBRARY_NAME and Path(first.path) == tmp_path
    count = len(asset_libraries)
    assert assets.register_library(tmp_path).path == first.path
    assert len(asset_libraries) == count


def test_writing_leaves_a_users_own_asset_data_as_it_was(tmp_path):
    lambert = bundled()["lambert"]
    mine = nodes.ensure_group(lambert)
    mine.asset_mark()
    mine.asset_data.description, mine.asset_data.author = "my note", "me"
    catalog = mine.asset_data.catalog_id
    assets.write_library(tmp_path / "library.blend", [lambert])
    data = mine.asset_data
    assert (data.description, data.author, data.catalog_id, len(data.tags)) == \
        ("my note", "me", catalog, 0)
