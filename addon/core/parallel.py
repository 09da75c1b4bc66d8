"""Array work on a thread per core.

numpy lets go of the GIL inside its loops, so pieces of work that write disjoint parts of one
output (or return their own) run side by side; small pieces also keep their temporaries in cache.
"""
from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

_POOL: ThreadPoolExecutor | None = None


def map_threads(fn, items: list) -> list:
    """[fn(item) for item in items], spread over the cores, each under the caller's np.errstate
    (numpy keeps it per thread). The first error raised is raised here."""
    global _POOL
    workers = os.cpu_count() or 1
    if len(items) < 2 or workers < 2:
        return [fn(item) for item in items]
    if _POOL is None:
        _POOL = ThreadPoolExecutor(workers, thread_name_prefix="gl-reference")
    err = np.geterr()

    def run(item):
        with np.errstate(**err):
            return fn(item)
    return list(_POOL.map(run, items))


def in_chunks(fn, n: int, size: int) -> None:
    """fn(lo, hi) over [0, n) in chunks of `size`."""
    map_threads(lambda b: fn(*b), [(lo, min(lo + size, n)) for lo in range(0, n, size)])
