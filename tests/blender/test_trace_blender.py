"""File ▸ Import ▸ GL Trace on real legacy programs, from the FACTORY startup file, looked at in the
same session: each tests/trace_programs/*.c built with gcc and freeglut, run on Mesa under Xvfb
and captured with apitrace (test_trace_programs' fixtures), its frame imported by the operator
into the user's file and rendered exactly in Cycles, and held against the frame real GL drew
(read back at the program's own SwapBuffers / glFlush): at most 1/255 after rounding to 8 bits
on the interior pixels, with the comparable-pixel rules of the headless trace tests
(trace_capture.compare_with_gl, over the reference of the scene file `import-trace` writes).

Bad input (a truncated trace, a program without GL, a frame past the end, an unreadable blob, a
frame drawn with shaders, apitrace missing) is a clear error and leaves bpy.data exactly as it
was; undo takes an import back."""
import subprocess

import numpy as np
import pytest

from blender_helpers import require_bpy

bpy = require_bpy()

import trace_capture as tc  # noqa: E402
from test_import_into_file import data_snapshot, id_state  # noqa: E402
from test_trace_import_errors import NO_GL, SHADER, _program  # noqa: E402
from test_trace_programs import PROGRAMS, captured, work  # noqa: E402,F401 (fixtures)
from gl_lighting.blender import stored_state  # noqa: E402
from gl_lighting.blender.scene_io import exact_render  # noqa: E402
from gl_lighting.core import compare, scene as sc  # noqa: E402

TOLERANCE_255 = 1.0
FACTORY = ["Camera", "Cube", "Light"]

@pytest.fixture(autouse=True)
def factory(addon):
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    assert sorted(o.name for o in bpy.data.objects) == FACTORY
    yield addon


def _user_file() -> dict:
    """The factory file's own IDs, as an import must leave them."""
    return {name: id_state(bpy.data.objects[name]) for name in FACTORY} | {
        "Material": id_state(bpy.data.materials["Material"]), "World": id_state(bpy.data.worlds["World"])}


def _summary(out: str) -> str:
    lines = [l for l in out.splitlines() if l.startswith("Info: frame ")]
    assert len(lines) == 1, out
    return lines[0][len("Info: "):]


def _cli_summary(trace, out) -> str:
    r = tc.import_trace(trace, out)
    assert r.returncode == 0, r.stderr
    return r.stdout.strip()


@pytest.mark.parametrize("name", PROGRAMS)
def test_trace_imported_in_blender_matches_the_frame_gl_drew(name, captured, work, capfd):
    cap = captured(name)
    user = _user_file()
    capfd.readouterr()
    assert bpy.ops.import_scene.gl_trace(filepath=str(cap.trace), set_camera=True, set_resolution=True) == \
        {"FINISHED"}
    summary = _summary(capfd.readouterr().out)
    assert _user_file() == user  # the user's Cube, Light, Camera, Material and World as they were
    assert sorted(o.name for o in bpy.data.collections["Collection"].objects if o.name in FACTORY) == FACTORY
    # the summary is the command's, into the collection instead of a file
    cli = _cli_summary(cap.trace, work / f"{name}.blender.json")
    head, tail = cli.split(" -> ")
    assert summary.startswith(head.split(" triangles")[0]) and summary.endswith(tail.split("; ", 1)[1])
    assert " -> collection 'Collection'; left out: nothing" in summary
    drawn = [o for o in bpy.data.objects if o.get(stored_state.GL_TAG) == "object"]
    assert len(drawn) == int(head.split(": ")[1].split(" draws")[0])

    bpy.data.objects["Cube"].hide_render = True  # the user's Cube sits where the program drew (and the camera)
    rendered = exact_render.render(bpy.context.scene)
    c = tc.compare_with_gl(sc.load(work / f"{name}.blender.json"), cap.image, rendered.rgba)
    missing = compare.interior_mask(c.ref.coverage) & ~(rendered.rgba[..., 3] > 0)
    print(f"{name} in Blender (Cycles) vs GL: max {c.stats.max_error_255:.3f}/255, mean "
          f"{c.stats.mean_error_255:.4f}/255 over {c.stats.pixels} pixels, {c.flat_ties} flat edge ties")
    assert c.stats.pixels > 2000
    assert c.coverage_mismatch == 0 and not missing.any()
    assert c.flat_ties <= 0.002 * c.stats.pixels
    assert c.stats.max_error_255 <= TOLERANCE_255 + 1e-9  # whole 8-bit steps, through /255 and *255


# --- bad input: a clear error, nothing written --------------------------------------------------

def _refused(trace, *words, **options):
    before = data_snapshot()
    with pytest.raises(RuntimeError) as e:
        bpy.ops.import_scene.gl_trace(filepath=str(trace), set_camera=True, set_resolution=True, set_world=True,
                                      light_model="FILE", **options)
    for w in words:
        assert w in str(e.value), str(e.value)
    assert data_snapshot() == before
    return str(e.value)


def test_a_truncated_trace(captured, work):
    data = captured("quad_splits").trace.read_bytes()
    cut = work / "cut.trace"
    cut.write_bytes(data[: len(data) * 2 // 3])
    _refused(cut, "cut.trace", "the trace is truncated")


def test_a_trace_of_a_program_without_gl(work):
    cap = _program(work, "nogl", NO_GL, libs=("-lGL",))
    _refused(cap.trace, "no GL calls in this trace (not a capture of a GL program?)")


def test_a_frame_past_the_end(captured):
    msg = _refused(captured("quad_splits").trace, "Frame 7: the trace has 1 frame (0 to 0)", frame=7)
    assert "--frame" not in msg  # the operator's own option name


def test_a_call_past_the_end(captured):
    trace = captured("quad_splits").trace
    numbers = [int(l.split()[0]) for l in subprocess.run(["apitrace", "dump", str(trace)], capture_output=True,
                                                          text=True).stdout.splitlines() if l.split(" ")[0].isdigit()]
    _refused(trace, f"Up to Call {numbers[-1] + 100}: the trace's calls are numbered {numbers[0]} to {numbers[-1]}",
             call=numbers[-1] + 100)


def test_an_unreadable_blob(captured, monkeypatch):
    """The blobs apitrace wrote are gone when the import reads them (as if its folder were
    emptied meanwhile): an error naming the call, nothing written."""
    from gl_lighting.core.trace import dump

    real = dump.Blobs.read

    def gone(self, call, blob, index=None):
        import shutil
        shutil.rmtree(self.dir, ignore_errors=True)
        return real(self, call, blob, index)

    monkeypatch.setattr(dump.Blobs, "read", gone)
    msg = _refused(captured("arrays_teapot").trace, "arrays_teapot.trace: call ", "cannot read its blob")
    assert "Pointer" in msg or "glDraw" in msg or "glInterleavedArrays" in msg


def test_a_frame_drawn_with_shaders(work):
    cap = _program(work, "shader", SHADER)
    dump = subprocess.run(["apitrace", "dump", "--grep=glUseProgram", str(cap.trace)], capture_output=True, text=True)
    use = int([l for l in dump.stdout.splitlines() if "glUseProgram" in l][0].split()[0])
    _refused(cap.trace, "shader.trace: ", f"draws with a shader program bound (glUseProgram at call {use})")


def test_apitrace_not_installed_says_what_to_install(captured, tmp_path, monkeypatch):
    trace = captured("quad_splits").trace
    monkeypatch.setenv("PATH", str(tmp_path))  # a PATH without apitrace
    _refused(trace, "apitrace is not installed (Debian/Ubuntu: apt-get install apitrace)")


def test_a_missing_file(work):
    _refused(work / "missing.trace", "missing.trace: no such file")


# --- options, collection, undo -------------------------------------------------------------------

def test_default_options_leave_the_users_camera_world_and_resolution(captured, capfd):
    """Into the active collection; the scene's camera, world and render size stay the user's."""
    coll = bpy.data.collections.new("Traced")
    bpy.data.collections["Collection"].children.link(coll)
    bpy.context.view_layer.active_layer_collection = \
        bpy.context.view_layer.layer_collection.children["Collection"].children["Traced"]
    user = _user_file()
    capfd.readouterr()
    assert bpy.ops.import_scene.gl_trace(filepath=str(captured("buffer_objects").trace)) == {"FINISHED"}
    out = capfd.readouterr().out
    scene = bpy.context.scene
    assert scene.camera.name == "Camera" and scene.world.name == "World"
    assert (scene.render.resolution_x, scene.render.resolution_y) == (1920, 1080)
    assert "kept the active camera 'Camera'" in out and "kept the world 'World'" in out
    assert _user_file() == user
    assert sorted(o.name for o in bpy.data.collections["Collection"].objects) == FACTORY
    new = sorted(o.name for o in coll.objects)
    assert "GL camera" in new and "GL_LIGHT0" in new and len(new) >= 4
    assert {o.name for o in bpy.context.selected_objects} >= {o.name for o in coll.objects if not o.parent}
    assert "-> collection 'Traced'" in _summary(out)


def test_frame_option_takes_that_frame(work):
    """animation.c (no readback) draws three frames; frame k's torus has the diffuse
    (0.2 + 0.3 k, 0.5, 0.8 - 0.3 k) by its source."""
    exe = tc.build(tc.PROGRAMS / "animation.c", work, readback=False)
    anim = work / "anim_blender"
    anim.mkdir(exist_ok=True)
    cap = tc.capture(exe, anim)
    assert bpy.ops.import_scene.gl_trace(filepath=str(cap.trace), frame=2) == {"FINISHED"}
    diffuse = {tuple(np.round(o.active_material["gl_front_diffuse"], 6)) for o in bpy.data.objects
               if o.get(stored_state.GL_TAG) == "object"}
    assert diffuse == {(0.8, 0.5, 0.2, 1.0)}


def test_call_option_takes_the_frame_up_to_that_call(captured, work, capfd):
    """Up to the call before quad_splits.c's third glBegin: the draws the command counts up to
    there (--call), fewer than the frame's nine, each one object."""
    trace = captured("quad_splits").trace
    dump = subprocess.run(["apitrace", "dump", "--grep=glBegin", str(trace)], capture_output=True, text=True)
    call = int([l for l in dump.stdout.splitlines() if "glBegin" in l][2].split()[0]) - 1
    r = tc.import_trace(trace, work / "upto.json", "--call", call)
    assert r.returncode == 0, r.stderr
    head = r.stdout.split(" -> ")[0]
    draws = int(head.split(": ")[1].split(" draws")[0])
    assert head.startswith(f"frame 0 (calls 2-{call}): ") and 0 < draws < 9
    capfd.readouterr()
    assert bpy.ops.import_scene.gl_trace(filepath=str(trace), call=call) == {"FINISHED"}
    assert _summary(capfd.readouterr().out).startswith(head + " -> collection 'Collection'")
    assert len([o for o in bpy.data.objects if o.get(stored_state.GL_TAG) == "object"]) == draws


def test_import_then_undo_and_redo(captured):
    trace = str(captured("buffer_objects").trace)
    bpy.ops.ed.undo_push(message="factory")
    before = data_snapshot()
    assert bpy.ops.import_scene.gl_trace("EXEC_DEFAULT", True, filepath=trace, set_camera=True) == {"FINISHED"}
    assert bpy.context.scene.camera.name == "GL camera"
    bpy.ops.ed.undo()
    assert data_snapshot() == before
    bpy.ops.ed.redo()
    assert bpy.context.scene.camera.name == "GL camera" and "GL_LIGHT0" in bpy.context.scene.objects


def test_menu_entry_and_file_handler():
    from gl_lighting.blender.editing import trace_operators

    assert all(cls.is_registered for cls in trace_operators.classes)
    assert {"REGISTER", "UNDO"} <= trace_operators.GL_LIGHTING_OT_import_trace.bl_options
    fh = bpy.types.GL_LIGHTING_FH_trace
    assert fh.bl_import_operator == "import_scene.gl_trace" and fh.bl_file_extensions == ".trace"
    screen = bpy.data.screens["Layout"]
    takes = {}
    for area in screen.areas:
        with bpy.context.temp_override(screen=screen, area=area):
            takes[area.type] = fh.poll_drop(bpy.context)
    assert takes["VIEW_3D"] and takes["OUTLINER"] and not takes["PROPERTIES"]
    assert trace_operators._menu_import in bpy.types.TOPBAR_MT_file_import.draw._draw_funcs


# --- culling by winding, whatever the normals ---------------------------------------------------

@pytest.mark.parametrize("cull, drawn", [("back", True), ("front", False)])
def test_culling_follows_the_winding_not_the_normals(cull, drawn):
    """GL 2.1 §2.14.1: a polygon's facing is the sign of its window-space area, whatever its
    normals. A quad counter-clockwise on screen (front under GL_CCW) whose normals point away
    from the viewer (as a GL_CW teapot's do against its winding) survives GL_BACK culling and
    goes under GL_FRONT culling."""
    from gl_lighting.blender.scene_io import importer

    quad = {"inline": {"positions": [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]],
                       "normals": [[0, 0, -1]] * 4, "triangles": [[0, 1, 2], [0, 2, 3]]}}
    s = sc.scene_from_dict({"format": "gl-lighting-scene", "version": 2, "viewport": [32, 32],
                            "projection": {"frustum": [-0.5, 0.5, -0.5, 0.5, 1.0, 10.0]},
                            "view": [{"translate": [0, 0, -4]}], "cull_face": cull,
                            "lights": [{"index": 0, "position": [0, 0, 1, 0]}],
                            "objects": [{"name": "quad", "mesh": quad}]})
    importer.build_scene(s)
    bpy.data.objects["Cube"].hide_render = True
    covered = exact_render.render(bpy.context.scene).rgba[..., 3] > 0
    assert covered[16, 16] == drawn and covered.sum() == (32 * 32 * 0.25 if drawn else 0)
