"""The one list of frequencies: the lists agree with one another, and ``check`` names what
is allowed and what was given."""

import pytest

from addon.core import frequencies as f


def test_the_lists_nest_and_every_frequency_has_a_label():
    assert set(f.SOFTWARE) <= set(f.RENDERED) <= set(f.ALL)
    assert f.RENDERED == ("flat", "gouraud", "phong")  # the sheet's order
    assert set(f.LABELS) == set(f.ALL)
    assert set(f.ATTRIBUTES) == set(f.SOFTWARE)
    assert len(set(f.ATTRIBUTES.values())) == len(f.ATTRIBUTES)


def test_aliases_name_rendered_frequencies_and_never_hide_one():
    assert set(f.ALIASES.values()) <= set(f.RENDERED)
    assert not set(f.ALIASES) & set(f.ALL)
    assert f.ALIASES["pixel"] == f.PHONG and f.ALIASES["face"] == f.FLAT


def test_check_returns_an_allowed_name_and_refuses_others_with_the_list():
    assert f.check("flat_normal") == "flat_normal"
    assert f.check("gouraud", f.SOFTWARE) == "gouraud"
    with pytest.raises(ValueError) as error:
        f.check("smooth")
    assert str(error.value) == \
        "frequency must be one of phong, flat_normal, flat, gouraud; got 'smooth'"
    with pytest.raises(ValueError) as error:
        f.check("phong", f.SOFTWARE)
    assert str(error.value) == "frequency must be one of flat, gouraud; got 'phong'"
