"""The checks on what a model file declares, each on its own: names, numbers, texts, years
and input tables, with the exact message each refusal gives (``models`` adds the file and
line: test_hostile_models.py)."""

import math

import pytest

from addon.core.inputs import Input
from addon.core.model_checks import (INPUT_FIELDS, MAX_CHOICES, MAX_NAME_LENGTH,
                                     MAX_TEXT_LENGTH, RESERVED_NAMES, check_name, check_year,
                                     checked_text, finite_number, input_from_table)


def refusal(check, *args) -> str:
    with pytest.raises(ValueError) as error:
        check(*args)
    return str(error.value)


def test_names_are_lower_case_with_underscores_and_short():
    for good in ("a", "_x", "blinn_phong", "k2", "x" * MAX_NAME_LENGTH):
        check_name(good)
    assert refusal(check_name, "Phong", "id") == \
        "id 'Phong' must be lower_case_with_underscores (a-z, 0-9, _)"
    assert refusal(check_name, "2x") == \
        "name '2x' must be lower_case_with_underscores (a-z, 0-9, _)"
    assert refusal(check_name, 5, "the choice") == \
        "the choice 5 must be lower_case_with_underscores (a-z, 0-9, _)"
    assert refusal(check_name, "x" * (MAX_NAME_LENGTH + 1)) == \
        f"name '{'x' * MAX_NAME_LENGTH}...' is longer than {MAX_NAME_LENGTH} characters"


def test_reserved_names_hold_the_built_ins_and_blenders_own():
    assert {"N", "L", "V", "E", "P", "r", "pi", "radiance", "name", "rna_type"} <= RESERVED_NAMES
    assert "diffuse" not in RESERVED_NAMES


def test_numbers_are_finite_and_not_bools_or_strings():
    assert finite_number(3, "min") == 3.0 and type(finite_number(3, "min")) is float
    for bad in (True, "1", math.inf, math.nan, None):
        assert refusal(finite_number, bad, "max") == f"max must be a finite number; got {bad!r}"


def test_texts_are_strings_of_bounded_length_and_years_whole_numbers():
    assert checked_text("x" * MAX_TEXT_LENGTH, "summary") == "x" * MAX_TEXT_LENGTH
    assert refusal(checked_text, 3, "notes") == "notes must be a string; got 3"
    assert refusal(checked_text, "x" * (MAX_TEXT_LENGTH + 1), "source") == \
        f"source is longer than {MAX_TEXT_LENGTH} characters"
    check_year(1975, "year")
    assert refusal(check_year, 1975.0, "year") == "year must be a whole number; got 1975.0"
    assert refusal(check_year, True, "year") == "year must be a whole number; got True"


def test_an_input_table_becomes_its_input():
    spec = input_from_table("shininess", {"type": "float", "default": 20, "min": 1,
                                          "max": 1000, "soft_max": 200,
                                          "description": "Phong's n"})
    assert spec == Input(name="shininess", type="float", default=20.0, description="Phong's n",
                         min=1.0, max=1000.0, soft_max=200.0)
    mode = input_from_table("mode", {"type": "enum", "default": "b", "choices": ["a", "b"]})
    assert (mode.default, mode.choices, mode.min, mode.max) == ("b", ("a", "b"), -math.inf,
                                                                math.inf)
    colour = input_from_table("tint", {"type": "color", "default": [1, 0, 0], "min": 0, "max": 1})
    assert colour.default == (1.0, 0.0, 0.0)


FLOAT = {"type": "float", "default": 0.5, "min": 0.0, "max": 1.0}


@pytest.mark.parametrize("name, table, message", [
    ("Bad", FLOAT, "the input name 'Bad' must be lower_case_with_underscores (a-z, 0-9, _)"),
    ("radiance", FLOAT, "is a built-in name (formulas read it already, or every model has "
                        "it): choose another"),
    ("x", 1.0, "must be a table with type and default"),
    ("x", {**FLOAT, "step": 1}, f"unknown field step (fields: {', '.join(sorted(INPUT_FIELDS))})"),
    ("x", {**FLOAT, "type": "vector"},
     "type must be one of color, float, int, bool, enum, colorband; got 'vector'"),
    ("x", {"type": "float", "min": 0.0, "max": 1.0}, "has no default"),
    ("x", {"type": "float", "default": 0.5, "min": 0.0},
     "needs a finite min and max (the values the model accepts)"),
    ("x", {"type": "bool", "default": True, "max": 1}, "a bool takes no min, max or soft_max"),
    ("x", {**FLOAT, "min": 1.0}, "min 1.0 must be less than max 1.0"),
    ("x", {**FLOAT, "min": "0"}, "min must be a finite number; got '0'"),
    ("x", {**FLOAT, "soft_max": 2.0}, "soft_max 2.0 must be within [0.0, 1.0]"),
    ("x", {"type": "enum", "default": "a", "choices": []},
     f"an enum needs a list of 1 to {MAX_CHOICES} different choices"),
    ("x", {"type": "enum", "default": "a", "choices": ["a", "a"]},
     f"an enum needs a list of 1 to {MAX_CHOICES} different choices"),
    ("x", {"type": "enum", "default": "a", "choices": ["a", "B"]},
     "the choice 'B' must be lower_case_with_underscores (a-z, 0-9, _)"),
    ("x", {"type": "enum", "default": "a", "choices": [{"a": 1}]}, "unhashable type: 'dict'"),
    ("x", {**FLOAT, "choices": ["a"]}, "a float takes no choices"),
    ("x", {**FLOAT, "default": 5.0}, "'x' must be within [0.0, 1.0]; got 5.0"),
    ("x", {**FLOAT, "description": 7}, "description must be a string; got 7"),
    ("n", {"type": "int", "default": 1.5, "min": 0, "max": 5}, "'n' must be a whole number; got 1.5"),
])
def test_a_bad_input_table_says_what_is_wrong(name, table, message):
    assert refusal(input_from_table, name, table) == message
