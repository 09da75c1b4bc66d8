"""Feedback around a compile that takes long (a structural edit in a scene of many materials):
Blender's progress indicator while it runs, a line in the status bar once it is done.

The progress indicator (wm.progress_begin/update/end) is drawn while Python still runs, which
the status bar is not; so it appears only once a compile has run SHOW_PROGRESS seconds, and the
line saying what was recompiled, and how long it took, comes after (for STATUS_SECONDS)."""
from __future__ import annotations

import time

import bpy

SHOW_PROGRESS = 0.3  # seconds into a compile before the progress indicator appears
LONG = 1.0  # a compile at least this long says so in the status bar afterwards
STATUS_SECONDS = 6.0

last_message: dict[str, str] = {}  # scene name -> the last long compile's message (tests, the sidebar)


class CompileProgress:
    """A compiler progress callback (done, total) for one compile of `scene`."""

    def __init__(self, scene):
        self.scene_name = scene.name
        self.t0 = time.perf_counter()
        self.wm = getattr(bpy.context, "window_manager", None)
        self.begun = False

    def __call__(self, done: int, total: int) -> None:
        if self.wm is None:
            return
        if not self.begun and time.perf_counter() - self.t0 >= SHOW_PROGRESS:
            self.wm.progress_begin(0, max(total, 1))
            self.begun = True
        if self.begun:
            self.wm.progress_update(done)

    def finish(self, res=None) -> str | None:
        """End the indicator; after a long compile, the message shown in the status bar (or None)."""
        if self.begun:
            self.wm.progress_end()
            self.begun = False
        seconds = time.perf_counter() - self.t0
        if res is None or seconds < LONG:
            return None
        message = (f"GL Lighting: {len(res.keys)} material(s) recompiled in {seconds:.1f} s "
                   f"({len(res.rewired)} rewired, {sum(1 for g in res.groups.values() if g['created'])} group(s) built)")
        last_message[self.scene_name] = message
        show_status(message)
        return message


def show_status(message: str) -> None:
    workspace = getattr(bpy.context, "workspace", None)
    if workspace is None:
        return
    workspace.status_text_set(message)

    def clear():
        try:
            workspace.status_text_set(None)
        except ReferenceError:  # the workspace went with its file
            pass
        return None

    bpy.app.timers.register(clear, first_interval=STATUS_SECONDS)
