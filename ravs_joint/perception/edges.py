"""Sub-pixel edges of an object against its background, shared by the classical detector
(:mod:`.classical`) and the shape models (:mod:`.shape`).

:func:`object_distance` is the colour distance to the background with shadows suppressed;
:func:`iso_crossings` finds where a map crosses a level between neighbouring pixels (sub-pixel,
as marching squares); :func:`robust_extreme` places a side of a box from the edge points near
its extreme rather than from the single most extreme one.
"""

from __future__ import annotations

import cv2
import numpy as np


def object_distance(roi: np.ndarray, bg: np.ndarray, shadow_dev: float) -> np.ndarray:
    """Colour distance (H, W) float32 of ``roi`` to the background ``bg`` (both BGR uint8), max over
    channels, with shadows suppressed: where a pixel is the background dimmed alike in every
    channel (ratios in (0.55, 1), spread < ``shadow_dev``), only the unexplained part counts."""
    dist = cv2.absdiff(roi, bg).max(axis=2).astype(np.float32)
    if shadow_dev <= 0:
        return dist
    bgf = np.maximum(bg.astype(np.float32), 1.0)
    r = roi.astype(np.float32) / bgf
    rm = r.mean(axis=2)
    dev = np.abs(r - rm[..., None]).max(axis=2)
    shadow = (rm < 1.0) & (rm > 0.55) & (dev < shadow_dev)
    return np.where(shadow, dev * bgf.max(axis=2), dist).astype(np.float32)


def iso_crossings(d: np.ndarray, level: float, keep: np.ndarray) -> np.ndarray:
    """Sub-pixel points (N, 2) (x, y px) where ``d`` (H, W) crosses ``level`` between 4-neighbours
    (linear interpolation, as marching squares), for neighbour pairs touching ``keep`` (H, W) bool."""
    out = []
    for axis in (1, 0):
        a = d[:, :-1] if axis == 1 else d[:-1, :]
        b = d[:, 1:] if axis == 1 else d[1:, :]
        k = (keep[:, :-1] | keep[:, 1:]) if axis == 1 else (keep[:-1, :] | keep[1:, :])
        i, j = np.nonzero(((a - level) * (b - level) < 0) & k)
        t = (level - a[i, j]) / (b[i, j] - a[i, j])
        out.append(np.column_stack([j + t, i]) if axis == 1 else np.column_stack([j, i + t]))
    return np.vstack(out)


def robust_extreme(proj: np.ndarray, tang: np.ndarray, band: float) -> float:
    """The largest value of ``proj`` (N,) over a boundary, from a quadratic in the tangential
    coordinate ``tang`` (N,) fitted to the points within ``band`` of the maximum (a rounded tip:
    its vertex; a flat side: its mean line), instead of the single most extreme point."""
    mx = float(proj.max())
    m = proj >= mx - band
    if m.sum() < 5:
        return mx
    t, p = tang[m], proj[m]
    t0 = float(t[np.argmax(p)])
    A = np.column_stack([np.ones_like(t), t - t0, (t - t0) ** 2])
    (a, c, b), *_ = np.linalg.lstsq(A, p, rcond=None)
    if b < -1e-6:
        tv = -c / (2 * b)
        if t.min() - t0 <= tv <= t.max() - t0:
            return float(min(a - c * c / (4 * b), mx + band))
    return float(a + c * np.clip(0.0, t.min() - t0, t.max() - t0))
