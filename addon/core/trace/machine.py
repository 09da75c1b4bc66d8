"""GL 2.1's fixed-function state machine replayed over a trace's calls.

Every call is executed in order, from the first call of the trace (state carries over frames);
draws are recorded only inside the frame being imported. What each draw saw is snapshotted at
the draw (GL is a state machine: §2.14 lighting, §2.11 matrices, §3.5.1 culling, §2.14.7 shade
model). The calls of each part of GL live in mixins: array_calls (§2.8, §2.9), list_calls
(§5.4), eval_calls (§5.1), attribs (§6.1.14).
"""
from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from . import TraceError, arrays, assembly
from . import evaluators as evl
from .dump import Call
from .leftout import LeftOut
from .lighting import CM_FACE_NAMES, Lighting
from .matrices import MatrixStacks
from .array_calls import ArrayCalls
from .attribs import AttribCalls
from .eval_calls import EvalCalls
from .list_calls import ListCalls

_FAMILY = re.compile(r"^(glColor|glVertex|glNormal|glEvalCoord|glEvalPoint|glRect|glTexCoord|glSecondaryColor|"
                     r"glIndex|glRasterPos|glWindowPos|glMultiTexCoord|glFogCoord|glEdgeFlag)([1-4]?)"
                     r"(ub|us|ui|b|s|i|f|d)?(v?)(ARB|EXT)?$")
_UNSIGNED = {"ub": 255.0, "us": 65535.0, "ui": 4294967295.0}
_SIGNED = {"b": 255.0, "s": 65535.0, "i": 4294967295.0}

# calls that do not change what a frame's filled triangles show
IGNORED = re.compile(r"^(glX|wgl|egl|CGL|glGet|glIs|glGen|glDelete|glFlush|glFinish|glPixelStore|glHint|"
                     r"glReadPixels|glReadBuffer|glDrawBuffer|glClearDepth|glClearStencil|glClearIndex|glClearAccum|"
                     r"glLineWidth|glPointSize|glLineStipple|glPolygonStipple|glTexParameter|glTexEnv|glTexImage|"
                     r"glTexSubImage|glCopyTex|glBindTexture|glTexGen|glFog[fi]|glFogfv|glFogiv|glBlendFunc|"
                     r"glBlendEquation|glBlendColor|glAlphaFunc|glStencil|glPolygonOffset|glClipPlane|glScissor|"
                     r"glDepthRange|glLogicOp|glPixelZoom|glPixelTransfer|glPixelMap|glPrioritizeTextures|"
                     r"glAreTexturesResident|glActiveTexture|glClientActiveTexture|glSelectBuffer|glInitNames|"
                     r"glPushName|glPopName|glLoadName|glPassThrough|glDebugMessage|glObjectLabel|"
                     r"glPushDebugGroup|glPopDebugGroup|glTexCoordPointer|glLockArrays|glUnlockArrays|"
                     r"glPushClientAttrib|glPopClientAttrib|glSampleCoverage|glColorTable|glFrameTerminator|glUnmapBuffer)")
NOT_LISTED = re.compile(r"^(glGen|glIs|glGet|glDelete|glFlush|glFinish|glReadPixels|glPixelStore|glRenderMode|"
                        r"glSelectBuffer|glFeedbackBuffer|glEnableClientState|glDisableClientState|"
                        r"glPushClientAttrib|glPopClientAttrib|glX|wgl|egl|CGL|glNewList|glBindBuffer|glBufferData|"
                        r"glBufferSubData|glMapBuffer|glUnmapBuffer|glInterleavedArrays)|Pointer")

@dataclass
class Draw:
    """One draw as GL saw it: vertices (object coordinates), triangles, and the state."""

    call_no: int
    positions: np.ndarray  # (N, 4)
    normals: np.ndarray  # (N, 3)
    colors: np.ndarray  # (N, 4)
    materials: list  # per vertex, the material dict ({"front": {...}, "back": {...}}) current at it
    triangles: np.ndarray  # (T, 3), provoking vertex last
    modelview: np.ndarray
    projection: np.ndarray
    viewport: tuple
    state: dict
    shared: bool = False  # vertices already written once each (an array draw's elements)
    listed: bool = False  # drawn from a display list (call_no is the compiled call's)


def _floats(call: Call) -> list:
    """The numbers of a call, its vector arguments flattened (glColor3fv(v), glRectfv(v1, v2))."""
    out = []
    for v in call.args.values():
        out.extend(v if isinstance(v, list) else [v])
    return out


class Machine(AttribCalls, ArrayCalls, ListCalls, EvalCalls):
    def __init__(self, blobs=None):
        self.blobs = blobs
        self.mx = MatrixStacks()
        self.lt = Lighting()
        self.enabled = {"GL_DITHER", "GL_MULTISAMPLE"}
        self.front_face, self.cull_mode = "ccw", "back"
        self.poly_mode = {"front": "GL_FILL", "back": "GL_FILL"}
        self.depth = {"func": "GL_LESS", "mask": True, "color_mask": (True, True, True, True)}
        self.viewport = (0, 0, 0, 0)
        self.clear_color = (0.0, 0.0, 0.0, 0.0)
        self.frame_clear = None  # the clear colour of the frame's last colour clear
        self.client_enabled: set[str] = set()
        self.client: dict[str, arrays.ClientArray] = {}
        self.buffers: dict[int, bytearray] = {}  # buffer objects (GL 1.5 §2.9), their data
        self.bound = {"GL_ARRAY_BUFFER": 0, "GL_ELEMENT_ARRAY_BUFFER": 0}
        self.lists: dict[int, list] = {}
        self.compiling: tuple | None = None  # (list number, execute too, calls)
        self.list_base = 0
        self.maps1, self.maps2 = {}, {}
        self.grid1, self.grid2 = (1, 0.0, 1.0), (1, 0.0, 1.0, 1, 0.0, 1.0)
        self.prim = None  # (mode, call number, [vertices]) between glBegin and glEnd
        self.program = None  # (call number, name) of a bound shader program
        self.arb_programs: dict[str, int | None] = {}  # GL_*_PROGRAM_ARB -> the glEnable's call
        self.attrib_stack = []
        self.recording = False
        self.draws: list[Draw] = []
        self.left = LeftOut()
        self.depth_of_lists = 0
        # GL_COLOR_MATERIAL enabled and no glColor (or glColorMaterial) since: see _glEnable
        self.cm_fresh = False

    # --- the dispatch ---
    def execute(self, call: Call) -> None:
        if self.compiling is not None and call.name != "glEndList" and not NOT_LISTED.search(call.name):
            number, also, calls = self.compiling
            calls.append(self._resolved(call))
            if not also:
                return
        self._run(call)

    def _run(self, call: Call) -> None:
        name = call.name
        if name.startswith("__"):
            return self._synthetic(call)
        m = _FAMILY.match(name)
        if m:
            return self._family(call, m.group(1), m.group(3) or "f")
        handler = getattr(self, "_" + name, None)
        if handler is not None:
            return handler(call)
        if self.mx.call(call):
            return
        if IGNORED.match(name):
            if name.startswith(("glGet", "glFlush", "glFinish", "glReadPixels")) or "SwapBuffers" in name:
                self.lt.pending = set()  # Mesa flushes its current values there
            return
        if self.recording:
            self.left.add(f"other: {name}", call.no)

    # --- current values (§2.7) and vertices ---
    def _family(self, call: Call, family: str, kind: str) -> None:
        if family in ("glTexCoord", "glIndex", "glRasterPos", "glWindowPos", "glMultiTexCoord", "glFogCoord",
                      "glEdgeFlag", "glSecondaryColor"):
            return  # no effect on a filled, untextured triangle (textures are counted at draws)
        vals = [float(v) for v in _floats(call)]
        if family == "glColor":
            if kind in _UNSIGNED:
                vals = [v / _UNSIGNED[kind] for v in vals]
            elif kind in _SIGNED:
                vals = [(2 * v + 1) / _SIGNED[kind] for v in vals]
            self.set_color(tuple(vals[:4]) + (1.0,) * (4 - len(vals[:4])))
        elif family == "glNormal":
            if kind in _SIGNED:
                vals = [(2 * v + 1) / _SIGNED[kind] for v in vals]
            self.lt.normal = tuple(vals[:3])
        elif family == "glVertex":
            v = vals + [0.0, 1.0][len(vals) - 2:] if len(vals) < 4 else vals[:4]
            self.vertex(tuple(v), self.lt.normal, self.lt.color, call)
        elif family == "glEvalCoord":
            self.eval_coord(call, vals)
        elif family == "glEvalPoint":
            self.eval_coord(call, list(evl.grid_coord(self.grid1 if len(vals) == 1 else self.grid2, *vals)))
        elif family == "glRect":
            x1, y1, x2, y2 = vals[:4]
            self._begin_mode("GL_POLYGON", call)
            for x, y in ((x1, y1), (x2, y1), (x2, y2), (x1, y2)):
                self.vertex((x, y, 0.0, 1.0), self.lt.normal, self.lt.color, call)
            self._glEnd(call)

    def set_color(self, color: tuple) -> None:
        self.lt.color = color
        if "GL_COLOR_MATERIAL" in self.enabled:
            self.cm_fresh = False
            self.lt.track_color()

    def vertex(self, pos, normal, color, call) -> None:
        if self.prim is None:
            return  # a vertex outside glBegin/glEnd does nothing (§2.6.3)
        self.prim[2].append((pos, normal, color, self.lt.material))

    def _glBegin(self, call):
        self._begin_mode(call.arg(0), call)

    def _begin_mode(self, mode, call):
        if mode not in assembly.MODES:
            raise TraceError(f"call {call.no} glBegin({mode}): not a GL primitive")
        self.prim = (mode, call.no, [], self.lt.color)

    def _glEnd(self, call):
        if self.prim is None:
            return
        mode, no, verts, begin_color = self.prim
        self.prim = None
        if not verts:
            return
        pos = np.array([v[0] for v in verts], dtype=float)
        nrm = np.array([v[1] for v in verts], dtype=float)
        col = np.array([v[2] for v in verts], dtype=float)
        own = bool(np.any(col != np.asarray(begin_color)))
        self.draw(no, mode, pos, nrm, col, [v[3] for v in verts], own_colors=own)

    def draw(self, no, mode, pos, nrm, col, mats, stream=None, own_colors=False, indexed=False) -> None:
        """Record a primitive of the frame with the state it was drawn with. `own_colors`: the
        draw gave its vertices colours (glColor inside glBegin/glEnd, or a colour array);
        `indexed`: drawn by glDrawElements (Mesa then splits quads otherwise: assembly)."""
        if not self.recording:
            return
        if self.program is not None:
            raise TraceError(f"call {no} draws with a shader program bound ({self.program[1]} at call "
                             f"{self.program[0]}): only the fixed-function pipeline is imported")
        for cap, at in self.arb_programs.items():
            if at is not None:
                raise TraceError(f"call {no} draws with an assembly program (glEnable({cap}) at call {at}): "
                                 f"only the fixed-function pipeline is imported")
        if mode in assembly.LINE_MODES:
            return self.left.add("lines", no)
        if mode in assembly.POINT_MODES:
            return self.left.add("points", no)
        fill = [f for f in ("front", "back") if self.poly_mode[f] != "GL_FILL"]
        for f in fill:
            self.left.add("lines" if self.poly_mode[f] == "GL_LINE" else "points", no)
        if len(fill) == 2:
            return
        through = self.lt.shade_model == "flat" or indexed or self.depth_of_lists > 0
        tris = assembly.triangles(mode, len(pos) if stream is None else len(stream), through)
        if not len(tris):
            return
        if stream is not None:
            tris = stream[tris]
        self.left.draw(no, self.enabled, self.depth)
        state = self.state()
        if state["color_material"] and self.cm_fresh and not own_colors:
            state["color_material"] = None  # Mesa lights with the material it holds (see _glEnable)
        self.draws.append(Draw(no, pos, nrm, col, mats, tris, self.mx.modelview.copy(), self.mx.projection.copy(),
                               self.viewport, state, stream is not None, self.depth_of_lists > 0))

    def state(self) -> dict:
        e = self.enabled
        lt = self.lt
        return {
            "lighting": "GL_LIGHTING" in e, "shade_model": lt.shade_model,
            "normal_mode": "normalize" if "GL_NORMALIZE" in e else "rescale" if "GL_RESCALE_NORMAL" in e else "none",
            "front_face": self.front_face, "cull_face": self.cull_mode if "GL_CULL_FACE" in e else None,
            "color_material": {"face": lt.cm_face, "mode": lt.cm_mode} if "GL_COLOR_MATERIAL" in e else None,
            "light_model": dict(lt.model),
            "lights": {i: dict(light, enabled=f"GL_LIGHT{i}" in e) for i, light in enumerate(lt.lights)},
            "touched": frozenset(lt.touched),
        }

    # --- state calls ---
    def _glEnable(self, call, on=True):
        """glEnable(GL_COLOR_MATERIAL): GL 2.1 (§2.14.3) has the tracked material follow the
        current colour at all times, so enabling sets it to the current colour at once. Mesa
        (measured by hand: tests/trace_programs/colour_material.c, and single-call variants)
        does so except for a tracked value glMaterial set since the last draw (or glGet),
        which keeps its glMaterial value until the next glColor or glColorMaterial; a draw
        without colours of its own in between is lit with it. The import follows the frame
        Mesa drew: such a draw gets colour material off, with the material Mesa holds."""
        cap = call.arg(0)
        if cap in ("GL_VERTEX_PROGRAM_ARB", "GL_FRAGMENT_PROGRAM_ARB"):
            self.arb_programs[cap] = call.no if on else None
        if on:
            if cap == "GL_COLOR_MATERIAL" and cap not in self.enabled:
                kept = self.lt.tracked() & self.lt.pending
                self.lt.track_color(skip=kept)
                self.cm_fresh = bool(kept)
            self.enabled.add(cap)
        else:
            self.enabled.discard(cap)

    def _glDisable(self, call):
        self._glEnable(call, False)

    def _glEnableClientState(self, call):
        self.client_enabled.add(call.arg(0))

    def _glDisableClientState(self, call):
        self.client_enabled.discard(call.arg(0))

    def _glShadeModel(self, call):
        mode = call.arg(0)
        if mode in ("GL_FLAT", "GL_SMOOTH"):
            self.lt.shade_model = mode[3:].lower()

    def _glFrontFace(self, call):
        if call.arg(0) in ("GL_CW", "GL_CCW"):
            self.front_face = call.arg(0)[3:].lower()

    def _glCullFace(self, call):
        if call.arg(0) in CM_FACE_NAMES:
            self.cull_mode = CM_FACE_NAMES[call.arg(0)]

    def _glPolygonMode(self, call):
        face, mode = call.arg(0), call.arg(1)
        for f in {"GL_FRONT": ("front",), "GL_BACK": ("back",), "GL_FRONT_AND_BACK": ("front", "back")}.get(face, ()):
            self.poly_mode[f] = mode

    def _glDepthFunc(self, call):
        self.depth = dict(self.depth, func=call.arg(0))

    def _glDepthMask(self, call):
        self.depth = dict(self.depth, mask=bool(call.arg(0)) and call.arg(0) != "GL_FALSE")

    def _glColorMask(self, call):
        self.depth = dict(self.depth, color_mask=tuple(bool(v) and v != "GL_FALSE" for v in call.args.values()))

    def _glViewport(self, call):
        self.viewport = tuple(int(v) for v in call.args.values())

    def _glClearColor(self, call):
        self.clear_color = tuple(float(v) for v in call.args.values())

    def _glClear(self, call):
        """A colour clear inside the frame erases what was drawn before it: those draws are
        dropped (and counted); a depth-only clear between draws lets later draws cover earlier
        ones, which one depth buffer cannot hold (counted)."""
        mask = call.arg(0)
        mask = mask if isinstance(mask, tuple) else (mask,)
        if not self.recording:
            return
        if "GL_COLOR_BUFFER_BIT" in mask:
            if self.draws:
                self.left.add("draws erased by a later glClear", self.draws[0].call_no, len(self.draws))
                self.draws = []
            self.frame_clear = self.clear_color
        elif "GL_DEPTH_BUFFER_BIT" in mask and self.draws:
            self.left.add("depth cleared between draws", call.no)
        if "GL_ACCUM_BUFFER_BIT" in mask:
            self.left.add("accumulation", call.no)

    def _glLightf(self, call):
        self.lt.light(call, self.mx.modelview)

    _glLightfv = _glLighti = _glLightiv = _glLightf

    def _glLightModelf(self, call):
        self.lt.light_model(call)

    _glLightModelfv = _glLightModeli = _glLightModeliv = _glLightModelf

    def _glMaterialf(self, call):
        self.lt.set_material(call)

    _glMaterialfv = _glMateriali = _glMaterialiv = _glMaterialf

    def _glColorMaterial(self, call):
        if self.lt.color_material(call) and "GL_COLOR_MATERIAL" in self.enabled:
            self.lt.track_color()
            self.cm_fresh = False

    def _glUseProgram(self, call):
        prog = call.arg(0)
        self.program = None if prog in (0, None) else (call.no, call.name)

    _glUseProgramObjectARB = _glUseProgram

    def _glBindProgramARB(self, call):
        pass  # refused where it matters: a draw with GL_VERTEX_PROGRAM_ARB / GL_FRAGMENT_PROGRAM_ARB enabled

    # --- pixels and other drawing a scene cannot hold ---
    def _glBitmap(self, call):
        if self.recording:
            self.left.add("bitmaps", call.no)

    def _glDrawPixels(self, call):
        if self.recording:
            self.left.add("glDrawPixels", call.no)

    _glCopyPixels = _glDrawPixels

    def _glAccum(self, call):
        if self.recording:
            self.left.add("accumulation", call.no)
