"""Operators: compile the scene's GL materials, import a GL scene file."""
from __future__ import annotations

import bpy
from bpy_extras.io_utils import ImportHelper

from ..core.state import GLStateError


class GL_LIGHTING_OT_compile(bpy.types.Operator):
    """Build (or reuse) the GL lighting node groups of every GL material in the scene"""

    bl_idname = "gl_lighting.compile"
    bl_label = "Compile GL Lighting"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        from . import compiler

        try:
            res = compiler.compile_scene(context.scene)
        except GLStateError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        built = [name for name, g in res.groups.items() if g["created"]]
        self.report({"INFO"}, f"{len(res.keys)} GL materials, {len(res.groups)} groups ({len(built)} built), "
                              f"{len(res.rewired)} rewired in {res.seconds:.3f} s")
        return {"FINISHED"}


class GL_LIGHTING_OT_import_scene(bpy.types.Operator, ImportHelper):
    """Import a gl_lighting scene file (JSON) and compile its materials"""

    bl_idname = "import_scene.gl_lighting"
    bl_label = "Import GL Lighting Scene"
    bl_options = {"REGISTER", "UNDO"}
    filename_ext = ".json"
    filter_glob: bpy.props.StringProperty(default="*.json", options={"HIDDEN"})

    def execute(self, context):
        from ..core import scene as core_scene
        from . import scene_import

        try:
            s = core_scene.load(self.filepath)
            scene_import.build_scene(s, context.scene)
        except GLStateError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        return {"FINISHED"}


def _menu_import(self, context):
    self.layout.operator(GL_LIGHTING_OT_import_scene.bl_idname, text="GL Lighting Scene (.json)")


classes = (GL_LIGHTING_OT_compile, GL_LIGHTING_OT_import_scene)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
