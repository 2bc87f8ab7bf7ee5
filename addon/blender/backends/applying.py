"""Applying looks to objects and taking them back: ``apply`` gives every material slot of
every object a generated material (``materials.build_material``) and, for live flat and
Gouraud, the Geometry Nodes modifier; ``refresh_live`` re-applies what live mode asks;
``revert`` gives each slot back exactly the material it had.

What is kept for revert lives in the file, so it survives save and reopen: the *record*
``sm_applied`` on the owner of each slot (the object for an object-linked slot, else its
mesh or curve data): for each slot apply filled, ID pointers to the generated material and
to the slot's own material (absent when the slot was empty), and how many empty slots apply
added. Ownership comes from that record only: a slot's material is ours when it *is* the
material the record names for that slot (the same datablock, not a name): a copy of a
generated material, a renamed one put in the slot, or a user's material carrying our custom
properties is the user's, never emptied or deleted. The record is validated when read: an
entry that is not pointers to materials is ignored, never trusted or raised on. Applying on
top of a generated material starts again from *its* original, so applying twice, or another
model, then reverting, still gives the originals back. Generated materials in a record that
nothing uses any more are removed; so are light rigs no material uses.
"""

from __future__ import annotations

import bpy
import idprop

from ...core import frequencies, models as model_files
from ...core.models import Model
from . import geometry_nodes, nodes, pixel_shadows
from ..reading import scene as scene_io
from .light_rigs import ensure_light_rig
from .materials import (ATTRIBUTES, FREQUENCY_PROP, GENERATED_PROP, ORIGINAL_PROP,
                        build_material, look_problem, material_look, params_from_material,
                        store_bands)


#: Who computes the flat and gouraud colours: a Geometry Nodes modifier (live, no Python)
#: or the numpy pass (``software_pass.shade``, stored on the mesh).
BACKENDS = ("geometry_nodes", "software")


RECORD_PROP = "sm_applied"


# --------------------------------------------------------------------------------------
# The record of what apply made: the only source of ownership
# --------------------------------------------------------------------------------------

def _slot_owner(obj, index):
    """The ID whose material list holds slot ``index``: the object (link 'OBJECT') or its
    data."""
    return obj if obj.material_slots[index].link == "OBJECT" else obj.data


def _record(owner) -> dict:
    """The validated record on ``owner``: {'slots': {index: (generated, original or None)},
    'added': n}. Entries that are not what apply writes (pointers to materials, a
    non-negative whole number) are left out: a file can carry anything here."""
    found = {"slots": {}, "added": 0}
    record = owner.get(RECORD_PROP) if owner is not None else None
    if not isinstance(record, idprop.types.IDPropertyGroup):
        return found
    slots = record.get("slots")
    if isinstance(slots, idprop.types.IDPropertyGroup):
        for key, entry in slots.items():
            if not (key.isdigit() and isinstance(entry, idprop.types.IDPropertyGroup)):
                continue
            generated, original = entry.get("generated"), entry.get("original")
            if isinstance(generated, bpy.types.Material) and (
                    original is None or isinstance(original, bpy.types.Material)) \
                    and generated != original:
                found["slots"][int(key)] = (generated, original)
    added = record.get("added")
    if isinstance(added, int) and not isinstance(added, bool) and added > 0:
        found["added"] = added
    return found


def _write_record(owner, slots=None, added=None) -> None:
    """Set entries of ``owner``'s record: slots {index: (generated, original) or None to
    drop}, added (a count); an empty record is removed."""
    current = _record(owner)
    for index, entry in (slots or {}).items():
        if entry is None:
            current["slots"].pop(index, None)
        else:
            current["slots"][index] = entry
    if added is not None:
        current["added"] = added
    if not current["slots"] and not current["added"]:
        if owner.get(RECORD_PROP) is not None:
            del owner[RECORD_PROP]
        return
    entries = {}
    for index, (generated, original) in current["slots"].items():
        entries[str(index)] = {"generated": generated,
                               **({"original": original} if original is not None else {})}
    owner[RECORD_PROP] = {"slots": entries, "added": current["added"]}


def _ours(obj, index):
    """(generated, original or None) when slot ``index`` of ``obj`` holds the very material
    the record says apply made for it; else None (the slot's material is the user's)."""
    slot = obj.material_slots[index]
    entry = _record(_slot_owner(obj, index))["slots"].get(index)
    if entry is None or slot.material is None or slot.material != entry[0]:
        return None
    return entry


def original_material(obj, index):
    """The user's material behind slot ``index``: the recorded original when the slot holds
    our generated material, else the slot's own material (None for an empty slot)."""
    entry = _ours(obj, index)
    return entry[1] if entry is not None else obj.material_slots[index].material


def _original_of_slot(obj, index):
    """(original material or None, True) for a slot holding our generated material;
    (its material, False) else."""
    entry = _ours(obj, index)
    if entry is not None:
        return entry[1], True
    return obj.material_slots[index].material, False


def _lit_objects(scene):
    """Light objects that render and can contribute (as scene.scene_lights decides)."""
    from ..reading.scene import scene_lights

    bpy.context.view_layer.update()
    lights, _ = scene_lights(scene)
    names = {light.name for light in lights}
    return [obj for obj in scene.objects if obj.type == "LIGHT" and obj.name in names]


# --------------------------------------------------------------------------------------
# apply / revert
# --------------------------------------------------------------------------------------

def _model(model) -> Model:
    return model_files.lookup(model, colorbands=True)


def _slots_capable(obj) -> bool:
    return obj.data is not None and hasattr(obj.data, "materials")


def _why_not_applicable(obj) -> str:
    if not _slots_capable(obj):
        return "has no material slots (not a mesh, curve or text)"
    if obj.data.library is not None:
        return "its data is linked from a library"
    return ""


def _validated_starts(objects, model, params) -> dict:
    """Every slot's resolved parameters (its Principled BSDF read, ``params`` on top), by
    original material name (None: an empty slot). A value the model refuses (a NaN
    Roughness, say) is a ValueError naming the object and material, before any change."""
    starts = {None: model.resolve(params)}
    for obj in objects:
        if _why_not_applicable(obj):
            continue
        for index in range(len(obj.material_slots)):
            original, _ = _original_of_slot(obj, index)
            key = original.name_full if original is not None else None
            if key in starts:
                continue
            start = params_from_material(model, original)
            start.update(params or {})
            try:
                starts[key] = model.resolve(start)
            except ValueError as exc:
                cause = look_problem(material_look(original)) or str(exc)
                raise ValueError(f"{obj.name}, material {original.name}: {cause}; nothing "
                                 "was changed") from None
    return starts


def apply(objects, model, frequency: str = "phong", params: dict | None = None,
          scene=None, shadows=None, backend: str = "geometry_nodes") -> dict:
    """Give every material slot of ``objects`` a generated material of ``model``.

    shadows (per pixel: phong, flat_normal): None gives each light with Cast Shadow an OSL
    shadow node, True every light, False none (the classic formula alone).
    backend (flat and gouraud only): "geometry_nodes" computes the colours live in a
    Geometry Nodes modifier (``geometry_nodes``; mesh objects only, the parameters of the
    object's first slot; shadows as the numpy pass, apart from the casters a warning
    names: instances, and other objects showing live colours);
    "software" shows what the numpy pass (``shade``) stored.
    Returns a report: {'materials': names made, 'lights': light names used,
    'shadowed': lights with a shadow node, 'warnings': [...], 'skipped': [(object name,
    reason)]}. Raises ValueError for an unknown frequency, backend, model, parameter or
    shadows choice before anything is changed.
    """
    objects = scene_io.usable_or_raise(objects)
    model = _model(model)
    frequencies.check(frequency)
    if scene_io.check_shadows(shadows):
        raise ValueError(scene_io.check_shadows(shadows))
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {', '.join(BACKENDS)}; got {backend!r}")
    live = frequency in ATTRIBUTES and backend == "geometry_nodes"
    starts = _validated_starts(objects, model, params)  # raises before anything changes
    scene = scene or bpy.context.scene
    lights = _lit_objects(scene) if frequency not in ATTRIBUTES or live else []
    casting = [light.name for light in lights
               if (light.data.use_shadow if shadows is None else shadows)]
    shadowed = frozenset(casting) if frequency not in ATTRIBUTES else frozenset()
    warnings = [pixel_shadows.warning(scene)] if shadowed and pixel_shadows.warning(scene) else []
    casters = geometry_nodes.scene_casters(scene, geometry_nodes.shaded_names(
        scene, [o for o in objects if o.type == "MESH"])) if live and casting else None
    left_out = {}  # caster -> why the live colours cannot see it (geometry_nodes.Shadows)
    pixel_shadows.failures.clear()
    for light in lights:  # once per call; every material below shares these rigs
        ensure_light_rig(light, rebuild=True,
                         tree_type=geometry_nodes.TREE if live else "ShaderNodeTree")
    made: dict = {}  # original material (or None) -> generated material, for this call
    replaced = set()
    skipped = []
    for obj in objects:
        why_not = _why_not_applicable(obj)
        if not why_not and live and obj.type != "MESH":
            why_not = "live flat and Gouraud colours need a mesh object"
        if why_not:
            skipped.append((obj.name, why_not))
            continue
        if not live:
            geometry_nodes.remove_from_object(obj)
        if len(obj.material_slots) == 0:
            obj.data.materials.append(None)
            _write_record(obj.data, added=_record(obj.data)["added"] + 1)
        for index, slot in enumerate(obj.material_slots):
            current = slot.material
            original, was_generated = _original_of_slot(obj, index)
            key = original.name_full if original is not None else None
            if was_generated and current.name_full in {m.name_full for m in made.values()}:
                continue  # already done in this call (a shared mesh or material)
            generated = made.get(key)
            if generated is None:
                resolved = starts[key]
                label = original.name if original is not None else "empty slot"
                generated = build_material(model, frequency, resolved, lights,
                                           f"SM {model.name} | {label}", shadowed)
                store_bands(generated, model, resolved)
                generated[GENERATED_PROP] = model.id
                generated[FREQUENCY_PROP] = frequency
                if original is not None:
                    generated[ORIGINAL_PROP] = original
                made[key] = generated
            if was_generated:
                replaced.add(current.name_full)
            slot.material = generated
            _write_record(_slot_owner(obj, index), slots={index: (generated, original)})
        if live:
            first, _ = _original_of_slot(obj, 0)
            _, setup = geometry_nodes.apply_to_object(
                obj, model, frequency,
                starts[first.name_full if first is not None else None],
                lights, scene, shadows, casters)
            for name, why in setup.left_out:
                left_out.setdefault(f"{name} ({why})", []).append(obj.name)
    for caster, receivers in left_out.items():
        warnings.append(f"live flat and Gouraud colours: {caster} casts no shadow on "
                        f"{', '.join(receivers)} there (Bake Software Pass has it)")
    _remove_unused(replaced)
    if pixel_shadows.failures:
        warnings.append(pixel_shadows.NO_SOCKETS.format(", ".join(sorted(set(pixel_shadows.failures)))))
    return {"materials": [m.name for m in made.values()],
            "lights": [light.name for light in lights], "shadowed": sorted(shadowed),
            "warnings": warnings, "skipped": skipped}


def refresh_live(objects, model, frequency: str, params: dict | None = None,
                 scene=None, shadows=None) -> dict:
    """Live mode for objects showing our Geometry Nodes modifier: a parameter change sets
    the modifier's inputs; a changed model, frequency, normal domain, set of lights that
    contribute, light type, camera kind, casting lights (``shadows``, as ``apply``) or
    shadow casters applies again (rebuilding only the trees that changed). Returns
    {'inputs': objects whose inputs were set, 'rebuilt': re-applied}."""
    objects = scene_io.usable_or_raise(objects)
    model = _model(model)
    scene = scene or bpy.context.scene
    starts = _validated_starts(objects, model, params)
    lights = _lit_objects(scene)
    casters = geometry_nodes.scene_casters(scene) if any(
        light.data.use_shadow if shadows is None else shadows for light in lights) else None
    stale, fresh = [], []
    for obj in objects:
        current = _ours(obj, 0) is not None if obj.material_slots else False
        first, _ = _original_of_slot(obj, 0) if current else (None, None)
        slot = first.name_full if first is not None else None
        if current and geometry_nodes.is_current(obj, model, frequency, lights, scene,
                                                  shadows, casters, starts.get(slot)):
            geometry_nodes.set_inputs(geometry_nodes.our_modifiers(obj)[0], model, starts[slot])
            fresh.append(obj)
        else:
            stale.append(obj)
    if stale:
        apply(stale, model, frequency, params, scene=scene, shadows=shadows)
    return {"inputs": len(fresh), "rebuilt": len(stale)}


def revert(objects) -> dict:
    """Put back the material every slot had before ``apply`` (also after save and reopen);
    remove the slots apply added; remove generated materials nothing uses any more.
    Ownership is the record's (``_ours``): a slot whose material is not the one apply put
    there (the user replaced it, with a copy of ours or anything else) is left as it is and
    listed in 'kept'. Returns {'restored': slots, 'kept': [(object, slot, material)]}."""
    restored, replaced, kept = 0, set(), []
    for obj in scene_io.usable_or_raise(objects):
        geometry_nodes.remove_from_object(obj)
        if not _slots_capable(obj):
            continue
        for index, slot in enumerate(obj.material_slots):
            owner = _slot_owner(obj, index)
            entry = _record(owner)["slots"].get(index)
            if entry is None:
                continue
            generated, original = entry
            if slot.material is not None and slot.material == generated:
                slot.material = original
                restored += 1
            elif slot.material is not None:  # the user's choice since apply: theirs
                kept.append((obj.name, index, slot.material.name))
            replaced.add(generated.name_full)  # ours: removed below if nothing uses it
            _write_record(owner, slots={index: None})
        data = obj.data
        added = _record(data)["added"] if data.library is None else 0
        if added:
            mats = data.materials
            if len(mats) <= added and all(m is None for m in mats):
                mats.clear()  # (pop leaves the object's own slot count behind; clear does not)
            else:
                for _ in range(min(added, len(mats))):
                    if mats[-1] is None:
                        mats.pop()
            _write_record(data, added=0)
    _remove_unused(replaced)
    return {"restored": restored, "kept": kept}


def _remove_unused(names) -> None:
    """Remove the generated materials among ``names`` (only ever names taken from our
    records) that nothing uses, then every node group of ours (model groups, light rigs)
    that nothing uses: Blender would keep them until save, and drop them on save (an
    unused datablock without a fake user is not saved)."""
    for name in names:
        material = bpy.data.materials.get(name)
        if material is not None and material.users == 0 and not material.use_fake_user:
            bpy.data.materials.remove(material)
    unused = True
    while unused:  # a group inside a removed group has no user left: go round again
        unused = [g for g in bpy.data.node_groups
                  if g.get(nodes.ID_PROP) is not None and g.users == 0 and g.library is None]
        for group in unused:
            bpy.data.node_groups.remove(group)
    geometry_nodes.remove_unused_casters()  # the shadow casters those groups read


def generated_materials():
    """The generated materials in the slots of this file's objects, by our records."""
    found = {}
    for obj in bpy.data.objects:
        for index in range(len(obj.material_slots) if _slots_capable(obj) else 0):
            entry = _ours(obj, index)
            if entry is not None:
                found.setdefault(entry[0].name_full, entry[0])
    return list(found.values())
