"""Preset libraries (presets/materials, presets/lights) and .mtl files: the values checked by hand
against their sources, the loader's refusals, and a library rendered by the reference against
real GL (Mesa)."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from gl_lighting.core import compare, mtl, presets, render
from gl_lighting.core import scene as sc
from gl_lighting.core.state import GLStateError

ROOT = Path(__file__).resolve().parents[1] / "presets"


def test_every_bundled_preset_file_loads_and_names_its_source():
    files = presets.bundled(ROOT)
    assert {"materials/redbook-teapots.json", "materials/redbook-material-c.json",
            "materials/siggraph-common-materials.json", "lights/redbook.json", "lights/three-light.json"} <= set(files)
    for name, f in files.items():
        assert f.source and f.title, name
        assert (f.materials if f.kind == "materials" else f.rigs), name


def test_teapots_table_is_what_gl_receives():
    t = presets.load(ROOT / "materials" / "redbook-teapots.json").materials
    assert len(t) == 24 and list(t)[:3] == ["emerald", "jade", "obsidian"] and list(t)[-1] == "yellow rubber"
    emerald = t["emerald"].front
    assert emerald.ambient == (0.0215, 0.1745, 0.0215, 1.0)
    assert emerald.diffuse == (0.07568, 0.61424, 0.07568, 1.0)
    assert emerald.specular == (0.633, 0.727811, 0.633, 1.0)
    assert emerald.emission == (0.0, 0.0, 0.0, 1.0)  # never set by teapots.c: GL's initial
    # glMaterialf(GL_FRONT, GL_SHININESS, shine * 128.0) with GLfloat shine = 0.6: the float
    # nearest 0.6 is 0.60000002384185791015625; times 128 (a power of two) exactly 76.80000305175781
    assert emerald.shininess == 76.80000305175781
    # brass's 0.21794872 as a float is 0.2179487198591232..., times 128 = 27.89743614196777
    assert t["brass"].front.shininess == pytest.approx(27.89743614196777, abs=1e-12)
    assert t["yellow rubber"].front.shininess == 10.0  # .078125 = 10/128 exactly
    assert t["white plastic"].front.shininess == 32.0  # .25 * 128
    assert t["pearl"].front.diffuse == (1.0, 0.829, 0.829, 1.0)
    # GL_FRONT only: the back is GL's initial material
    assert t["ruby"].back.diffuse == (0.8, 0.8, 0.8, 1.0) and t["ruby"].back.ambient == (0.2, 0.2, 0.2, 1.0)


def test_material_c_twelve_spheres():
    m = presets.load(ROOT / "materials" / "redbook-material-c.json").materials
    assert len(m) == 12
    row3col4 = m["coloured ambient, emission"].front
    assert row3col4.ambient == (0.8, 0.8, 0.2, 1.0) and row3col4.diffuse == (0.1, 0.5, 0.8, 1.0)
    assert row3col4.specular == (0.0, 0.0, 0.0, 1.0) and row3col4.emission == (0.3, 0.2, 0.2, 0.0)
    assert m["no ambient, high shininess"].front.shininess == 100.0
    assert m["ambient, low shininess"].front.ambient == (0.7, 0.7, 0.7, 1.0)


def test_siggraph_table_polished_metals_and_pewter_as_printed():
    """Table 7 of the SIGGRAPH '99 OpenGL course notes (McReynolds, Blythe), typed in here from the
    printed table: columns GL_AMBIENT, GL_DIFFUSE, GL_SPECULAR read down as R, G, B, A; the
    GL_SHININESS column is GL's own value (not scaled)."""
    t = presets.load(ROOT / "materials" / "siggraph-common-materials.json").materials
    assert list(t) == ["polished bronze", "polished copper", "polished gold", "polished silver", "pewter"]
    gold = t["polished gold"].front
    assert gold.ambient == (0.24725, 0.2245, 0.0645, 1.0)
    assert gold.diffuse == (0.34615, 0.3143, 0.0903, 1.0)
    assert gold.specular == (0.797357, 0.723991, 0.208006, 1.0)
    assert gold.shininess == 83.2 and gold.emission == (0.0, 0.0, 0.0, 1.0)  # no emission column: GL's initial
    assert t["polished copper"].front.specular == (0.580594, 0.223257, 0.0695701, 1.0)
    assert t["polished bronze"].front.shininess == 76.8 and t["polished silver"].front.shininess == 89.6
    assert t["pewter"].front.diffuse == (0.427451, 0.470588, 0.541176, 1.0) and t["pewter"].front.shininess == 9.84615
    # no face in the table: both, as glMaterial(GL_FRONT_AND_BACK)
    assert all(pair.back == pair.front for pair in t.values())


def test_siggraph_rows_left_out_are_teapots_values():
    """The file keeps only the table's rows teapots.c lacks; its notes say the others are teapots.c's
    (shininess x 128). Four of them, typed in from the printed table, against the teapots file."""
    tea = presets.load(ROOT / "materials" / "redbook-teapots.json").materials
    printed = {"brass": ((0.329412, 0.223529, 0.027451), (0.780392, 0.568627, 0.113725),
                         (0.992157, 0.941176, 0.807843), 27.8974),
               "pearl": ((0.25, 0.20725, 0.20725), (1.0, 0.829, 0.829), (0.296648, 0.296648, 0.296648), 11.264),
               "turquoise": ((0.1, 0.18725, 0.1745), (0.396, 0.74151, 0.69102), (0.297254, 0.30829, 0.306678), 12.8),
               "black rubber": ((0.02, 0.02, 0.02), (0.01, 0.01, 0.01), (0.4, 0.4, 0.4), 10.0)}
    for name, (a, d, s, shine) in printed.items():
        m = tea[name].front
        assert (m.ambient[:3], m.diffuse[:3], m.specular[:3]) == (a, d, s), name
        assert m.shininess == pytest.approx(shine, abs=5e-5), name  # the table prints 6 digits


def test_light_rigs_match_the_red_book_scenes():
    rigs = presets.load(ROOT / "lights" / "redbook.json").rigs
    spot = sc.load(ROOT / "scenes" / "redbook-5-3-spotlight.json").lights[1]
    assert rigs["Example 5-3 spotlight"].lights[0] == spot
    head = sc.load(ROOT / "scenes" / "redbook-5-7-headlight-front.json").lights[0]
    assert rigs["Example 5-7 headlight"].lights[0] == head
    move = sc.load(ROOT / "scenes" / "redbook-5-6-movelight-spin030.json").lights[0]
    assert rigs["movelight orbiting light"].lights[0] == move
    lc = rigs["light.c directional"]
    assert lc.light_model == {"ambient": [0.1, 0.1, 0.1, 1.0]} and lc.lights[0].light.position == (1.0, 1.0, 1.0, 0.0)
    three = presets.load(ROOT / "lights" / "three-light.json").rigs["three-light"]
    assert [sl.light.index for sl in three.lights] == [0, 1, 2]


def _doc(**changes):
    d = json.loads((ROOT / "materials" / "redbook-teapots.json").read_text())
    d.update(changes)
    return d


@pytest.mark.parametrize("change, message", [
    (lambda d: d["materials"]["ruby"]["front"].update(shininess=300),
     "materials.ruby.front.shininess = 300: must be in [0, 128] (GL_INVALID_VALUE)"),
    (lambda d: d["materials"]["ruby"]["front"].update(glow=1), "materials.ruby.front.glow = 1: unknown key"),
    (lambda d: d.update(kind="scripts"), "kind = 'scripts': must be one of 'materials', 'lights'"),
    (lambda d: d.update(format="blender-preset"), "format = 'blender-preset': must be 'gl-lighting-presets'"),
    (lambda d: d.update(version=True), "version = True: must be 1"),
    (lambda d: d.update(rigs={}), "rigs = '...': a 'materials' file holds materials only"),
    (lambda d: d["materials"].update({"": {}}), "materials. = '': a preset name must be 1 to 63 characters"),
    (lambda d: d.update(source=""), "source = '': must be a non-empty string"),
])
def test_bad_preset_files_are_refused_with_the_path(change, message):
    d = _doc()
    change(d)
    with pytest.raises(GLStateError) as e:
        presets.presets_from_dict(d)
    assert str(e.value).startswith(message), str(e.value)


def test_a_bad_light_in_a_rig_names_it():
    d = json.loads((ROOT / "lights" / "redbook.json").read_text())
    d["rigs"]["Example 5-3 spotlight"]["lights"][0]["spot_cutoff"] = 95
    with pytest.raises(GLStateError, match=r"^rigs\.Example 5-3 spotlight\.lights\[0\]\.spot_cutoff = 95: must be in "
                                           r"\[0, 90\] or exactly 180"):
        presets.presets_from_dict(d)


def test_preset_files_are_only_ever_parsed_as_json(tmp_path):
    p = tmp_path / "evil.json"
    p.write_text("__import__('os').system('touch pwned')")
    with pytest.raises(GLStateError, match="is not valid JSON"):
        presets.load(p)
    assert not (tmp_path / "pwned").exists()


# --- the teapots library in real GL ----------------------------------------------------------------

def teapots_scene() -> sc.Scene:
    """teapots.c's light and light model on 24 spheres (glutSolidSphere instead of the teapot),
    one per material, in its 4 x 6 layout."""
    lib = presets.load(ROOT / "materials" / "redbook-teapots.json")
    objects, materials = [], {}
    for k, (name, pair) in enumerate(lib.materials.items()):
        col, row = divmod(k, 6)
        materials[name] = presets.material_preset_dict(pair)
        objects.append({"name": name, "material": name, "mesh": {"sphere": {"radius": 0.9, "slices": 14, "stacks": 10}},
                        "transform": [{"translate": [2.0 + 4.0 * col, 17.0 - 3.0 * row, 0.0]}]})
    return sc.scene_from_dict({
        "format": "gl-lighting-scene", "version": 2, "viewport": [128, 160],
        "projection": {"ortho": [0.0, 16.0, 0.0, 20.0, -10.0, 10.0]},
        "light_model": {"ambient": [0.2, 0.2, 0.2, 1.0], "local_viewer": False},
        "normal_mode": "normalize",
        "lights": [{"index": 0, "ambient": [0, 0, 0, 1], "diffuse": [1, 1, 1, 1], "position": [0.0, 3.0, 3.0, 0.0],
                    "specified_in": "eye"}],
        "materials": materials, "objects": objects})


def test_teapots_library_reference_matches_mesa(gl):
    s = teapots_scene()
    ours, mesa = render.render(s), gl.render(s)
    mask = compare.interior_mask(ours.coverage & (gl.triangle_ids(s) >= 0)) & (gl.triangle_ids(s) == ours.triangle)
    stats = compare.compare(ours.rgba, mesa, mask, channels=4)
    assert stats.pixels > 1000 and stats.max_error_255 <= 0.05, stats


# --- .mtl ------------------------------------------------------------------------------------------

MTL = """# a library as a 1990s modeller wrote it
newmtl shiny red
Ka 0.1 0.0 0.0
Kd 0.7 0.1 0.1
Ks 0.5
Ns 250
d 0.8
illum 2
map_Kd red.png

newmtl matte
Kd 0.2 0.3 0.4
Ks 1 1 1
Ns 1000
illum 1
Ni 1.5
Ke 0.05 0.05 0.0
Ka spectral ident.rfl
"""


def test_mtl_values_by_hand():
    lib = mtl.parse(MTL, "lib.mtl")
    red = lib.materials["shiny red"].front
    assert red.ambient == (0.1, 0.0, 0.0, 1.0)
    assert red.diffuse == (0.7, 0.1, 0.1, 0.8)  # d becomes the diffuse alpha, GL's lit alpha
    assert red.specular == (0.5, 0.5, 0.5, 1.0)  # one number is all three
    assert red.shininess == 32.0  # Ns 250 / 1000 * 128 (GLM's mapping)
    assert red.emission == (0.0, 0.0, 0.0, 1.0)
    matte = lib.materials["matte"].front
    assert matte.ambient == (0.2, 0.2, 0.2, 1.0)  # not given: GL's initial
    assert matte.specular == (0.0, 0.0, 0.0, 1.0)  # illum 1: no highlight
    assert matte.shininess == 128.0 and matte.emission == (0.05, 0.05, 0.0, 1.0)
    assert lib.materials["matte"].back == matte
    assert [(u.line, u.statement.split()[0]) for u in lib.unsupported] == [(9, "map_Kd"), (16, "Ni"), (18, "Ka")]
    assert "line 9: map_Kd red.png: textures are not part of GL lighting" == str(lib.unsupported[0])


def test_mtl_direct_ns_mapping():
    lib = mtl.parse(MTL, "lib.mtl", ns_mapping="direct")
    assert lib.materials["shiny red"].front.shininess == 128.0 and lib.ns_mapping == "direct"
    assert mtl.shininess_of(64.0, "direct") == 64.0


@pytest.mark.parametrize("text, message", [
    ("Kd 1 1 1\n", "lib.mtl:1 Kd = 'Kd 1 1 1': comes before the first newmtl"),
    ("newmtl a\nKd 1 x 1\n", "lib.mtl:2 Kd = '1 x 1': must be numbers"),
    ("newmtl a\nKd 1 1\n", "lib.mtl:2 Kd = '1 1': must be 1 or 3 numbers"),
    ("newmtl a\nd 1.5\n", "lib.mtl:2 d = 1.5: must be in [0, 1]"),
    ("newmtl a\nNs nan\n", "lib.mtl:2 Ns = 'nan': must be finite numbers"),
    ("newmtl a\nnewmtl a\n", "lib.mtl:2 newmtl = 'a': repeats the material of line 1"),
])
def test_bad_mtl_names_the_line(text, message):
    with pytest.raises(GLStateError) as e:
        mtl.parse(text, "lib.mtl")
    assert str(e.value) == message


def test_mtl_load_refuses_what_is_not_a_file(tmp_path):
    with pytest.raises(GLStateError, match="must be a .mtl file"):
        mtl.load(tmp_path)
    (tmp_path / "latin.mtl").write_bytes("newmtl caf\xe9\nKd 1 1 1\n".encode("latin-1"))
    assert list(mtl.load(tmp_path / "latin.mtl").materials) == ["café"]
