"""Operators. Every one has bl_options {'REGISTER', 'UNDO'}: it pushes an undo step.

- Apply (gl_lighting.apply): GL state → nodes on the active material, the selected objects'
  materials or the whole scene. Idempotent. The user's nodes are kept (nodegen/user_nodes.py).
- Remove (gl_lighting.remove): the GL nodes go, the user's nodes come back as they were.
- Set Up Exact Render (gl_lighting.setup_exact_render): Cycles CPU, 1 sample, no adaptive
  sampling or denoising, 32-bit float EXR, Standard view, a black world.
- GL lights: add one (gl_lighting.light_add), make a Blender light a GL light
  (gl_lighting.light_make), reset one to GL's initial state (gl_lighting.light_reset).
- Compile (gl_lighting.compile), import and export of scene files.

Bad input is refused before anything is written, with the field, the value and GL's rule.
"""
from __future__ import annotations

import math

import bpy
from bpy.props import BoolProperty, EnumProperty, IntProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper
from mathutils import Matrix

from ...core import state as st
from ...core.state import GLStateError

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
        from ..nodegen import compiler
        from .. import stored_state

        try:
            res = compiler.compile_scene(context.scene, method=stored_state.scene_method(context.scene))
        except GLStateError as e:
            return _error(self, e)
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

    def execute(self, context):
        from . import apply_remove, live_updates

        scene = context.scene
        mats, bare = apply_remove.target_materials(context, self.scope)
        if not mats and not bare:
            self.report({"ERROR"}, f"scope {self.scope}: no material to apply GL lighting to")
            return {"CANCELLED"}
        from ..nodegen import compiler, per_vertex
        from .. import stored_state

        made = []
        try:
            apply_remove.validate(scene, mats)  # everything, before anything is written
            for o in bare:  # and what the new materials will need
                if o.mode == "EDIT":
                    raise apply_remove.ApplyError(f"objects[{o.name!r}].mode", "EDIT", "leave Edit Mode first")
                if stored_state.scene_method(scene) in per_vertex.METHODS:
                    compiler.check_one_scene(scene, o)
                stored_state.check_mesh_attributes(o)
            made = [apply_remove.new_material_for(o) for o in bare]
            res = apply_remove.apply(scene, mats + made)
        except GLStateError as e:
            return _error(self, e)
        live_updates.mark_compiled(scene)
        built = sum(1 for g in res.groups.values() if g["created"])
        self.report({"INFO"}, f"GL lighting on {len(mats) + len(made)} material(s): {len(res.groups)} group(s), {built} built, "
                              f"{len(res.rewired)} rewired")
        return {"FINISHED"}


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
            self.report({"WARNING"}, "no GL material to remove")
            return {"CANCELLED"}
        try:
            notes = apply_remove.remove(context.scene, mats, keep_values=self.keep_values)
        except GLStateError as e:
            return _error(self, e)
        for n in notes:
            self.report({"WARNING"}, n)
        self.report({"INFO"}, f"GL lighting removed from {len(mats)} material(s)")
        return {"FINISHED"}


class GL_LIGHTING_OT_setup_exact_render(bpy.types.Operator):
    """Exact GL colours: Cycles CPU, 1 sample, no adaptive sampling or denoising, 32-bit EXR, black world"""

    bl_idname = "gl_lighting.setup_exact_render"
    bl_label = "Set Up Exact Render"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        from ..scene_io import exact_render, importer

        scene = context.scene
        old = scene.world
        try:
            exact_render.configure(scene)
        except exact_render.RenderError as e:
            return _error(self, e)
        world = importer.black_world()
        if old is not None and old != world:
            old.use_fake_user = True  # never lost on save: the user can switch back
            self.report({"INFO"}, f"world {old.name!r} replaced by {world.name!r} (kept with a fake user)")
        scene.world = world
        return {"FINISHED"}


def _free_index(scene, start: int = 0) -> int:
    from .. import stored_state

    used = {stored_state.shown_light_value(o, "gl_index") for o in scene.objects if stored_state.is_gl_light(o)}
    i = start
    while i in used:
        i += 1
    return i


def make_gl_light(obj, index: int) -> None:
    """GL's initial GL_LIGHT<index> on `obj`, its type and cone taken from the Blender light."""
    from .. import stored_state
    from . import properties

    values = stored_state.light_defaults(index)
    data = obj.data if obj.type == "LIGHT" else None
    if data is not None:
        values["gl_directional"] = data.type == "SUN"
        if data.type == "SPOT":
            values["gl_spot_cutoff"] = round(min(math.degrees(data.spot_size) / 2.0, 90.0), 6)
    light = st.Light.default(index)
    light = st.Light(index=index, ambient=light.ambient, diffuse=light.diffuse, specular=light.specular,
                     spot_cutoff=values["gl_spot_cutoff"])
    stored_state.write_light(obj, light, values["gl_directional"], (0.0, 0.0, -1.0))
    properties.sync_light_display(obj)


class GL_LIGHTING_OT_light_add(bpy.types.Operator):
    """Add a GL light (GL's initial state for its index: LIGHT0 white, the others black)"""

    bl_idname = "gl_lighting.light_add"
    bl_label = "Add GL Light"
    bl_options = {"REGISTER", "UNDO"}

    index: IntProperty(name="Index", min=-1, max=255, default=-1, description="GL_LIGHT<i>; -1 = the first free")
    directional: BoolProperty(name="Directional", default=False,
                              description="GL's initial position is (0, 0, 1, 0), directional; off = positional")

    def execute(self, context):
        from .. import stored_state

        scene = context.scene
        index = _free_index(scene) if self.index < 0 else self.index
        if any(stored_state.is_gl_light(o) and stored_state.shown_light_value(o, "gl_index") == index
               for o in scene.objects):
            self.report({"ERROR"}, f"gl_index = {index}: GL_LIGHT{index} exists already; each GL light index may "
                                   "appear once")
            return {"CANCELLED"}
        data = bpy.data.lights.new(f"GL_LIGHT{index}", "SUN" if self.directional else "POINT")
        data.energy = 0.0  # GL lights light nothing in Blender: the trees do
        obj = bpy.data.objects.new(f"GL_LIGHT{index}", data)
        obj.visible_camera = False
        context.collection.objects.link(obj)
        obj.matrix_world = Matrix.Translation(scene.cursor.location)
        make_gl_light(obj, index)
        stored_state.write_light_value(obj, "gl_directional", self.directional)
        from . import properties

        properties.sync_light_display(obj)
        for o in context.selected_objects:
            o.select_set(False)
        obj.select_set(True)
        context.view_layer.objects.active = obj
        from . import live_updates

        live_updates.structure_changed(obj)
        return {"FINISHED"}


class GL_LIGHTING_OT_light_make(bpy.types.Operator):
    """Make the active light a GL light (the first free index, GL's initial values for it)"""

    bl_idname = "gl_lighting.light_make"
    bl_label = "Use as GL Light"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        obj = context.object
        return obj is not None and obj.type == "LIGHT"

    def execute(self, context):
        from . import live_updates
        from .. import stored_state

        obj = context.object
        if stored_state.is_gl_light(obj):
            return {"CANCELLED"}
        make_gl_light(obj, _free_index(context.scene))
        live_updates.structure_changed(obj)
        return {"FINISHED"}


class GL_LIGHTING_OT_light_reset(bpy.types.Operator):
    """Reset the active GL light to GL's initial state for its index (keeps its index and placement)"""

    bl_idname = "gl_lighting.light_reset"
    bl_label = "Reset to GL Defaults"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        from .. import stored_state

        return context.object is not None and stored_state.is_gl_light(context.object)

    def execute(self, context):
        from . import live_updates, properties
        from .. import stored_state

        obj = context.object
        index = stored_state.shown_light_value(obj, "gl_index")
        directional = stored_state.shown_light_value(obj, "gl_directional")
        for name, value in stored_state.light_defaults(index).items():
            if name not in ("gl_index", "gl_directional"):
                stored_state.write_light_value(obj, name, value)
        stored_state.write_light_value(obj, "gl_directional", directional)
        properties.sync_light_display(obj)
        live_updates.structure_changed(obj)
        return {"FINISHED"}


class GL_LIGHTING_OT_import_scene(bpy.types.Operator, ImportHelper):
    """Import a gl_lighting scene file (JSON) and compile its materials"""

    bl_idname = "import_scene.gl_lighting"
    bl_label = "Import GL Lighting Scene"
    bl_options = {"REGISTER", "UNDO"}
    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})

    def execute(self, context):
        from ...core import scene as core_scene
        from ..scene_io import importer

        try:
            s = core_scene.load(self.filepath)
            importer.build_scene(s, context.scene)
        except GLStateError as e:
            return _error(self, e)
        return {"FINISHED"}


class GL_LIGHTING_OT_export_scene(bpy.types.Operator, ExportHelper):
    """Export the scene's GL state (camera, GL lights, GL materials, meshes) as a gl_lighting scene file"""

    bl_idname = "export_scene.gl_lighting"
    bl_label = "Export GL Lighting Scene"
    bl_options = {"REGISTER", "UNDO"}
    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})

    def execute(self, context):
        from ...core import scene as core_scene
        from ..scene_io import exporter

        try:
            res = exporter.export_scene(context.scene)
        except GLStateError as e:
            return _error(self, e)
        core_scene.save(res.scene, self.filepath)
        for w in res.warnings:
            self.report({"WARNING"}, w)
        return {"FINISHED"}


def _menu_import(self, context):
    self.layout.operator(GL_LIGHTING_OT_import_scene.bl_idname, text="GL Lighting Scene (.json)")


def _menu_export(self, context):
    self.layout.operator(GL_LIGHTING_OT_export_scene.bl_idname, text="GL Lighting Scene (.json)")


classes = (GL_LIGHTING_OT_compile, GL_LIGHTING_OT_apply, GL_LIGHTING_OT_remove, GL_LIGHTING_OT_setup_exact_render,
           GL_LIGHTING_OT_light_add, GL_LIGHTING_OT_light_make, GL_LIGHTING_OT_light_reset,
           GL_LIGHTING_OT_import_scene, GL_LIGHTING_OT_export_scene)


def register():
    from ..registration import register_classes

    register_classes(classes)
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)
    bpy.types.TOPBAR_MT_file_export.append(_menu_export)


def unregister():
    bpy.types.TOPBAR_MT_file_export.remove(_menu_export)
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)
    from ..registration import unregister_classes

    unregister_classes(classes)
