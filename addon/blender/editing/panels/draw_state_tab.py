"""Object tab: "GL Draw State", the GL state this object is drawn with (editing/draw_state_props.py).
Each field reads "As Scene" until given a value of its own; errors of the stored values are shown
in GL's words, as in the other tabs."""
from __future__ import annotations

import bpy

from ... import stored_state
from ...registration import register_classes, unregister_classes


class OBJECT_PT_gl_draw_state(bpy.types.Panel):
    bl_label = "GL Draw State"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "object"
    bl_options = {"DEFAULT_CLOSED"}

    @classmethod
    def poll(cls, context):
        obj = context.object
        return obj is not None and obj.type == "MESH" and hasattr(obj, "gl_draw")

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        obj, d = context.object, context.object.gl_draw
        for e in stored_state.stored_errors(obj):
            layout.label(text=str(e), icon="ERROR")
        try:
            stored_state.object_placements(obj)
        except stored_state.st.GLStateError as e:  # a placement deleted, or not one
            layout.label(text=str(e), icon="ERROR")
        col = layout.column()
        col.prop(d, "lighting", text="GL_LIGHTING")
        col.prop(d, "shade_model", text="Shade Model")
        col.prop(d, "normal_mode", text="Normals")
        col = layout.column(heading="Light Model")
        col.prop(d, "two_side", text="Two-Sided")
        col.prop(d, "local_viewer", text="Local Viewer")
        col.prop(d, "color_control", text="Color Control")
        col.prop(d, "own_ambient", text="Own Ambient")
        if d.own_ambient:
            col.prop(d, "ambient", text="Ambient")
        col = layout.column(heading="Color Material")
        col.prop(d, "color_material", text="GL_COLOR_MATERIAL")
        col.prop(d, "color_material_face", text="Face")
        col.prop(d, "color_material_mode", text="Mode")
        col = layout.column(heading="Faces")
        col.prop(d, "front_face", text="Front Face")
        col.prop(d, "cull_face", text="Culling")
        try:
            indices = [l.index for l in stored_state.scene_lights(context.scene) if l.index < 8]
        except Exception:  # an invalid light is shown by the Light tab
            indices = []
        if indices:
            col = layout.column(heading="Lights")
            for i in indices:
                col.prop(d, f"light{i}", text=f"GL_LIGHT{i}")
                name = stored_state.placement_prop(i)
                if name in obj:  # re-specified for this draw: the placement it sees GL_LIGHTi at
                    row = col.row(align=True)
                    row.prop(obj, f'["{name}"]', text=f"GL_LIGHT{i} Placement")
                    row.operator("gl_lighting.light_placement_clear", text="", icon="X").index = i
                else:
                    col.operator("gl_lighting.light_placement_add", text=f"Re-specify GL_LIGHT{i}",
                                 icon="LIGHT").index = i


classes = (OBJECT_PT_gl_draw_state,)


def register():
    register_classes(classes)


def unregister():
    unregister_classes(classes)
