"""Lights and the view, and the prelude every model's formula runs after.

The prelude is IR text too, so the node backend emits the same light handling as the
numpy pass. It uses homogeneous vectors, as OpenGL does: a point light's ``light_vector``
is its position with ``light_w = 1``; a sun's is the unit direction *towards* it with
``light_w = 0``. The view works the same way (perspective: the camera position, w = 1;
orthographic: the unit vector towards the camera, w = 0). So one formula, with no branch,
serves every light type, and a sun or an orthographic camera folds to constants.

Units (measured in Cycles, see docs/blender-notes.md):
  point, spot   radiant intensity I = P / (4 pi) W/sr times the color; Blender's spot is a
                point light masked by its cone (smoothstep of the cone blend, as Cycles does)
  area          approximated by a one-sided point at its centre with intensity
                I = P / pi along its normal, falling off as the cosine (a Lambertian emitter)
  sun           irradiance S W/m^2 along its direction, no falloff
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import ir
from .inputs import Input

LIGHT_KINDS = ("POINT", "SUN", "SPOT", "AREA")

PRELUDE_TEXT = '''
N = normalize(normal)
V = normalize(view_vector - view_w * P)
to_light = light_vector - light_w * P
r = length(to_light)
L = to_light * (1 / r)
is_sun = light_w == 0
falloff_c = falloff_constant if falloff == "opengl" else (1 if falloff == "none" else 0)
falloff_l = falloff_linear if falloff == "opengl" else (1 if falloff == "inverse" else 0)
falloff_q = falloff_quadratic if falloff == "opengl" else (1 if falloff == "inverse_square" else 0)
polynomial = 1 / (falloff_c + falloff_l * r + falloff_q * r * r)
lamp_linear = falloff_distance / (falloff_distance + r)
lamp_square = falloff_distance / (falloff_distance + r * r)
distance_falloff = lamp_linear if falloff == "bi_inverse_linear" else (lamp_square if falloff == "bi_inverse_square" else polynomial)
attenuation = 1 if is_sun else distance_falloff
cone = smoothstep(0, 1, (dot(-L, spot_direction) - spot_cos_half_angle) * spot_smooth)
lobe = max(dot(-L, spot_direction), 0)
emission = cone if light_is_spot else (lobe if light_is_area else 1)
E = light_color * (attenuation * emission)
'''

#: The prelude's inputs: P and normal vary per point; the rest are per light or per view.
#: (It also reads the falloff inputs every model has, COMMON_INPUTS.)
PRELUDE_INPUTS = {
    "P": ir.VECTOR, "normal": ir.VECTOR,
    "view_vector": ir.VECTOR, "view_w": ir.SCALAR,
    "light_vector": ir.VECTOR, "light_w": ir.SCALAR, "light_color": ir.COLOR,
    "spot_direction": ir.VECTOR, "spot_cos_half_angle": ir.SCALAR, "spot_smooth": ir.SCALAR,
    "light_is_spot": ir.SCALAR, "light_is_area": ir.SCALAR,
}

def builtin(name: str) -> ir.Expr:
    """A name model formulas may read: a prelude result (N, V, L, E, r) or an input (P)."""
    names = prelude().names
    return names[name] if name in names else ir.inp(name, PRELUDE_INPUTS[name])


#: How light dims with the distance r (the prelude's ``attenuation``; a sun never does):
#:   inverse_square     1 / r^2 (physical)          inverse   1 / r (Wylie et al. 1967)
#:   none               1 (Blender Internal's Constant)
#:   opengl             1 / (c + l r + q r^2), OpenGL 1.x's three coefficients
#:   bi_inverse_linear  d0 / (d0 + r)    Blender Internal's Inverse Linear and Inverse Square
#:   bi_inverse_square  d0 / (d0 + r^2)  (2.79 lamp_get_visibility), d0 = falloff_distance
FALLOFFS = ("inverse_square", "inverse", "none", "opengl", "bi_inverse_linear",
            "bi_inverse_square")

#: An infinitely sharp cone edge (blend 0) as a finite slope, so no 0 * inf appears.
SHARP_CONE_SLOPE = 1e30

#: Radiant intensity per watt by light kind (irradiance per unit of Strength for a sun):
#: I = P / (4 pi), P / pi, S (see the module docstring).
INTENSITY_PER_UNIT = {"POINT": 1 / (4 * math.pi), "SPOT": 1 / (4 * math.pi),
                      "AREA": 1 / math.pi, "SUN": 1.0}

#: A Blender light's settings as the prelude's per-light inputs, for every backend:
#: ``light_bindings`` folds it with the light's values, and the node rigs emit it fed by
#: drivers on the light (so a light edited in Blender is followed without Python).
#: ``max(width, ...)`` keeps the unused branch's division finite for blend 0.
LIGHT_SETTINGS_TEXT = f'''
light_color = color * (energy * intensity_per_unit)
spot_cos_half_angle = cos(clamp(spot_size, 0, pi) / 2)
blend_width = (1 - spot_cos_half_angle) * clamp(spot_blend, 0, 1)
spot_smooth = 1 / max(blend_width, 1e-30) if blend_width > 0 else {SHARP_CONE_SLOPE!r}
'''
#: The settings the formula reads (fed by drivers in the rigs), and what it gives.
LIGHT_SETTINGS_INPUTS = {"energy": ir.SCALAR, "color": ir.COLOR, "intensity_per_unit": ir.SCALAR,
                         "spot_size": ir.SCALAR, "spot_blend": ir.SCALAR}
LIGHT_SETTINGS_OUTPUTS = ("light_color", "spot_cos_half_angle", "spot_smooth")

_prelude: ir.Formula | None = None
_light_settings: ir.Formula | None = None


def light_settings() -> ir.Formula:
    """LIGHT_SETTINGS_TEXT parsed (once)."""
    global _light_settings
    if _light_settings is None:
        scope = {name: ir.inp(name, t) for name, t in LIGHT_SETTINGS_INPUTS.items()}
        _light_settings = ir.FormulaParser(scope, {}, source="lighting.LIGHT_SETTINGS").parse(
            LIGHT_SETTINGS_TEXT)
    return _light_settings


def prelude() -> ir.Formula:
    global _prelude
    if _prelude is None:
        scope = {name: ir.inp(name, t) for name, t in PRELUDE_INPUTS.items()}
        scope.update({name: ir.inp(name, spec.ir_type) for name, spec in COMMON_INPUTS.items()})
        enums = {"falloff": list(FALLOFFS)}
        _prelude = ir.FormulaParser(scope, enums, source="lighting.PRELUDE").parse(PRELUDE_TEXT)
    return _prelude


#: Inputs every model has (the falloff), added to each model's own.
COMMON_INPUTS = {
    "falloff": Input("falloff", "enum", "inverse_square", choices=FALLOFFS,
                     description="How light dims with distance r: inverse_square (1/r^2, "
                                 "physical), inverse (1/r, Wylie 1967), none (constant), "
                                 "opengl (1/(constant + linear r + quadratic r^2)), or "
                                 "Blender Internal's bi_inverse_linear (d0/(d0 + r)) and "
                                 "bi_inverse_square (d0/(d0 + r^2))"),
    "falloff_constant": Input("falloff_constant", "float", 1.0, min=0.0, max=1e6,
                              soft_max=10.0,
                              description="opengl falloff: constant coefficient"),
    "falloff_linear": Input("falloff_linear", "float", 0.0, min=0.0, max=1e6, soft_max=10.0,
                            description="opengl falloff: linear coefficient (per metre)"),
    "falloff_quadratic": Input("falloff_quadratic", "float", 1.0, min=0.0, max=1e6, soft_max=10.0,
                               description="opengl falloff: quadratic coefficient (per m^2)"),
    "falloff_distance": Input("falloff_distance", "float", 25.0, min=0.0, max=1e6,
                              soft_max=100.0,
                              description="Blender Internal falloffs: the lamp's Distance d0 "
                                          "(metres), where the light is at half strength"),
}


@dataclass(frozen=True)
class Light:
    """A light in world space.

    kind: one of LIGHT_KINDS. power: watts (POINT, SPOT, AREA) or irradiance in W/m^2
    (SUN: Blender's Strength). direction: the way the light points (sun rays, spot axis,
    area normal). spot_size: full cone angle in radians; spot_blend in [0, 1] (Blender's).
    Shadows are cast from the light's centre, for every kind (area lights too).
    """

    kind: str
    power: float
    color: tuple = (1.0, 1.0, 1.0)
    position: tuple = (0.0, 0.0, 0.0)
    direction: tuple = (0.0, 0.0, -1.0)
    spot_size: float = math.radians(45.0)
    spot_blend: float = 0.15
    name: str = ""
    #: whether shadow rays are traced for this light (Blender's ``use_shadow``); only the
    #: shadow machinery reads it (core/shadows.py), never the formula
    casts_shadow: bool = True

    def __post_init__(self):
        if self.kind not in LIGHT_KINDS:
            raise ValueError(f"light kind must be one of {', '.join(LIGHT_KINDS)}; got {self.kind!r}")

    @property
    def intensity(self) -> float:
        """Radiant intensity in W/sr (irradiance for a sun)."""
        return float(self.power) * INTENSITY_PER_UNIT[self.kind]

    @property
    def contributes(self) -> bool:
        """False for a light that adds nothing anywhere (no power, or black)."""
        return self.intensity > 0 and max(self.color) > 0 and math.isfinite(self.intensity)


@dataclass(frozen=True)
class View:
    """Where the viewer is: ``position`` for a perspective camera, or for an orthographic
    one the ``direction`` it looks along (the view vector is then the constant -direction)."""

    position: tuple = (0.0, 0.0, 10.0)
    direction: tuple = (0.0, 0.0, -1.0)
    orthographic: bool = False


def _unit(v) -> tuple:
    length = math.sqrt(sum(float(c) * float(c) for c in v))
    return tuple(float(c) / length for c in v) if length > 0 else (0.0, 0.0, 0.0)


def view_bindings(view: View) -> dict:
    if view.orthographic:
        return {"view_vector": tuple(-c for c in _unit(view.direction)), "view_w": 0.0}
    return {"view_vector": tuple(float(c) for c in view.position), "view_w": 1.0}


#: The prelude's inputs that place a light or the viewer in space (the rest describe it):
#: the numpy pass keeps them as run-time uniforms, so a moved light or a light brought into
#: an object's own space runs the same compiled program.
LIGHT_PLACEMENT = ("light_vector", "spot_direction")
VIEW_PLACEMENT = ("view_vector",)


def light_placement(light: Light) -> dict:
    """The light's LIGHT_PLACEMENT inputs: its position (towards the light for a sun) and
    its unit axis."""
    axis = _unit(light.direction)
    if light.kind == "SUN":
        return {"light_vector": tuple(-c for c in axis), "spot_direction": axis}
    return {"light_vector": tuple(float(c) for c in light.position), "spot_direction": axis}


def light_bindings(light: Light) -> dict:
    """The prelude's per-light inputs (the falloff is the model's: its falloff inputs)."""
    placement = light_placement(light)
    w = 0.0 if light.kind == "SUN" else 1.0
    settings = {"energy": ir.const(light.power),
                "color": ir.const(tuple(light.color)[:3], ir.COLOR),
                "intensity_per_unit": ir.const(INTENSITY_PER_UNIT[light.kind]),
                "spot_size": ir.const(light.spot_size), "spot_blend": ir.const(light.spot_blend)}
    names = light_settings().names
    folded = ir.replace_inputs([names[n] for n in LIGHT_SETTINGS_OUTPUTS], settings)
    light_color, cos_half, smooth = (e.value for e in folded)
    return {
        **placement, "light_w": w, "light_color": light_color,
        "spot_cos_half_angle": cos_half, "spot_smooth": smooth,
        "light_is_spot": 1.0 if light.kind == "SPOT" else 0.0,
        "light_is_area": 1.0 if light.kind == "AREA" else 0.0,
    }
