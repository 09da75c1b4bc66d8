"""What the panels say about colour management: a warning, with a one-click fix, when the scene's
settings would show GL's values changed (scene_io/colour_management.py says why each does), and
the settings Set Up Exact Render changed, with the way back."""
from __future__ import annotations

from ...scene_io import colour_management, settings_backup

WARNING_TITLE = "Color management changes GL's look:"


def draw_warning(layout, scene, compact: bool = False) -> bool:
    """The warning and its fixes (colours only, or the whole exact render), when there is anything
    to warn about; True if drawn. Compact
    (the Light and Material tabs): the settings on one line; else each with why."""
    found = colour_management.issues(scene)
    if not found:
        return False
    col = layout.column(align=True)
    col.alert = True
    col.label(text=WARNING_TITLE, icon="ERROR")
    if compact:
        col.label(text=", ".join(setting for setting, _ in found))
    else:
        for setting, why in found:
            col.label(text=f"{setting}: {why}")
    row = layout.row(align=True)
    row.operator("gl_lighting.fix_color_management", icon="COLOR")
    row.operator("gl_lighting.setup_exact_render", icon="RENDER_STILL")  # the fix an exact render needs
    return True


def draw_backup(layout, scene) -> None:
    """The settings kept for Restore (what Set Up Exact Render changed), and the Restore button."""
    kept = settings_backup.stored(scene)
    if not kept:
        return
    col = layout.column(align=True)
    col.label(text=f"Changed from ({len(kept)}):", icon="RECOVER_LAST")
    for path, label, before, _now in kept:
        col.label(text=f"{label}: {settings_backup.describe(scene, path, before)}")
    layout.operator("gl_lighting.restore_render_settings", icon="LOOP_BACK")
