"""A model's fitted inputs as the solver's coordinates: floats and colour channels in one
vector, log(1 + x) where a range spans decades, the bounds, and the starts of a fit."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .models import Model

#: A coordinate whose upper bound is above this (and whose lower bound is 0) is fitted in
#: log(1 + x): a shininess or a specular weight spans decades.
LOG_SCALE_ABOVE = 100.0


@dataclass
class Bounds:
    """Per fitted coordinate: lower, upper (fitted space) and whether it is log(1 + x)."""

    lower: np.ndarray
    upper: np.ndarray
    log: np.ndarray

    @classmethod
    def of(cls, model: Model, free) -> "Bounds":
        lower, upper, log = [], [], []
        for name in free:
            spec = model.inputs[name]
            width = 3 if spec.type == "color" else 1
            logged = spec.min == 0.0 and spec.max > LOG_SCALE_ABOVE
            lo, hi = (math.log1p(spec.min), math.log1p(spec.max)) if logged else (spec.min, spec.max)
            lower += [lo] * width
            upper += [hi] * width
            log += [logged] * width
        return cls(np.array(lower, float), np.array(upper, float), np.array(log, bool))

    def to_model(self, u):
        u = np.asarray(u, float)
        return np.where(self.log, np.expm1(u), u)

    def to_fitted(self, x):
        x = np.asarray(x, float)
        return np.clip(np.where(self.log, np.log1p(np.maximum(x, 0)), x), self.lower, self.upper)


def vector(model: Model, resolved: dict, free) -> np.ndarray:
    """(p,) the values of the inputs ``free`` in one vector: three channels a colour, one
    value a float or int (model coordinates: ``Bounds.to_fitted`` takes them to fitted)."""
    parts = []
    for name in free:
        value = resolved[name]
        parts += list(value) if model.inputs[name].type == "color" else [float(value)]
    return np.array(parts, float)


def unpack(model: Model, x, free) -> dict:
    """``vector``'s inverse: name -> value, a colour a 3-tuple, an int rounded."""
    out, column = {}, 0
    for name in free:
        if model.inputs[name].type == "color":
            out[name] = tuple(float(v) for v in x[column:column + 3])
            column += 3
        else:
            value = float(x[column])
            out[name] = int(round(value)) if model.inputs[name].type == "int" else value
            column += 1
    return out


def starts(model: Model, rule: dict, floats, bounds: Bounds) -> list:
    """The rule, the model's defaults, and the rule's colours with every scalar float at a
    quarter and three quarters of its fitted range (to the soft maximum where there is one)."""
    starts = [vector(model, rule, floats)]
    defaults = model.resolve({})
    starts.append(bounds.to_fitted(vector(model, defaults, floats)))
    starts[0] = bounds.to_fitted(starts[0])
    scalar = np.array([model.inputs[n].type in ("float", "int") for n in floats
                       for _ in range(3 if model.inputs[n].type == "color" else 1)], bool)
    if scalar.any():
        soft = []
        for name in floats:
            spec = model.inputs[name]
            hi = spec.soft_max if spec.soft_max is not None else spec.max
            soft += [hi] * (3 if spec.type == "color" else 1)
        top = bounds.to_fitted(np.array(soft, float))
        for t in (0.25, 0.75):
            x = starts[0].copy()
            x[scalar] = bounds.lower[scalar] + t * (top[scalar] - bounds.lower[scalar])
            starts.append(x)
    unique = []
    for x in starts:
        if not any(np.allclose(x, u) for u in unique):
            unique.append(x)
    return unique
