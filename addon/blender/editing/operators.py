"""Operators. Every one has bl_options {'REGISTER', 'UNDO'}: it pushes an undo step.

- Apply (gl_lighting.apply): GL state → nodes on the active material, the selected objects'
  materials or the whole scene. Idempotent. The user's nodes are kept (nodegen/user_nodes.py).
- Remove (gl_lighting.remove): the GL nodes go, the user's nodes come back as they were.
- Set Up Exact Render (gl_lighting.setup_exact_render): Cycles CPU, 1 sample, no adaptive
  sampling or denoising, 32-bit float EXR (or 8-bit PNG), the Raw view transform, a black world;
  it reports what it changed and keeps the old values on the scene for Restore Previous Render
  Settings (gl_lighting.restore_render_settings). Show GL Colors Unchanged
  (gl_lighting.fix_color_management) sets only the colour management, restorably.
- GL lights: add one (gl_lighting.light_add), make a Blender light a GL light
  (gl_lighting.light_make), reset one to GL's initial state (gl_lighting.light_reset).
- Compile (gl_lighting.compile), import and export of scene files (File menu, and a scene file
  dropped on the 3D Viewport: GL_LIGHTING_FH_scene). The import goes into the active collection
  and leaves the user's camera, world and render settings alone unless asked.

Bad input is refused before anything is written, with the field, the value and GL's rule.
"""
from __future__ import annotations

import math
import os

import bpy
from bpy.props import BoolProperty, CollectionProperty, EnumProperty, IntProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper, poll_file_object_drop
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
        if not built and not res.rewired:
            self.report({"INFO"}, f"GL lighting on {len(mats) + len(made)} material(s) is up to date: nothing to rebuild")
        else:
            self.report({"INFO"}, f"GL lighting on {len(mats) + len(made)} material(s): {len(res.groups)} group(s), "
                                  f"{built} built, {len(res.rewired)} rewired in {res.seconds:.2f} s")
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


class GL_LIGHTING_OT_setup_exact_render(bpy.types.Operator):
    """Exact GL colors: Cycles CPU, 1 sample, no adaptive sampling or denoising, 32-bit EXR, Raw view (GL's values unchanged), black world; the old settings are kept for Restore"""

    bl_idname = "gl_lighting.setup_exact_render"
    bl_label = "Set Up Exact Render"
    bl_options = {"REGISTER", "UNDO"}

    keep_color_management: BoolProperty(
        name="Keep Color Management", default=False,
        description="Leave the display device, view transform, look, exposure, gamma, curves and white balance as "
                    "they are (GL's values then show changed in 8-bit images and the viewport; dithering is "
                    "still turned off and saved images still follow the scene)")
    output: EnumProperty(name="Output", default="EXR", items=(
        ("EXR", "OpenEXR 32-bit", "32-bit float EXR: GL's values exactly, whatever the view transform"),
        ("PNG", "PNG 8-bit", "8-bit PNG: round(255 × GL's value) through the Raw view transform")))

    def execute(self, context):
        from ..scene_io import colour_management, exact_render, importer, settings_backup

        scene = context.scene
        old = scene.world
        try:
            changes = exact_render.configure(scene, keep_color_management=self.keep_color_management,
                                             output=self.output)
        except exact_render.RenderError as e:
            return _error(self, e)
        world = importer.black_world()
        settings_backup.remember(scene, changes, old, world_changed=old != world)
        if old != world:
            changes.append(settings_backup.Change("world", "World", old.name if old else "None", world.name))
        if old is not None and old != world:
            old.use_fake_user = True  # never lost on save: Restore (or the user) can switch back
        scene.world = world
        if self.keep_color_management:
            for issue in colour_management.issues(scene):
                self.report({"WARNING"}, "kept: {}: {}".format(*issue))
        if changes:
            self.report({"INFO"}, f"{len(changes)} setting(s) changed (Restore Previous Render Settings puts them "
                                  "back): " + "; ".join(c.text(scene) for c in changes))
        else:
            self.report({"INFO"}, "the exact-render settings were already set: nothing changed")
        return {"FINISHED"}


class GL_LIGHTING_OT_restore_render_settings(bpy.types.Operator):
    """Put back the render and color-management settings (and world) the scene had before Set Up Exact Render or Fix Color Management"""

    bl_idname = "gl_lighting.restore_render_settings"
    bl_label = "Restore Previous Render Settings"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        from ..scene_io import settings_backup

        if context.scene is None or not settings_backup.has_backup(context.scene):
            cls.poll_message_set("Nothing to restore: Set Up Exact Render has not changed this scene")
            return False
        return True

    def execute(self, context):
        from ..scene_io import settings_backup

        scene = context.scene
        changes, refused = settings_backup.restore(scene)
        for r in refused:
            self.report({"WARNING"}, f"not restored: {r}")
        self.report({"INFO"}, f"{len(changes)} setting(s) restored" +
                    (": " + "; ".join(c.text(scene) for c in changes) if changes else ""))
        return {"FINISHED"}


class GL_LIGHTING_OT_fix_color_management(bpy.types.Operator):
    """Show GL's values unchanged: display sRGB, view transform Raw, look None, exposure 0, gamma 1, no curves or white balance, no dithering (restorable)"""

    bl_idname = "gl_lighting.fix_color_management"
    bl_label = "Show GL Colors Unchanged"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        from ..scene_io import colour_management, settings_backup

        scene = context.scene
        changes = settings_backup.apply(scene, colour_management.PASSTHROUGH + colour_management.ALWAYS)
        if not changes:
            self.report({"INFO"}, "color management already shows GL's values unchanged: nothing changed")
            return {"CANCELLED"}
        settings_backup.remember(scene, changes)
        self.report({"INFO"}, "; ".join(c.text(scene) for c in changes))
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
        if obj is None or obj.type != "LIGHT":
            cls.poll_message_set("The active object is not a light")
            return False
        return True

    def execute(self, context):
        from . import live_updates
        from .. import stored_state

        obj = context.object
        if stored_state.is_gl_light(obj):
            self.report({"INFO"}, f"{obj.name!r} is GL_LIGHT{int(obj.get('gl_index', 0))} already (Reset to GL "
                                  "Defaults starts it over)")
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

        if context.object is None or not stored_state.is_gl_light(context.object):
            cls.poll_message_set("The active object is not a GL light (Use as GL Light first)")
            return False
        return True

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


LIGHT_MODELS = (("AUTO", "Unless Set", "The file's light model, shade model and lighting method, unless this scene "
                                        "has GL state of its own already (then that is kept)"),
                ("FILE", "From File", "The file's light model, shade model and lighting method replace this scene's"),
                ("KEEP", "Keep Scene's", "This scene's GL light model, shade model and lighting method are kept"))
LIGHT_CLASHES = (("REMAP", "Next Free Index", "A light whose GL_LIGHTi is taken in this file is imported as the "
                                              "next free index"),
                 ("REFUSE", "Refuse", "A light whose GL_LIGHTi is taken in this file stops the import; nothing is "
                                      "changed"))


class GL_LIGHTING_OT_import_scene(bpy.types.Operator, ImportHelper):
    """Import a gl_lighting scene file (JSON) into the active collection and compile its materials"""

    bl_idname = "import_scene.gl_lighting"
    bl_label = "Import GL Lighting Scene"
    bl_options = {"REGISTER", "UNDO"}
    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})
    # several files from the file browser, or dropped on the viewport (FileHandler)
    directory: StringProperty(subtype="DIR_PATH", options={"HIDDEN", "SKIP_SAVE"})
    files: CollectionProperty(type=bpy.types.OperatorFileListElement, options={"HIDDEN", "SKIP_SAVE"})

    set_camera: BoolProperty(name="Set Active Camera", default=False,
                             description="Make the imported GL camera the scene's camera (a scene without a camera "
                                         "gets it anyway)")
    set_resolution: BoolProperty(name="Set Render Resolution", default=False,
                                 description="Set the render resolution and pixel aspect to the file's GL viewport")
    set_world: BoolProperty(name="Set World to GL Background", default=False,
                            description="Replace the scene's world with a black one that lights nothing, as GL "
                                        "has no world light (a scene without a world gets it anyway; the old world "
                                        "is kept)")
    light_model: EnumProperty(name="Light Model", items=LIGHT_MODELS, default="AUTO",
                              description="Whose glLightModel, shade model and lighting method the scene keeps")
    light_clash: EnumProperty(name="Light Index Clash", items=LIGHT_CLASHES, default="REMAP",
                              description="What to do with a light whose GL_LIGHTi is taken by a GL light in this "
                                          "file")

    def invoke(self, context, event):
        if self.properties.is_property_set("filepath"):  # dropped on the viewport: options first
            try:
                _check_formats(self.paths())  # the FileHandler matches any .json
            except GLStateError as e:
                return _error(self, e)
            return self.invoke_popup(context)
        return super().invoke(context, event)

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        for name in ("set_camera", "set_resolution", "set_world", "light_model", "light_clash"):
            layout.prop(self, name)

    def paths(self) -> list[str]:
        if self.files and self.directory:
            return [os.path.join(self.directory, f.name) for f in self.files if f.name]
        return [self.filepath]

    def execute(self, context):
        from ...core import scene as core_scene
        from ..scene_io import import_plan, importer, rollback

        options = import_plan.ImportOptions(collection=context.collection, set_camera=self.set_camera,
                                            set_resolution=self.set_resolution, set_world=self.set_world,
                                            light_model=self.light_model, light_clash=self.light_clash)
        results = []
        try:
            _check_formats(self.paths())
            scenes = [(path, _named(path, core_scene.load, path)) for path in self.paths()]  # all read, then written
            with rollback.restored_on_error(context.scene):  # several files: all of them or none
                for path, s in scenes:
                    results.append(_named(path, importer.build_scene, s, context.scene, options=options))
        except (GLStateError, OSError) as e:
            return _error(self, e)
        _select(context, [o for r in results for o in (*r.objects, *(o.parent for o in r.objects if o.parent),
                                                         *r.lights, r.camera)])
        for r in results:
            for old, new in r.remapped.items():
                self.report({"WARNING"}, f"GL_LIGHT{old} of the file imported as GL_LIGHT{new} (GL_LIGHT{old} is "
                                         "taken in this file)")
            for note in r.notes:
                self.report({"INFO"}, note)
        objects = sum(len(r.objects) for r in results)
        lights = sum(len(r.lights) for r in results)
        self.report({"INFO"}, f"imported {objects} object(s), {lights} GL light(s) and a camera into collection "
                              f"{context.collection.name!r}")
        return {"FINISHED"}


def _named(path: str, fn, *args, **kw):
    """fn(*args, **kw), a GL error's field prefixed with the file's name."""
    try:
        return fn(*args, **kw)
    except GLStateError as e:
        raise GLStateError(f"{os.path.basename(path)}: {e.path}", e.value, e.rule) from None


def _check_formats(paths) -> None:
    """Refuse a JSON file that is not a scene file by its "format" (other errors: the loader's)."""
    import json

    from ...core import scene as core_scene

    for path in paths:
        try:
            with open(path, encoding="utf-8") as f:
                data = json.load(f)
        except (OSError, ValueError):
            continue  # core_scene.load says what is wrong with it
        fmt = data.get("format") if isinstance(data, dict) else None
        if fmt != core_scene.FORMAT:
            raise GLStateError(f"{os.path.basename(path)}: format", fmt,
                               f"not a GL lighting scene file (must be {core_scene.FORMAT!r})")


def _select(context, objects) -> None:
    """The imported objects selected, the first one active, as Blender's importers leave them."""
    if not objects:
        return
    for o in context.view_layer.objects:
        if o.select_get():
            o.select_set(False)
    for o in objects:
        if o.name in context.view_layer.objects:
            o.select_set(True)
    context.view_layer.objects.active = objects[0]


class GL_LIGHTING_FH_scene(bpy.types.FileHandler):
    """Scene files dropped on the 3D Viewport or the Outliner run the import (options in a popup)."""

    bl_idname = "GL_LIGHTING_FH_scene"
    bl_label = "GL Lighting Scene"
    bl_import_operator = GL_LIGHTING_OT_import_scene.bl_idname
    bl_export_operator = "export_scene.gl_lighting"
    bl_file_extensions = ".json"

    @classmethod
    def poll_drop(cls, context):
        return poll_file_object_drop(context)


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
        if not res.scene.objects:
            self.report({"WARNING"}, f"{self.filepath}: no object exported (no visible mesh has a GL material)")
        return {"FINISHED"}


def _menu_light_add(self, context):
    self.layout.operator(GL_LIGHTING_OT_light_add.bl_idname, text="GL Light", icon="LIGHT")


def _menu_import(self, context):
    self.layout.operator(GL_LIGHTING_OT_import_scene.bl_idname, text="GL Lighting Scene (.json)")


def _menu_export(self, context):
    self.layout.operator(GL_LIGHTING_OT_export_scene.bl_idname, text="GL Lighting Scene (.json)")


classes = (GL_LIGHTING_OT_compile, GL_LIGHTING_OT_apply, GL_LIGHTING_OT_remove, GL_LIGHTING_OT_setup_exact_render,
           GL_LIGHTING_OT_restore_render_settings, GL_LIGHTING_OT_fix_color_management,
           GL_LIGHTING_OT_light_add, GL_LIGHTING_OT_light_make, GL_LIGHTING_OT_light_reset,
           GL_LIGHTING_OT_import_scene, GL_LIGHTING_OT_export_scene)
file_handlers = (GL_LIGHTING_FH_scene,)


def register():
    from ..registration import register_classes

    register_classes(classes + file_handlers)
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)
    bpy.types.TOPBAR_MT_file_export.append(_menu_export)
    bpy.types.VIEW3D_MT_light_add.append(_menu_light_add)


def unregister():
    bpy.types.VIEW3D_MT_light_add.remove(_menu_light_add)
    bpy.types.TOPBAR_MT_file_export.remove(_menu_export)
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)
    from ..registration import unregister_classes

    unregister_classes(classes + file_handlers)
