"""Lobe curves: each model's reflected radiance over the plane of incidence, for the polar
plot (``core.plots``) and the explorer.

    lobe_curves(models, incidence)             {label: (angles, values)} for a sun at that
                                               incidence, evaluated by the software pass
    lobe_orthographic(model, params, i, a)     one value the direct way (for tests)
"""

from __future__ import annotations

import math

import numpy as np

from .lighting import Light, View
from .shading import shade_points

#: Rec. 709 luminance weights (linear RGB): a lobe's value is its radiance's luminance.
LUMINANCE = np.array([0.2126, 0.7152, 0.0722])

#: The polar plot's directions: outgoing angles from the normal, in degrees (both sides).
LOBE_ANGLES = np.linspace(-89.0, 89.0, 179)


def sun_from_incidence(incidence_degrees: float, power: float = 1.0) -> Light:
    """A sun of irradiance ``power`` arriving at angle ``incidence`` from +Z, from the -X
    side of the plane of incidence (the XZ plane), so the mirror lobe leans towards +X."""
    t = math.radians(incidence_degrees)
    return Light("SUN", power, direction=(math.sin(t), 0.0, -math.cos(t)), name="probe sun")


def lobe_curves(models, incidence_degrees: float = 45.0, angles=LOBE_ANGLES) -> dict:
    """Each model's lobe over the plane of incidence: {label: (angles (k,), values (k,))}.

    ``models``: {label: (Model, params)}. The surface is a point at the origin with normal
    +Z, lit by a sun of irradiance 1 W/m^2 (perpendicular) at ``incidence_degrees``; each
    value is the luminance of the reflected radiance towards V = (sin a, 0, cos a) for the
    outgoing angle a, i.e. f_r(L, V) cos(incidence) for a BRDF model.

    Seen by an orthographic viewer from each direction V in turn. Because a sun and a
    constant normal make the result depend on V alone, all directions are evaluated in one
    call: a perspective viewer at the origin looking at points P = -V on the unit circle
    sees each with exactly V (tested against the orthographic view per direction).
    """
    a = np.radians(np.asarray(angles, np.float64))
    directions = np.stack([np.sin(a), np.zeros_like(a), np.cos(a)], 1)
    normals = np.tile([0.0, 0.0, 1.0], (len(a), 1))
    sun = sun_from_incidence(incidence_degrees)
    curves = {}
    for label, (model, params) in models.items():
        result = shade_points(model, -directions, normals, [sun], View(position=(0.0, 0.0, 0.0)),
                              params, dtype=np.float64)
        curves[label] = (np.asarray(angles, np.float64), result.colors @ LUMINANCE)
    return curves


def lobe_orthographic(model, params, incidence_degrees: float, angle_degrees: float) -> float:
    """One value of lobe_curves the direct way: an orthographic view along -V (for tests)."""
    a = math.radians(angle_degrees)
    v = (math.sin(a), 0.0, math.cos(a))
    view = View(position=v, direction=tuple(-c for c in v), orthographic=True)
    result = shade_points(model, [[0.0, 0.0, 0.0]], [[0.0, 0.0, 1.0]],
                          [sun_from_incidence(incidence_degrees)], view, params, dtype=np.float64)
    return float(result.colors[0] @ LUMINANCE)
