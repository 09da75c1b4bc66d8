"""A scene of its own for a check run from a script inside the user's session: the user's open
file keeps its scenes, objects and data, and everything the check added is removed after it."""
from __future__ import annotations

import contextlib

import bpy

# the ID collections a check adds to (build, compile, render); anything new in them is the check's
_COLLECTIONS = ("scenes", "objects", "meshes", "materials", "node_groups", "lights", "cameras", "worlds",
                "images", "collections", "texts", "actions")


def _ids() -> dict:
    return {name: {id_.as_pointer() for id_ in getattr(bpy.data, name)} for name in _COLLECTIONS}


@contextlib.contextmanager
def scratch_scene(name: str = "GL lighting check"):
    """A new empty scene, removed afterwards with every ID created meanwhile (even on failure);
    the window's scene and the user's IDs are untouched."""
    before = _ids()
    scene = bpy.data.scenes.new(name)
    try:
        yield scene
    finally:
        added = [id_ for coll in _COLLECTIONS for id_ in getattr(bpy.data, coll)
                 if id_.as_pointer() not in before[coll]]
        bpy.data.batch_remove(added)
