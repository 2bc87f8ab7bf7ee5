"""What differs between the Blenders the extension supports (4.5 LTS to 5.3), in one place.

``DIFFERENCES`` is the table: each entry the first version that has it, what it is, and a
probe that asks the running Blender directly. The code reads an entry with ``has(name)``
(from the version, so nothing is built to find out); tests/blender/test_versions.py runs
every probe and checks it agrees with the version on each tested Blender, so a wrong
"since" fails there. Node sockets that move between versions are not listed here:
``sockets`` finds every socket by identifier or name on all of them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import bpy


@dataclass(frozen=True)
class Difference:
    since: tuple  # (major, minor): the first release that has it
    what: str
    probe: Callable[[], bool]  # True where the running Blender has it (may build data)


def _probe_unlisted_sockets() -> bool:
    tree = bpy.data.node_groups.new("sm probe", "GeometryNodeTree")
    try:
        compare = tree.nodes.new("FunctionNodeCompare")
        compare.data_type = "INT"
        return "A_INT" not in {s.identifier for s in compare.inputs}
    finally:
        bpy.data.node_groups.remove(tree)


def _probe_nodes_always() -> bool:
    material = bpy.data.materials.new("sm probe")
    try:
        return material.node_tree is not None
    finally:
        bpy.data.materials.remove(material)


DIFFERENCES = {
    "eevee_id": Difference(
        (5, 0), "EEVEE's engine id is BLENDER_EEVEE (BLENDER_EEVEE_NEXT in 4.2 to 4.5)",
        lambda: "BLENDER_EEVEE" in {e.identifier for e in
                                    bpy.types.RenderSettings.bl_rna.properties["engine"]
                                    .enum_items}),
    "nodes_always": Difference(
        (5, 0), "a new material or world has a node tree at once; reading or setting "
                "use_nodes is deprecated (to be removed in 6.0)", _probe_nodes_always),
    "shader_raycast": Difference(
        (5, 1), "the shader Raycast node (ShaderNodeRaycast): a shadow ray in a shader tree "
                "without OSL", lambda: hasattr(bpy.types, "ShaderNodeRaycast")),
    "modifier_inputs_rna": Difference(
        (5, 2), "a Geometry Nodes modifier's inputs are RNA properties "
                "(modifier.properties.inputs.<identifier>.value), no longer ID properties "
                "(modifier[identifier], which now raises)",
        lambda: "properties" in bpy.types.NodesModifier.bl_rna.properties),
    "unlisted_sockets": Difference(
        (5, 2), "a node with a dynamic declaration (Compare) lists only the sockets its mode "
                "uses, under new identifiers (integer A: A_INT before, A now)",
        _probe_unlisted_sockets),
}


#: The entries this Blender has, by its version (read once: ``has`` is on the live path).
_HAS = frozenset(name for name, entry in DIFFERENCES.items()
                 if bpy.app.version[:2] >= entry.since)


def has(name: str) -> bool:
    """Whether the running Blender has ``DIFFERENCES[name]`` (KeyError for no such entry)."""
    if name not in DIFFERENCES:
        raise KeyError(name)
    return name in _HAS


def eevee_engine() -> str:
    """EEVEE's engine id in this Blender."""
    return "BLENDER_EEVEE" if has("eevee_id") else "BLENDER_EEVEE_NEXT"


# -- a Geometry Nodes modifier's input values -------------------------------------------
# Keys are the interface item's identifier ("Socket_2"); before 5.2 the ID properties
# "<identifier>_use_attribute" and "<identifier>_attribute_name" sit beside each value,
# from 5.2 its "type" and "attribute_name" (keys "<identifier>:type", ...).

def modifier_input(modifier, identifier: str):
    """The value of ``modifier``'s input ``identifier``, or None if it has none."""
    if has("modifier_inputs_rna"):
        item = getattr(modifier.properties.inputs, identifier, None)
        return None if item is None else item.value
    return modifier.get(identifier)


def set_modifier_input(modifier, identifier: str, value) -> None:
    """Set ``modifier``'s input ``identifier`` (a key of ``modifier_input_values`` too)."""
    if has("modifier_inputs_rna"):
        name, _, field = identifier.partition(":")
        setattr(getattr(modifier.properties.inputs, name), field or "value", value)
    else:
        modifier[identifier] = value


def modifier_input_values(modifier) -> dict:
    """Every input setting of a Nodes modifier (values, and whether each reads an
    attribute and which), as plain values a copy can be given with ``set_modifier_input``."""
    found = {}
    if has("modifier_inputs_rna"):
        inputs = modifier.properties.inputs
        for prop in inputs.bl_rna.properties:
            item = getattr(inputs, prop.identifier, None)
            if prop.type != "POINTER" or item is None or not hasattr(item, "value"):
                continue
            found[prop.identifier] = _plain(item.value)
            for field in ("type", "attribute_name"):
                if hasattr(item, field):
                    found[f"{prop.identifier}:{field}"] = getattr(item, field)
        return found
    for key in modifier.keys():
        found[key] = _plain(modifier[key])
    return found


def _plain(value):
    if hasattr(value, "to_list"):
        return value.to_list()
    if hasattr(value, "__len__") and not isinstance(value, str) \
            and not isinstance(value, bpy.types.ID):
        return tuple(value)
    return value
