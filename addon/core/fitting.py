"""Fit a model's parameters to measured radiance: weighted least squares, numpy only.

The measurement (the "direction set", :class:`DirectionSet`) is a smooth UV sphere seen by
an orthographic camera along -Z and lit by one sun at a time, the sun's direction at each
phase angle g (the angle between the directions towards the light and towards the
viewer) in ``phase_degrees``. Each covered pixel is one sample (n, l, v): within one
image the normals cover the whole visible hemisphere, and the phase angles sweep the
third degree of freedom of an isotropic BRDF (theta_i, theta_o and the azimuth between
them), from retro-reflection (g = 0) to grazing forward scattering (g = 150). Pixels the
sun does not reach (n . l <= 0) are dropped: every model and Cycles give them no direct
light. A sun and an orthographic view need no positions (no falloff, one view vector).

The fit minimises the weighted sum of squared differences of linear radiance,
sum_i w_i |f(x; n_i, l_i, v_i) - t_i|^2 over every sample i and colour channel. The weight
w_i is 1 per pixel, so the error is the RMSE over the sphere images' pixels, and every
pixel of the images counts as it does on screen (grazing normals cover fewer pixels).
``relative_rmse`` divides by the RMS of the target.

The solver is a projected Levenberg-Marquardt (``least_squares``: Marquardt's diagonal
scaling, the Jacobian by forward differences), its steps clipped to the model file's
[min, max] for every float and colour channel. Coordinates whose range spans more than two
decades (a shininess in [0, 1e6], a specular colour in [0, 1000]) are fitted as log(1 + x)
(``fit_coordinates``).
Enum and bool inputs are tried exhaustively (each choice compiles its own program, as the
software pass does; a choice that changes nothing over the samples, such as a light
falloff under a sun, is held); floats start from several points, the caller's starting
rule first; ints are fitted as floats and rounded.
Because every accepted step lowers the cost and the rule is one of the starts, the fit
never ends worse than the rule.

Only the inputs the per-light formula reads are fitted (an ambient term is added once per
scene, not per light, so it is held at its start value), and ``fixed`` ones are held.

The model is evaluated by the numpy backend (``program.Lowering`` and ``Program``) in
float64, with the fitted parameters as run-time uniforms, so one compiled program per
choice serves every parameter vector and every subset of the samples (folding them in as
constants would compile a program per vector), and what reads only parameters runs once
per vector, not per sample. A fitted input the program does not read (a falloff under the
sun) has a zero derivative: its column of the Jacobian is not evaluated.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from . import fit_coordinates, ir, lighting, primitives
from .lighting import Light
from .models import Model
from .least_squares import MAX_ITERATIONS, LMResult, levenberg_marquardt
from .program import Lowering, Program
from .camera import Camera
from .meshes import Mesh
from .raster import pixel_normals
from .zbuffer import rasterize
from .shading import substitute

#: A fit whose relative RMSE is above this is reported as not matching the material.
MATCH_TOLERANCE = 0.10
#: Every choice first takes SHORT_ITERATIONS steps from the rule on SCREEN_SAMPLES samples
#: spread over the set; the SCREENED_CHOICES best take as many from every other start; the
#: REFINED_RUNS best runs then go on to the end on every sample.
SCREENED_CHOICES = 3
REFINED_RUNS = 2
SHORT_ITERATIONS = 12
SCREEN_SAMPLES = 2000

_GEOMETRY = {"normal": 3, "light_vector": 3, "view_vector": 3, "P": 3}


# --------------------------------------------------------------------------- direction set

@dataclass(frozen=True)
class DirectionSet:
    """The measurement set-up (see the module doc). Its ``key`` names it in caches."""

    phase_degrees: tuple = (0.0, 30.0, 60.0, 90.0, 120.0, 150.0)
    resolution: int = 64
    segments: int = 64
    rings: int = 32
    sun_strength: float = 1.0
    camera_distance: float = 5.0
    ortho_scale: float = 2.2

    @property
    def key(self) -> tuple:
        return (self.phase_degrees, self.resolution, self.segments, self.rings,
                self.sun_strength, self.camera_distance, self.ortho_scale)

    def sphere(self):
        """positions (v, 3) float32, corner_verts (c,), face_offsets (f + 1,), exact unit
        normals (v, 3): the unit sphere at the origin (``primitives.uv_sphere``)."""
        return primitives.uv_sphere(self.segments, self.rings)

    def camera(self) -> Camera:
        world = np.eye(4)
        world[2, 3] = self.camera_distance
        return Camera(world_from_camera=world, orthographic=True, ortho_scale=self.ortho_scale,
                      resolution_x=self.resolution, resolution_y=self.resolution,
                      clip_start=0.1, clip_end=2 * self.camera_distance)

    def towards_light(self, phase_degrees: float) -> np.ndarray:
        """(3,) unit vector towards the sun at this phase angle (rotated about +Y from +Z,
        which is towards the camera): Blender's sun with rotation (0, g, 0)."""
        g = math.radians(phase_degrees)
        return np.array([math.sin(g), 0.0, math.cos(g)])

    def suns(self) -> list:
        return [Light("SUN", self.sun_strength, direction=tuple(-self.towards_light(g)),
                      name=f"sun {g:g}") for g in self.phase_degrees]

    def pixel_normals(self, vertex_normals=None):
        """covered (h, w) bool and the interpolated shading normal (h, w, 3) float64 of each
        pixel centre (the rasterizer's, which interpolates as Cycles does). vertex_normals:
        the mesh's (Blender's when the target was rendered there; else the exact ones)."""
        positions, corner_verts, face_offsets, exact = self.sphere()
        normals = exact if vertex_normals is None else vertex_normals
        mesh = Mesh(positions.astype(np.float64), corner_verts, face_offsets,
                    vertex_normals=np.asarray(normals, np.float64))
        surface = rasterize([mesh], self.camera())
        normals = surface.image(pixel_normals(surface, [mesh]))
        return surface.coverage, np.asarray(normals, np.float64)


@dataclass
class Samples:
    """Directions and the measured radiance: normals, to_light, to_view (n, 3) float64
    unit vectors; target (n, 3) float64 linear radiance; weights (n,) float64; light
    (irradiance of the sun on a surface facing it, W/m^2); phase (n,) the phase angle of
    each sample, degrees (for reports)."""

    normals: np.ndarray
    to_light: np.ndarray
    to_view: np.ndarray
    target: np.ndarray
    weights: np.ndarray
    light: float = 1.0
    phase: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.normals)

    def subset(self, count: int) -> "Samples":
        """About ``count`` samples evenly spread over these (all of them if fewer)."""
        if len(self) <= count:
            return self
        keep = np.linspace(0, len(self) - 1, count).round().astype(int)
        return Samples(self.normals[keep], self.to_light[keep], self.to_view[keep],
                       self.target[keep], self.weights[keep], self.light,
                       None if self.phase is None else self.phase[keep])


def samples_from_images(dset: DirectionSet, images, coverage=None, vertex_normals=None
                        ) -> Samples:
    """Samples from one linear image (h, w, 3) per phase angle of ``dset``: the covered,
    lit pixels. coverage: optional (phases, h, w) bool of what the renderer saw (its
    alpha), and-ed with the rasterizer's."""
    covered, normals = dset.pixel_normals(vertex_normals)
    parts = {"normals": [], "to_light": [], "target": [], "phase": []}
    for k, g in enumerate(dset.phase_degrees):
        image = np.asarray(images[k], np.float64)
        towards = dset.towards_light(g)
        keep = covered & (normals @ towards > 0)
        if coverage is not None:
            keep &= np.asarray(coverage[k], bool)
        keep &= np.isfinite(image).all(axis=-1)
        parts["normals"].append(normals[keep])
        parts["target"].append(image[keep][:, :3])
        parts["to_light"].append(np.broadcast_to(towards, (int(keep.sum()), 3)))
        parts["phase"].append(np.full(int(keep.sum()), float(g)))
    joined = {k: np.concatenate(v) for k, v in parts.items()}
    n = len(joined["normals"])
    return Samples(joined["normals"], joined["to_light"],
                   np.broadcast_to(np.array([0.0, 0.0, 1.0]), (n, 3)), joined["target"],
                   np.ones(n), dset.sun_strength, joined["phase"])


def synthetic_samples(model: Model, params: dict | None = None,
                      dset: DirectionSet = DirectionSet()) -> Samples:
    """The direction set's samples with the model's own radiance as the target (tests and
    benchmarks: a fit to them has a known answer)."""
    covered, normals = dset.pixel_normals()
    images = []
    for g in dset.phase_degrees:
        image = np.zeros(covered.shape + (3,))
        probe = Samples(normals[covered], np.broadcast_to(dset.towards_light(g), (int(covered.sum()), 3)),
                        np.broadcast_to(np.array([0.0, 0.0, 1.0]), (int(covered.sum()), 3)),
                        np.zeros((int(covered.sum()), 3)), np.ones(int(covered.sum())),
                        dset.sun_strength)
        image[covered] = evaluate(model, model.resolve(params), probe)
        images.append(image)
    return samples_from_images(dset, images)


# --------------------------------------------------------------------------- the model

def fitted_inputs(model: Model, fixed=()) -> list:
    """Names of the inputs a fit varies: those the per-light formula reads, in file order."""
    read = ir.inputs_of([model.radiance])
    return [name for name in model.inputs if name in read and name not in fixed]


def _choice_inputs(model: Model, names) -> list:
    return [n for n in names if model.inputs[n].type in ("enum", "bool")]


def _float_inputs(model: Model, names) -> list:
    """Inputs fitted as continuous values: floats, colours, and ints (rounded at the end)."""
    return [n for n in names if model.inputs[n].type in ("float", "color", "int")]


def _fit_program(model: Model, resolved: dict, free: list, light: float) -> Program:
    """The model's radiance under the direction set's sun (of irradiance ``light``) and
    orthographic view, the inputs ``free`` run-time uniforms, the others folded."""
    constants = {name: model.inputs[name].binding(value) for name, value in resolved.items()
                 if name not in free}
    sun = lighting.light_bindings(Light("SUN", light))
    sun.pop("light_vector")
    constants.update(sun)
    constants["view_w"] = 0.0
    expr = ir.make("add", substitute(model.ambient, constants),
                   substitute(model.radiance, constants))
    widths = {name: 3 if model.inputs[name].type == "color" else 1 for name in free}
    lowering = Lowering(varying=_GEOMETRY, uniform=widths)
    return Program.compile(list(lowering.lower(expr)))


class _Evaluator:
    """The model's radiance for one choice of enums and bools, the float inputs ``free``
    uniforms: one compiled program for every parameter vector (``program``: one made by
    ``_fit_program`` for the same model, choice and light, to share it between subsets of
    the samples)."""

    def __init__(self, model: Model, resolved: dict, free: list, samples: Samples,
                 program: Program | None = None):
        self.model, self.free, self.samples = model, list(free), samples
        self.program = program if program is not None else _fit_program(
            model, resolved, self.free, samples.light)
        self.widths = {name: 3 if model.inputs[name].type == "color" else 1 for name in self.free}
        self.size = sum(self.widths.values())
        read = {name for _, name, _ in self.program.uniform_inputs}
        #: (size,) bool: the coordinates of inputs the program does not read (their
        #: derivative is exactly 0)
        self.inert = np.array([name not in read for name in self.free
                               for _ in range(self.widths[name])], bool)
        n = len(samples)
        geometry = {"normal": samples.normals, "light_vector": samples.to_light,
                    "view_vector": samples.to_view, "P": np.broadcast_to(np.zeros(3), (n, 3))}
        self._geometry = {name: geometry[name] for name in self.program.varying}

    def __call__(self, vectors: np.ndarray) -> np.ndarray:
        """vectors (k, size) float64 parameter vectors -> radiance (k, n, 3) float64.

        One program run per vector, the parameters its uniforms: measured faster than one
        run over k tiled copies (bench/bench_fit.py), and than the parameters as varying
        inputs broadcast over the samples (every parameter staged per chunk, and what reads
        only parameters computed per sample)."""
        vectors = np.atleast_2d(np.asarray(vectors, np.float64))
        n = len(self.samples)
        out = np.empty((len(vectors), n, 3))
        for k, vector in enumerate(vectors):
            uniforms, column = {}, 0
            for name in self.free:
                width = self.widths[name]
                uniforms[name] = tuple(vector[column:column + width]) if width > 1 \
                    else float(vector[column])
                column += width
            values = self.program.run(self._geometry, n, np.float64, uniforms=uniforms)[:, :3]
            out[k] = np.where(np.isfinite(values), np.maximum(values, 0.0), 0.0)
        return out


def evaluate(model: Model, resolved: dict, samples: Samples) -> np.ndarray:
    """The model's radiance at every sample: (n, 3) float64 (``resolved``: Model.resolve)."""
    return _Evaluator(model, resolved, [], samples)(np.zeros((1, 0)))[0]


def relative_rmse(prediction, samples: Samples) -> float:
    """sqrt(sum w |f - t|^2 / sum w |t|^2): 0 is exact, 1 is as far as black is."""
    w = samples.weights[:, None]
    total = float(np.sum(w * samples.target ** 2))
    residual = float(np.sum(w * (prediction - samples.target) ** 2))
    if total == 0.0:
        return 0.0 if residual == 0.0 else math.inf
    return math.sqrt(residual / total)


def residual_by_phase(prediction, samples: Samples) -> dict:
    """phase angle -> (relative RMSE within that phase's image, its share of the residual)."""
    if samples.phase is None:
        return {}
    w = samples.weights[:, None]
    squared = np.sum(w * (prediction - samples.target) ** 2, axis=1)
    energy = np.sum(w * samples.target ** 2, axis=1)
    total = float(squared.sum())
    out = {}
    for g in np.unique(samples.phase):
        k = samples.phase == g
        part, scale = float(squared[k].sum()), float(energy[k].sum())
        out[float(g)] = (math.sqrt(part / scale) if scale > 0 else 0.0,
                         part / total if total > 0 else 0.0)
    return out


def rmse(prediction, samples: Samples) -> float:
    """The weighted RMSE of linear radiance over samples and channels (W/(m^2 sr))."""
    w = samples.weights[:, None]
    return math.sqrt(float(np.sum(w * (prediction - samples.target) ** 2))
                     / (3.0 * float(np.sum(samples.weights))))


# --------------------------------------------------------------------------- the fit

@dataclass
class FitResult:
    """params: the fitted parameters (Model.resolve form, every input). error_before /
    error_after: relative RMSE of the start (the rule) and of the fit over the samples;
    rmse_before / rmse_after the same unnormalised; matched: error_after <= tolerance;
    message: a sentence for the user; runs: (choice, start index) of the runs refined to the end;
    by_phase: where the residual is (see ``residual_by_phase``)."""

    model: str
    params: dict
    start: dict
    error_before: float
    error_after: float
    rmse_before: float
    rmse_after: float
    matched: bool
    message: str
    fitted: list = field(default_factory=list)
    samples: int = 0
    runs: list = field(default_factory=list)
    evaluations: int = 0
    seconds: float = 0.0
    #: phase angle (degrees) -> (relative RMSE of the fit there, its share of the residual)
    by_phase: dict = field(default_factory=dict)


def fit(model: Model, samples: Samples, start: dict | None = None, *, fixed: dict | None = None,
        tolerance: float = MATCH_TOLERANCE, max_iterations: int = MAX_ITERATIONS,
        progress=None) -> FitResult:
    """Fit ``model`` to ``samples`` (see the module doc).

    start : the starting rule's parameters (any subset; defaults fill the rest). Its error
        is ``error_before``, and the fit never ends above it.
    fixed : parameters held at the given values (enums and bools given here are not tried).
    progress : optional callable(message) for long fits.
    """
    begin = time.perf_counter()
    fixed = dict(fixed or {})
    rule = model.resolve({**(start or {}), **fixed})
    names = fitted_inputs(model, fixed)
    choices, floats = _choice_inputs(model, names), _float_inputs(model, names)
    objective = _Objective(model, samples, rule, floats)
    rule_choice = {name: rule[name] for name in choices}
    before = objective.radiance(rule_choice, rule)
    error_before = relative_rmse(before, samples)
    screen = samples.subset(SCREEN_SAMPLES)
    combos = _choices_to_try(objective, choices, rule_choice, screen)
    starts = fit_coordinates.starts(model, rule, floats, objective.bounds)
    runs, refined, evaluations = _search(objective, combos, starts, screen, max_iterations,
                                         progress)
    best = _best(runs, refined, samples)
    if best is None:  # nothing to vary: the fit is the rule
        params, after = rule, before
    else:
        params = model.resolve({**rule, **best.choice, **fit_coordinates.unpack(
            model, objective.bounds.to_model(best.result.x), floats)})
        after = objective.radiance(best.choice, params)
    error_after = relative_rmse(after, samples)
    if error_after > error_before:  # cannot happen with the rule as a start; kept as a guard
        params, after, error_after = rule, before, error_before
    matched, message = _verdict(model, samples, error_before, error_after, tolerance)
    return FitResult(model=model.id, params=params, start=rule, error_before=error_before,
                     error_after=error_after, rmse_before=rmse(before, samples),
                     rmse_after=rmse(after, samples), matched=matched, message=message,
                     fitted=names, samples=len(samples),
                     runs=[(run.choice, run.start) for run in refined],
                     evaluations=evaluations, seconds=time.perf_counter() - begin,
                     by_phase=residual_by_phase(after, samples))


class _Objective:
    """What the fit minimises for one model, its samples and the rule: the weighted
    residuals of an evaluator per choice of enums and bools and per set of samples (the
    samples, or the screening subset), with one compiled program per choice for both."""

    def __init__(self, model: Model, samples: Samples, rule: dict, floats: list):
        self.model, self.samples, self.rule, self.floats = model, samples, rule, floats
        self.bounds = fit_coordinates.Bounds.of(model, floats)
        self._evaluators, self._programs = {}, {}

    def evaluator(self, choice: dict, over: Samples | None = None) -> _Evaluator:
        over = self.samples if over is None else over
        key = (tuple(choice.items()), id(over))
        if key not in self._evaluators:
            if key[0] not in self._programs:  # one program per choice, for every subset
                self._programs[key[0]] = _fit_program(self.model, {**self.rule, **choice},
                                                      self.floats, over.light)
            self._evaluators[key] = _Evaluator(self.model, {**self.rule, **choice}, self.floats,
                                               over, self._programs[key[0]])
        return self._evaluators[key]

    def radiance(self, choice: dict, params: dict, over: Samples | None = None) -> np.ndarray:
        """(n, 3) the radiance at ``over`` (the samples) of ``params`` (Model.resolve form)
        under ``choice``."""
        vector = fit_coordinates.vector(self.model, params, self.floats)
        return self.evaluator(choice, over)(vector[None])[0]

    def residuals(self, choice: dict, over: Samples):
        """r(U) for ``levenberg_marquardt``: U (k, p) fitted coordinates -> (k, n * 3)
        weighted residuals; its ``inert`` the coordinates the program does not read."""
        evaluate_choice = self.evaluator(choice, over)
        weights = np.sqrt(over.weights)[None, :, None]
        target = over.target[None]
        bounds = self.bounds

        def residuals(U):
            values = evaluate_choice(bounds.to_model(U))
            return ((values - target) * weights).reshape(len(U), len(over) * 3)
        residuals.inert = evaluate_choice.inert
        return residuals


def _choices_to_try(objective: _Objective, choices: list, rule_choice: dict,
                    screen: Samples) -> list:
    """Every combination of the enum and bool inputs' values, the rule's first; an input
    whose values change nothing over the screening samples (a light falloff under a sun)
    is held at the rule's value, not tried."""
    model, rule = objective.model, objective.rule
    options = []
    for name in choices:
        values = model.inputs[name].choices if model.inputs[name].type == "enum" else (False, True)
        reference = objective.radiance(rule_choice, rule, screen)
        if all(np.array_equal(objective.radiance({**rule_choice, name: v}, rule, screen),
                              reference) for v in values):
            values = (rule[name],)
        options.append(values)
    combos = [dict(zip(choices, values)) for values in itertools.product(*options)]
    combos.sort(key=lambda c: c != rule_choice)  # the rule's choice first
    return combos


@dataclass(eq=False)
class _Run:
    """One Levenberg-Marquardt run: its cost, the choice, the start (an index into the
    starts) and the solver's result."""

    cost: float
    choice: dict
    start: int
    result: LMResult


def _search(objective: _Objective, combos: list, starts: list, screen: Samples,
            max_iterations: int, progress):
    """Every choice from the rule on the screening samples, the SCREENED_CHOICES best from
    every other start too, then the REFINED_RUNS best to the end on every sample: (every
    run in the order tried, the refined ones, how many parameter vectors were evaluated)."""
    model, bounds = objective.model, objective.bounds
    runs, evaluations = [], 1

    def short_run(choice, index):
        residuals = objective.residuals(choice, screen)
        result = levenberg_marquardt(residuals, starts[index], bounds.lower, bounds.upper,
                                     max_iterations=min(SHORT_ITERATIONS, max_iterations),
                                     inert=residuals.inert)
        runs.append(_Run(result.cost, choice, index, result))
        return result.evaluations

    for choice in combos:
        evaluations += short_run(choice, 0)
        if progress is not None:
            progress(f"{model.id}: tried "
                     f"{', '.join(f'{k}={v}' for k, v in choice.items()) or 'its inputs'}")
    # costs within float64 rounding of an exact fit rank equal (sorted() keeps the order
    # tried, the rule's choice first): see ``_best``
    screen_exact = 1e-24 * float(np.sum(screen.weights[:, None] * screen.target ** 2))

    def rank(run):
        return max(run.cost, screen_exact)

    for run in sorted(runs, key=rank)[:SCREENED_CHOICES]:
        for index in range(1, len(starts)):
            evaluations += short_run(run.choice, index)
    refined = sorted(runs, key=rank)[:REFINED_RUNS]
    for run in refined:
        if not objective.floats:
            continue
        residuals = objective.residuals(run.choice, objective.samples)
        result = levenberg_marquardt(residuals, run.result.x, bounds.lower, bounds.upper,
                                     max_iterations=max_iterations, inert=residuals.inert)
        evaluations += result.evaluations
        run.cost, run.result = result.cost, result
    return runs, refined, evaluations


def _best(runs: list, refined: list, samples: Samples) -> _Run | None:
    """The best refined run; of (nearly) equal ones the first tried, so the rule's choice
    wins a tie. None if none has a finite cost."""
    lowest = min((run.cost for run in refined), default=0.0)
    # exact ties too: two choices that both fit to float64 rounding (relative RMSE 1e-12,
    # e.g. Cook-Torrance's two normalizations, one specular 4x the other) differ in their
    # last bits only by the order of their operations, which is no reason to leave the rule
    exact = 1e-24 * float(np.sum(samples.weights[:, None] * samples.target ** 2))
    return next((run for run in runs
                 if run in refined and run.cost <= lowest * (1 + 1e-6) + exact + 1e-300),
                None)


def _verdict(model: Model, samples: Samples, error_before: float, error_after: float,
             tolerance: float) -> tuple:
    """(matched, a sentence for the user)."""
    if not np.any(samples.target):
        return False, ("the material reflects no direct light in the direction set (black, "
                       "or a perfect mirror under a point-like sun): there is nothing to fit")
    if error_after <= tolerance:
        return True, (f"{model.name} matches within {error_after:.1%} relative RMSE "
                      f"(the rule: {error_before:.1%})")
    return False, (f"{model.name} cannot match this material: {error_after:.1%} relative "
                   f"RMSE remains after the fit (the rule: {error_before:.1%}; tolerance "
                   f"{tolerance:.0%})")
