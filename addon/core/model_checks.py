"""What a model file may declare, checked against docs/limits.md: ids and input names, text
fields, numbers and each input's table; a failure is a ValueError saying what is wrong
(``models`` adds the file and the line)."""

from __future__ import annotations

import math
import re

from . import ir, lighting
from .inputs import INPUT_TYPES, Input

#: The built-ins a model's ``per_light`` formula reads (``lighting.PRELUDE`` computes them).
PER_LIGHT_BUILTINS = ("N", "V", "L", "E", "P", "r")
#: ids and input names; Blender refuses class names over 63 characters and the settings
#: class of a model is named SM_PG_params_<id>.
MAX_NAME_LENGTH = 40
MAX_TEXT_LENGTH = 2000  # name, summary, source, notes, descriptions: shown in the UI
MAX_CHOICES = 64
_NAME = re.compile(r"[a-z_][a-z0-9_]*")
#: Names an input may not take: what formulas read already, and what Blender's property
#: groups own (every PropertyGroup has a ``name``).
RESERVED_NAMES = frozenset({*PER_LIGHT_BUILTINS, *lighting.PRELUDE_INPUTS,
                            *lighting.COMMON_INPUTS, *ir.FUNCTIONS, "pi", "radiance",
                            "name", "rna_type", "True", "False"})
#: A model file's top-level text fields.
TEXT_KEYS = ("name", "summary", "source", "notes")
#: The fields an ``[inputs.<name>]`` table may have.
INPUT_FIELDS = frozenset({"type", "default", "description", "min", "max", "soft_max",
                          "choices"})


def check_name(name, what: str = "name") -> None:
    """ValueError unless ``name`` is a usable id or input name (see MAX_NAME_LENGTH)."""
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        raise ValueError(f"{what} {name!r} must be lower_case_with_underscores (a-z, 0-9, _)")
    if len(name) > MAX_NAME_LENGTH:
        raise ValueError(f"{what} '{name[:MAX_NAME_LENGTH]}...' is longer than "
                         f"{MAX_NAME_LENGTH} characters")


def finite_number(value, what: str) -> float:
    """A finite number from a TOML value (not a bool, not a string)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{what} must be a finite number; got {value!r}")
    return float(value)


def checked_text(value, what: str) -> str:
    """``value`` if it is a string of at most MAX_TEXT_LENGTH characters."""
    if not isinstance(value, str):
        raise ValueError(f"{what} must be a string; got {value!r}")
    if len(value) > MAX_TEXT_LENGTH:
        raise ValueError(f"{what} is longer than {MAX_TEXT_LENGTH} characters")
    return value


def check_year(value, what: str) -> None:
    """ValueError unless ``value`` is a whole number (not a bool)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"{what} must be a whole number; got {value!r}")


def input_from_table(name: str, table) -> Input:
    """The Input an ``[inputs.<name>]`` table declares, its default validated."""
    check_name(name, "the input name")
    if name in RESERVED_NAMES:
        raise ValueError("is a built-in name (formulas read it already, or every model has "
                         "it): choose another")
    if not isinstance(table, dict):
        raise ValueError("must be a table with type and default")
    extra = sorted(set(table) - INPUT_FIELDS)
    if extra:
        raise ValueError(f"unknown field {', '.join(extra)} "
                         f"(fields: {', '.join(sorted(INPUT_FIELDS))})")
    type_ = table.get("type")
    if type_ not in INPUT_TYPES:
        raise ValueError(f"type must be one of {', '.join(INPUT_TYPES)}; got {type_!r}")
    if "default" not in table:
        raise ValueError("has no default")
    try:
        spec = _declared(name, type_, table)
        default = spec.validate(table["default"])
    except TypeError as exc:
        raise ValueError(str(exc)) from None
    return Input(**{**spec.__dict__, "default": default})


def _declared(name: str, type_: str, table: dict) -> Input:
    """The Input of a table whose type is known, without its default: range and choices."""
    ranged = type_ in ("float", "int", "color")
    if ranged and not ("min" in table and "max" in table):
        raise ValueError("needs a finite min and max (the values the model accepts)")
    if not ranged and {"min", "max", "soft_max"} & set(table):
        raise ValueError(f"a {type_} takes no min, max or soft_max")
    low = finite_number(table["min"], "min") if ranged else -math.inf
    high = finite_number(table["max"], "max") if ranged else math.inf
    if not low < high:
        raise ValueError(f"min {low} must be less than max {high}")
    soft_max = None
    if "soft_max" in table:
        soft_max = finite_number(table["soft_max"], "soft_max")
        if not low <= soft_max <= high:
            raise ValueError(f"soft_max {soft_max} must be within [{low}, {high}]")
    choices = table.get("choices", ())
    if type_ == "enum":
        if (not isinstance(choices, list) or not choices or len(choices) > MAX_CHOICES
                or len(set(choices)) != len(choices)):
            raise ValueError(f"an enum needs a list of 1 to {MAX_CHOICES} different choices")
        for choice in choices:
            check_name(choice, "the choice")
    elif "choices" in table:
        raise ValueError(f"a {type_} takes no choices")
    return Input(name=name, type=type_, default=None,
                 description=checked_text(table.get("description", ""), "description"),
                 min=low, max=high, soft_max=soft_max, choices=tuple(choices))
