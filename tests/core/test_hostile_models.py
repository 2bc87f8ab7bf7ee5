"""A hostile or careless model folder: each bad file is reported as ``file:line: reason``
and skipped; every other file, and every bundled model, still loads."""

import os
import threading

import pytest

from addon.core import ir, models
from addon.core.model_checks import MAX_NAME_LENGTH
from addon.core.models import MAX_FILE_BYTES, load_models

GOOD = '''id = "{id}"
name = "Good"

[inputs.base]
type = "color"
default = [0.5, 0.5, 0.5]
min = 0.0
max = 1.0

[formula]
per_light = """
radiance = base * max(dot(N, L), 0) * E
"""
'''


def good(model_id="good"):
    return GOOD.replace("{id}", model_id)


def load_one(tmp_path, text, name="bad.toml"):
    """Load a folder holding ``text`` and a good file; return the bad file's error."""
    (tmp_path / "zz_good.toml").write_text(good())
    path = tmp_path / name
    path.write_bytes(text) if isinstance(text, bytes) else path.write_text(text)
    registry = load_models(models.BUNDLED_MODELS, tmp_path)
    assert "good" in registry and "lambert" in registry, registry.errors
    (error,) = registry.errors
    assert error.path.endswith(name)
    return error


def test_a_500_term_sum_loads_and_shades_like_its_closed_form(tmp_path):
    terms = " + ".join("base" for _ in range(500))
    text = good().replace("radiance = base *", f"radiance = ({terms}) / 500 *")
    (tmp_path / "long.toml").write_text(text)
    registry = load_models(tmp_path)
    assert registry.errors == []
    model = registry["good"]
    from addon.core import Light, View, shade_points
    lit = shade_points(model, [[0, 0, 0]], [[0, 0, 1]], [Light("SUN", 1.0, direction=(0, 0, -1))],
                       View())
    assert lit.colors[0] == pytest.approx([0.5, 0.5, 0.5], rel=1e-5)


@pytest.mark.parametrize("formula, message", [
    ("radiance = " + "-" * 5000 + "base * E", "nested too deeply"),  # a deep unary chain
    ("radiance = base * E * " + "max(" * 120 + "1" + ", 0)" * 120, "nested too deeply"),
    ("radiance = " + "(" * 250 + "base" + ")" * 250 + " * E", "syntax error"),  # Python's limit
])
def test_deep_nesting_is_one_error_with_its_line(tmp_path, formula, message):
    text = good("bad").replace("radiance = base * max(dot(N, L), 0) * E", formula)
    error = load_one(tmp_path, text)
    assert message in error.message, error
    assert error.line == 12, error


def test_parentheses_are_not_nesting(tmp_path):
    text = good().replace("radiance = base *", "radiance = " + "(" * 150 + "base" + ")" * 150 + " *")
    (tmp_path / "parens.toml").write_text(text)
    assert load_models(tmp_path).errors == []


def test_too_many_syntax_nodes_is_refused(tmp_path):
    lines = "\n".join(f"t{k} = base * {k}" for k in range(ir.MAX_FORMULA_NODES // 4))
    text = good("bad").replace("radiance = base", lines + "\nradiance = base")
    error = load_one(tmp_path, text)
    assert "too long" in error.message


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no named pipes here")
def test_a_named_pipe_is_skipped_without_blocking(tmp_path):
    os.mkfifo(tmp_path / "pipe.toml")
    (tmp_path / "zz_good.toml").write_text(good())
    result = {}
    worker = threading.Thread(target=lambda: result.update(r=load_models(tmp_path)), daemon=True)
    worker.start()
    worker.join(10)
    assert not worker.is_alive(), "load_models blocked on a named pipe"
    registry = result["r"]
    assert list(registry.models) == ["good"]
    assert "not a regular file" in str(registry.errors[0])


def test_a_folder_named_toml_is_skipped(tmp_path):
    (tmp_path / "dir.toml").mkdir()
    (tmp_path / "zz_good.toml").write_text(good())
    registry = load_models(tmp_path)
    assert list(registry.models) == ["good"]
    assert "not a regular file" in str(registry.errors[0])


def test_a_huge_file_is_refused_before_it_is_read(tmp_path, monkeypatch):
    path = tmp_path / "huge.toml"
    with open(path, "wb") as handle:  # sparse: 50 MB on paper, nothing on disk
        handle.truncate(50 * 1024 * 1024)
    reads = []
    real_open = os.open
    monkeypatch.setattr(os, "open", lambda p, *a, **k: reads.append(p) or real_open(p, *a, **k))
    (tmp_path / "zz_good.toml").write_text(good())
    registry = load_models(tmp_path)
    assert f"at most {MAX_FILE_BYTES}" in str(registry.errors[0])
    assert str(path) not in map(str, reads)
    assert list(registry.models) == ["good"]


def test_a_byte_order_mark_is_accepted(tmp_path):
    (tmp_path / "bom.toml").write_bytes(b"\xef\xbb\xbf" + good().encode())
    registry = load_models(tmp_path)
    assert registry.errors == [] and "good" in registry


def test_text_that_is_not_utf8_is_one_error(tmp_path):
    error = load_one(tmp_path, good("latin").replace("Good", "G\xf6d").encode("latin-1"))
    assert "not UTF-8" in error.message


@pytest.mark.parametrize("edit, line, message", [
    # an input named like a built-in one would replace it
    (("[inputs.base]", "[inputs.falloff]"), 4, "built-in name"),
    (("[inputs.base]", "[inputs.N]"), 4, "lower_case"),
    (("[inputs.base]", "[inputs.name]"), 4, "built-in name"),
    (("[inputs.base]", "[inputs.pi]"), 4, "built-in name"),
    (("[inputs.base]", f"[inputs.{'b' * (MAX_NAME_LENGTH + 1)}]"), 4, "longer than"),
    (('id = "bad"', f'id = "{"x" * (MAX_NAME_LENGTH + 1)}"'), 1, "longer than"),
    # fields that parse as TOML but have the wrong type
    (("max = 1.0", 'max = 1.0\nsoft_max = "abc"'), 4, "soft_max must be a finite number"),
    (("min = 0.0", 'min = "x"'), 4, "min must be a finite number"),
    (("min = 0.0", "min = true"), 4, "min must be a finite number"),
    (("max = 1.0", "max = inf"), 4, "max must be a finite number"),
    (("max = 1.0\n", ""), 4, "needs a finite min and max"),
    (("min = 0.0", "min = 2.0"), 4, "must be less than max"),
    (("max = 1.0", 'max = 1.0\ndescription = {a = 1}'), 4, "description must be a string"),
    (('name = "Good"', 'name = "Good"\nyear = "1970"'), 3, "year must be a whole number"),
    (('name = "Good"', 'name = ["Good"]'), None, "needs a 'name'"),
    (('name = "Good"', 'name = "Good"\nsummary = 3'), 3, "summary must be a string"),
    (('type = "color"', 'type = "enum"\nchoices = [1, 2]'), 4, "takes no min"),
])
def test_badly_typed_or_named_fields_are_one_error(tmp_path, edit, line, message):
    error = load_one(tmp_path, good("bad").replace(*edit))
    assert message in error.message, error
    if line is not None:
        assert error.line == line, error
    assert str(error).startswith(str(tmp_path / "bad.toml"))


def test_enum_choices_must_be_distinct_names(tmp_path):
    text = good("bad").replace("[formula]", '[inputs.style]\ntype = "enum"\ndefault = "a"\n'
                                       'choices = ["a", "a"]\n\n[formula]')
    assert "different choices" in load_one(tmp_path, text).message
