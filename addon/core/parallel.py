"""Chunks of array work on a thread per core.

numpy lets go of the GIL inside its loops, so chunks that write disjoint parts of one output
run side by side; small chunks also keep their temporaries in cache.
"""
from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

_POOL: ThreadPoolExecutor | None = None


def in_chunks(fn, n: int, size: int) -> None:
    """fn(lo, hi) over [0, n) in chunks of `size`; each under the caller's np.errstate (numpy
    keeps it per thread). The first error a chunk raises is raised here."""
    global _POOL
    bounds = [(lo, min(lo + size, n)) for lo in range(0, n, size)]
    workers = os.cpu_count() or 1
    if len(bounds) < 2 or workers < 2:
        for lo, hi in bounds:
            fn(lo, hi)
        return
    if _POOL is None:
        _POOL = ThreadPoolExecutor(workers, thread_name_prefix="gl-reference")
    err = np.geterr()

    def run(b):
        with np.errstate(**err):
            fn(*b)
    for _ in _POOL.map(run, bounds):
        pass
