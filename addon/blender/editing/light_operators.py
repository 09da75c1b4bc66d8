"""GL lights: add one (gl_lighting.light_add, also Add ▸ Light ▸ GL Light), make a Blender light
a GL light (gl_lighting.light_make), reset one to GL's initial state for its index
(gl_lighting.light_reset), re-specify one for the selected objects' draws (a placement,
gl_lighting.light_placement_add; gl_lighting.light_placement_clear undoes it for one object).
"""
from __future__ import annotations

import math

import bpy
from bpy.props import BoolProperty, IntProperty
from mathutils import Matrix

from ...core import state as st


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


def _display_of(obj) -> tuple:
    """What sync_light_display may change on the Blender light, as the report words it."""
    d = obj.data
    return (d.type.title(), f"{d.energy:g} W" if d.type != "SUN" else f"{d.energy:g}",
            "(" + ", ".join(f"{c:.3g}" for c in d.color) + ")", "on" if d.use_shadow else "off")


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
        before = _display_of(obj)
        make_gl_light(obj, _free_index(context.scene))
        live_updates.structure_changed(obj)
        power = "strength" if obj.data.type == "SUN" else "power"  # Blender's own name for the field
        changed = [f"{label} {a} → {b}" for label, a, b in zip(("type", power, "color", "shadow"), before,
                                                                 _display_of(obj)) if a != b]
        index = int(obj.get("gl_index", 0))
        self.report({"INFO"}, f"{obj.name!r} is GL_LIGHT{index}" + (
            f"; the Blender light now shows GL's diffuse term in Solid view and Material Preview: "
            f"{', '.join(changed)} (GL materials ignore these)" if changed else ""))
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


class GL_LIGHTING_OT_light_placement_add(bpy.types.Operator):
    """Re-specify GL_LIGHT<i> for the selected objects' draws: a copy of the scene's light, a
    placement that only they see (move it, or change its values, without touching the others')"""

    bl_idname = "gl_lighting.light_placement_add"
    bl_label = "Re-specify Light for Selected"
    bl_options = {"REGISTER", "UNDO"}

    index: IntProperty(name="Index", min=0, max=st.MAX_GL_LIGHTS - 1, default=0, description="GL_LIGHT<i>")

    def execute(self, context):
        from . import live_updates
        from .. import stored_state

        scene = context.scene
        try:
            light = next((l for l in stored_state.scene_lights(scene) if l.index == self.index), None)
        except st.GLStateError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        if light is None:
            self.report({"ERROR"}, f"index = {self.index}: the scene has no GL_LIGHT{self.index} to re-specify")
            return {"CANCELLED"}
        targets = [o for o in dict.fromkeys([context.object] + list(context.selected_objects))
                   if o is not None and o.type == "MESH"]
        if not targets:
            self.report({"ERROR"}, "select the mesh objects whose draws see the light re-specified")
            return {"CANCELLED"}
        placement = light.obj.copy()
        if light.obj.data is not None:
            placement.data = light.obj.data.copy()
        placement.name = f"GL_LIGHT{self.index} placement"
        for coll in light.obj.users_collection:
            coll.objects.link(placement)
        placement[stored_state.PLACEMENT_PROP] = True
        for o in targets:
            stored_state.set_object_placement(o, self.index, placement)
            live_updates.structure_changed(o)
        return {"FINISHED"}


class GL_LIGHTING_OT_light_placement_clear(bpy.types.Operator):
    """The active object's draw sees the scene's GL_LIGHT<i> again (the placement itself stays)"""

    bl_idname = "gl_lighting.light_placement_clear"
    bl_label = "See the Scene's Light"
    bl_options = {"REGISTER", "UNDO"}

    index: IntProperty(name="Index", min=0, max=st.MAX_GL_LIGHTS - 1, default=0, description="GL_LIGHT<i>")

    def execute(self, context):
        from . import live_updates
        from .. import stored_state

        obj = context.object
        if obj is None or stored_state.placement_prop(self.index) not in obj:
            return {"CANCELLED"}
        stored_state.set_object_placement(obj, self.index, None)
        live_updates.structure_changed(obj)
        return {"FINISHED"}


def _menu_light_add(self, context):
    self.layout.operator(GL_LIGHTING_OT_light_add.bl_idname, text="GL Light", icon="LIGHT")


classes = (GL_LIGHTING_OT_light_add, GL_LIGHTING_OT_light_make, GL_LIGHTING_OT_light_reset,
           GL_LIGHTING_OT_light_placement_add, GL_LIGHTING_OT_light_placement_clear)


def register():
    from ..registration import register_classes

    register_classes(classes)
    bpy.types.VIEW3D_MT_light_add.append(_menu_light_add)


def unregister():
    bpy.types.VIEW3D_MT_light_add.remove(_menu_light_add)
    from ..registration import unregister_classes

    unregister_classes(classes)
