"""Array work on a thread per core (the caller's and cores() - 1 pool threads).

numpy lets go of the GIL inside its loops, so pieces of work that write disjoint parts of one
output (or return their own) run side by side; small pieces also keep their temporaries in cache.
"""
from __future__ import annotations

import contextlib
import gc
import itertools
import os
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np

_POOL: ThreadPoolExecutor | None = None
_LOCK = threading.Lock()
_NAME = "gl-reference"
# a process that shares the machine with others of its kind (a batch run's workers) is given its
# share of the cores here, so that two workers do not each start a thread per core
THREADS_ENV = "GL_LIGHTING_THREADS"


def thread_budget() -> int | None:
    """The threads this process was given (GL_LIGHTING_THREADS, a positive integer), or None."""
    value = os.environ.get(THREADS_ENV, "")
    return int(value) if value.isdigit() and int(value) > 0 else None


def cores() -> int:
    """The cores this process may run on (a container's or taskset's limit, not the host's),
    or the budget it was given."""
    budget = thread_budget()
    if budget is not None:
        return budget
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def share_of_cores(processes: int) -> int:
    """Threads for each of `processes` processes sharing this machine's cores (at least one)."""
    return max(1, cores() // max(1, processes))


def map_threads(fn, items: list) -> list:
    """[fn(item) for item in items], spread over the cores, each under the caller's np.errstate
    (numpy keeps it per thread). An error raised is raised here (the caller's own first), once
    the other threads have stopped taking items.

    The calling thread takes items too, beside cores() - 1 pool threads, each taking the next
    item left: the caller does not sleep on the pool and wake again at every call (a render
    makes a dozen calls), and one thread fewer is woken."""
    global _POOL
    workers = min(cores(), len(items))
    # inside a pool thread already, work goes serially: waiting on the pool from it could deadlock
    if workers < 2 or threading.current_thread().name.startswith(_NAME):
        return [fn(item) for item in items]
    with _LOCK:
        if _POOL is None:
            _POOL = ThreadPoolExecutor(max(1, cores() - 1), thread_name_prefix=_NAME)
    err = np.geterr()
    out = [None] * len(items)
    order = itertools.count()  # next() on it is atomic under the GIL
    stop = []

    def take():
        for i in order:
            if i >= len(items) or stop:
                return
            try:
                out[i] = fn(items[i])
            except BaseException:
                stop.append(True)
                raise

    helpers = [_POOL.submit(under_errstate, err, take) for _ in range(workers - 1)]
    error = None
    try:
        take()
    except BaseException as e:  # the helpers are waited for before it is raised
        error = e
    for h in helpers:
        try:
            h.result()
        except BaseException as e:
            error = error or e
    if error is not None:
        raise error
    return out


def under_errstate(err: dict, fn, *args):
    """fn(*args) under np.errstate(**err), entered only where this thread's state differs.
    numpy 1.x keeps one process-wide count of the threads whose state is not the default, and
    its loops read no thread's own state while that count is 0; setting the default state
    lowers the count even in a thread that already had it (on entry and on exit), so a pool
    thread entering the caller's default state made the others' np.errstate(invalid="ignore")
    blocks warn (seen in test_raster)."""
    if np.geterr() == err:
        return fn(*args)
    with np.errstate(**err):
        return fn(*args)


def in_chunks(fn, n: int, size: int) -> None:
    """fn(lo, hi) over [0, n) in chunks of at most `size`, as many as a multiple of the threads
    and of even size: 5 chunks on 2 threads would leave one thread idle for a fifth of the time."""
    if n <= 0:
        return
    count, workers = -(-n // size), cores()
    if count > 1 and workers > 1:
        count = -(-count // workers) * workers
    map_threads(lambda b: fn(*b), [(i * n // count, (i + 1) * n // count) for i in range(count)])


class Background:
    """fn(*args) on a thread of its own, started at once under the caller's np.errstate (numpy
    keeps it per thread): result() waits for it and returns its value or raises its error, as the
    call itself would have there. For work that needs no lock with the caller's (the checker's
    reference, which reads the scene while Blender renders it: numpy and Cycles both let go of
    the GIL)."""

    def __init__(self, fn, *args):
        self._value, self._error = None, None
        err = np.geterr()

        def run():
            try:
                self._value = under_errstate(err, fn, *args)
            except BaseException as e:  # handed to result()
                self._error = e

        self._thread = threading.Thread(target=run, name="gl-background", daemon=True)
        self._thread.start()

    def wait(self) -> None:
        self._thread.join()

    def result(self):
        self._thread.join()
        if self._error is not None:
            raise self._error
        return self._value


@contextlib.contextmanager
def without_gc(freeze: bool = False):
    """No cyclic garbage collection inside: `import bpy` makes some 10^5 long-lived objects (its
    RNA types, the startup scripts' classes), and each collection on the way rescans them all,
    none of it garbage (a 25-object check, quiet: 1.16 s -> 1.06 s). Left as the caller had it
    afterwards.

    freeze: everything alive at the end is moved out of the collector's sight (gc.freeze), for
    objects that live as long as the process, as bpy's do. Otherwise they are all still in the
    youngest generation when collection resumes, and the next two collections scan them all once
    more to promote them (0.02-0.03 s of a check, measured with gc.callbacks)."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if freeze:
            gc.freeze()
        if was:
            gc.enable()
