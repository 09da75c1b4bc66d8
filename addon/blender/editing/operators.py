"""The GL lighting operators: Apply (gl_lighting.apply: GL state → nodes on the active
material, the selected objects' materials or the whole scene; idempotent; the user's nodes are
kept, nodegen/user_nodes.py), Remove (gl_lighting.remove: the GL nodes go, the user's nodes come
back as they were) and Compile (gl_lighting.compile). Every operator pushes an undo step; bad
input is refused before anything is written, with the field, the value and GL's rule. The other
operators are by job: light_operators.py, render_operators.py, file_operators.py.
"""
from __future__ import annotations


import bpy
from bpy.props import BoolProperty, EnumProperty

from ...core.state import GLStateError
from .light_operators import _free_index


SCOPES = (("ACTIVE", "Active Material", "The active object's active material"),
          ("SELECTED", "Selected Objects", "Every material of the selected objects (a mesh without one gets a new "
                                           "GL material)"),
          ("SCENE", "Whole Scene", "Every material of the scene's objects"))


def _error(op, e: Exception) -> set:
    op.report({"ERROR"}, str(e))
    return {"CANCELLED"}


class GL_LIGHTING_OT_compile(bpy.types.Operator):
    """Build (or reuse) the GL lighting node groups of every GL material in the scene"""

    bl_idname = "gl_lighting.compile"
    bl_label = "Compile GL Lighting"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        from ..nodegen import compiler, disposal
        from .. import stored_state

        from . import progress

        if not compiler.scene_materials(context.scene):
            self.report({"WARNING"}, "no GL material in the scene: Apply GL Lighting to a material first")
            return {"CANCELLED"}
        feedback = progress.CompileProgress(context.scene)
        res = None
        try:
            disposal.sweep()  # safe here, not in a handler (nodegen/disposal.py)
            res = compiler.compile_scene(context.scene, method=stored_state.scene_method(context.scene),
                                         progress=feedback)
        except GLStateError as e:
            return _error(self, e)
        finally:
            feedback.finish(res)
        built = [name for name, g in res.groups.items() if g["created"]]
        self.report({"INFO"}, f"{len(res.keys)} GL materials, {len(res.groups)} groups ({len(built)} built), "
                              f"{len(res.rewired)} rewired in {res.seconds:.3f} s")
        return {"FINISHED"}


class GL_LIGHTING_OT_apply(bpy.types.Operator):
    """Compile GL lighting into these materials' trees (the user's own nodes are kept, unlinked, in a frame)"""

    bl_idname = "gl_lighting.apply"
    bl_label = "Apply GL Lighting"
    bl_options = {"REGISTER", "UNDO"}

    scope: EnumProperty(name="Scope", items=SCOPES, default="SELECTED")
    add_light: BoolProperty(name="Add GL_LIGHT0", default=False,
                            description="The scene has no GL light: add GL's initial GL_LIGHT0 (white, directional, "
                                        "shining from the viewer), or the materials show only their emission and "
                                        "the ambient light")

    def invoke(self, context, event):
        if _needs_a_light(context.scene):  # ask, as Blender asks before an operator that would surprise
            self.add_light = True
            return context.window_manager.invoke_props_dialog(self, title="No GL Light in the Scene",
                                                              confirm_text="Apply")
        return self.execute(context)

    def draw(self, context):
        layout = self.layout
        if _needs_a_light(context.scene):
            col = layout.column(align=True)
            col.label(text="Without a GL light, GL lighting shows only emission and ambient light.", icon="ERROR")
            col.prop(self, "add_light")
        layout.prop(self, "scope")

    def execute(self, context):
        from . import apply_remove, live_updates, progress

        scene = context.scene
        mats, bare = apply_remove.target_materials(context, self.scope)
        if not mats and not bare:
            self.report({"ERROR"}, f"scope {self.scope}: no material to apply GL lighting to (select a mesh)")
            return {"CANCELLED"}
        feedback = progress.CompileProgress(scene)
        res = None
        from ..nodegen import compiler, disposal, per_vertex
        from .. import stored_state

        made, added = [], None
        try:
            apply_remove.validate(scene, mats)  # everything, before anything is written
            for o in bare:  # and what the new materials will need
                if o.mode == "EDIT":
                    raise apply_remove.ApplyError(f"objects[{o.name!r}].mode", "EDIT", "leave Edit Mode first")
                if stored_state.scene_method(scene) in per_vertex.METHODS:
                    compiler.check_one_scene(scene, o)
                stored_state.check_mesh_attributes(o)
            if self.add_light and _needs_a_light(scene):
                added = _add_light_from_viewer(context)
            made = [apply_remove.new_material_for(o) for o in bare]
            disposal.sweep()
            from_base = [m.name for m in mats if apply_remove.first_diffuse(m) is not None]
            res = apply_remove.apply(scene, mats + made, progress=feedback)
        except GLStateError as e:
            if added is not None:  # nothing half-applied: the light added for this Apply goes too
                bpy.data.objects.remove(added)
            return _error(self, e)
        finally:
            feedback.finish(res)
        live_updates.mark_compiled(scene)
        lights = _lights_state(scene)
        if lights == "none":
            self.report({"WARNING"}, "no GL light in the scene: only emission and ambient light show (Add > Light > "
                                     "GL Light, or Apply again with Add GL_LIGHT0)")
        elif lights == "disabled":
            self.report({"WARNING"}, "every GL light is disabled: only emission and ambient light show")
        built = sum(1 for g in res.groups.values() if g["created"])
        # said once, the first time: the artist's colour carried over (apply_remove.first_diffuse)
        base = (f"; GL Diffuse from the Principled BSDF's Base Color, as its swatch showed it (scene-linear "
                f"sRGB-encoded: 0.8 becomes 0.906): {', '.join(repr(n) for n in from_base)}" if from_base else "")
        if not built and not res.rewired:
            self.report({"INFO"}, f"GL lighting on {len(mats) + len(made)} material(s) is up to date: nothing to "
                                  f"rebuild{base}")
        else:
            self.report({"INFO"}, f"GL lighting on {len(mats) + len(made)} material(s): {len(res.groups)} group(s), "
                                  f"{built} built, {len(res.rewired)} rewired in {res.seconds:.2f} s{base}")
        return {"FINISHED"}


def _lights_state(scene) -> str:
    """"none" (GL_LIGHTING on, no GL light), "disabled" (every GL light is), else "ok": with no
    light enabled, lit materials show only their emission and the ambient light."""
    from .. import stored_state

    try:
        lighting = stored_state.read_scene(scene).lighting
        lights = stored_state.scene_lights(scene)
    except GLStateError:
        return "ok"  # Apply reports the error itself
    if not lighting or any(l.enabled for l in lights):
        return "ok"
    return "disabled" if lights else "none"


def _needs_a_light(scene) -> bool:
    return _lights_state(scene) == "none"


def _add_light_from_viewer(context):
    """GL's initial GL_LIGHT0 as GL places it: directional along eye-space (0, 0, 1), i.e. from
    the camera; the selection and the active object are kept (Apply's scope was read from them)."""
    view_layer = context.view_layer
    active, selected = view_layer.objects.active, list(context.selected_objects)
    bpy.ops.gl_lighting.light_add(index=_free_index(context.scene), directional=True)
    light = view_layer.objects.active
    cam = context.scene.camera
    if cam is not None:
        light.rotation_mode = "QUATERNION"
        light.rotation_quaternion = cam.matrix_world.to_quaternion()
    light.select_set(False)
    for o in selected:
        o.select_set(True)
    view_layer.objects.active = active
    return light


class GL_LIGHTING_OT_remove(bpy.types.Operator):
    """Remove GL lighting from these materials: the GL nodes go, the user's own nodes come back as they were"""

    bl_idname = "gl_lighting.remove"
    bl_label = "Remove GL Lighting"
    bl_options = {"REGISTER", "UNDO"}

    scope: EnumProperty(name="Scope", items=SCOPES, default="SELECTED")
    keep_values: BoolProperty(name="Keep GL Values", default=True,
                              description="Keep the material's glMaterial values (custom properties gl_front_*, "
                                          "gl_back_*) so that Apply brings them back")

    def execute(self, context):
        from . import apply_remove
        from ..nodegen import compiler
        from .. import stored_state

        mats, _ = apply_remove.target_materials(context, self.scope)
        mats = [m for m in mats if stored_state.is_gl_material(m) or compiler.KEY_PROP in m]
        if not mats:
            self.report({"WARNING"}, f"scope {self.scope}: none of these materials has GL lighting, nothing to remove")
            return {"CANCELLED"}
        try:
            notes = apply_remove.remove(context.scene, mats, keep_values=self.keep_values)
        except GLStateError as e:
            return _error(self, e)
        for n in notes:
            self.report({"WARNING"}, n)
        self.report({"INFO"}, f"GL lighting removed from {len(mats)} material(s)")
        return {"FINISHED"}


classes = (GL_LIGHTING_OT_compile, GL_LIGHTING_OT_apply, GL_LIGHTING_OT_remove)


def register():
    from ..registration import register_classes

    register_classes(classes)


def unregister():
    from ..registration import unregister_classes

    unregister_classes(classes)
