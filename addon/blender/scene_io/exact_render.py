"""Exact renders: Cycles on the CPU, one sample at each pixel centre, 32-bit float EXR, read back
as a float32 H×W×4 array with row 0 at the top (the reference's layout).

Settings and why (shared/research/blender-anchors.md §3.7): 1 spp without adaptive sampling or
denoising puts one camera ray through each pixel, near its centre: measured, Cycles 5.0's first
sample lands 1/2048 pixel right of and above the centre (4.88e-4 px, whatever the resolution,
pattern or box width), which costs up to 0.2/255 on steep gradients. render() measures that
offset once per process (calibrate(): a 16×16 render of a plane emitting its own position) and
shifts the camera by the opposite amount while it renders, which brings the sample onto the
pixel centre within ~1e-6 px (errors then ~0.002/255);
an Emission shader of strength 1 seen by a camera ray returns its colour exactly; EXR stores
scene-linear floats whatever the view transform; the Raw view transform, look None, dither 0
(colour_management.py) make an 8-bit PNG and the viewport show GL's values too;
film_transparent makes alpha the coverage. exact_settings() lists every setting with its label,
configure() applies them and returns what changed (Set Up Exact Render keeps those old values
on the scene, scene_io/settings_backup.py, for Restore Previous Render Settings).

EEVEE (engine="eevee", Blender's BLENDER_EEVEE) is the second engine, for visual parity: one
TAA sample (taa_render_samples = 1), no ray tracing (the 5.0 name for screen-space
reflections/refraction), no fast GI (what replaced ambient occlusion), no shadows, no volumetric
shadows, no motion blur, no depth of field, no overscan; bloom no longer exists as an EEVEE
setting in 5.0 (it is a compositor Glare node, and compositing is off). Older names
(use_bloom, use_gtao, use_ssr, ...) are switched off too where a Blender has them. EEVEE's film
stores HALF floats, rounded towards zero (relative error < 2^-10, at most 0.125/255 below 1;
0.123 -> 0.1229858), and clamps negative values to 0, so its parity tolerance is 1/255.
Measured with calibrate(): its single sample lands exactly on the pixel centre (offset 0
within 4e-6 px), so render() applies no shift for EEVEE (SAMPLES_CENTRED;
tests/blender/test_eevee.py measures it again).
"""
from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile
import time
from dataclasses import dataclass

import bpy
import numpy as np

from .. import stored_state
from ...core import parallel
from ..nodegen import group_cache
from . import colour_management, settings_backup

# EEVEE Next was "BLENDER_EEVEE_NEXT" from 4.2 to 4.5 and became "BLENDER_EEVEE" in 5.0
ENGINES = {"cycles": "CYCLES", "eevee": "BLENDER_EEVEE" if bpy.app.version >= (5, 0, 0) else "BLENDER_EEVEE_NEXT"}
# engines whose single sample was measured to sit exactly on the pixel centre: no calibration
# render and no camera shift (calibrate("eevee") measured (0, 0) within 4e-6 px, Blender 5.0.1)
SAMPLES_CENTRED = {"eevee"}


class RenderError(RuntimeError):
    pass


_EGL: dict = {}


def egl_status() -> tuple[bool, str]:
    """(usable, detail): can an EGL display be initialized here (Mesa surfaceless, an EGL
    device, or the default display)? Blender without a GPU renders EEVEE through EGL (Mesa
    llvmpipe on a CPU); when EGL is missing it does not raise but ABORTS the process (epoxy:
    "Couldn't find current GLX or EGL context"), so EEVEE renders are refused up front instead.
    Checked once per process with ctypes; the display is left initialized (Blender may share it)."""
    if _EGL:
        return _EGL["ok"], _EGL["detail"]
    import ctypes
    import ctypes.util

    ok, detail = False, ""
    try:
        lib = ctypes.CDLL(ctypes.util.find_library("EGL") or "libEGL.so.1")
        lib.eglInitialize.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_int)]
        lib.eglQueryString.restype = ctypes.c_char_p
        lib.eglQueryString.argtypes = [ctypes.c_void_p, ctypes.c_int]
        lib.eglGetError.restype = ctypes.c_int
        tried = []
        displays = []
        if hasattr(lib, "eglGetPlatformDisplay"):
            lib.eglGetPlatformDisplay.restype = ctypes.c_void_p
            lib.eglGetPlatformDisplay.argtypes = [ctypes.c_uint, ctypes.c_void_p, ctypes.c_void_p]
            displays += [("Mesa surfaceless", lambda: lib.eglGetPlatformDisplay(0x31DD, None, None)),
                         ("EGL device", lambda: lib.eglGetPlatformDisplay(0x313F, None, None))]
        lib.eglGetDisplay.restype = ctypes.c_void_p
        lib.eglGetDisplay.argtypes = [ctypes.c_void_p]
        displays.append(("default display", lambda: lib.eglGetDisplay(None)))
        for name, get in displays:
            d = get()
            major, minor = ctypes.c_int(), ctypes.c_int()
            if d and lib.eglInitialize(d, ctypes.byref(major), ctypes.byref(minor)):
                vendor = (lib.eglQueryString(d, 0x3053) or b"?").decode(errors="replace")  # EGL_VENDOR
                ok, detail = True, f"EGL {major.value}.{minor.value} ({name}, {vendor})"
                break
            tried.append(f"{name}: EGL error {lib.eglGetError():#x}")
        if not ok:
            detail = "no EGL display could be initialized (" + "; ".join(tried) + ")"
    except (OSError, AttributeError) as e:
        detail = f"libEGL could not be loaded ({e})"
    _EGL.update(ok=ok, detail=detail)
    return ok, detail


def require_engine(engine: str) -> None:
    """RenderError unless `engine` is known and can start here (EEVEE needs EGL, see egl_status)."""
    if engine not in ENGINES:
        raise RenderError(f"--engine {engine}: not supported (supported: {', '.join(ENGINES)})")
    if engine == "eevee":
        ok, detail = egl_status()
        if not ok:
            raise RenderError(f"--engine eevee: EEVEE needs an OpenGL context through EGL and {detail}; "
                              "install Mesa's EGL (e.g. libegl-mesa0) or use --engine cycles")


OUTPUTS = ("EXR", "PNG")

_CYCLES = (
    ("cycles.device", "CPU", "Device"),
    ("cycles.samples", 1, "Render Samples"),
    ("cycles.use_adaptive_sampling", False, "Adaptive Sampling"),
    ("cycles.use_denoising", False, "Denoise"),
    ("cycles.pixel_filter_type", "BOX", "Pixel Filter"),
    ("cycles.seed", 0, "Seed"),
    ("cycles.use_animated_seed", False, "Animated Seed"),
    ("cycles.max_bounces", 0, "Max Bounces"),
    ("cycles.sample_clamp_direct", 0.0, "Clamp Direct"),
    ("cycles.sample_clamp_indirect", 0.0, "Clamp Indirect"),
    ("cycles.film_exposure", 1.0, "Film Exposure"),
)
# one TAA sample per pixel, at its centre (no jitter on the first sample); 5.0 names: ray
# tracing = screen-space reflections/refraction, fast GI = the horizon scan that replaced ambient
# occlusion; clamps 0 = off; then the same switches before 4.2 (EEVEE Legacy), where a Blender
# still has them (settings a Blender lacks are skipped)
_EEVEE = (("eevee.taa_render_samples", 1, "Render Samples"),) + tuple(
    (f"eevee.{name}", value, label) for name, value, label in (
        ("use_raytracing", False, "Ray Tracing"), ("use_fast_gi", False, "Fast GI"),
        ("use_shadows", False, "Shadows"), ("use_volumetric_shadows", False, "Volumetric Shadows"),
        ("use_overscan", False, "Overscan"), ("use_bokeh_jittered", False, "Jitter Camera"),
        ("use_shadow_jitter_viewport", False, "Jittered Shadows (Viewport)"),
        ("clamp_surface_direct", 0.0, "Clamp Surface Direct"),
        ("clamp_surface_indirect", 0.0, "Clamp Surface Indirect"),
        ("use_bloom", False, "Bloom"), ("use_gtao", False, "Ambient Occlusion"),
        ("use_ssr", False, "Screen Space Reflections"), ("use_ssr_refraction", False, "Refraction"),
        ("use_motion_blur", False, "Motion Blur (EEVEE)"), ("use_volumetric_lights", False, "Volumetric Lighting"),
        ("use_soft_shadows", False, "Soft Shadows")))
_FILM = (
    ("render.filter_size", 0.01, "Filter Size"),  # Cycles' box width; EEVEE's film filter radius
    ("render.film_transparent", True, "Transparent Film"),
    ("render.use_compositing", False, "Compositing"),
    ("render.use_sequencer", False, "Sequencer"),
    ("render.use_motion_blur", False, "Motion Blur"),
    ("render.resolution_percentage", 100, "Resolution %"),
    ("render.image_settings.media_type", "IMAGE", "Media Type"),  # 5.0: before the file format
) + colour_management.ALWAYS
_FILES = {
    "EXR": (("render.image_settings.file_format", "OPEN_EXR", "File Format"),
            ("render.image_settings.color_depth", "32", "Color Depth"),
            ("render.image_settings.exr_codec", "ZIP", "EXR Codec"),  # lossless
            ("render.image_settings.color_mode", "RGBA", "Color Mode")),
    "PNG": (("render.image_settings.file_format", "PNG", "File Format"),
            ("render.image_settings.color_depth", "8", "Color Depth"),
            ("render.image_settings.color_mode", "RGBA", "Color Mode")),
}


def exact_settings(engine: str = "cycles", keep_color_management: bool = False,
                   output: str = "EXR") -> tuple:
    """(path from the scene, value, label) of every setting an exact render needs, in the order
    they are applied. The colour management is colour_management.PASSTHROUGH (Raw) unless the
    user keeps theirs: EXR stores scene-linear values whatever the view, but an 8-bit PNG, the
    viewport and Blender's image editor show GL's values only through Raw. `output` "PNG" is
    8-bit RGBA holding round(255·v)."""
    if engine not in ENGINES:
        raise RenderError(f"--engine {engine}: not supported (supported: {', '.join(ENGINES)})")
    if output not in OUTPUTS:
        raise RenderError(f"output {output!r}: not supported (supported: {', '.join(OUTPUTS)})")
    cm = () if keep_color_management else colour_management.PASSTHROUGH
    return ((("render.engine", ENGINES[engine], "Render Engine"),) + (_CYCLES if engine == "cycles" else _EEVEE)
            + _FILM + _FILES[output] + cm)


def transparent_layers(scene) -> int:
    """The transparent bounces a camera ray may need: lit per pixel, a face GL culls is a
    Transparent BSDF (nodegen/compiler.py), which Cycles passes through as a transparent bounce;
    a ray crosses a closed convex surface at most twice, so 2 per culling object (a non-convex
    culling mesh can need more: raise Transparent Max Bounces by hand then). 0 per vertex, where
    culled faces are deleted. Under oblique near/far planes (nodegen/clipping.py) every method
    shows the points GL clips away as a Transparent BSDF: 2 more per mesh object."""
    meshes = [o for o in scene.objects if o.type == "MESH"]
    try:
        clipped = 2 * len(meshes) if stored_state.read_clip_rows(scene.camera) is not None else 0
    except stored_state.st.GLStateError:  # a damaged camera is the compile's to refuse, not the render's
        clipped = 0
    try:
        if stored_state.scene_method(scene) != "pixel":
            return clipped
    except stored_state.st.GLStateError:  # an invalid method is the compile's to refuse, not the render's
        return clipped
    return clipped + 2 * sum(1 for o in meshes if o.get("gl_cull_face", "none") != "none")


def configure(scene, engine: str = "cycles", keep_color_management: bool = False,
              output: str = "EXR") -> list:
    """Apply exact_settings; returns what changed (settings_backup.Change, with the old value).
    Cycles' Transparent Max Bounces is raised to transparent_layers() only when it is below
    (1 sample stays exact: a face is fully transparent or fully emissive, never sampled)."""
    settings = exact_settings(engine, keep_color_management, output)
    need = transparent_layers(scene) if engine == "cycles" else 0
    if need > scene.cycles.transparent_max_bounces:
        settings += (("cycles.transparent_max_bounces", need, "Transparent Max Bounces"),)
    return settings_backup.apply(scene, settings)


_OFFSETS: dict = {}


CALIBRATION_SIZE = 16
FINE_GAIN = 256.0


def _calibration_pass(engine: str, coarse: tuple[float, float], gain: float) -> tuple[float, float]:
    """One render of a plane filling an orthographic view exactly (n×n pixels of 1/n world
    units), emitting per axis 1 + gain·(fract(u − coarse) − 1/2), u = position·n: 1 at a pixel
    centre, so the mean of (value − 1)/gain + coarse is the sample offset in pixels. Positive
    values around 1 survive EEVEE's clamp and keep its half floats fine (2^-11 / gain px)."""
    n = CALIBRATION_SIZE
    scene = bpy.data.scenes.new("gl_lighting calibration")
    cam_data = bpy.data.cameras.new("gl_lighting calibration")
    cam_data.type, cam_data.ortho_scale, cam_data.sensor_fit = "ORTHO", 1.0, "HORIZONTAL"
    cam = bpy.data.objects.new("gl_lighting calibration camera", cam_data)
    cam.location = (0.0, 0.0, 1.0)
    me = bpy.data.meshes.new("gl_lighting calibration")
    me.from_pydata([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], [], [(0, 1, 2), (0, 2, 3)])
    plane = bpy.data.objects.new("gl_lighting calibration plane", me)
    mat = bpy.data.materials.new("gl_lighting calibration")
    nt = stored_state.node_tree(mat)
    nt.nodes.clear()
    geo, sep, comb, em, out = (nt.nodes.new(t) for t in (
        "ShaderNodeNewGeometry", "ShaderNodeSeparateXYZ", "ShaderNodeCombineXYZ", "ShaderNodeEmission",
        "ShaderNodeOutputMaterial"))
    nt.links.new(geo.outputs["Position"], sep.inputs[0])
    for axis in range(2):
        u = nt.nodes.new("ShaderNodeMath")
        u.operation = "MULTIPLY_ADD"  # position·n − coarse offset
        nt.links.new(sep.outputs[axis], u.inputs[0])
        u.inputs[1].default_value, u.inputs[2].default_value = float(n), -coarse[axis]
        frac = nt.nodes.new("ShaderNodeMath")
        frac.operation = "FRACT"
        nt.links.new(u.outputs[0], frac.inputs[0])
        v = nt.nodes.new("ShaderNodeMath")
        v.operation = "MULTIPLY_ADD"  # 1 + gain·(fract − 1/2)
        nt.links.new(frac.outputs[0], v.inputs[0])
        v.inputs[1].default_value, v.inputs[2].default_value = gain, 1.0 - gain / 2.0
        nt.links.new(v.outputs[0], comb.inputs[axis])
    nt.links.new(comb.outputs[0], em.inputs["Color"])
    nt.links.new(em.outputs[0], out.inputs["Surface"])
    me.materials.append(mat)
    for o in (cam, plane):
        scene.collection.objects.link(o)
    scene.camera = cam
    scene.render.resolution_x = scene.render.resolution_y = n
    fd, path = tempfile.mkstemp(suffix=".exr", prefix="gl_calibrate_")
    os.close(fd)
    try:
        configure(scene, engine)
        scene.render.filepath = path
        with _quiet():
            bpy.ops.render.render(write_still=True, scene=scene.name)
        rgba = read_exr(path)
    finally:
        os.remove(path)
        for block, coll in ((plane, bpy.data.objects), (cam, bpy.data.objects), (me, bpy.data.meshes),
                            (mat, bpy.data.materials), (cam_data, bpy.data.cameras), (scene, bpy.data.scenes)):
            coll.remove(block)
    return tuple(float(np.mean(rgba[:, :, k].astype(np.float64) - 1.0) / gain + coarse[k]) for k in range(2))


def calibrate(engine: str = "cycles") -> tuple[float, float]:
    """Where the sample of pixel (i, j) lands, minus the pixel centre, in pixels (x right, y up),
    measured on a throw-away scene; cached per engine for the process. A coarse pass (gain 1,
    any offset within ±1/2 px) and a fine pass around it (gain 256, ±1/256 px): EEVEE's half
    floats limit the first to ~5e-4 px, the second to ~4e-6 px."""
    if engine in _OFFSETS:
        return _OFFSETS[engine]
    require_engine(engine)
    kept = _kept_offset(engine)
    if kept is None:
        coarse = _calibration_pass(engine, (0.0, 0.0), 1.0)
        fine = _calibration_pass(engine, coarse, FINE_GAIN)
        ok = all(abs(f - c) < 0.5 / FINE_GAIN for f, c in zip(fine, coarse))
        kept = fine if ok else coarse
        group_cache.keep_value(f"sample-offset-{engine}", list(kept))
    _OFFSETS[engine] = kept
    return kept


def _kept_offset(engine: str) -> tuple[float, float] | None:
    """The offset an earlier process of this Blender build and this code measured (kept with the
    state-key groups, blender/nodegen/group_cache.py): the two calibration renders are ~25 ms of a
    ~0.9 s small check. None where nothing sane is kept."""
    value = group_cache.kept_value(f"sample-offset-{engine}")
    if (isinstance(value, list) and len(value) == 2 and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                            and math.isfinite(v) and abs(v) <= 0.5 for v in value)):
        return float(value[0]), float(value[1])
    return None


def sample_offset(engine: str) -> tuple[float, float]:
    """The offset render() corrects: measured once per process, or 0 for SAMPLES_CENTRED."""
    return (0.0, 0.0) if engine in SAMPLES_CENTRED else calibrate(engine)


def _shift_correction(scene, offset) -> tuple[float, float]:
    """The camera shift (Blender units: the fitted sensor dimension in pixels) that moves every
    sample back by `offset` pixels."""
    r, cam = scene.render, scene.camera.data
    w, h = r.resolution_x * r.resolution_percentage / 100, r.resolution_y * r.resolution_percentage / 100
    ycor = r.pixel_aspect_y / r.pixel_aspect_x
    fit = cam.sensor_fit
    if fit == "AUTO":
        fit = "HORIZONTAL" if w * r.pixel_aspect_x >= h * r.pixel_aspect_y else "VERTICAL"
    viewfac = w if fit == "HORIZONTAL" else ycor * h
    return -offset[0] / viewfac, -offset[1] * ycor / viewfac


@contextlib.contextmanager
def _quiet(enabled: bool = True):
    """Silence Blender's render log (written by C code straight to file descriptors 1 and 2)."""
    if not enabled:
        yield
        return
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in saved + [devnull]:
            os.close(fd)


@dataclass
class Rendered:
    rgba: np.ndarray  # (H, W, 4) float32, row 0 = top
    seconds: float
    read_seconds: float

    @property
    def coverage(self) -> np.ndarray:
        return self.rgba[..., 3] > 0


def read_exr(path: str) -> np.ndarray:
    img = bpy.data.images.load(path, check_existing=False)
    try:
        w, h = img.size
        px = np.empty(w * h * img.channels, dtype=np.float32)
        img.pixels.foreach_get(px)
    finally:
        bpy.data.images.remove(img)
    return px.reshape(h, w, -1)[::-1].copy()  # Blender's rows start at the bottom


@contextlib.contextmanager
def _viewport_modifiers_off(scene, enabled: bool = True):
    """The scene's modifiers hidden in the viewport for the duration (and shown again): the render
    operator evaluates the view layer before it builds the render's own evaluation (which follows
    each modifier's render visibility), so each Geometry Nodes modifier ran twice; for a caller
    that never looks at the viewport (the check) the first is waste: 0.07-0.12 s of evaluation
    for a 1M-vertex mesh lit per vertex, and its evaluated copy held in memory while Cycles builds."""
    if not enabled:
        yield
        return
    hidden = [m for o in scene.objects if o.library is None and o.override_library is None
              for m in o.modifiers if m.show_viewport]
    for m in hidden:
        m.show_viewport = False
    try:
        yield
    finally:
        for m in hidden:
            m.show_viewport = True


def render(scene, path: str | None = None, engine: str = "cycles", keep: bool = False,
           centre_samples: bool = True, quiet: bool = True, viewport: bool = True) -> Rendered:
    """Render the scene's camera view to an EXR and read it back (engine "cycles" or "eevee").
    With centre_samples the camera is shifted by the sampler's measured offset for the
    duration of the render (and restored), so that samples sit on pixel centres as GL's do;
    EEVEE's already do (SAMPLES_CENTRED). viewport=False: the view layer is not evaluated
    with the modifiers for the render (_viewport_modifiers_off; a headless caller's choice)."""
    if scene.camera is None:
        raise RenderError("the scene has no camera: import a GL scene or set scene.camera")
    if scene.camera.type != "CAMERA":
        raise RenderError(f"scene.camera {scene.camera.name!r} is not a camera object")
    require_engine(engine)
    offset = sample_offset(engine) if centre_samples else (0.0, 0.0)
    configure(scene, engine)
    own = path is None
    if own:
        fd, path = tempfile.mkstemp(suffix=".exr", prefix="gl_render_")
        os.close(fd)
    scene.render.filepath = path
    t0 = time.perf_counter()
    cam = scene.camera.data
    shift, dof = (cam.shift_x, cam.shift_y), cam.dof.use_dof
    dx, dy = _shift_correction(scene, offset)
    threads = (scene.render.threads_mode, scene.render.threads)
    budget = parallel.thread_budget()
    try:
        cam.shift_x, cam.shift_y = shift[0] + dx, shift[1] + dy
        cam.dof.use_dof = False  # GL has no depth of field: one sharp ray/sample per pixel
        if budget is not None:  # a batch worker beside others: its share of the cores, not all
            scene.render.threads_mode, scene.render.threads = "FIXED", budget
        with _quiet(quiet), _viewport_modifiers_off(scene, not viewport):
            bpy.ops.render.render(write_still=True, scene=scene.name)
    finally:
        cam.shift_x, cam.shift_y = shift
        cam.dof.use_dof = dof
        if budget is not None:
            scene.render.threads_mode, scene.render.threads = threads
    t1 = time.perf_counter()
    rgba = read_exr(path)
    t2 = time.perf_counter()
    if own and not keep:
        os.remove(path)
    return Rendered(rgba, t1 - t0, t2 - t1)
