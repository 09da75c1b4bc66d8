"""Properties-editor panels: the GL light (Light tab), the GL material (Material tab) and the
scene's GL state (Scene tab). Blender's conventions: use_property_split, keyframe decorators,
sub-panels, header toggles for on/off state (GL_LIGHTING, glEnable(GL_LIGHT<i>), the spotlight,
GL_COLOR_MATERIAL).

Every animatable field keys the stored state (editing/animation.py): a field that is the stored
value (a number, a switch) is the ID property itself, so hover + I, the decorator and the field's
keyed color are Blender's own; a field that is a view of it (RGB without the alpha, the spot
toggle and cone over GL_SPOT_CUTOFF, the light type over gl_directional, a front value that
also writes the back) is the RNA front with the ID property's decorator beside it."""
from __future__ import annotations

import bpy
from bpy.app.translations import pgettext_iface as iface_

from ... import stored_state
from ...registration import register_classes, unregister_classes
from .. import presets_menu
from . import colour_status, status

# --- Light tab ----------------------------------------------------------------------------------


class _LightTab:
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "data"

    @classmethod
    def poll(cls, context):
        obj = context.object
        return obj is not None and obj.type == "LIGHT" and getattr(context, "light", None) is not None


class _GLLightSub(_LightTab):
    bl_parent_id = "DATA_PT_gl_light"

    @classmethod
    def poll(cls, context):
        return super().poll(context) and stored_state.is_gl_light(context.object)


def _split(layout):
    layout.use_property_split = True
    layout.use_property_decorate = True
    return layout


def _value(layout, idblock, group, attr, id_name, **kw):
    """The stored ID property itself, labelled as its RNA front (which is drawn while the ID
    property does not exist yet)."""
    if id_name in idblock:
        kw.setdefault("text", group.bl_rna.properties[attr].name)
        layout.prop(idblock, f'["{id_name}"]', **kw)
    else:
        layout.prop(group, attr, **kw)


def _view(layout, idblock, group, attr, id_name, **kw):
    """The RNA front, with the decorator of the ID property it writes."""
    row = layout.row(align=True)
    row.use_property_decorate = False
    row.prop(group, attr, **kw)
    if id_name in idblock:
        row.prop_decorator(idblock, f'["{id_name}"]')
    else:  # nothing stored yet: a key on the front creates it (editing/animation.py)
        row.prop_decorator(group, attr)


class DATA_PT_gl_light(_LightTab, bpy.types.Panel):
    bl_label = "GL Light"

    def draw_header_preset(self, context):
        if stored_state.is_gl_light(context.object):
            presets_menu.draw_header_menu(self.layout, "lights")

    def draw_header(self, context):
        obj = context.object
        if stored_state.is_gl_light(obj):
            _value(self.layout, obj, obj.gl_light, "enabled", "gl_enabled", text="")

    def draw(self, context):
        layout = self.layout
        obj = context.object
        if not stored_state.is_gl_light(obj):
            layout.label(text="Not a GL light: its Blender settings do not reach GL materials")
            layout.operator("gl_lighting.light_make", icon="LIGHT")
            return
        gl = obj.gl_light
        _split(layout)
        col = layout.column()
        col.active = gl.enabled
        col.prop(gl, "index")
        if status.beyond_gl(gl.index):
            row = col.row()
            row.alert = True
            row.label(text=status.BEYOND_GL, icon="ERROR")
        if stored_state.is_light_placement(obj):  # a light re-specified between draws
            users = status.placement_users(context.scene, obj)
            col.label(text=iface_("Placement of GL_LIGHT{index}, seen by {n} object(s) in place of the scene's").format(
                index=gl.index, n=len(users)), icon="LINKED", translate=False)
        others = [o.name for o in status.lights_by_index(context.scene).get(gl.index, []) if o != obj]
        if others and not stored_state.is_light_placement(obj):
            row = col.row()
            row.alert = True
            row.label(text=iface_("GL_LIGHT{index} is also {names}: each index may appear once").format(
                index=gl.index, names=", ".join(others)), icon="ERROR", translate=False)
        _view(col, obj, gl, "light_type", "gl_directional", expand=True)
        if gl.light_type == "DIRECTIONAL":
            col.label(text="Shines along the object's −Z (GL_POSITION w = 0)", icon="INFO")
        error = status.scene_error(context.scene)
        if error:
            row = layout.row()
            row.alert = True
            row.label(text=error, icon="ERROR")
        colour_status.draw_warning(layout, context.scene, compact=True)
        layout.operator("gl_lighting.light_reset", icon="LOOP_BACK")


class DATA_PT_gl_light_colors(_GLLightSub, bpy.types.Panel):
    bl_label = "Colors"

    def draw(self, context):
        obj = context.object
        gl = obj.gl_light
        col = _split(self.layout).column()
        col.active = gl.enabled
        for name in ("ambient", "diffuse", "specular"):
            _view(col, obj, gl, f"{name}_rgb", f"gl_{name}")


class DATA_PT_gl_light_spot(_GLLightSub, bpy.types.Panel):
    bl_label = "Spotlight"

    def draw_header(self, context):
        self.layout.prop(context.object.gl_light, "spot", text="")

    def draw(self, context):
        obj = context.object
        gl = obj.gl_light
        col = _split(self.layout).column()
        col.active = gl.enabled and gl.spot
        _view(col, obj, gl, "spot_cutoff", "gl_spot_cutoff")
        _value(col, obj, gl, "spot_exponent", "gl_spot_exponent")
        _value(col, obj, gl, "spot_direction", "gl_spot_direction")
        if not gl.spot:
            col.label(text="Off: GL_SPOT_CUTOFF = 180 (no cone)", icon="INFO")


class DATA_PT_gl_light_attenuation(_GLLightSub, bpy.types.Panel):
    bl_label = "Attenuation"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        obj = context.object
        gl = obj.gl_light
        col = _split(self.layout).column()
        col.active = gl.enabled and gl.light_type == "POSITIONAL"
        for name in ("constant_attenuation", "linear_attenuation", "quadratic_attenuation"):
            _value(col, obj, gl, name, f"gl_{name}")
        if gl.light_type == "DIRECTIONAL":
            col.label(text="GL ignores attenuation for directional lights", icon="INFO")


# --- Material tab -------------------------------------------------------------------------------


class _MaterialTab:
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "material"

    @classmethod
    def poll(cls, context):
        return getattr(context, "material", None) is not None


class _GLMaterialSub(_MaterialTab):
    bl_parent_id = "MATERIAL_PT_gl_material"

    @classmethod
    def poll(cls, context):
        return super().poll(context) and stored_state.is_gl_material(context.material)


def _material_face(layout, mat, face):
    gm = mat.gl_material
    for ch in stored_state.MATERIAL_CHANNELS:
        _view(layout, mat, gm, f"{face}_{ch}_rgb", f"gl_{face}_{ch}")
    _view(layout, mat, gm, f"{face}_shininess", f"gl_{face}_shininess")  # the front's setter may write the back


class MATERIAL_PT_gl_material(_MaterialTab, bpy.types.Panel):
    bl_label = "GL Material"

    def draw_header_preset(self, context):
        presets_menu.draw_header_menu(self.layout, "materials")

    def draw(self, context):
        layout = self.layout
        mat = context.material
        if not stored_state.is_gl_material(mat):
            layout.label(text="Not a GL material")
            op = layout.operator("gl_lighting.apply", text="Apply GL Lighting", icon="NODE_MATERIAL")
            op.scope = "ACTIVE"
            return
        st = status.material_status(context.scene, mat)
        col = layout.column(align=True)
        if st.error:
            row = col.row()
            row.alert = True
            row.label(text=st.error, icon="ERROR")
        elif st.stale:  # the state key itself is in the closed Compiled Node Group sub-panel
            row = col.row()
            row.alert = True
            row.label(text=status.STALE, icon="ERROR")
        else:
            col.label(text=status.UP_TO_DATE, icon="CHECKMARK")
        colour_status.draw_warning(layout, context.scene, compact=True)
        row = layout.row(align=True)
        op = row.operator("gl_lighting.apply", text="Apply", icon="FILE_REFRESH")
        op.scope = "ACTIVE"
        op = row.operator("gl_lighting.remove", text="Remove", icon="X")
        op.scope = "ACTIVE"


class MATERIAL_PT_gl_front(_GLMaterialSub, bpy.types.Panel):
    bl_label = "Front"

    def draw(self, context):
        _material_face(_split(self.layout).column(), context.material, "front")


class MATERIAL_PT_gl_compiled(_GLMaterialSub, bpy.types.Panel):
    """For the curious and for bug reports: the node group (state key) the material compiles to."""
    bl_label = "Compiled Node Group"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        st = status.material_status(context.scene, context.material)
        col = self.layout.column(align=True)
        col.label(text=iface_("State key: {key}").format(key=st.group_name), icon="NODETREE", translate=False)
        if st.stale:
            compiled = st.compiled.name() if st.compiled is not None else "nothing yet"
            col.label(text=iface_("Compiled for: {key}").format(key=compiled), translate=False)
        col.label(text="The GL state this material's lighting tree is built for (the sidebar's GL tab lists them)")


class MATERIAL_PT_gl_back(_GLMaterialSub, bpy.types.Panel):
    bl_label = "Back"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        gm = context.material.gl_material
        layout = _split(self.layout)
        layout.prop(gm, "back_same_as_front")
        col = layout.column()
        col.active = not gm.back_same_as_front
        _material_face(col, context.material, "back")
        if not stored_state.shown_scene_value(context.scene, "gl_two_side"):
            layout.label(text="Used only with Two-Sided lighting (Scene tab)", icon="INFO")


# --- Scene tab ----------------------------------------------------------------------------------


class _SceneTab:
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "scene"

    @classmethod
    def poll(cls, context):
        return context.scene is not None


class SCENE_PT_gl_lighting(_SceneTab, bpy.types.Panel):
    bl_label = "GL Lighting"

    def draw_header(self, context):
        _value(self.layout, context.scene, context.scene.gl_state, "lighting", "gl_lighting", text="")

    def draw(self, context):
        scene = context.scene
        gs = scene.gl_state
        layout = _split(self.layout)
        col = layout.column()
        col.prop(gs, "method")
        if gs.method == "PIXEL":  # labelled wherever it is chosen: never GL's look in disguise
            note = col.row()
            note.alert = True
            note.label(text=status.PER_PIXEL_NOTE, icon="ERROR")
        col.separator()
        row = col.row()
        row.active = gs.method == "VERTEX"  # the per-pixel method does not use glShadeModel
        row.prop(gs, "shade_model")
        col.prop(gs, "normal_mode")
        error = status.scene_error(scene)
        if error:
            row = layout.row()
            row.alert = True
            row.label(text=error, icon="ERROR")
        colour_status.draw_warning(layout, scene)
        row = layout.row(align=True)
        row.operator("gl_lighting.apply", text="Apply to Scene", icon="NODE_MATERIAL").scope = "SCENE"
        row.operator("gl_lighting.remove", text="Remove", icon="X").scope = "SCENE"
        layout.prop(gs, "live_update")


class SCENE_PT_gl_light_model(_SceneTab, bpy.types.Panel):
    bl_label = "Light Model"
    bl_parent_id = "SCENE_PT_gl_lighting"

    def draw(self, context):
        scene = context.scene
        gs = scene.gl_state
        col = _split(self.layout).column()
        col.active = gs.lighting
        _view(col, scene, gs, "ambient_rgb", "gl_ambient")
        _value(col, scene, gs, "local_viewer", "gl_local_viewer")
        _value(col, scene, gs, "two_side", "gl_two_side")
        col.prop(gs, "separate_specular")


class SCENE_PT_gl_color_material(_SceneTab, bpy.types.Panel):
    bl_label = "Color Material"
    bl_parent_id = "SCENE_PT_gl_lighting"
    bl_options = {"DEFAULT_CLOSED"}

    def draw_header(self, context):
        _value(self.layout, context.scene, context.scene.gl_state, "color_material", "gl_color_material", text="")

    def draw(self, context):
        gs = context.scene.gl_state
        col = _split(self.layout).column()
        col.active = gs.lighting and gs.color_material
        col.prop(gs, "color_material_face")
        col.prop(gs, "color_material_mode")
        col.label(text="The current color is each mesh's gl_color attribute", icon="INFO")


class SCENE_PT_gl_render(_SceneTab, bpy.types.Panel):
    bl_label = "Exact Render"  # open: Set Up Exact Render is the step every first session needs
    bl_parent_id = "SCENE_PT_gl_lighting"

    def draw(self, context):
        layout = _split(self.layout)
        _view(layout, context.scene, context.scene.gl_state, "clear_color", "gl_clear_color")
        layout.operator("gl_lighting.setup_exact_render", icon="RENDER_STILL")
        layout.label(text="Cycles CPU, 1 sample, 32-bit EXR, Raw view, black world", icon="INFO")
        colour_status.draw_backup(layout, context.scene)


classes = (DATA_PT_gl_light, DATA_PT_gl_light_colors, DATA_PT_gl_light_spot, DATA_PT_gl_light_attenuation,
           MATERIAL_PT_gl_material, MATERIAL_PT_gl_front, MATERIAL_PT_gl_back, MATERIAL_PT_gl_compiled,
           SCENE_PT_gl_lighting, SCENE_PT_gl_light_model, SCENE_PT_gl_color_material, SCENE_PT_gl_render)


def register():
    register_classes(classes)


def unregister():
    unregister_classes(classes)
