"""Which modifiers are ours: the name they are given and the key each carries (an ID
property naming its tree), so that nothing of the user's is taken for ours."""

from __future__ import annotations



from ....core import frequencies
from ....core.models import Model
from .. import nodes


FREQUENCY_LABELS = frequencies.LABELS
MODIFIER_KIND = "gn_modifier"

KEY_PROP = "sm_key"


# --------------------------------------------------------------------------------------
# Modifiers on objects
# --------------------------------------------------------------------------------------

def modifier_name(model: Model, frequency: str) -> str:
    return f"Shading Models ({model.name}, {FREQUENCY_LABELS[frequency]})"


def is_our_modifier(modifier) -> bool:
    group = getattr(modifier, "node_group", None)
    return modifier.type == "NODES" and group is not None and nodes.is_ours(group, MODIFIER_KIND)


def our_modifiers(obj) -> list:
    return [m for m in obj.modifiers if is_our_modifier(m)]


def shaded_names(scene, also=()) -> frozenset:
    """Names of the scene's objects that show (or, ``also``, are getting) our modifier
    (see ``scene_casters``)."""
    return frozenset([o.name for o in scene.objects if o.type == "MESH" and our_modifiers(o)]
                     + [o.name for o in also])
