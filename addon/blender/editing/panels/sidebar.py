"""The 3D viewport's sidebar (N panel) tab 'GL': GL lights 0–7 with their enable toggles, lights
beyond GL, and the state key each GL material compiles to."""
from __future__ import annotations

import bpy
from bpy.app.translations import pgettext_iface as iface_

from ....core import state as st
from ...nodegen import compiler
from ... import stored_state
from ...registration import register_classes, unregister_classes
from . import status


class _GLTab:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "GL"


_ICONS = {"SUN": "LIGHT_SUN", "SPOT": "LIGHT_SPOT", "POINT": "LIGHT_POINT", "AREA": "LIGHT_AREA"}


def _light_row(layout, index, objs, active):
    row = layout.row(align=True)
    obj = objs[0]
    row.alert = len(objs) > 1 or status.beyond_gl(index)
    if "gl_enabled" in obj:  # the stored switch itself: hover + I keys what renders
        row.prop(obj, '["gl_enabled"]', text="")
    else:
        row.prop(obj.gl_light, "enabled", text="")
    icon = _ICONS.get(getattr(obj.data, "type", ""), "LIGHT") if obj.type == "LIGHT" else "EMPTY_DATA"
    if obj.gl_light.light_type == "DIRECTIONAL":
        text = iface_("GL_LIGHT{index}  {name}  (directional)")
    elif obj.gl_light.spot:
        text = iface_("GL_LIGHT{index}  {name}  (positional, spot {cutoff:g}°)")
    else:
        text = iface_("GL_LIGHT{index}  {name}  (positional)")
    sub = row.row()
    sub.active = obj.gl_light.enabled
    sub.label(text=text.format(index=index, name=obj.name, cutoff=obj.gl_light.spot_cutoff), icon=icon,
              translate=False)
    if obj == active:
        row.label(text="", icon="RESTRICT_SELECT_OFF")
    for other in objs[1:]:
        r = layout.row()
        r.alert = True
        r.label(text=iface_("GL_LIGHT{index} also {name}: each index may appear once").format(
            index=index, name=other.name), icon="ERROR", translate=False)


class VIEW3D_PT_gl_lights(_GLTab, bpy.types.Panel):
    bl_label = "GL Lights"

    def draw(self, context):
        layout = self.layout
        scene = context.scene
        table = status.lights_by_index(scene)
        col = layout.column(align=True)
        for i in range(st.MAX_GL_LIGHTS):
            if i in table:
                _light_row(col, i, table[i], context.object)
            else:
                row = col.row(align=True)
                sub = row.row()
                sub.active = False
                sub.label(text=f"GL_LIGHT{i}  —", icon="BLANK1", translate=False)  # GL's name: not translated
                row.operator("gl_lighting.light_add", text="", icon="ADD").index = i
        beyond = sorted(i for i in table if status.beyond_gl(i))
        if beyond:
            layout.label(text=status.BEYOND_GL, icon="ERROR")
            col = layout.column(align=True)
            for i in beyond:
                _light_row(col, i, table[i], context.object)
        error = status.scene_error(scene)
        if error:
            row = layout.row()
            row.alert = True
            row.label(text=error, icon="ERROR")


class VIEW3D_PT_gl_state(_GLTab, bpy.types.Panel):
    bl_label = "GL State Keys"

    def draw(self, context):
        layout = self.layout
        scene = context.scene
        gs = scene.gl_state
        row = layout.row()
        try:
            method = stored_state.scene_method(scene)
        except st.GLStateError as e:
            method = str(e)
        texts = {("smooth", True): "GL_LIGHTING on, per vertex (GL_SMOOTH)",
                 ("flat", True): "GL_LIGHTING on, per vertex (GL_FLAT)",
                 ("pixel", True): "GL_LIGHTING on, per pixel (a deviation)",
                 ("smooth", False): "GL_LIGHTING off, per vertex (GL_SMOOTH)",
                 ("flat", False): "GL_LIGHTING off, per vertex (GL_FLAT)",
                 ("pixel", False): "GL_LIGHTING off, per pixel (a deviation)"}
        text = texts.get((method, bool(gs.lighting)))
        row.label(text=iface_(text) if text else method, icon="SHADING_RENDERED", translate=False)
        mats = compiler.scene_materials(scene)
        if not mats:
            layout.label(text="No GL material yet", icon="INFO")
            layout.operator("gl_lighting.apply", text="Apply to Selected", icon="NODE_MATERIAL").scope = "SELECTED"
            return
        active = context.object
        mine = {s.material for s in getattr(active, "material_slots", ()) if s.material is not None} if active else set()
        mats = sorted(mats, key=lambda m: (m not in mine, m.name))
        col = layout.column(align=True)
        keys = set()
        for m in mats:
            st_ = status.material_status(scene, m)
            row = col.row()
            row.alert = st_.error is not None or st_.stale
            icon = "RADIOBUT_ON" if m in mine else "MATERIAL"
            if st_.error:
                text = iface_("{material}: {error}").format(material=m.name, error=st_.error)
            elif st_.stale:
                text = iface_("{material}: {key} (stale: Apply)").format(material=m.name, key=st_.group_name)
            else:
                text = iface_("{material}: {key}").format(material=m.name, key=st_.group_name)
            row.label(text=text, icon=icon, translate=False)
            if st_.key is not None:
                keys.add(st_.key.to_json())
        layout.label(text=iface_("{keys} state key(s), {materials} GL material(s)").format(
            keys=len(keys), materials=len(mats)), translate=False)


classes = (VIEW3D_PT_gl_lights, VIEW3D_PT_gl_state)


def register():
    register_classes(classes)


def unregister():
    unregister_classes(classes)
