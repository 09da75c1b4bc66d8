"""check --materials: a whole material library checked in one process. The Blender tiles are cut
out of the render by the test and held to a reference the test builds itself, one sphere at the
origin per material with the values read from the library's own text (JSON, .mtl), so a tile
showing another material, or a summary line naming the wrong one, fails."""
import json
import math
import struct
from pathlib import Path

import numpy as np
import pytest

from blender_helpers import require_bpy

bpy = require_bpy()

from gl_lighting import cli, library_check  # noqa: E402
from gl_lighting.blender import stored_state  # noqa: E402
from gl_lighting.blender.scene_io import exact_render  # noqa: E402
from gl_lighting.core import compare, render, scene as sc, state as st  # noqa: E402

ROOT = Path(__file__).resolve().parents[2] / "presets"
TEAPOTS = ROOT / "materials" / "redbook-teapots.json"
SMALL = f"{ROOT / 'spheres' / 'standard.json'}:small"
TILE = 40  # the 'small' sphere's tile


def lone_sphere(front: dict, back: dict | None = None, radius=1.0, slices=20, stacks=11, size=TILE) -> sc.Scene:
    """teapots.c's light and light model (the standard rig) on one sphere at the origin, framed
    by glOrtho(-1.1, 1.1, -1.1, 1.1) at size x size pixels: what each tile of the sheet must show."""
    m = 1.1 * radius
    return sc.scene_from_dict({
        "format": "gl-lighting-scene", "version": 2, "viewport": [size, size],
        "projection": {"ortho": [-m, m, -m, m, -3.0, 3.0]},
        "light_model": {"ambient": [0.2, 0.2, 0.2, 1.0], "local_viewer": False}, "normal_mode": "normalize",
        "lights": [{"index": 0, "ambient": [0, 0, 0, 1], "diffuse": [1, 1, 1, 1], "position": [0.0, 3.0, 3.0, 0.0],
                    "specified_in": "eye"}],
        "materials": {"m": {"front": front, **({"back": back} if back else {})}},
        "objects": [{"name": "s", "material": "m", "mesh": {"sphere": {"radius": radius, "slices": slices,
                                                                       "stacks": stacks}}}]})


def tiles(exr: Path, n: int):
    """The Blender image cut into TILE x TILE tiles, row-major on a ceil(sqrt(n))-column grid."""
    img = exact_render.read_exr(str(exr))
    cols = math.ceil(math.sqrt(n))
    return [img[(k // cols) * TILE:(k // cols + 1) * TILE, (k % cols) * TILE:(k % cols + 1) * TILE] for k in range(n)]


def worst_against_own_reference(exr: Path, materials: dict, method="smooth") -> dict:
    out = {}
    for (name, faces), blender in zip(materials.items(), tiles(exr, len(materials))):
        ref = render.render(lone_sphere(faces["front"], faces.get("back")), method)
        mask = render.comparable(ref, blender[..., 3] > 0, method)
        assert mask.sum() > 500, name
        out[name] = compare.compare(blender, ref.rgba, mask).max_error_255
    return out


def png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


@pytest.fixture(scope="module")
def teapots(tmp_path_factory):
    out = tmp_path_factory.mktemp("teapots")
    rc = cli.main(["check", "--materials", str(TEAPOTS), "--sphere", SMALL, "--method", "smooth,pixel",
                   "--out", str(out)])
    return rc, out, json.loads((out / "summary.json").read_text())


def test_every_teapots_material_renders_as_its_reference(teapots):
    rc, out, summary = teapots
    assert rc == 0 and summary["ok"] and summary["layout"] == "grid"
    table = json.loads(TEAPOTS.read_text())["materials"]
    for method in ("smooth", "pixel"):
        worst = worst_against_own_reference(out / f"blender-{method}-cycles.exr", table, method)
        assert max(worst.values()) <= 0.5, worst
        mine = {r["material"]: r["max_error_255"] for r in summary["results"] if r["method"] == method}
        for name, err in worst.items():  # the summary's line for a material is that material's tile
            assert mine[name] == pytest.approx(err, abs=1e-6), name


def test_the_summary_names_every_material_and_counts_them(teapots):
    rc, out, summary = teapots
    names = list(json.loads(TEAPOTS.read_text())["materials"])
    assert len(names) == 24 and summary["materials"] == names
    assert summary["counts"] == {"materials": 24, "results": 48, "within": 48, "beyond": 0}
    assert [(r["material"], r["method"], r["engine"]) for r in summary["results"]] == \
        [(n, m, "cycles") for m in ("smooth", "pixel") for n in names]
    for r in summary["results"]:
        assert r["ok"] and r["pixels"] > 500 and 0 <= r["mean_error_255"] <= r["max_error_255"] <= 0.5
        assert r["library"] == str(TEAPOTS) and r["tolerance_255"] == 0.5
    assert summary["rig"]["name"] == "standard" and summary["sphere"]["tile"] == [TILE, TILE]


def test_the_contact_sheet_has_a_labelled_cell_per_material(teapots):
    _, out, summary = teapots
    sheet = out / "contact_sheet.png"
    # docs/libraries.md: 6 cells a row, each reference | 2 px | Blender, 4 px apart and around, a
    # 24 px label band under each row and a 16 px header per method and engine: 24 materials are
    # 4 rows of 6; two blocks (smooth, pixel)
    assert png_size(sheet) == (4 + 6 * (2 * TILE + 2 + 4), 2 * (16 + 4 * (TILE + 24 + 4)) + 4) == (520, 580)
    from PIL import Image

    img = np.asarray(Image.open(sheet).convert("RGB")).astype(int)
    band = img[16 + TILE:16 + TILE + 24, 4:4 + 2 * TILE + 2]  # under emerald, the first cell
    assert (np.abs(band - (40, 40, 40)).sum(axis=-1) > 60).sum() > 50  # text is drawn there
    # the first cell's left half is emerald's reference, its right half Blender's render
    ref = render.render(lone_sphere(**json.loads(TEAPOTS.read_text())["materials"]["emerald"]), "smooth")
    cell = img[16:16 + TILE, 4:4 + TILE]
    expect = np.floor(np.clip(ref.rgba[..., :3] * ref.rgba[..., 3:], 0, 1) * 255 + 0.5)
    assert np.abs(cell - expect).max() <= 1
    blender_half = img[16:16 + TILE, 4 + TILE + 2:4 + 2 * TILE + 2]
    assert np.abs(blender_half - expect)[8:-8, 8:-8].max() <= 1


def test_the_siggraph_table_passes_its_check(tmp_path):
    """check --materials on the SIGGRAPH table file: every material within tolerance, each tile
    held to the test's own reference of that material alone (a missing back: the front)."""
    lib = ROOT / "materials" / "siggraph-common-materials.json"
    rc = cli.main(["check", "--materials", str(lib), "--sphere", SMALL, "--out", str(tmp_path)])
    summary = json.loads((tmp_path / "summary.json").read_text())
    table = json.loads(lib.read_text())["materials"]
    assert rc == 0 and summary["ok"] and summary["materials"] == list(table) and len(table) == 5
    worst = worst_against_own_reference(tmp_path / "blender-smooth-cycles.exr", table)
    assert max(worst.values()) <= 0.5, worst


MTL = """# two materials as a GLM-era viewer read them
newmtl brick red
Ka 0.2 0.05 0.05
Kd 0.7 0.2 0.15
Ks 0.4 0.4 0.4
Ns 250
illum 2
map_Kd brick.png

newmtl matte blue
Kd 0.1 0.2 0.8
Ks 1 1 1
Ns 100
illum 1
"""


def test_a_mtl_library(tmp_path):
    lib = tmp_path / "legacy.mtl"
    lib.write_text(MTL)
    rc = cli.main(["check", "--materials", str(lib), "--sphere", SMALL, "--out", str(tmp_path / "o")])
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert rc == 0 and summary["materials"] == ["brick red", "matte blue"]
    assert summary["files"][0]["unsupported"] == ["line 8: map_Kd brick.png: textures are not part of GL lighting"]
    # by hand from the .mtl: alpha 1, Ns 250 -> 250 / 1000 * 128 = 32, illum 1 -> no specular, what
    # the file leaves out is GL's initial material; both faces
    brick = {"ambient": [0.2, 0.05, 0.05, 1], "diffuse": [0.7, 0.2, 0.15, 1], "specular": [0.4, 0.4, 0.4, 1],
             "emission": [0, 0, 0, 1], "shininess": 32.0}
    blue = {"ambient": [0.2, 0.2, 0.2, 1], "diffuse": [0.1, 0.2, 0.8, 1], "specular": [0, 0, 0, 1],
            "emission": [0, 0, 0, 1], "shininess": 12.8}
    worst = worst_against_own_reference(tmp_path / "o" / "blender-smooth-cycles.exr",
                                        {"brick red": {"front": brick, "back": brick},
                                         "matte blue": {"front": blue, "back": blue}})
    assert max(worst.values()) <= 0.5, worst


def test_a_blend_of_gl_materials(tmp_path):
    pairs = {"GL gold": st.material_pair_from_dict("m", {"front": {"diffuse": [0.75, 0.6, 0.23, 1],
                                                                  "specular": [0.63, 0.56, 0.37, 1],
                                                                  "shininess": 51.2}}),
             "GL glow": st.material_pair_from_dict("m", {"front": {"emission": [0.3, 0.1, 0.0, 1]}})}
    for name, pair in pairs.items():
        stored_state.write_material(bpy.data.materials.new(name), pair)
    bpy.data.materials.new("not a GL material")
    path = tmp_path / "lib.blend"
    for m in bpy.data.materials:
        m.use_fake_user = True
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    rc = cli.main(["check", "--materials", str(path), "--sphere", SMALL, "--out", str(tmp_path / "o")])
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert rc == 0 and summary["materials"] == ["GL glow", "GL gold"]
    worst = worst_against_own_reference(
        tmp_path / "o" / "blender-smooth-cycles.exr",
        {"GL glow": {"front": {"emission": [0.3, 0.1, 0.0, 1]}},
         "GL gold": {"front": {"diffuse": [0.75, 0.6, 0.23, 1], "specular": [0.63, 0.56, 0.37, 1], "shininess": 51.2}}})
    assert max(worst.values()) <= 0.5, worst


def test_beyond_tolerance_is_exit_1(tmp_path):
    lib = tmp_path / "legacy.mtl"
    lib.write_text(MTL)
    rc = cli.main(["check", "--materials", str(lib), "--sphere", SMALL, "--tolerance", "1e-9",
                   "--out", str(tmp_path / "o")])
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert rc == 1 and not summary["ok"] and summary["counts"]["beyond"] >= 1


@pytest.mark.parametrize("name, text, message", [
    ("bad.json", lambda: TEAPOTS.read_text().replace('"shininess": 76.80000305175781', '"shininess": 300', 1),
     "bad.json: materials.emerald.front.shininess = 300: must be in [0, 128] (GL_INVALID_VALUE)"),
    ("cut.json", lambda: TEAPOTS.read_text()[:500], "cut.json = 'line "),
    ("bad.mtl", lambda: "newmtl x\nKd 1 1\n", "bad.mtl:2 Kd = '1 1': must be 1 or 3 numbers"),
    ("rig.json", lambda: (ROOT / "lights" / "redbook.json").read_text(),
     "rig.json: kind = 'lights': a material library holds presets files of kind 'materials'"),
])
def test_a_damaged_library_is_refused_and_nothing_written(tmp_path, capsys, name, text, message):
    lib = tmp_path / name
    lib.write_text(text())
    out = tmp_path / "o"
    assert cli.main(["check", "--materials", str(lib), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err, err
    assert not out.exists()


def test_a_damaged_file_in_a_folder_refuses_the_whole_folder(tmp_path, capsys):
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "a.json").write_text(TEAPOTS.read_text())
    (tmp_path / "lib" / "b.mtl").write_text("newmtl y\nKd 1 1\n")
    out = tmp_path / "o"
    assert cli.main(["check", "--materials", str(tmp_path / "lib"), "--out", str(out)]) == 2
    assert "b.mtl:2" in capsys.readouterr().err and not out.exists()


def test_bad_rig_sphere_and_method_are_refused_before_anything_is_written(tmp_path, capsys):
    out = tmp_path / "o"
    for extra, message in [(["--rig", str(TEAPOTS)], "kind 'materials': must be a presets file of kind 'lights'"),
                           (["--sphere", f"{ROOT / 'spheres' / 'standard.json'}:huge"], "no sphere 'huge'"),
                           (["--method", "smooth,gouraudish"], "--method smooth,gouraudish: must be one or more of"),
                           (["--size", "32x32"], "--size, --frames, --normal-source and --allow-no-lights do not apply"),
                           (["--frames", "1-3"], "--size, --frames, --normal-source and --allow-no-lights do not apply")]:
        assert cli.main(["check", "--materials", str(TEAPOTS), "--out", str(out), *extra]) == 2
        assert message in capsys.readouterr().err
        assert not out.exists()


def test_the_swap_layout_agrees_with_the_grid(tmp_path):
    """One sphere re-rendered per material (values swapped in) against the grid, whose tiles the
    tests above hold to their own reference: the same results, material by material."""
    grid, ok_grid = library_check.check_library(TEAPOTS, tmp_path / "g", sphere=SMALL, layout="grid")
    swap, ok_swap = library_check.check_library(TEAPOTS, tmp_path / "s", sphere=SMALL, layout="swap")
    assert ok_grid and ok_swap and (grid["layout"], swap["layout"]) == ("grid", "swap")
    for g, s in zip(grid["results"], swap["results"]):
        assert g["material"] == s["material"] and g["pixels"] == s["pixels"]
        assert abs(g["max_error_255"] - s["max_error_255"]) < 0.01, g["material"]


def test_a_rig_with_a_positional_light_is_checked_one_sphere_at_a_time(tmp_path):
    """Example 5-3's spotlight at (-2, 2, 1): spheres on a grid would each see it from elsewhere."""
    rig = f"{ROOT / 'lights' / 'redbook.json'}:Example 5-3 spotlight"
    summary, ok = library_check.check_library(TEAPOTS, tmp_path / "o", sphere=SMALL, rig=rig)
    assert ok and summary["layout"] == "swap" and summary["counts"]["within"] == 24
    assert all(r["pixels"] > 500 for r in summary["results"])
    with pytest.raises(library_check.CheckError, match="positional lights or a local viewer"):
        library_check.check_library(TEAPOTS, tmp_path / "p", sphere=SMALL, rig=rig, layout="grid")
