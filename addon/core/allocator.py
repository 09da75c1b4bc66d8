"""Freed memory kept for reuse in the toolkit's own processes (glibc's malloc only).

numpy's working arrays of a render are 100 KB to 30 MB each, made and freed thousands of times a
second. By default glibc maps the largest afresh every time (its mmap threshold) and hands the
top of its heap back to the system once 2x that is free (its trim threshold), so every render
touches fresh pages: 2,500-15,000 page faults for one 512² image of the bench sphere, and on the
virtual machines this is measured on each fault costs the host too (a 512² render 40-80 ms with
them, 31-43 ms without: docs/benchmarks.md). With the thresholds below the heap keeps what was
freed and the next render reuses it: after the first render, no faults at all.

This tunes the whole process's allocator, so it is done only in the toolkit's own processes
that hold no Blender: `python -m gl_lighting render` and a check's forked reference. Never on
import, and never where Blender runs (a check's parent, batch workers, Blender itself): there it
made a 1M-vertex check ~5 % slower (Blender's large callocs then come from the heap and are
zeroed by hand, not handed fresh zero pages). The cost is memory not given back before the
process ends: at most what a render used at its peak (bounded by the memory budget,
docs/limits.md), below TRIM_BYTES of it at the heap's top.
"""
from __future__ import annotations

import ctypes
import sys

# glibc's mallopt parameters (malloc.h)
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
MMAP_BYTES = 32 << 20   # glibc's largest mmap threshold: arrays below it come from the heap, reused
TRIM_BYTES = 1 << 30    # free memory at the heap's top kept up to this (the default budget is 4 GiB)

_DONE: list[bool] = []


def keep_freed_memory() -> bool:
    """Set this process's glibc malloc to keep freed memory for reuse (once); False where the C
    library is not glibc (macOS, Windows, musl) and nothing was changed."""
    if _DONE:
        return _DONE[0]
    ok = False
    if sys.platform.startswith("linux"):
        try:  # the process's own symbols (libc's among them): ctypes.util.find_library runs ldconfig
            mallopt = ctypes.CDLL(None).mallopt
        except (OSError, AttributeError):
            mallopt = None
        if mallopt is not None:
            mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
            ok = bool(mallopt(_M_MMAP_THRESHOLD, MMAP_BYTES)) and bool(mallopt(_M_TRIM_THRESHOLD, TRIM_BYTES))
    _DONE.append(ok)
    return ok
