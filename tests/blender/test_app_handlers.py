"""app_handlers: our functions go into a bpy.app.handlers list once, and all come out again."""

import bpy
import pytest

from addon.blender.reading import app_handlers


@pytest.fixture
def fresh(monkeypatch):
    """An empty record of what is installed (the handlers other modules installed stay)."""
    monkeypatch.setattr(app_handlers, "_installed", [])
    yield
    app_handlers.remove_all()


def _first(*_args):
    pass


def _second(*_args):
    pass


def test_add_twice_installs_once_and_remove_takes_it_out(fresh):
    app_handlers.add("load_post", _first)
    app_handlers.add("load_post", _first)
    assert list(bpy.app.handlers.load_post).count(_first) == 1
    assert app_handlers._installed == [("load_post", _first)]
    app_handlers.remove("load_post", _first)
    assert _first not in bpy.app.handlers.load_post and app_handlers._installed == []
    app_handlers.remove("load_post", _first)  # not there: nothing to do, no error


def test_remove_takes_out_copies_added_behind_its_back(fresh):
    bpy.app.handlers.frame_change_post.append(_first)
    bpy.app.handlers.frame_change_post.append(_first)
    app_handlers.remove("frame_change_post", _first)
    assert _first not in bpy.app.handlers.frame_change_post


def test_remove_all_empties_every_list_it_added_to(fresh):
    app_handlers.add("load_post", _first)
    app_handlers.add("depsgraph_update_post", _second)
    app_handlers.add("load_post", _second)
    app_handlers.remove_all()
    assert app_handlers._installed == []
    for name in ("load_post", "depsgraph_update_post"):
        handlers = getattr(bpy.app.handlers, name)
        assert _first not in handlers and _second not in handlers


def test_an_unknown_list_is_an_error_and_records_nothing(fresh):
    with pytest.raises(AttributeError):
        app_handlers.add("no_such_handlers", _first)
    assert app_handlers._installed == []
