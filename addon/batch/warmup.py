"""A Dask worker plugin that imports bpy and the Blender layer when a worker starts (also a
worker its nanny restarts), so Blender's start-up is paid once per worker, not in its first
task, and a --task-timeout measures the check alone.

bpy must be imported in the thread that uses it (imported in the worker's event-loop thread and
used in its task thread, Blender crashes): the import is queued on the worker's task executor,
whose one thread (workers run with --nthreads 1) then runs every task after it."""
from __future__ import annotations

from distributed.diagnostics.plugin import WorkerPlugin


def _import_bpy():
    try:
        import bpy  # noqa: F401
    except ImportError:  # the task says so (could not run: pip install bpy)
        return
    from ..blender.nodegen import compiler  # noqa: F401
    from ..blender.scene_io import exact_render, importer  # noqa: F401


class ImportBpy(WorkerPlugin):
    name = "gl-lighting-import-bpy"

    def setup(self, worker):
        worker.executors["default"].submit(_import_bpy)
