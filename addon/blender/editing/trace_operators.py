"""File ▸ Import ▸ GL Trace (.trace): a frame of an apitrace capture of a legacy GL program, built
in the current file (docs/legacy-import.md), and a .trace dropped on the 3D Viewport or the
Outliner (GL_LIGHTING_FH_trace).

The frame is read whole by the core's trace import (what `import-trace` does) into a Scene in
memory (scene_io/trace_scene.py), then goes through the scene import (import_plan.py validates
everything before anything is written, rollback.py undoes a failure while writing), into the
active collection with the scene import's options. So a trace the import refuses, or a frame
the Blender layer does not build, changes nothing in the file.
"""
from __future__ import annotations

import os

import bpy
from bpy.props import IntProperty, StringProperty
from bpy_extras.io_utils import ImportHelper, poll_file_object_drop

from ...core.state import GLStateError
from .file_operators import SceneImportOptions, _named, report_result, select_imported
from .operators import _error

# the command's option names in the trace import's messages, as the operator calls them
_UI_WORDS = (("--frame ", "Frame "), ("--call ", "Up to Call "))


def _ui_message(path: str, e: Exception) -> str:
    """The trace import's message with the operator's option names, and the file named once."""
    text = str(e)
    for cli, ui in _UI_WORDS:
        text = text.replace(cli, ui)
    name = os.path.basename(path)
    return text if (path in text or text.startswith(name)) else f"{name}: {text}"


class GL_LIGHTING_OT_import_trace(bpy.types.Operator, ImportHelper, SceneImportOptions):
    """Import a frame of an apitrace capture of a legacy OpenGL program (fixed-function pipeline) into the active
    collection: its draws as objects with their GL state, GL lights, GL materials and a GL camera"""

    bl_idname = "import_scene.gl_trace"
    bl_label = "Import GL Trace"
    bl_options = {"REGISTER", "UNDO"}
    filename_ext = ".trace"
    filter_glob: StringProperty(default="*.trace", options={"HIDDEN"})

    frame: IntProperty(name="Frame", default=-1, min=-1,
                       description="The frame to import, from 0 (frames end at SwapBuffers, or glFlush/glFinish in "
                                   "a single-buffered program); -1: the first frame that draws anything")
    call: IntProperty(name="Up to Call", default=-1, min=-1,
                      description="Import the frame holding this call number, up to and including it; -1: the "
                                  "whole frame")

    def invoke(self, context, event):
        if self.properties.is_property_set("filepath"):  # dropped on the viewport: options first
            return self.invoke_popup(context)
        return super().invoke(context, event)

    def draw(self, context):
        self.draw_options(self.layout, ("frame", "call"))

    def execute(self, context):
        from ...core.trace import TraceError
        from ..scene_io import importer, trace_scene

        path = self.filepath
        try:
            frame = trace_scene.load_frame(path, None if self.frame < 0 else self.frame,
                                           None if self.call < 0 else self.call)
        except (TraceError, GLStateError, OSError) as e:
            return _error(self, RuntimeError(_ui_message(path, e)))
        try:
            result = _named(path, importer.build_scene, frame.scene, context.scene,
                            options=self.import_options(context))
        except (GLStateError, OSError) as e:
            return _error(self, e)
        select_imported(context, [result])
        report_result(self, result)
        self.report({"INFO"}, frame.summary(f"collection {context.collection.name!r}"))
        return {"FINISHED"}


class GL_LIGHTING_FH_trace(bpy.types.FileHandler):
    """apitrace captures dropped on the 3D Viewport or the Outliner run the trace import (options in a popup)."""

    bl_idname = "GL_LIGHTING_FH_trace"
    bl_label = "GL Trace"
    bl_import_operator = GL_LIGHTING_OT_import_trace.bl_idname
    bl_file_extensions = ".trace"

    @classmethod
    def poll_drop(cls, context):
        return poll_file_object_drop(context)


def _menu_import(self, context):
    self.layout.operator(GL_LIGHTING_OT_import_trace.bl_idname, text="GL Trace (.trace)")


classes = (GL_LIGHTING_OT_import_trace, GL_LIGHTING_FH_trace)


def register():
    from ..registration import register_classes

    register_classes(classes)
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)
    from ..registration import unregister_classes

    unregister_classes(classes)
