"""Vertex arrays in client memory (GL 2.1 §2.8), their data read from apitrace's blobs.

apitrace records a pointer into client memory as a fake gl*Pointer call just before each draw
that uses it, with the bytes the draw reads as a blob. DrawArrays, DrawElements,
DrawRangeElements and ArrayElement are GL's ArrayElement sequences (§2.8): each enabled array
gives the colour, normal and vertex of element i; integer colours and normals map to [-1, 1]
or [0, 1] as Table 2.9 says.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import TraceError

DTYPES = {"GL_FLOAT": "<f4", "GL_DOUBLE": "<f8", "GL_INT": "<i4", "GL_UNSIGNED_INT": "<u4", "GL_SHORT": "<i2",
          "GL_UNSIGNED_SHORT": "<u2", "GL_BYTE": "i1", "GL_UNSIGNED_BYTE": "u1"}
POINTERS = {"glVertexPointer": "GL_VERTEX_ARRAY", "glNormalPointer": "GL_NORMAL_ARRAY",
            "glColorPointer": "GL_COLOR_ARRAY", "glTexCoordPointer": "GL_TEXTURE_COORD_ARRAY",
            "glSecondaryColorPointer": "GL_SECONDARY_COLOR_ARRAY", "glFogCoordPointer": "GL_FOG_COORD_ARRAY",
            "glEdgeFlagPointer": "GL_EDGE_FLAG_ARRAY", "glIndexPointer": "GL_INDEX_ARRAY"}


@dataclass
class ClientArray:
    size: int
    dtype: str
    stride: int
    data: bytes | None  # None: the pointer is not client memory the trace holds
    call_no: int
    buffer: int = 0  # a buffer object (GL 1.5 §2.9) the pointer is an offset into; 0: client memory
    offset: int = 0

    def fetch(self, index: np.ndarray, normalized: bool) -> np.ndarray:
        """(len(index), size) float64 values of the elements `index`."""
        dt = np.dtype(self.dtype)
        stride = self.stride or self.size * dt.itemsize
        raw = np.frombuffer(self.data, dtype=np.uint8)
        need = int(index.max()) * stride + self.size * dt.itemsize if len(index) else 0
        if need > len(raw):
            raise TraceError(f"call {self.call_no}: the array's blob holds {len(raw)} bytes, "
                             f"the draw reads {need}")
        offsets = index[:, None] * stride + np.arange(self.size * dt.itemsize)[None, :]
        values = raw[offsets].copy().view(dt).reshape(len(index), self.size).astype(np.float64)
        if normalized and dt.kind in "iu":
            bits = 8 * dt.itemsize
            if dt.kind == "u":
                values /= 2.0 ** bits - 1
            else:
                values = (2 * values + 1) / (2.0 ** bits - 1)
        return values


def offset_of(value) -> int:
    """A pointer argument read as an offset into a buffer object (NULL = 0)."""
    from .values import Pointer
    if value is None:
        return 0
    if isinstance(value, Pointer):
        return value.address
    if isinstance(value, int):
        return value
    raise TraceError(f"cannot read {value!r} as a buffer offset")


def pointer(call, blobs, array_buffer: int = 0) -> tuple[str, ClientArray]:
    """The array a gl*Pointer call sets: client memory (a blob), or an offset into the buffer
    object bound to GL_ARRAY_BUFFER (§2.9.1: the pointer is then an offset)."""
    a = call.args
    if call.name.startswith("glNormalPointer"):
        size, dtype = 3, a.get("type")
    else:
        size, dtype = a.get("size", 1), a.get("type", "GL_UNSIGNED_BYTE")
    name = call.name[:-3] if call.name.endswith(("ARB", "EXT")) else call.name
    arr = ClientArray(int(size), DTYPES.get(dtype, "<f4"), int(a.get("stride", 0)), None, call.no)
    if array_buffer:
        arr.buffer, arr.offset = array_buffer, offset_of(a.get("pointer"))
    elif _is_blob(a.get("pointer")):
        arr.data = blobs.read(call, a["pointer"])
    return POINTERS[name], arr


def _is_blob(value) -> bool:
    from .values import Blob
    return isinstance(value, Blob)


def indices(call, blobs, element_buffer: bytes | None = None, part: int | None = None) -> np.ndarray:
    """The element numbers of a DrawElements / DrawRangeElements call: client memory (a blob),
    or, with a buffer bound to GL_ELEMENT_ARRAY_BUFFER, at an offset into its data. `part`:
    the draw of a glMultiDrawElements (its counts and indices are lists)."""
    a = call.args
    value, dtype, count = a.get("indices"), a.get("type"), a.get("count", 0)
    if part is not None:  # apitrace prints a one-element array as a pointer to it: &4, &blob(4)
        value = value if isinstance(value, list) else [value]
        count = count if isinstance(count, list) else [count]
        value, count = value[part], count[part]
    count = int(count)
    if isinstance(value, list):
        return np.array(value[:count], dtype=np.int64)
    if element_buffer is not None:
        data = bytes(element_buffer[offset_of(value):])
    elif not _is_blob(value):
        raise TraceError(f"call {call.no} {call.name}: its indices are neither client memory in the trace "
                         f"nor in a buffer object")
    else:
        data = blobs.read(call, value, part)
    dt = np.dtype(DTYPES.get(dtype, "<u4"))
    if len(data) < count * dt.itemsize:
        raise TraceError(f"call {call.no} {call.name}: its index blob holds {len(data)} bytes, "
                         f"{count} indices need {count * dt.itemsize}")
    return np.frombuffer(data, dtype=dt, count=count).astype(np.int64)


# glInterleavedArrays formats (§2.8, Table 2.5): texture coordinates, colour (size, type),
# normal, vertex size; components in that order, floats 4 bytes, GL_UNSIGNED_BYTE colours 4
INTERLEAVED = {
    "GL_V2F": (0, None, False, 2), "GL_V3F": (0, None, False, 3),
    "GL_C4UB_V2F": (0, (4, "GL_UNSIGNED_BYTE"), False, 2), "GL_C4UB_V3F": (0, (4, "GL_UNSIGNED_BYTE"), False, 3),
    "GL_C3F_V3F": (0, (3, "GL_FLOAT"), False, 3), "GL_N3F_V3F": (0, None, True, 3),
    "GL_C4F_N3F_V3F": (0, (4, "GL_FLOAT"), True, 3), "GL_T2F_V3F": (2, None, False, 3),
    "GL_T4F_V4F": (4, None, False, 4), "GL_T2F_C4UB_V3F": (2, (4, "GL_UNSIGNED_BYTE"), False, 3),
    "GL_T2F_C3F_V3F": (2, (3, "GL_FLOAT"), False, 3), "GL_T2F_N3F_V3F": (2, None, True, 3),
    "GL_T2F_C4F_N3F_V3F": (2, (4, "GL_FLOAT"), True, 3), "GL_T4F_C4F_N3F_V4F": (4, (4, "GL_FLOAT"), True, 4),
}


def interleaved(call, blobs, array_buffer: int = 0) -> tuple[dict, set]:
    """glInterleavedArrays: the arrays it sets ({key: ClientArray}) and the ones it enables
    (it disables the others, §2.8)."""
    a = list(call.args.values())
    fmt, stride, ptr = a[0], int(a[1]), a[2]
    if fmt not in INTERLEAVED:
        raise TraceError(f"call {call.no} glInterleavedArrays({fmt}): not a GL format")
    tex, color, normal, vsize = INTERLEAVED[fmt]
    csize = 0 if color is None else (4 if color[1] == "GL_UNSIGNED_BYTE" else 4 * color[0])
    total = 4 * tex + csize + (12 if normal else 0) + 4 * vsize
    stride = stride or total
    data, buffer, base = None, 0, 0
    if array_buffer:
        buffer, base = array_buffer, offset_of(ptr)
    elif _is_blob(ptr):
        data = blobs.read(call, ptr)
    out, offset = {}, 4 * tex

    def array(size, dtype, off):
        arr = ClientArray(size, DTYPES[dtype], stride, None if data is None else data[off:], call.no, buffer,
                          base + off)
        return arr

    if color is not None:
        out["GL_COLOR_ARRAY"] = array(color[0], color[1], offset)
        offset += csize
    if normal:
        out["GL_NORMAL_ARRAY"] = array(3, "GL_FLOAT", offset)
        offset += 12
    out["GL_VERTEX_ARRAY"] = array(vsize, "GL_FLOAT", offset)
    return out, set(out) | ({"GL_TEXTURE_COORD_ARRAY"} if tex else set())
