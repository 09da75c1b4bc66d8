"""Working arrays kept between calls (core/buffers.py): carved without overlap, reused by the
same thread, apart per thread, not kept when large; and a render's results stay its own when
later renders reuse the rasteriser's buffers."""
from __future__ import annotations

import threading

import numpy as np

from gl_lighting.core import buffers, render
from gl_lighting.core.scene import scene_from_dict
from test_render_lazy import by_hand, sphere_and_cube, two_triangles


def test_arrays_do_not_overlap_and_keep_their_shapes():
    specs = [((3, 5), float), ((7,), np.intp), ((5,), bool), ((2, 3), np.float32)]
    out = buffers.arrays("test-a", specs)
    assert [(a.shape, a.dtype) for a in out] == [(s, np.dtype(d)) for s, d in specs]
    for a in out:
        assert a.ctypes.data % 64 == 0 and a.flags.c_contiguous and a.flags.writeable
    spans = sorted((a.ctypes.data, a.ctypes.data + a.nbytes) for a in out)
    assert all(end <= start for (_, end), (start, _) in zip(spans, spans[1:]))


def test_a_thread_reuses_its_buffer_and_another_thread_has_its_own():
    first = buffers.arrays("test-b", [((1000,), float)])[0]
    again = buffers.arrays("test-b", [((10,), float), ((100,), np.intp)])
    assert again[0].ctypes.data == first.ctypes.data  # smaller: the same memory
    other = []
    t = threading.Thread(target=lambda: other.append(buffers.arrays("test-b", [((1000,), float)])[0].ctypes.data))
    t.start()
    t.join()
    assert other[0] != first.ctypes.data
    grown = buffers.arrays("test-b", [((4000,), float)])[0]
    assert buffers.arrays("test-b", [((4000,), float)])[0].ctypes.data == grown.ctypes.data


def test_a_buffer_beyond_the_limit_is_not_kept():
    n = buffers.KEEP_BYTES // 8 + 1
    big = buffers.arrays("test-c", [((n,), float)])[0]
    assert big.nbytes > buffers.KEEP_BYTES
    small = buffers.arrays("test-c", [((8,), float)])[0]
    assert small.base is not big.base


def test_an_image_read_after_other_renders_keeps_its_own_masks():
    a, b, on_edge = by_hand()
    img = render.render(scene_from_dict(two_triangles()))  # masks not read yet
    for _ in range(2):  # other sizes and primitives through the same buffers
        render.render(scene_from_dict(sphere_and_cube()), ("pixel", "smooth", "flat")).resolve()
    assert (img.coverage == (a | b)).all()
    assert (img.triangle == np.where(a, 0, np.where(b, 1, -1))).all()
    assert (img.front == a).all()
    assert (img.edge == on_edge).all()
    assert np.allclose(img.rgba[a], [0.2, 0.4, 0.6, 1]) and np.allclose(img.rgba[b], [0.9, 0.1, 0.3, 1])
