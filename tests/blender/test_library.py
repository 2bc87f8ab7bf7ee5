"""ui.library: the models the add-on offers, the menu's stable numbers, a broken preference
folder kept as an error and a model Blender refuses dropped with its reason."""

import pytest

from addon.blender.ui import library
from addon.core import models


@pytest.fixture
def restored():
    yield
    models.set_user_folders(library.PREFERENCES_SOURCE, [])  # reloads: the rejected come back


def test_the_default_model_comes_first_with_its_year_in_the_tooltip():
    items = library.model_items()
    assert items[0][0] == library.DEFAULT_MODEL == "blinn_phong"
    first = library.registry()[library.DEFAULT_MODEL]
    assert items[0][1:3] == (first.name, f"{first.name} ({first.year}): {first.summary}")
    assert [item[0] for item in items[1:]] == [m.id for m in library.registry()
                                               if m.id != library.DEFAULT_MODEL]


def test_item_numbers_keep_the_legacy_ones_and_hash_the_rest():
    assert library.item_number("cook_torrance") == 1 and library.item_number("whitted") == 5
    number = library.item_number("minnaert")
    assert number == library.item_number("minnaert") and 1024 <= number < 1024 + (1 << 30)
    assert number not in library.LEGACY_NUMBERS.values()


def test_a_missing_preference_folder_is_an_error_in_the_registry(monkeypatch, tmp_path, restored):
    monkeypatch.setattr(library, "user_folder", lambda: str(tmp_path / "gone"))
    registry = library.reload()
    assert [e.path for e in registry.errors] == [str(tmp_path / "gone")]
    assert "is not a folder" in registry.errors[0].message
    assert "lambert" in registry.models  # the bundled ones still load


def test_a_rejected_model_is_dropped_with_blenders_last_line(restored):
    lambert = library.registry()["lambert"]
    library.reject(lambert, RuntimeError("Traceback ...\nTypeError: bad default"))
    assert "lambert" not in library.registry().models
    (error,) = [e for e in library.registry().errors if e.path == lambert.path]
    assert error.message == "Blender cannot register its settings: TypeError: bad default"


def test_without_the_add_on_enabled_there_is_no_preference_folder():
    assert library.user_folder() == ""
