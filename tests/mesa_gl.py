"""Mesa's genuine fixed-function pipeline (OSMesa, llvmpipe), driven from a Scene.

This is the conformance oracle for the reference evaluator: nothing here re-implements
lighting. Vertex processing is always Mesa's own fixed-function T&L (the vertex program Mesa
generates from the GL state, src/mesa/main/ffvertex_prog.c); the only shader ever bound is a
fragment shader that copies gl_Color / gl_SecondaryColor out (GL 2.x compatibility allows a
program with a fragment shader alone, leaving vertex processing fixed-function).

- `MesaGL.render(scene, shade)` draws the scene as a GL 2.1 program would (glDrawElements of
  each mesh, depth test GL_LESS) and returns the colour buffer as (H, W, 4) float32, row 0 =
  top. The colour buffer is a fixed-point GL_RGBA16 renderbuffer: on this Mesa,
  GL_CLAMP_FRAGMENT_COLOR does not clamp the fixed-function colour sum into a float buffer, so
  a float buffer would not behave like GL 2.1's fixed-point one (target="float" still shows it).
- `MesaGL.vertex_colors(scene, obj, clamp)` returns Mesa's lit (primary, secondary) colour of
  every vertex of one object (front face): each vertex is drawn alone as a GL_POINT with its
  real modelview, normal and colour, under a projection [[0,0,0,tx],[0,0,0,ty],[0,0,0,0],
  [0,0,0,1]] that only moves it to its own pixel centre (lighting is done in eye space, before
  the projection, so it cannot change the colour). The fragment shader writes the primary
  colour to colour attachment 0 and the secondary to attachment 1 of an RGBA32F framebuffer.
- `MesaGL.triangle_ids(scene)` rasterises the scene with lighting off and every triangle in
  a colour equal to its index, to tell which triangle Mesa drew at each pixel.

OSMesa missing -> `MesaUnavailable`, which the tests turn into a skip naming libosmesa6.
The departures of this Mesa from GL 2.1 are described, and detected per vertex, in
`DEPARTURES` at the end of this file.
"""
from __future__ import annotations

import ctypes
import math
import os
import sys
from dataclasses import dataclass

import numpy as np

from gl_lighting.core import state as st
from gl_lighting.core.scene import Scene, SceneObject

INSTALL_HINT = "install the OSMesa library (Debian/Ubuntu: apt-get install libosmesa6) and PyOpenGL"


class MesaUnavailable(RuntimeError):
    """OSMesa (libosmesa6) or PyOpenGL cannot be used here."""


GL = osmesa = None


def _load_gl():
    global GL, osmesa
    if GL is not None:
        return
    platform = os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")
    if platform != "osmesa":
        raise MesaUnavailable(f"PYOPENGL_PLATFORM is {platform!r}, the Mesa tests need 'osmesa'")
    try:
        import OpenGL
        if "OpenGL.GL" not in sys.modules:
            OpenGL.ERROR_CHECKING = False  # ~3x faster calls; render() checks glGetError itself
        from OpenGL import GL as gl_module
        from OpenGL import osmesa as osmesa_module
        osmesa_module.OSMesaCreateContextExt  # noqa: B018 - raises if libOSMesa is absent
    except Exception as e:  # ImportError, NullFunctionError, OSError from ctypes ...
        raise MesaUnavailable(f"OSMesa could not be loaded ({type(e).__name__}: {e}); {INSTALL_HINT}") from None
    GL, osmesa = gl_module, osmesa_module


_FRAGMENT_SHADER = """#version 120
void main() {
    gl_FragData[0] = gl_Color;
    gl_FragData[1] = gl_SecondaryColor;
}
"""

# The per-vertex framebuffer: one vertex per pixel; pixels no point reached keep UNDRAWN.
FBO_W, FBO_H = 128, 64
UNDRAWN = -1.0e30

_FACE = {"front": "GL_FRONT", "back": "GL_BACK", "front_and_back": "GL_FRONT_AND_BACK"}
_CM_MODE = {"emission": "GL_EMISSION", "ambient": "GL_AMBIENT", "diffuse": "GL_DIFFUSE",
            "specular": "GL_SPECULAR", "ambient_and_diffuse": "GL_AMBIENT_AND_DIFFUSE"}


def _mat(m: np.ndarray) -> np.ndarray:
    """numpy (row-major, column vectors) -> what glLoadMatrixd reads (column-major)."""
    return np.ascontiguousarray(np.asarray(m, dtype=np.float64).T)


class MesaGL:
    """One OSMesa context (float RGBA + 24-bit depth), reused for every scene: a colour buffer is
    kept per viewport size, and all GL state a scene touches is set explicitly on every draw."""

    # vertex_colors(clamp=True) clamps in the fragment stage (see there); the departures test
    # checks that it equals GL_CLAMP_VERTEX_COLOR's result
    clamp_points_in_fragment_stage = True

    def __init__(self):
        _load_gl()
        self.ctx = osmesa.OSMesaCreateContextExt(osmesa.OSMESA_RGBA, 24, 0, 0, None)
        if not self.ctx:
            raise MesaUnavailable(f"OSMesaCreateContextExt failed; {INSTALL_HINT}")
        self._buffers: dict[tuple[int, int], ctypes.Array] = {}
        self._image_fbos: dict[tuple[int, int], int] = {}
        self._size = None
        self._keep = []  # client arrays referenced by GL until the next draw
        self._make_current(FBO_W, FBO_H)
        self.renderer = GL.glGetString(GL.GL_RENDERER).decode()
        self.version = GL.glGetString(GL.GL_VERSION).decode()
        self.max_lights = int(GL.glGetIntegerv(GL.GL_MAX_LIGHTS))
        self._program = self._build_program()
        self._fbo = self._build_fbo()

    # --- setup ------------------------------------------------------------------------------
    def _make_current(self, w: int, h: int) -> ctypes.Array:
        buf = self._buffers.get((w, h))
        if buf is None:
            buf = self._buffers[(w, h)] = (ctypes.c_float * (w * h * 4))()
        # every time: Blender's EEVEE, in the same process, makes its own (EGL) context current
        if not osmesa.OSMesaMakeCurrent(self.ctx, buf, GL.GL_FLOAT, w, h):
            raise MesaUnavailable(f"OSMesaMakeCurrent failed for a {w}x{h} float buffer")
        self._size = (w, h)
        return buf

    def _build_program(self):
        fs = GL.glCreateShader(GL.GL_FRAGMENT_SHADER)
        GL.glShaderSource(fs, _FRAGMENT_SHADER)
        GL.glCompileShader(fs)
        if not GL.glGetShaderiv(fs, GL.GL_COMPILE_STATUS):
            raise RuntimeError("fragment shader: " + GL.glGetShaderInfoLog(fs).decode())
        prog = GL.glCreateProgram()
        GL.glAttachShader(prog, fs)
        GL.glLinkProgram(prog)
        if not GL.glGetProgramiv(prog, GL.GL_LINK_STATUS):
            raise RuntimeError("program: " + GL.glGetProgramInfoLog(prog).decode())
        return prog

    def _build_fbo(self):
        fbo = GL.glGenFramebuffers(1)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, fbo)
        for k in range(2):
            rb = GL.glGenRenderbuffers(1)
            GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, rb)
            GL.glRenderbufferStorage(GL.GL_RENDERBUFFER, GL.GL_RGBA32F, FBO_W, FBO_H)
            GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, GL.GL_COLOR_ATTACHMENT0 + k, GL.GL_RENDERBUFFER, rb)
        status = GL.glCheckFramebufferStatus(GL.GL_FRAMEBUFFER)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, 0)
        if status != GL.GL_FRAMEBUFFER_COMPLETE:
            raise RuntimeError(f"RGBA32F framebuffer incomplete: 0x{status:x}")
        return fbo

    def _check(self, what: str):
        err = GL.glGetError()
        if err != GL.GL_NO_ERROR:
            raise RuntimeError(f"GL error 0x{err:x} in {what}")

    # --- GL state from a scene --------------------------------------------------------------
    def _common_state(self, scene: Scene, shade: str, clamp: bool):
        GL.glClampColor(GL.GL_CLAMP_VERTEX_COLOR, GL.GL_TRUE if clamp else GL.GL_FALSE)
        GL.glClampColor(GL.GL_CLAMP_FRAGMENT_COLOR, GL.GL_TRUE if clamp else GL.GL_FALSE)
        GL.glClampColor(GL.GL_CLAMP_READ_COLOR, GL.GL_FALSE)
        # (GL_COLOR_SUM off is GL's default; with lighting on, the colour sum applies regardless)
        for cap in (GL.GL_CULL_FACE, GL.GL_BLEND, GL.GL_ALPHA_TEST, GL.GL_DITHER, GL.GL_FOG, GL.GL_TEXTURE_2D,
                    GL.GL_POINT_SMOOTH, GL.GL_POLYGON_SMOOTH, GL.GL_SCISSOR_TEST, GL.GL_STENCIL_TEST,
                    GL.GL_POLYGON_OFFSET_FILL, GL.GL_COLOR_SUM):
            GL.glDisable(cap)
        GL.glPolygonMode(GL.GL_FRONT_AND_BACK, GL.GL_FILL)
        GL.glFrontFace(GL.GL_CW if scene.front_face == "cw" else GL.GL_CCW)
        if scene.cull_face is not None:
            GL.glCullFace(getattr(GL, _FACE[scene.cull_face]))
            GL.glEnable(GL.GL_CULL_FACE)
        GL.glProvokingVertex(GL.GL_LAST_VERTEX_CONVENTION)
        GL.glPointSize(1.0)
        GL.glDepthRange(0.0, 1.0)
        GL.glShadeModel(GL.GL_FLAT if shade == "flat" else GL.GL_SMOOTH)
        GL.glDisable(GL.GL_NORMALIZE)
        GL.glDisable(GL.GL_RESCALE_NORMAL)
        if scene.normal_mode == "normalize":
            GL.glEnable(GL.GL_NORMALIZE)
        elif scene.normal_mode == "rescale":
            GL.glEnable(GL.GL_RESCALE_NORMAL)
        (GL.glEnable if scene.lighting else GL.glDisable)(GL.GL_LIGHTING)
        lm = scene.light_model
        GL.glLightModelfv(GL.GL_LIGHT_MODEL_AMBIENT, lm.ambient)
        GL.glLightModeli(GL.GL_LIGHT_MODEL_LOCAL_VIEWER, int(lm.local_viewer))
        GL.glLightModeli(GL.GL_LIGHT_MODEL_TWO_SIDE, int(lm.two_side))
        GL.glLightModeli(GL.GL_LIGHT_MODEL_COLOR_CONTROL,
                         GL.GL_SEPARATE_SPECULAR_COLOR if lm.color_control == "separate_specular" else GL.GL_SINGLE_COLOR)
        self._lights(scene)

    def _lights(self, scene: Scene):
        """Every parameter of every GL light, each position and spot direction under the
        modelview the scene says was current when it was specified."""
        GL.glMatrixMode(GL.GL_MODELVIEW)
        given = {sl.light.index: sl for sl in scene.lights}
        if any(i >= self.max_lights for i in given):
            raise ValueError(f"scene uses light indices beyond GL_MAX_LIGHTS = {self.max_lights}")
        for i in range(self.max_lights):
            sl = given.get(i)
            light = sl.light if sl else st.Light.default(i)
            enabled = sl is not None and light.enabled
            GL.glLoadMatrixd(_mat(scene.light_modelview(sl) if sl else np.eye(4)))
            gl_light = GL.GL_LIGHT0 + i
            GL.glLightfv(gl_light, GL.GL_POSITION, light.position)
            GL.glLightfv(gl_light, GL.GL_SPOT_DIRECTION, light.spot_direction)
            GL.glLightfv(gl_light, GL.GL_AMBIENT, light.ambient)
            GL.glLightfv(gl_light, GL.GL_DIFFUSE, light.diffuse)
            GL.glLightfv(gl_light, GL.GL_SPECULAR, light.specular)
            GL.glLightf(gl_light, GL.GL_SPOT_EXPONENT, light.spot_exponent)
            GL.glLightf(gl_light, GL.GL_SPOT_CUTOFF, light.spot_cutoff)
            GL.glLightf(gl_light, GL.GL_CONSTANT_ATTENUATION, light.constant_attenuation)
            GL.glLightf(gl_light, GL.GL_LINEAR_ATTENUATION, light.linear_attenuation)
            GL.glLightf(gl_light, GL.GL_QUADRATIC_ATTENUATION, light.quadratic_attenuation)
            (GL.glEnable if enabled else GL.glDisable)(gl_light)

    def _object_state(self, scene: Scene, obj: SceneObject):
        """Materials first (ColorMaterial would overwrite what it tracks), then ColorMaterial,
        then the object's modelview; returns the mesh and its per-vertex colours. `scene` is
        the one-state scene the object is drawn with (Scene.as_drawn)."""
        GL.glDisable(GL.GL_COLOR_MATERIAL)
        pair = scene.material_pair(obj.material)
        for face, m in ((GL.GL_FRONT, pair.front), (GL.GL_BACK, pair.back)):
            GL.glMaterialfv(face, GL.GL_AMBIENT, m.ambient)
            GL.glMaterialfv(face, GL.GL_DIFFUSE, m.diffuse)
            GL.glMaterialfv(face, GL.GL_SPECULAR, m.specular)
            GL.glMaterialfv(face, GL.GL_EMISSION, m.emission)
            GL.glMaterialf(face, GL.GL_SHININESS, m.shininess)
        cm = scene.color_material
        GL.glColorMaterial(getattr(GL, _FACE[cm.face]), getattr(GL, _CM_MODE[cm.mode]))
        if cm.enabled:
            GL.glEnable(GL.GL_COLOR_MATERIAL)
        GL.glMatrixMode(GL.GL_MODELVIEW)
        GL.glLoadMatrixd(_mat(scene.object_modelview(obj)))
        mesh = obj.mesh()
        colors = mesh.colors if mesh.colors is not None else np.tile(np.array(obj.color, float), (len(mesh.positions), 1))
        return mesh, colors

    def _arrays(self, positions, normals, colors):
        arrays = [np.ascontiguousarray(a, dtype=np.float64) for a in (positions, normals, colors)]
        self._keep = arrays
        GL.glEnableClientState(GL.GL_VERTEX_ARRAY)
        GL.glEnableClientState(GL.GL_NORMAL_ARRAY)
        GL.glEnableClientState(GL.GL_COLOR_ARRAY)
        GL.glVertexPointer(3, GL.GL_DOUBLE, 0, arrays[0])
        GL.glNormalPointer(GL.GL_DOUBLE, 0, arrays[1])
        GL.glColorPointer(4, GL.GL_DOUBLE, 0, arrays[2])

    # --- public -------------------------------------------------------------------------------
    def _image_target(self, w: int, h: int):
        """A framebuffer with a fixed-point (GL_RGBA16, unsigned normalised) colour buffer and a
        24-bit depth buffer, per size. Fixed-point because on this Mesa GL_CLAMP_FRAGMENT_COLOR
        does not clamp the fixed-function colour sum into a float buffer (see
        test_mesa_departures.py::test_float_buffer_colour_sum_is_not_clamped); a unorm buffer
        clamps as GL 2.1's fixed-point framebuffers do, and its 16 bits quantise by at most
        0.5/65535 (0.002/255)."""
        fbo = self._image_fbos.get((w, h))
        if fbo is None:
            fbo = GL.glGenFramebuffers(1)
            GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, fbo)
            for fmt, attach in ((GL.GL_RGBA16, GL.GL_COLOR_ATTACHMENT0), (GL.GL_DEPTH_COMPONENT24, GL.GL_DEPTH_ATTACHMENT)):
                rb = GL.glGenRenderbuffers(1)
                GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, rb)
                GL.glRenderbufferStorage(GL.GL_RENDERBUFFER, fmt, w, h)
                GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, attach, GL.GL_RENDERBUFFER, rb)
            status = GL.glCheckFramebufferStatus(GL.GL_FRAMEBUFFER)
            if status != GL.GL_FRAMEBUFFER_COMPLETE:
                raise RuntimeError(f"RGBA16 framebuffer incomplete: 0x{status:x}")
            self._image_fbos[(w, h)] = fbo
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, fbo)
        GL.glDrawBuffer(GL.GL_COLOR_ATTACHMENT0)
        GL.glReadBuffer(GL.GL_COLOR_ATTACHMENT0)

    def render(self, scene: Scene, shade: str | None = None, target: str = "unorm16", clamp: bool = True,
               faces: dict | None = None) -> np.ndarray:
        """The scene through Mesa's fixed-function pipeline: (H, W, 4) float32, row 0 = top.
        target "unorm16": a fixed-point colour buffer (what the tests compare against);
        "float": the OSMesa float buffer, with GL_CLAMP_VERTEX_COLOR and GL_CLAMP_FRAGMENT_COLOR
        set to `clamp` (clamp=False shows unclamped interpolated lighting, for experiments).
        faces: {object index: [vertex indices of one GL_QUADS / GL_POLYGON primitive, ...]}, drawn
        in place of that object's triangles (a mesh whose `provoking` field GL_TRIANGLES cannot
        draw); without it such a mesh drawn flat is refused."""
        if not clamp and target != "float":
            raise ValueError("clamp=False needs target='float'")
        self._draw_scene(scene, shade, target, clamp, faces or {})
        self._check("render")
        return self.end_frame(scene, target)

    def begin_frame(self, scene: Scene, target: str = "unorm16") -> None:
        """The scene's frame cleared and its projection loaded, depth GL_LESS: what every draw of
        the scene starts from (target as for render)."""
        w, h = scene.viewport
        self._make_current(w, h)
        GL.glUseProgram(0)
        if target == "float":
            GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, 0)
        elif target == "unorm16":
            self._image_target(w, h)
        else:
            raise ValueError(f"target = {target!r}: 'unorm16' or 'float'")
        GL.glViewport(0, 0, w, h)
        GL.glEnable(GL.GL_DEPTH_TEST)
        GL.glDepthFunc(GL.GL_LESS)
        GL.glDepthMask(GL.GL_TRUE)
        GL.glClearColor(*scene.clear_color)
        GL.glClearDepth(1.0)
        GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)
        GL.glMatrixMode(GL.GL_PROJECTION)
        GL.glLoadMatrixd(_mat(scene.projection_matrix()))

    def end_frame(self, scene: Scene, target: str = "unorm16") -> np.ndarray:
        """The frame begin_frame started, once drawn: (H, W, 4) float32, row 0 = top."""
        w, h = scene.viewport
        GL.glFinish()
        if target == "float":
            img = np.frombuffer(self._buffers[(w, h)], np.float32).reshape(h, w, 4)
        else:
            data = GL.glReadPixels(0, 0, w, h, GL.GL_RGBA, GL.GL_FLOAT)
            img = np.frombuffer(data, np.float32).reshape(h, w, 4)
            GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, 0)
        return img[::-1].copy()

    def _draw_scene(self, scene: Scene, shade: str, target: str, clamp: bool, faces: dict):
        self.begin_frame(scene, target)
        for i, obj in enumerate(scene.objects):
            # the state of this draw, then its lights specified again under their modelviews,
            # as a program that changes state between draws does
            view = drawn(scene, obj)
            self._common_state(view, shade or view.shade_model, clamp=clamp)
            mesh, colors = self._object_state(view, obj)
            if i in faces:
                self._draw_polygons(mesh, colors, faces[i])
                continue
            if (shade or view.shade_model) == "flat" and mesh.provoking is not None \
                    and (mesh.provoking != mesh.triangles[:, 2]).any():
                raise ValueError(f"objects[{i}].mesh.inline.provoking: GL_TRIANGLES cannot give a triangle a "
                                 "provoking vertex it lacks; pass its GL_QUADS / GL_POLYGON faces")
            self._draw_mesh(mesh, colors)

    def _draw_polygons(self, mesh, colors, faces):
        """Each face one glBegin(GL_QUADS) (4 vertices) or glBegin(GL_POLYGON), immediate mode."""
        GL.glDisableClientState(GL.GL_VERTEX_ARRAY)
        GL.glDisableClientState(GL.GL_NORMAL_ARRAY)
        GL.glDisableClientState(GL.GL_COLOR_ARRAY)
        for face in faces:
            GL.glBegin(GL.GL_QUADS if len(face) == 4 else GL.GL_POLYGON)
            for v in face:
                GL.glColor4dv(colors[v])
                GL.glNormal3dv(mesh.normals[v])
                GL.glVertex3dv(mesh.positions[v])
            GL.glEnd()

    def _draw_mesh(self, mesh, colors):
        if mesh.vertex_materials:
            self._draw_immediate(mesh, colors)
            return
        self._arrays(mesh.positions, mesh.normals, colors)
        tris = np.ascontiguousarray(mesh.triangles, dtype=np.uint32).ravel()
        GL.glDrawElements(GL.GL_TRIANGLES, len(tris), GL.GL_UNSIGNED_INT, tris)

    def _draw_immediate(self, mesh, colors):
        """glMaterial between glVertex calls, as display lists of legacy programs do: before
        each vertex its material values, then its colour (so ColorMaterial's tracking wins),
        normal and position."""
        GL.glDisableClientState(GL.GL_VERTEX_ARRAY)
        GL.glDisableClientState(GL.GL_NORMAL_ARRAY)
        GL.glDisableClientState(GL.GL_COLOR_ARRAY)
        calls = [(getattr(GL, _FACE[face]), getattr(GL, "GL_" + ch.upper()), values)
                 for face, chans in mesh.vertex_materials.items() for ch, values in chans.items()]
        GL.glBegin(GL.GL_TRIANGLES)
        for v in mesh.triangles.ravel():
            for face, pname, values in calls:
                if pname == GL.GL_SHININESS:
                    GL.glMaterialf(face, pname, float(values[v]))
                else:
                    GL.glMaterialfv(face, pname, values[v].astype(np.float32))
            GL.glColor4dv(colors[v])
            GL.glNormal3dv(mesh.normals[v])
            GL.glVertex3dv(mesh.positions[v])
        GL.glEnd()

    def vertex_colors(self, scene: Scene, obj: SceneObject, clamp: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Mesa's lit (primary, secondary) RGBA of every vertex of `obj`, front face, (N, 4) float64.
        clamp=False turns off GL_CLAMP_VERTEX_COLOR / GL_CLAMP_FRAGMENT_COLOR: the raw sums."""
        scene = drawn(scene, obj)
        if scene.objects[0].mesh().vertex_materials:
            raise ValueError(f"{obj.name}: vertex_colors draws points from arrays; per-vertex glMaterial needs render()")
        self._make_current(FBO_W, FBO_H)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, self._fbo)
        GL.glDrawBuffers(2, (GL.GL_COLOR_ATTACHMENT0, GL.GL_COLOR_ATTACHMENT1))
        GL.glViewport(0, 0, FBO_W, FBO_H)
        self._common_state(scene, "smooth", clamp)
        if clamp and self.clamp_points_in_fragment_stage:
            # A point's colour is its vertex's colour, so clamping it at the fragment stage
            # gives what vertex clamping would; it lets the clamped and the unclamped pass
            # share one compiled vertex program (llvmpipe keys its vertex-shader variants on
            # GL_CLAMP_VERTEX_COLOR, and compiling them dominates the run time).
            GL.glClampColor(GL.GL_CLAMP_VERTEX_COLOR, GL.GL_FALSE)
        GL.glDisable(GL.GL_DEPTH_TEST)
        GL.glDisable(GL.GL_CULL_FACE)  # every vertex, as a point
        mesh, colors = self._object_state(scene, obj)
        n = len(mesh.positions)
        self._arrays(mesh.positions, mesh.normals, colors)
        GL.glUseProgram(self._program)
        GL.glMatrixMode(GL.GL_PROJECTION)
        per_pass = FBO_W * FBO_H
        out = [np.empty((n, 4)), np.empty((n, 4))]
        proj = np.zeros((4, 4))
        proj[3, 3] = 1.0
        for start in range(0, n, per_pass):
            count = min(per_pass, n - start)
            GL.glClearColor(*(UNDRAWN,) * 4)  # an undrawn pixel cannot pass for a colour
            GL.glClear(GL.GL_COLOR_BUFFER_BIT)
            for k in range(count):
                col, row = k % FBO_W, k // FBO_W
                # GL reads the matrix column-major: element 12 / 13 is the x / y translation.
                proj[0, 3] = (col + 0.5) / FBO_W * 2.0 - 1.0
                proj[1, 3] = (row + 0.5) / FBO_H * 2.0 - 1.0
                GL.glLoadMatrixd(proj.T.copy())
                GL.glDrawArrays(GL.GL_POINTS, start + k, 1)
            GL.glFinish()
            rows = -(-count // FBO_W)
            for a in range(2):
                GL.glReadBuffer(GL.GL_COLOR_ATTACHMENT0 + a)
                data = GL.glReadPixels(0, 0, FBO_W, rows, GL.GL_RGBA, GL.GL_FLOAT)
                px = np.frombuffer(data, np.float32).reshape(-1, 4)
                out[a][start:start + count] = px[:count]
        GL.glUseProgram(0)
        GL.glReadBuffer(GL.GL_COLOR_ATTACHMENT0)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, 0)
        self._check("vertex_colors")
        missing = np.flatnonzero((out[0] == UNDRAWN).all(axis=1))
        if len(missing):
            raise RuntimeError(f"{obj.name}: vertices {missing[:10].tolist()} were not drawn (eye-space w <= 0?)")
        return out[0], out[1]

    def triangle_ids(self, scene: Scene) -> np.ndarray:
        """(H, W) int: the index (in render.render's stacking of all objects' triangles) of the
        triangle Mesa drew at each pixel, -1 for none. Same positions, same matrices, same depth
        test as `render`; lighting off and each triangle un-indexed and coloured by its id."""
        w, h = scene.viewport
        buf = self._make_current(w, h)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, 0)
        GL.glUseProgram(0)
        GL.glViewport(0, 0, w, h)
        GL.glEnable(GL.GL_DEPTH_TEST)
        GL.glDepthFunc(GL.GL_LESS)
        GL.glClearColor(-1.0, -1.0, -1.0, -1.0)
        GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)
        GL.glMatrixMode(GL.GL_PROJECTION)
        GL.glLoadMatrixd(_mat(scene.projection_matrix()))
        offset = 0
        for obj in scene.objects:
            self._common_state(drawn(scene, obj), "flat", clamp=False)  # its culling and front face
            GL.glDisable(GL.GL_LIGHTING)
            GL.glDisable(GL.GL_COLOR_MATERIAL)
            GL.glMatrixMode(GL.GL_MODELVIEW)
            GL.glLoadMatrixd(_mat(scene.object_modelview(obj)))
            mesh = obj.mesh()
            tris = mesh.triangles
            ids = np.repeat(np.arange(offset, offset + len(tris), dtype=np.float64), 3)
            colors = np.stack([ids, ids, ids, np.ones_like(ids)], axis=1)
            self._arrays(mesh.positions[tris.ravel()], mesh.normals[tris.ravel()], colors)
            GL.glDrawArrays(GL.GL_TRIANGLES, 0, 3 * len(tris))
            offset += len(tris)
        GL.glFinish()
        self._check("triangle_ids")
        img = np.frombuffer(buf, np.float32).reshape(h, w, 4)[::-1, :, 0]
        return np.rint(img).astype(np.int64)


def drawn(scene: Scene, obj: SceneObject) -> Scene:
    """The one-state scene `obj` is drawn with."""
    return scene if obj.state is None else scene.as_drawn(obj)


_CONTEXT: MesaGL | None = None
_FAILURE: str | None = None


def context() -> MesaGL:
    """The process-wide Mesa context (creating contexts is slow); MesaUnavailable if none."""
    global _CONTEXT, _FAILURE
    if _CONTEXT is None:
        if _FAILURE:
            raise MesaUnavailable(_FAILURE)
        try:
            _CONTEXT = MesaGL()
        except MesaUnavailable as e:
            _FAILURE = str(e)
            raise
    return _CONTEXT


# --- where this Mesa departs from GL 2.1 --------------------------------------------------------
#
# Each rule is a function of the scene alone (computed here in float64 from GL 2.1 §2.11.3 and
# §2.14.1, not by the evaluator under test) returning, per vertex of one object and one face,
# whether Mesa's lit colour is expected to differ from the specified one. The tests exclude
# exactly those vertices, and test_mesa_departures.py proves each departure on a small scene.
#
# The generated vertex program (src/mesa/main/ffvertex_prog.c, build_lighting and
# calculate_light_attenuation) explains all of them:
#   - the spot factor is [cos_cutoff < -VP̂·ŝ] · |VP̂·ŝ|^exp with cos_cutoff = max(cosf(c), 0):
#     a strict comparison in float32, and nothing inside a 90° cone's back half-space;
#   - with the material's shininess 0 (front, and back when two-sided) and an attenuated or spot
#     light, specular goes through LIT with dots = (n·VP̂, n·VP̂, n·VP̂, n·VP̂), i.e. the specular
#     coefficient becomes (n·VP̂)^(n·VP̂) instead of 0⁰ = 1;
#   - otherwise specular is LIT's pow(max(n·ĥ, 0), shininess), and llvmpipe's pow gives
#     pow(0, 0) = 0 (GL 2.1 §2.1.1 says 0⁰ = 1).
# Near-ties (a float32 sign flip of n·VP̂, or of -VP̂·ŝ - cos_cutoff) are rules too: the result
# jumps there, so float32 versus float64 rounding decides it either way.

TIE_EPS = 1e-5  # "about 1 part in 10^5" (GL 2.1 §2.1.1); float32 rounding is ~1e-7
NEGLIGIBLE = 1e-7  # a predicted colour difference this small cannot fail the 0.01/255 check


def _normalise(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.divide(v, n, out=np.zeros_like(v), where=n > 0)


@dataclass
class LightGeometry:
    """One enabled light seen from every vertex of one object, one face (float64, spec math)."""
    n_dot_vp: np.ndarray     # n·VP̂ with GL's (possibly non-unit) normal, (N,)
    n_len: np.ndarray        # |n|, (N,)
    n_dot_h: np.ndarray      # n·ĥ, (N,)
    cos_spot: np.ndarray     # -VP̂·ŝ (before any clamping), (N,); 1 for non-spot lights
    factor: np.ndarray       # att · spot as GL 2.1 specifies it, (N,)
    spec_product: np.ndarray  # s_cm * s_cli RGB, (N,3)
    light: st.Light
    positional: bool


@dataclass
class FaceGeometry:
    lights: list[LightGeometry]
    shininess: float | np.ndarray  # (N,) where glMaterial changes it per vertex
    key_shininess_zero: bool  # Mesa's state key bit material_shininess_is_zero


def face_geometry(scene: Scene, obj: SceneObject, face: str = "front") -> FaceGeometry:
    mesh = obj.mesh()
    m = scene.object_modelview(obj)
    homo = np.hstack([mesh.positions, np.ones((len(mesh.positions), 1))]) @ m.T
    pos = homo[:, :3] / homo[:, 3:]
    inv = np.linalg.inv(m)[:3, :3]
    normal = mesh.normals @ inv  # n' = n M^-1 as a row vector (§2.11.3)
    if scene.normal_mode == "rescale":
        normal = normal / np.linalg.norm(inv[2])
    elif scene.normal_mode == "normalize":
        normal = _normalise(normal)
    if face == "back":
        normal = -normal
    pair = scene.material_pair(obj.material)
    mat = pair.front if face == "front" else pair.back
    vertex = (mesh.vertex_materials or {}).get(face, {})
    colors = mesh.colors if mesh.colors is not None else np.tile(np.array(obj.color, float), (len(pos), 1))
    if scene.color_material.tracks(face, "specular"):
        mat_spec = colors[:, :3]
    else:
        mat_spec = vertex["specular"][:, :3] if "specular" in vertex else np.tile(mat.specular[:3], (len(pos), 1))
    shininess = vertex.get("shininess", mat.shininess)
    two = scene.light_model.two_side

    def zero(f, m):
        v = (mesh.vertex_materials or {}).get(f, {})
        return bool(np.all(v["shininess"] == 0.0)) if "shininess" in v else m.shininess == 0.0
    key_zero = zero("front", pair.front) and (not two or zero("back", pair.back))
    out = []
    n_len = np.linalg.norm(normal, axis=1)
    for sl in scene.lights if scene.lighting else []:
        light = sl.light
        if not light.enabled:
            continue
        mv = scene.light_modelview(sl)
        p = mv @ np.array(light.position)
        if p[3] == 0.0:
            vp = np.tile(_normalise(p[:3]), (len(pos), 1))
            att = np.ones(len(pos))
        else:
            vp = p[:3] / p[3] - pos
            d = np.linalg.norm(vp, axis=1)
            vp = vp / d[:, None]
            k0, k1, k2 = light.constant_attenuation, light.linear_attenuation, light.quadratic_attenuation
            att = 1.0 / (k0 + k1 * d + k2 * d * d)
        if light.spot_cutoff != 180.0:
            sdir = _normalise(mv[:3, :3] @ np.array(light.spot_direction))
            cos_spot = -(vp @ sdir)
            cos_cut = 0.0 if light.spot_cutoff == 90.0 else math.cos(math.radians(light.spot_cutoff))
            clamped = np.maximum(cos_spot, 0.0)  # the ⊙ of eq. 2.5
            spot = np.where(clamped >= cos_cut, np.power(clamped, light.spot_exponent), 0.0)
        else:
            cos_spot = np.ones(len(pos))
            spot = np.ones(len(pos))
        eye = _normalise(-pos) if scene.light_model.local_viewer else np.array([0.0, 0.0, 1.0])
        h = _normalise(vp + eye)
        out.append(LightGeometry(np.einsum("ij,ij->i", normal, vp), n_len, np.einsum("ij,ij->i", normal, h),
                                 cos_spot, att * spot, mat_spec * np.array(light.specular[:3]), light, p[3] != 0.0))
    return FaceGeometry(out, shininess, key_zero)


def _spec_size(lg: LightGeometry) -> np.ndarray:
    return np.abs(lg.factor) * np.abs(lg.spec_product).max(axis=1)


def rule_shininess0_lit(g: FaceGeometry) -> np.ndarray:
    """'shininess-0 specular under attenuated or spot lights': Mesa's key has shininess zero
    (front, and back if two-sided) and the light is a spot, or positional with attenuation
    k != (1,0,0): the specular coefficient is (n·VP̂)^(n·VP̂) where GL says 0⁰ = 1."""
    bad = np.zeros(len(g.lights[0].n_dot_vp) if g.lights else 0, dtype=bool)
    if not g.key_shininess_zero:
        return bad
    for lg in g.lights:
        li = lg.light
        if not (li.spot_cutoff != 180.0 or (lg.positional and li.attenuated)):
            continue
        x = lg.n_dot_vp
        with np.errstate(divide="ignore", invalid="ignore"):
            mesa = np.where(x > 0, np.power(np.maximum(x, 0.0), np.clip(x, -128, 128)), 0.0)
        diff = np.abs(np.where(x > 0, 1.0, 0.0) - mesa) * _spec_size(lg)
        bad |= diff > NEGLIGIBLE
    return bad


def rule_pow_zero_zero(g: FaceGeometry) -> np.ndarray:
    """'pow(0,0) on llvmpipe': this face's shininess is 0 but Mesa's key is not (the other
    face of a two-sided material has shininess != 0), so LIT's pow(max(n·ĥ,0), 0) runs and
    llvmpipe returns 0 for base 0 (n·ĥ <= 0, within a float tie) where GL says 0⁰ = 1."""
    bad = np.zeros(len(g.lights[0].n_dot_vp) if g.lights else 0, dtype=bool)
    if g.key_shininess_zero or np.all(g.shininess != 0.0):
        return bad
    for lg in g.lights:
        hit = (lg.n_dot_vp > 0) & (lg.n_dot_h < TIE_EPS * np.maximum(lg.n_len, 1e-30))
        bad |= hit & (_spec_size(lg) > NEGLIGIBLE)
    return bad


def rule_terminator_tie(g: FaceGeometry) -> np.ndarray:
    """'terminator tie': |n·VP̂| < 1e-5·|n| for a light whose specular term is not negligible
    there: f_i (eq. 2.2) switches the specular term on or off on the sign of n·VP̂, which
    float32 and float64 may see differently."""
    bad = np.zeros(len(g.lights[0].n_dot_vp) if g.lights else 0, dtype=bool)
    for lg in g.lights:
        near = np.abs(lg.n_dot_vp) < TIE_EPS * np.maximum(lg.n_len, 1e-30)
        with np.errstate(divide="ignore"):
            coef = np.where(np.asarray(g.shininess) == 0.0, 1.0, np.power(np.maximum(lg.n_dot_h, 0.0), g.shininess))
        bad |= near & (coef * _spec_size(lg) > NEGLIGIBLE)
    return bad


def rule_spot_cutoff_tie(g: FaceGeometry) -> np.ndarray:
    """'spot cutoff boundary': |cos_spot - cos_cutoff| < 1e-5 for a spot light; GL includes the
    boundary (>=), Mesa compares strictly in float32 against cosf(cutoff)."""
    bad = np.zeros(len(g.lights[0].n_dot_vp) if g.lights else 0, dtype=bool)
    for lg in g.lights:
        if lg.light.spot_cutoff == 180.0:
            continue
        cos_cut = 0.0 if lg.light.spot_cutoff == 90.0 else math.cos(math.radians(lg.light.spot_cutoff))
        bad |= np.abs(lg.cos_spot - cos_cut) < TIE_EPS
    return bad


def rule_spot90_back(g: FaceGeometry) -> np.ndarray:
    """'90° spot back half-space': cutoff 90 and exponent 0. Eq. 2.5 compares P_pliV̂ ⊙ ŝ (clamped
    at 0) with cos 90° = 0, so GL puts every vertex inside the cone with spot = 0⁰ = 1; Mesa
    gives 0 where -VP̂·ŝ <= 0 (behind the spot's plane)."""
    bad = np.zeros(len(g.lights[0].n_dot_vp) if g.lights else 0, dtype=bool)
    for lg in g.lights:
        if lg.light.spot_cutoff == 90.0 and lg.light.spot_exponent == 0.0:
            bad |= lg.cos_spot <= 0.0
    return bad


def rule_back_color_material(scene: Scene, face: str, n: int) -> np.ndarray:
    """'ColorMaterial(GL_BACK) back colours': two-sided lighting with glColorMaterial(GL_BACK,
    mode) for any mode but GL_EMISSION, and at least one light on. Mesa's back-face colour is
    then wrong in green and blue (measured, unclamped: the right colour swizzled .xxww; with
    GL_CLAMP_VERTEX_COLOR on, other garbage, e.g. (r, 1, 1)), even with every light colour zero.
    Every vertex's back colour; front colours, GL_FRONT and GL_FRONT_AND_BACK tracking, and
    GL_EMISSION tracking are unaffected."""
    cm = scene.color_material
    on = (face == "back" and scene.lighting and scene.light_model.two_side and cm.enabled and cm.face == "back"
          and cm.mode != "emission" and any(sl.light.enabled for sl in scene.lights))
    return np.full(n, on)


DEPARTURES = {
    "shininess-0 specular under attenuated or spot lights": rule_shininess0_lit,
    "pow(0,0) on llvmpipe": rule_pow_zero_zero,
    "terminator tie": rule_terminator_tie,
    "spot cutoff boundary": rule_spot_cutoff_tie,
    "90-degree spot back half-space": rule_spot90_back,
}
def rule_back_vertex_material(scene: Scene, obj: SceneObject, face: str, n: int) -> np.ndarray:
    """'glMaterial(GL_BACK) per vertex back colours': the same Mesa bug as ColorMaterial(GL_BACK),
    reached by glMaterial(GL_BACK, GL_AMBIENT / GL_DIFFUSE / GL_SPECULAR) between vertices (both
    feed the back material from a per-vertex attribute): two-sided lighting, one light on, and
    every back colour comes out swizzled .xxww (measured; GL_EMISSION per vertex is right, as is
    every front channel and per-vertex shininess)."""
    back = (obj.mesh().vertex_materials or {}).get("back", {})
    on = (face == "back" and scene.lighting and scene.light_model.two_side
          and any(ch in back for ch in ("ambient", "diffuse", "specular"))
          and any(sl.light.enabled for sl in scene.lights))
    return np.full(n, on)


SCENE_DEPARTURES = {
    "ColorMaterial(GL_BACK) back colours": lambda scene, obj, face, n: rule_back_color_material(scene, face, n),
    "glMaterial(GL_BACK) per vertex back colours": rule_back_vertex_material,
}
RULE_NAMES = tuple(DEPARTURES) + tuple(SCENE_DEPARTURES)


def departures(scene: Scene, obj: SceneObject, face: str = "front") -> dict[str, np.ndarray]:
    """{rule name: (N,) bool} for one object and face; all False when lighting is off."""
    n = len(obj.mesh().positions)
    if not scene.lighting:
        out = {name: np.zeros(n, dtype=bool) for name in DEPARTURES}
    else:
        g = face_geometry(scene, obj, face)
        out = {name: (rule(g) if g.lights else np.zeros(n, dtype=bool)) for name, rule in DEPARTURES.items()}
    for name, rule in SCENE_DEPARTURES.items():
        out[name] = rule(scene, obj, face, n)
    return out
