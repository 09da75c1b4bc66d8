"""Keyframes of GL state land on the stored state, and Blender's own display follows per frame.

The drivers read the ID properties (obj["gl_diffuse"]), so only keys on those animate the
lighting, and only those survive without the add-on: a key on an RNA front (obj.gl_light.diffuse,
which is what hover + I over a field drawn from editing/properties.py inserts, or a script's
keyframe_insert("gl_light.diffuse")) resolves to nothing once the add-on is gone, and even with it
the depsgraph never runs the front's setter for the drivers. So a key on a front is moved onto the
ID property it stands for: before each frame is evaluated (frame_change_pre, which an animation
render runs per frame too), after each depsgraph update (the key just inserted in the UI) and on
load. The front's F-curve goes; each of its keys is inserted on the ID property with Blender's
own keyframe_insert (its F-curve flags, groups, colour mode), keeping frame, value,
interpolation and key type. The panels draw the ID property's decorator, so what they show keyed
is what renders.

Views are translated: `*_rgb` keys the first three components; `spot` (cutoff != 180) keys
gl_spot_cutoff (off = 180, on = the cone at that frame); `light_type` keys gl_directional; a front
value with 'Same as Front' keys the back too (the back's curves mirror the front's, however keyed). GL has no cutoff in (90, 180): a curve between a
key at 180 and one in [0, 90] is held (CONSTANT), never swept through it.

String-valued state (separate specular, normals, shade model, glColorMaterial's face and mode)
cannot be animated as an ID property; its fronts are not animatable and keyframe_insert says so.
"""
from __future__ import annotations

import bpy
from bpy.app.handlers import persistent

from .. import stored_state

CONSTANT = "CONSTANT"


def _same(id_name):
    return lambda idb, index, keys: [(id_name, index, keys)]


def _bool(id_name):
    return lambda idb, index, keys: [(id_name, -1, [(f, float(v >= 0.5), CONSTANT, t) for f, v, _, t in keys])]


def _cutoff_at(idb, frame) -> float:
    fc = find_fcurve(idb, '["gl_spot_cutoff"]', 0)
    return float(fc.evaluate(frame)) if fc is not None else stored_state.shown_light_value(idb, "gl_spot_cutoff")


def _cone_at(idb, frame) -> float:
    c = _cutoff_at(idb, frame)
    if c <= 90.0:
        return c
    from .properties import DEFAULT_CONE

    gl = getattr(idb, "gl_light", None)
    return gl.cone_memory if gl is not None and gl.cone_remembered else DEFAULT_CONE


def _spot(idb, index, keys):
    return [("gl_spot_cutoff", -1, [(f, 180.0 if v < 0.5 else _cone_at(idb, f), CONSTANT, t) for f, v, _, t in keys])]


def _spot_cutoff(idb, index, keys):
    """A key on the cone keeps the spot as it is at that frame: off stays off (180)."""
    return [("gl_spot_cutoff", -1, [(f, 180.0 if _cutoff_at(idb, f) > 90.0 else min(max(v, 0.0), 90.0), i, t)
                                    for f, v, i, t in keys])]


LIGHT = {"enabled": _bool("gl_enabled"), "light_type": _bool("gl_directional"), "spot": _spot,
         "spot_cutoff": _spot_cutoff}
for _n in ("ambient", "diffuse", "specular"):
    LIGHT[_n] = LIGHT[f"{_n}_rgb"] = _same(f"gl_{_n}")
for _n in ("spot_exponent", "spot_direction", "constant_attenuation", "linear_attenuation", "quadratic_attenuation"):
    LIGHT[_n] = _same(f"gl_{_n}")


MATERIAL = {}
for _face in stored_state.FACES:
    for _ch in stored_state.MATERIAL_CHANNELS:
        MATERIAL[f"{_face}_{_ch}"] = MATERIAL[f"{_face}_{_ch}_rgb"] = _same(f"gl_{_face}_{_ch}")
    MATERIAL[f"{_face}_shininess"] = _same(f"gl_{_face}_shininess")

SCENE = {"lighting": _bool("gl_lighting"), "local_viewer": _bool("gl_local_viewer"),
         "two_side": _bool("gl_two_side"), "color_material": _bool("gl_color_material")}
for _n in ("ambient", "clear_color"):
    SCENE[_n] = SCENE[f"{_n}_rgb"] = _same(f"gl_{_n}")

FRONTS = ((bpy.types.Object, "gl_light.", LIGHT, stored_state.write_light_value, stored_state.read_light_value),
          (bpy.types.Material, "gl_material.", MATERIAL, stored_state.write_material_value,
           stored_state.read_material_value),
          (bpy.types.Scene, "gl_state.", SCENE, stored_state.write_scene_value, stored_state.read_scene_value))


def fcurves(idb):
    """The F-curves of the ID's own action (its slot's channel bag from Blender 4.4), or None."""
    adt = idb.animation_data
    if adt is None or adt.action is None:
        return None
    action = adt.action
    from bpy_extras import anim_utils

    channelbag = getattr(anim_utils, "action_get_channelbag_for_slot", None)
    if channelbag is None:  # Blender before 4.4: legacy actions
        return action.fcurves
    bag = channelbag(action, adt.action_slot)
    return bag.fcurves if bag is not None else None


def find_fcurve(idb, path, index=0):
    curves = fcurves(idb)
    return curves.find(path, index=index) if curves is not None else None


def _insert(idb, id_name, index, keys, write, read) -> None:
    if id_name not in idb:
        write(idb, id_name, read(idb, id_name))
    path = f'["{id_name}"]'
    prop = idb[id_name]
    saved = prop.to_list() if hasattr(prop, "to_list") else prop
    if isinstance(saved, list):
        indices = range(len(saved)) if index < 0 else (index,)
    else:
        indices = (-1,)
    for frame, value, interpolation, keytype in keys:
        for i in indices:
            if i >= 0:
                idb[id_name][i] = float(value)
            else:
                idb[id_name] = type(saved)(value)
            idb.keyframe_insert(path, index=i, frame=frame)
            fc = find_fcurve(idb, path, max(i, 0))
            for k in fc.keyframe_points:
                if abs(k.co.x - frame) < 1e-4:
                    k.interpolation, k.type = interpolation, keytype
    if isinstance(saved, list):
        for i, v in enumerate(saved):
            idb[id_name][i] = v
    else:
        idb[id_name] = saved


def hold_cutoff_steps(idb) -> None:
    """GL's cutoff is in [0, 90] or exactly 180: hold the curve across a switch, never sweep."""
    fc = find_fcurve(idb, '["gl_spot_cutoff"]', 0)
    if fc is None:
        return
    points = sorted(fc.keyframe_points, key=lambda k: k.co.x)
    for a, b in zip(points, points[1:]):
        if (a.co.y > 90.0) != (b.co.y > 90.0) and a.interpolation != CONSTANT:
            a.interpolation = CONSTANT


def _keys(fc) -> list:
    return [(k.co.x, k.co.y, k.interpolation, k.type) for k in fc.keyframe_points]


def mirror_front_keys(mat) -> int:
    """'Same as Front': the back's F-curves are copies of the front's (keyed through the RNA front,
    the decorator or the Custom Properties panel alike). The number of curves rewritten."""
    gm = getattr(mat, "gl_material", None)
    curves = fcurves(mat)
    if gm is None or curves is None or not gm.back_same_as_front:
        return 0
    n = 0
    for fc in [fc for fc in curves if fc.data_path.startswith('["gl_front_')]:
        name = fc.data_path[2:-2].replace("gl_front_", "gl_back_", 1)
        if name not in stored_state.MATERIAL_PROPS:
            continue
        back = curves.find(f'["{name}"]', index=fc.array_index)
        keys = _keys(fc)
        if back is not None and _keys(back) == keys:
            continue
        if back is not None:
            curves.remove(back)
        index = fc.array_index if isinstance(stored_state.MATERIAL_PROPS[name][0], tuple) else -1
        _insert(mat, name, index, keys, stored_state.write_material_value, stored_state.read_material_value)
        n += 1
    return n


def move_keys(idb) -> int:
    """Move the keys on the ID's RNA fronts onto its stored state; the number of F-curves moved."""
    curves = fcurves(idb)
    if curves is None:
        return 0
    n = mirror_front_keys(idb) if isinstance(idb, bpy.types.Material) else 0
    for kind, prefix, table, write, read in FRONTS:
        if isinstance(idb, kind):
            break
    else:
        return n
    moved = [(fc, table[fc.data_path[len(prefix):]]) for fc in curves
             if fc.data_path.startswith(prefix) and fc.data_path[len(prefix):] in table]
    # the cone before the toggle: a spot switched on takes the cone keyed at that frame
    moved.sort(key=lambda m: m[0].data_path.endswith(".spot"))
    for fc, rule in moved:
        keys = _keys(fc)
        index = fc.array_index
        curves.remove(fc)
        for id_name, i, ks in rule(idb, index, keys):
            _insert(idb, id_name, i, ks, write, read)
    if moved and isinstance(idb, bpy.types.Object):
        hold_cutoff_steps(idb)
    if moved and isinstance(idb, bpy.types.Material):
        mirror_front_keys(idb)
    return n + len(moved)


ANIMATED = (bpy.types.Object, bpy.types.Material, bpy.types.Scene)


def move_all_keys(ids=None) -> int:
    """move_keys() for `ids`, or every local object, material and scene with animation data."""
    if ids is None:
        ids = (idb for collection in (bpy.data.objects, bpy.data.materials, bpy.data.scenes) for idb in collection)
    return sum(move_keys(idb) for idb in ids if idb.animation_data is not None and idb.library is None)


def updated_ids(depsgraph) -> set:
    """The objects, materials and scenes a depsgraph update touched, with the users of an
    updated action (a key just inserted updates the action)."""
    ids, actions = set(), set()
    for update in depsgraph.updates:
        idb = getattr(update.id, "original", update.id)
        if isinstance(idb, ANIMATED):
            ids.add(idb)
        elif isinstance(idb, bpy.types.Action):
            actions.add(idb)
    if actions:
        for collection in (bpy.data.objects, bpy.data.materials, bpy.data.scenes):
            ids.update(i for i in collection if i.animation_data is not None and i.animation_data.action in actions)
    return ids


def sync_display(scene) -> None:
    """The Blender light and the material's viewport colour after animated GL values."""
    from .properties import sync_light_display, sync_material_display

    for obj in scene.objects:
        if obj.animation_data is not None and stored_state.is_gl_light(obj):
            sync_light_display(obj)
    for mat in bpy.data.materials:
        if mat.animation_data is not None:
            sync_material_display(mat)


_busy = False


@persistent
def on_frame_change_pre(scene, depsgraph=None):
    move_all_keys()


@persistent
def on_frame_change_post(scene, depsgraph=None):
    if depsgraph is None or getattr(depsgraph, "mode", "VIEWPORT") != "RENDER":
        sync_display(scene)


@persistent
def on_depsgraph_update(scene, depsgraph):
    global _busy
    if _busy:
        return
    _busy = True
    try:
        ids = updated_ids(depsgraph)
        move_all_keys(ids)
        from .properties import sync_material_display

        for idb in ids:
            if isinstance(idb, bpy.types.Material):
                sync_material_display(idb)
    finally:
        _busy = False


@persistent
def on_load_post(*_args):
    move_all_keys()


HANDLERS = ((bpy.app.handlers.frame_change_pre, on_frame_change_pre),
            (bpy.app.handlers.frame_change_post, on_frame_change_post),
            (bpy.app.handlers.depsgraph_update_post, on_depsgraph_update),
            (bpy.app.handlers.load_post, on_load_post))

classes = ()


def register():
    for handlers, fn in HANDLERS:
        handlers.append(fn)


def unregister():
    for handlers, fn in reversed(HANDLERS):
        while fn in handlers:
            handlers.remove(fn)
