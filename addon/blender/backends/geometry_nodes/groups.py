"""Finding and building the backend's versioned node groups: the shared and per-light
shading groups (from ``planning``'s plans) and the static helper groups (shadow ray, caster
size), each rebuilt when what it is built from changes."""

from __future__ import annotations

import hashlib

import bpy

from ....core import ir
from ....core.models import Model
from .. import nodes
from .ours import KEY_PROP
from ....core.node_plans import light_plan, result_plan, shared_plan
from .primitives import TREE, link, new_node


SHARED_KIND = "gn_shared"

RESULT_KIND = "gn_result"

LIGHT_GROUP_KIND = "gn_light"


#: Bump when the emitted structure changes: every tree is rebuilt on next use.
GN_EMITTER_VERSION = 5

# --------------------------------------------------------------------------------------
# Finding and building our trees
# --------------------------------------------------------------------------------------

def find_tree(kind: str, key: str):
    for group in bpy.data.node_groups:
        if group.bl_idname == TREE and group.library is None and nodes.is_ours(group, kind) \
                and group.get(KEY_PROP) == key:
            return group
    return None

def tree_version(model: Model, key: str) -> str:
    digest = hashlib.sha256(nodes.model_version(model).encode())
    digest.update(f"{GN_EMITTER_VERSION}:{key}".encode())
    return digest.hexdigest()[:16]

def ensure_tree(kind: str, key: str, name: str, model: Model, build):
    """The tree of ``kind`` for ``key``: reused when current, rebuilt in place otherwise."""
    def keyed(group):
        build(group)
        group[KEY_PROP] = key

    return nodes.versioned_group(model.id, kind, name, tree_version(model, key), keyed, TREE,
                                 find=lambda: find_tree(kind, key))

def parameter_sockets(model: Model) -> list:
    return [("INPUT", name, nodes.socket_type(spec)) for name, spec in model.inputs.items()]

FIELD_SOCKETS = {ir.SCALAR: "NodeSocketFloat", ir.VECTOR: "NodeSocketVector",
                  ir.COLOR: "NodeSocketVector"}

def plan_group(kind_prop: str, key: str, name: str, model: Model, make_plan):
    """A group emitted from ``make_plan()`` by the shared emitter (``nodes.TreeEmitter``)."""

    def build(group):
        p = make_plan()
        # colours travel as vectors: Vector Math computes them, and a Color socket (four
        # floats) between two of them is a conversion per point, twice (about 1 ms per
        # million points each way); parameters keep their Color sockets (single values)
        wanted = [("OUTPUT", n, FIELD_SOCKETS[e.type]) for n, e in p.outputs.items()]
        wanted += [("INPUT", n, nodes.socket_type(model.inputs[n]) if n in model.inputs
                    else FIELD_SOCKETS[t]) for n, t in p.inputs.items()]
        sockets = nodes.sync_interface(group, wanted)
        for in_out, socket_name, _ in wanted:
            item = sockets[(in_out, socket_name)]
            if in_out == "INPUT" and socket_name in model.inputs:
                nodes.configure_input(item, model.inputs[socket_name])
            elif in_out == "INPUT":
                item.description = nodes.PRELUDE_SOCKETS.get(
                    socket_name, "a value every light reads, computed once per point")
        group.nodes.clear()
        nodes.TreeEmitter(group, p).emit()

    return ensure_tree(kind_prop, key, name, model, build)

def banded_key(model: Model, bands: str) -> str:
    """The start of a tree's key: the model, and the digest of the bands it was built for
    (``node_plans.banded``; none with every band off, as before bands existed)."""
    return model.id + (f"|bands:{bands}" if bands else "")


def banded_name(name: str, bands: str) -> str:
    return f"{name} (ramps {bands[:6]})" if bands else name


def ensure_shared_group(model: Model, kinds, view_w: float, unit_normals: bool = False,
                        bands: str = ""):
    """``SM GN <model> shared``: per point, what every light reads (N, V, ...) and the
    ambient term; ``(unit normals)``: the same for a rigid transform (``shared_plan``).
    ``model``: the one ``node_plans.banded`` gives for the look, ``bands`` its key."""
    kinds = tuple(sorted(set(kinds)))
    key = (f"{banded_key(model, bands)}|shared|{','.join(kinds)}|{view_w:g}"
           + ("|unit" if unit_normals else ""))
    name = f"SM GN {model.name} shared" + (" (unit normals)" if unit_normals else "")
    return plan_group(SHARED_KIND, key, banded_name(name, bands), model,
                       lambda: shared_plan(model, kinds, view_w, unit_normals))

def ensure_light_group(model: Model, kind: str, view_w: float, falloff: str | None = None,
                       bands: str = ""):
    """``SM GN <model> (<kind> light)``: one light's radiance (or the terms the model's
    result formula sums); one group per light kind (and falloff variant), instanced once
    per light."""
    key = f"{banded_key(model, bands)}|{kind}|{view_w:g}|{falloff or ''}"
    label = f"{kind.lower()} light" + (f", {falloff.replace('_', ' ')}" if falloff else "")
    return plan_group(LIGHT_GROUP_KIND, key, banded_name(f"SM GN {model.name} ({label})", bands),
                       model, lambda: light_plan(model, kind, view_w, falloff))

def ensure_result_group(model: Model, bands: str):
    """``SM GN <model> result``: the model's result formula on the lights' sums
    (``node_plans.result_plan``, its bands as ColorRamp nodes)."""
    return plan_group(RESULT_KIND, f"{banded_key(model, bands)}|result",
                      banded_name(f"SM GN {model.name} result", bands), model,
                      lambda: result_plan(model, "nodes"))

def lights_key(light_objects) -> str:
    return ";".join(f"{o.name}:{o.data.type}" for o in light_objects)

SHADOW_RAY_KIND = "gn_shadow_ray"

CASTER_SIZE_KIND = "gn_caster_size"

def ensure_static_group(kind: str, name: str, sockets, build):
    """A group that depends on nothing but this emitter (one per file): the shadow ray
    and caster size groups, instanced per caster (a tree's node count, and so Blender's
    per-link cost, stays small: the same maths inline took a minute to build for four
    lights and three casters)."""
    def made(group):
        nodes.sync_interface(group, sockets)
        group.nodes.clear()
        build(group, new_node(group, "NodeGroupInput", (-800, 0)).outputs,
              new_node(group, "NodeGroupOutput", (3600, 0)).inputs)
        group[KEY_PROP] = kind

    return nodes.versioned_group(kind, kind, name, f"{GN_EMITTER_VERSION}:{kind}", made, TREE,
                                 find=lambda: find_tree(kind, kind))

def group_node(tree, group, location, label, frame, **links):
    node = new_node(tree, "GeometryNodeGroup", location, label)
    node.node_tree = group
    node.parent = frame
    for name, source in links.items():
        link(tree, source, node.inputs[name.replace("_", " ").title()
                                         if name != "min_distance" else "Min Distance"])
    return node
