"""Image comparison on hand-made images whose statistics are worked out in the comments."""
import math

import numpy as np
import pytest

from gl_lighting.core.compare import Stats, compare, compare_all, compare_labels, interior_mask


def images():
    a = np.zeros((2, 2, 4))
    b = np.zeros((2, 2, 4))
    b[0, 0, 0] = 1.0     # red error 255
    b[0, 1, 1] = 0.2     # green error 51
    b[1, 1, 3] = 0.5     # alpha error 127.5, not compared with the default channels=3
    return a, b


def test_stats_over_all_pixels():
    s = compare(*images())
    # 4 pixels x 3 channels = 12 values: 255, 51 and ten zeros.
    assert s.pixels == 4
    assert s.max_error_255 == pytest.approx(255)
    assert s.mean_error_255 == pytest.approx(306 / 12)                # 25.5
    # linear percentile: position .99 * 11 = 10.89 between sorted[10] = 51 and sorted[11] = 255
    assert s.p99_error_255 == pytest.approx(51 + 0.89 * 204)          # 232.56
    assert s.per_channel_max_255 == pytest.approx((255, 51, 0))
    # MSE in [0,1] units: (1^2 + 0.2^2) / 12
    assert s.psnr == pytest.approx(10 * math.log10(12 / 1.04))        # 10.62 dB


def test_stats_under_a_mask():
    mask = np.array([[False, True], [True, True]])
    s = compare(*images(), mask=mask)
    # 3 pixels x 3 channels = 9 values: 51 and eight zeros.
    assert s.pixels == 3
    assert s.max_error_255 == pytest.approx(51)
    assert s.mean_error_255 == pytest.approx(51 / 9)
    assert s.p99_error_255 == pytest.approx(0.92 * 51)                # .99 * 8 = 7.92
    assert s.per_channel_max_255 == pytest.approx((0, 51, 0))
    assert s.psnr == pytest.approx(10 * math.log10(9 / 0.04))         # 23.52 dB


def test_alpha_is_compared_when_asked():
    s = compare(*images(), channels=4)
    # 16 values: 255, 51, 127.5 and zeros
    assert s.mean_error_255 == pytest.approx(433.5 / 16)
    assert s.per_channel_max_255 == pytest.approx((255, 51, 0, 127.5))


def test_identical_and_empty():
    a, _ = images()
    s = compare(a, a.copy())
    assert s.max_error_255 == 0 and s.psnr == math.inf and s.pixels == 4
    s = compare(*images(), mask=np.zeros((2, 2), bool))
    assert s == Stats(0.0, 0.0, 0.0, (0.0, 0.0, 0.0), math.inf, 0)
    d = s.to_dict()
    assert d["pixels"] == 0 and d["per_channel_max_255"] == [0.0, 0.0, 0.0]


def test_figures_per_label_in_one_pass():
    # labels: object 0 at (0,0) and (1,0), object 1 at (0,1), nothing (-1) at (1,1), object 2 nowhere
    labels = np.array([[0, 1], [0, -1]])
    mask = np.array([[True, True], [True, False]])
    s0, s1, s2 = compare_labels(*images(), mask, labels, 3)
    # object 0: 2 pixels x 3 channels = 6 values: 255 and five zeros
    assert s0.pixels == 2 and s0.max_error_255 == pytest.approx(255)
    assert s0.mean_error_255 == pytest.approx(255 / 6)
    assert s0.p99_error_255 == pytest.approx(0.95 * 255)             # .99 * 5 = 4.95: 0 + .95 * 255
    assert s0.per_channel_max_255 == pytest.approx((255, 0, 0))
    assert s0.psnr == pytest.approx(10 * math.log10(6 / 1.0))
    # object 1: the green 51 and two zeros
    assert s1.pixels == 1 and s1.mean_error_255 == pytest.approx(17)
    assert s1.per_channel_max_255 == pytest.approx((0, 51, 0))
    assert s2 == Stats(0.0, 0.0, 0.0, (0.0, 0.0, 0.0), math.inf, 0)


def test_the_whole_image_its_labels_and_the_error_map_from_one_difference():
    labels = np.array([[0, 1], [0, -1]])
    mask = np.array([[True, True], [True, False]])
    overall, (s0, s1), err = compare_all(*images(), mask, labels, 2)
    # under the mask: 255 (red at (0,0)), 51 (green at (0,1)) and seven zeros
    assert overall.pixels == 3 and overall.max_error_255 == pytest.approx(255)
    assert overall.mean_error_255 == pytest.approx(306 / 9)
    assert s0.pixels == 2 and s0.max_error_255 == pytest.approx(255) and s1.mean_error_255 == pytest.approx(17)
    # each pixel's largest RGB error, masked or not; the alpha error at (1,1) is not one
    assert err == pytest.approx(np.array([[255.0, 51.0], [0.0, 0.0]]))


def test_shape_mismatch_is_an_error():
    with pytest.raises(ValueError):
        compare(np.zeros((2, 2, 4)), np.zeros((2, 3, 4)))


def test_interior_mask_erodes_a_5x5_block_to_3x3():
    cov = np.zeros((7, 7), bool)
    cov[1:6, 1:6] = True
    expected = np.zeros((7, 7), bool)
    expected[2:5, 2:5] = True
    assert (interior_mask(cov) == expected).all()


def test_interior_mask_border_and_diagonal_neighbours():
    # A fully covered 5x5 image: its border has no full neighbourhood -> the inner 3x3 only.
    assert interior_mask(np.ones((5, 5), bool)).sum() == 9
    # 7x7 with one hole: 5x5 non-border pixels minus the hole's 3x3 (8-connected) = 16
    cov = np.ones((7, 7), bool)
    cov[3, 3] = False
    m = interior_mask(cov)
    assert m.sum() == 16 and not m[2:5, 2:5].any()
    assert not interior_mask(np.ones((2, 2), bool)).any()
