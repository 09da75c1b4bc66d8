"""Working arrays kept between calls, one set per calling thread.

A render's arrays live only for the call; at its end glibc finds the top of its heap free
and hands it back to the system, and every page of the next call's arrays faults in again
(a 512² render of the bench sphere on its threads: ~5000 faults, 3-4 us each on a VM). A
buffer kept for the arrays that never leave a call (a rasteriser's per-primitive slots and
window coordinates, its buffer of winners, the shading planes) is faulted in once. It is kept
per thread (a thread's calls for one name never overlap), and not kept past KEEP_BYTES: the
bench sphere keeps 8.3 MB at 512², 22 MB at 1080p; a thread's buffers go with it."""
from __future__ import annotations

import threading

import numpy as np

KEEP_BYTES = 64 << 20
_ALIGN = 64
_LOCAL = threading.local()


def arrays(name: str, specs: list[tuple[tuple, type]]) -> list[np.ndarray]:
    """Uninitialised arrays of these (shape, dtype), carved from this thread's buffer `name`;
    valid until the next call for `name` in this thread."""
    sizes = [-(-int(np.prod(shape)) * np.dtype(dt).itemsize // _ALIGN) * _ALIGN for shape, dt in specs]
    total = sum(sizes)
    kept = getattr(_LOCAL, "buffers", None)
    if kept is None:
        kept = _LOCAL.buffers = {}
    buf = kept.get(name)
    if buf is None or len(buf) < total + _ALIGN:
        buf = np.empty(total + _ALIGN, np.uint8)
        if len(buf) <= KEEP_BYTES:
            kept[name] = buf
        else:
            kept.pop(name, None)
    out, at = [], -buf.ctypes.data % _ALIGN
    for (shape, dt), size in zip(specs, sizes):
        n = int(np.prod(shape)) * np.dtype(dt).itemsize
        out.append(buf[at:at + n].view(dt).reshape(shape))
        at += size
    return out
