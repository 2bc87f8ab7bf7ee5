"""The user's folder of model files: loaded beside the bundled ones, a broken file reported,
the rest loaded, and the generated settings and panel follow."""

import re
from pathlib import Path

import bpy

from addon.blender.ui import library, preferences

EXAMPLE = re.findall(r"```toml\n(.*?)```",
                     (Path(__file__).resolve().parents[2] / "docs" / "extending.md").read_text(),
                     re.S)[0]


def test_user_folder_models_get_settings_and_a_broken_file_is_reported(registered, tmp_path,
                                                                       monkeypatch):
    (tmp_path / "minnaert.toml").write_text(EXAMPLE)
    (tmp_path / "broken.toml").write_text(EXAMPLE.replace('id = "minnaert"', 'id = "broken"')
                                          .replace("* E", "* Q"))
    monkeypatch.setattr(library, "user_folder", lambda: str(tmp_path))
    scene = bpy.context.scene
    scene.sm_settings.params_blinn_phong.shininess = 77.0

    preferences.reload_models()  # what setting the folder in the preferences runs

    registry = library.registry()
    assert "minnaert" in registry and "lambert" in registry
    assert len(registry.errors) == 1 and "unknown name 'Q'" in str(registry.errors[0])
    settings = scene.sm_settings
    assert settings.params_minnaert.darkening == 1.5
    assert settings.params_blinn_phong.shininess == 77.0  # kept across the rebuild
    settings.model = "minnaert"
    settings.frequency = "phong"
    cube = scene.objects["Cube"]
    for obj in scene.objects:
        obj.select_set(obj == cube)
    bpy.context.view_layer.objects.active = cube
    assert bpy.ops.object.sm_apply_model() == {"FINISHED"}
    assert cube.material_slots[0].material.name.startswith("SM Minnaert")
