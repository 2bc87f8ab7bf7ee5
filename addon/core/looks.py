"""Looks: a model bound to its parameters, and a user's material as a model's starting
parameters.

``Look(model, params)``: the model plus its resolved, validated parameters (every input, the
defaults filled in), made once where the parameters come in (the software pass, the
rasterizer, the comparison's cells) and passed instead of ``(model, params)`` to every
``shade_*``. Frozen and hashable: equal looks (same model formula, same values) are one
cache key for compiled programs and for the pass's unchanged-object check.

A material's look is a dict: ``base_color`` (3 floats), ``roughness`` r in [0, 1], ``ior``
(or None: keep the model's), ``specular`` (Principled's Specular IOR Level, default 0.5, or
None) and ``specular_tint`` (3 floats, or None). ``params_from_look`` is the one mapping
from a Principled BSDF to every model's inputs (Apply and the comparison sheet both use it).

By input name, for every model:
    diffuse     Base Color (clamped to [0, 1])
    shininess   the Beckmann-matched Blinn-Phong exponent 2/alpha^2 - 2, alpha = r^2
                (Walter et al. 2007); a quarter of that for Phong's mirror lobe
    roughness   Beckmann m = alpha = r^2 (Cook-Torrance)
    ior         IOR
Blender Internal (``blender_internal``), by its 2.79 names instead:
    diffuse_color = Base Color and diffuse_intensity = 1 (so the albedo is the Base Color,
    as for Lambert); specular_intensity = Specular IOR Level (0.5, 2.79's default too);
    specular_color = Specular Tint; specular_hardness = the Blinn-Phong exponent above,
    rounded and clamped to 1-511 (spec() is a power of n.h: the same lobe, r = 0.5 gives
    30); specular_slope (WardIso's RMS slope) = alpha, clamped to 0.4; specular_ior = IOR,
    clamped to 1-10. Its Oren-Nayar ``roughness`` (an angle) is left at its default.
Every value is clamped into the input's range.
"""

from __future__ import annotations

DEFAULT_LOOK = {"base_color": (0.8, 0.8, 0.8), "roughness": 0.5, "ior": 1.45,
                "specular": 0.5, "specular_tint": (1.0, 1.0, 1.0)}
MAX_SHININESS = 1000.0


class Look:
    """A model and its resolved parameters (see the module docstring).

    model: a ``models.Model``. params: ((name, value), ...) for every input in the model
    file's order, each value in ``Input.validate``'s canonical form (float, bool, str or a
    3-tuple of floats). Made by ``Look(model, params)``, which validates (``Model.resolve``:
    ValueError or TypeError for an unknown name or a bad value); immutable after.

    Equality and hash: the model's id, file, formula (its interned Exprs) and the values;
    a model reloaded from an unchanged file gives an equal look.
    """

    __slots__ = ("model", "params", "_key", "_hash", "_bindings")

    def __init__(self, model, params: dict | None = None):
        resolved = model.resolve(params)
        set_ = object.__setattr__
        set_(self, "model", model)
        set_(self, "params", tuple(resolved.items()))
        set_(self, "_key", (model.id, model.path, model.radiance, model.ambient, self.params))
        set_(self, "_hash", hash(self._key))
        set_(self, "_bindings", None)

    def __setattr__(self, name, value):
        raise AttributeError("a Look is immutable: make a new one (Look.replace)")

    def __eq__(self, other):
        return self is other or (isinstance(other, Look) and self._hash == other._hash
                                 and self._key == other._key)

    def __hash__(self):
        return self._hash

    def __repr__(self):
        return f"Look({self.model.id!r}, {dict(self.params)!r})"

    @property
    def resolved(self) -> dict:
        """{name: value} of every input (a new dict each time)."""
        return dict(self.params)

    def bindings(self) -> dict:
        """IR input name -> constant (``Model.bindings``), computed once."""
        if self._bindings is None:
            object.__setattr__(self, "_bindings", self.model.bindings(self.resolved))
        return dict(self._bindings)

    def replace(self, params: dict) -> "Look":
        """The look with some values changed (validated)."""
        return Look(self.model, {**self.resolved, **params})


def bind(model_or_look, params: dict | None = None) -> Look:
    """The Look of a model and its parameters (validated here), or a Look as it is (then
    ``params`` must be empty: they are bound already). What the public ``shade_*`` entry
    points call, so they accept both."""
    if isinstance(model_or_look, Look):
        if params:
            raise ValueError("the parameters are bound in the look already; pass the look "
                             "alone, or the model with its parameters")
        return model_or_look
    return Look(model_or_look, params)


def _within(model, name: str, value):
    spec = model.inputs[name]
    if spec.type == "color":
        return tuple(min(max(float(c), spec.min), spec.max) for c in value)
    value = min(max(value, spec.min), spec.max)
    return int(round(value)) if spec.type == "int" else float(value)


def blinn_phong_exponent(roughness: float) -> float:
    """2/alpha^2 - 2 with alpha = r^2 (at least 1e-3), capped at MAX_SHININESS."""
    alpha = max(roughness * roughness, 1e-3)
    return min(max(2.0 / (alpha * alpha) - 2.0, 0.0), MAX_SHININESS)


def params_from_look(model, look: dict) -> dict:
    """The parameters of ``model`` that ``look`` gives (see the module docstring)."""
    if model.id == "blender_internal":
        return _blender_internal(model, look)
    found = {}
    alpha = max(look["roughness"] ** 2, 1e-3)
    if "diffuse" in model.inputs:
        found["diffuse"] = _within(model, "diffuse", look["base_color"])
    if "shininess" in model.inputs:
        shininess = blinn_phong_exponent(look["roughness"])
        if model.id == "phong":
            shininess /= 4.0  # the mirror lobe is about four times as wide as the half-vector one
        found["shininess"] = _within(model, "shininess", shininess)
    if "roughness" in model.inputs:
        found["roughness"] = _within(model, "roughness", alpha)
    if "ior" in model.inputs and look.get("ior") is not None:
        found["ior"] = _within(model, "ior", look["ior"])
    return found


def _blender_internal(model, look: dict) -> dict:
    found = {"diffuse_color": _within(model, "diffuse_color", look["base_color"]),
             "diffuse_intensity": 1.0,
             "specular_hardness": _within(model, "specular_hardness",
                                          blinn_phong_exponent(look["roughness"])),
             "specular_slope": _within(model, "specular_slope",
                                       max(look["roughness"] ** 2, 1e-3))}
    if look.get("specular") is not None:
        found["specular_intensity"] = _within(model, "specular_intensity", look["specular"])
    if look.get("specular_tint") is not None:
        found["specular_color"] = _within(model, "specular_color", look["specular_tint"])
    if look.get("ior") is not None:
        found["specular_ior"] = _within(model, "specular_ior", look["ior"])
    return found
