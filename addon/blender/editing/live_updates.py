"""Live updates: a structural change recompiles the scene's GL materials; numbers never do.

Two ways in, one action:
- the RNA setters (editing/properties.py) call structure_changed() when an edit changes the structure (a
  light turned into a spot, shininess to or from 0, a light-model flag, ...);
- a depsgraph_update_post handler catches edits made elsewhere (the Custom Properties panel,
  drivers' targets, a script that tags the ID): when an updated ID is a GL light, a GL
  material or the scene, it compares the scene's structural signature with the last one it
  compiled and recompiles only when it differs. The signature is a few booleans per light
  and material, so the handler stays cheap on every update (moving a light costs a signature,
  never a rebuild). It also keeps the Blender light's display (type, spot_size = 2 × cutoff,
  colour) in step with the GL values.

A recompile is compiler.compile_scene: the key cache means a group is built only for a key that
is new, and only materials whose key changed are rewired. A long one shows Blender's progress
indicator and then a line in the status bar (progress.py). A guard makes it never recursive
(the compile's own updates come back through the handler and are ignored). An invalid state
(e.g. a cutoff of 95 typed into the Custom Properties panel) is not compiled: the message, in
GL's words, is kept in `errors` and shown by the panels.

Keyframed structure (gl_enabled animated, say) is caught per frame by a frame_change_post
handler, also in an animation render, whose depsgraph does not write animated values back to the
original data: the handler copies them first.

An invalid VALUE typed into the Custom Properties panel (a cutoff of 95, a gl_index of "abc",
a gl_enabled of "no") is what GL would refuse with GL_INVALID_VALUE / GL_INVALID_ENUM, and GL
ignores such a call: the previous value stays. guard() does the same when the handler sees the
edit: the last valid value of that property (remembered per ID) is written back, so the drivers
and the render keep GL's state, and the refusal, in GL's words, stays shown in the panels
(`refused`) until the property is next given a valid value (typing the written-back value again
counts: the artist has corrected it; the write-back's own update does not). A value that was
never valid in this session (a file saved by a script or without the add-on) has nothing to go back to: it is left
as it is, shown as an error, and refused by Apply, the compiler and `check FILE.blend`.

Python that writes ID properties directly (obj["gl_spot_cutoff"] = 30) does not tag the
depsgraph; call refresh(scene) afterwards, or use the RNA properties (obj.gl_light.spot_cutoff).
"""
from __future__ import annotations

import time

import bpy
from bpy.app.handlers import persistent

from ...core.state import GLStateError
from ..nodegen import colour_clamp, compiler
from .. import stored_state
from . import progress

errors: dict[str, str] = {}  # scene name -> the last compile error
_valid: dict[tuple, dict] = {}  # (ID kind, ID name) -> {property: its last valid value}
refused: dict[tuple, tuple] = {}  # (ID kind, ID name, property) -> (message, the value written back, when)
ECHO_SECONDS = 0.2
_signatures: dict[str, tuple] = {}  # scene name -> the structure last compiled
_busy = False
stats = {"compiles": 0, "skipped": 0}  # for tests and the status line


def signature(scene) -> tuple:
    """Everything the state keys of the scene's GL materials depend on."""
    try:
        s = stored_state.read_scene(scene)
        lights = tuple((l.obj.name, l.index, l.enabled, l.directional, l.spot, l.attenuated)
                       for l in stored_state.scene_lights(scene))
        mats = tuple((m.name, stored_state.material_shininess(m, "front") == 0.0, stored_state.material_shininess(m, "back") == 0.0)
                     for m in compiler.scene_materials(scene))
    except GLStateError as e:
        return ("invalid", str(e))
    # its kind too: an object's culling tree tests facing by the eye's position or axis
    camera = (scene.camera.name, getattr(scene.camera.data, "type", None)) if scene.camera else None
    try:
        method = stored_state.scene_method(scene)
    except GLStateError as e:
        return ("invalid", str(e))
    # the meshes wearing GL materials: per vertex, each needs its modifier (a new object given
    # a GL material, or a material swapped on a slot, is a structural change)
    # and each one's own draw state (stored_state.OBJECT_PROPS): its keys and its tree's stores
    try:
        meshes = tuple((o.name, tuple(s.material.name for s in o.material_slots if s.material is not None),
                        repr(sorted((n, True if n == "gl_ambient" else v)  # its colour is driven: a number
                                    for n, v in stored_state.read_object_state(o).items())),
                        # the placements it sees, by structure (their numbers and transforms are driven)
                        tuple(sorted((i, l.obj.name, l.enabled, l.directional, l.spot, l.attenuated)
                                     for i, l in stored_state.object_placements(o).items())),
                        tuple(sorted(stored_state.vertex_materials(o))),  # glMaterial per vertex
                        _needs_clamp(o, s, method))  # unlit per pixel: glColor out of range or not
                       for o in compiler.scene_mesh_objects(scene))
    except GLStateError as e:
        return ("invalid", str(e))
    return (s, method, camera, lights, mats, meshes)


def _needs_clamp(obj, settings, method: str) -> bool:
    """Read only for objects drawn unlit per pixel (colour_clamp.py), so the handler stays cheap."""
    if method != "pixel" or stored_state.read_object_state(obj).get("gl_lighting", settings.lighting):
        return False
    return colour_clamp.needs_clamp(obj)


def _enabled(scene) -> bool:
    settings = getattr(scene, "gl_state", None)
    return settings is None or settings.live_update


def refresh(scene, force: bool = False):
    """Recompile `scene` if its structure changed since the last compile (or always, with
    force). Returns the CompileResult, or None when nothing was done."""
    global _busy
    if _busy or not _enabled(scene):
        return None
    if not compiler.scene_materials(scene):
        return None
    sig = signature(scene)
    if not force and _signatures.get(scene.name) == sig:
        stats["skipped"] += 1
        return None
    _busy = True
    feedback = progress.CompileProgress(scene)
    res = None
    try:
        adopt_new_meshes(scene)
        res = compiler.compile_scene(scene, method=stored_state.scene_method(scene), progress=feedback)
        errors.pop(scene.name, None)
        for idb in gl_ids(scene):
            remember(idb)
        stats["compiles"] += 1
        return res
    except GLStateError as e:
        errors[scene.name] = str(e)
        return None
    finally:
        feedback.finish(res)
        _signatures[scene.name] = sig
        _busy = False


def adopt_new_meshes(scene) -> list:
    """A mesh given a GL material other than by Apply (a material dropped from the Asset Browser
    or appended, a slot set by a script) gets what Apply gives it before the compile: the normal
    and colour attributes the trees read (apply_remove.ensure_mesh_attributes), and the scene
    the values its rig reads. A mesh in Edit Mode is left until it leaves it (its attributes
    would be overwritten by the edit mesh)."""
    from . import apply_remove

    new = [o for o in apply_remove.objects_using(scene, compiler.scene_materials(scene))
           if o.type == "MESH" and o.mode != "EDIT" and o.data.library is None
           and o.data.attributes.get(stored_state.ATTR_NORMAL) is None]
    if new:
        stored_state.ensure_scene(scene)
    for o in new:
        apply_remove.ensure_mesh_attributes(o)
    return new


def _id_key(idb) -> tuple:
    return (type(idb).__name__, idb.name)


def remember(idb) -> None:
    """Record the valid GL values of `idb` as the ones an invalid edit goes back to."""
    guard(idb, restore=False)


def guard(idb, restore: bool = True) -> bool:
    """GL ignores a call with an invalid value: put back the last valid value of every GL
    property of `idb` that GL's rules refuse now (see the module docstring). Returns whether
    anything was written back."""
    props = stored_state.props_of(idb)
    if not props:
        return False
    key = _id_key(idb)
    memory = _valid.setdefault(key, {})
    wrote = False
    for name in props:
        if name not in idb:
            continue
        try:
            value = stored_state.check_value(f"{stored_state.id_path(idb)}.{name}", name, props[name][0], idb[name])
        except GLStateError as e:
            if restore and name in memory:
                good = memory[name]
                stored_state.write_value(idb, name, list(good) if isinstance(good, tuple) else good)
                refused[key + (name,)] = (f"{e}; GL ignored it, {name} stays {_show(good)}", good,
                                          time.monotonic())
                wrote = True
            continue
        memory[name] = value
        entry = refused.get(key + (name,))
        if entry is None:
            continue
        # the write-back may come back as an update of idb with the good value within the same
        # few event-loop turns (its echo, not the artist's doing); the artist typing the same
        # value again takes longer than ECHO_SECONDS and is the correction
        if entry[1] != value or time.monotonic() - entry[2] > ECHO_SECONDS:
            del refused[key + (name,)]
            _redraw_panels()
    if wrote:
        idb.update_tag()  # the drivers read the value written back on the next evaluation
    return wrote


def _redraw_panels() -> None:
    """A message gone by a handler's doing: the editors showing it redraw now, not on the next hover."""
    wm = getattr(bpy.context, "window_manager", None)
    for window in (wm.windows if wm is not None else ()):
        for area in window.screen.areas:
            if area.type in ("PROPERTIES", "VIEW_3D"):
                area.tag_redraw()


def _show(value) -> str:
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_show(v) for v in value) + "]"
    return repr(value) if isinstance(value, str) else f"{value:g}" if isinstance(value, float) else str(value)


def gl_ids(scene) -> list:
    """The scene and its GL lights, GL materials and camera: the IDs holding GL state."""
    ids = [scene] + [o for o in scene.objects if stored_state.props_of(o)] + compiler.scene_materials(scene)
    return list(dict.fromkeys(ids))


def remember_all() -> None:
    """The valid values of every scene's GL IDs (on load, on register): what an invalid edit goes back to."""
    for scene in bpy.data.scenes:
        for idb in gl_ids(scene):
            remember(idb)


def scene_message(scene) -> str | None:
    """What the panels show besides invalid stored values: the last compile error, or the last
    refused edit of one of the scene's GL IDs."""
    if scene.name in errors:
        return errors[scene.name]
    ids = {_id_key(scene)} | {_id_key(o) for o in scene.objects} | \
        {_id_key(m) for m in compiler.scene_materials(scene)}
    for key, (message, *_) in refused.items():
        if key[:2] in ids:
            return message
    return None


def mark_compiled(scene) -> None:
    """The scene was just compiled by someone else (Apply): remember its structure."""
    _signatures[scene.name] = signature(scene)
    errors.pop(scene.name, None)


def scenes_of(idblock) -> list:
    if isinstance(idblock, bpy.types.Scene):
        return [idblock]
    if isinstance(idblock, bpy.types.Object):
        return list(idblock.users_scene)
    if isinstance(idblock, bpy.types.Material):
        return [s for s in bpy.data.scenes if idblock in compiler.scene_materials(s)]
    return []


def structure_changed(idblock) -> None:
    """A setter changed the structure of `idblock`: recompile the scenes it is part of."""
    for scene in scenes_of(idblock):
        refresh(scene)


@persistent
def on_depsgraph_update(scene, depsgraph):
    global _busy
    if _busy:
        return
    relevant = False
    for update in depsgraph.updates:
        idb = getattr(update.id, "original", update.id)
        if isinstance(idb, (bpy.types.Object, bpy.types.Material, bpy.types.Scene)):
            _busy = True
            try:
                guard(idb)
            finally:
                _busy = False
        if isinstance(idb, bpy.types.Object) and stored_state.is_gl_light(idb):
            relevant = True
            from .properties import sync_light_display

            _busy = True
            try:
                sync_light_display(idb)
            finally:
                _busy = False
        elif isinstance(idb, (bpy.types.Scene, bpy.types.Material)):
            relevant = True
        elif isinstance(idb, bpy.types.Object) and idb.type == "MESH":
            relevant = True  # its material slots may have changed: the signature tells
    if relevant:
        refresh(scene)


def _take_evaluated_values(scene, depsgraph) -> None:
    """An animation render evaluates the frame in its own depsgraph and, unlike the viewport's,
    does not write animated values back to the original data, which the signature reads: copy
    the evaluated GL values (gl_* custom properties) of the scene, its GL lights and materials."""
    ids = [scene] + [l.obj for l in _safe_lights(scene)] + compiler.scene_materials(scene)
    for idb in ids:
        if idb.animation_data is None:
            continue
        ev = idb.evaluated_get(depsgraph)
        for name in list(idb.keys()):
            if name.startswith("gl_") and name in ev.keys():
                value = ev[name]
                if hasattr(value, "to_list"):
                    value = value.to_list()
                current = idb[name].to_list() if hasattr(idb[name], "to_list") else idb[name]
                if value != current:
                    idb[name] = value


def _safe_lights(scene):
    try:
        return stored_state.scene_lights(scene)
    except GLStateError:
        return []


@persistent
def on_frame_change(scene, depsgraph=None):
    """Keyframed structure (a light's gl_enabled, a cutoff crossing 180, shininess to 0): the
    new frame's values are in the scene now; recompile if its structure differs. Numbers and
    transforms animate through the drivers without this."""
    if depsgraph is not None and getattr(depsgraph, "mode", "VIEWPORT") == "RENDER":
        _take_evaluated_values(scene, depsgraph)
    refresh(scene)


@persistent
def on_load_post(*_args):
    errors.clear()
    _signatures.clear()
    _valid.clear()
    refused.clear()
    remember_all()


@persistent
def on_undo_redo(*_args):
    """Undo and redo bring back a file state: what was valid then is what an edit goes back to."""
    _valid.clear()
    refused.clear()
    remember_all()


def register():
    bpy.app.handlers.depsgraph_update_post.append(on_depsgraph_update)
    bpy.app.handlers.frame_change_post.append(on_frame_change)
    bpy.app.handlers.load_post.append(on_load_post)
    bpy.app.handlers.undo_post.append(on_undo_redo)
    bpy.app.handlers.redo_post.append(on_undo_redo)
    try:
        remember_all()
    except AttributeError:  # bpy.data is not readable while Blender registers add-ons at start-up
        pass


def unregister():
    for handlers, fn in ((bpy.app.handlers.redo_post, on_undo_redo), (bpy.app.handlers.undo_post, on_undo_redo),
                         (bpy.app.handlers.load_post, on_load_post),
                         (bpy.app.handlers.frame_change_post, on_frame_change),
                         (bpy.app.handlers.depsgraph_update_post, on_depsgraph_update)):
        while fn in handlers:
            handlers.remove(fn)
    errors.clear()
    _signatures.clear()
    _valid.clear()
    refused.clear()


classes = ()
