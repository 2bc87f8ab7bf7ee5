"""User model folders in Blender: one bad file never takes the extension down, and a user's
model works wherever a bundled one does (API, CLI, panel settings)."""

import re
from pathlib import Path

import bpy
import pytest

import addon.api as sm
from addon import cli
from addon.blender.ui import library, preferences, properties
from addon.core import models

EXAMPLE = re.findall(r"```toml\n(.*?)```",
                     (Path(__file__).resolve().parents[2] / "docs" / "extending.md").read_text(),
                     re.S)[0]
DEEP = EXAMPLE.replace('id = "minnaert"', 'id = "deep"').replace(
    "radiance = diffuse", "radiance = " + "-" * 5000 + "diffuse")


@pytest.fixture
def user_folder(tmp_path):
    (tmp_path / "minnaert.toml").write_text(EXAMPLE)
    (tmp_path / "deep.toml").write_text(DEEP)
    (tmp_path / "bom.toml").write_bytes(b"\xef\xbb\xbf" + EXAMPLE.replace(
        'id = "minnaert"', 'id = "bom"').encode())
    yield tmp_path
    models.set_user_folders(library.SESSION_SOURCE, [])
    models.set_user_folders(library.PREFERENCES_SOURCE, [])


def test_register_with_a_hostile_preference_folder_registers_everything(user_folder,
                                                                         monkeypatch):
    monkeypatch.setattr(library, "user_folder", lambda: str(user_folder))
    import addon

    addon.register()
    try:
        registry = library.registry()
        assert {"lambert", "minnaert", "bom"} <= set(registry.models)
        (error,) = registry.errors
        assert error.path.endswith("deep.toml") and "nested too deeply" in error.message
        assert bpy.context.scene.sm_settings.params_minnaert.darkening == 1.5
        # every glue module registered after the settings: operators, panels, the CLI
        assert hasattr(bpy.types, "OBJECT_OT_sm_apply_model")
        assert hasattr(bpy.types, "VIEW3D_PT_sm_shading")
    finally:
        addon.unregister()


def test_a_model_blender_refuses_is_dropped_and_the_rest_register(registered, user_folder,
                                                                  monkeypatch):
    monkeypatch.setattr(library, "user_folder", lambda: str(user_folder))
    real = properties._params_class

    def refused_for_minnaert(model):
        cls = real(model)
        if model.id == "minnaert":  # as Blender does for a name it will not take
            cls.__name__ = "SM_PG_params_" + "x" * 80
        return cls

    monkeypatch.setattr(properties, "_params_class", refused_for_minnaert)
    preferences.reload_models()  # what setting the folder in the preferences runs
    registry = library.registry()
    assert "minnaert" not in registry and "bom" in registry and "lambert" in registry
    assert any("Blender cannot register" in str(e) and e.path.endswith("minnaert.toml")
               for e in registry.errors)
    settings = bpy.context.scene.sm_settings  # still there: the depsgraph handlers need it
    assert settings.params_bom.darkening == 1.5
    bpy.context.view_layer.update()


def test_setting_a_hostile_folder_while_running_keeps_the_settings(registered, user_folder,
                                                                   monkeypatch):
    scene = bpy.context.scene
    scene.sm_settings.params_blinn_phong.shininess = 77.0
    monkeypatch.setattr(library, "user_folder", lambda: str(user_folder))
    preferences.reload_models()
    assert scene.sm_settings.params_blinn_phong.shininess == 77.0
    assert scene.sm_settings.params_minnaert.darkening == 1.5
    scene.objects["Light"].location.x += 1.0
    bpy.context.view_layer.update()  # depsgraph handlers run with the new settings


def test_add_models_dir_makes_a_user_model_work_in_the_api(registered, user_folder):
    report = sm.add_models_dir(user_folder)
    assert sorted(report["loaded"]) == ["bom", "minnaert"]
    (rejected,) = report["rejected"]
    assert "deep.toml:" in rejected and "nested too deeply" in rejected
    cube = bpy.context.scene.objects["Cube"]
    shaded = sm.shade([cube], "minnaert", "gouraud", params={"darkening": 1.0})
    assert shaded[cube.name].status == "done", shaded
    lambert = sm.shade([cube], "lambert", "flat")
    assert lambert[cube.name].status == "done"
    applied = sm.apply([cube], "minnaert", "phong")
    assert applied["materials"] and cube.material_slots[0].material.name.startswith("SM Minnaert")
    sm.revert([cube])
    assert bpy.context.scene.sm_settings.params_minnaert.darkening == 1.5  # panel settings


def test_add_models_dir_rejects_what_is_not_a_folder(registered, tmp_path):
    before = list(library.registry().models)
    with pytest.raises(ValueError, match="is not a folder"):
        sm.add_models_dir(tmp_path / "missing")
    assert list(library.registry().models) == before


def test_cli_models_dir_lists_and_shades_a_user_model(user_folder, tmp_path, capsys):
    assert cli.main(["--models-dir", str(user_folder), "models"]) == 0
    out, err = capsys.readouterr()
    assert "minnaert (Minnaert, 1941)" in out and "bom (Minnaert" in out
    assert "deep.toml:" in err and err.count("\n") == 1
    saved = tmp_path / "shaded.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "in.blend"))
    code = cli.main(["--models-dir", str(user_folder), "shade", str(tmp_path / "in.blend"),
                     "--model", "minnaert", "--output", str(saved)])
    assert code == 0, capsys.readouterr().err
    assert saved.is_file()
    assert cli.main(["--models-dir", str(tmp_path / "none"), "models"]) == 2
    assert "is not a folder" in capsys.readouterr().err
