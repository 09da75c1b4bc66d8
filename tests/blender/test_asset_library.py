"""The asset library (tools/build_assets.py): built at a tiny preview size into a temporary
folder, then read as Blender reads it: every material an asset in its presets file's catalog,
its GL values the file's, its preview the GL look (held to the test's own reference of a lone
sphere); and what an artist does with it from the factory startup file, in one session: a GL
material taken from the library (appended, as the Asset Browser's default import does, or
linked) and put on the Cube renders as GL draws it once the scene has a GL light."""
import json
import uuid
from pathlib import Path

import numpy as np
import pytest

from blender_helpers import require_bpy
from test_artist_session import render_error, use_as_gl_light
from test_library_check import lone_sphere

bpy = require_bpy()

from gl_lighting import asset_library  # noqa: E402
from gl_lighting.blender import stored_state  # noqa: E402
from gl_lighting.core import render  # noqa: E402

ROOT = Path(__file__).resolve().parents[2] / "presets"
PREVIEW = 24
TABLES = {stem: json.loads((ROOT / "materials" / f"{stem}.json").read_text())["materials"]
          for stem in ("redbook-teapots", "redbook-material-c", "siggraph-common-materials")}


@pytest.fixture(scope="module")
def built(tmp_path_factory, addon):
    out = tmp_path_factory.mktemp("assets")
    result = asset_library.build(out, preview=PREVIEW)
    return out, result


@pytest.fixture(autouse=True)
def _registered(addon):
    yield addon


def catalogs(path: Path) -> dict:
    """blender_assets.cats.txt as Blender's format has it: 'VERSION 1', then UUID:path:simple name."""
    lines = [l for l in path.read_text().splitlines() if l and not l.startswith("#")]
    assert lines[0] == "VERSION 1"
    out = {}
    for line in lines[1:]:
        cid, cpath, simple = line.split(":")
        uuid.UUID(cid)
        out[cid] = (cpath, simple)
    return out


def test_the_build_writes_the_blend_and_a_catalog_per_presets_file(built):
    out, result = built
    assert (out / "gl_lighting_assets.blend").is_file() and result["materials"] == 24 + 12 + 5
    cats = catalogs(out / "blender_assets.cats.txt")
    assert sorted(p for p, _ in cats.values()) == ["GL lighting/redbook-material-c", "GL lighting/redbook-teapots",
                                                   "GL lighting/siggraph-common-materials"]
    assert sorted(s for _, s in cats.values()) == ["GL lighting-redbook-material-c", "GL lighting-redbook-teapots",
                                                   "GL lighting-siggraph-common-materials"]


def test_every_material_is_an_asset_in_its_catalog_with_its_values_and_a_gl_preview(built):
    out, _ = built
    path = out / "gl_lighting_assets.blend"
    with bpy.data.libraries.load(str(path), assets_only=True) as (src, _dst):
        assets = list(src.materials)
    assert sorted(assets) == sorted(n for t in TABLES.values() for n in t)
    cats = {p.rsplit("/", 1)[1]: cid for cid, (p, _) in catalogs(out / "blender_assets.cats.txt").items()}
    bpy.ops.wm.open_mainfile(filepath=str(path), load_ui=False, use_scripts=False)
    for stem, table in TABLES.items():
        for name, faces in table.items():
            mat = bpy.data.materials[name]
            assert mat.asset_data is not None and mat.asset_data.catalog_id == cats[stem], name
            assert "GL lighting" in [t.name for t in mat.asset_data.tags]
            assert stored_state.is_gl_material(mat)
            front = stored_state.read_material(mat).front
            for ch in ("ambient", "diffuse", "specular"):
                assert getattr(front, ch) == pytest.approx(tuple(faces["front"][ch]), abs=1e-7), (name, ch)
            assert front.shininess == pytest.approx(faces["front"]["shininess"], rel=1e-7)
            prev = mat.preview
            assert prev is not None and prev.is_image_custom and tuple(prev.image_size) == (PREVIEW, PREVIEW)
            assert tuple(prev.icon_size) == (32, 32)
    # the preview is the GL look: the test's own reference of the material on a lone sphere at the
    # preview's size (the standard sphere: 32 x 17), 8-bit, rows from the bottom as Blender keeps them
    for name in ("emerald", "ruby", "yellow rubber", "coloured ambient, emission", "polished gold"):
        faces = next(t[name] for t in TABLES.values() if name in t)
        ref = render.render(lone_sphere(faces["front"], faces.get("back"), slices=32, stacks=17, size=PREVIEW),
                            "smooth")
        px = np.empty(PREVIEW * PREVIEW, np.int32)
        bpy.data.materials[name].preview.image_pixels.foreach_get(px)
        img = px.view(np.uint8).reshape(PREVIEW, PREVIEW, 4)[::-1].astype(int)
        inside = render.compare.interior_mask(ref.coverage)
        expect = np.floor(np.clip(ref.rgba[..., :3], 0, 1) * 255 + 0.5)
        assert inside.sum() > 150
        assert np.abs(img[..., :3] - expect)[inside].max() <= 1, name
        assert (img[..., 3][inside] == 255).all() and (img[..., 3][~ref.coverage] == 0).all()


@pytest.mark.parametrize("link", [False, True], ids=["append", "link"])
def test_a_material_from_the_library_on_the_factory_cube_renders_as_gl(built, factory_startup, link):
    out, _ = built
    light, cube = bpy.data.objects["Light"], bpy.data.objects["Cube"]
    bpy.context.view_layer.update()
    use_as_gl_light(light)
    with bpy.data.libraries.load(str(out / "gl_lighting_assets.blend"), link=link, assets_only=True) as (_s, dst):
        dst.materials = ["ruby"]
    mat = dst.materials[0]
    # what the Asset Browser brings: the material alone, no lights, cameras or objects of the library
    assert {o.name for o in bpy.data.objects} == {"Cube", "Light", "Camera"}
    assert (mat.library is not None) == link
    cube.material_slots[0].material = mat  # a drop on the object: its active slot
    bpy.context.view_layer.update()
    assert [m.type for m in cube.modifiers] == ["NODES"]  # the per-vertex modifier, given by the live handler
    ruby = TABLES["redbook-teapots"]["ruby"]["front"]
    assert stored_state.read_material(mat).front.diffuse == pytest.approx(tuple(ruby["diffuse"]), abs=1e-7)
    assert render_error(bpy.context.scene) <= 0.5


def test_a_material_dropped_before_there_is_a_gl_light_renders_once_one_is_made(built, factory_startup):
    out, _ = built
    light, cube = bpy.data.objects["Light"], bpy.data.objects["Cube"]
    bpy.context.view_layer.update()
    with bpy.data.libraries.load(str(out / "gl_lighting_assets.blend"), assets_only=True) as (_s, dst):
        dst.materials = ["gold"]
    cube.material_slots[0].material = dst.materials[0]
    bpy.context.view_layer.update()
    use_as_gl_light(light)
    bpy.context.view_layer.update()
    assert [m.type for m in cube.modifiers] == ["NODES"]
    assert render_error(bpy.context.scene) <= 0.5


def drop_material_asset(blend: Path, name: str, obj, slot: int = 0):
    """What dropping a material asset of an Append (Reuse Data) library on `obj` does, by the same
    data calls: Blender's drop handler appends the asset (reusing a copy already appended, asset
    data cleared: the local copy is not an asset) and OBJECT_OT_drop_named_material assigns it
    to the slot under the cursor as the preferences say (Link Materials to: Object Data, the
    default). The operator itself cannot run headless: it finds the object under the mouse by a
    GPU selection in a 3D view region, and the bpy module has no event to put the mouse there
    (it returns PASS_THROUGH; see test_the_drop_operator_needs_the_mouse_over_an_object)."""
    assert bpy.ops.wm.append(filepath=str(blend / "Material" / name), directory=str(blend / "Material") + "/",
                             filename=name, do_reuse_local_id=True, clear_asset_data=True) == {"FINISHED"}
    mat = _appended(name)
    assert bpy.context.preferences.edit.material_link == "OBDATA"
    obj.data.materials[slot] = mat
    bpy.context.view_layer.update()  # Blender's depsgraph update after the drop: the handler's turn
    return mat


def _appended(name):
    found = [m for m in bpy.data.materials if m.library is None and m.name.startswith(name)]
    assert len(found) == 1, [m.name for m in found]  # Reuse Data: never a second copy
    return found[0]


def test_the_drop_operator_needs_the_mouse_over_an_object(built, factory_startup):
    """Why the drop is reproduced by its data calls: with a 3D view region in context, the real
    operator finds no object under the mouse headless and passes the event through."""
    win = bpy.context.window_manager.windows[0]
    area = next(a for a in win.screen.areas if a.type == "VIEW_3D")
    region = next(r for r in area.regions if r.type == "WINDOW")
    mat = bpy.data.materials.new("dropped")
    with bpy.context.temp_override(window=win, area=area, region=region):
        assert bpy.ops.object.drop_named_material("INVOKE_DEFAULT", name=mat.name,
                                                  session_uid=mat.session_uid) == {"PASS_THROUGH"}
    assert bpy.data.objects["Cube"].active_material.name == "Material"


def test_dropping_gl_assets_on_the_factory_cube(built, factory_startup):
    """The artist's drop, from the factory startup file: GL_LIGHT0 made from the factory Light,
    then 'polished gold' dropped on the Cube. Without pressing anything the Cube has its
    per-vertex modifier and normals, the material is compiled against the scene's rig (its
    lighting group reads GL_LIGHT0) with the table's values, and Cycles renders it as the
    reference does. A second drop of the same asset reuses the copy; a drop of another GL asset
    on the same slot replaces it and renders too."""
    out, _ = built
    blend = out / "gl_lighting_assets.blend"
    light, cube = bpy.data.objects["Light"], bpy.data.objects["Cube"]
    bpy.context.view_layer.update()
    use_as_gl_light(light)
    mat = drop_material_asset(blend, "polished gold", cube)
    assert mat.asset_data is None and {o.name for o in bpy.data.objects} == {"Cube", "Light", "Camera"}
    assert cube.active_material == mat and [m.type for m in cube.modifiers] == ["NODES"]
    assert stored_state.ATTR_NORMAL in cube.data.attributes
    from gl_lighting.blender.editing.panels import status

    st = status.material_status(bpy.context.scene, mat)
    assert st.error is None and not st.stale and "L0p" in st.group_name  # compiled for the factory point light
    gold = TABLES["siggraph-common-materials"]["polished gold"]["front"]
    front = stored_state.read_material(mat).front
    assert front.specular == (0.797357, 0.723991, 0.208006, 1.0) == tuple(gold["specular"])
    assert front.shininess == pytest.approx(83.2, rel=1e-7)
    assert render_error(bpy.context.scene) <= 0.5
    assert drop_material_asset(blend, "polished gold", cube) == mat  # Append (Reuse Data)
    jade = drop_material_asset(blend, "jade", cube)
    assert cube.active_material == jade and not status.material_status(bpy.context.scene, jade).stale
    assert render_error(bpy.context.scene) <= 0.5


def test_a_dropped_asset_is_undone_and_redone(built, factory_startup):
    """The drop is one undo step (the drop operator's, OPTYPE_UNDO, pushed after it, the add-on's
    handlers having compiled on the depsgraph update): Edit ▸ Undo gives back the file as it was
    before the drop, with no appended material, node group, modifier or mesh attribute left;
    Redo gives the compiled drop again, and the add-on's handlers change nothing on either.
    One thing stays, Blender's own doing: the Library record of the .blend appended from (Append
    with Reuse Data keeps it; memory undo never takes a Library away: measured without the
    add-on, a plain material appended and undone leaves it too; bpy 5.3's redo drops it again).
    Nothing of it is in the file, so the comparisons leave Library records out."""
    from test_placement_undo import file_state

    def without_library(state):
        libraries = set(state.get("libraries", ()))
        out = {k: v for k, v in state.items() if k != "libraries"}
        if "all_ids" in out:
            out["all_ids"] = {name: v for name, v in out["all_ids"].items() if name not in libraries}
        return out

    out, _ = built
    light, cube = bpy.data.objects["Light"], bpy.data.objects["Cube"]
    bpy.context.view_layer.update()
    use_as_gl_light(light)
    bpy.ops.ed.undo_push(message="GL light")
    before = file_state()
    drop_material_asset(out / "gl_lighting_assets.blend", "polished gold", cube)
    bpy.ops.ed.undo_push(message="Drop Named Material")
    dropped = file_state()
    assert "polished gold" in dropped["materials"]
    assert dropped["modifier groups"]["Cube"] == [("GL lighting", "NODES", "GL mesh Cube")]
    assert set(dropped["node_groups"]) > set(before["node_groups"])
    assert dropped["objects"]["Cube"]["slots"] == ["polished gold"]
    bpy.ops.ed.undo()
    bpy.context.view_layer.update()
    assert without_library(file_state()) == without_library(before)
    cube = bpy.data.objects["Cube"]  # undo reloads the data: old references are gone
    assert cube.active_material.name == "Material" and not cube.modifiers
    assert stored_state.ATTR_NORMAL not in cube.data.attributes
    assert not [i for c in (bpy.data.materials, bpy.data.node_groups, bpy.data.images) for i in c if i.library]
    bpy.ops.ed.redo()
    bpy.context.view_layer.update()
    assert without_library(file_state()) == without_library(dropped)
    assert render_error(bpy.context.scene) <= 0.5
