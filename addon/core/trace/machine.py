"""GL 2.1's fixed-function state machine replayed over a trace's calls.

Every call is executed in order, from the first call of the trace (state carries over frames);
draws are recorded only inside the frame being imported. What each draw saw is snapshotted at
the draw (GL is a state machine: §2.14 lighting, §2.11 matrices, §3.5.1 culling, §2.14.7 shade
model). Display lists (§5.4) hold the calls compiled between glNewList and glEndList; vertex
array draws inside a list are resolved when compiled, as GL dereferences the arrays then.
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

ATTRIB_GROUPS = {  # glPushAttrib bits -> the parts of the state they save (§6.1.14, Table 6.x)
    "GL_CURRENT_BIT": ("color", "normal"), "GL_LIGHTING_BIT": ("lights", "touched", "model", "material",
                                                               "material_version", "cm_face", "cm_mode",
                                                               "shade_model"),
    "GL_POLYGON_BIT": ("front_face", "cull_mode", "poly_mode"), "GL_TRANSFORM_BIT": ("matrix_mode",),
    "GL_VIEWPORT_BIT": ("viewport",), "GL_EVAL_BIT": ("maps1", "maps2", "grid1", "grid2"),
    "GL_DEPTH_BUFFER_BIT": ("depth",), "GL_COLOR_BUFFER_BIT": ("clear_color",)}
ATTRIB_CAPS = {"GL_LIGHTING_BIT": lambda c: c in ("GL_LIGHTING", "GL_COLOR_MATERIAL") or c.startswith("GL_LIGHT"),
               "GL_POLYGON_BIT": lambda c: c in ("GL_CULL_FACE", "GL_POLYGON_SMOOTH", "GL_POLYGON_STIPPLE")
               or c.startswith("GL_POLYGON_OFFSET"),
               "GL_TRANSFORM_BIT": lambda c: c in ("GL_NORMALIZE", "GL_RESCALE_NORMAL") or c.startswith("GL_CLIP_PLANE"),
               "GL_EVAL_BIT": lambda c: c.startswith(("GL_MAP1", "GL_MAP2")) or c == "GL_AUTO_NORMAL",
               "GL_DEPTH_BUFFER_BIT": lambda c: c == "GL_DEPTH_TEST",
               "GL_COLOR_BUFFER_BIT": lambda c: c in ("GL_BLEND", "GL_ALPHA_TEST", "GL_COLOR_LOGIC_OP", "GL_DITHER"),
               "GL_FOG_BIT": lambda c: c == "GL_FOG",
               "GL_TEXTURE_BIT": lambda c: c.startswith("GL_TEXTURE"),
               "GL_SCISSOR_BIT": lambda c: c == "GL_SCISSOR_TEST",
               "GL_STENCIL_BUFFER_BIT": lambda c: c == "GL_STENCIL_TEST",
               "GL_ENABLE_BIT": lambda c: True}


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


def _floats(call: Call) -> list:
    vals = list(call.args.values())
    if len(vals) == 1 and isinstance(vals[0], list):
        vals = vals[0]
    return vals


class Machine:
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
                               self.viewport, state, stream is not None))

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

    def _glPushAttrib(self, call):
        mask = call.arg(0)
        mask = mask if isinstance(mask, tuple) else (mask,)
        if "GL_ALL_ATTRIB_BITS" in mask or mask == (0xFFFFFFFF,):
            mask = tuple(ATTRIB_CAPS) + tuple(ATTRIB_GROUPS)
        saved = {}
        for bit in mask:
            for attr in ATTRIB_GROUPS.get(bit, ()):
                saved[attr] = self._get(attr)
        caps = [ATTRIB_CAPS[b] for b in mask if b in ATTRIB_CAPS]
        self.attrib_stack.append((saved, caps, set(self.enabled)))

    def _glPopAttrib(self, call):
        if not self.attrib_stack:
            return
        saved, caps, enabled = self.attrib_stack.pop()
        for attr, value in saved.items():
            self._set(attr, value)
        for cap in set(self.enabled) | enabled:
            if any(f(cap) for f in caps):
                (self.enabled.add if cap in enabled else self.enabled.discard)(cap)

    _LT = ("color", "normal", "lights", "touched", "model", "material", "material_version", "cm_face", "cm_mode",
           "shade_model")

    def _get(self, attr):
        import copy
        if attr in self._LT:
            return copy.copy(getattr(self.lt, attr))
        if attr == "matrix_mode":
            return self.mx.mode
        return copy.copy(getattr(self, attr))

    def _set(self, attr, value):
        if attr in self._LT:
            setattr(self.lt, attr, value)
        elif attr == "matrix_mode":
            self.mx.mode = value
        else:
            setattr(self, attr, value)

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

    # --- vertex arrays (§2.8) ---
    def _pointer(self, call):
        key, arr = arrays.pointer(call, self.blobs, self.bound["GL_ARRAY_BUFFER"])
        self.client[key] = arr

    _glVertexPointer = _glNormalPointer = _glColorPointer = _pointer
    _glVertexPointerEXT = _glNormalPointerEXT = _glColorPointerEXT = _pointer

    def _glInterleavedArrays(self, call):
        arrs, enabled = arrays.interleaved(call, self.blobs, self.bound["GL_ARRAY_BUFFER"])
        self.client.update(arrs)
        for key in ("GL_VERTEX_ARRAY", "GL_NORMAL_ARRAY", "GL_COLOR_ARRAY", "GL_TEXTURE_COORD_ARRAY",
                    "GL_INDEX_ARRAY", "GL_EDGE_FLAG_ARRAY"):
            (self.client_enabled.add if key in enabled else self.client_enabled.discard)(key)

    def _glMultiDrawArrays(self, call):
        """§2.8: DrawArrays once per (first, count) pair."""
        a = list(call.args.values())
        mode, firsts, counts, n = a[0], a[1], a[2], int(a[3])
        for first, count in list(zip(firsts, counts))[:n]:
            self._array_draw(call, mode, np.arange(int(first), int(first) + int(count), dtype=np.int64))

    _glMultiDrawArraysEXT = _glMultiDrawArrays

    # --- buffer objects (GL 1.5 §2.9): their data from glBufferData / glBufferSubData blobs ---
    def _glBindBuffer(self, call):
        target, buffer = call.arg(0), call.arg(1)
        if target in self.bound:
            self.bound[target] = int(buffer or 0)

    _glBindBufferARB = _glBindBuffer

    def _glBufferData(self, call):
        a = list(call.args.values())
        target, size, data = a[0], int(a[1]), a[2]
        name = self.bound.get(target, 0)
        if not name:
            return
        from .values import Blob
        self.buffers[name] = bytearray(self.blobs.read(call, data)) if isinstance(data, Blob) else bytearray(size)

    _glBufferDataARB = _glBufferData

    def _glBufferSubData(self, call):
        a = list(call.args.values())
        target, offset, size, data = a[0], int(a[1]), int(a[2]), a[3]
        name = self.bound.get(target, 0)
        from .values import Blob
        if name in self.buffers and isinstance(data, Blob):
            self.buffers[name][offset:offset + size] = self.blobs.read(call, data)[:size]

    _glBufferSubDataARB = _glBufferSubData

    def _glMapBuffer(self, call):
        if self.recording:
            self.left.add("glMapBuffer (mapped buffer writes are not read)", call.no)

    _glMapBufferARB = _glMapBufferRange = _glMapBuffer

    def _fetch(self, index: np.ndarray, call):
        def get(key, normalized):
            if key not in self.client_enabled:
                return None
            arr = self.client.get(key)
            if arr is not None and arr.buffer:
                if arr.buffer not in self.buffers:
                    raise TraceError(f"call {call.no} {call.name}: {key} points into buffer {arr.buffer}, "
                                     f"which glBufferData never filled")
                from dataclasses import replace
                arr = replace(arr, data=bytes(self.buffers[arr.buffer][arr.offset:]))
            if arr is None or arr.data is None:
                raise TraceError(f"call {call.no} {call.name}: {key} is enabled but its data is neither "
                                 f"client memory in the trace nor a buffer object")
            return arr.fetch(index, normalized)

        pos, nrm, col = get("GL_VERTEX_ARRAY", False), get("GL_NORMAL_ARRAY", True), get("GL_COLOR_ARRAY", True)
        if pos is not None and pos.shape[1] < 4:
            pos = np.hstack([pos, np.tile([0.0, 1.0][pos.shape[1] - 2:], (len(pos), 1))])
        if col is not None and col.shape[1] == 3:
            col = np.hstack([col, np.ones((len(col), 1))])
        return pos, nrm, col

    def _array_draw(self, call, mode, index):
        self.lt.pending = set()
        if self.compiling is None and not self.recording:
            return
        self._synthetic(self._arrays_call(call, mode, index))

    def _arrays_call(self, call, mode, index) -> Call:
        """An array draw with its data: each element fetched once, `stream` its order (§2.8)."""
        elements, stream = np.unique(index, return_inverse=True)
        pos, nrm, col = self._fetch(elements, call)
        return Call(call.no, "__arrays", "", {"mode": mode, "pos": pos, "nrm": nrm, "col": col,
                                              "stream": stream.reshape(-1),
                                              "indexed": call.name in ("glDrawElements", "glDrawRangeElements")})

    def _resolved(self, call: Call) -> Call:
        """The call as a display list keeps it: array draws with their data (§5.4)."""
        name = call.name
        if name in ("glDrawArrays", "glDrawElements", "glDrawRangeElements"):
            return self._arrays_call(call, call.args.get("mode"), self._indices(call))
        if name in ("glMultiDrawArrays", "glMultiDrawArraysEXT"):
            a = list(call.args.values())
            parts = [self._arrays_call(Call(call.no, "glDrawArrays", "", {}), a[0],
                                       np.arange(int(f), int(f) + int(c), dtype=np.int64))
                     for f, c in list(zip(a[1], a[2]))[:int(a[3])]]
            return Call(call.no, "__group", "", {"calls": parts})
        if name == "glArrayElement":
            pos, nrm, col = self._fetch(self._indices(call), call)
            return Call(call.no, "__arrays", "", {"pos": pos, "nrm": nrm, "col": col, "element": True})
        return call

    def _indices(self, call) -> np.ndarray:
        a = call.args
        if call.name == "glDrawArrays":
            return np.arange(int(a["first"]), int(a["first"]) + int(a["count"]), dtype=np.int64)
        if call.name == "glArrayElement":
            return np.array([int(call.arg(0))], dtype=np.int64)
        element = self.bound["GL_ELEMENT_ARRAY_BUFFER"]
        return arrays.indices(call, self.blobs, self.buffers.get(element) if element else None)

    def _glDrawArrays(self, call):
        self._array_draw(call, call.args["mode"], self._indices(call))

    _glDrawElements = _glDrawRangeElements = _glDrawArrays

    def _glArrayElement(self, call):
        pos, nrm, col = self._fetch(self._indices(call), call)
        self._element(pos, nrm, col, call)

    def _element(self, pos, nrm, col, call):
        if col is not None:
            self.set_color(tuple(col[0]))
        if nrm is not None:
            self.lt.normal = tuple(nrm[0])
        if pos is not None:
            self.vertex(tuple(pos[0]), self.lt.normal, self.lt.color, call)

    def _synthetic(self, call):
        a = call.args
        if "calls" in a:
            for c in a["calls"]:
                self._synthetic(c)
            return
        if a.get("element"):
            return self._element(a["pos"], a["nrm"], a["col"], call)
        pos = a["pos"]
        if pos is None or not self.recording:
            return
        n = len(pos)
        nrm = a["nrm"] if a["nrm"] is not None else np.tile(self.lt.normal, (n, 1))
        col = a["col"]
        if col is not None and "GL_COLOR_MATERIAL" in self.enabled:
            saved = (self.lt.color, self.lt.material, self.lt.material_version)
            mats = []
            for c in col:
                self.set_color(tuple(c))
                mats.append(self.lt.material)
            self.lt.color, self.lt.material, self.lt.material_version = saved
        else:
            col = np.tile(self.lt.color, (n, 1)) if col is None else col
            mats = [self.lt.material] * n
        self.draw(call.no, a["mode"], pos, nrm, col, mats, a["stream"], own_colors=a["col"] is not None,
                  indexed=a["indexed"])

    # --- display lists (§5.4) ---
    def _glNewList(self, call):
        self.compiling = (int(call.arg(0)), call.arg(1) == "GL_COMPILE_AND_EXECUTE", [])

    def _glEndList(self, call):
        if self.compiling is not None:
            number, _, calls = self.compiling
            self.lists[number] = calls
            self.compiling = None

    def _glListBase(self, call):
        self.list_base = int(call.arg(0))

    def _glCallList(self, call):
        self.call_list(int(call.arg(0)), call)

    def call_list(self, number, call):
        if number not in self.lists:
            return
        if self.depth_of_lists >= 64:  # GL_MAX_LIST_NESTING
            return
        self.depth_of_lists += 1
        try:
            for c in self.lists[number]:
                self._run(c)
        finally:
            self.depth_of_lists -= 1

    def _glCallLists(self, call):
        a = call.args
        lists = a.get("lists")
        n, kind = int(a.get("n", 0)), a.get("type")
        if isinstance(lists, list):
            numbers = lists[:n]
        elif isinstance(lists, str):
            numbers = [ord(ch) for ch in lists[:n]]
        else:
            from .values import Blob
            if not isinstance(lists, Blob):
                raise TraceError(f"call {call.no} glCallLists: cannot read its list numbers ({lists!r})")
            data = self.blobs.read(call, lists)
            dt = {"GL_UNSIGNED_BYTE": "u1", "GL_BYTE": "i1", "GL_UNSIGNED_SHORT": "<u2", "GL_SHORT": "<i2",
                  "GL_UNSIGNED_INT": "<u4", "GL_INT": "<i4", "GL_FLOAT": "<f4"}.get(kind, "u1")
            numbers = np.frombuffer(data, dtype=dt, count=n).tolist()
        for k in numbers:
            self.call_list(self.list_base + int(k), call)

    # --- evaluators (§5.1) ---
    def _glMap1f(self, call):
        got = evl.map_from_call(call)
        if got:
            target, m = got
            (self.maps1 if call.name.startswith("glMap1") else self.maps2)[target] = m

    _glMap1d = _glMap2f = _glMap2d = _glMap1f

    def _glMapGrid1f(self, call):
        un, u1, u2 = list(call.args.values())
        self.grid1 = (int(un), float(u1), float(u2))

    _glMapGrid1d = _glMapGrid1f

    def _glMapGrid2f(self, call):
        un, u1, u2, vn, v1, v2 = list(call.args.values())
        self.grid2 = (int(un), float(u1), float(u2), int(vn), float(v1), float(v2))

    _glMapGrid2d = _glMapGrid2f

    def eval_points(self, coords: np.ndarray):
        """(positions (K, 4), normals (K, 3), colours (K, 4) or None) of EvalCoord at each row
        of `coords` ((K, 1) or (K, 2)), or None without an enabled vertex map (§5.1)."""
        e = self.enabled
        two = coords.shape[1] == 2
        maps, prefix = (self.maps2, "GL_MAP2_") if two else (self.maps1, "GL_MAP1_")

        def active(kind):
            return maps.get(prefix + kind) if prefix + kind in e else None

        def value(m):
            return evl.eval2(m, coords[:, 0], coords[:, 1]) if two else evl.eval1(m, coords[:, 0])

        vmap = active("VERTEX_4") or active("VERTEX_3")
        if vmap is None:
            return None
        k = len(coords)
        cmap = active("COLOR_4")
        colors = value(cmap) if cmap is not None else None
        if two and "GL_AUTO_NORMAL" in e:
            p, pu, pv = evl.eval2(vmap, coords[:, 0], coords[:, 1], derivatives=True)
            normals = evl.auto_normal(p, pu, pv)
        else:
            p = value(vmap)
            nmap = active("NORMAL")
            normals = value(nmap) if nmap is not None else np.tile(self.lt.normal, (k, 1))
        pos = p if p.shape[1] == 4 else np.hstack([p, np.ones((k, 1))])
        return pos, normals, colors

    def eval_coord(self, call, coords):
        got = self.eval_points(np.array([coords], dtype=float))
        if got is None:
            return  # no vertex map enabled: EvalCoord does nothing (§5.1)
        pos, normals, colors = got
        color = self.lt.color
        saved = (self.lt.color, self.lt.material, self.lt.material_version, self.cm_fresh)
        if colors is not None:
            color = tuple(float(x) for x in colors[0])
            self.set_color(color)
        self.vertex(tuple(pos[0]), tuple(normals[0]), color, call)
        if colors is not None:  # the evaluated colour is not the current colour afterwards
            self.lt.color, self.lt.material, self.lt.material_version, self.cm_fresh = saved

    def _glEvalMesh2(self, call):
        """§5.1 defines GL_FILL as a GL_QUAD_STRIP per row; Mesa (vbo_exec_EvalMesh2) draws a
        GL_TRIANGLE_STRIP of the same vertices, which splits each cell along the other
        diagonal (and provokes flat shading per triangle): the strip Mesa draws is used, the
        frame GL drew being what the import must match. The grid is evaluated at once."""
        mode, i1, i2, j1, j2 = (int(v) if not isinstance(v, str) else v for v in call.args.values())
        self.lt.pending = set()
        if not self.recording:
            return
        if mode != "GL_FILL":
            self.left.add("lines" if mode == "GL_LINE" else "points", call.no)
            return
        if j2 <= j1 or i2 < i1:
            return
        i, j = np.meshgrid(np.arange(i1, i2 + 1), np.arange(j1, j2 + 1))  # (rows of v, columns of u)
        un, u1, u2, vn, v1, v2 = self.grid2
        coords = np.stack([i * (u2 - u1) / un + u1, j * (v2 - v1) / vn + v1], axis=-1).reshape(-1, 2)
        got = self.eval_points(coords)
        if got is None:
            return
        pos, normals, colors = got
        cols = i2 - i1 + 1
        strip_index = np.arange(cols)
        for row in range(j2 - j1):
            lo, hi = row * cols + strip_index, (row + 1) * cols + strip_index
            order = np.stack([lo, hi], axis=1).reshape(-1)  # (u_i, v_j), (u_i, v_j+1), ...
            col = colors[order] if colors is not None else np.tile(self.lt.color, (len(order), 1))
            if colors is not None and "GL_COLOR_MATERIAL" in self.enabled:
                saved = (self.lt.color, self.lt.material, self.lt.material_version, self.cm_fresh)
                mats = []
                for c in col:
                    self.set_color(tuple(c))
                    mats.append(self.lt.material)
                self.lt.color, self.lt.material, self.lt.material_version, self.cm_fresh = saved
            else:
                mats = [self.lt.material] * len(order)
            self.draw(call.no, "GL_TRIANGLE_STRIP", pos[order], normals[order], col, mats,
                      own_colors=colors is not None)

    def _glEvalMesh1(self, call):
        if self.recording:
            mode = call.arg(0)
            self.left.add("points" if mode == "GL_POINT" else "lines", call.no)
