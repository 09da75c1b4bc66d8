"""Preset menus in the GL Material and GL Light panel headers, as Blender's own panels have them.

The presets are the data files of presets/materials and presets/lights (read by
core.presets, which validates them and never runs them: Blender's own preset system writes
Python files and is not used), plus the user's own, saved by "Save as Preset" into one file
per kind in the extension's user directory (a user presets file is a presets file like the
bundled ones). Applying a material preset writes glMaterial values on the active material, or
on the active material of every selected object, and compiles them; applying a light preset
writes the glLight values on the active or selected GL lights; the object keeps its place,
and the spot direction is taken in the object's own frame, as the GL Light panel shows it.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import bpy
from bpy.props import EnumProperty, StringProperty

from ...core import presets as core_presets
from ...core import state as st
from ...core.state import GLStateError
from .. import stored_state
from ..registration import register_classes, unregister_classes

BUNDLED = Path(__file__).resolve().parents[3] / "presets"
USER_FILE = {"materials": "user-materials.json", "lights": "user-lights.json"}
SCOPES = (("ACTIVE", "Active", "The active object only"), ("SELECTED", "Selected", "Every selected object"))
_LIGHT_VALUES = ("ambient", "diffuse", "specular", "spot_direction", "spot_exponent", "spot_cutoff",
                 "constant_attenuation", "linear_attenuation", "quadratic_attenuation")


def user_dir() -> Path:
    """Where Save as Preset writes: the extension's user directory (it survives updates of the
    extension); GL_LIGHTING_USER_PRESETS overrides it (tests, studios sharing a folder)."""
    if os.environ.get("GL_LIGHTING_USER_PRESETS"):
        return Path(os.environ["GL_LIGHTING_USER_PRESETS"])
    package = __package__ or ""
    if package.startswith("bl_ext."):
        return Path(bpy.utils.extension_path_user(".".join(package.split(".")[:3]), path="presets", create=True))
    return Path(bpy.utils.user_resource("CONFIG", path="gl_lighting_presets", create=True))


def _user_path(kind: str) -> Path:
    return user_dir() / USER_FILE[kind]


def libraries(kind: str) -> list[tuple[str, core_presets.PresetFile | None, str]]:
    """(path, file or None, error) for the bundled files of this kind, then the user's."""
    paths = sorted((BUNDLED / kind).glob("*.json")) + [_user_path(kind)]
    out = []
    for p in paths:
        if not p.is_file():
            continue
        try:
            out.append((str(p), core_presets.load(p), ""))
        except GLStateError as e:
            out.append((str(p), None, str(e)))
    return out


def _targets(context, scope: str, want) -> list:
    objs = [context.object] if scope == "ACTIVE" else list(context.selected_objects)
    return [o for o in objs if o is not None and want(o)]


# --- applying ----------------------------------------------------------------------------------

class GL_LIGHTING_OT_preset_apply(bpy.types.Operator):
    """Apply a GL preset: glMaterial values to the material, or glLight values to the light"""

    bl_idname = "gl_lighting.preset_apply"
    bl_label = "Apply GL Preset"
    bl_options = {"REGISTER", "UNDO"}

    path: StringProperty(name="File", options={"HIDDEN", "SKIP_SAVE"})
    preset: StringProperty(name="Preset")
    scope: EnumProperty(name="Scope", items=SCOPES, default="ACTIVE")

    def execute(self, context):
        try:
            lib = core_presets.load(self.path)
        except GLStateError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        if lib.kind == "materials":
            return self._material(context, lib)
        return self._light(context, lib)

    def _material(self, context, lib):
        from . import apply_remove

        pair = lib.materials.get(self.preset)
        if pair is None:
            self.report({"ERROR"}, f"preset {self.preset!r}: not in {Path(self.path).name}")
            return {"CANCELLED"}
        objs = _targets(context, self.scope, lambda o: o.type == "MESH")
        mats = list(dict.fromkeys(o.active_material for o in objs if o.active_material is not None))
        bare = [o for o in objs if o.active_material is None]
        if not mats and not bare:
            self.report({"WARNING"}, f"scope {self.scope}: no mesh selected to give the preset to")
            return {"CANCELLED"}
        try:
            apply_remove.validate(context.scene, mats)  # nothing written if the scene's state is refused
            mats += [apply_remove.new_material_for(o) for o in bare]
            for m in mats:
                stored_state.write_material(m, pair)
            apply_remove.apply(context.scene, mats)
        except GLStateError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, f"{self.preset} on {len(mats)} material(s)")
        return {"FINISHED"}

    def _light(self, context, lib):
        from . import live_updates
        from .properties import sync_light_display

        rig, k = _rig_light(lib, self.preset)
        if rig is None:
            self.report({"ERROR"}, f"preset {self.preset!r}: not in {Path(self.path).name}")
            return {"CANCELLED"}
        light = rig.lights[k].light
        objs = _targets(context, self.scope, stored_state.is_gl_light)
        if not objs:
            self.report({"WARNING"}, f"scope {self.scope}: no GL light selected (Use as GL Light first)")
            return {"CANCELLED"}
        for obj in objs:
            for name in _LIGHT_VALUES:
                stored_state.write_light_value(obj, f"gl_{name}", getattr(light, name))
            stored_state.write_light_value(obj, "gl_directional", light.directional)
            sync_light_display(obj)
            live_updates.structure_changed(obj)
        self.report({"INFO"}, f"{self.preset} on {len(objs)} GL light(s); their places are kept")
        return {"FINISHED"}


def _rig_light(lib, name: str):
    """A light preset is named '<rig>' (one light) or '<rig> / GL_LIGHT<i>'."""
    for rig in lib.rigs.values():
        for k, sl in enumerate(rig.lights):
            if name == _light_name(rig, k):
                return rig, k
    return None, 0


def _light_name(rig, k: int) -> str:
    return rig.name if len(rig.lights) == 1 else f"{rig.name} / GL_LIGHT{rig.lights[k].light.index}"


# --- the user's own ----------------------------------------------------------------------------

def _user_doc(kind: str) -> dict:
    p = _user_path(kind)
    if p.is_file():
        return core_presets.load(p).raw
    return {"format": core_presets.FORMAT, "version": core_presets.VERSION, "kind": kind,
            "title": f"My GL {kind}", "source": "saved in Blender with Save as Preset",
            kind if kind == "materials" else "rigs": {}}


def _write_user_doc(kind: str, doc: dict) -> None:
    core_presets.presets_from_dict(doc)  # what is written can be read back
    p = _user_path(kind)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_suffix(".json.part")
    tmp.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    tmp.replace(p)


class GL_LIGHTING_OT_preset_save(bpy.types.Operator):
    """Save the active GL material or GL light as a preset of your own"""

    bl_idname = "gl_lighting.preset_save"
    bl_label = "Save GL Preset"

    kind: EnumProperty(name="Kind", items=(("materials", "Material", ""), ("lights", "Light", "")))
    preset: StringProperty(name="Name", default="My preset")

    def invoke(self, context, event):
        return context.window_manager.invoke_props_dialog(self)

    def execute(self, context):
        try:
            doc = _user_doc(self.kind)
            entry = self._entry(context)
            key = "materials" if self.kind == "materials" else "rigs"
            replaced = self.preset in doc[key]
            doc[key][self.preset] = entry
            _write_user_doc(self.kind, doc)
        except (GLStateError, OSError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, f"preset {self.preset!r} {'replaced' if replaced else 'saved'} in {_user_path(self.kind)}")
        return {"FINISHED"}

    def _entry(self, context) -> dict:
        if self.kind == "materials":
            mat = context.object.active_material if context.object else None
            if mat is None or not stored_state.is_gl_material(mat):
                raise GLStateError("material", getattr(mat, "name", None), "the active object has no GL material")
            pair = st.MaterialPair(*(st.Material(**{ch: stored_state.read_material_value(mat, f"gl_{face}_{ch}")
                                                    for ch in (*stored_state.MATERIAL_CHANNELS, "shininess")})
                                     for face in stored_state.FACES))
            return core_presets.material_preset_dict(pair)
        obj = context.object
        if obj is None or not stored_state.is_gl_light(obj):
            raise GLStateError("light", getattr(obj, "name", None), "the active object is not a GL light")
        light = {name: stored_state.read_light_value(obj, f"gl_{name}") for name in _LIGHT_VALUES}
        light = {k: list(v) if isinstance(v, tuple) else v for k, v in light.items()}
        w = 0.0 if stored_state.read_light_value(obj, "gl_directional") else 1.0
        return {"description": f"GL_LIGHT{stored_state.read_light_value(obj, 'gl_index')} of {obj.name}",
                "lights": [dict(light, index=stored_state.read_light_value(obj, "gl_index"),
                                position=[0.0, 0.0, 1.0, w])]}


class GL_LIGHTING_OT_preset_remove(bpy.types.Operator):
    """Remove one of your own GL presets"""

    bl_idname = "gl_lighting.preset_remove"
    bl_label = "Remove GL Preset"
    bl_options = {"REGISTER"}

    kind: EnumProperty(name="Kind", items=(("materials", "Material", ""), ("lights", "Light", "")))
    preset: StringProperty(name="Name")

    def execute(self, context):
        key = "materials" if self.kind == "materials" else "rigs"
        try:
            doc = _user_doc(self.kind)
            if self.preset not in doc[key]:
                self.report({"WARNING"}, f"preset {self.preset!r}: not one of your own (bundled presets stay)")
                return {"CANCELLED"}
            del doc[key][self.preset]
            _write_user_doc(self.kind, doc)
        except (GLStateError, OSError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, f"preset {self.preset!r} removed")
        return {"FINISHED"}


# --- menus ------------------------------------------------------------------------------------

def _draw_library(layout, kind: str) -> None:
    for path, lib, error in libraries(kind):
        if lib is None:
            row = layout.row()
            row.alert = True
            row.label(text=error[:120], icon="ERROR", translate=False)
            continue
        layout.label(text=lib.title, icon="PRESET", translate=False)
        names = list(lib.materials) if kind == "materials" else [
            _light_name(rig, k) for rig in lib.rigs.values() for k in range(len(rig.lights))]
        for name in names:
            op = layout.operator(GL_LIGHTING_OT_preset_apply.bl_idname, text=name, translate=False)
            op.path, op.preset = path, name
        layout.separator()
    op = layout.operator(GL_LIGHTING_OT_preset_save.bl_idname, text="Save as Preset", icon="ADD")
    op.kind = kind
    user = _user_path(kind)
    if user.is_file():
        layout.menu(GL_LIGHTING_MT_remove_materials.bl_idname if kind == "materials"
                    else GL_LIGHTING_MT_remove_lights.bl_idname, icon="REMOVE")


class GL_LIGHTING_MT_material_presets(bpy.types.Menu):
    bl_idname = "GL_LIGHTING_MT_material_presets"
    bl_label = "GL Material Presets"

    def draw(self, context):
        _draw_library(self.layout, "materials")


class GL_LIGHTING_MT_light_presets(bpy.types.Menu):
    bl_idname = "GL_LIGHTING_MT_light_presets"
    bl_label = "GL Light Presets"

    def draw(self, context):
        _draw_library(self.layout, "lights")


def _draw_removals(layout, kind: str) -> None:
    try:
        doc = _user_doc(kind)
    except GLStateError as e:
        layout.label(text=str(e)[:120], icon="ERROR", translate=False)
        return
    for name in doc["materials" if kind == "materials" else "rigs"]:
        op = layout.operator(GL_LIGHTING_OT_preset_remove.bl_idname, text=name, translate=False)
        op.kind, op.preset = kind, name


class GL_LIGHTING_MT_remove_materials(bpy.types.Menu):
    bl_idname = "GL_LIGHTING_MT_remove_materials"
    bl_label = "Remove My Preset"

    def draw(self, context):
        _draw_removals(self.layout, "materials")


class GL_LIGHTING_MT_remove_lights(bpy.types.Menu):
    bl_idname = "GL_LIGHTING_MT_remove_lights"
    bl_label = "Remove My Preset"

    def draw(self, context):
        _draw_removals(self.layout, "lights")


def draw_header_menu(layout, kind: str) -> None:
    """The preset button of a panel header (Panel.draw_header_preset)."""
    layout.menu(GL_LIGHTING_MT_material_presets.bl_idname if kind == "materials"
                else GL_LIGHTING_MT_light_presets.bl_idname, text="", icon="PRESET")


classes = (GL_LIGHTING_OT_preset_apply, GL_LIGHTING_OT_preset_save, GL_LIGHTING_OT_preset_remove,
           GL_LIGHTING_MT_remove_materials, GL_LIGHTING_MT_remove_lights, GL_LIGHTING_MT_material_presets,
           GL_LIGHTING_MT_light_presets)


def register():
    register_classes(classes)


def unregister():
    unregister_classes(classes)
