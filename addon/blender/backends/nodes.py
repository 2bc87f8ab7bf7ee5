"""The shader-node backend of the formula IR: one node group per model.

A model's group (``SM <model name>``) computes *one light's* contribution, exactly the
expression the numpy pass evaluates (``core.shading``), node for node:

    inputs   the model's parameters (same names, defaults and ranges as its file; an enum
             is an Integer socket holding the choice index, a bool a Boolean socket), then
             the prelude's inputs (``lighting.PRELUDE_INPUTS``) under the same names:
             ``P`` and ``normal`` (wire Geometry > Position and Normal or True Normal),
             ``view_vector`` / ``view_w`` (a homogeneous view: Geometry > Incoming with
             w = 0 follows every camera and every ray), and the light's homogeneous
             ``light_vector`` / ``light_w``, ``light_color`` (radiant intensity times color,
             see ``lighting``), ``spot_*`` and ``light_is_*``.
    outputs  ``Radiance`` (this light's contribution, a color) and ``Ambient`` (the model's
             ambient term: a material adds it once, not once per light); for a model
             whose ``result`` formula is more than that sum (Blender Internal with a ramp
             on), also the per-light terms it sums, which ``ensure_result_group``'s group
             turns into the colour.

A look's colour bands are constants of its group (``ensure_group(model, resolved)``,
``node_plans.banded``): the group carries their digest (``sm_bands``) and equal bands share
it; every band off gives the group as it was before bands existed (docs/nodegroups.md).

The falloff: the prelude computes the attenuation from the model's ``falloff`` choice and
its coefficients (model inputs every model has, ``lighting.COMMON_INPUTS``); a sun,
``light_w = 0``, never falls off. The numpy pass folds the same prelude text.

Layout, for an artist who opens the group: every named term of the prelude and of the
model's formula is a labelled frame (``nl = dot(N, L)``); frames flow left to right by
which term reads which, and stack top to bottom when independent; inside a frame, nodes are
in columns by depth. Each frame reads the group inputs it needs from its own small Group
Input node, so no link runs across the tree. One node per interned IR node: common
subexpressions are computed once. Constants are socket values, not nodes.

Identity: ``group["sm_model"]`` is the model id and ``group["sm_version"]`` a hash of the
model's definition and of this emitter. ``ensure_group`` reuses a current group, rebuilds an
older one *in place* (keeping its interface sockets, so materials using it keep their links)
and never touches a group that lacks the property, whatever its name.
"""

from __future__ import annotations

import hashlib
import math

import bpy

from ...core import ir, lighting, operations
from ...core.models import AMBIENT_LIGHT, Model
from ...core.node_plans import (PRELUDE_SOCKETS, GroupPlan, band_plan, banded,  # noqa: F401
                                blend_plan, plan, result_plan, summed_terms)
from . import node_emitter

#: Bump when the emitted node structure changes: every group is then rebuilt on next use.
EMITTER_VERSION = 1

ID_PROP = "sm_model"
VERSION_PROP = "sm_version"
KIND_PROP = "sm_kind"  # "model" for model groups, other values for the helper groups
GROUP_PREFIX = "SM "


SOCKET_TYPES = {ir.SCALAR: "NodeSocketFloat", ir.VECTOR: "NodeSocketVector",
                 ir.COLOR: "NodeSocketColor"}

def model_version(model: Model) -> str:
    """A short hash of everything the group is built from."""
    digest = hashlib.sha256()
    if model.text:
        digest.update(model.text.encode())
    else:  # a Model made in code, not from a file
        digest.update(repr((model.id, model.inputs, model.radiance, model.ambient)).encode())
    for part in (str(EMITTER_VERSION), lighting.PRELUDE_TEXT):
        digest.update(part.encode())
    return digest.hexdigest()[:16]


def group_name(model: Model) -> str:
    return GROUP_PREFIX + model.name


# --------------------------------------------------------------------------------------
# Finding, reusing and rebuilding groups
# --------------------------------------------------------------------------------------

def is_ours(group, kind: str = "model") -> bool:
    return group.get(ID_PROP) is not None and group.get(KIND_PROP, "model") == kind


def find_group(model_id: str, kind: str = "model", tree_type: str = "ShaderNodeTree"):
    """Our group for ``model_id`` (a local one first), or None. A group without our
    identity property is never returned, whatever its name."""
    found = [g for g in bpy.data.node_groups
             if g.bl_idname == tree_type and is_ours(g, kind)
             and g.get(ID_PROP) == model_id]
    found.sort(key=lambda g: g.library is not None)
    return found[0] if found else None


def versioned_group(group_id: str, kind: str, name: str, version: str, build,
                    tree_type: str = "ShaderNodeTree", find=None):
    """Our group ``group_id`` of ``kind`` (``find()`` finds it where the id alone does
    not): reused when it was built at ``version``, else rebuilt in place by
    ``build(group)``, or made (named ``name``; a group linked from a library is never
    changed: a local one is made beside it). The one place that keeps our groups current."""
    group = find() if find is not None else find_group(group_id, kind, tree_type)
    if group is not None and group.get(VERSION_PROP) == version:
        return group
    if group is None or group.library is not None:
        group = bpy.data.node_groups.new(name, tree_type)
    build(group)
    group[ID_PROP] = group_id
    group[KIND_PROP] = kind
    group[VERSION_PROP] = version
    return group


#: On a group built for a look's colour bands: their digest (``node_plans.banded``).
BANDS_PROP = "sm_bands"
RESULT_KIND = "result"  # the group of a model's result formula (``ensure_result_group``)


def find_banded(group_id: str, kind: str, bands: str, tree_type: str = "ShaderNodeTree"):
    """Our group ``group_id`` of ``kind`` built for the bands ``bands`` ("" for none: a
    group with no bands property), a local one first, or None."""
    found = [g for g in bpy.data.node_groups
             if g.bl_idname == tree_type and is_ours(g, kind) and g.get(ID_PROP) == group_id
             and g.get(BANDS_PROP, "") == bands]
    found.sort(key=lambda g: g.library is not None)
    return found[0] if found else None


def banded_version(version: str, bands: str) -> str:
    return version if not bands else hashlib.sha256(f"{version}:{bands}".encode()).hexdigest()[:16]


def ensure_banded(group_id: str, kind: str, name: str, version: str, bands: str, build):
    """``versioned_group`` for a group built for the bands ``bands`` (a digest, or ""),
    found by it and named after it: equal bands share a group, a look with every band off
    has the group it had before bands existed."""
    def built(group):
        build(group)
        if bands:
            group[BANDS_PROP] = bands
        elif BANDS_PROP in group:
            del group[BANDS_PROP]

    label = f"{name} (ramps {bands[:6]})" if bands else name
    return versioned_group(group_id, kind, label, banded_version(version, bands), built,
                           find=lambda: find_banded(group_id, kind, bands))


def ensure_group(model: Model, resolved: dict | None = None):
    """The current node group of ``model`` for a look's parameters ``resolved`` (their
    colour bands are constants of the group, ``node_plans.banded``; None: the defaults):
    reused, rebuilt in place, or made."""
    built, bands = banded(model, resolved)
    return ensure_banded(model.id, "model", group_name(model), model_version(model), bands,
                         lambda group: build_group(group, built))


def ensure_result_group(model: Model, resolved: dict | None = None):
    """``SM <model> Result``: the model's ``result`` formula (how the lights' sums become
    the colour), for a model whose ``summed_terms`` are not empty with these bands; None
    otherwise."""
    built, bands = banded(model, resolved)
    if not summed_terms(built):
        return None

    def build(group):
        p = result_plan(built, "grouped")
        wanted = [("OUTPUT", "Radiance", "NodeSocketColor")]
        wanted += [("INPUT", n, socket_type(built.inputs[n]) if n in built.inputs
                    else SOCKET_TYPES[t]) for n, t in p.inputs.items()]
        sockets = sync_interface(group, wanted)
        for name in p.inputs:
            if name in built.inputs:
                configure_input(sockets[("INPUT", name)], built.inputs[name])
            else:
                sockets[("INPUT", name)].description = PRELUDE_SOCKETS.get(
                    name, "the sum over the lights of the group's output of this name"
                    if name != AMBIENT_LIGHT else "the group's Ambient output")
        group.nodes.clear()
        TreeEmitter(group, p).emit()

    return ensure_banded(model.id, RESULT_KIND, f"{group_name(model)} Result",
                         model_version(model), bands, build)



def sync_interface(tree, wanted: list) -> dict:
    """Make ``tree``'s interface hold exactly ``wanted`` = [(in_out, name, socket_type)],
    in order, keeping matching sockets (so links into group nodes survive a rebuild).
    Returns (in_out, name) -> interface socket."""
    types = {(in_out, name): socket_type for in_out, name, socket_type in wanted}
    existing = {}
    for item in list(tree.interface.items_tree):
        key = (getattr(item, "in_out", None), item.name)
        keep = (item.item_type == "SOCKET" and key not in existing
                and types.get(key) == item.socket_type)
        if keep:
            existing[key] = item
        else:
            tree.interface.remove(item)
    sockets = {}
    for in_out, name, socket_type in wanted:
        item = existing.get((in_out, name))
        if item is None:
            item = tree.interface.new_socket(name, in_out=in_out, socket_type=socket_type)
        sockets[(in_out, name)] = item
    # Order: outputs first then inputs, each in the wanted order (Blender lists outputs first).
    position = 0
    for in_out in ("OUTPUT", "INPUT"):
        for w_in_out, name, _ in wanted:
            if w_in_out == in_out:
                tree.interface.move(sockets[(in_out, name)], position)
                position += 1
    return sockets


def configure_input(item, spec) -> None:
    """Default, range and tooltip of a model parameter's socket."""
    description = spec.description
    if spec.type == "color":
        item.default_value = (*spec.default, 1.0)
    elif spec.type == "bool":
        item.default_value = bool(spec.default)
    elif spec.type == "enum":
        item.default_value = spec.choices.index(spec.default)
        item.min_value, item.max_value = 0, len(spec.choices) - 1
        description = (f"{description} [" +
                       ", ".join(f"{i} = {c}" for i, c in enumerate(spec.choices)) + "]")
    else:
        number = int if spec.type == "int" else float  # an Integer socket takes ints only
        item.default_value = number(spec.default)
        if math.isfinite(spec.min):
            item.min_value = number(spec.min)
        if math.isfinite(spec.max):
            item.max_value = number(spec.max)
        if spec.soft_max is not None:
            description += f" (slider range up to {spec.soft_max:g})"
    if spec.type == "color" and (math.isfinite(spec.max) or spec.soft_max is not None):
        top = spec.max if math.isfinite(spec.max) else spec.soft_max
        description += f" (each channel {spec.min:g} to {top:g})"
    item.description = description[:255]


def socket_type(spec) -> str:
    return {"color": "NodeSocketColor", "float": "NodeSocketFloat", "bool": "NodeSocketBool",
            "enum": "NodeSocketInt", "int": "NodeSocketInt"}[spec.type]


def build_group(group, model: Model) -> None:
    """(Re)build ``group``'s interface and nodes for ``model``."""
    p = plan(model, "grouped")
    wanted = [("OUTPUT", name, SOCKET_TYPES[expr.type]) for name, expr in p.outputs.items()]
    for name, spec in model.inputs.items():
        wanted.append(("INPUT", name, socket_type(spec)))
    for name in PRELUDE_SOCKETS:
        wanted.append(("INPUT", name, SOCKET_TYPES[lighting.PRELUDE_INPUTS[name]]))
    sockets = sync_interface(group, wanted)
    for name, spec in model.inputs.items():
        configure_input(sockets[("INPUT", name)], spec)
    for name, tip in PRELUDE_SOCKETS.items():
        item = sockets[("INPUT", name)]
        item.description = tip
        if name in ("P", "normal", "view_vector", "light_vector", "spot_direction"):
            item.default_value = (0.0, 0.0, 0.0) if name != "spot_direction" else (0, 0, -1)
        if name in ("P", "normal"):
            item.hide_value = True
    sockets[("INPUT", "view_vector")].default_value = (0.0, 0.0, 1.0)
    sockets[("INPUT", "light_w")].default_value = 1.0
    sockets[("INPUT", "light_color")].default_value = (1.0, 1.0, 1.0, 1.0)
    sockets[("OUTPUT", "Radiance")].description = "This light's contribution (linear radiance)"
    sockets[("OUTPUT", "Ambient")].description = "The ambient term: add it once per material"
    group.nodes.clear()
    TreeEmitter(group, p).emit()
    if hasattr(group, "description"):  # shown as the group's tooltip
        group.description = f"{model.name}: {model.summary}"[:255]


# --------------------------------------------------------------------------------------
# The ramp operations' sub-groups
# --------------------------------------------------------------------------------------

#: Bump when a ramp sub-group's structure changes (with EMITTER_VERSION in their version).
RAMP_GROUPS_VERSION = 1
BLEND_KIND = "ramp_blend"  # ``ensure_blend_group``
BAND_KIND = "colorband"  # ``ensure_band_group``
#: A Geometry Nodes tree's colours travel as vectors (as ``geometry_nodes.groups``' sockets).
FIELD_SOCKET_TYPES = {**SOCKET_TYPES, ir.COLOR: "NodeSocketVector"}


class TreeEmitter(node_emitter.TreeEmitter):
    """``node_emitter.TreeEmitter`` with the ramp operations as group nodes: a blend whose
    mode is a socket instances ``ensure_blend_group`` (one group for every such blend), a
    colour band of a "grouped" plan ``ensure_band_group`` (one group per band): a few
    hundred nodes less in each tree, where Blender's cost of adding a node or a link grows
    with the tree (docs/nodegroups.md, *Ramps*)."""

    def subgroup(self, expr):
        if expr.op == "ramp_blend":
            return None if expr.args[0].is_const else ensure_blend_group(self.tree.bl_idname)
        if self.plan.colorbands == "grouped":
            return ensure_band_group(*expr.args[:2])
        return None


def _emit_helper(group, p: GroupPlan, socket_types) -> None:
    wanted = [("OUTPUT", n, socket_types[e.type]) for n, e in p.outputs.items()]
    wanted += [("INPUT", n, socket_types[t]) for n, t in p.inputs.items()]
    sync_interface(group, wanted)
    group.nodes.clear()
    node_emitter.TreeEmitter(group, p).emit()


def ensure_blend_group(tree_type: str = "ShaderNodeTree"):
    """``SM Ramp Blend`` (``SM GN Ramp Blend`` in Geometry Nodes): 2.79's ramp_blend of the
    mode ``Blend`` (its index, a socket: ``node_plans.blend_plan``), one per file."""
    types = FIELD_SOCKET_TYPES if tree_type == "GeometryNodeTree" else SOCKET_TYPES
    name = "SM GN Ramp Blend" if tree_type == "GeometryNodeTree" else "SM Ramp Blend"
    return versioned_group(BLEND_KIND, BLEND_KIND, name,
                           f"{EMITTER_VERSION}:{RAMP_GROUPS_VERSION}:{BLEND_KIND}",
                           lambda group: _emit_helper(group, blend_plan(), types), tree_type)


def ensure_band_group(band: ir.Expr, interpolation: ir.Expr):
    """``SM Colour Band (<interpolation>, <n> stops) (ramps <digest>)``: a constant band's
    colour and alpha at ``Fac``, 2.79's do_colorband in nodes (``node_plans.band_plan``),
    one per band and interpolation, found by their digest (``BANDS_PROP``)."""
    digest = hashlib.sha256(repr((band.value, interpolation.value)).encode()).hexdigest()[:12]
    label = operations.COLORBAND_INTERPOLATIONS[int(interpolation.value)]
    return ensure_banded(BAND_KIND, BAND_KIND,
                         f"{GROUP_PREFIX}Colour Band ({label}, {len(band.value)} stops)",
                         f"{EMITTER_VERSION}:{RAMP_GROUPS_VERSION}:{BAND_KIND}", digest,
                         lambda group: _emit_helper(group, band_plan(band, interpolation),
                                                    SOCKET_TYPES))


# --------------------------------------------------------------------------------------
# Inspection helpers (tests, benchmark)
# --------------------------------------------------------------------------------------

def node_count(group) -> int:
    """Nodes that compute something (not frames, group inputs or outputs)."""
    return sum(1 for n in group.nodes
               if n.bl_idname not in ("NodeFrame", "NodeGroupInput", "NodeGroupOutput", "NodeReroute"))


def ensure_all(models) -> dict:
    """Groups for every model: model id -> group."""
    return {model.id: ensure_group(model) for model in models}
