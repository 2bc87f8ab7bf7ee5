"""A model's declared parameter: its type, default, range and how the IR sees its value."""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import ir

INPUT_TYPES = {"color": ir.COLOR, "float": ir.SCALAR, "int": ir.SCALAR, "bool": ir.SCALAR,
               "enum": ir.SCALAR, "colorband": ir.COLORBAND}


@dataclass(frozen=True)
class Input:
    """One declared parameter of a model.

    type: 'color' (3 floats), 'float', 'int' (a whole number, e.g. Blender Internal's
    hardness), 'bool', 'enum' (one of ``choices``) or 'colorband' (Blender's ColorRamp:
    1 to 32 stops ``[(position, (r, g, b, a)), ...]``, positions and channels within
    [0, 1]; held sorted by position, stops at equal positions in the order given, as
    2.79's band is sorted before use).
    min/max bound numbers and every channel of a color; ``soft_max`` is the UI's slider end.
    """

    name: str
    type: str
    default: object
    description: str = ""
    min: float = -math.inf
    max: float = math.inf
    soft_max: float | None = None
    choices: tuple = ()

    @property
    def ir_type(self) -> str:
        return INPUT_TYPES[self.type]

    def validate(self, value):
        """The canonical form of ``value`` (float, bool, str or 3-tuple); ValueError if bad."""
        if self.type == "enum":
            if value not in self.choices:
                raise ValueError(f"'{self.name}' must be one of {', '.join(self.choices)}; "
                                 f"got {value!r}")
            return value
        if self.type == "colorband":
            return self._colorband(value)
        if self.type == "bool":
            if not isinstance(value, (bool, int)) or value not in (0, 1):
                raise ValueError(f"'{self.name}' must be true or false; got {value!r}")
            return bool(value)
        if self.type == "color":
            try:
                channels = tuple(float(v) for v in value)
            except (TypeError, ValueError):
                channels = ()
            if len(channels) != 3:
                raise ValueError(f"'{self.name}' must be three numbers (linear RGB); "
                                 f"got {value!r}")
            for c in channels:
                self._check_range(c)
            return channels
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"'{self.name}' must be a number; got {value!r}")
        if self.type == "int":
            if not (math.isfinite(value) and value == int(value)):
                raise ValueError(f"'{self.name}' must be a whole number; got {value!r}")
            self._check_range(float(value))
            return int(value)
        self._check_range(float(value))
        return float(value)

    def _colorband(self, value) -> tuple:
        """The canonical band: a tuple of (position, (r, g, b, a)), sorted by position."""
        problem = (f"'{self.name}' must be 1 to {ir.MAX_COLORBAND_STOPS} stops "
                   "[position, [r, g, b, a]], each number within [0, 1]")
        shown = repr(value)
        shown = shown if len(shown) <= 120 else shown[:117] + "..."  # (one line, however long)
        try:
            stops = [(float(position), tuple(float(c) for c in rgba)) for position, rgba in value]
        except (TypeError, ValueError):
            raise ValueError(f"{problem}; got {shown}") from None
        if not 1 <= len(stops) <= ir.MAX_COLORBAND_STOPS:
            raise ValueError(f"{problem}; got {len(stops)} stops")
        for position, rgba in stops:
            if len(rgba) != 4 or not all(0.0 <= v <= 1.0 for v in (position, *rgba)):
                raise ValueError(f"{problem}; got {shown}")
        return tuple(sorted(stops, key=lambda stop: stop[0]))  # stable: ties keep their order

    def _check_range(self, x: float) -> None:
        if not (self.min <= x <= self.max):  # also rejects NaN
            raise ValueError(f"'{self.name}' must be within [{self.min}, {self.max}]; got {x}")

    def binding(self, value):
        """The value the IR sees: enum -> index, bool -> 0/1."""
        if self.type == "enum":
            return float(self.choices.index(value))
        if self.type == "color":
            return tuple(value)
        if self.type == "colorband":  # the IR's constant band: (position, r, g, b, a) each
            return tuple((position, *rgba) for position, rgba in value)
        return float(value)
