"""A model as a function of directions: one light's radiance given N, L, V and E, the BRDF
it implies, its directional albedo and its reciprocity (the numbers of docs/explorer.md).

The models are written as *radiance*: ``radiance`` is what one light adds, given the unit
normal N, the unit vectors towards the light (L) and the viewer (V), and E, the light's
irradiance on a surface facing it. The surface's irradiance is E cos(theta_i), so the BRDF
the formula implies is

    f(L, V) = radiance / (E cos theta_i),        cos theta_i = N . L

which for the seed's unnormalized lobes (k_s max(0, .)^p, no cos theta_i) grows as
1 / cos theta_i: what the albedo table shows, not hides.

Directional albedo, the white-furnace test of pbrt and Mitsuba:

    rho(theta_i) = integral over the hemisphere of f(L, V) cos theta_o d omega_o

by a product rule: Gauss-Legendre in mu = cos theta_o on [0, 1] and the trapezoid rule in
phi (spectrally accurate for a periodic integrand). With n_mu and n_phi nodes it is exact
for integrands that are polynomials of degree <= 2 n_mu - 1 in mu times trigonometric
polynomials of degree < n_phi in phi: Lambert (f constant, integrand mu) exactly, the
normalized Phong lobe at normal incidence (mu^(p+1)) exactly for p + 1 <= 2 n_mu - 1.
For other lobes the error is estimated by the same rule with twice the nodes both ways
(``albedo_error``).

Shapes: directions are (n, 3) float64 arrays; colors (n, 3) float64 linear RGB.
"""

from __future__ import annotations

import math

import numpy as np

from . import ir, lighting, models
from .looks import Look
from .models import Model
from .program import Lowering, Program

#: The explorer's free inputs, in this order: vectors N, L, V and the color E.
DIRECTION_INPUTS = {"N": ir.VECTOR, "L": ir.VECTOR, "V": ir.VECTOR, "E": ir.COLOR}

#: Angles of incidence (degrees) of the albedo curves and table: up to 85 degrees, because
#: an unnormalized lobe's albedo grows as 1 / cos theta_i without bound at grazing incidence.
ALBEDO_ANGLES = np.arange(0.0, 86.0, 5.0)

#: Quadrature of the docs' table and the tests (see the module docstring for its error).
ALBEDO_NODES = (96, 192)

#: The reciprocity grid: polar angles (degrees) times azimuths, all ordered pairs (l, v).
RECIPROCITY_THETAS = np.arange(5.0, 86.0, 10.0)
RECIPROCITY_PHIS = 12


def directional(model: Model) -> tuple[ir.Expr, ir.Expr]:
    """(radiance, ambient) of ``model`` as color expressions of its own parameters and the
    free inputs of DIRECTION_INPUTS, for a point at the origin lit by a sun (r = 1).

    The prelude's N, L, V, E (and r, P) are replaced by those inputs, so nothing of the
    light or camera set-up remains; any other input left is an error.
    """
    return tuple(_directional_form(model, [model.radiance, model.ambient]))


def _directional_form(model: Model, exprs) -> list:
    """``exprs`` of the model with the prelude's N, L, V, E, r and P replaced as
    ``directional`` says."""
    names = lighting.prelude().names
    mapping = {names[k]: ir.inp(k, t) for k, t in DIRECTION_INPUTS.items()}
    mapping[names["r"]] = ir.const(1.0)
    mapping[ir.inp("P", ir.VECTOR)] = ir.const((0.0, 0.0, 0.0), ir.VECTOR)
    exprs = ir.replace_nodes(list(exprs), mapping)
    left = set(ir.inputs_of(exprs)) - set(model.inputs) - set(DIRECTION_INPUTS)
    if left:  # pragma: no cover - models read only their inputs and the built-ins
        raise ValueError(f"model '{model.id}' reads {', '.join(sorted(left))}, which the "
                         "directional form does not provide")
    return exprs


def one_light(model: Model) -> tuple[ir.Expr, ir.Expr]:
    """(alone, lit): the colour of a point lit by the one light of ``directional``, as the
    numpy pass makes it: through the model's ``result`` formula where it has one (Blender
    Internal's Result ramps act there, on the lights' sums), the sums being this light's
    terms. alone: without the ambient (the explorer's lobe and albedo); lit: with it (its
    sphere). Without a result formula: radiance and radiance + ambient."""
    if model.result is None:
        radiance, ambient = directional(model)
        return radiance, ir.make("add", radiance, ambient)
    read = ir.inputs_of([model.result])
    terms = {models.summed_input(name): term for name, term in model.terms.names.items()
             if models.summed_input(name) in read}
    zero = ir.const((0.0, 0.0, 0.0), ir.COLOR)
    alone, lit = (ir.replace_inputs([model.result], {**terms, models.AMBIENT_LIGHT: ambient})[0]
                  for ambient in (zero, model.ambient))
    return tuple(_directional_form(model, [alone, lit]))


def parameter_inputs(model: Model) -> list[str]:
    """The parameters the directional form reads, in the model file's order (the falloff,
    a property of the light, is not among them)."""
    read = ir.inputs_of(list(directional(model)))
    return [name for name in model.inputs if name in read]


def radiance_program(model: Model, params: dict | None = None, *,
                     with_ambient: bool = False) -> Program:
    """The numpy program of one light's radiance for these parameters: varying N, L, V
    (3 each) and E (3); outputs the 3 channels (with_ambient: plus the ambient term)."""
    bindings = Look(model, params).bindings()
    lowering = Lowering(bindings, {name: 3 for name in DIRECTION_INPUTS})
    radiance, ambient = directional(model)
    if with_ambient:
        radiance = ir.make("add", radiance, ambient)
    return Program.compile(list(lowering.lower(radiance)))


def evaluate(model: Model, params, N, L, V, E, dtype=np.float64, *,
             with_ambient: bool = False) -> np.ndarray:
    """One light's radiance, (n, 3) of ``dtype``, at n sets of (n, 3) N, L, V (unit
    vectors, used as given) and E (RGB irradiance on a surface facing the light);
    with_ambient: plus the model's ambient term (what the explorer's sphere shows)."""
    arrays = {k: np.ascontiguousarray(np.broadcast_to(np.asarray(v, dtype), np.shape(N)))
              for k, v in zip(DIRECTION_INPUTS, (N, L, V, E))}
    count = len(arrays["N"])
    return radiance_program(model, params, with_ambient=with_ambient).run(arrays, count, dtype)


def brdf(model: Model, params, l, v, program: Program | None = None) -> np.ndarray:
    """f(l, v) = radiance / (E cos theta_i) with N = +Z and E = 1: (n, 3) from (n, 3) unit
    vectors. Where cos theta_i <= 0 the value is 0 (no light arrives)."""
    l, v = np.asarray(l, np.float64), np.asarray(v, np.float64)
    program = program or radiance_program(model, params)
    n = len(l)
    inputs = {"N": np.tile([0.0, 0.0, 1.0], (n, 1)), "L": l, "V": v, "E": np.ones((n, 3))}
    radiance = program.run(inputs, n, np.float64)
    cos_i = l[:, 2:3]
    with np.errstate(all="ignore"):
        return np.where(cos_i > 0, radiance / np.where(cos_i > 0, cos_i, 1.0), 0.0)


def hemisphere_quadrature(n_mu: int, n_phi: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes and weights of the product rule over the upper hemisphere (see module doc):
    directions (n_mu n_phi, 3) float64 and solid-angle weights (n_mu n_phi,) float64 that
    sum to 2 pi."""
    x, w = np.polynomial.legendre.leggauss(int(n_mu))
    mu, w_mu = (x + 1) / 2, w / 2  # [-1, 1] -> [0, 1]
    phi = (np.arange(int(n_phi)) + 0.5) * (2 * math.pi / n_phi)
    m, p = np.meshgrid(mu, phi, indexing="ij")
    s = np.sqrt(1 - m * m)
    directions = np.stack([s * np.cos(p), s * np.sin(p), m], -1).reshape(-1, 3)
    weights = np.repeat(w_mu, n_phi) * (2 * math.pi / n_phi)
    return directions, weights


def incident(theta_degrees) -> np.ndarray:
    """(k, 3): the unit vectors towards a light at ``theta`` from +Z, on the -X side of the
    plane of incidence (XZ), as compare.sun_from_incidence."""
    t = np.radians(np.atleast_1d(np.asarray(theta_degrees, np.float64)))
    return np.stack([-np.sin(t), np.zeros_like(t), np.cos(t)], -1)


def directional_albedo(model: Model, params=None, thetas=ALBEDO_ANGLES,
                       nodes=ALBEDO_NODES) -> np.ndarray:
    """rho(theta_i) per RGB channel: (k, 3) float64 for the k angles ``thetas`` (degrees)."""
    directions, weights = hemisphere_quadrature(*nodes)
    weights = weights * directions[:, 2]  # cos theta_o
    program = radiance_program(model, params)
    rows = []
    for l in incident(thetas):
        f = brdf(model, params, np.broadcast_to(l, directions.shape), directions, program)
        rows.append(weights @ f)
    return np.array(rows)


def albedo_error(model: Model, params=None, thetas=ALBEDO_ANGLES,
                 nodes=ALBEDO_NODES) -> float:
    """The estimated quadrature error of ``directional_albedo``: the largest difference
    from the same rule with twice the nodes in mu and in phi."""
    coarse = directional_albedo(model, params, thetas, nodes)
    fine = directional_albedo(model, params, thetas, (2 * nodes[0], 2 * nodes[1]))
    return float(np.max(np.abs(coarse - fine)))


def reciprocity_grid(thetas=RECIPROCITY_THETAS, phis: int = RECIPROCITY_PHIS) -> np.ndarray:
    """(k, 3) unit directions of the upper hemisphere: polar angles ``thetas`` (degrees)
    times ``phis`` evenly spaced azimuths."""
    t = np.radians(np.asarray(thetas, np.float64))
    p = np.arange(phis) * (2 * math.pi / phis)
    tt, pp = np.meshgrid(t, p, indexing="ij")
    return np.stack([np.sin(tt) * np.cos(pp), np.sin(tt) * np.sin(pp), np.cos(tt)],
                    -1).reshape(-1, 3)


def reciprocity(model: Model, params=None, directions=None) -> dict:
    """max |f(l, v) - f(v, l)| over all ordered pairs of ``directions`` (default: the
    reciprocity grid), absolute and relative to max(|f(l, v)|, |f(v, l)|), and the pair
    (l, v) where the relative difference is largest (degrees: theta_l, phi_l, theta_v, phi_v)."""
    d = reciprocity_grid() if directions is None else np.asarray(directions, np.float64)
    i, j = np.meshgrid(np.arange(len(d)), np.arange(len(d)), indexing="ij")
    l, v = d[i.ravel()], d[j.ravel()]
    program = radiance_program(model, params)
    forward, backward = brdf(model, params, l, v, program), brdf(model, params, v, l, program)
    difference = np.abs(forward - backward)
    scale = np.maximum(np.abs(forward), np.abs(backward))
    with np.errstate(all="ignore"):
        relative = np.where(scale > 0, difference / np.where(scale > 0, scale, 1.0), 0.0)
    worst = int(np.argmax(relative.max(axis=1)))

    def angles(u):
        return (math.degrees(math.acos(min(1.0, u[2]))), math.degrees(math.atan2(u[1], u[0])))

    return {"absolute": float(difference.max()), "relative": float(relative.max()),
            "worst_pair": (*angles(l[worst]), *angles(v[worst]))}


# --------------------------------------------------------------------------- the table

def variants(model: Model) -> dict[str, dict]:
    """The settings the albedo and reciprocity table shows for ``model``, {label: params}:
    its defaults; its reflection lobe alone ("lobe": the colors one light's formula reads
    whose name starts with ``diffuse`` set to 0, the other colors to 1); its diffuse term
    alone ("diffuse alone": the other colors 0); and each of those with each switch (bool)
    the formula reads flipped, or each other choice (enum) taken."""
    radiance = directional(model)[0]
    read = [n for n in parameter_inputs(model) if n in ir.inputs_of([radiance])]
    bases = {"": {}}
    colors = [n for n in read if model.inputs[n].type == "color"]
    diffuse = [n for n in colors if n.startswith("diffuse")]
    if len(diffuse) < len(colors):
        bases["lobe"] = {n: (0.0, 0.0, 0.0) if n in diffuse else (1.0, 1.0, 1.0)
                         for n in colors}
        if diffuse:
            bases["diffuse alone"] = {n: (0.0, 0.0, 0.0) for n in colors if n not in diffuse}
    out = {"defaults": {}, **{k: v for k, v in bases.items() if k}}
    for base, params in bases.items():
        for name in read:
            spec = model.inputs[name]
            if spec.type == "bool":
                choices = [not spec.default]
            elif spec.type == "enum":
                choices = [c for c in spec.choices if c != spec.default]
            else:
                continue
            for choice in choices:
                shown = str(choice).lower() if spec.type == "bool" else choice
                label = f"{base}, {name} = {shown}" if base else f"{name} = {shown}"
                out[label] = {**params, name: choice}
    return out


def study(model: Model, thetas=ALBEDO_ANGLES, nodes=ALBEDO_NODES) -> list[dict]:
    """One row per variant: the albedo curve (max over channels, per angle), its maximum
    and where, the estimated quadrature error, and reciprocity. A variant whose numbers
    equal an earlier row's (a switch that changes nothing above the surface) is left out."""
    rows, seen = [], []
    for label, params in variants(model).items():
        rho = directional_albedo(model, params, thetas, nodes).max(axis=1)
        recip = reciprocity(model, params)
        key = (tuple(np.round(rho, 12)), round(recip["absolute"], 12))
        if key in seen:
            continue
        seen.append(key)
        peak = int(np.argmax(rho))
        rows.append({"model": model.id, "variant": label, "params": params,
                     "thetas": [float(t) for t in thetas], "albedo": rho.tolist(),
                     "max_albedo": float(rho[peak]), "at_theta": float(thetas[peak]),
                     "normal_albedo": float(rho[0]),
                     "quadrature_error": albedo_error(model, params, thetas, nodes),
                     "reciprocity_absolute": recip["absolute"],
                     "reciprocity_relative": recip["relative"]})
    return rows
