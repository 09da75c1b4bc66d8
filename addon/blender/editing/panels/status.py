"""What the panels report: GL lights by index, the state keys, errors in GL's words. Never raises."""
from __future__ import annotations

from dataclasses import dataclass

from ....core import state as st
from ....core.state import GLStateError
from ...nodegen import compiler
from .. import live_updates
from ... import stored_state
from ...nodegen.key import StateKey


def lights_by_index(scene) -> dict[int, list]:
    out: dict[int, list] = {}
    for o in scene.objects:
        if stored_state.is_gl_light(o) and not stored_state.is_light_placement(o):  # placements share it
            out.setdefault(stored_state.shown_light_value(o, "gl_index"), []).append(o)
    return out


def placement_users(scene, placement) -> list:
    """The objects whose draw sees GL_LIGHTi at this placement (their gl_light<i>_placement)."""
    return [o for o in scene.objects if any(o.get(stored_state.placement_prop(i)) == placement
                                            for i in range(st.MAX_GL_LIGHTS))]


def duplicate_indices(scene) -> dict[int, list]:
    return {i: objs for i, objs in lights_by_index(scene).items() if len(objs) > 1}


NOT_A_MESH = ("GL lighting needs mesh normals: it renders black; convert it to a mesh (Object > Convert > "
              "Mesh) or give it another material")


def non_mesh_error(scene) -> str | None:
    """An object that is not a mesh wearing a GL material (a curve given one after Apply, say):
    the trees read mesh attributes it has not got."""
    for o in scene.objects:
        if o.type != "MESH" and any(stored_state.is_gl_material(s.material) for s in getattr(o, "material_slots", ())):
            return str(GLStateError(f"objects[{o.name!r}].type", o.type, NOT_A_MESH))
    return None


def scene_error(scene) -> str | None:
    """The first reason the scene's GL state cannot compile or render, in GL's words, or None."""
    try:
        stored_state.read_scene(scene)
        stored_state.scene_lights(scene)
        stored_state.scene_method(scene)
        for m in compiler.scene_materials(scene):
            stored_state.read_material(m)
        if scene.camera is not None:
            stored_state.read_eye_offset(scene.camera)
            stored_state.read_eye_frame(scene.camera)
    except GLStateError as e:
        return str(e)
    return non_mesh_error(scene) or live_updates.scene_message(scene)


@dataclass
class MaterialStatus:
    key: StateKey | None  # what the material compiles to now
    compiled: StateKey | None  # what its tree was compiled with
    error: str | None

    @property
    def stale(self) -> bool:
        return self.key is not None and self.compiled != self.key

    @property
    def group_name(self) -> str:
        return self.key.name() if self.key is not None else "—"


def material_status(scene, mat) -> MaterialStatus:
    compiled = None
    text = mat.get(compiler.KEY_PROP)
    if text:
        try:
            compiled = StateKey.from_json(text)
        except (ValueError, TypeError, KeyError):
            compiled = None
    try:
        settings = stored_state.read_scene(scene)
        lights = [l for l in stored_state.scene_lights(scene) if l.enabled] if settings.lighting else []
        key = compiler.material_key(mat, settings, lights, stored_state.scene_method(scene), "gl")
    except GLStateError as e:
        return MaterialStatus(None, compiled, str(e))
    return MaterialStatus(key, compiled, None)


def beyond_gl(index: int) -> bool:
    return index >= st.MAX_GL_LIGHTS


BEYOND_GL = f"beyond GL: GL has GL_LIGHT0–{st.MAX_GL_LIGHTS - 1} (GL_MAX_LIGHTS = {st.MAX_GL_LIGHTS})"
UP_TO_DATE = "GL lighting is up to date"
STALE = "Out of date: press Apply"
PER_PIXEL_NOTE = "Per-pixel lighting is a deviation from GL, which lights per vertex"
