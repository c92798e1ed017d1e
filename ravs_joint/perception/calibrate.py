"""The presence threshold of a trained detector, learned on its validation images.

The refiner's presence (0-1) says whether a crop holds the target. Where to cut it depends on the
object and the images, so it is learned: every candidate a cold frame refines
(:meth:`.cnn.CnnDetector.refined`) on a validation image is a *hit* when it lies on the target
(centre within a quarter of its long side, IoU ≥ 0.5) and a *miss* otherwise. The threshold is
the one that separates them best (Youden's J: hits kept minus misses kept) among those keeping at
least :data:`KEEP` of the hits, within [:data:`LOWEST`, :data:`HIGHEST`], placed midway to the
next score below it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .metrics import obb_iou
from .obb import OBB
from .pyramid import Pyramid

#: The least share of the hits a threshold keeps.
KEEP = 0.99
LOWEST, HIGHEST = 0.05, 0.9


@dataclass(frozen=True)
class PresenceCut:
    """Attributes: ``threshold`` (0-1); ``hits``, ``misses`` refined candidates of each kind;
    ``kept`` share of the hits and ``refused`` share of the misses at the threshold."""

    threshold: float
    hits: int
    misses: int
    kept: float
    refused: float


def is_hit(obb: OBB, truth: OBB) -> bool:
    """True if ``obb`` lies on ``truth``: centre within a quarter of its long side and IoU ≥ 0.5."""
    return bool(np.hypot(obb.cx - truth.cx, obb.cy - truth.cy) <= 0.25 * truth.w and obb_iou(obb, truth) >= 0.5)


def learn_presence(detector, images: Sequence[np.ndarray], truths: Sequence[OBB | None],
                   default: float = 0.5) -> PresenceCut:
    """The presence threshold of ``detector`` (a :class:`.cnn.CnnDetector`) on ``images`` with
    their targets ``truths`` (None: no target, every candidate a miss); ``default`` when no
    candidate is a hit."""
    hits, misses = [], []
    for img, truth in zip(images, truths):
        detector.reset()
        for _, _, obb, pres in detector.refined(Pyramid(img, local=True), img, detector.candidates(img), presence=1.1):
            (hits if truth is not None and is_hit(obb, truth) else misses).append(pres)
    if not hits:
        return PresenceCut(default, 0, len(misses), 0.0, 0.0)
    h, m = np.sort(hits), np.asarray(misses)
    best_t, best_j = LOWEST, -np.inf
    for t in np.unique(np.clip(np.concatenate([h, m, [LOWEST, HIGHEST]]), LOWEST, HIGHEST)):
        kept = float(np.mean(h >= t))
        if kept < KEEP:
            continue
        j = kept - (float(np.mean(m >= t)) if m.size else 0.0)
        if j > best_j:
            best_t, best_j = float(t), j
    below = np.concatenate([h, m])
    below = below[below < best_t]
    if below.size:            # midway to the next score below: the same candidates kept, a margin either way
        best_t = max(LOWEST, 0.5 * (best_t + float(below.max())))
    refused = float(np.mean(m < best_t)) if m.size else 1.0
    return PresenceCut(best_t, len(hits), len(misses), float(np.mean(h >= best_t)), refused)
