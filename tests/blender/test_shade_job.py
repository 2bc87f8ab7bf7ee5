"""batch.shade_job: the software pass on the open file, then the file saved; a refused
pass is one Failed line and writes nothing."""

import bpy
import pytest

from addon.blender.batch import files, shade_job


def test_shade_and_save_writes_the_colours_into_the_saved_file(tmp_path):
    cube = bpy.data.objects["Cube"]
    target = tmp_path / "shaded.blend"
    result = shade_job.shade_and_save(bpy.context.scene, [cube], "lambert", "flat", target)
    entries = shade_job.report_of(result)
    assert [(e["object"], e["status"]) for e in entries] == [("Cube", "done")]
    assert set(entries[0]) == {"object", "status", "reason", "seconds", "bad"}
    files.open_file(target)
    assert "sm_flat" in bpy.data.objects["Cube"].data.color_attributes


def test_a_refused_pass_is_failed_with_its_first_error_and_no_file(tmp_path):
    cube = bpy.data.objects["Cube"]
    target = tmp_path / "shaded.blend"
    with pytest.raises(files.Failed, match="no_such"):
        shade_job.shade_and_save(bpy.context.scene, [cube], "lambert", "flat", target,
                                 params={"no_such": 1.0})
    assert not target.exists() and "sm_flat" not in cube.data.color_attributes


def test_report_of_a_result_without_objects_is_empty():
    assert shade_job.report_of(object()) == []
