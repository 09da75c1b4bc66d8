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
scene-linear floats whatever the view transform (Standard/None/dither 0 are set anyway so that
PNG previews are deterministic); film_transparent makes alpha the coverage.
"""
from __future__ import annotations

import contextlib
import os
import sys
import tempfile
import time
from dataclasses import dataclass

import bpy
import numpy as np

ENGINES = {"cycles": "CYCLES"}


class RenderError(RuntimeError):
    pass


def configure(scene, engine: str = "cycles") -> None:
    if engine not in ENGINES:
        raise RenderError(f"--engine {engine}: not supported yet (supported: {', '.join(ENGINES)})")
    scene.render.engine = ENGINES[engine]
    c = scene.cycles
    c.device = "CPU"
    c.samples = 1
    c.use_adaptive_sampling = False
    c.use_denoising = False
    c.pixel_filter_type = "BOX"
    c.seed = 0
    c.use_animated_seed = False
    c.max_bounces = 0
    c.sample_clamp_direct = 0.0
    c.sample_clamp_indirect = 0.0
    if hasattr(c, "film_exposure"):
        c.film_exposure = 1.0
    r = scene.render
    r.filter_size = 0.01
    r.film_transparent = True
    r.use_compositing = False
    r.use_sequencer = False
    r.dither_intensity = 0.0
    r.resolution_percentage = 100
    s = r.image_settings
    s.file_format = "OPEN_EXR"
    s.color_depth = "32"
    s.exr_codec = "ZIP"  # lossless
    s.color_mode = "RGBA"
    v = scene.view_settings
    v.view_transform = "Standard"
    v.look = "None"
    v.exposure = 0.0
    v.gamma = 1.0


_OFFSETS: dict = {}


def calibrate(engine: str = "cycles") -> tuple[float, float]:
    """Where the sample of pixel (i, j) lands, minus the pixel centre, in pixels (x right, y up),
    measured on a throw-away scene; cached per engine for the process."""
    if engine in _OFFSETS:
        return _OFFSETS[engine]
    n = 16
    scene = bpy.data.scenes.new("gl_lighting calibration")
    cam_data = bpy.data.cameras.new("gl_lighting calibration")
    cam_data.type, cam_data.ortho_scale, cam_data.sensor_fit = "ORTHO", 1.0, "HORIZONTAL"
    cam = bpy.data.objects.new("gl_lighting calibration camera", cam_data)
    cam.location = (0.0, 0.0, 1.0)
    me = bpy.data.meshes.new("gl_lighting calibration")
    me.from_pydata([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], [], [(0, 1, 2), (0, 2, 3)])
    plane = bpy.data.objects.new("gl_lighting calibration plane", me)
    mat = bpy.data.materials.new("gl_lighting calibration")
    nt = mat.node_tree
    nt.nodes.clear()
    geo, em, out = (nt.nodes.new(t) for t in ("ShaderNodeNewGeometry", "ShaderNodeEmission",
                                              "ShaderNodeOutputMaterial"))
    nt.links.new(geo.outputs["Position"], em.inputs["Color"])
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
    centres = (np.arange(n) + 0.5) / n - 0.5  # world units = pixels / n
    ox = float(np.mean(rgba[:, :, 0] - centres[None, :]) * n)
    oy = float(np.mean(rgba[:, :, 1] - centres[::-1, None]) * n)
    _OFFSETS[engine] = (ox, oy)
    return ox, oy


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


def render(scene, path: str | None = None, engine: str = "cycles", keep: bool = False,
           centre_samples: bool = True, quiet: bool = True) -> Rendered:
    """Render the scene's camera view to an EXR and read it back. With centre_samples the
    camera is shifted by the sampler's measured offset for the duration of the render (and
    restored), so that samples sit on pixel centres as GL's do."""
    if scene.camera is None:
        raise RenderError("the scene has no camera: import a GL scene or set scene.camera")
    if scene.camera.type != "CAMERA":
        raise RenderError(f"scene.camera {scene.camera.name!r} is not a camera object")
    offset = calibrate(engine) if centre_samples else (0.0, 0.0)
    configure(scene, engine)
    own = path is None
    if own:
        fd, path = tempfile.mkstemp(suffix=".exr", prefix="gl_render_")
        os.close(fd)
    scene.render.filepath = path
    t0 = time.perf_counter()
    cam = scene.camera.data
    shift = cam.shift_x, cam.shift_y
    dx, dy = _shift_correction(scene, offset)
    try:
        cam.shift_x, cam.shift_y = shift[0] + dx, shift[1] + dy
        with _quiet(quiet):
            bpy.ops.render.render(write_still=True, scene=scene.name)
    finally:
        cam.shift_x, cam.shift_y = shift
    t1 = time.perf_counter()
    rgba = read_exr(path)
    t2 = time.perf_counter()
    if own and not keep:
        os.remove(path)
    return Rendered(rgba, t1 - t0, t2 - t1)
