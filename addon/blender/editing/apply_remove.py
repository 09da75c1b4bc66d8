"""Apply and Remove: GL state → nodes on chosen materials, and back.

Apply (apply()) validates everything it is about to use first (the scene's light model, every
GL light, every chosen material), so bad input is refused with the field, the value and GL's
rule before anything is written. Then it makes the materials GL materials (GL's initial
material for values they do not hold yet), writes the mesh attributes the trees read
(Blender's own corner normals as `gl_normal`, unless the mesh came from a scene file with its
own normals), and compiles the scene (compiler.compile_scene). Applying twice gives the same
trees: the compiler reuses groups by key and rewires nothing whose key and wiring are current.

Remove (remove()) restores the materials (nodegen/user_nodes.py) and removes what Apply generated: mesh
attributes, and lighting groups / rigs nobody uses any more.
"""
from __future__ import annotations

import math

import bpy
import numpy as np

from ...core import state as st
from ..nodegen import compiler, per_vertex, pixel_variants, user_nodes
from ..scene_io import colour_management, space_mapping
from .. import stored_state

COLOR_GENERATED = "gl_color_generated"


class ApplyError(st.GLStateError):
    pass


def objects_using(scene, mats) -> list:
    names = {m.name for m in mats}
    return [o for o in scene.objects
            if any(s.material is not None and s.material.name in names for s in getattr(o, "material_slots", ()))]


def validate(scene, mats) -> None:
    """Everything Apply will read and write, checked before anything is written (GLStateError):
    the scene's GL state and lights, every material the compile will wire (the chosen ones and the
    scene's other GL materials), the objects whose meshes get attributes, what is shared with
    other scenes."""
    stored_state.scene_method(scene)
    if scene.camera is not None:
        stored_state.read_eye_offset(scene.camera)
        stored_state.read_eye_frame(scene.camera)
    every = list(dict.fromkeys(list(mats) + compiler.scene_materials(scene)))
    compiler.check_scene(scene, every)
    for o in objects_using(scene, every):
        if o.type != "MESH":
            raise ApplyError(f"objects[{o.name!r}].type", o.type, "GL lighting needs mesh normals: only mesh "
                                                                     "objects can use a GL material")
        if o.mode == "EDIT":
            raise ApplyError(f"objects[{o.name!r}].mode", "EDIT", "leave Edit Mode first (mesh attributes cannot "
                                                                   "be written while the mesh is being edited)")
        stored_state.check_mesh_attributes(o)


def ensure_mesh_attributes(obj) -> None:
    """The attributes the lighting trees read. A mesh imported from a scene file keeps its GL
    normals; any other mesh gets Blender's corner normals (what Blender would send to GL per
    vertex) as CORNER attributes, and a white current colour if it has none."""
    me = obj.data
    if me.get(stored_state.MESH_NORMALS_PROP) != "scene":
        n = np.empty(len(me.loops) * 3, dtype=np.float32)
        me.corner_normals.foreach_get("vector", n)
        n = n.reshape(-1, 3).astype(np.float64)
        unit = space_mapping.unit_normal_weights(n, np.array(obj.matrix_world, dtype=np.float64))
        for name, values in ((stored_state.ATTR_NORMAL, n), (stored_state.ATTR_NORMAL_UNIT, unit)):
            old = me.attributes.get(name)
            if old is not None:
                me.attributes.remove(old)
            a = me.attributes.new(name, "FLOAT_VECTOR", "CORNER")
            a.data.foreach_set("vector", values.astype(np.float32).ravel())
        me[stored_state.MESH_NORMALS_PROP] = "blender"
    if me.attributes.get(stored_state.ATTR_COLOR) is None:
        a = me.attributes.new(stored_state.ATTR_COLOR, "FLOAT_COLOR", "POINT")
        a.data.foreach_set("color", np.ones(len(me.vertices) * 4, dtype=np.float32))
        me[COLOR_GENERATED] = True


def remove_mesh_attributes(obj) -> None:
    me = obj.data
    if me.get(stored_state.MESH_NORMALS_PROP) == "blender":
        for name in (stored_state.ATTR_NORMAL, stored_state.ATTR_NORMAL_UNIT):
            a = me.attributes.get(name)
            if a is not None:
                me.attributes.remove(a)
        del me[stored_state.MESH_NORMALS_PROP]
    if me.get(COLOR_GENERATED):
        a = me.attributes.get(stored_state.ATTR_COLOR)
        if a is not None:
            me.attributes.remove(a)
        del me[COLOR_GENERATED]


def surface_principled(mat):
    """The Principled BSDF the material's active output renders (linked straight to Surface), or None."""
    tree = mat.node_tree
    if tree is None:
        return None
    outputs = [n for n in tree.nodes if n.bl_idname == "ShaderNodeOutputMaterial"]
    out = next((n for n in outputs if n.is_active_output), outputs[0] if outputs else None)
    links = out.inputs["Surface"].links if out is not None else ()
    node = links[0].from_node if links else None
    return node if node is not None and node.bl_idname == "ShaderNodeBsdfPrincipled" else None


def first_diffuse(mat):
    """The GL diffuse a material made GL for the first time starts with: the colour its Principled
    BSDF's Base Color (unlinked) showed, alpha the BSDF's Alpha; None (GL's initial 0.8) without
    one. Base Color is scene-linear and its swatch shows it sRGB-encoded; GL colours are display
    values, shown unconverted: so each channel is sRGB-encoded (colour_management.
    scene_linear_to_display) and the GL Diffuse swatch shows what the Base Color swatch showed
    (the factory's 0.8 becomes 0.906). Alpha is not a colour and is kept. Ambient is left at GL's
    initial 0.2: GL never derives it from the diffuse (only glColorMaterial with
    GL_AMBIENT_AND_DIFFUSE does)."""
    if stored_state.is_gl_material(mat) or any(f"gl_{f}_diffuse" in mat for f in stored_state.FACES):
        return None
    bsdf = surface_principled(mat)
    if bsdf is None or bsdf.inputs["Base Color"].is_linked:
        return None
    alpha = bsdf.inputs["Alpha"]
    rgb = [colour_management.scene_linear_to_display(float(c)) for c in bsdf.inputs["Base Color"].default_value[:3]]
    return rgb + [1.0 if alpha.is_linked else float(alpha.default_value)]


def apply(scene, mats, progress=None) -> compiler.CompileResult:
    """GL state → nodes on `mats` (and brings the scene's other GL materials up to date);
    progress as compiler.compile_scene's. A material made GL for the first time takes its
    Principled BSDF's Base Color as its diffuse (first_diffuse)."""
    mats = list(dict.fromkeys(mats))
    validate(scene, mats)
    stored_state.ensure_scene(scene)
    for m in mats:
        diffuse = first_diffuse(m)
        stored_state.ensure_material(m)
        if diffuse is not None:
            for face in stored_state.FACES:
                stored_state.write_material_value(m, f"gl_{face}_diffuse", diffuse)
    for o in objects_using(scene, compiler.scene_materials(scene)):
        ensure_mesh_attributes(o)
    return compiler.compile_scene(scene, method=stored_state.scene_method(scene), progress=progress)


def remove(scene, mats, keep_values: bool = True) -> list[str]:
    """Restore `mats`; returns notes (user nodes deleted meanwhile, which cannot come back).
    Every material's record of the user's nodes, and the state the recompile for the scene's
    other GL materials reads, are checked first: a damaged record or an invalid state is refused
    (GLStateError) before anything changes."""
    for m in mats:
        user_nodes.parse_record(m)
    remaining = [m for m in compiler.scene_materials(scene) if m not in mats]
    if remaining and any(per_vertex.our_modifier(o) is not None for o in objects_using(scene, mats)
                         if o.type == "MESH"):
        compiler.check_scene(scene, remaining)  # the recompile below for the others must not fail midway
    notes = []
    for m in mats:
        if not stored_state.is_gl_material(m) and compiler.KEY_PROP not in m:
            continue
        missing = compiler.unwire_material(m)
        if missing:
            notes.append(f"materials[{m.name!r}]: nodes deleted since Apply: {', '.join(missing)}")
        if not keep_values:
            for name in stored_state.MATERIAL_PROPS:
                if name in m:
                    del m[name]
    still_gl = {m.name for m in compiler.scene_materials(scene)}
    recompile = False
    for o in objects_using(scene, mats):
        if o.type != "MESH":
            continue
        if any(s.material is not None and s.material.name in still_gl for s in o.material_slots):
            recompile = recompile or per_vertex.our_modifier(o) is not None  # its modifier still lights the others
        else:
            remove_mesh_attributes(o)
            per_vertex.remove_modifier(o)
            pixel_variants.set_pixel_state(o, None)
    if recompile:
        compiler.compile_scene(scene)
    for g in list(bpy.data.node_groups):
        if g.get(stored_state.GL_TAG) in ("lighting", "rig", per_vertex.MESH_TAG) and stored_state.is_own(g) \
                and g.users == 0:
            bpy.data.node_groups.remove(g)
    return notes


def target_materials(context, scope: str) -> tuple[list, list]:
    """(materials, mesh objects without any material) for an operator scope:
    ACTIVE = the active object's active material, SELECTED = every material of the selected
    objects (and the active one), SCENE = every material on the scene's objects."""
    if scope == "ACTIVE":
        obj = context.object
        mat = getattr(context, "material", None) or (obj.active_material if obj else None)
        bare = [obj] if obj is not None and obj.type == "MESH" and not obj.material_slots else []
        return ([mat] if mat is not None else []), bare
    if scope == "SELECTED":
        objs = list(context.selected_objects)
        if context.object is not None and context.object not in objs:
            objs.append(context.object)
    else:
        objs = list(context.scene.objects)
    mats, bare = [], []
    for o in objs:
        slots = [s.material for s in getattr(o, "material_slots", ()) if s.material is not None]
        if not slots and o.type == "MESH":
            bare.append(o)
        for m in slots:
            if m not in mats:
                mats.append(m)
    return mats, bare


def new_material_for(obj):
    """A GL material for a mesh that has none (GL draws everything with the current material)."""
    mat = bpy.data.materials.new(f"GL {obj.name}")
    stored_state.node_tree(mat).nodes.clear()  # ours, not a user's: nothing to keep
    obj.data.materials.append(mat)
    return mat


def spot_size_for(cutoff: float) -> float:
    """The Blender spot's cone angle showing a GL cutoff: 2 × cutoff (Blender's range is [1°, 180°])."""
    return math.radians(min(max(2.0 * cutoff, 1.0), 180.0))
