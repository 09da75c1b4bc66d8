"""Exact-render settings: Set Up Exact Render (gl_lighting.setup_exact_render: Cycles CPU, 1
sample, no adaptive sampling or denoising, 32-bit float EXR or 8-bit PNG, the Raw view transform,
a black world; it reports what it changed and keeps the old values on the scene), Restore
Previous Render Settings (gl_lighting.restore_render_settings), Show GL Colors Unchanged
(gl_lighting.fix_color_management: the colour management only, restorably).
"""
from __future__ import annotations


import bpy
from bpy.props import BoolProperty, EnumProperty

from .operators import _error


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


classes = (GL_LIGHTING_OT_setup_exact_render, GL_LIGHTING_OT_restore_render_settings,
           GL_LIGHTING_OT_fix_color_management)


def register():
    from ..registration import register_classes

    register_classes(classes)


def unregister():
    from ..registration import unregister_classes

    unregister_classes(classes)
