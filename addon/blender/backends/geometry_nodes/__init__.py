"""The Geometry Nodes backend of the formula IR: live flat and Gouraud colours, no Python.

``apply_to_object(obj, model, frequency, ...)`` gives a mesh object a Geometry Nodes
modifier, last in its stack, named ``Shading Models (<model>, <Frequency>)``, which stores
the model's colour of the evaluated mesh in ``sm_gouraud`` (POINT, or CORNER where the mesh
has split normals) or ``sm_flat`` (CORNER, one colour per face, as the numpy pass stores
it); the material that shows the attribute is the software pass's
(``materials.ensure_software_pass_group``). One module per job:

``planning``       what the groups compute, in IR (no bpy): the shared group and one group
                   per light kind, rewritten for Blender's field evaluator
``groups``         finding and building the versioned node groups from those plans
``primitives``     node primitives: matrix columns and products, the rigid-transform Switch
``shadow_rays``    the numpy pass's shadow ray (self-hit and own-face rules) as Raycast nodes
``casters``        the scene's shadow casters, caster proxies carrying other modifiers
``modifier_tree``  the modifier's tree: world space, viewer, rigs, shading, shadows, store
``modifiers``      our modifier on objects: add, set inputs, current or not, remove
``ours``           which modifiers and trees are ours

Model parameters are modifier inputs: a parameter change sets an input, never rebuilds the
tree. Lights that cannot contribute when the modifier is built build no nodes; a light
added, deleted or retyped is picked up when the model is applied again (live mode does that,
see ``live``). Objects with the same model, frequency, normal domain, lights and shadow
casters share one modifier tree and its shading groups. docs/geometry-nodes.md has the rest.
"""

from .casters import (CASTER_PROP, REFUSED_PROP, Casters, Shadows,  # noqa: F401
                      caster_proxy, remove_unused_casters, scene_casters, shadow_setup,
                      sync_caster_stack)
from .groups import SHADOW_RAY_KIND  # noqa: F401
from .modifier_tree import (ATTRIBUTES, VIEW_MODES, ensure_modifier_tree, lighting_kind,  # noqa: F401
                            modifier_key)
from .modifiers import (ACTIVE_COLOR_PROP, apply_to_object, gouraud_domain, is_current,  # noqa: F401
                        remove_from_object, set_inputs, view_mode)
from .ours import (KEY_PROP, MODIFIER_KIND, is_our_modifier, modifier_name,  # noqa: F401
                   our_modifiers, shaded_names)
from ....core.node_plans import for_fields, light_plan, reads_view, shared_plan, variants  # noqa: F401
from .primitives import TREE  # noqa: F401
