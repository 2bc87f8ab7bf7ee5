"""A user's material as a *look*, and a look as a model's starting parameters: the one
mapping from a Principled BSDF to every model's inputs (Apply and the comparison sheet both
use it).

A look is a dict: ``base_color`` (3 floats), ``roughness`` r in [0, 1], ``ior`` (or None:
keep the model's), ``specular`` (Principled's Specular IOR Level, default 0.5, or None) and
``specular_tint`` (3 floats, or None).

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
