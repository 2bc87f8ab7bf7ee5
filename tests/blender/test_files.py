"""batch.files: a job's .blend opened in place of the open one and saved as a copy, every
failure one Failed line and no file left behind."""

import bpy
import pytest

from addon.blender.batch import files


def test_a_copy_is_saved_and_the_open_file_keeps_its_path(tmp_path):
    assert files.current_path() is None  # the factory scene was never saved
    bpy.data.objects["Cube"].location.x = 4.0
    target = tmp_path / "copy.blend"
    files.save_copy(target)
    assert target.is_file() and files.current_path() is None
    assert [p.name for p in tmp_path.iterdir()] == ["copy.blend"]  # no staging folder left
    scene = files.open_file(target)
    assert scene == files.current_scene() and files.current_path() == target.resolve()
    assert scene.objects["Cube"].location.x == 4.0


def test_a_file_blender_cannot_read_is_one_line_naming_it(tmp_path):
    bad = tmp_path / "not.blend"
    bad.write_text("hello")
    with pytest.raises(files.Failed, match=rf"^cannot open {bad}: ") as error:
        files.open_file(bad)
    assert "\n" not in str(error.value) and "Error: " not in str(error.value)
    assert "Cube" in bpy.data.objects  # the open file is still open


def test_a_save_that_cannot_be_done_is_failed_and_writes_nothing(tmp_path):
    target = tmp_path / "missing folder" / "copy.blend"
    with pytest.raises(files.Failed, match=r"^cannot save .*copy\.blend"):
        files.save_copy(target)
    assert list(tmp_path.iterdir()) == []
