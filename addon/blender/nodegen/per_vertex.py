"""GL's own look: lighting per vertex (GL_SMOOTH, Gouraud) and per provoking vertex (GL_FLAT).

GL evaluates §2.14.1 once per vertex, clamps the primary and secondary colours, and the
rasteriser interpolates them (§3.5.1 perspective-correct) or, flat, takes the provoking vertex's
(§2.14.7, Table 2.2). Here the same equation (equation.py) runs in geometry nodes, so it stays
live, animates and renders headless without the add-on:

    object ── [GL lighting] modifier: tree `GL mesh <object>`
        [GL scene <scene> mesh] rig ──▶ [GL mesh <key>] per material ──▶ Store Named Attribute
    material: [GL <key> shade] reads the stored colours ──▶ [Emission 1] ──▶ [Output]

- `GL mesh <key>` (a geometry group per state key, cached and shared like the per-pixel group)
  outputs fields: the vertex's front primary (and secondary) colour, and, two-sided, its back
  colours computed with −n and the back material. Positions and normals go to world space with
  the object's matrix M (n·M⁻¹ for normals, GL's rescale factor from M⁻¹), as the per-pixel
  group does. A mirrored M (det < 0) swaps front and back, since GL's facing is the window's
  winding while Cycles' Backfacing follows the mirrored normal.
- Flat: each output is taken at the face's provoking corner: the last of a triangle (GL_TRIANGLES,
  3i), the fourth of a quad (GL_QUADS, 4i), the first of an n-gon (GL_POLYGON). Imported scene
  meshes are triangles in GL's order, so the corner order is GL's vertex order.
- Colours are stored per face corner (so split normals stay split), or per Blender vertex where
  every input is per vertex (an imported scene: one Blender vertex per GL vertex), float32; the
  renderer interpolates them with the hit's barycentrics, which is perspective-correct as GL's
  interpolation is.
- `GL <key> shade` adds the interpolated primary and secondary colours per pixel and clamps
  (the colour sum, §3.9); two-sided, Backfacing picks the back colours.
"""
from __future__ import annotations

import json

import bpy

from . import clipping, disposal, equation, shear
from .. import stored_state
from .drivers import drive, drive_material_inputs, prop_var
from .key import KEY_PROP, StateKey
from .builder import Builder
from .retarget import retarget

MODIFIER = "GL lighting"
METHODS = ("smooth", "flat")
MESH_TAG = "mesh"  # GL_TAG of an object's modifier tree
MESH_KEY_PROP = "gl_mesh_key"
MESH_LAYOUT_PROP = "gl_mesh_layout"


def attribute_name(output: str) -> str:
    """'Front primary' -> 'gl_front_primary' (a corner FLOAT_COLOR attribute of the evaluated mesh)."""
    return "gl_" + output.lower().replace(" ", "_")


def outputs(key: StateKey) -> list[str]:
    """The colours a key's geometry group produces per vertex."""
    key = key.canonical()
    out = ["Front primary"]
    if key.lighting and key.separate_specular and key.lights:
        out.append("Front secondary")
    if key.needs_back:
        out += [name.replace("Front", "Back") for name in out]
    return out


# --- the per-key geometry group -----------------------------------------------------------------

def _matrix_node(b: Builder, idname: str, matrix, name: str, label: str):
    n = b.node(idname, name, label)
    b.link(matrix, n.inputs[0])
    return n.outputs[0]


def _transform(b: Builder, idname: str, vector, matrix, name: str, label: str):
    n = b.node(idname, name, label)
    b.feed(n.inputs[0], vector)
    b.link(matrix, n.inputs[1])
    return n.outputs[0]


def _provoking_corner(b: Builder):
    """The corner whose colour a flat face shows (module docstring)."""
    with b.frame("GL_FLAT", "flat "):
        face = b.node("GeometryNodeFaceOfCorner", "face of corner", "face of corner")
        corners = b.node("GeometryNodeCornersOfFace", "corners of face", "corners of face")
        b.link(face.outputs["Face Index"], corners.inputs["Face Index"])
        total = corners.outputs["Total"]
        polygon = b.math("GREATER_THAN", total, 4.0, name="polygon", label="n-gon: the first corner")
        last = b.math("SUBTRACT", total, 1.0, name="last", label="triangle, quad: the last corner")
        k = b.math("MULTIPLY", last, b.math("SUBTRACT", 1.0, polygon, name="not polygon"), name="k", label="k")
        first = b.math("SUBTRACT", b.node("GeometryNodeInputIndex", "index", "corner index").outputs[0],
                       face.outputs["Index in Face"], name="first", label="first corner of the face")
        return b.math("ADD", first, k, name="provoking", label="provoking corner")


def _at(b: Builder, value, index, name: str):
    n = b.node("GeometryNodeFieldAtIndex", name, name, domain="CORNER", data_type="FLOAT_COLOR")
    b.feed(b.enabled(n.inputs, "Value"), value)
    b.feed(n.inputs["Index"], index)
    return b.enabled(n.outputs, "Value")


def _named_attribute(b: Builder, attribute: str, data_type: str, name: str, label: str):
    """(value, exists) of a mesh attribute, read in whatever domain the field is evaluated in."""
    n = b.node("GeometryNodeInputNamedAttribute", name, f"{label} ({attribute})", data_type=data_type)
    n.inputs["Name"].default_value = attribute
    return b.enabled(n.outputs, "Attribute"), n.outputs["Exists"]


def build_mesh_group(key: StateKey):
    key = key.canonical()
    if key.method not in METHODS:
        raise ValueError(f"method {key.method!r}: the geometry group is for {' and '.join(METHODS)}")
    tree = bpy.data.node_groups.new(key.name().replace("GL ", "GL mesh ", 1), "GeometryNodeTree")
    tree[KEY_PROP] = key.to_json()
    stored_state.tag_own(tree, "lighting")
    tree.description = f"GL 2.1 fixed-function lighting per vertex ({key.method}) for the state key {key.to_json()}"
    b = Builder(tree, names_looked_up=False)
    equation.add_group_sockets(b, equation.group_inputs(key), outputs=[(o, "NodeSocketColor") for o in outputs(key)])
    inp = b.group_input
    colour = []

    def current_colour():  # glColor per vertex, one node however many channels track it
        if not colour:
            colour.append(_named_attribute(b, stored_state.ATTR_COLOR, "FLOAT_COLOR", "glColor", "glColor")[0])
        return colour[0]

    result = {}
    if not key.lighting:
        with b.frame("GL_UNLIT", "unlit "):
            result["Front primary"] = b.clamp01(current_colour(), name="clamp")
    else:
        result = _lit_outputs(b, key, inp, current_colour)
    if key.method == "flat":
        index = _provoking_corner(b)
        result = {name: _at(b, v, index, f"{name} at provoking") for name, v in result.items()}
    for name in outputs(key):
        b.group_output(name, result[name])
    b.layout()
    return tree


def _lit_outputs(b: Builder, key: StateKey, inp, current_colour) -> dict:
    has_lights = bool(key.lights)
    with b.frame("GL_VERTEX", "vertex "):
        m = b.node("GeometryNodeObjectInfo", "self", "M (this object)", transform_space="ORIGINAL")
        b.link(b.node("GeometryNodeSelfObject", "self object", "self object").outputs[0], m.inputs["Object"])
        matrix = m.outputs["Transform"]
        mirrored = None
        if key.two_side and key.normal_source == "gl":
            det = _matrix_node(b, "FunctionNodeMatrixDeterminant", matrix, "det M", "det M")
            mirrored = b.math("LESS_THAN", det, 0.0, name="mirrored", label="det M < 0")
        n = pos = None
        if equation.needs_position(key):  # positional lights, a local viewer
            pos = _transform(b, "FunctionNodeTransformPoint", b.node("GeometryNodeInputPosition", "position",
                                                                      "position").outputs[0], matrix,
                             "P world", "P (world)")
        if has_lights:
            inv_t = _matrix_node(b, "FunctionNodeTransposeMatrix",
                                 _matrix_node(b, "FunctionNodeInvertMatrix", matrix, "M^-1", "M⁻¹"), "M^-T", "M⁻ᵀ")
            if key.normal_source == "gl":
                given, exists = _named_attribute(b, stored_state.ATTR_NORMAL, "FLOAT_VECTOR", "normal attribute", "n")
                # a mesh that never went through import or Apply has no gl_normal: its own corner
                # normals are what glNormal would have been given (live, as the mesh is edited)
                fallback = b.node("GeometryNodeSwitch", "normal source", "gl_normal, else Blender's normal",
                                  input_type="VECTOR")
                b.link(exists, fallback.inputs["Switch"])
                b.link(b.node("GeometryNodeInputNormal", "normal", "Blender's normal").outputs["Normal"],
                       fallback.inputs["False"])
                b.link(given, fallback.inputs["True"])
                n_obj = fallback.outputs[0]
            else:
                n_obj = b.node("GeometryNodeInputNormal", "normal", "Blender's normal").outputs["Normal"]
            n = _transform(b, "FunctionNodeTransformDirection", n_obj, inv_t, "n M^-1", "n·M⁻¹ (world)")
            if key.normal_mode == "rescale":  # row 3 of M⁻¹ is M⁻ᵀ·(0, 0, 1)
                row = b.vmath("LENGTH", _transform(b, "FunctionNodeTransformDirection", (0.0, 0.0, 1.0), inv_t,
                                                   "row 3", "row 3 of M⁻¹"), name="|row 3|")
                n = b.scale(n, b.math("DIVIDE", 1.0, row, name="rescale factor", label="1/|row 3 of M⁻¹|"),
                            name="rescaled", label="GL_RESCALE_NORMAL")
            elif key.normal_mode == "normalize":
                n = b.vmath("NORMALIZE", n, name="normalized", label="GL_NORMALIZE")
    eye = equation.emit_eye(b, key, pos, inp)

    channels = ["emission", "ambient"] + (["diffuse", "specular"] if has_lights else [])
    channels += ["shininess"] if equation.uses_pow(key) else []
    result = {}
    for face in equation.faces(key):
        mat = {ch: current_colour() if key.tracks(face, ch) else inp(f"{face.capitalize()} {ch}") for ch in channels}
        n_face = n
        if face == "back" and n is not None:
            n_face = b.scale(n, -1.0, name="back normal", label="−n")
        tag = face if key.needs_back else ""
        sums = equation.emit_lights(b, key, n_face, pos, eye, mat, inp, face=tag)
        primary, secondary = equation.emit_colours(b, key, sums, mat, inp, face=tag)
        result[f"{face.capitalize()} primary"] = primary
        if secondary is not None:
            result[f"{face.capitalize()} secondary"] = secondary
    if mirrored is not None:  # GL's front is Cycles' back under a mirroring matrix
        swapped = {}
        for name, value in result.items():
            other = result[name.replace("Front", "Back") if name.startswith("Front") else name.replace("Back", "Front")]
            sw = b.node("GeometryNodeSwitch", f"{name} mirrored", f"{name} (mirrored?)", input_type="RGBA")
            b.feed(sw.inputs["Switch"], mirrored)
            b.feed(sw.inputs["False"], value)
            b.feed(sw.inputs["True"], other)
            swapped[name] = sw.outputs[0]
        result = swapped
    return result


# --- the material side --------------------------------------------------------------------------

def build_shade_group(key: StateKey):
    """The material's group for a per-vertex key: the stored colours, summed and clamped per pixel."""
    key = key.canonical()
    tree = bpy.data.node_groups.new(key.name() + " shade", "ShaderNodeTree")
    tree[KEY_PROP] = key.to_json()
    stored_state.tag_own(tree, "lighting")
    tree.description = f"GL colours computed per vertex ({key.method}), for the state key {key.to_json()}"
    b = Builder(tree, names_looked_up=False)
    b.add_output("Color", "NodeSocketColor", "the clamped GL colour (primary + secondary)")
    if key.clip:  # oblique near/far planes: clipped per pixel, from the camera (clipping.py)
        for name, kind in clipping.INPUTS:
            b.add_input(name, kind)
        b.add_output(*clipping.OUTPUT)
    names = outputs(key)

    def read(name):
        a = b.node("ShaderNodeAttribute", name, f"{name} ({attribute_name(name)})", attribute_type="GEOMETRY",
                   attribute_name=attribute_name(name))
        return a.outputs["Color"]

    with b.frame("GL_COLOUR_SUM", "sum "):
        back = None
        if key.needs_back:
            back = b.node("ShaderNodeNewGeometry", "geometry", "Geometry").outputs["Backfacing"]
        colours = []
        for name in names:
            if name.startswith("Back"):
                continue
            value = read(name)
            if back is not None:
                value = b.mix("RGBA", value, read(name.replace("Front", "Back")), back, name=f"{name} of face",
                              label=f"{name.split()[1]} (front/back)")
            colours.append(value)
        colour = colours[0]
        if len(colours) == 2:
            colour = b.clamp01(b.vmath("ADD", colours[0], colours[1], name="colour sum", label="primary + secondary"),
                               name="final", label="sum clamped")
        b.group_output("Color", colour)
    if key.clip:
        clipping.emit_clipped(b, b.node("ShaderNodeNewGeometry", "clip geometry", "Geometry").outputs["Position"],
                              b.group_input)
    b.layout()
    return tree


# --- the object's modifier ----------------------------------------------------------------------

def _several_materials(obj) -> bool:
    return len({s.material for s in obj.material_slots if s.material is not None}) > 1


def store_domain(obj, entries) -> str:
    """Where the colours are computed and stored: per Blender vertex (POINT) when every input is
    per vertex, as in an imported scene (one Blender vertex per GL vertex: the same colours, a
    sixth of the work on a closed mesh), else per face corner (split normals, corner colours,
    Blender's own normals, several materials, and flat, which looks up a corner)."""
    attrs = obj.data.attributes
    if _several_materials(obj):  # a vertex shared by two materials' faces is lit once per material,
        return "CORNER"          # as GL draws each
    for _mat, _group, key in entries:
        if key.method != "smooth" or (key.lighting and key.lights and key.normal_source != "gl"):
            return "CORNER"
    lit = any(key.lighting and key.lights for _m, _g, key in entries)
    if lit and attrs.get(stored_state.ATTR_NORMAL) is None:  # Blender's corner normals stand in: per corner
        return "CORNER"
    for name in (stored_state.ATTR_NORMAL, stored_state.ATTR_COLOR):
        a = attrs.get(name)
        if a is not None and a.domain != "POINT":
            return "CORNER"
    return "POINT"


def _mesh_key_text(obj, entries, rig, domain: str, draw: dict | None = None) -> str:
    d = {"object": obj.name, "rig": rig.name if rig else None, "domain": domain,
         "materials": [[m.name, group.name, key.to_json()] for m, group, key in entries]}
    if draw is not None:  # the object's own draw state (draw_keys.py); absent for one-state scenes
        d["draw"] = draw
    return json.dumps(d, sort_keys=True)


def _swap_face(name: str) -> str:
    return name.replace("Front", "Back") if name.startswith("Front") else name.replace("Back", "Front")


def store_sources(key: StateKey, stores: list[str], cw: bool) -> list[tuple[str, str | None]]:
    """(attribute output, the key's output stored there, or None for 0) for an object whose
    material's shade group reads `stores` (draw_keys.shade_key). glFrontFace(GL_CW): GL's front
    is the face Cycles calls back (two-sided, the colours swap faces); one-sided, GL lights both
    faces with the front material, so the back colours are the front ones; a secondary colour the
    key does not compute is 0."""
    have = outputs(key)
    out = []
    for name in stores:
        src = _swap_face(name) if cw and key.needs_back else name
        if src not in have and src.startswith("Back"):
            src = _swap_face(src)
        out.append((name, src if src in have else None))
    return out


def _layout_text(obj, entries, rig, domain: str) -> str:
    """What the nodes of the object's tree depend on; the groups' keys may differ (retarget_mesh_tree)."""
    return json.dumps({"object": obj.name, "rig": rig.name if rig else None, "domain": domain,
                       "several": _several_materials(obj),
                       "materials": [[m.name, key.lighting, outputs(key)] for m, _group, key in entries]},
                      sort_keys=True)


def _rig_node(tree, rig):
    return next((n for n in tree.nodes if n.bl_idname == "GeometryNodeGroup" and n.node_tree == rig), None)


def retarget_mesh_tree(tree, entries, rig) -> bool:
    """A key change that leaves the tree's nodes as they are (a light turned into a spot, say):
    point each material's group node at its new key's group, link the rig's outputs it now needs
    and its colours to the stores, and re-drive its material inputs only if they changed. Each
    node made anew costs Blender a tree update; for every object of a big scene that is most
    of a recompile. False when the tree is not as build_mesh_tree left it (then it is rebuilt)."""
    try:
        old = {name: StateKey.from_json(text) for name, _group, text in json.loads(tree[MESH_KEY_PROP])["materials"]}
    except (KeyError, ValueError, TypeError):
        return False
    rig_node = _rig_node(tree, rig) if rig is not None else None
    nodes = {}
    for mat, _group, key in entries:
        node = tree.nodes.get(f"{mat.name} lighting")
        if node is None or node.bl_idname != "GeometryNodeGroup" or mat.name not in old:
            return False
        if key.lighting and rig_node is None:
            return False
        if any(f"{mat.name} store {name}" not in tree.nodes for name in outputs(key)):
            return False
        nodes[mat.name] = node
    for mat, group, key in entries:
        node = nodes[mat.name]
        retarget(tree, node, group, rig_node, key, old[mat.name], mat)
        for name in outputs(key):
            tree.links.new(node.outputs[name], Builder.enabled(tree.nodes[f"{mat.name} store {name}"].inputs, "Value"))
    return True


def _geometry_builder(tree) -> Builder:
    """An object's modifier tree emptied (nodes, drivers, sockets) down to one Geometry input and
    output: what build_mesh_tree and build_unit_normal_tree start from."""
    tree.animation_data_clear()
    tree.nodes.clear()
    tree.interface.clear()
    b = Builder(tree)
    b.add_input("Geometry", "NodeSocketGeometry")
    b.add_output("Geometry", "NodeSocketGeometry")
    return b


def build_mesh_tree(tree, obj, entries, rig, domain: str, draw: dict | None = None, shear_camera=None) -> None:
    """(Re)fill the object's modifier tree: for each GL material of the object, its key's group
    fed by the rig and the material's values, stored on that material's faces. `draw` (objects
    with their own draw state, draw_keys.py): {"stores": {material: outputs its shade group
    reads}, "cw": glFrontFace(GL_CW), "ambient": the light model ambient is the object's own,
    "lights": {"L<i> ": the rig's prefix of the placement of GL_LIGHTi this object sees}}."""
    b = _geometry_builder(tree)
    geometry = b.group_input("Geometry")
    several = _several_materials(obj)
    rig_node = None
    for mat, group, key in entries:
        with b.frame(f"GL material {mat.name}", f"{mat.name} "):
            node = b.node("GeometryNodeGroup", "lighting", group.name, node_tree=group)
            if key.lighting:
                if rig_node is None:
                    rig_node = b.node("GeometryNodeGroup", "rig", rig.name, node_tree=rig)
                own_ambient = draw is not None and draw.get("ambient")
                placed = draw.get("lights", {}) if draw is not None else {}
                for name, _ in equation.group_inputs(key):
                    source = next((q + name[len(p):] for p, q in placed.items() if name.startswith(p)), name)
                    if name == "Scene ambient" and own_ambient:
                        for k in range(3):  # GL_LIGHT_MODEL_AMBIENT of this draw: the object's own
                            drive(node.inputs[name], "default_value", k, "v",
                                  {"v": prop_var(obj, f'["gl_ambient"][{k}]')})
                    elif source in rig_node.outputs:
                        b.link(rig_node.outputs[source], node.inputs[name])
                per_vertex_values = draw.get("vertex_materials", {}) if draw is not None else {}
                sockets = equation.material_sockets(key)
                drive_material_inputs(node, mat, [x for x in sockets if x[2] not in per_vertex_values])
                for name, kind, prop in sockets:  # glMaterial per vertex: the mesh's attribute
                    if prop in per_vertex_values:
                        attr = _named_attribute(b, per_vertex_values[prop],
                                                "FLOAT" if kind == "NodeSocketFloat" else "FLOAT_COLOR",
                                                f"vertex {prop}", f"{prop} per vertex")[0]
                        b.link(attr, node.inputs[name])
            selection = None
            if several:
                sel = b.node("GeometryNodeMaterialSelection", "selection", f"faces of {mat.name}")
                sel.inputs["Material"].default_value = mat
                selection = sel.outputs[0]
            pairs = [(n, n) for n in outputs(key)] if draw is None else \
                store_sources(key, draw["stores"][mat.name], draw.get("cw", False))
            for name, src in pairs:
                store = b.node("GeometryNodeStoreNamedAttribute", f"store {name}", attribute_name(name),
                               data_type="FLOAT_COLOR", domain=domain)
                store.inputs["Name"].default_value = attribute_name(name)
                b.link(geometry, store.inputs["Geometry"])
                if selection is not None:
                    b.link(selection, store.inputs["Selection"])
                value = b.enabled(store.inputs, "Value")
                if src is None:
                    value.default_value = (0.0, 0.0, 0.0, 0.0)
                else:
                    b.link(node.outputs[src], value)
                geometry = store.outputs["Geometry"]
    if draw is not None and draw.get("cull"):
        if rig_node is None:
            rig_node = b.node("GeometryNodeGroup", "rig", rig.name, node_tree=rig)
        camera = bpy.data.objects.get(draw["camera"]) if draw.get("camera") else None
        geometry = _cull(b, geometry, rig_node, draw["cull"], draw.get("cw", False), draw.get("ortho", False), camera)
    if shear_camera is not None:  # a skewed projection: sheared after the lighting (shear.py)
        geometry = shear.append_shear(b, geometry, shear_camera)
    b.group_output("Geometry", geometry)
    b.layout()


def _cull(b: Builder, geometry, rig_node, cull: str, cw: bool, ortho: bool, camera=None):
    """GL_CULL_FACE for this draw: the faces GL culls are deleted (they write nothing, depth
    included). GL's facing is the sign of the window-space area (§2.14.1, eq. 2.6); under a
    glFrustum it is the sign of N·(E − P), under a glOrtho of N·ẑ_eye, with N the face's winding
    normal in world space (det M · M⁻ᵀ n, so a mirroring M flips it as it flips the winding).
    Under any other projection matrix the window is the Blender camera's image
    (space_mapping.projection_camera: the camera sits at the projection's centre, or looks along
    its parallel lines of sight), not the GL eye's: `camera` is then that camera, read by an
    Object Info node, and E its location (perspective) or ẑ its +Z axis (orthographic)."""
    with b.frame("GL_CULL_FACE", "cull "):
        delete = b.node("GeometryNodeDeleteGeometry", "delete culled", f"cull {cull}", domain="FACE")
        b.link(geometry, delete.inputs["Geometry"])
        if cull == "front_and_back":
            delete.inputs["Selection"].default_value = True
            return delete.outputs["Geometry"]
        m = b.node("GeometryNodeObjectInfo", "self", "M (this object)", transform_space="ORIGINAL")
        b.link(b.node("GeometryNodeSelfObject", "self object", "self object").outputs[0], m.inputs["Object"])
        matrix = m.outputs["Transform"]
        inv_t = _matrix_node(b, "FunctionNodeTransposeMatrix",
                             _matrix_node(b, "FunctionNodeInvertMatrix", matrix, "M^-1", "M⁻¹"), "M^-T", "M⁻ᵀ")
        det = _matrix_node(b, "FunctionNodeMatrixDeterminant", matrix, "det M", "det M")
        n = b.scale(_transform(b, "FunctionNodeTransformDirection", _winding_normal(b, geometry),
                               inv_t, "n M^-T", "M⁻ᵀ n"), det, name="winding normal", label="N (world)")
        if camera is not None:  # a projection matrix: the window is the camera's image
            cam = b.node("GeometryNodeObjectInfo", "camera", f"camera {camera.name}", transform_space="ORIGINAL")
            cam.inputs["Object"].default_value = camera
            if ortho:
                towards = _transform(b, "FunctionNodeTransformDirection", (0.0, 0.0, 1.0), cam.outputs["Transform"],
                                     "camera axis", "camera +Z")
            else:
                p = _transform(b, "FunctionNodeTransformPoint", b.node("GeometryNodeInputPosition", "position",
                                                                        "face centre").outputs[0], matrix, "P world", "P")
                towards = b.vmath("SUBTRACT", cam.outputs["Location"], p, name="C - P", label="C − P (camera)")
        elif ortho:
            towards = rig_node.outputs["Eye axis"]
        else:
            p = _transform(b, "FunctionNodeTransformPoint", b.node("GeometryNodeInputPosition", "position",
                                                                    "face centre").outputs[0], matrix, "P world", "P")
            towards = b.vmath("SUBTRACT", rig_node.outputs["Eye position"], p, name="E - P", label="E − P")
        facing = b.vmath("DOT_PRODUCT", n, towards, name="facing", label="> 0: counter-clockwise in the window")
        # GL's front: counter-clockwise (GL_CCW) or clockwise (GL_CW); which faces go
        front_is_ccw = not cw
        cull_ccw = (cull == "front") == front_is_ccw
        test = "GREATER_THAN" if cull_ccw else "LESS_THAN"
        b.link(b.math(test, facing, 0.0, name="culled", label=f"culled ({cull})"), delete.inputs["Selection"])
        return delete.outputs["Geometry"]


def _winding_normal(b: Builder, geometry):
    """Each face's normal by its winding (the right-hand rule over its corners), in object space.
    On a mesh with custom normals (the importer's, the GL normals) Blender's Normal input gives
    those on the face domain too, which point against the winding of a GL_CW front face (GLUT's
    teapot): so it is read from a copy without them (Set Mesh Normal, Remove Custom), at the
    same face index."""
    plain = b.node("GeometryNodeSetMeshNormal", "winding mesh", "without custom normals", mode="SHARPNESS")
    plain.inputs["Remove Custom"].default_value = True
    b.link(geometry, plain.inputs["Mesh"])
    sample = b.node("GeometryNodeSampleIndex", "face normal", "face normal (winding)", domain="FACE",
                    data_type="FLOAT_VECTOR")
    b.link(plain.outputs["Mesh"], sample.inputs["Geometry"])
    b.link(b.node("GeometryNodeInputNormal", "normal", "normal").outputs["Normal"], sample.inputs["Value"])
    b.link(b.node("GeometryNodeInputIndex", "face index", "face index").outputs["Index"], sample.inputs["Index"])
    return sample.outputs["Value"]


def _ours(mod) -> bool:
    """The add-on's modifier is known by its tree (tagged), never by its name: a user's modifier
    called "GL lighting" is the user's, and ours takes a free name beside it."""
    return mod.type == "NODES" and mod.node_group is not None and stored_state.is_own(mod.node_group, MESH_TAG)


def our_modifier(obj):
    return next((m for m in obj.modifiers if _ours(m)), None)


def _keep_last(obj, mod) -> bool:
    """GL lights the vertices it is given, so the lighting runs on the final geometry: our
    modifier goes to the end of the stack (after a subdivision the user adds later, say)."""
    i = list(obj.modifiers).index(mod)
    last = len(obj.modifiers) - 1
    if i == last or not hasattr(obj.modifiers, "move"):
        return False
    obj.modifiers.move(i, last)
    return True


def ensure_modifier(obj, entries, rig, relink: bool = False, draw: dict | None = None,
                    templates: dict | None = None, shear_camera=None) -> bool:
    """The object's GL modifier (last in the stack) and its tree, rebuilt only when its
    materials' keys or the rig changed, or the rig's outputs did (relink: their links are
    gone). `draw`: the object's own draw state (build_mesh_tree). `templates` (one dict per
    compile): an object that needs a new tree gets a copy of one built earlier in the same
    compile for the same materials, keys and draw state (tree_templates). Returns whether
    anything changed."""
    domain = store_domain(obj, entries)
    text = _mesh_key_text(obj, entries, rig, domain, draw)
    if shear_camera is not None:
        text = json.dumps(json.loads(text) | {"shear": shear_camera.name}, sort_keys=True)
    mod = our_modifier(obj)
    tree = _own_tree(obj, mod)
    if tree is not None and tree.get(MESH_KEY_PROP) == text and not relink:
        return _keep_last(obj, mod)
    layout = _layout_text(obj, entries, rig, domain)
    shape = json.dumps([json.loads(text) | {"object": None}, json.loads(layout) | {"object": None}], sort_keys=True)
    if tree is None and templates is not None and shape in templates:
        tree = _from_template(templates, shape, obj)
    else:
        if tree is None:
            tree = _new_tree_for(obj)
        if draw is not None or shear_camera is not None or not (tree.get(MESH_LAYOUT_PROP) == layout
                                                                and retarget_mesh_tree(tree, entries, rig)):
            build_mesh_tree(tree, obj, entries, rig, domain, draw, shear_camera)
        if templates is not None:
            templates[shape] = (tree, obj)
    tree[MESH_KEY_PROP] = text
    if draw is not None or shear_camera is not None:  # its stores are not outputs(key): never retargeted in place
        layout = ""
    tree[MESH_LAYOUT_PROP] = layout
    _use_tree(obj, mod, tree)
    return True


def _use_tree(obj, mod, tree) -> None:
    if mod is None:
        mod = obj.modifiers.new(MODIFIER, "NODES")
    old = mod.node_group
    mod.node_group = tree
    mod.show_in_editmode = True
    if old is not None and old != tree and old.users == 0:  # an object renamed since: its old tree
        disposal.retire(old)  # not removed inside a compile (disposal.py)
    _keep_last(obj, mod)


def _own_tree(obj, mod):
    """The modifier's tree if it is this object's own. A duplicated object (Shift+D) copies our
    modifier with the original's tree: rebuilding that for the copy would change the original,
    so the copy gets a tree of its own."""
    tree = mod.node_group if mod is not None else None
    if tree is None or (tree.get("gl_object") == obj.name and tree.users == 1):
        return tree
    return None


class Templates(dict):
    """shape -> (tree, the object it was built for): the new trees of one compile, for objects
    needing the same. share=True (the checker's compile: a file nobody edits): an object whose
    tree would read nothing of the object itself (no driver reads the object the tree was built
    for; matrices come from Self Object) uses that tree instead of a copy, so Blender copies,
    drives and evaluates one tree per draw state rather than one per object. A shared tree is no
    object's own (_own_tree: more than one user), so a later compile gives each object a tree of
    its own again, as it does for a duplicated object."""

    def __init__(self, share: bool = False):
        super().__init__()
        self.share = share
        self.reads_object = {}  # shape -> does its tree read its object (a driver on it)


def _from_template(templates: Templates, shape: str, obj):
    template, template_obj = templates[shape]
    if templates.share:
        reads = templates.reads_object.get(shape)
        if reads is None:
            ad = template.animation_data
            reads = templates.reads_object[shape] = any(
                t.id == template_obj for fc in (ad.drivers if ad else ()) for v in fc.driver.variables for t in v.targets)
        if not reads:
            return template
    return _copy_tree(template, template_obj, obj)


def _copy_tree(template, template_obj, obj):
    """A copy of `template` (template_obj's tree, as build_mesh_tree left it) as obj's own:
    drivers that read template_obj read obj. Copying is one step for Blender; building anew
    names every node, and each node renamed makes Blender search every driver of the file for
    paths to fix, so building a tree per object grew with the square of the objects."""
    tree = template.copy()
    tree.name = f"GL mesh {obj.name}"
    stored_state.tag_own(tree, MESH_TAG)  # under its own name: else it would count as a user's copy
    tree["gl_object"] = obj.name
    ad = tree.animation_data
    for fc in (ad.drivers if ad else ()):
        for v in fc.driver.variables:
            for t in v.targets:
                if t.id == template_obj:
                    t.id = obj
    return tree


def _new_tree_for(obj):
    tree = bpy.data.node_groups.new(f"GL mesh {obj.name}", "GeometryNodeTree")
    stored_state.tag_own(tree, MESH_TAG)
    tree["gl_object"] = obj.name
    return tree


def build_unit_normal_tree(tree, domain: str, unit: bool = True, shear_camera=None) -> None:
    """GL_NORMALIZE per pixel: gl_normal_unit = n / |n·M⁻¹| with this object's own M
    (space_mapping.unit_normal_weights, evaluated per object). A value baked into the mesh at
    Apply holds one object's M, and linked duplicates share the mesh whatever their scale.
    `shear_camera`: a skewed projection's last stage (shear.py); `unit` False: that alone."""
    b = _geometry_builder(tree)
    if not unit:
        b.group_output("Geometry", shear.append_shear(b, b.group_input("Geometry"), shear_camera))
        b.layout()
        return
    with b.frame("GL_NORMALIZE", "unit "):
        m = b.node("GeometryNodeObjectInfo", "self", "M (this object)", transform_space="ORIGINAL")
        b.link(b.node("GeometryNodeSelfObject", "self object", "self object").outputs[0], m.inputs["Object"])
        inv_t = _matrix_node(b, "FunctionNodeTransposeMatrix",
                             _matrix_node(b, "FunctionNodeInvertMatrix", m.outputs["Transform"], "M^-1", "M⁻¹"),
                             "M^-T", "M⁻ᵀ")
        n, _ = _named_attribute(b, stored_state.ATTR_NORMAL, "FLOAT_VECTOR", "normal attribute", "n")
        length = b.vmath("LENGTH", _transform(b, "FunctionNodeTransformDirection", n, inv_t, "n M^-1",
                                              "n·M⁻¹"), name="|n M^-1|")
        unit = b.scale(n, b.math("DIVIDE", 1.0, length, name="1/|n M^-1|"), name="unit", label="n / |n·M⁻¹|")
        store = b.node("GeometryNodeStoreNamedAttribute", "store unit normal", stored_state.ATTR_NORMAL_UNIT,
                       data_type="FLOAT_VECTOR", domain=domain)
        store.inputs["Name"].default_value = stored_state.ATTR_NORMAL_UNIT
        b.link(b.group_input("Geometry"), store.inputs["Geometry"])
        b.link(unit, b.enabled(store.inputs, "Value"))
    geometry = store.outputs["Geometry"]
    if shear_camera is not None:
        geometry = shear.append_shear(b, geometry, shear_camera)
    b.group_output("Geometry", geometry)
    b.layout()


def ensure_unit_normal_modifier(obj, templates: dict | None = None, shear_camera=None, unit: bool = True) -> bool:
    """The object's GL modifier computing gl_normal_unit (per pixel, GL_NORMALIZE), last in the
    stack; rebuilt only when what it stores changed (`templates`: as for ensure_modifier).
    Returns whether anything changed."""
    attr = obj.data.attributes.get(stored_state.ATTR_NORMAL)
    domain = attr.domain if attr is not None else "CORNER"
    what = {"unit_normals": domain if unit else None}
    return ensure_plain_modifier(obj, what, shear_camera, templates,
                                 lambda tree: build_unit_normal_tree(tree, domain, unit, shear_camera))


def ensure_plain_modifier(obj, what: dict, shear_camera, templates: dict | None, build) -> bool:
    """The object's GL modifier with a tree that lights nothing (GL_NORMALIZE's weights, the
    unlit clamp, a skew's shear), described by `what` (with the shear's camera), filled by
    build(tree); kept when the description is the one stored, a copy of a tree built for the
    same description in this compile (`templates`) where there is one. Returns whether anything
    changed."""
    shared = what | ({"shear": shear_camera.name} if shear_camera is not None else {})
    text = json.dumps({"object": obj.name} | shared, sort_keys=True)
    mod = our_modifier(obj)
    tree = _own_tree(obj, mod)
    if tree is not None and tree.get(MESH_KEY_PROP) == text:
        return _keep_last(obj, mod)
    shape = json.dumps(shared, sort_keys=True)
    if tree is None and templates is not None and shape in templates:
        tree = _from_template(templates, shape, obj)
    else:
        if tree is None:
            tree = _new_tree_for(obj)
        build(tree)
        if templates is not None:
            templates[shape] = (tree, obj)
    tree[MESH_KEY_PROP] = text
    if MESH_LAYOUT_PROP in tree:  # not a lighting tree any more: nothing to retarget in place
        del tree[MESH_LAYOUT_PROP]
    _use_tree(obj, mod, tree)
    return True


def remove_modifier(obj, dispose=None) -> bool:
    """Drop the object's GL modifier and its tree (nothing of the user's is in either); a compile
    passes disposal.retire for the tree."""
    mod = our_modifier(obj)
    if mod is None:
        return False
    tree = mod.node_group
    obj.modifiers.remove(mod)
    if tree is not None and tree.users == 0:
        (dispose or bpy.data.node_groups.remove)(tree)
    return True
