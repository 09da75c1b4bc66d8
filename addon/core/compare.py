"""Image comparison in 8-bit units, restricted to the pixels both renderers agree to cover."""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np


def interior_mask(coverage: np.ndarray) -> np.ndarray:
    """Coverage eroded by one pixel (3x3, 8-connected).  Silhouette pixels depend on each
    rasteriser's tie rules, so only pixels whose whole neighbourhood is covered are compared;
    pixels on the image border have no full neighbourhood and are never interior."""
    cov = np.asarray(coverage, dtype=bool)
    h, w = cov.shape
    out = np.zeros_like(cov)
    if h < 3 or w < 3:
        return out
    inner = np.ones((h - 2, w - 2), dtype=bool)
    for dy in range(3):
        for dx in range(3):
            inner &= cov[dy:dy + h - 2, dx:dx + w - 2]
    out[1:-1, 1:-1] = inner
    return out


@dataclass
class Stats:
    max_error_255: float
    mean_error_255: float
    p99_error_255: float          # numpy's default (linear) 99th percentile
    per_channel_max_255: tuple
    psnr: float                   # dB, peak 1.0; inf for identical images
    pixels: int

    def to_dict(self) -> dict:
        d = asdict(self)
        d["per_channel_max_255"] = list(self.per_channel_max_255)
        return d


def compare(a: np.ndarray, b: np.ndarray, mask: np.ndarray | None = None, channels: int = 3) -> Stats:
    """Errors |a - b| * 255 over the mask's pixels and the first `channels` channels."""
    a, b = _pair(a, b)
    if mask is None:
        mask = np.ones(a.shape[:2], dtype=bool)
    return _stats(np.abs(a[..., :channels] - b[..., :channels])[np.asarray(mask, dtype=bool)], channels)


def compare_labels(a: np.ndarray, b: np.ndarray, mask: np.ndarray, labels: np.ndarray, count: int,
                   channels: int = 3) -> list[Stats]:
    """compare(a, b, mask & (labels == i)) for i in range(count), in one pass over the image: the
    masked pixels are grouped by label (a stable sort keeps each group in the image's order, so
    every figure is the one compare() gives), not the whole image scanned once per label."""
    a, b = _pair(a, b)
    m = np.asarray(mask, dtype=bool)
    return _by_label(np.abs(a[..., :channels] - b[..., :channels])[m], np.asarray(labels)[m], count, channels)


def compare_all(a: np.ndarray, b: np.ndarray, mask: np.ndarray, labels: np.ndarray, count: int,
                channels: int = 3) -> tuple[Stats, list[Stats], np.ndarray]:
    """(compare(a, b, mask), compare_labels(a, b, mask, labels, count), each pixel's largest
    |a - b| * 255 over the channels), from one difference image: the checker's report and heat
    map, without converting and subtracting the images three times."""
    a, b = _pair(a, b)
    m = np.asarray(mask, dtype=bool)
    full = np.abs(a[..., :channels] - b[..., :channels])
    diff = full[m]
    return (_stats(diff, channels), _by_label(diff, np.asarray(labels)[m], count, channels),
            full.max(axis=-1) * 255.0)


def _by_label(diff: np.ndarray, lab: np.ndarray, count: int, channels: int) -> list[Stats]:
    """The figures of each label's rows of (P, channels) differences, labels 0 .. count - 1."""
    order = np.argsort(lab, kind="stable")
    diff, lab = diff[order], lab[order]
    bounds = np.searchsorted(lab, np.arange(count + 1))
    return [_stats(diff[bounds[i]:bounds[i + 1]], channels) for i in range(count)]


def _pair(a, b):
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if a.shape != b.shape:
        raise ValueError(f"image shapes differ: {a.shape} vs {b.shape}")
    return a, b


def _stats(diff: np.ndarray, channels: int) -> Stats:
    """The figures of (P, channels) absolute differences."""
    if diff.size == 0:
        return Stats(0.0, 0.0, 0.0, (0.0,) * channels, math.inf, 0)
    err = diff * 255.0
    mse = float(np.mean(diff ** 2))
    return Stats(
        max_error_255=float(err.max()),
        mean_error_255=float(err.mean()),
        p99_error_255=float(np.percentile(err, 99)),
        per_channel_max_255=tuple(float(x) for x in err.max(axis=0)),
        psnr=math.inf if mse == 0 else 10.0 * math.log10(1.0 / mse),
        pixels=int(diff.shape[0]),
    )
