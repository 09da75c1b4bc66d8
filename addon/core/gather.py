"""Indexed reads for indices that lie in range by construction (vertex, primitive, pixel ids).

numpy's take() checks each index in its default mode (mode="raise") and, given out=, writes to
a buffer first: a 153k-element gather from a 20k-element array took 0.38-0.47 ms so, against
0.13-0.17 ms with mode="clip", which only bounds the index and changes none in range (numpy
1.26, this machine; fancy indexing a[idx] 0.26 ms). A render makes a few hundred such gathers.
Negative indices are not Python's from-the-end here: clip makes them 0, so none is passed."""
from __future__ import annotations

import numpy as np


def gather(a: np.ndarray, index: np.ndarray, axis: int | None = None, out: np.ndarray | None = None) -> np.ndarray:
    """a.take(index, axis, out) for indices in [0, a.shape[axis])."""
    return a.take(index, axis=axis, out=out, mode="clip")
