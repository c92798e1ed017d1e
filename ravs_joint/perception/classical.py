"""The classical OBB detector (OpenCV): background difference, contours, a sub-pixel box.

1. Background: the image area-resampled to 80×60 and median-filtered (31 px) so objects vanish
   from it; it is resampled back up, smooth.
2. Segmentation at 320 px: the colour distance to the background, thresholded (Otsu, with a
   floor), opened and closed; external contours are the candidates.
3. Choice: each candidate's minimum-area rectangle is scored by its aspect against the task's
   (long/short side) and its size against the previous detection's, and weighted by its distance
   to the previous detection (consistency), as for the learned detector. With a shape model the
   segmentation is also cut at half Otsu's threshold: a loud distractor, or the target's own
   dark part (a D-sub's pins), must not lift the cut above the rest of the target. With no
   previous detection (a cold choice) and a shape model, the ``cold_candidates`` best are
   refined (4., 5.) and weighed by their outline's fit and, when
   ``size_px`` is given, by their refined long side against it: the task's long side as the
   camera sees it at the working distance (the servo sets it). The refined size is right to a
   fraction of a pixel, which tells look-alikes of the same aspect apart (the DA-15 from the 9-
   and 25-pin D-subs and from erasers 7 % shorter or 2 % longer, the horse from the donkey).
4. Sub-pixel box: around the chosen candidate, at full resolution, the colour distance (with
   shadows — a pure dimming of the table — suppressed, :func:`.edges.object_distance`) is cut at
   half the object's contrast, where an edge's coverage crosses 1/2, by linear interpolation
   between neighbouring pixels (:func:`.edges.iso_crossings`, sub-pixel). The box flush with a
   hull edge and of the task's aspect (:func:`aspect_box`) gives the angle; each side is then
   placed by a quadratic fitted to the crossings within ``band`` px of the extreme
   (:func:`.edges.robust_extreme`), not by one noisy extreme point (a horse's ear tip or hoof).
5. Perspective fit: where the task has a shape model (its outline, :mod:`.shape`), the
   homography from the object's plane to the image is fitted to those edge points, starting from
   the box of 4., and the box is the homography's image of the object's box. A tilted camera
   puts the image of the object's centre off the centre of its silhouette's box (up to 0.6 px for
   the horse at 640×480 with 3° of tilt); the fit is right under perspective, and it uses every
   edge point, not only the extremes. Without a shape model, the box of 4. is the result.

It needs no training and knows the task only by its aspect ratio and, optionally, its outline;
it fails where the target does not stand out from the table (a brown horse on wood) and cannot
tell look-alikes of the same aspect and size apart: the baseline the learned detector is measured
against.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from ..config import Params, at_least, param, positive
from .edges import iso_crossings, object_distance, robust_extreme
from .image import ImageDetector
from .obb import OBB
from .shape import ShapeModel, box_of, fit_shape


@dataclass(frozen=True)
class ClassicalParams(Params):
    """Attributes: ``aspect`` long/short side of the target; ``aspect_tol`` log-ratio tolerance;
    ``min_contrast`` grey-level floor of the segmentation threshold; ``min_area``, ``max_area``
    candidate area as a fraction of the image; ``gate`` consistency scale (previous long sides);
    ``shadow_dev`` channel spread (ratio) below which a dimmed pixel is shadow; ``band`` px of the
    side fits; ``fit_iters`` Gauss-Newton steps of the perspective fit; ``fit_rms`` px, the RMS
    edge residual above which the fit is not trusted (the box of the extremes is kept);
    ``size_px`` the target's expected long side (px) for a choice with no previous detection
    (None: no size prior), ``size_tol`` its log-ratio tolerance for a refined box (twice that
    for a segmentation box); ``cold_candidates`` how many candidates a choice with no previous
    detection refines, fits the shape model to and weighs by their refined size (those scoring
    at least ``rival`` times the best)."""

    SECTION = "detector.classical"

    aspect: float = param(2.4, positive)
    aspect_tol: float = param(0.25, positive)
    min_contrast: float = param(18.0, positive)
    min_area: float = param(0.002, positive)
    max_area: float = param(0.25, positive)
    gate: float = param(1.0, positive)
    shadow_dev: float = param(0.08, positive)
    band: float = param(1.0, positive)
    fit_iters: float = param(4, positive)
    fit_rms: float = param(1.5, positive)
    size_px: float | None = param(None, lambda v, where: None if v is None else positive(v, where))
    size_tol: float = param(0.03, positive)
    cold_candidates: int = param(3, at_least(1))
    rival: float = param(0.3, positive)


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


def box_at_angle(pts: np.ndarray, angle: float, band: float) -> OBB:
    """The box of boundary points ``pts`` (N, 2) px with its long axis at ``angle`` (rad), each
    side placed by :func:`.edges.robust_extreme`."""
    c, s = np.cos(angle), np.sin(angle)
    u = pts @ np.array([c, s])
    v = pts @ np.array([-s, c])
    hi_u, lo_u = robust_extreme(u, v, band), -robust_extreme(-u, v, band)
    hi_v, lo_v = robust_extreme(v, u, band), -robust_extreme(-v, u, band)
    mu, mv = (hi_u + lo_u) / 2, (hi_v + lo_v) / 2
    return OBB.make(mu * c - mv * s, mu * s + mv * c, hi_u - lo_u, hi_v - lo_v, angle)


class ClassicalDetector(ImageDetector):
    """``detect(image) -> OBB | None`` by segmentation (see the module docstring)."""

    kind = "classical"
    WORK = 320          # px, the long side of the segmentation image
    BG = (80, 60)       # background image size

    def __init__(self, params: ClassicalParams | None = None, shape: ShapeModel | None = None) -> None:
        """Args:
            params: the settings.
            shape: the target's outline for the perspective fit (step 5), or None.
        """
        super().__init__()
        self.params = params or ClassicalParams()
        self.shape = shape

    def settings(self) -> dict[str, Any]:
        """The effective ``detector.classical`` settings as plain values for run.json: the
        :class:`ClassicalParams` (the aspect included) and ``shape``, the shape model's file, or
        False when none is used (None: a model given in memory, read from no file)."""
        return {**self.params.as_config(), "shape": False if self.shape is None else self.shape.file}

    def _detect(self, img: np.ndarray) -> OBB | None:
        H, W = img.shape[:2]
        s = self.WORK / max(H, W)
        small = cv2.resize(img, (max(1, round(W * s)), max(1, round(H * s))), interpolation=cv2.INTER_AREA)
        bg_small = cv2.medianBlur(cv2.resize(img, self.BG, interpolation=cv2.INTER_AREA), 31)
        bg = cv2.resize(bg_small, (small.shape[1], small.shape[0]), interpolation=cv2.INTER_LINEAR)
        dist = cv2.absdiff(small, bg).max(axis=2)
        dist = cv2.GaussianBlur(dist, (3, 3), 0)
        otsu, _ = cv2.threshold(dist, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
        P = self.params
        thr = max(float(otsu), P.min_contrast)
        levels = [thr]
        if self.shape is not None and 0.5 * thr > P.min_contrast:
            levels.append(0.5 * thr)       # a loud distractor, or a dark part of the target, must not lift the cut above it
        area_img = small.shape[0] * small.shape[1]
        scored: list[tuple[float, np.ndarray, float]] = []
        for level in levels:
            self._candidates(dist, level, s, area_img, scored)
        if not scored:
            return None
        scored.sort(key=lambda sc: -sc[0])
        # a cold choice with a shape model refines the close rivals too and weighs how well each
        # fits the outline: a block of the target's aspect and size is not its outline
        rivals = scored[:P.cold_candidates] if self._prev is None and self.shape is not None else scored[:1]
        best, best_score, seen = None, 0.0, []
        for score, c, level in rivals:
            if score < P.rival * scored[0][0]:
                break
            obb, fit = self._refine(img, bg_small, c, s, level)
            if obb is None or any(np.hypot(obb.cx - u, obb.cy - v) < 2.0 for u, v in seen):
                continue                                   # the same object at both levels
            seen.append((obb.cx, obb.cy))
            total = score * fit
            if len(rivals) > 1 and P.size_px is not None:   # the refined box's size is right to a fraction of a px
                total *= float(np.exp(-(np.log(obb.w / P.size_px) / P.size_tol) ** 2))
            if total > best_score:
                best, best_score = obb, total
        if best is None:
            return None
        return OBB.make(best.cx, best.cy, best.w, best.h, best.angle, min(1.0, best_score))

    def _candidates(self, dist: np.ndarray, thr: float, s: float, area_img: float,
                    out: list[tuple[float, np.ndarray, float]]) -> None:
        """Append to ``out`` each contour of ``dist > thr`` (segmentation px) scoring at least 0.05,
        as ``(score, contour, thr)`` (step 3)."""
        P = self.params
        mask = (dist > thr).astype(np.uint8)
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
        mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8))
        contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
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
            elif P.size_px is not None:      # the segmentation's box: twice the refined box's tolerance
                score *= float(np.exp(-(np.log(max(w, h) / s / P.size_px) / (2.0 * P.size_tol)) ** 2))
            if score >= 0.05:
                out.append((score, c, thr))

    def _refine(self, img: np.ndarray, bg_small: np.ndarray, contour: np.ndarray, s: float,
                thr: float) -> tuple[OBB | None, float]:
        """The sub-pixel box around ``contour`` (segmentation px) at full resolution, and how well
        the shape model fits it (``matched · exp(−(rms / fit_rms)²)``; 1 without a model, 0 when
        the fit is not trusted)."""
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
        P = self.params
        dist = object_distance(roi, bg, P.shadow_dev)
        core = dist > thr
        if core.sum() < 10:
            return None, 0.0
        # half the contrast of the object's rim (its outer 3 px), where its outline is: not of its
        # whole area, whose darker inside (a D-sub's pins) would lift the cut off a faint rim
        rim = core & ~cv2.erode(core.astype(np.uint8), np.ones((7, 7), np.uint8)).astype(bool)
        level = max(0.5 * float(np.median(dist[rim if rim.sum() >= 10 else core])), 0.5 * thr)
        mask = cv2.morphologyEx((dist > level).astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
        n, lab, stats, _ = cv2.connectedComponentsWithStats(mask)
        if n < 2:
            return None, 0.0
        k = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        keep = cv2.dilate((lab == k).astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
        pts = iso_crossings(dist, level, keep) + np.array([x0, y0], float)
        if len(pts) < 5:
            return None, 0.0
        hull = cv2.convexHull(pts.astype(np.float32)).reshape(-1, 2).astype(float)
        box = box_at_angle(pts, aspect_box(hull, P.aspect).angle, P.band)
        if self.shape is None:
            return box, 1.0
        fit = fit_shape(self.shape, pts, box, int(P.fit_iters))
        if fit.rms <= P.fit_rms and fit.matched > 0.5:
            return box_of(fit.H, self.shape.aspect), float(fit.matched * np.exp(-(fit.rms / P.fit_rms) ** 2))
        return box, 0.0
