"""render: a RenderJob binds one render command; render_jobs writes a file per cell."""

import bpy
import numpy as np
import pytest

from addon.blender.batch import render


def _job(tmp_path, **changes):
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y = 16, 12
    scene.render.resolution_percentage = 100
    fields = dict(scene=scene, objects=[bpy.data.objects["Cube"]],
                  models=["lambert", "phong"], frequencies=["flat", "gouraud"],
                  frames=range(1, 3), engine="software",
                  path_for=lambda **t: tmp_path / "{model}_{frequency}_{frame}.exr".format(**t),
                  suffix=".exr", report=lambda line: None)
    fields.update(changes)
    return render.RenderJob(**fields)


def test_cells_run_frame_then_model_then_frequency_and_the_job_cannot_change(tmp_path):
    params = {"diffuse": (0.5, 0.5, 0.5)}
    job = _job(tmp_path, params=params)
    assert job.cells()[:3] == [(1, "lambert", "flat"), (1, "lambert", "gouraud"),
                               (1, "phong", "flat")]
    assert len(job.cells()) == 8 and job.frames == range(1, 3)  # a range stays one
    assert isinstance(job.models, tuple) and isinstance(job.objects, tuple)
    params["diffuse"] = (1.0, 0.0, 0.0)  # the caller's dict: the job keeps its own
    assert job.params["diffuse"] == (0.5, 0.5, 0.5)
    with pytest.raises(TypeError):
        job.params["diffuse"] = (0.0, 0.0, 0.0)
    assert job.path("phong", "flat", 2) == tmp_path / "phong_flat_2.exr"


def test_the_software_engine_writes_one_exr_per_cell(tmp_path):
    job = _job(tmp_path, models=["lambert"], frequencies=["gouraud"], frames=[1])
    (row,) = render.render_jobs(job)
    assert (row["model"], row["frequency"], row["frame"], row["view"]) == \
        ("lambert", "gouraud", 1, "linear")
    image = bpy.data.images.load(row["path"])
    pixels = np.array(image.pixels[:], np.float32).reshape(12, 16, 4)
    bpy.data.images.remove(image)
    assert pixels[..., :3].max() > 0 and np.isfinite(pixels).all()  # the cube is lit
    assert 0 < (pixels[..., 3] > 0).sum() < 16 * 12  # and covers part of the frame
