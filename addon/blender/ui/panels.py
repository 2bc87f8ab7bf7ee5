"""The Shading Models panels: a tab in the 3D Viewport's sidebar and one in the Material
properties, drawing the same thing (``draw_shading``)."""

from __future__ import annotations

import bpy

from . import library
from ..backends import pixel_shadows
from ..reading import colour_bands
from .properties import band_node, effective, params_attr

LIGHT_ICONS = {"POINT": "LIGHT_POINT", "SUN": "LIGHT_SUN", "SPOT": "LIGHT_SPOT",
               "AREA": "LIGHT_AREA"}


def draw_shading(layout, context):
    scene = context.scene
    selected = list(context.selected_objects)
    meshes = [o for o in selected if o.type == "MESH"]
    active = context.active_object

    if not selected:
        layout.label(text="Select one or more meshes", icon="INFO")
    else:
        others = len(selected) - len(meshes)
        text = f"{len(meshes)} mesh{'es' if len(meshes) != 1 else ''} selected"
        layout.label(text=text + (f", {others} other skipped" if others else ""),
                     icon="OBJECT_DATA")

    settings = effective(active, scene)
    column = layout.column()
    if active is not None and active.type == "MESH":
        column.prop(active.sm_settings, "override", text=f"Own Settings for {active.name}")
    column.prop(settings, "model")
    column.prop(settings, "frequency")
    column.prop(scene.sm_settings, "shadows")
    kind, text = pixel_shadows.shadow_support(scene, settings.frequency)
    column.label(text=text, icon="CHECKMARK" if kind == "exact" else "INFO")
    if kind == "none" and scene.sm_settings.shadows != "OFF":
        column.operator("scene.sm_enable_osl", icon="SHADING_RENDERED")  # Enable Shadows

    model = library.registry().models.get(settings.model)
    if model is not None:
        box = layout.box()
        box.label(text=f"{model.name} ({model.year})" if model.year else model.name)
        params = getattr(settings, params_attr(model.id))
        choices = {n: getattr(params, n) for n, s in model.inputs.items() if s.type == "enum"}
        used = model.used_inputs(choices)  # as 2.79's panel: only what the choices read
        hidden = hidden_band_settings(model, params)
        for name, spec in model.inputs.items():
            if name not in used or name in hidden:
                continue
            if spec.type == "colorband":
                _draw_band(box, params, name, spec)
            else:
                box.prop(params, name)

    lights = [o for o in scene.objects if o.type == "LIGHT"]
    box = layout.box()
    box.label(text=f"Lights ({len(lights)})" if lights else "No lights: ambient only",
              icon="LIGHT" if lights else "ERROR")
    for light in lights:
        data = light.data
        unit = "W/m\u00b2" if data.type == "SUN" else "W"
        hidden = light.hide_render or not light.visible_get()
        box.label(text=f"{light.name}: {data.energy:g} {unit}" + (" (hidden)" if hidden else ""),
                  icon=LIGHT_ICONS.get(data.type, "LIGHT"))

    column = layout.column(align=True)
    row = column.row(align=True)
    row.operator("object.sm_apply_model", icon="SHADING_RENDERED")
    row.operator("object.sm_match_material", icon="EYEDROPPER")
    fitted = settings.id_data.get("sm_fit_message")  # operators.FIT_MESSAGE_PROP
    if fitted:
        column.label(text=fitted, icon="INFO")
    column.operator("object.sm_revert", icon="LOOP_BACK")
    column.operator("object.sm_bake", icon="VPAINT_HLT")
    column.operator("object.sm_compare", icon="IMAGE_DATA")
    row = layout.row(align=True)
    row.prop(scene.sm_settings, "model_a", text="")
    row.prop(scene.sm_settings, "model_b", text="")
    row.operator("object.sm_ab_toggle", text="A/B")
    layout.prop(scene.sm_settings, "live", icon="PLAY" if not scene.sm_settings.live else "PAUSE")


def hidden_band_settings(model, params) -> set:
    """Settings not drawn: a band's and its companions' (``x``, ``x_*``) while its switch
    ``use_x`` is off, and a band's interpolation setting once its ColorRamp is there (the
    widget shows and sets it)."""
    hidden = set()
    for band, spec in model.inputs.items():
        if spec.type != "colorband":
            continue
        if not getattr(params, "use_" + band):
            hidden |= {n for n in model.inputs if n == band or n.startswith(band + "_")}
        elif band_node(params, band) is not None:
            hidden.add(colour_bands.interpolation_input(model, band))
    return hidden


def _draw_band(layout, params, name, spec):
    """The band's ColorRamp widget (2.79's band editor: stops, colours, interpolation), or,
    before its node is made, the button that makes it (a panel may not write data)."""
    layout.label(text=spec.name.replace("_", " ").title())
    node = band_node(params, name)
    if node is None:
        layout.operator("scene.sm_add_band", icon="ADD").input = name
        return
    layout.template_color_ramp(node, "color_ramp", expand=True)


class ShadingPanel:
    """The one panel, drawn by ``draw_shading`` wherever a subclass places it."""
    bl_label = "Shading Models"

    def draw(self, context):
        draw_shading(self.layout, context)


class VIEW3D_PT_sm_shading(ShadingPanel, bpy.types.Panel):
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Shading Models"


class MATERIAL_PT_sm_shading(ShadingPanel, bpy.types.Panel):
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "material"


classes = (VIEW3D_PT_sm_shading, MATERIAL_PT_sm_shading)

register, unregister = bpy.utils.register_classes_factory(classes)
