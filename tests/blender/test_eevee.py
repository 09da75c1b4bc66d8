"""EEVEE as the second engine: visual parity with the reference within 1/255.

EEVEE has no GPU here: the bpy wheel renders it through EGL on Mesa llvmpipe. Where no EGL
display can be created, Blender does not raise but aborts the whole process, so whether EEVEE
starts is found out first in a child process (a 4×4 render); when it cannot, this module is
skipped with that process's error (GL_LIGHTING_REQUIRE_EEVEE=1 turns the skip into a failure).

What is asserted, and measured (Blender 5.0.1, llvmpipe):
- the single TAA sample sits exactly on the pixel centre (calibrate: 0 within 4e-6 px), so
  render() applies no shift for EEVEE;
- EEVEE's film stores half floats and rounds towards zero: every error is <= 0 and below one
  half-float ulp (2^-11 relative in [0.5, 1): 0.125/255 at most, measured 0.126);
- the presets (per pixel, smooth and flat) and the hardest exactness cases (per pixel and
  smooth) stay within 0.2/255 (tolerance 1/255), and so does the uber build.
Kept small, because EEVEE compiles every material on this CPU: ~25 s warm, ~40 s with a cold
shader cache.
"""
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from blender_helpers import build_and_render, require_bpy, scene_dict

bpy = require_bpy()

from test_exactness import CASES  # noqa: E402

from gl_lighting import checker  # noqa: E402
from gl_lighting.blender.nodegen import compiler, pixel_variants
from gl_lighting.blender.scene_io import exact_render, importer  # noqa: E402
from gl_lighting.core import compare, render, scene as sc  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
PRESETS = ROOT / "presets" / "scenes"
SPHERE = PRESETS / "redbook-5-2-sphere.json"
HALF = 0.2  # /255: a little more than one half-float ulp below 1 (0.1245/255)

_PROBE = textwrap.dedent("""
    import os, sys, tempfile
    import bpy
    s = bpy.context.scene
    s.render.engine = "BLENDER_EEVEE" if bpy.app.version >= (5, 0, 0) else "BLENDER_EEVEE_NEXT"
    s.eevee.taa_render_samples = 1
    s.render.resolution_x = s.render.resolution_y = 4
    s.render.image_settings.file_format = "OPEN_EXR"
    fd, path = tempfile.mkstemp(suffix=".exr"); os.close(fd)
    s.render.filepath = path
    bpy.ops.render.render(write_still=True)
    ok = os.path.getsize(path) > 0
    os.remove(path)
    sys.exit(0 if ok else 3)
""")


def _eevee_starts() -> tuple[bool, str]:
    ok, detail = exact_render.egl_status()
    if not ok:
        return False, detail
    p = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True, timeout=300)
    if p.returncode != 0:
        tail = " | ".join((p.stdout + p.stderr).strip().splitlines()[-4:])
        return False, f"a 4x4 EEVEE render in a child process exited {p.returncode}: {tail}"
    return True, detail


_OK, _DETAIL = _eevee_starts()
if not _OK:
    if os.environ.get("GL_LIGHTING_REQUIRE_EEVEE") == "1":
        pytest.fail(f"EEVEE is required here (GL_LIGHTING_REQUIRE_EEVEE=1) but cannot start: {_DETAIL}",
                    pytrace=False)
    pytest.skip(f"EEVEE cannot start on this machine: {_DETAIL}", allow_module_level=True)


def test_eevee_settings_are_the_exact_ones():
    scene = bpy.context.scene
    exact_render.configure(scene, "eevee")
    e, r = scene.eevee, scene.render
    assert r.engine == exact_render.ENGINES["eevee"] and e.taa_render_samples == 1
    assert not (e.use_raytracing or e.use_fast_gi or e.use_shadows or e.use_volumetric_shadows or e.use_overscan)
    assert not r.use_motion_blur and not r.use_compositing and r.film_transparent
    s = r.image_settings
    assert (s.file_format, s.color_depth, s.exr_codec) == ("OPEN_EXR", "32", "ZIP")
    assert scene.view_settings.view_transform == "Raw"
    exact_render.configure(scene, "cycles")  # and back: the engines do not leak into each other
    assert r.engine == "CYCLES" and scene.cycles.samples == 1


def test_eevee_samples_pixel_centres():
    """Measured, not assumed: what render() relies on when it leaves EEVEE's camera alone."""
    ox, oy = exact_render.calibrate("eevee")
    assert abs(ox) < 1e-4 and abs(oy) < 1e-4, (ox, oy)  # measured 0.0 (Cycles: 4.88e-4)
    assert "eevee" in exact_render.SAMPLES_CENTRED and exact_render.sample_offset("eevee") == (0.0, 0.0)


@pytest.mark.parametrize("method", ["pixel", "smooth", "flat"])
@pytest.mark.parametrize("stem", ["redbook-5-2-sphere", "redbook-5-3-spotlight", "redbook-5-7-headlight-side"])
def test_preset_within_tolerance(stem, method, tmp_path):
    path = PRESETS / f"{stem}.json"
    w, h = json.loads(path.read_text()).get("viewport", [256, 256])
    size = (64, round(64 * h / w))
    result = checker.check(path, tmp_path, engine="eevee", method=method, size=size, reset=False)
    o = result.report["overall"]
    assert result.ok and result.report["tolerance_255"] == checker.TOLERANCE_255["eevee"] == 1.0, result.summary()
    assert o["max_error_255"] <= HALF, result.summary()
    assert o["pixels"] > 0.1 * size[0] * size[1] and result.report["coverage"]["differ"] <= 2


def test_half_float_truncation():
    """EEVEE is not the exact oracle: its film rounds to half floats, towards zero."""
    built, blender, ref, mask, _ = build_and_render(scene_dict(), size=(48, 48))
    cycles = blender.rgba
    eevee = exact_render.render(built.scene, engine="eevee").rgba
    assert np.array_equal(cycles[..., 3] > 0, eevee[..., 3] > 0)  # same coverage, same pixel centres
    d = (eevee[..., :3].astype(np.float64) - ref.rgba[..., :3])[mask]
    assert d.max() * 255 < 1e-3 and d.min() * 255 < -0.02  # never above; visibly below somewhere
    assert np.all(np.abs(d) <= 2.0 ** -10 * np.maximum(ref.rgba[..., :3][mask], 2.0 ** -14) + 1e-6)
    halves = eevee[..., :3][mask].astype(np.float16).astype(np.float32)
    assert np.array_equal(halves, eevee[..., :3][mask])  # the EXR holds half-float values


@pytest.mark.parametrize("method", ["pixel", "smooth"])
@pytest.mark.parametrize("name", ["two-side-mirrored", "ortho-behind-eye-local-viewer", "normalize-shear"])
def test_hard_cases_within_half_float(name, method):
    built, _, ref, mask, _ = build_and_render(scene_dict(**CASES[name]), method=method)
    img = exact_render.render(built.scene, engine="eevee").rgba
    stats = compare.compare(img, ref.rgba, mask)
    assert stats.pixels > 300 and stats.max_error_255 <= HALF, stats


def test_uber_build_in_eevee():
    s = sc.scene_from_dict(scene_dict(light_model={"local_viewer": True, "two_side": True,
                                                   "color_control": "separate_specular"}))
    s.viewport = (48, 48)
    built = importer.build_scene(s, compile=False, method="pixel")
    compiler.compile_scene(built.scene, build="uber")
    img = exact_render.render(built.scene, engine="eevee").rgba
    ref = render.render(s, "pixel")
    mask = compare.interior_mask(ref.coverage & (img[..., 3] > 0))
    assert compare.compare(img, ref.rgba, mask).max_error_255 <= HALF


def test_cli_check_with_eevee(tmp_path):
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, "-m", "gl_lighting", "check", str(SPHERE), "--engine", "eevee", "--method",
                        "pixel", "--size", "48x48", "--out", str(out)], capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    line = p.stdout.strip().splitlines()[-1]
    assert line.startswith("ok   redbook-5-2-sphere.json eevee pixel (per-pixel: a deviation from GL) 48x48: max ") and "(tolerance 1.0)" in line
    report = json.loads((out / "report.json").read_text())
    assert report["engine"] == "eevee" and report["overall"]["max_error_255"] <= HALF


def test_missing_egl_is_a_clear_error_not_an_abort(tmp_path):
    """Without EGL, Blender would abort in the render; the checker refuses first (exit 2)."""
    env = dict(os.environ, __EGL_VENDOR_LIBRARY_FILENAMES=str(tmp_path / "no-such-vendor.json"))
    p = subprocess.run([sys.executable, "-m", "gl_lighting", "check", str(SPHERE), "--engine", "eevee", "--method",
                        "pixel", "--size", "16x16", "--out", str(tmp_path / "o")], capture_output=True, text=True,
                       env=env, cwd=tmp_path)
    if p.returncode == 0:
        pytest.skip("this EGL does not use glvnd's vendor files, so EGL cannot be hidden from it here")
    assert p.returncode == 2 and "EEVEE needs an OpenGL context through EGL" in p.stderr, p.stderr


def test_eevee_png_from_the_factory_file_shows_gl_values(tmp_path):
    """EEVEE, the engine of Material Preview, through the exact settings (Raw view): Blender's
    own 8-bit PNG equals the reference PNG of the exported scene within 1/255, starting from
    the factory file (AgX, dither 1); Standard would sRGB-encode it."""
    Image = pytest.importorskip("PIL.Image", reason="Pillow reads the PNGs Blender writes")
    from gl_lighting.blender.scene_io import exporter
    from gl_lighting.core import imageio

    bpy.ops.wm.read_homefile(use_factory_startup=True)
    scene = bpy.context.scene
    importer.build_scene(sc.scene_from_dict(scene_dict(viewport=[64, 48])), scene)
    bpy.data.objects["Cube"].hide_render = True  # no GL object: not in the exported scene
    exact_render.configure(scene, "eevee", output="PNG")
    assert scene.view_settings.view_transform == "Raw" and scene.render.dither_intensity == 0
    exported = exporter.export_scene(scene).scene
    imageio.write_png(tmp_path / "ref.png", render.render(exported, exported.shade_model).rgba)
    ref = np.asarray(Image.open(tmp_path / "ref.png").convert("RGBA")).astype(int)
    for view, check in (("Raw", lambda d: d.max() <= 1), ("Standard", lambda d: d.max() > 20)):
        scene.view_settings.view_transform = view
        scene.render.filepath = str(tmp_path / f"{view}.png")
        with exact_render._quiet():
            bpy.ops.render.render(write_still=True)
        got = np.asarray(Image.open(tmp_path / f"{view}.png").convert("RGBA")).astype(int)
        covered = (got[..., 3] == 255) & (ref[..., 3] == 255)
        d = np.abs(got[..., :3] - ref[..., :3])[covered]
        assert covered.sum() > 500 and check(d), (view, d.max(), d.mean())


@pytest.mark.parametrize("seed", [0, 3, 6])
def test_per_draw_scenes_with_placements_and_vertex_materials_in_eevee(seed):
    """Random per-draw scenes with every override Blender builds (lights re-specified between
    draws, lights only some draws have, glMaterial per vertex): EEVEE within 1/255."""
    sys.path.insert(0, str(Path(__file__).parent))
    from per_draw_supported import full_per_draw_scene

    s = sc.scene_from_dict(full_per_draw_scene(seed))
    importer.build_scene(s)
    img = exact_render.render(bpy.context.scene, engine="eevee").rgba
    ref = render.render(s, None)
    mask = compare.interior_mask(ref.coverage & (img[..., 3] > 0)) & render.comparable(ref, img[..., 3] > 0, None)
    stats = compare.compare(img, ref.rgba, mask)
    assert stats.pixels > 50 and stats.max_error_255 <= 1.0, (seed, stats)


@pytest.mark.parametrize("seed", [4, 13, 16])
def test_per_draw_scenes_lit_per_pixel_in_eevee(seed):
    """Per pixel, a material of several draw states selects its group by the object's
    gl_pixel_state, and a culled face is a Transparent BSDF (test_pixel_draw_states.py): these
    seeds share materials across states and cull faces in view. EEVEE within 1/255."""
    sys.path.insert(0, str(Path(__file__).parent))
    from per_draw_supported import full_per_draw_scene

    s = sc.scene_from_dict(full_per_draw_scene(seed))
    importer.build_scene(s, method="pixel")
    assert any(pixel_variants.VARIANTS_PROP in m for m in bpy.data.materials)
    img = exact_render.render(bpy.context.scene, engine="eevee").rgba
    ref = render.render(s, "pixel")
    covered = img[..., 3] > 0
    assert not (covered & compare.interior_mask(~ref.coverage)).any()  # culled: nothing there, as in GL
    mask = render.comparable(ref, covered, "pixel")
    stats = compare.compare(img, ref.rgba, mask)
    assert stats.pixels > 50 and stats.max_error_255 <= 1.0, (seed, stats)
