"""The node groups as an asset library: one ``.blend`` an artist drags groups in from.

``write_library(path=None)`` builds the group of every bundled model (plus each model's
``Traced`` group and ``SM Software Pass``), marks them as assets in a ``Shading Models``
catalog, writes them to ``path`` and leaves the current file as it was (groups it made only
for the library are removed again, asset marks it added are cleared).

Default location: ``<Blender user datafiles>/shading_models/assets/shading_models.blend``
(``bpy.utils.user_resource('DATAFILES', path='shading_models/assets')``), with the catalog
file ``blender_assets.cats.txt`` beside it. Add that folder as an asset library
(Preferences > File Paths > Asset Libraries) to see the groups in the Asset Browser; the
groups work without the add-on, like any node group. ``register_library`` adds it for you.
"""

from __future__ import annotations

import uuid
from pathlib import Path

import bpy

from ...core import models as model_files
from ..backends import materials, nodes

LIBRARY_NAME = "Shading Models"
FILE_NAME = "shading_models.blend"
CATALOG_PATH = "Shading Models"
#: A fixed catalog id, so re-writing the library keeps assets in the same catalog.
CATALOG_ID = "5a9d3c1e-8f4b-4e6a-9a57-3b1d2c0f7e61"


def default_directory() -> Path:
    return Path(bpy.utils.user_resource("DATAFILES", path="shading_models/assets", create=True))


def _write_catalogs(directory: Path) -> None:
    text = ("# This is an Asset Catalog Definition file for Blender.\n"
            "VERSION 1\n\n"
            f"{CATALOG_ID}:{CATALOG_PATH}:{CATALOG_PATH.replace('/', '-')}\n")
    (directory / "blender_assets.cats.txt").write_text(text, encoding="utf-8")


def library_groups(models=None) -> list:
    """The groups that go in the library (made or updated as needed)."""
    groups = []
    for model in models or model_files.registry():
        group = nodes.ensure_group(model)
        groups.append((group, model.summary, model.id))
        if model.traced:
            groups.append((materials.ensure_traced_group(model),
                           f"{model.name}: weights of the traced rays", model.id))
    groups.append((materials.ensure_software_pass_group(),
                   "The software pass's color attributes (sm_flat / sm_gouraud) as emission",
                   "software_pass"))
    return groups


def write_library(path=None, models=None) -> Path:
    """Write the asset library .blend; returns its path."""
    path = Path(path) if path else default_directory() / FILE_NAME
    path.parent.mkdir(parents=True, exist_ok=True)
    before = {g.name_full for g in bpy.data.node_groups}
    groups = library_groups(models)
    marked, users_own = [], []
    try:
        for group, description, tag in groups:
            if group.asset_data is None:
                marked.append((group, group.use_fake_user))
                group.asset_mark()
            else:  # the user's own asset: what we write into the library file is put back
                data = group.asset_data
                users_own.append((data, data.description, data.catalog_id, data.author,
                                  tag if tag not in data.tags else None))
            data = group.asset_data
            data.description = description[:255]
            data.catalog_id = CATALOG_ID
            if tag not in data.tags:
                data.tags.new(tag)
            data.author = "Shading Models"
        # path_remap keeps no references to this file's folder; fake_user keeps the groups
        # in the library file even though nothing there uses them.
        bpy.data.libraries.write(str(path), {g for g, _, _ in groups}, fake_user=True,
                                 path_remap="RELATIVE_ALL")
        _write_catalogs(path.parent)
    finally:
        for data, description, catalog_id, author, added_tag in users_own:
            data.description, data.catalog_id, data.author = description, catalog_id, author
            if added_tag is not None:
                data.tags.remove(data.tags[added_tag])
        for group, fake_user in marked:
            group.asset_clear()
            group.use_fake_user = fake_user  # asset_mark set it
        for group, _, _ in groups:
            if group.name_full not in before and group.users == 0:
                bpy.data.node_groups.remove(group)
    return path


def register_library(directory=None, name: str = LIBRARY_NAME):
    """Add ``directory`` (default: default_directory()) to the user's asset libraries, once."""
    directory = str(directory or default_directory())
    libraries = bpy.context.preferences.filepaths.asset_libraries
    for library in libraries:
        if Path(library.path) == Path(directory):
            return library
    bpy.ops.preferences.asset_library_add(directory=directory)
    library = libraries[-1]
    library.name = name
    return library


def new_catalog_id() -> str:  # pragma: no cover - for a user making their own catalogs
    return str(uuid.uuid4())
