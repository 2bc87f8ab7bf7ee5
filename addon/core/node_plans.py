"""What the node backends' groups compute, in IR (no bpy): the plan of a model's shader
group (its outputs and its named terms, for the frames) and, for the Geometry Nodes
backend, that plan with the view bound, one variant per light kind and falloff, rewritten
for Blender's field evaluator (``for_fields``: fewer per-point operations, the same values)
and cut into a shared group (what no light reads) and one group per light kind.
``blender.nodes`` and ``blender.geometry_nodes`` emit these plans as node trees."""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from dataclasses import dataclass, field

from . import ir, lighting, models, operations
from .lighting import Light
from .models import Model

#: The group's prelude inputs, in order, with their tooltips. (The falloff is the model's
#: own inputs: the prelude computes the attenuation from them.)
PRELUDE_SOCKETS = {
    "P": "Surface position, world space: connect Geometry > Position",
    "normal": "Surface normal, world space: Geometry > Normal (smooth) or True Normal (flat)",
    "view_vector": "Towards the viewer: Geometry > Incoming (with view_w = 0), or a camera "
                   "position (with view_w = 1)",
    "view_w": "0: view_vector is a direction; 1: it is the viewer's position",
    "light_vector": "The light's position (light_w = 1) or the unit direction towards it "
                    "(a sun, light_w = 0)",
    "light_w": "1 for a light with a position, 0 for a sun",
    "light_color": "Radiant intensity times color: P/(4 pi) color for a point or spot of P "
                   "watts, P/pi for an area light, the strength for a sun",
    "spot_direction": "The way a spot or area light points (its -Z axis)",
    "spot_cos_half_angle": "cos(spot size / 2)",
    "spot_smooth": "1 / ((1 - cos(size/2)) spot blend): the cone edge's slope",
    "light_is_spot": "1 for a spot light (masked by its cone)",
    "light_is_area": "1 for an area light (a cosine lobe around spot_direction)",
}

OUTPUTS = ("Radiance", "Ambient")


# --------------------------------------------------------------------------------------
# The shader group's plan
# --------------------------------------------------------------------------------------

@dataclass
class GroupPlan:
    """What a model's group computes: outputs (name -> Expr) and the named terms, in order,
    each (name, Expr, label) for the frames."""

    outputs: dict
    terms: list = field(default_factory=list)
    inputs: dict = field(default_factory=dict)  # input name -> ir type, in socket order
    #: How its colour-band operations become nodes (``for_nodes``): "nodes" a ColorRamp
    #: node, "grouped" a group node of the band's expansion (``band_plan``).
    colorbands: str = "nodes"


# --------------------------------------------------------------------------------------
# Colour bands: a look's bands baked into the groups, and the ramp operations as nodes
# --------------------------------------------------------------------------------------

#: The length of a bands digest (``banded``): what a band's groups are keyed by.
BANDS_KEY_LENGTH = 12
#: ``banded``'s results kept (live mode asks for every object on every update; binding
#: Blender Internal's bands and folding its formulas takes 25-50 ms).
BANDED_CACHE_SIZE = 32
_banded_cache: "OrderedDict[tuple, tuple]" = OrderedDict()


def band_interpolations(model: Model, band: str) -> set:
    """The inputs a colour-band operation on ``band`` reads as its interpolation (a node's
    property, not a socket: baked with the band)."""
    return {n.args[1].value for n in ir.walk([model.radiance, *(
        [model.result] if model.result is not None else [])])
        if n.op in models.COLORBAND_OPERATIONS and n.args[0].op == "input"
        and n.args[0].value == band and n.args[1].op == "input"}


def banded(model: Model, resolved: dict | None = None) -> tuple:
    """(the model the node groups are built from, its bands key) for a look's parameter
    values ``resolved`` (canonical, as ``Model.resolve`` gives them; missing ones take
    their defaults). A band whose switch ``use_x`` is off is folded away as
    ``models.without_colorbands`` does; a band that is on is a constant of the groups, with
    its interpolation, and the key is a digest of those values: looks with equal bands
    share their groups, and with every band off the key is "" and the model is
    ``without_colorbands``'s, today's groups. The ramp's other inputs (its input, blend
    mode and factor) stay sockets."""
    bands = [n for n, s in model.inputs.items() if s.type == "colorband"]
    if not bands:
        return model, ""
    resolved = resolved or {}

    def value(name):
        spec = model.inputs[name]
        return spec.validate(resolved.get(name, spec.default))

    on = [b for b in bands if "use_" + b in model.inputs and value("use_" + b)]
    baked = {}  # the values the groups are built for: the bands that are on
    for band in on:
        baked[band] = value(band)
        for name in sorted(band_interpolations(model, band)):
            baked[name] = value(name)
    key = (id(model), tuple(on), tuple(baked.items()))
    cached = _banded_cache.get(key)
    if cached is not None and cached[0] is model:
        _banded_cache.move_to_end(key)
        return cached[1]
    if not on:
        result = models.without_colorbands(model), ""
    else:
        values = {**models.colorband_defaults(model, [b for b in bands if b not in on]),
                  **baked, **{"use_" + band: True for band in on}}
        digest = hashlib.sha256(repr((on, sorted(baked.items()))).encode()).hexdigest()
        result = models.bind(model, values), digest[:BANDS_KEY_LENGTH]
    _banded_cache[key] = (model, result)
    while len(_banded_cache) > BANDED_CACHE_SIZE:
        _banded_cache.popitem(last=False)
    return result


class _IRComponents(operations.Components):
    """``operations.Components`` building IR: each scalar operation an ``ir.make`` (so
    what is constant folds), a band's stops as (position, RGB constant, alpha constant),
    so its colour is computed with colour operations, as one vector per node."""

    def op(self, name, *args):
        return ir.make(name, *(a if isinstance(a, ir.Expr) else ir.const(a) for a in args))

    def stop_values(self, stops) -> tuple:
        return tuple((float(s[0]), ir.const(s[1:4], ir.COLOR), ir.const(s[4])) for s in stops)


#: The modes whose Mix node is not 2.79's ramp_blend (tests/blender/test_ramp_blend_modes.py
#: measures each): built from 2.79's formula instead.
REBUILT_BLEND_MODES = ("lighten",)


def _blend(mode: int, base, fac, color) -> ir.Expr:
    """ramp_blend of a known mode: LIGHTEN as 2.79's max(fac c, base) per channel (Vector
    Math), the others the IR node the emitters make a Mix node of."""
    if operations.RAMP_BLEND_MODES[mode] == "lighten":
        return ir.make("max", ir.make("mul", fac, color), base)
    return ir.make("ramp_blend", ir.const(float(mode)), base, fac, color)


def blend_choice(mode, base, fac, color) -> ir.Expr:
    """ramp_blend of a mode read from a socket: one blend per mode, chosen by selects as
    ``Components`` chooses (what ``blend_plan``'s group computes)."""
    chosen = _blend(len(operations.RAMP_BLEND_MODES) - 1, base, fac, color)
    for k in range(len(operations.RAMP_BLEND_MODES) - 2, -1, -1):
        chosen = ir.make("select", ir.make("eq", mode, ir.const(float(k))),
                         _blend(k, base, fac, color), chosen)
    return chosen


def band_expansion(band: ir.Expr, interpolation: ir.Expr, x: ir.Expr) -> tuple:
    """(RGB, alpha) of 2.79's do_colorband on a constant band, in IR (``Components``)."""
    if not (band.is_const and interpolation.is_const):
        raise ValueError("a colour band in a node tree must be a constant (banded)")
    return _IRComponents().colorband(band.value, interpolation.value, x)


def for_nodes(roots, colorbands: str = "nodes", blends: str = "grouped") -> list:
    """``roots`` with the ramp operations in the forms the node emitters make: a blend of
    a known mode its Mix node (or, for REBUILT_BLEND_MODES, 2.79's formula); of a mode
    read from a socket, with ``blends`` "grouped", left as it is (the emitters make it a
    group node of ``blend_plan``, one group for every use) or, "expanded", one per mode
    chosen by selects (``blend_choice``; the emitters make ``luminance`` a dot product
    with ``operations.LUMINANCE_WEIGHTS``, in the same order of sums); a colour band,
    with ``colorbands`` "nodes", the ColorRamp node (Geometry Nodes evaluates it as 2.79
    did), "expanded", 2.79's do_colorband in Math, Vector Math and Mix nodes
    (``operations.Components.colorband``: Cycles reads a ColorRamp node from a table of
    256 entries, not the band), or "grouped", left as it is for a group node holding
    that expansion (``band_plan``: one group per band, every lookup of it an instance),
    unless the expansion is a constant (a band of one stop)."""

    def lower(node, args):
        if node.op == "ramp_blend":
            mode, base, fac, color = args
            if mode.is_const:
                return _blend(int(mode.value), base, fac, color)
            if blends == "grouped":
                return ir.make(node.op, *args)
            return blend_choice(mode, base, fac, color)
        if node.op in models.COLORBAND_OPERATIONS and colorbands in ("expanded", "grouped"):
            rgb, alpha = band_expansion(*args)
            expanded = rgb if node.op == "colorband" else alpha
            if colorbands == "grouped" and not expanded.is_const:
                return ir.make(node.op, *args)
            return expanded
        same = all(a is b for a, b in zip(args, node.args))
        return node if same else ir.make(node.op, *args)

    rebuilt: dict[int, ir.Expr] = {}
    for node in ir.walk(list(roots)):
        args = tuple(rebuilt[id(a)] for a in node.args)
        rebuilt[id(node)] = lower(node, args) if node.args else node
    return [rebuilt[id(r)] for r in roots]


def summed_terms(model: Model) -> list:
    """The per_light terms whose sums over the lights the model's ``result`` formula
    reads, in formula order: [] when there is no result formula or it is the lights' sum
    plus ambient (as with every ramp off), so the groups are then as without it."""
    if model.result is None or model.result is ir.make(
            "add", ir.inp(models.summed_input("radiance"), ir.COLOR),
            ir.inp(models.AMBIENT_LIGHT, ir.COLOR)):
        return []
    read = ir.inputs_of([model.result])
    return [n for n in model.terms.names if models.summed_input(n) in read]


def result_plan(model: Model, colorbands: str = "nodes") -> GroupPlan:
    """The ``result`` formula as a group: output ``Radiance``; inputs the sums it reads
    (``sum_<term>``), ``ambient_light``, the parameters and prelude inputs it reads."""
    radiance = for_nodes([model.result], colorbands)[0]
    prelude, prelude_lines = lighting.prelude(), lighting.PRELUDE_TEXT.splitlines()
    terms = [(n, prelude.names[n], _label(n, prelude_lines[prelude.lines[n] - 1], prelude.names[n]))
             for n in ("N", "V")]
    lines = model.text.splitlines()
    formula = model.result_terms
    for name, expr in formula.names.items():
        number = formula.lines.get(name)
        line = lines[number - 1] if number and number <= len(lines) else ""
        terms.append((name, for_nodes([expr], colorbands)[0], _label(name, line, expr)))
    read = ir.inputs_of([radiance])
    inputs = {n: s.ir_type for n, s in model.inputs.items() if n in read}
    inputs.update({models.summed_input(n): model.terms[n].type for n in summed_terms(model)})
    inputs[models.AMBIENT_LIGHT] = ir.COLOR
    inputs.update({n: t for n, t in lighting.PRELUDE_INPUTS.items() if n in read})
    return GroupPlan({"Radiance": radiance}, terms, inputs, colorbands)


#: The inputs of a ramp-blend group (``blend_plan``): ramp_blend's arguments, in order.
BLEND_INPUTS = {"Blend": ir.SCALAR, "Base": ir.COLOR, "Factor": ir.SCALAR, "Color": ir.COLOR}


def blend_plan() -> GroupPlan:
    """The group of a ramp_blend whose mode is a socket (``Blend``, the mode's index):
    ``Color`` = ``blend_choice``, one frame per mode. It depends on no model or band: one
    group serves every such blend of every look."""
    mode, base, fac, color = (ir.inp(n, t) for n, t in BLEND_INPUTS.items())
    terms = [(name, _blend(k, base, fac, color), name)
             for k, name in enumerate(operations.RAMP_BLEND_MODES)]
    return GroupPlan({"Color": blend_choice(mode, base, fac, color)}, terms, dict(BLEND_INPUTS))


def band_plan(band: ir.Expr, interpolation: ir.Expr) -> GroupPlan:
    """The group of a constant colour band: ``Color`` and ``Alpha`` of 2.79's
    do_colorband at the input ``Fac`` (``band_expansion``)."""
    x = ir.inp("Fac", ir.SCALAR)
    rgb, alpha = band_expansion(band, interpolation, x)
    name = operations.COLORBAND_INTERPOLATIONS[int(interpolation.value)]
    return GroupPlan({"Color": rgb, "Alpha": alpha},
                     [("colour", rgb, f"{name}, {len(band.value)} stops: colour"),
                      ("alpha", alpha, "alpha")], {"Fac": ir.SCALAR})


def _label(name: str, line: str, expr: ir.Expr) -> str:
    text = line.strip() if line.strip().startswith(name) else f"{name} = {expr!r}"
    return text if len(text) <= 63 else text[:60] + "..."


def plan(model: Model, colorbands: str = "expanded") -> GroupPlan:
    """The expressions and terms of ``model``'s group (a model ``banded`` gives, when it
    has colour bands): outputs ``Radiance``, ``Ambient`` and each of ``summed_terms``
    under its term's name; the ramp operations as ``for_nodes`` makes them."""
    prelude = lighting.prelude()
    prelude_lines = lighting.PRELUDE_TEXT.splitlines()
    model_lines = model.text.splitlines()
    named = []  # (name, expr, label)
    for name, expr in prelude.names.items():
        line = prelude_lines[prelude.lines[name] - 1] if prelude.lines.get(name) else ""
        named.append((name, expr, _label(name, line, expr)))
    for name, expr in model.terms.names.items():
        number = model.terms.lines.get(name)
        line = model_lines[number - 1] if number and number <= len(model_lines) else ""
        named.append((name, expr, _label(name, line, expr)))
    named.append(("ambient", model.ambient, "ambient"))

    outputs = dict(zip(OUTPUTS, (model.radiance, model.ambient)))
    outputs.update({name: model.terms[name] for name in summed_terms(model)})
    exprs = for_nodes(list(outputs.values()) + [e for _, e, _ in named], colorbands)
    outputs = dict(zip(outputs, exprs))
    terms = [(n, e, label) for (n, _, label), e in zip(named, exprs[len(outputs):])]
    inputs = {n: s.ir_type for n, s in model.inputs.items()}
    inputs.update({n: lighting.PRELUDE_INPUTS[n] for n in PRELUDE_SOCKETS})
    return GroupPlan(outputs, terms, inputs, colorbands)



# --------------------------------------------------------------------------------------
# The Geometry Nodes backend's plans
# --------------------------------------------------------------------------------------

#: Prelude inputs that the light rig gives per light (renamed per light in the IR).
LIGHT_SOCKETS = ("light_vector", "light_color", "spot_direction", "spot_cos_half_angle",
                 "spot_smooth")

#: Prelude inputs fixed by the light's kind: bound as constants, so the IR folds them.
KIND_CONSTANTS = ("light_w", "light_is_spot", "light_is_area")

def light_input(name: str, index: int) -> str:
    return f"{name} {index + 1}"

# --------------------------------------------------------------------------------------
# What the groups compute (pure IR)
# --------------------------------------------------------------------------------------

def light_outputs(group_plan: GroupPlan) -> dict:
    """What a light group gives per light: the terms the model's result formula sums
    (``summed_terms``), or else its ``Radiance``."""
    summed = {n: e for n, e in group_plan.outputs.items() if n not in OUTPUTS}
    return summed or {"Radiance": group_plan.outputs["Radiance"]}


def light_terms(model: Model, view_w: float, outputs=None):
    """The model's plan (``plan``, its bands as ColorRamp nodes) with ``view_w`` bound:
    (its ``outputs(plan)``, default ``light_outputs``: what a light group gives per light,
    ambient, terms)."""
    base = plan(model, "nodes")
    view = {"view_w": ir.const(float(view_w))}
    per_light = (outputs or light_outputs)(base)
    count = len(per_light)
    exprs = ir.replace_inputs(list(per_light.values()) + [base.outputs["Ambient"]]
                              + [e for _, e, _ in base.terms], view)
    terms = [(name, e, label) for (name, _, label), e in zip(base.terms, exprs[count + 1:])]
    return dict(zip(per_light, exprs[:count])), exprs[count], terms


def model_terms(model: Model, view_w: float):
    """The model's plan (``plan``) with ``view_w`` bound: (radiance, ambient, terms)."""
    outputs, ambient, terms = light_terms(
        model, view_w, lambda base: {"Radiance": base.outputs["Radiance"]})
    return outputs["Radiance"], ambient, terms

#: The falloff a light group may be specialized for (see ``variants``).
FAST_FALLOFF = "inverse_square"

def variants(model: Model, kind: str) -> list:
    """The falloffs to build light groups for: None (any, read from the ``falloff``
    input) and, for lights that fall off, the physical inverse square bound as a constant
    (``1 / (r r)`` instead of ``1 / (c + l r + q r^2)``: a *Switch* on the input picks it,
    and a Switch on a single value evaluates only the branch it takes)."""
    if kind == "SUN" or "falloff" not in model.inputs:
        return [None]
    return [None, FAST_FALLOFF]

def radiance_for_kind(outputs: dict, terms, kind: str, falloff: str | None = None, model=None):
    """The per-light outputs and terms for one light of ``kind`` (its kind's inputs bound,
    and the ``falloff`` choice when given), rewritten for fields (``for_fields``). A term
    that the binding changed is named for the variant (``attenuation_linear (sun)``), so
    the shared group never gives two variants' different values one name."""
    constants = lighting.light_bindings(Light(kind, 1.0))
    mapping = {n: ir.const(constants[n]) for n in KIND_CONSTANTS}
    qualifier = kind.lower()
    if falloff is not None:
        mapping["falloff"] = ir.const(float(model.inputs["falloff"].choices.index(falloff)))
        qualifier += f", {falloff}"
    count = len(outputs)
    bound = ir.replace_inputs(list(outputs.values()) + [e for _, e, _ in terms], mapping)
    exprs = for_fields(bound, count)
    return dict(zip(outputs, exprs[:count])), [
        (n if b is old else f"{n} ({qualifier})", e, label)
        for (n, old, label), b, e in zip(terms, bound[count:], exprs[count:])]

# --------------------------------------------------------------------------------------
# Lowering for fields (pure IR): fewer per-point operations, the same values
# --------------------------------------------------------------------------------------

#: The inputs that vary from point to point in a modifier's tree; everything else (model
#: parameters, the light rigs' outputs, the camera) is a single value, computed once.
VARYING = frozenset({"P", "normal"})

def for_fields(roots, outputs: int = 1) -> list:
    """``roots`` (the first ``outputs`` are what a group gives, the radiance, the rest its
    terms) rewritten so that Blender's
    field evaluator does less per point; the values are the same up to float rounding, and
    a product's sign, so its zeros, exactly. Measured per million points (bpy 5.0.1, CPU):
    a float3 add 0.5 ms, a Scale 0.66, a dot product 1.3, a length 1.9, a scalar operation
    0.15, Vector Math *Normalize* 3.7-4.1. So, from the radiance down (nodes only the terms
    read are rewritten alike):

    - ``normalize(v)`` is ``v * (1 / length(v))`` (about 2.8 ms; both give 0 for a zero
      vector: Math > Divide gives 0 for 1 / 0), the numpy pass's own lowering of it;
    - a product of colours or vectors is regrouped: its single-value factors multiplied
      together once (free), its per-point scalars together (scalar products), and one float3
      product for each (``kd * max(n.l, 0) * (light_color * attenuation)`` was three float3
      products per point, is one); a per-point sum of two such products times the rest is
      distributed (Blinn-Phong's ``(diff + spec) * E``: three float3 operations, not
      five; a sum, not a difference, whose terms cancel less often). Not done: ``dot(a, v * s)`` as ``dot(a, v) * s`` (one float3 product fewer,
      0.66 ms): it reorders a sum that cancels at the terminator, where the numpy pass,
      which does not do it either, would differ by more than the agreement allows
      (``program.REWRITES``' note)."""
    roots = list(roots)
    uses: dict[int, int] = {}
    for node in ir.walk(roots[:outputs]):
        for a in node.args:
            uses[id(a)] = uses.get(id(a), 0) + 1
    keep = []  # the Exprs made here stay alive, so no id is reused while the memos live
    varying: dict[int, bool] = {}

    def varies(e: ir.Expr) -> bool:
        if id(e) not in varying:
            for node in ir.walk([e]):
                if id(node) not in varying:
                    keep.append(node)
                    varying[id(node)] = (node.value in VARYING if node.op == "input"
                                         else any(varying[id(a)] for a in node.args))
        return varying[id(e)]

    def single_use(e: ir.Expr) -> bool:
        return uses.get(id(e), 0) == 1

    def product(factors):
        result = None
        for f in factors:
            result = f if result is None else ir.make("mul", result, f)
        return result

    memo: dict[int, ir.Expr] = {}

    def rewrite(e: ir.Expr) -> ir.Expr:
        if id(e) in memo:
            return memo[id(e)]
        if e.op == "normalize":
            v = rewrite(e.args[0])
            new = ir.make("mul", v, ir.make("div", ir.const(1.0), ir.make("length", v)))
        elif e.op == "mul" and e.type != ir.SCALAR and varies(e):
            leaves = []

            def leaves_of(node):
                found = []
                for a in node.args:
                    found += leaves_of(a) if a.op == "mul" and single_use(a) else [a]
                return found

            def collect(node):
                leaves.extend(rewrite(a) for a in leaves_of(node))

            collect(e)
            originals = {id(r): o for o, r in zip(leaves_of(e), leaves)}
            wide = [f for f in leaves if f.type != ir.SCALAR]
            scalars = [f for f in leaves if f.type == ir.SCALAR]
            once = [f for f in wide if not varies(f)]
            per_point = [f for f in wide if varies(f)]
            if once:  # single-value scalars go into the single-value colour, for free
                once += [f for f in scalars if not varies(f)]
                scalars = [f for f in scalars if varies(f)]
            else:  # per-point scalars first, the single ones last, then one float3 product
                scalars = [f for f in scalars if varies(f)] + \
                          [f for f in scalars if not varies(f)]
            parts = [split_product(a, varies) for a in per_point[0].args] \
                if len(per_point) == 1 and per_point[0].op == "add" \
                and single_use(originals[id(per_point[0])]) else [None]
            if None not in parts:  # (a s + b t) u = (a u) s + (b u) t: 3 float3 ops, not 5
                new = ir.make(per_point[0].op, *(
                    ir.make("mul", product([f for f in (product(scalars), s) if f is not None]),
                            product(once + [w])) for s, w in parts))
            else:
                new = product([f for f in (product(scalars), product(once)) if f is not None]
                              + per_point)
        elif e.args:
            args = tuple(rewrite(a) for a in e.args)
            new = e if all(n is o for n, o in zip(args, e.args)) else ir.make(e.op, *args)
        else:
            new = e
        keep.append(new)
        memo[id(e)] = new
        return new

    for node in ir.walk(roots):  # children first: no deep recursion
        rewrite(node)
    return [memo[id(r)] for r in roots]

def shared_name(expr: ir.Expr, names: dict) -> str:
    name = names.get(id(expr))
    if name is not None:
        return name
    return "shared " + hashlib.sha256(repr(expr).encode()).hexdigest()[:6]

def light_frontier(outputs) -> list:
    """The light-independent nodes that light-dependent nodes of ``outputs`` (a light
    group's) read (N, V, ...), in walk order: computed once per point in the shared group,
    inputs of each light's group."""
    depends: set[int] = set()
    frontier: dict[int, ir.Expr] = {}
    for node in ir.walk(list(outputs)):
        if node.op == "input" and node.value in LIGHT_SOCKETS:
            depends.add(id(node))
        elif any(id(a) in depends for a in node.args):
            depends.add(id(node))
            for a in node.args:
                if id(a) not in depends and a.op not in ("const", "input"):
                    frontier[id(a)] = a
    for radiance in outputs:
        if id(radiance) not in depends and radiance.op not in ("const", "input"):
            frontier[id(radiance)] = radiance  # a model whose radiance ignores the light
    return list(frontier.values())

def plan_inputs(model: Model, used: dict, extra: dict) -> dict:
    """Socket order: model parameters, P, normal, view_vector, then ``extra``."""
    inputs = {n: s.ir_type for n, s in model.inputs.items() if n in used}
    for name in ("P", "normal", "view_vector"):
        if name in used:
            inputs[name] = lighting.PRELUDE_INPUTS[name]
    inputs.update({n: t for n, t in extra.items() if n in used})
    return inputs

def light_plan(model: Model, kind: str, view_w: float,
               falloff: str | None = None) -> GroupPlan:
    """One light of ``kind`` (and ``falloff``, see ``variants``): outputs
    ``light_outputs`` (``Radiance``, or the terms a result formula sums); inputs the
    parameters and prelude inputs it reads, the light's sockets (``LIGHT_SOCKETS``) and
    the shared values it reads (``shared_plan``'s outputs, by name)."""
    outputs, ambient, terms = light_terms(model, view_w)
    outputs, terms = radiance_for_kind(outputs, terms, kind, falloff, model)
    names = {id(e): n for n, e, _ in terms}
    cut = {e: ir.inp(shared_name(e, names), e.type)
           for e in light_frontier(outputs.values())}
    count = len(outputs)
    exprs = ir.replace_nodes(list(outputs.values()) + [e for _, e, _ in terms], cut)
    outputs = dict(zip(outputs, exprs[:count]))
    kept = [(n, e, f"{label}") for (n, _, label), e in zip(terms, exprs[count:])
            if e.op not in ("const", "input")]
    used = ir.inputs_of(list(outputs.values()))
    extra = {node.value: node.type for node in cut.values()}
    extra.update({n: lighting.PRELUDE_INPUTS[n] for n in LIGHT_SOCKETS})
    return GroupPlan(outputs, kept, plan_inputs(model, used, extra))

def split_product(e: ir.Expr, varies):
    """(per-point scalar, single-value colour or vector) when ``e`` is their product, else
    None."""
    if e.op != "mul":
        return None
    a, b = e.args
    if b.type == ir.SCALAR:
        a, b = b, a
    if a.type == ir.SCALAR and b.type != ir.SCALAR and not varies(b):
        return a, b
    return None

def unit_normal_mapping() -> dict:
    """``N = normalize(normal)`` (as ``for_fields`` writes it) -> ``normal``: for a rigid
    transform the normals are Blender's own, unit length already (the numpy pass skips the
    normalize there too, ``Transform.keeps_unit_normals``)."""
    normal = ir.inp("normal", lighting.PRELUDE_INPUTS["normal"])
    return {for_fields([ir.make("normalize", normal)])[0]: normal}

def shared_plan(model: Model, kinds, view_w: float,
                unit_normals: bool = False) -> GroupPlan:
    """What every light reads and does not depend on the light (N, V, ...), once per
    point, and the ambient term: outputs ``Ambient`` then the shared values by name.
    ``unit_normals``: the normals are unit length (``unit_normal_mapping``); the outputs
    keep their names, so the light groups are the same."""
    per_light, ambient, base_terms = light_terms(model, view_w)
    outputs = {"Ambient": ambient}
    terms = {}
    for kind in dict.fromkeys(kinds):
        for falloff in variants(model, kind):
            kind_outputs, kind_terms = radiance_for_kind(per_light, base_terms, kind, falloff,
                                                         model)
            names = {id(e): n for n, e, _ in kind_terms}  # as light_plan names them
            for expr in light_frontier(kind_outputs.values()):
                outputs.setdefault(shared_name(expr, names), expr)
            for term in kind_terms:
                terms.setdefault(id(term[1]), term)
    if unit_normals:
        mapping = unit_normal_mapping()
        names = list(outputs)
        outputs = dict(zip(names, ir.replace_nodes(list(outputs.values()), mapping)))
        term_list = list(terms.values())
        exprs = ir.replace_nodes([e for _, e, _ in term_list], mapping)
        terms = {id(e): (n, e, label) for (n, _, label), e in zip(term_list, exprs)}
    roots = list(outputs.values())
    reachable = {id(n) for n in ir.walk(roots)}
    kept = [(n, e, label) for n, e, label in terms.values() if id(e) in reachable]
    return GroupPlan(outputs, kept, plan_inputs(model, ir.inputs_of(roots), {}))

def reads_view(model: Model) -> bool:
    """True when the model's colour depends on where the viewer is."""
    base = plan(model)
    return "view_vector" in ir.inputs_of(list(base.outputs.values()))
