"""Vertex arrays (GL 2.1 §2.8) and buffer objects (GL 1.5 §2.9) as a trace draws with them:
gl*Pointer, glDrawArrays, glDrawElements, glDrawRangeElements, glArrayElement,
glMultiDrawArrays, glInterleavedArrays, glBindBuffer, glBufferData, glBufferSubData. Array
data is fetched once per element (arrays.ClientArray.fetch). A mixin of machine.Machine."""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from . import TraceError, arrays
from .dump import Call
from .values import Blob


class ArrayCalls:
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
        firsts, counts = (v if isinstance(v, list) else [v] for v in (firsts, counts))  # &4: one element
        for first, count in list(zip(firsts, counts))[:n]:
            self._array_draw(call, mode, np.arange(int(first), int(first) + int(count), dtype=np.int64))

    _glMultiDrawArraysEXT = _glMultiDrawArrays

    def _multi_elements(self, call) -> list:
        """§2.8: glMultiDrawElements is DrawElements once per (count, indices) pair."""
        element = self.bound["GL_ELEMENT_ARRAY_BUFFER"]
        n = int(call.args.get("drawcount", call.args.get("primcount", 0)))
        return [arrays.indices(call, self.blobs, self.buffers.get(element) if element else None, k) for k in range(n)]

    def _glMultiDrawElements(self, call):
        for index in self._multi_elements(call):
            self._array_draw(call, call.args["mode"], index)

    _glMultiDrawElementsEXT = _glMultiDrawElements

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
        self.buffers[name] = bytearray(self.blobs.read(call, data)) if isinstance(data, Blob) else bytearray(size)

    _glBufferDataARB = _glBufferData

    def _glBufferSubData(self, call):
        a = list(call.args.values())
        target, offset, size, data = a[0], int(a[1]), int(a[2]), a[3]
        name = self.bound.get(target, 0)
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
                                              "indexed": call.name in ("glDrawElements", "glDrawRangeElements",
                                                                         "glMultiDrawElements")})

    def _resolved(self, call: Call) -> Call:
        """The call as a display list keeps it: array draws with their data (§5.4)."""
        name = call.name
        if name in ("glDrawArrays", "glDrawElements", "glDrawRangeElements"):
            return self._arrays_call(call, call.args.get("mode"), self._indices(call))
        if name in ("glMultiDrawArrays", "glMultiDrawArraysEXT"):
            a = list(call.args.values())
            firsts, counts = (v if isinstance(v, list) else [v] for v in (a[1], a[2]))
            parts = [self._arrays_call(Call(call.no, "glDrawArrays", "", {}), a[0],
                                       np.arange(int(f), int(f) + int(c), dtype=np.int64))
                     for f, c in list(zip(firsts, counts))[:int(a[3])]]
            return Call(call.no, "__group", "", {"calls": parts})
        if name in ("glMultiDrawElements", "glMultiDrawElementsEXT"):
            parts = [self._arrays_call(call, call.args["mode"], index) for index in self._multi_elements(call)]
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

