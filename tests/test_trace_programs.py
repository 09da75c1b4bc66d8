"""import-trace on real legacy programs: each tests/trace_programs/*.c is built with gcc and
freeglut, run on Mesa under Xvfb, captured with apitrace, and the frame it drew (read back by
readback.h at its own glutSwapBuffers / glFlush) is held against the reference render of the
imported scene: at most 1/255 on the interior pixels. The expected image is real GL's, never
the import's own output."""
import json
import os

import numpy as np
import pytest

import trace_capture as tc

PROGRAMS = sorted(p.stem for p in tc.PROGRAMS.glob("*.c"))
TOLERANCE_255 = 1.0


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    try:
        tc.check_tools()
    except tc.ToolsUnavailable as e:
        if os.environ.get("GL_LIGHTING_REQUIRE_MESA") == "1":
            pytest.fail(f"the legacy-program tests are required here (GL_LIGHTING_REQUIRE_MESA=1): {e}")
        pytest.skip(str(e))
    return tmp_path_factory.mktemp("trace_programs")


@pytest.fixture(scope="module")
def captured(work):
    """program -> Capture, built and run once per module."""
    cache = {}

    def get(name):
        if name not in cache:
            exe = tc.build(tc.PROGRAMS / f"{name}.c", work)
            cache[name] = tc.capture(exe, work)
            assert cache[name].image is not None, f"{name} wrote no readback"
        return cache[name]

    return get


@pytest.mark.parametrize("name", PROGRAMS)
def test_reference_of_imported_frame_matches_gl(name, captured, work):
    cap = captured(name)
    out = work / f"{name}.json"
    r = tc.import_trace(cap.trace, out)
    assert r.returncode == 0, r.stderr
    assert "left out: nothing" in r.stdout, r.stdout
    c = tc.compare_with_gl(out, cap.image)
    print(f"{name}: max {c.stats.max_error_255:.3f}/255 over {c.stats.pixels} pixels, "
          f"{c.flat_ties} flat edge ties")
    assert c.stats.pixels > 2000
    assert c.coverage_mismatch == 0
    assert c.flat_ties <= 0.002 * c.stats.pixels
    assert c.stats.max_error_255 <= TOLERANCE_255 + 1e-9  # whole 8-bit steps, through /255 and *255


def test_state_changed_between_draws_is_kept(captured, work):
    cap = captured("spheres_lists")
    out = work / "spheres_lists.state.json"
    assert tc.import_trace(cap.trace, out).returncode == 0
    s = json.loads(out.read_text())
    states = list(s["states"].values())
    assert s["shade_model"] == "flat"  # the first draw: the flat sphere of the nested list
    # the torus: GL_LIGHT1 enabled and placed (in eye space: after gluLookAt from z = 5 and
    # glTranslatef(1, 0.6, 0), glLight(GL_POSITION, (-1, 1, 2, 1)) is at (0, 1.6, -3, 1))
    torus = [st for st in states if st.get("lights", {}).get("1", {}).get("enabled")]
    assert len(torus) == 1 and torus[0]["shade_model"] == "smooth"
    assert np.allclose(torus[0]["lights"]["1"]["position"], [-1 + 1, 1 + 0.6, 2 - 5, 1])
    assert np.allclose(torus[0]["lights"]["1"]["spot_direction"], [0.5, -0.5, -1.0])
    cube = [st for st in states if st.get("normal_mode") == "normalize"]
    assert cube and cube[0]["color_material"] == {"face": "front", "mode": "diffuse"}
    assert any(st.get("lighting") is False for st in states)  # the unlit helper strip
    l1 = [l for l in s["lights"] if l["index"] == 1][0]
    assert l1["specified_in"] == "eye" and l1["enabled"] is False  # off for the first draw
    assert l1["spot_cutoff"] == 35 and l1["linear_attenuation"] == pytest.approx(0.2)


def test_primitives_keep_gl_provoking_vertex(captured, work):
    """Hand-checked against Table 2.2: flat-shaded GL_TRIANGLE_STRIP triangle i shows vertex
    i+2's colour, GL_POLYGON the first vertex's."""
    cap = captured("primitives_flat")
    out = work / "primitives_flat.p.json"
    assert tc.import_trace(cap.trace, out).returncode == 0
    s = json.loads(out.read_text())
    strip, polygon = s["objects"][1]["mesh"]["inline"], s["objects"][5]["mesh"]["inline"]
    # the program's colours per vertex k: colors[k % 8] (red, green, blue, yellow, cyan, magenta, ...)
    rgb = [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [0, 1, 1], [1, 0, 1]]
    assert [strip["colors"][t[2]][:3] for t in strip["triangles"]] == rgb[2:6]
    assert [polygon["colors"][t[2]][:3] for t in polygon["triangles"]] == [rgb[0]] * 4
    lit = s["objects"][-1]["mesh"]["inline"]  # glMaterial between glVertex calls
    assert lit["materials"]["front"]["diffuse"][0] == [0.2, 0.3, 1.0, 1.0]
    assert lit["materials"]["front"]["diffuse"][2] == [1.0, 0.8, 0.2, 1.0]


def test_single_buffered_frame_ends_at_glflush(captured, work):
    cap = captured("primitives_flat")
    dump = tc.subprocess.run(["apitrace", "dump", "--grep=glFlush", str(cap.trace)], capture_output=True, text=True)
    flush = int([l for l in dump.stdout.splitlines() if "glFlush" in l][0].split()[0])
    r = tc.import_trace(cap.trace, work / "f.json")
    assert r.returncode == 0 and r.stdout.startswith(f"frame 0 (calls 2-{flush}):"), r.stdout
    r = tc.import_trace(cap.trace, work / "f.json", "--frame", "1")  # the readback after it is no frame
    assert r.returncode == 2 and "error: --frame 1: the trace has 1 frame (0 to 0)" in r.stderr


def test_call_limits_the_frame(captured, work):
    cap = captured("primitives_flat")
    out = work / "upto.json"
    dump = tc.subprocess.run(["apitrace", "dump", "--grep=glBegin", str(cap.trace)], capture_output=True, text=True)
    third = int([l for l in dump.stdout.splitlines() if "glBegin" in l][2].split()[0])
    r = tc.import_trace(cap.trace, out, "--call", third - 1)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split(": ")[1].startswith("2 draws")


def test_colour_material_as_mesa_draws_it_by_hand(captured, work):
    """colour_material.c's rectangles face a directional light on +z (N·L = 1); the global
    ambient 0.2 times the material ambient 0.2 adds 0.04, GL_LIGHT0's ambient is 0. By hand:
    - CM enabled over a current colour (0.9, 0.2, 0.2) with the diffuse set by glMaterial since
      the last draw, no glColor after: Mesa lights with the glMaterial diffuse 0.5 (GL 2.1
      §2.14.3 would track the current colour at once: a departure of Mesa the import follows,
      machine.Machine._glEnable) -> 0.54;
    - glColor(0.2, 0.9, 0.2) after enabling -> 0.04 + c;
    - disabled after glColor(0.3, 0.3, 0.8): the material keeps it -> 0.04 + c;
    - GL_AMBIENT_AND_DIFFUSE tracking (0.8, 0.6, 0.1): 0.2 c + c = 1.2 c;
    - disabled after the fan's last glColor(0.6, 0.1, 0.6): 1.2 c.
    Both the frame Mesa drew and the reference of the import show these values."""
    cap = captured("colour_material")
    out = work / "colour_material.hand.json"
    assert tc.import_trace(cap.trace, out).returncode == 0
    from gl_lighting.core import render, scene

    ref = render.render(scene.load(out)).rgba
    expected = {(-1.4, 0.5): [0.54] * 3, (-0.5, 0.5): [0.24, 0.94, 0.24], (1.3, 0.5): [0.34, 0.34, 0.84],
                (-1.4, -0.5): [0.96, 0.72, 0.12], (0.4, -0.5): [0.72, 0.12, 0.72]}
    for (x, y), rgb in expected.items():
        row, col = int((1 - y) / 2 * 100), int((x + 2) / 4 * 200)  # glOrtho(-2, 2, -1, 1), 200 x 100
        assert np.allclose(cap.image[row, col, :3], rgb, atol=0.5 / 255 + 1e-6), (x, y, cap.image[row, col])
        assert np.allclose(ref[row, col, :3], rgb, atol=1e-6), (x, y, ref[row, col])


def test_frames_of_an_animation(work):
    """animation.c, built without the readback, draws three frames, turning its torus by 30
    degrees about z per frame (glRotatef(30 k, 0, 0, 1) then glRotatef(50, 1, 0, 0)) and
    setting its colour to (0.2 + 0.3 k, 0.5, 0.8 - 0.3 k): --frame k sees frame k's values."""
    exe = tc.build(tc.PROGRAMS / "animation.c", work, readback=False)
    anim_dir = work / "anim"
    anim_dir.mkdir(exist_ok=True)
    cap = tc.capture(exe, anim_dir)
    default = tc.import_trace(cap.trace, anim_dir / "default.json")
    assert default.returncode == 0 and default.stdout.startswith("frame 0 "), default.stdout + default.stderr
    for k in range(3):
        out = anim_dir / f"frame{k}.json"
        r = tc.import_trace(cap.trace, out, "--frame", k)
        assert r.returncode == 0 and r.stdout.startswith(f"frame {k} "), r.stderr
        s = json.loads(out.read_text())
        m = np.array(s["objects"][0]["transform"][0]["matrix"])
        a, b = np.radians(30 * k), np.radians(50)
        rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
        rx = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
        assert np.allclose(m[:3, :3], rz @ rx, atol=1e-6)
        material = s["materials"][s["objects"][0]["material"]]["front"]
        assert np.allclose(material["diffuse"], [0.2 + 0.3 * k, 0.5, 0.8 - 0.3 * k, 1], atol=1e-6)
    r = tc.import_trace(cap.trace, anim_dir / "past.json", "--frame", 3)
    assert r.returncode == 2 and "the trace has 3 frames (0 to 2)" in r.stderr


GL_ENUM = {"front": "GL_FRONT", "back": "GL_BACK", "front_and_back": "GL_FRONT_AND_BACK", "ccw": "GL_CCW",
           "cw": "GL_CW", "smooth": "GL_SMOOTH", "flat": "GL_FLAT"}
LIGHT_KEYS = {"ambient": "GL_AMBIENT", "diffuse": "GL_DIFFUSE", "specular": "GL_SPECULAR", "position": "GL_POSITION",
              "spot_direction": "GL_SPOT_DIRECTION", "spot_exponent": "GL_SPOT_EXPONENT",
              "spot_cutoff": "GL_SPOT_CUTOFF", "constant_attenuation": "GL_CONSTANT_ATTENUATION",
              "linear_attenuation": "GL_LINEAR_ATTENUATION", "quadratic_attenuation": "GL_QUADRATIC_ATTENUATION"}


@pytest.mark.parametrize("name", PROGRAMS)
def test_state_of_draws_matches_glretrace(name, captured, work):
    """The import's state machine against real GL's own state at the same call: glretrace -D
    replays the trace on Mesa and dumps every GL parameter. At the first, a middle and the last
    draw the frame makes directly (not from a display list compiled earlier): the modelview and
    projection, every light's parameters in eye space, the light model, the material (where
    colour material does not track it), shade model, facing, culling and the normal mode."""
    from gl_lighting.core.trace import dump, importer

    cap = captured(name)
    result = importer.import_frame(cap.trace)
    direct = [d for d in result.draws if not d.listed]
    assert direct, name
    picks = {direct[0].call_no: direct[0], direct[len(direct) // 2].call_no: direct[len(direct) // 2],
             direct[-1].call_no: direct[-1]}
    calls = dump.read_calls(cap.trace)
    at = {c.no: i for i, c in enumerate(calls)}
    for no, d in picks.items():
        # the state after the draw: after its glEnd (glGet fails between glBegin and glEnd)
        i = at[no]
        while calls[i].name == "glBegin" or (calls[at[no]].name == "glBegin" and calls[i].name != "glEnd"):
            i += 1
        gl = tc.gl_state(cap.trace, calls[i].no)
        where = f"{name} call {no}"
        assert np.allclose(np.array(gl["GL_MODELVIEW_MATRIX"]).reshape(4, 4).T, d.modelview, atol=1e-5), where
        assert np.allclose(np.array(gl["GL_PROJECTION_MATRIX"]).reshape(4, 4).T, d.projection, atol=1e-5), where
        st = d.state
        assert (gl["GL_LIGHTING"] == "GL_TRUE") == st["lighting"], where
        assert gl["GL_SHADE_MODEL"] == GL_ENUM[st["shade_model"]], where
        assert gl["GL_FRONT_FACE"] == GL_ENUM[st["front_face"]], where
        assert (gl["GL_CULL_FACE"] == "GL_TRUE") == (st["cull_face"] is not None), where
        if st["cull_face"]:
            assert gl["GL_CULL_FACE_MODE"] == GL_ENUM[st["cull_face"]], where
        assert (gl["GL_NORMALIZE"] == "GL_TRUE") == (st["normal_mode"] == "normalize"), where
        model = st["light_model"]
        assert np.allclose(gl["GL_LIGHT_MODEL_AMBIENT"], model["ambient"]), where
        assert (gl["GL_LIGHT_MODEL_TWO_SIDE"] == "GL_TRUE") == model["two_side"], where
        assert (gl["GL_LIGHT_MODEL_LOCAL_VIEWER"] == "GL_TRUE") == model["local_viewer"], where
        for i, light in st["lights"].items():
            if f"GL_LIGHT{i}" not in gl:
                continue
            for key, gl_key in LIGHT_KEYS.items():
                assert np.allclose(gl[f"GL_LIGHT{i}"][gl_key], light[key], atol=1e-5), (where, i, key)
        tracked = set()
        if st["color_material"]:
            cm = st["color_material"]
            faces = ("front", "back") if cm["face"] == "front_and_back" else (cm["face"],)
            chans = ("ambient", "diffuse") if cm["mode"] == "ambient_and_diffuse" else (cm["mode"],)
            tracked = {(f, c) for f in faces for c in chans}
        material = d.materials[-1]  # the material current at the draw's last vertex
        for face in ("front", "back"):
            for ch in ("ambient", "diffuse", "specular", "emission", "shininess"):
                if (face, ch) not in tracked:
                    assert np.allclose(gl[GL_ENUM[face]][f"GL_{ch.upper()}"], material[face][ch], atol=1e-5), \
                        (where, face, ch)
