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
