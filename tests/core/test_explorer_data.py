"""What the explorer page embeds (core/explorer_data.py): each model's entry (the inputs
the page offers, their layout in the emitted code's parameters, a colour band as one
slot), the tessellated spheres and the page's constants. The page itself, in Chromium:
tests/core/test_explorer.py and test_explorer_bands.py."""

import numpy as np
import pytest

from addon.core import brdf, bundled, primitives
from addon.core.explorer_data import (DEFAULT_MODELS, PAGE_ALBEDO_NODES, SPHERE_SEGMENTS,
                                      model_entry, page_data, sphere_meshes)


@pytest.mark.parametrize("banded", [False, True], ids=["registry form", "with bands"])
def test_an_entry_offers_what_the_shading_reads_in_the_code_s_order(banded):
    model = bundled(colorbands=banded)["blender_internal"]
    entry = model_entry(model)
    names = [i["name"] for i in entry["inputs"]]
    assert names == brdf.parameter_inputs(model)  # the file's order
    assert ("diffuse_ramp" in names) is banded
    # one slot per scalar, three per colour, one per band (its whole table)
    widths = {i["name"]: {"color": 3}.get(i["type"], 1) for i in entry["inputs"]}
    assert [name for name, _ in entry["layout"]] == [n for n in names for _ in range(widths[n])]
    band = next((i for i in entry["inputs"] if i["type"] == "colorband"), None)
    if banded:
        assert band["default"] == model.inputs["diffuse_ramp"].default
    # shade writes six numbers: one light's colour alone, then lit with the ambient
    assert "out[5] = " in entry["code"]["shade"] and "out[6]" not in entry["code"]["shade"]
    assert ("colorband(" in entry["code"]["shade"]) is banded  # run-time bands only


def test_infinite_bounds_are_left_out_of_the_page_s_json():
    entry = model_entry(bundled()["blender_internal"])
    ambient = next(i for i in entry["inputs"] if i["name"] == "world_ambient")
    assert ambient["max"] == 1000 and ambient["soft_max"] == 1
    hardness = next(i for i in entry["inputs"] if i["name"] == "specular_hardness")
    assert (hardness["min"], hardness["max"], hardness["soft_max"]) == (1, 511, None)
    unbounded = model_entry(bundled()["phong"])["inputs"]
    assert all(i["max"] is None or np.isfinite(i["max"]) for i in unbounded)


def test_the_spheres_are_the_software_pass_s_uv_spheres_y_up_and_fanned():
    meshes = sphere_meshes((4, 16))
    assert list(meshes) == [4, 16]
    for count, mesh in meshes.items():
        positions = np.reshape(mesh["positions"], (-1, 3))
        _, corner_verts, face_offsets, _ = primitives.uv_sphere(count, max(2, count // 2))
        assert len(positions) == len(primitives.uv_sphere(count, max(2, count // 2))[0])
        assert np.allclose(np.linalg.norm(positions, axis=1), 1, atol=1e-5)
        assert positions[:, 1].max() == pytest.approx(1) and positions[:, 1].min() == pytest.approx(-1)
        # a face of k corners is k - 2 triangles, each naming its face
        sizes = np.diff(face_offsets)
        assert len(mesh["faces"]) == (sizes - 2).sum() == len(mesh["triangles"]) // 3
        assert mesh["faces"] == sorted(mesh["faces"])
        normals = np.reshape(mesh["face_normals"], (-1, 3))
        assert len(normals) == len(sizes)
        assert np.allclose(np.linalg.norm(normals, axis=1), 1, atol=1e-5)
        # seen along -Z, a face whose normal faces the viewer winds counter-clockwise
        tri = np.reshape(mesh["triangles"], (-1, 3))
        a, b, c = (positions[tri[:, k]] for k in range(3))
        area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
        facing = normals[mesh["faces"], 2] > 0.1
        assert (area[facing] > 0).all()


def test_page_data_opens_on_the_default_models_and_weighs_the_cosine():
    registry = bundled()
    data = page_data(list(registry))
    assert data["default_models"] == list(DEFAULT_MODELS)
    assert page_data([registry["lambert"], registry["phong"]])["default_models"] == ["lambert", "phong"]
    assert sorted(int(k) for k in data["spheres"]) == list(SPHERE_SEGMENTS)
    directions = np.reshape(data["quadrature"]["directions"], (-1, 3))
    assert len(directions) == PAGE_ALBEDO_NODES[0] * PAGE_ALBEDO_NODES[1]
    # the weights carry cos(theta_o): they integrate the cosine over the hemisphere, pi
    assert sum(data["quadrature"]["weights"]) == pytest.approx(np.pi, rel=1e-12)
    assert data["luminance"] == pytest.approx([0.2126, 0.7152, 0.0722])
