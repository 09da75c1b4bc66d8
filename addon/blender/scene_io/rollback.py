"""Undo a failed import in place: an operator that returns CANCELLED pushes no undo step, so
whatever it wrote before failing would stay. import_plan.py refuses what it can foresee; this
covers the rest (a failure inside Blender while writing or compiling)."""
from __future__ import annotations

import contextlib

import bpy

# what an import creates (objects, their data, the GL black world, the compiler's node groups)
CREATED = ("objects", "meshes", "materials", "lights", "cameras", "worlds", "node_groups")
RENDER = ("resolution_x", "resolution_y", "resolution_percentage", "pixel_aspect_x", "pixel_aspect_y")


def _values(idblock) -> dict:
    """The ID's custom property values, without groups: before Blender 5.0 those include the
    storage of registered bpy.props (scene.gl_state), which an import never writes."""
    out = {}
    for k in idblock.keys():
        v = idblock[k]
        if not hasattr(v, "to_dict"):
            out[k] = v.to_list() if hasattr(v, "to_list") else v
    return out


@contextlib.contextmanager
def restored_on_error(scene):
    """On an exception inside the block: every ID created in it is removed and the scene's
    camera, world, render size and custom properties, and the worlds' fake users, come back;
    the exception goes on."""
    before = {name: {i.session_uid for i in getattr(bpy.data, name)} for name in CREATED}
    camera, world = scene.camera, scene.world
    render = {k: getattr(scene.render, k) for k in RENDER}
    props = _values(scene)
    fake = {w.session_uid: w.use_fake_user for w in bpy.data.worlds}
    try:
        yield
    except BaseException:
        new = [i for name in CREATED for i in getattr(bpy.data, name) if i.session_uid not in before[name]]
        scene.camera, scene.world = camera, world
        if new:
            bpy.data.batch_remove(new)
        for k, v in render.items():
            setattr(scene.render, k, v)
        for k in [k for k in _values(scene) if k not in props]:
            del scene[k]
        for k, v in props.items():
            if _values(scene).get(k) != v:
                scene[k] = v
        for w in bpy.data.worlds:
            if w.session_uid in fake:
                w.use_fake_user = fake[w.session_uid]
        raise
