"""What the node backends' groups compute, in IR: the shader group's plan, the Geometry
Nodes backend's variants and per-light / shared cut (every value a light group reads from
the shared group is one of its outputs), and ``for_fields``, which must keep the values."""

import numpy as np
import pytest

from addon.core import bundled, ir, lighting, node_plans
from addon.core.program import Lowering, Program

WIDTHS = {ir.SCALAR: 1, ir.VECTOR: 3, ir.COLOR: 3}


def evaluate(exprs, seed=0, n=500):
    """(len(exprs), n, 3) the expressions at n random points: every input random and varying
    (vectors in [-1, 1], scalars in [0, 1]: the light's kind constants included), the same
    inputs for every call with one seed."""
    inputs = {}
    for name, type_ in sorted(ir.inputs_of(exprs).items()):
        rng = np.random.default_rng([seed, sum(map(ord, name))])
        low = 0.0 if type_ == ir.SCALAR else -1.0
        inputs[name] = rng.uniform(low, 1.0, (n, WIDTHS[type_]))
    widths = {name: a.shape[1] for name, a in inputs.items()}
    out = []
    for expr in exprs:
        lowering = Lowering(varying=widths)
        program = Program.compile(list(lowering.lower(expr)))
        used = {name: inputs[name] for name in program.varying}
        values = program.run(used, n, np.float64)
        out.append(np.broadcast_to(values[:, :3] if values.shape[1] >= 3 else values, (n, 3)))
    return np.array(out)


def at_defaults(model, exprs):
    """The expressions with the model's inputs at their defaults (constants)."""
    defaults = model.resolve({})
    constants = {n: ir.const(s.binding(defaults[n]), s.ir_type) for n, s in model.inputs.items()}
    return ir.replace_inputs(exprs, constants)


def test_the_shader_groups_plan_has_the_outputs_the_terms_and_the_sockets():
    model = bundled()["blinn_phong"]
    plan = node_plans.plan(model)
    assert list(plan.outputs) == list(node_plans.OUTPUTS) == ["Radiance", "Ambient"]
    assert plan.outputs["Radiance"] is model.radiance
    names = [name for name, _, _ in plan.terms]
    assert names[:len(lighting.prelude().names)] == list(lighting.prelude().names)
    assert names[-1] == "ambient" and set(model.terms.names) <= set(names)
    assert all(len(label) <= 63 for _, _, label in plan.terms)  # Blender's frame labels
    assert set(plan.inputs) == set(model.inputs) | set(node_plans.PRELUDE_SOCKETS)


def test_variants_and_light_inputs():
    model = bundled()["blinn_phong"]
    assert node_plans.variants(model, "SUN") == [None]
    assert node_plans.variants(model, "POINT") == [None, node_plans.FAST_FALLOFF]
    assert node_plans.light_input("light_color", 0) == "light_color 1"
    assert not node_plans.reads_view(bundled()["lambert"])
    assert node_plans.reads_view(bundled()["phong"])


def test_for_fields_writes_normalize_as_a_product_with_the_inverse_length():
    v = ir.inp("P", ir.VECTOR)
    (rewritten,) = node_plans.for_fields([ir.make("normalize", v)])
    assert rewritten.op == "mul" and rewritten.args[0] is v
    assert rewritten.args[1].op == "div" and rewritten.args[1].args[1].op == "length"


@pytest.mark.parametrize("model_id", ["lambert", "phong", "blinn_phong", "cook_torrance"])
def test_for_fields_keeps_the_values(model_id):
    model = bundled()[model_id]
    radiance, _, terms = node_plans.model_terms(model, 0.0)
    roots = at_defaults(model, [radiance] + [e for _, e, _ in terms])
    before = evaluate(roots)
    rewritten = node_plans.for_fields(roots)
    assert rewritten[0] is not roots[0]  # the radiance was rewritten
    after = evaluate(rewritten)
    assert np.isfinite(before).all() and np.abs(before[0]).max() > 0.01  # not zero everywhere
    np.testing.assert_allclose(after, before, rtol=1e-9, atol=1e-12)


def test_split_product_finds_a_per_point_scalar_times_a_single_value_colour():
    s, c = ir.inp("P", ir.VECTOR), ir.inp("tint", ir.COLOR)
    scalar = ir.make("dot", s, s)

    def varies(e):
        return any(n.op == "input" and n.value in node_plans.VARYING for n in ir.walk([e]))

    assert node_plans.split_product(ir.make("mul", c, scalar), varies) == (scalar, c)
    assert node_plans.split_product(ir.make("mul", s, scalar), varies) is None  # s varies
    assert node_plans.split_product(ir.make("add", c, c), varies) is None


@pytest.mark.parametrize("kind", ["POINT", "SUN", "SPOT", "AREA"])
def test_a_light_group_reads_only_its_sockets_and_the_shared_groups_outputs(kind):
    model = bundled()["blinn_phong"]
    shared = node_plans.shared_plan(model, [kind], 0.0)
    assert list(shared.outputs)[0] == "Ambient"
    for falloff in node_plans.variants(model, kind):
        light = node_plans.light_plan(model, kind, 0.0, falloff)
        assert list(light.outputs) == ["Radiance"]
        own = set(model.inputs) | {"P", "normal", "view_vector"} | set(node_plans.LIGHT_SOCKETS)
        from_shared = set(light.inputs) - own
        assert from_shared and from_shared <= set(shared.outputs)
        # every light reads where it is and its colour; a spot its cone too
        read = set(node_plans.LIGHT_SOCKETS) if kind == "SPOT" else {"light_vector",
                                                                      "light_color"}
        assert read <= set(light.inputs)
