"""The classical OBB detector (OpenCV): background difference, contours, a sub-pixel box.

1. Background: the image area-resampled to 80×60 and median-filtered (31 px) so objects vanish
   from it; it is resampled back up, smooth.
2. Segmentation at 320 px: the colour distance to the background, thresholded (Otsu, with a
   floor), opened and closed; external contours are the candidates.
3. Choice: each candidate's minimum-area rectangle is scored by its aspect against the task's
   (long/short side) and its size against the previous detection's, and weighted by its distance
   to the previous detection (consistency), as for the learned detector.
4. Sub-pixel box: around the chosen candidate, at full resolution, the colour distance is
   upsampled (bilinear, up to 4×) and cut at half the object's contrast, where an edge's
   coverage crosses 1/2; the tight box of that contour's hull with the task's aspect
   (:func:`aspect_box`) is the OBB.

It needs no training and knows the task only by its aspect ratio; it fails where the target does
not stand out from the table (a brown horse on wood) and cannot tell look-alikes of the same
aspect apart: the baseline the learned detector is measured against.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import cv2
import numpy as np

from ..config import check_keys, mapping, positive
from .image import ImageDetector
from .obb import OBB


@dataclass(frozen=True)
class ClassicalParams:
    """Attributes: ``aspect`` long/short side of the target; ``aspect_tol`` log-ratio tolerance;
    ``min_contrast`` grey-level floor of the segmentation threshold; ``min_area``, ``max_area``
    candidate area as a fraction of the image; ``gate`` consistency scale (previous long sides)."""

    aspect: float = 2.4
    aspect_tol: float = 0.25
    min_contrast: float = 18.0
    min_area: float = 0.002
    max_area: float = 0.25
    gate: float = 1.0

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], where: str = "detector.classical") -> "ClassicalParams":
        check_keys(mapping(cfg, where), cls.__dataclass_fields__.keys(), where)
        vals = {k: positive(cfg[k], f"{where}.{k}") for k in cls.__dataclass_fields__ if k in cfg}
        return cls(**vals)


def _box_at(pts: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Extents of ``pts`` (N, 2) along the axes at angles ``theta`` (K,): widths, heights, and the
    mid-points along each axis (K,) x4."""
    c, s = np.cos(theta), np.sin(theta)
    a = pts[:, 0:1] * c + pts[:, 1:2] * s          # (N, K) along the long axis
    b = -pts[:, 0:1] * s + pts[:, 1:2] * c
    return a.max(0) - a.min(0), b.max(0) - b.min(0), (a.max(0) + a.min(0)) / 2, (b.max(0) + b.min(0)) / 2


def aspect_box(pts: np.ndarray, aspect: float) -> OBB:
    """The tight box of a convex hull ``pts`` (N, 2) px, flush with one hull edge, whose sides are
    closest to ``aspect`` (long/short).

    A tight box of minimum area is flush with a hull edge (rotating calipers), and so is the box
    of a shape lying on a flat side (a horse's hooves): among the boxes flush with each hull edge
    (of at least 1/8 of the hull's perimeter, over the longer ones), the one of the task's aspect
    is the object's own box, not the minimum-area one, which can sit 15° off a horse's axes."""
    e = np.roll(pts, -1, axis=0) - pts
    length = np.hypot(e[:, 0], e[:, 1])
    keep = length >= max(length.sum() / 64.0, 1e-6)
    theta = np.arctan2(e[keep, 1], e[keep, 0])
    w, h, ma, mb = _box_at(pts, theta)
    long_ = np.maximum(w, h)
    short = np.maximum(np.minimum(w, h), 1e-9)
    err = np.abs(np.log(long_ / short) - np.log(aspect))
    k = int(np.argmin(err + 1e-3 * (w * h) / (w * h).min()))
    t = theta[k]
    c, s = np.cos(t), np.sin(t)
    cx, cy = ma[k] * c - mb[k] * s, ma[k] * s + mb[k] * c
    return OBB.make(cx, cy, float(w[k]), float(h[k]), float(t))


class ClassicalDetector(ImageDetector):
    """``detect(image) -> OBB | None`` by segmentation (see the module docstring)."""

    kind = "classical"
    WORK = 320          # px, the long side of the segmentation image
    BG = (80, 60)       # background image size

    def __init__(self, params: ClassicalParams | None = None) -> None:
        super().__init__()
        self.params = params or ClassicalParams()

    def _detect(self, img: np.ndarray) -> OBB | None:
        H, W = img.shape[:2]
        s = self.WORK / max(H, W)
        small = cv2.resize(img, (max(1, round(W * s)), max(1, round(H * s))), interpolation=cv2.INTER_AREA)
        bg_small = cv2.medianBlur(cv2.resize(img, self.BG, interpolation=cv2.INTER_AREA), 31)
        bg = cv2.resize(bg_small, (small.shape[1], small.shape[0]), interpolation=cv2.INTER_LINEAR)
        dist = cv2.absdiff(small, bg).max(axis=2)
        dist = cv2.GaussianBlur(dist, (3, 3), 0)
        otsu, _ = cv2.threshold(dist, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
        thr = max(float(otsu), self.params.min_contrast)
        mask = (dist > thr).astype(np.uint8)
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
        mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8))
        contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        area_img = small.shape[0] * small.shape[1]
        best, best_score = None, 0.0
        P = self.params
        for c in contours:
            a = cv2.contourArea(c)
            if not (P.min_area * area_img <= a <= P.max_area * area_img):
                continue
            (cx, cy), (w, h), _ = cv2.minAreaRect(c)
            if min(w, h) < 2:
                continue
            ratio = max(w, h) / min(w, h)
            score = float(np.exp(-(np.log(ratio / P.aspect) / P.aspect_tol) ** 2))
            score *= min(1.0, a / (w * h) / 0.5)     # compact shapes over wiry ones
            if self._prev is not None:
                prev = self._prev
                d2 = (cx / s - prev.cx) ** 2 + (cy / s - prev.cy) ** 2
                score *= float(np.exp(-0.5 * d2 / (P.gate * prev.w) ** 2))
                score *= float(np.exp(-(np.log(max(w, h) / s / prev.w) / 0.3) ** 2))
            if score > best_score:
                best, best_score = c, score
        if best is None or best_score < 0.05:
            return None
        obb = self._refine(img, bg_small, best, s, thr)
        return None if obb is None else OBB.make(obb.cx, obb.cy, obb.w, obb.h, obb.angle, min(1.0, best_score))

    def _refine(self, img: np.ndarray, bg_small: np.ndarray, contour: np.ndarray, s: float, thr: float) -> OBB | None:
        """The sub-pixel box around ``contour`` (segmentation px) at full resolution."""
        H, W = img.shape[:2]
        x, y, w, h = cv2.boundingRect(contour)
        m = 0.25 * max(w, h) + 3
        x0, y0 = max(int((x - m) / s), 0), max(int((y - m) / s), 0)
        x1, y1 = min(int((x + w + m) / s) + 1, W), min(int((y + h + m) / s) + 1, H)
        roi = img[y0:y1, x0:x1]
        # the background at full resolution over the window, from the small median image
        sx, sy = self.BG[0] / W, self.BG[1] / H
        M = np.array([[sx, 0, sx * (x0 + 0.5) - 0.5], [0, sy, sy * (y0 + 0.5) - 0.5]])
        bg = cv2.warpAffine(bg_small, M, (x1 - x0, y1 - y0), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                            borderMode=cv2.BORDER_REPLICATE)
        dist = cv2.absdiff(roi, bg).max(axis=2).astype(np.float32)
        f = int(np.clip(np.floor(400.0 / max(roi.shape[:2])), 1, 4))
        core = dist > thr
        if core.sum() < 10:
            return None
        level = 0.5 * float(np.median(dist[core]))
        level = max(level, 0.5 * thr)
        up = cv2.resize(dist, (roi.shape[1] * f, roi.shape[0] * f), interpolation=cv2.INTER_LINEAR) if f > 1 else dist
        mask = (up > level).astype(np.uint8)
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((2 * f + 1, 2 * f + 1), np.uint8))
        cs, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        if not cs:
            return None
        c = max(cs, key=cv2.contourArea)
        hull = cv2.convexHull(c).reshape(-1, 2).astype(np.float32)
        # upsampled pixel X <-> original x: x = (X + 0.5) / f - 0.5
        pts = (hull + 0.5) / f - 0.5 + np.array([x0, y0], np.float32)
        return aspect_box(pts.astype(float), self.params.aspect)
