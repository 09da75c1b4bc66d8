"""core/parallel.py: work spread over threads gives what a plain loop gives."""
from __future__ import annotations

import numpy as np
import pytest

from gl_lighting.core import parallel


def test_results_in_order_and_chunks_cover_the_range_once():
    assert parallel.map_threads(lambda i: i * i, list(range(50))) == [i * i for i in range(50)]
    hits = np.zeros(10_001, int)

    def mark(lo, hi):
        hits[lo:hi] += 1
    parallel.in_chunks(mark, len(hits), 333)
    assert (hits == 1).all()


def test_chunks_come_in_even_shares_of_the_threads(monkeypatch):
    """10 items in chunks of at most 3 on 2 threads: 4 chunks (not 3 + 1 idle share), none
    over 3, covering the range once in order."""
    monkeypatch.setenv(parallel.THREADS_ENV, "2")
    seen = []
    parallel.in_chunks(lambda lo, hi: seen.append((lo, hi)), 10, 3)
    assert sorted(seen) == [(0, 2), (2, 5), (5, 7), (7, 10)]
    seen.clear()
    parallel.in_chunks(lambda lo, hi: seen.append((lo, hi)), 0, 3)
    assert seen == []


def test_an_error_in_a_thread_is_raised_to_the_caller():
    def fail(i):
        if i == 3:
            raise ValueError("item 3")
        return i
    with pytest.raises(ValueError, match="item 3"):
        parallel.map_threads(fail, list(range(8)))


def test_the_callers_errstate_holds_in_the_threads():
    def divide(_):
        return np.ones(4) / np.zeros(4)
    with np.errstate(divide="raise"):
        with pytest.raises(FloatingPointError):
            parallel.map_threads(divide, list(range(4)))
    with np.errstate(divide="ignore"):
        out = parallel.map_threads(divide, list(range(4)))
    assert all(np.isinf(o).all() for o in out)


def test_work_started_from_a_pool_thread_runs_there():
    """No deadlock when a piece of work spreads work itself: it runs serially in its thread."""
    inner = parallel.map_threads(lambda i: sum(parallel.map_threads(lambda j: i * j, list(range(4)))), list(range(6)))
    assert inner == [6 * i for i in range(6)]


def test_the_caller_takes_a_share_of_the_items(monkeypatch):
    """On 2 threads the calling thread and one pool thread each take items (each sleeps, so
    neither can take them all before the other starts), and the results keep their order."""
    import threading
    import time
    monkeypatch.setenv(parallel.THREADS_ENV, "2")

    def name(i):
        time.sleep(0.02)
        return i, threading.current_thread().name
    out = parallel.map_threads(name, list(range(8)))
    assert [i for i, _ in out] == list(range(8))
    names = {n for _, n in out}
    assert threading.current_thread().name in names and len(names) == 2


def test_a_thread_budget_caps_the_threads_used(monkeypatch):
    """A batch worker given GL_LIGHTING_THREADS=1 runs its pieces on the calling thread only."""
    import threading
    monkeypatch.setenv(parallel.THREADS_ENV, "1")
    names = parallel.map_threads(lambda i: threading.current_thread().name, list(range(8)))
    assert set(names) == {threading.current_thread().name}


@pytest.mark.parametrize("value", ["0", "-2", "two", ""])
def test_a_budget_that_is_no_positive_integer_is_ignored(monkeypatch, value):
    monkeypatch.setenv(parallel.THREADS_ENV, value)
    assert parallel.thread_budget() is None


def test_processes_share_the_cores(monkeypatch):
    monkeypatch.setenv(parallel.THREADS_ENV, "8")  # as if the machine had 8 cores
    assert [parallel.share_of_cores(n) for n in (1, 2, 3, 8, 16)] == [8, 4, 2, 1, 1]


def test_background_work_hands_over_its_value_or_its_error():
    assert parallel.Background(lambda a, b: a * b, 6, 7).result() == 42

    def fail():
        raise ValueError("lights[0].position: the reference's own message")
    job = parallel.Background(fail)
    job.wait()  # waiting does not raise: the error is the caller's to take with result()
    with pytest.raises(ValueError, match=r"^lights\[0\]\.position: the reference's own message$"):
        job.result()


def test_background_work_runs_under_the_callers_errstate():
    with np.errstate(divide="raise"):
        job = parallel.Background(lambda: np.float64(1.0) / np.float64(0.0))
    with pytest.raises(FloatingPointError):
        job.result()
    with np.errstate(divide="ignore"):
        assert parallel.Background(lambda: np.float64(1.0) / np.float64(0.0)).result() == np.inf


_RACE = """
import numpy as np
from gl_lighting.core import parallel

# started at the default state: it and the pool threads it uses take that state over
job = parallel.Background(lambda: [parallel.map_threads(lambda i: i, [0, 1, 2, 3]) for _ in range(3000)])
with np.errstate(invalid="ignore", divide="ignore"):
    z = np.zeros(8)
    while job._thread.is_alive():
        z / z  # a RuntimeWarning is an error here (-W error::RuntimeWarning)
job.result()
print("quiet")
"""


def test_threads_taking_the_default_errstate_leave_other_threads_ignoring():
    """0/0 inside np.errstate(invalid="ignore") stays quiet while pool and background threads
    enter the default state they were handed (numpy 1.x counted that as leaving a non-default
    state, and for a while no thread's own state was read: the warnings test_raster showed)."""
    import os
    import subprocess
    import sys
    env = dict(os.environ, **{parallel.THREADS_ENV: "2"})
    run = subprocess.run([sys.executable, "-W", "error::RuntimeWarning", "-c", _RACE], env=env,
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0 and run.stdout.strip() == "quiet", run.stderr[-2000:]


def test_without_gc_pauses_collection_and_leaves_it_as_it_was():
    import gc
    was = gc.isenabled()
    try:
        for before in (True, False):
            (gc.enable if before else gc.disable)()
            with parallel.without_gc():
                assert not gc.isenabled()
            assert gc.isenabled() is before
        gc.enable()
        try:
            with parallel.without_gc():
                raise KeyError("x")
        except KeyError:
            pass
        assert gc.isenabled()
    finally:
        (gc.enable if was else gc.disable)()


def test_without_gc_freeze_moves_what_was_made_inside_out_of_the_collectors_sight():
    import gc
    was, frozen_before = gc.isenabled(), gc.get_freeze_count()
    try:
        gc.enable()
        with parallel.without_gc(freeze=True):
            made = [[i] for i in range(5000)]  # 5000 tracked lists, plus the outer one
            assert not gc.isenabled()
        assert gc.isenabled()
        assert gc.get_freeze_count() >= frozen_before + 5001
        young = {id(o) for g in range(3) for o in gc.get_objects(g)}
        assert not any(id(x) in young for x in made)  # in no generation the collector scans
        with parallel.without_gc():
            pass
        assert gc.get_freeze_count() >= frozen_before + 5001  # no freeze unless asked
    finally:
        gc.unfreeze()
        (gc.enable if was else gc.disable)()
