"""api: the public functions for scripts, each forwarding to its module with the documented
arguments; add_models_dir, which only the API has, in full."""

import re
from pathlib import Path

import bpy
import pytest

import addon.api as sm
from addon.blender.ui import library
from addon.core import models

EXAMPLE = re.findall(r"```toml\n(.*?)```",
                     (Path(__file__).resolve().parents[2] / "docs" / "extending.md").read_text(),
                     re.S)[0]


@pytest.fixture
def folder(tmp_path):
    (tmp_path / "minnaert.toml").write_text(EXAMPLE)
    (tmp_path / "broken.toml").write_text("id = \n")
    yield tmp_path
    models.set_user_folders(library.SESSION_SOURCE, [])


def test_add_models_dir_loads_the_good_files_and_rejects_the_bad_ones(folder):
    report = sm.add_models_dir(folder)
    assert report["loaded"] == ["minnaert"]
    (rejected,) = report["rejected"]
    assert rejected.startswith(str(folder / "broken.toml"))
    assert "minnaert" in library.registry().models
    assert sm.shade("Cube", "minnaert", "flat")["Cube"].status == "done"


def test_add_models_dir_gives_a_registered_add_on_the_new_settings(folder, registered):
    assert not hasattr(bpy.context.scene.sm_settings, "params_minnaert")
    sm.add_models_dir(folder)
    assert bpy.context.scene.sm_settings.params_minnaert.darkening == 1.5


def test_add_models_dir_refuses_what_is_not_a_folder_changing_nothing(tmp_path):
    before = set(library.registry().models)
    with pytest.raises(ValueError, match="is not a folder"):
        sm.add_models_dir(tmp_path / "missing")
    assert set(library.registry().models) == before


def test_shade_reports_bad_input_instead_of_raising():
    report = sm.shade(["Cube"], "lambert", "sideways", threads=1)
    assert report.errors and not report.ok
    assert "sm_flat" not in bpy.data.objects["Cube"].data.attributes


def test_apply_and_revert_take_names_and_give_their_reports():
    material = bpy.data.objects["Cube"].material_slots[0].material
    applied = sm.apply("Cube", "lambert", backend="software")
    assert applied["materials"] == ["SM Lambert | Material"] and applied["lights"] == ["Light"]
    assert sm.revert(["Cube"]) == {"restored": 1, "kept": []}
    assert bpy.data.objects["Cube"].material_slots[0].material == material


@pytest.mark.parametrize("arguments, message", [
    (dict(model="no_such"), "unknown model 'no_such'"),
    (dict(model="lambert", frequency="sideways"), "frequency must be one of"),
    (dict(model="lambert", params_fixed={"no_such": 1}), "no_such")])
def test_fit_refuses_bad_input_before_rendering(arguments, message, monkeypatch):
    from addon.blender.batch import fitting

    monkeypatch.setattr(fitting, "measure", lambda *a, **k: pytest.fail("rendered"))
    with pytest.raises(ValueError, match=message):
        sm.fit(bpy.data.objects["Cube"], **arguments)
