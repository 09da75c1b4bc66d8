"""Scene files in and out: File ▸ Import and Export of GL Lighting scene files, and a scene file
dropped on the 3D Viewport (GL_LIGHTING_FH_scene). The import goes into the active collection,
is validated whole before anything is written, and leaves the user's camera, world and render
settings alone unless asked.
"""
from __future__ import annotations

import os

import bpy
from bpy.props import BoolProperty, CollectionProperty, EnumProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper, poll_file_object_drop

from ...core.state import GLStateError
from .operators import _error


LIGHT_MODELS = (("AUTO", "Unless Set", "The file's light model, shade model and lighting method, unless this scene "
                                        "has GL state of its own already (then that is kept)"),
                ("FILE", "From File", "The file's light model, shade model and lighting method replace this scene's"),
                ("KEEP", "Keep Scene's", "This scene's GL light model, shade model and lighting method are kept"))
LIGHT_CLASHES = (("REMAP", "Next Free Index", "A light whose GL_LIGHTi is taken in this file is imported as the "
                                              "next free index"),
                 ("REFUSE", "Refuse", "A light whose GL_LIGHTi is taken in this file stops the import; nothing is "
                                      "changed"))


class SceneImportOptions:
    """What an import into the user's file may change besides adding objects (import_plan.ImportOptions),
    shared by the scene-file and the trace import."""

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

    OPTION_NAMES = ("set_camera", "set_resolution", "set_world", "light_model", "light_clash")

    def import_options(self, context):
        from ..scene_io import import_plan

        return import_plan.ImportOptions(collection=context.collection, set_camera=self.set_camera,
                                         set_resolution=self.set_resolution, set_world=self.set_world,
                                         light_model=self.light_model, light_clash=self.light_clash)

    def draw_options(self, layout, names=()):
        layout.use_property_split = True
        layout.use_property_decorate = False
        for name in (*names, *self.OPTION_NAMES):
            layout.prop(self, name)


class GL_LIGHTING_OT_import_scene(bpy.types.Operator, ImportHelper, SceneImportOptions):
    """Import a gl_lighting scene file (JSON) into the active collection and compile its materials"""

    bl_idname = "import_scene.gl_lighting"
    bl_label = "Import GL Lighting Scene"
    bl_options = {"REGISTER", "UNDO"}
    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})
    # several files from the file browser, or dropped on the viewport (FileHandler)
    directory: StringProperty(subtype="DIR_PATH", options={"HIDDEN", "SKIP_SAVE"})
    files: CollectionProperty(type=bpy.types.OperatorFileListElement, options={"HIDDEN", "SKIP_SAVE"})

    def invoke(self, context, event):
        if self.properties.is_property_set("filepath"):  # dropped on the viewport: options first
            try:
                _check_formats(self.paths())  # the FileHandler matches any .json
            except GLStateError as e:
                return _error(self, e)
            return self.invoke_popup(context)
        return super().invoke(context, event)

    def draw(self, context):
        self.draw_options(self.layout)

    def paths(self) -> list[str]:
        if self.files and self.directory:
            return [os.path.join(self.directory, f.name) for f in self.files if f.name]
        return [self.filepath]

    def execute(self, context):
        from ...core import scene as core_scene
        from ..scene_io import importer, rollback

        options = self.import_options(context)
        results = []
        try:
            _check_formats(self.paths())
            scenes = [(path, _named(path, core_scene.load, path)) for path in self.paths()]  # all read, then written
            with rollback.restored_on_error(context.scene):  # several files: all of them or none
                for path, s in scenes:
                    results.append(_named(path, importer.build_scene, s, context.scene, options=options))
        except (GLStateError, OSError) as e:
            return _error(self, e)
        select_imported(context, results)
        for r in results:
            report_result(self, r)
        objects = sum(len(r.objects) for r in results)
        lights = sum(len(r.lights) for r in results)
        self.report({"INFO"}, f"imported {objects} object(s), {lights} GL light(s) and a camera into collection "
                              f"{context.collection.name!r}")
        return {"FINISHED"}


def report_result(op, r) -> None:
    """An import's remapped light indices (warnings) and what it kept or changed besides the new objects."""
    for old, new in r.remapped.items():
        op.report({"WARNING"}, f"GL_LIGHT{old} of the file imported as GL_LIGHT{new} (GL_LIGHT{old} is "
                               "taken in this file)")
    for note in r.notes:
        op.report({"INFO"}, note)


def select_imported(context, results) -> None:
    """The imported objects (with their shear parents), GL lights and cameras selected."""
    _select(context, [o for r in results for o in (*r.objects, *(o.parent for o in r.objects if o.parent),
                                                     *r.lights, r.camera)])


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


def _menu_import(self, context):
    self.layout.operator(GL_LIGHTING_OT_import_scene.bl_idname, text="GL Lighting Scene (.json)")


def _menu_export(self, context):
    self.layout.operator(GL_LIGHTING_OT_export_scene.bl_idname, text="GL Lighting Scene (.json)")


classes = (GL_LIGHTING_OT_import_scene, GL_LIGHTING_OT_export_scene, GL_LIGHTING_FH_scene)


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
