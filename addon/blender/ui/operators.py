"""The panel's operators. Each works on every selected mesh at once, skips (and counts)
other objects, reports through ``self.report`` and is undoable (``{'REGISTER', 'UNDO'}``).

    object.sm_apply_model   the object's model at its frequency: a material, and for flat
                            and Gouraud the live Geometry Nodes modifier
    object.sm_revert        the materials each slot had before
    object.sm_bake          the software pass only, into color attributes (Esc cancels)
    object.sm_ab_toggle     switch the selection between the scene's models A and B (F5)
    object.sm_match_material  fit the model to the active object's material (Cycles-measured)
    wm.sm_write_asset_library  every model's group into an asset library (Preferences)
    object.sm_compare       the selection under every model and frequency next to a Cycles
                            reference: the comparison sheet, opened as an Image
    scene.sm_add_band       give a colour band of the settings its ColorRamp node, to edit

A ramp look (a colour band switched on) is applied like any other: the node backends bake
its bands into their groups.
"""


import tempfile
from pathlib import Path

import bpy

from ...core.frequencies import RENDERED
from ...core import models
from ..batch import compare
from . import library, properties
from ..backends import applying

ERROR_LIMIT = 3  # error lines shown in the status bar; the rest go to the console
AB_TOGGLE_KEY = "F5"


def selected_meshes(context):
    selected = list(context.selected_objects)
    return [o for o in selected if o.type == "MESH"], [o for o in selected if o.type != "MESH"]


def _poll_selection(cls, context) -> bool:
    meshes, _ = selected_meshes(context)
    if not meshes:
        cls.poll_message_set("Select at least one mesh object")
        return False
    return True


def _skipped_text(others: int, extra: list) -> str:
    parts = []
    if others:
        parts.append(f"{others} non-mesh object{'s' if others != 1 else ''} skipped")
    parts += extra
    return "; ".join(parts)


def apply_settings(objects, scene):
    """Apply each object's model at its frequency (flat and Gouraud: the live Geometry
    Nodes modifier, no software pass). Returns (applied count, problems)."""
    applied, problems = 0, []
    for model, frequency, params, objs in properties.settings_groups(objects, scene):
        result = applying.apply(objs, model, frequency, params, scene=scene,
                                 shadows=properties.shadows_choice(scene))
        problems += result.get("warnings", [])
        problems += [f"{name}: {why}" for name, why in result["skipped"]]
        applied += len(objs) - len(result["skipped"])
    return applied, problems


class _SelectionOperator:
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return _poll_selection(cls, context)

    def report_problems(self, problems):
        for line in problems[:ERROR_LIMIT]:
            self.report({"WARNING"}, line)
        for line in problems[ERROR_LIMIT:]:
            print(f"Shading Models: {line}")


class OBJECT_OT_sm_apply_model(_SelectionOperator, bpy.types.Operator):
    """Apply each selected mesh's shading model (its own settings or the scene's)"""

    bl_idname = "object.sm_apply_model"
    bl_label = "Apply to Selected"

    def execute(self, context):
        meshes, others = selected_meshes(context)
        try:
            applied, problems = apply_settings(meshes, context.scene)
        except ValueError as exc:  # a parameter out of range, an unknown model
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        self.report_problems(problems)
        summary = f"Applied to {applied} object{'s' if applied != 1 else ''}"
        extra = _skipped_text(len(others), [])
        self.report({"INFO"}, summary + (f" ({extra})" if extra else ""))
        return {"FINISHED"} if applied else {"CANCELLED"}


class OBJECT_OT_sm_revert(_SelectionOperator, bpy.types.Operator):
    """Give the selected objects back the materials they had before a model was applied"""

    bl_idname = "object.sm_revert"
    bl_label = "Revert Selected"

    def execute(self, context):

        meshes, others = selected_meshes(context)
        result = applying.revert(meshes)
        restored = result["restored"]
        extra = _skipped_text(len(others), [])
        self.report({"INFO"}, f"Restored {restored} material slot{'s' if restored != 1 else ''}"
                    + (f" ({extra})" if extra else ""))
        return {"FINISHED"}


class OBJECT_OT_sm_bake(_SelectionOperator, bpy.types.Operator):
    """Run the software pass on the selected meshes into color attributes (sm_flat,
    sm_gouraud). Esc stops between objects: each is either done or untouched"""

    bl_idname = "object.sm_bake"
    bl_label = "Bake Software Pass"

    frequency: bpy.props.EnumProperty(
        name="Frequency", items=[f for f in properties.FREQUENCY_ITEMS
                                 if f[0] in properties.SOFTWARE_FREQUENCIES],
        default="gouraud", description="Per face or per vertex")

    @classmethod
    def poll(cls, context):
        if context.mode != "OBJECT":
            cls.poll_message_set("Switch to Object Mode: in Edit Mode the mesh lives in a copy "
                                 "that would overwrite the baked colors")
            return False
        return _poll_selection(cls, context)

    def invoke(self, context, event):
        settings = properties.effective(context.active_object, context.scene)
        if settings.frequency in properties.SOFTWARE_FREQUENCIES:
            self.frequency = settings.frequency
        self._queue, others = selected_meshes(context)
        self._others, self._done, self._problems = len(others), 0, []
        self._total = len(self._queue)
        wm = context.window_manager
        if context.window is None:  # no event loop (the bpy module): run it all now
            return self.execute(context)
        wm.progress_begin(0, self._total)
        self._timer = wm.event_timer_add(0.001, window=context.window)
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def _bake(self, context, obj):
        from ..backends import software_pass

        settings = properties.effective(obj, context.scene)
        model = library.registry()[settings.model]
        try:
            params = properties.params_of(settings, model)
        except ValueError as exc:  # a band's ColorRamp the model cannot take
            self._problems.append(f"{obj.name}: {exc}")
            return
        report = software_pass.shade([obj], model, self.frequency, params=params,
                                     scene=context.scene,
                                     shadows=properties.shadows_choice(context.scene))
        self._problems += report.errors + [f"{o.name}: {o.reason}" for o in report.skipped]
        self._done += len(report.done) + len(report.cached)

    def modal(self, context, event):
        if event.type == "ESC":
            return self._finish(context, cancelled=True)
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        if not self._queue:
            return self._finish(context)
        self._bake(context, self._queue.pop(0))
        context.window_manager.progress_update(self._total - len(self._queue))
        return {"RUNNING_MODAL"}

    def _finish(self, context, cancelled=False):
        wm = context.window_manager
        wm.event_timer_remove(self._timer)
        wm.progress_end()
        return self._summary(cancelled)

    def execute(self, context):
        if not hasattr(self, "_queue"):
            self._queue, others = selected_meshes(context)
            self._others, self._done, self._problems = len(others), 0, []
            self._total = len(self._queue)
        wm = context.window_manager
        wm.progress_begin(0, self._total)
        for i, obj in enumerate(list(self._queue)):
            self._bake(context, obj)
            wm.progress_update(i + 1)
        self._queue = []
        wm.progress_end()
        return self._summary(False)

    def _summary(self, cancelled):
        self.report_problems(self._problems)
        left = len(self._queue)
        text = f"Baked {self._done} of {self._total} object{'s' if self._total != 1 else ''}"
        extra = _skipped_text(self._others, [f"cancelled: {left} left untouched"] if cancelled
                              else [])
        self.report({"INFO"}, text + (f" ({extra})" if extra else ""))
        return {"FINISHED"} if self._done else {"CANCELLED"}


class OBJECT_OT_sm_ab_toggle(_SelectionOperator, bpy.types.Operator):
    """Switch the selected meshes between the scene's models A and B and apply"""

    bl_idname = "object.sm_ab_toggle"
    bl_label = "A/B Toggle"

    def execute(self, context):
        scene = context.scene
        a, b = scene.sm_settings.model_a, scene.sm_settings.model_b
        meshes, others = selected_meshes(context)
        switched = set()
        for obj in meshes:
            settings = properties.effective(obj, scene)
            if settings.as_pointer() in switched:
                continue  # objects sharing the scene's settings switch it once
            settings.model = b if settings.model == a else a
            switched.add(settings.as_pointer())
        applied, problems = apply_settings(meshes, scene)
        self.report_problems(problems)
        model = properties.effective(meshes[0], scene).model
        self.report({"INFO"}, f"Now showing {library.registry()[model].name} on {applied} "
                              f"object{'s' if applied != 1 else ''}")
        return {"FINISHED"}


class SCENE_OT_sm_enable_osl(bpy.types.Operator):
    """Switch the scene to what the per-pixel shadow nodes need: Cycles (from Blender 5.1,
    whose Raycast node traces them), or Cycles on the CPU with Open Shading Language"""

    bl_idname = "scene.sm_enable_osl"
    bl_label = "Enable Shadows"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        from ..backends import pixel_shadows

        self.report({"INFO"}, pixel_shadows.enable(context.scene))
        return {"FINISHED"}


#: Where the last fit's message is kept (an ID property of the settings' owner), for the panel.
FIT_MESSAGE_PROP = "sm_fit_message"


def set_params(settings, model, params) -> None:
    """Write ``params`` (the model file's names) into ``settings``' group for ``model``: a
    colour band into its node (``properties.set_band``, validated first)."""
    group = getattr(settings, properties.params_attr(model.id))
    for name, value in params.items():
        spec = model.inputs.get(name)
        if spec is None:
            continue
        if spec.type == "colorband":
            properties.set_band(group, name, spec.validate(value))
        else:
            setattr(group, name, value)


class SCENE_OT_sm_add_band(bpy.types.Operator):
    """Give this colour band its ColorRamp (the model's default band), to edit in the panel"""

    bl_idname = "scene.sm_add_band"
    bl_label = "Edit Colour Band"
    bl_options = {"REGISTER", "UNDO"}

    input: bpy.props.StringProperty(name="Input", description="The band's input name")

    def execute(self, context):
        settings = properties.effective(context.active_object, context.scene)
        model = library.registry().models.get(settings.model)
        spec = model.inputs.get(self.input) if model is not None else None
        if spec is None or spec.type != "colorband":
            self.report({"ERROR"}, f"{settings.model} has no colour band {self.input!r}")
            return {"CANCELLED"}
        properties.ensure_band(getattr(settings, properties.params_attr(model.id)), self.input)
        return {"FINISHED"}


class OBJECT_OT_sm_match_material(bpy.types.Operator):
    """Fit the model's parameters to the active object's material as Cycles renders it, and
    fill them in (the residual is shown below the button)"""

    bl_idname = "object.sm_match_material"
    bl_label = "Match Selected Material"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        if obj is None or obj.type != "MESH" or obj.active_material is None:
            cls.poll_message_set("Make a mesh with a material the active object")
            return False
        return True

    def execute(self, context):
        from ..batch import fitting

        obj = context.active_object
        settings = properties.effective(obj, context.scene)
        model = models.registry().models.get(settings.model)  # a fit varies no band
        if model is None:
            self.report({"ERROR"}, f"unknown model {settings.model!r}")
            return {"CANCELLED"}
        material = (applying.original_material(obj, obj.active_material_index)
                    if obj.material_slots else None)
        wm = context.window_manager
        steps = [0]

        def progress(message):  # six renders, then one line per enum choice tried
            steps[0] += 1
            wm.progress_update(steps[0])
            print(f"Shading Models: {message}")

        wm.progress_begin(0, fitting.progress_steps(model))
        try:
            result = fitting.fit_material(material, model, report=progress)
        except ValueError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        finally:
            wm.progress_end()
        set_params(settings, model, {k: result.params[k] for k in result.fitted})
        settings.id_data[FIT_MESSAGE_PROP] = f"{material.name}: {result.message}"
        self.report({"INFO"} if result.matched else {"WARNING"}, result.message)
        return {"FINISHED"}


class OBJECT_OT_sm_compare(bpy.types.Operator):
    """Render the selected meshes under every model at every frequency next to a Cycles
    reference, and open the comparison sheet as an Image"""

    bl_idname = "object.sm_compare"
    bl_label = "Compare Looks"
    bl_options = {"REGISTER", "UNDO"}  # the sheet's Image is added to the file

    samples: bpy.props.IntProperty(name="Reference Samples", default=compare.REFERENCE_SAMPLES, min=1,
                                   max=4096)
    heat_maps: bpy.props.BoolProperty(name="Difference Heat Maps", default=True)
    output: bpy.props.StringProperty(
        name="Output Folder", subtype="DIR_PATH", default="",
        description="Where sheet.png, report.html and report.json go (default: sm_compare "
                    "next to the .blend file, or in the temporary folder if it is unsaved)")

    @classmethod
    def poll(cls, context):
        if context.scene is None or context.scene.camera is None:
            cls.poll_message_set("The scene needs a camera")
            return False
        if not any(o.type == "MESH" for o in context.selected_objects):
            cls.poll_message_set("Select one or more meshes")
            return False
        return True

    def execute(self, context):
        objects = [o for o in context.selected_objects if o.type == "MESH"]
        if self.output:
            folder = Path(bpy.path.abspath(self.output))
        elif bpy.data.filepath:
            folder = Path(bpy.path.abspath("//sm_compare"))
        else:
            folder = Path(tempfile.gettempdir()) / "sm_compare"
        try:
            every_model = [m.id for m in library.registry()]
            result = compare.compare(context.scene, objects, every_model, RENDERED, folder,
                                     samples=self.samples, heat_maps=self.heat_maps,
                                     file_label=Path(bpy.data.filepath).name or "unsaved scene",
                                     report=lambda message: None)
        except (ValueError, OSError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        image = compare.open_sheet_image(result["files"]["sheet"], context)
        self.report({"INFO"}, f"Comparison sheet: {result['files']['sheet']} (Image "
                              f"{image.name!r}); report: {result['files']['html']}")
        return {"FINISHED"}


class WM_OT_sm_write_asset_library(bpy.types.Operator):
    """Write every model's node group to an asset library .blend and add its folder to the
    asset libraries, so the groups can be dragged in from the Asset Browser (they work
    without the add-on)"""

    bl_idname = "wm.sm_write_asset_library"
    bl_label = "Write Asset Library"
    bl_options = {"REGISTER", "UNDO"}

    directory: bpy.props.StringProperty(
        name="Folder", subtype="DIR_PATH", default="",
        description="Where shading_models.blend goes (default: Blender's user datafiles, "
                    "shading_models/assets)")

    def execute(self, context):
        from . import assets

        folder = Path(bpy.path.abspath(self.directory)) if self.directory else None
        try:
            path = assets.write_library(folder / assets.FILE_NAME if folder else None)
            library = assets.register_library(path.parent)
        except (OSError, RuntimeError) as exc:
            self.report({"ERROR"}, f"Could not write the asset library: {exc}")
            return {"CANCELLED"}
        self.report({"INFO"}, f"Asset library {library.name!r}: {path}")
        return {"FINISHED"}


classes = (OBJECT_OT_sm_apply_model, OBJECT_OT_sm_match_material, OBJECT_OT_sm_revert,
           OBJECT_OT_sm_bake, OBJECT_OT_sm_ab_toggle, SCENE_OT_sm_enable_osl, SCENE_OT_sm_add_band,
           OBJECT_OT_sm_compare, WM_OT_sm_write_asset_library)
_keymaps = []


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    keyconfig = bpy.context.window_manager.keyconfigs.addon
    if keyconfig is not None:  # None in the bpy module without a window manager UI
        keymap = keyconfig.keymaps.new(name="3D View", space_type="VIEW_3D")
        item = keymap.keymap_items.new(OBJECT_OT_sm_ab_toggle.bl_idname, AB_TOGGLE_KEY, "PRESS")
        _keymaps.append((keymap, item))


def unregister():
    for keymap, item in _keymaps:
        keymap.keymap_items.remove(item)
    _keymaps.clear()
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
