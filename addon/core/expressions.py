"""A model's formula as one expression for a look, its lights and a view (what the numpy
programs are compiled from), with the inputs a program takes at run time left open.
"""

from __future__ import annotations

from collections import OrderedDict

from . import ir, lighting, models
from .lighting import Light, View
from .looks import Look

VARYING = {"P": 3, "normal": 3}
#: Lights whose placement and settings are kept (``_light_inputs``): a scene's lights and
#: each object's own-space copies of them
LIGHTS_KEPT = 64
#: Models whose ``frame_invariant`` answer is kept
MODELS_KEPT = 64


def substitute(expr: ir.Expr, values: dict) -> ir.Expr:
    """``expr`` with the named inputs replaced by constants (folding what becomes constant)."""
    types = ir.inputs_of([expr])
    constants = {name: ir.const(value, types[name]) for name, value in values.items()
                 if name in types}
    return ir.replace_inputs([expr], constants)[0]


def visibility_input(index: int) -> str:
    """The name of the varying input that carries light ``index``'s visibility."""
    return f"visibility_{index}"


def placement_input(name: str, index: int) -> str:
    """The input that carries light ``index``'s prelude input ``name`` in a program made
    by ``shading._program``: a placement's (a uniform, see ``placement``) or a light setting's (a
    traced value, see ``light_settings``)."""
    return f"{name}_{index}"


def placement(lights, view: View | None) -> dict:
    """The uniform values of a program made by ``shading._program`` for these lights and
    view: each light's position and axis (``lighting.light_placement``), the viewer's."""
    values = {} if view is None else {
        name: lighting.view_bindings(view)[name] for name in lighting.VIEW_PLACEMENT}
    for index, light in enumerate(lights):
        for name, value in _light_inputs(light)[0].items():
            values[placement_input(name, index)] = value
    return values


#: id(light) -> (light, its placement, its settings): the pass reuses its Light objects
#: while they are unchanged, so each pass finds its lights here (7 us a light for the
#: placement); at most LIGHTS_KEPT, oldest first out
_light_values: "OrderedDict[int, tuple]" = OrderedDict()
#: a light's settings (kind, power, colour, cone) -> ``lighting.light_bindings`` of them
#: (60 us a light to fold): an object's own-space copies of the lights (new Light objects
#: each pass, moved) find their settings here; at most LIGHTS_KEPT
_settings: "OrderedDict[tuple, dict]" = OrderedDict()


def _kept(cache: OrderedDict, key, make):
    found = cache.get(key)
    if found is None:
        found = cache[key] = make()
        if len(cache) > LIGHTS_KEPT:
            cache.popitem(last=False)
    return found


def _light_inputs(light: Light) -> tuple:
    """(``lighting.light_placement(light)``, ``lighting.light_bindings(light)``), kept per
    Light object, the second also per light setting."""
    found = _light_values.get(id(light))
    if found is None or found[0] is not light:
        described = (light.kind, light.power, tuple(light.color), light.spot_size,
                     light.spot_blend)
        settings = _kept(_settings, described, lambda: lighting.light_bindings(light))
        _light_values.pop(id(light), None)
        found = _kept(_light_values, id(light),
                      lambda: (light, lighting.light_placement(light), settings))
    return found[1:]


def light_settings(lights) -> dict:
    """The traced values of a program made by ``shading._program`` for these lights: each light's
    colour, cone and cone slope as ``lighting.light_bindings`` folds them from its power,
    colour, spot size and blend (``lighting.LIGHT_SETTINGS_OUTPUTS``). They are traced as
    the look's parameters are, so a light's power or colour changed compiles nothing."""
    values = {}
    for index, light in enumerate(lights):
        settings = _light_inputs(light)[1]
        for name in lighting.LIGHT_SETTINGS_OUTPUTS:
            values[placement_input(name, index)] = settings[name]
    return values


def shared_bindings(look: Look, view: View | None, placed: bool = True,
                     traced: bool = False) -> dict:
    """view None: the view direction varies per point (the varying ``view_vector``, unit,
    towards the viewer, with view_w = 0), as for the hits of traced rays. placed False:
    the viewer's placement is left an input (a uniform, see ``placement``). traced: the
    look's parameters are left inputs too (bound as a ``program.Trace`` when lowering)."""
    view_values = {"view_w": 0.0} if view is None else lighting.view_bindings(view)
    if not placed:
        view_values = {k: v for k, v in view_values.items() if k not in lighting.VIEW_PLACEMENT}
    return {**colour_bands(look), **view_values} if traced else {**look.bindings(), **view_values}


def colour_bands(look: Look) -> dict:
    """The look's colour bands (``inputs`` type colorband): tables, not numbers a trace can
    follow, so they are bound as constants and a different band is another structure."""
    inputs = look.model.inputs
    return {n: v for n, v in look.bindings().items() if inputs[n].type == "colorband"}


def light_term_expression(look: Look, light: Light, view: View, index: int = 0,
                          placed: bool = True, traced: bool = False,
                          term: ir.Expr | None = None) -> ir.Expr:
    """One light's term of the shading (no ambient), as a color expression. placed False:
    the light's and viewer's placement are inputs (``placement_input(name, index)``).
    traced: the look's parameters are inputs (see ``shared_bindings``), and with placed
    False the light's settings too (``light_settings``). term: which of the model's
    per_light terms (default: its radiance)."""
    term = look.model.radiance if term is None else term
    values = {**shared_bindings(look, view, placed, traced), **lighting.light_bindings(light)}
    if placed:
        return substitute(term, values)
    left = lighting.LIGHT_PLACEMENT + (lighting.LIGHT_SETTINGS_OUTPUTS if traced else ())
    for name in left:
        del values[name]
    term = substitute(term, values)
    types = ir.inputs_of([term])
    return ir.replace_inputs([term], {name: ir.inp(placement_input(name, index), types[name])
                                      for name in left if name in types})[0]


def radiance_expression(look: Look, lights, view: View, shadowed=(), placed: bool = True,
                        traced: bool = False) -> ir.Expr:
    """The whole shading of one point as one color expression: ambient + sum over lights.

    shadowed: indices into ``lights`` whose term is multiplied by a per-point visibility
    (the varying scalar ``visibility_input(i)``: 0 in shadow, 1 lit). This product is the
    only place where shadows enter the shading; ambient is never multiplied.
    placed: False leaves the lights' and viewer's placement as inputs (``placement``).
    traced: the look's parameters are left inputs too.
    """
    model = look.model
    shared = shared_bindings(look, view, placed, traced)
    ambient = substitute(model.ambient, shared)
    if model.result is None:
        return _light_sum(look, lights, view, shadowed, placed, traced, model.radiance, ambient)
    # The model's result formula, fed the sums over the lights of the terms it reads
    result = substitute(model.result, shared)
    read = ir.inputs_of([result])
    sums = {models.AMBIENT_LIGHT: ambient}
    for name, term in model.terms.names.items():
        if models.summed_input(name) in read:
            zero = ir.const(0.0) if term.type == ir.SCALAR else ir.const((0.0,) * 3, term.type)
            sums[models.summed_input(name)] = _light_sum(look, lights, view, shadowed, placed,
                                                         traced, term, zero)
    return ir.replace_inputs([result], sums)[0]


def _light_sum(look, lights, view, shadowed, placed, traced, term, total):
    """``total`` plus the per-light ``term`` of every light (times its visibility where
    shadowed)."""
    for index, light in enumerate(lights):
        value = light_term_expression(look, light, view, index, placed, traced, term)
        if index in shadowed:
            value = ir.make("mul", value, ir.inp(visibility_input(index), ir.SCALAR))
        total = ir.make("add", total, value)
    return total


_frame_invariant: dict = {}


def frame_invariant(model) -> bool:
    """True when the model reads the position P only through the prelude's vectors to the
    lights and the viewer (every bundled model): its shading is then the same in any frame
    that keeps lengths, angles and handedness, so an object under a rotation and a
    translation can be shaded in its own space (``transform.Transform.rigid``). A model
    that reads P itself (a world-space pattern) is shaded in world space."""
    found = _frame_invariant.get(id(model))
    if found is None or found[0] is not model:
        position = ir.inp("P", ir.VECTOR)
        names = lighting.prelude().names
        relative = {id(node) for node in ir.walk([names["V"], names["to_light"]])
                    if any(a is position for a in node.args)}
        invariant = all(id(node) in relative or not any(a is position for a in node.args)
                        for node in ir.walk([model.radiance, model.ambient]))
        if len(_frame_invariant) > MODELS_KEPT:
            _frame_invariant.clear()
        found = _frame_invariant[id(model)] = (model, invariant)
    return found[1]
