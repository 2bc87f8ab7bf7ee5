"""pass_cache: the software pass's memory of each object's last pass."""

import pytest

bpy = pytest.importorskip("bpy")

from addon.blender.backends import pass_cache  # noqa: E402
from addon.core import models  # noqa: E402


def test_an_equal_scene_key_is_the_previous_one_itself():
    first = pass_cache.scene_key(("lambert", (1.0, 2.0)))
    again = pass_cache.scene_key(("lambert", (1.0, 2.0)))
    other = pass_cache.scene_key(("phong", (1.0, 2.0)))
    assert again is first and other is not first and other == ("phong", (1.0, 2.0))


def test_the_last_look_is_reused_for_equal_parameters_and_not_for_edited_ones():
    model = models.registry()["blinn_phong"]
    params = {"shininess": 32.0}
    look = pass_cache.look_of(model, params)
    assert pass_cache.look_of(model, {"shininess": 32.0}) is look
    params["shininess"] = 8.0  # the caller edits its own dict: the kept copy is unchanged
    assert pass_cache.look_of(model, {"shininess": 32.0}) is look
    changed = pass_cache.look_of(model, params)
    assert changed is not look and changed.resolved["shininess"] == 8.0


def test_kept_copies_plain_values_and_deep_copies_the_rest():
    flat = {"a": 1.0, "c": (0.1, 0.2, 0.3)}
    kept = pass_cache.kept(flat)
    assert kept == flat and kept is not flat
    nested = {"band": [[0.0, [1.0, 1.0, 1.0, 1.0]]]}
    kept = pass_cache.kept(nested)
    nested["band"][0][1][0] = 0.0
    assert kept["band"][0][1][0] == 1.0


def test_clear_cache_forgets_every_entry():
    pass_cache.entries[("probe", "gouraud")] = object()
    pass_cache.clear_cache()
    assert pass_cache.entries == {}
