"""check --frames: an animated .blend made from the factory startup file, checked at several
frames, each against the reference of that frame; one task, summary row, JUnit case and
--resume key per frame; a scene file among the inputs is checked once (one GL frame).

The animation: the factory 'Light' made GL_LIGHT0, directional, its diffuse keyed blue (frame 1)
to red (frame 11) and its rotation keyed 0 to 60 degrees about X, both linear; the factory Cube
with Apply and GL's material values set by hand (ambient 0.2, diffuse 0.8, no specular). Expected
colours are GL's equation (§2.14.1) by hand for the Cube's flat faces:
    c = a_cs·a_m + max(n·L, 0) d_cl·d_m,   a_cs·a_m = 0.2·0.2 = 0.04,
L = the light's +Z axis, R_x(θ)·(0, 0, 1) = (0, -sin θ, cos θ), at frame f θ = 6(f - 1) degrees.
"""
import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from blender_helpers import require_bpy
from report_schema import strict_load

bpy = require_bpy()

from gl_lighting import cli  # noqa: E402
from gl_lighting.blender.editing import animation  # noqa: E402
from gl_lighting.blender.scene_io import exact_render  # noqa: E402
from gl_lighting.core import render, scene as sc  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SPHERE = ROOT / "presets" / "scenes" / "redbook-5-2-sphere.json"
SIZE = (96, 54)  # the factory camera's 16:9


def hand(frame):
    """(light diffuse, L, top face +Z, front face -Y) at `frame`, by hand."""
    t = min(max((frame - 1) / 10.0, 0.0), 1.0)  # linear keys at 1 and 11, constant outside
    diffuse = np.array([t, 0.0, 1.0 - t])
    theta = math.radians(60.0 * t)
    light = np.array([0.0, -math.sin(theta), math.cos(theta)])
    face = {n: 0.04 + max(float(np.dot(np.array(v), light)), 0.0) * 0.8 * diffuse
            for n, v in (("top", (0, 0, 1)), ("front", (0, -1, 0)))}
    return diffuse, light, face


def animated_blend(path: Path) -> None:
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    scene, cube, light = bpy.context.scene, bpy.data.objects["Cube"], bpy.data.objects["Light"]
    assert cube.active_material.name == "Material" and scene.camera.name == "Camera"
    for o in scene.objects:
        o.select_set(o is cube)
    bpy.context.view_layer.objects.active = cube
    bpy.ops.gl_lighting.apply(scope="SELECTED")
    m = cube.active_material.gl_material
    m.front_ambient, m.front_diffuse = (0.2, 0.2, 0.2, 1.0), (0.8, 0.8, 0.8, 1.0)
    m.front_specular, m.front_emission = (0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0)
    bpy.context.view_layer.objects.active = light
    bpy.ops.gl_lighting.light_make()
    g = light.gl_light
    assert g.index == 0
    g.light_type, g.specular = "DIRECTIONAL", (0.0, 0.0, 0.0, 1.0)
    for frame, rgb, angle in ((1, (0, 0, 1), 0.0), (11, (1, 0, 0), 60.0)):
        g.diffuse = (*rgb, 1.0)
        light.keyframe_insert("gl_light.diffuse", frame=frame)  # hover + I on the panel's field
        light.rotation_euler = (math.radians(angle), 0.0, 0.0)
        light.keyframe_insert("rotation_euler", frame=frame)
    for fc in animation.fcurves(light):
        for k in fc.keyframe_points:
            k.interpolation = "LINEAR"
    scene.render.resolution_x, scene.render.resolution_y = 1920, 1080
    scene.frame_set(1)  # saved at frame 1: a check without --frames sees frame 1
    bpy.ops.wm.save_as_mainfile(filepath=str(path))


def pixel(image, scene, point):
    """The image's pixel under the world-space `point`, seen by the scene's camera (row 0 = top)."""
    from bpy_extras.object_utils import world_to_camera_view
    from mathutils import Vector

    v = world_to_camera_view(scene, scene.camera, Vector(point))
    h, w = image.shape[:2]
    return image[int((1.0 - v.y) * h), int(v.x * w)]


def test_animated_blend_checked_per_frame(tmp_path, addon, capsys):
    blend = tmp_path / "anim.blend"
    animated_blend(blend)
    # in the session that made it, before any check: the top face at frames 1 and 11 by hand
    scene = bpy.context.scene
    for frame in (1, 11):
        scene.frame_set(frame)
        scene.render.resolution_x, scene.render.resolution_y = SIZE
        got = exact_render.render(scene).rgba
        np.testing.assert_allclose(pixel(got, scene, (0, 0, 1))[:3], hand(frame)[2]["top"], atol=1e-4)

    out, junit = tmp_path / "out", tmp_path / "junit.xml"
    args = ["check", str(blend), str(SPHERE), "--frames", "1,6,11", "--method", "smooth", "--size",
            f"{SIZE[0]}x{SIZE[1]}", "--out", str(out), "--junit", str(junit)]
    rc = cli.main(args)
    captured = capsys.readouterr()
    assert rc == 0, captured
    assert "note: " in captured.err and "redbook-5-2-sphere.json: a scene file is one GL frame" in captured.err
    lines = captured.out.strip().splitlines()  # Blender's operator reports too (Apply, Save As)
    assert lines[-1] == "4 within tolerance, 0 beyond, 0 could not run"
    assert [line.split()[1:5] for line in lines if line.startswith("[")] == [
        ["ok", "anim.blend", "frame", "1"], ["ok", "anim.blend", "frame", "6"],
        ["ok", "anim.blend", "frame", "11"], ["ok", "redbook-5-2-sphere.json", "cycles", "smooth"]]

    keys = set()
    for frame in (1, 6, 11):
        rdir = out / "anim" / f"frame-{frame:04d}"
        report = strict_load(rdir / "report.json")
        assert report["frame"] == frame == report["task"]["frame"] and report["blend_file"]["frame"] == frame
        assert report["ok"] and report["blend_file"]["ok"] and report["overall"]["pixels"] > 500
        keys.add(report["task"]["key"])
        # the reference of that frame: the scene exported at it carries that frame's values
        diffuse, _, face = hand(frame)
        s = sc.load(rdir / "scene.json")
        (sl,) = s.lights
        np.testing.assert_allclose(sl.light.diffuse[:3], diffuse, atol=1e-6)
        assert sl.light.position[3] == 0.0
        # that frame's reference and its Blender renders (the fresh import, the .blend itself), by hand
        cam_scene = _camera_scene(blend)
        images = {"reference": render.render(s, "smooth").rgba,
                  "blender": exact_render.read_exr(str(rdir / "blender.exr")),
                  "blend_file": exact_render.read_exr(str(rdir / "blend_file.exr"))}
        for name, point in (("top", (0, 0, 1)), ("front", (0, -1, 0))):
            for which, img in images.items():
                np.testing.assert_allclose(pixel(img, cam_scene, point)[:3], face[name], atol=1e-4,
                                           err_msg=f"frame {frame} {name} {which}")
    assert len(keys) == 3  # a key per frame

    summary = strict_load(out / "summary.json")
    assert [(Path(r["task"]["input"]).name, r["task"]["frame"], r["status"]) for r in summary["tasks"]] == [
        ("anim.blend", 1, "ok"), ("anim.blend", 6, "ok"), ("anim.blend", 11, "ok"),
        ("redbook-5-2-sphere.json", None, "ok")]
    cases = ET.parse(junit).getroot().find("testsuite").findall("testcase")
    assert [(Path(c.get("classname")).name, c.get("name")) for c in cases] == [
        ("anim.blend", "smooth cycles frame 1"), ("anim.blend", "smooth cycles frame 6"),
        ("anim.blend", "smooth cycles frame 11"), ("redbook-5-2-sphere.json", "smooth cycles")]

    # --resume with one more frame: the three frames and the scene file are taken over, frame 16 runs
    rc = cli.main([*args[:4], "1,6,11,16", *args[5:], "--resume", str(out)])
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("[")]
    assert rc == 0 and len(lines) == 5 and sum(line.endswith("(resumed)") for line in lines) == 4
    assert [line for line in lines if "frame 16" in line and not line.endswith("(resumed)")]
    img = exact_render.read_exr(str(out / "anim" / "frame-0016" / "blender.exr"))
    np.testing.assert_allclose(pixel(img, _camera_scene(blend), (0, -1, 0))[:3], hand(16)[2]["front"], atol=1e-4)


def _camera_scene(blend):
    """The saved file's scene at the checked size, for projecting points to pixels (the camera
    is not animated, so any frame will do)."""
    bpy.ops.wm.open_mainfile(filepath=str(blend), load_ui=False, use_scripts=False)
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y = SIZE
    return scene


def test_without_frames_a_blend_is_checked_at_its_saved_frame(tmp_path, addon, capsys):
    blend = tmp_path / "anim.blend"
    animated_blend(blend)
    out = tmp_path / "out"
    assert cli.main(["check", str(blend), "--size", f"{SIZE[0]}x{SIZE[1]}", "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert "frame" not in report and report["blend_file"]["frame"] == 1
    assert sc.load(out / "scene.json").lights[0].light.diffuse[:3] == (0.0, 0.0, 1.0)


@pytest.mark.parametrize("text, message", [
    ("5-1", "'5-1' runs backwards"), ("1-", "'1-' is not a frame or a range"), ("-3", "'-3' is not a frame"),
    ("a", "'a' is not a frame"), ("1,,2", "'' is not a frame"), ("2000000", "2000000 is past Blender's last frame"),
    ("0-200000", "more than 100000 frames")])
def test_bad_frames_are_refused_before_anything_runs(tmp_path, capsys, text, message):
    out = tmp_path / "o"
    assert cli.main(["check", str(SPHERE), "--frames", text, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: --frames = {text!r}: ") and message in err
    assert not out.exists()


def test_frames_on_two_workers_match_the_serial_run(tmp_path, addon, capsys):
    pytest.importorskip("distributed", reason="--jobs needs dask.distributed (the 'dask' extra)")
    import subprocess
    import sys

    blend = tmp_path / "anim.blend"
    animated_blend(blend)
    common = [str(blend), "--frames", "1-11", "--size", f"{SIZE[0]}x{SIZE[1]}"]
    assert cli.main(["check", *common, "--out", str(tmp_path / "serial")]) == 0
    p = subprocess.run([sys.executable, "-m", "gl_lighting", "check", *common, "--jobs", "2", "--out",
                        str(tmp_path / "jobs")], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr

    def figures(out):
        rows = strict_load(out / "summary.json")["tasks"]
        return [(r["task"]["frame"], r["status"], r["max_error_255"], r["pixels"]) for r in rows]

    serial, jobs = figures(tmp_path / "serial"), figures(tmp_path / "jobs")
    assert [f[0] for f in jobs] == list(range(1, 12)) and jobs == serial
    assert len({r["worker"] for r in strict_load(tmp_path / "jobs" / "summary.json")["tasks"]}) == 2
    scene = _camera_scene(blend)
    for frame in (1, 4, 11):
        img = exact_render.read_exr(str(tmp_path / "jobs" / f"frame-{frame:04d}" / "blender.exr"))
        np.testing.assert_allclose(pixel(img, scene, (0, -1, 0))[:3], hand(frame)[2]["front"], atol=1e-4)
