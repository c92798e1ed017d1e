"""Re-composited training images: a user's labelled object pasted onto the other images' tables.

Two hundred labelled photos hold two hundred views of the target, each on its own table next to
its own distractors; a detector trained on them alone learns the pairs, not the object, and
takes a distractor for it on a table it has not seen. Pasting the object of one image into
another (turned, rescaled and moved) puts every target on every table and beside every other
image's distractors, which is what teaches it what the object is not.

The object is cut by its oriented box, so a pasted target brings a little of its own table along
(its box corners, more of it for an L or a T). So that the seam is not what the detector learns,
every composite also gets *decoys*: patches of the source image's table away from its target,
cut and pasted in the same way, with no label.

Torch-free; used by :class:`.augment.FolderSource`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import cv2
import numpy as np

from .obb import OBB


@dataclass(frozen=True)
class PasteParams:
    """Attributes: ``targets`` (min, max) objects pasted into a composite; ``decoys`` (min, max)
    unlabelled table patches; ``scale`` log-scale spread of a pasted object (its size is also
    kept within ``size_range`` px of the long side, the labels' range widened by ``size_margin``);
    ``feather`` px (Gaussian σ) of the paste's edge; ``margin`` px a pasted box keeps from the
    image border; ``tries`` placements tried before one is given up."""

    targets: tuple[int, int] = (1, 2)
    decoys: tuple[int, int] = (1, 2)
    scale: float = 0.3
    size_margin: float = 1.25
    feather: float = 0.8
    margin: float = 2.0
    tries: int = 20


def size_range(labels: Sequence[Sequence[OBB]]) -> tuple[float, float]:
    """The long sides' range (px) over every label."""
    sides = [o.w for lab in labels for o in lab]
    return (min(sides), max(sides)) if sides else (1.0, 1.0)


def _inside(obb: OBB, width: int, height: int, margin: float) -> bool:
    c = obb.corners()
    return bool(np.all(c[:, 0] >= margin) and np.all(c[:, 0] <= width - 1 - margin)
                and np.all(c[:, 1] >= margin) and np.all(c[:, 1] <= height - 1 - margin))


def _apart(obb: OBB, others: Sequence[OBB]) -> bool:
    """True if ``obb`` keeps clear of every box of ``others`` (centres farther than their half
    long sides together)."""
    return all(np.hypot(obb.cx - o.cx, obb.cy - o.cy) > 0.5 * (obb.w + o.w) for o in others)


def paste(dst: np.ndarray, src: np.ndarray, box: OBB, to: OBB, feather: float) -> None:
    """Paste the region ``box`` of ``src`` into ``dst`` (in place) as the box ``to`` (same
    aspect: only the centre, angle and scale change), its edge feathered by ``feather`` px.
    Only the pixels around ``to`` are resampled and blended."""
    s = to.w / max(box.w, 1e-6)
    th = to.angle - box.angle
    c, sn = np.cos(th) * s, np.sin(th) * s
    R = np.array([[c, -sn], [sn, c]])
    h, w = dst.shape[:2]
    reach = 3.0 * feather + 2.0
    lo = np.floor(to.corners().min(0) - reach).astype(int).clip(0, [w - 1, h - 1])
    hi = np.ceil(to.corners().max(0) + reach).astype(int).clip(0, [w - 1, h - 1]) + 1
    (x0, y0), (x1, y1) = lo, hi
    M = np.column_stack([R, np.array([to.cx - x0, to.cy - y0]) - R @ np.array([box.cx, box.cy])])
    warped = cv2.warpAffine(src, M, (x1 - x0, y1 - y0), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT)
    mask = np.zeros((y1 - y0, x1 - x0), np.float32)
    corners = (to.corners() - np.array([x0, y0])) * 16
    cv2.fillConvexPoly(mask, np.round(corners).astype(np.int32), 1.0, lineType=cv2.LINE_AA, shift=4)
    if feather > 0:
        mask = cv2.GaussianBlur(mask, (0, 0), feather)
    a = mask[..., None]
    roi = dst[y0:y1, x0:x1].astype(np.float32)
    dst[y0:y1, x0:x1] = (roi * (1 - a) + warped.astype(np.float32) * a + 0.5).astype(np.uint8)


def _placement(box: OBB, width: int, height: int, sizes: tuple[float, float], taken: Sequence[OBB],
               P: PasteParams, rng: np.random.Generator) -> OBB | None:
    """A free place for ``box`` in a ``width`` × ``height`` image: any angle, a scale within
    ``sizes``, clear of ``taken``; None after ``P.tries`` tries."""
    lo, hi = sizes[0] / P.size_margin, sizes[1] * P.size_margin
    for _ in range(P.tries):
        long_side = float(np.clip(box.w * np.exp(rng.normal(0, P.scale)), lo, hi))
        k = long_side / max(box.w, 1e-6)
        cand = OBB.make(rng.uniform(0, width), rng.uniform(0, height), long_side, box.h * k, rng.uniform(-np.pi, np.pi))
        if _inside(cand, width, height, P.margin) and _apart(cand, taken):
            return cand
    return None


def _table_patch(src: np.ndarray, targets: Sequence[OBB], like: OBB, rng: np.random.Generator,
                 tries: int) -> OBB | None:
    """A box of ``like``'s size in ``src`` clear of its ``targets`` (a patch of its table)."""
    h, w = src.shape[:2]
    for _ in range(tries):
        cand = OBB.make(rng.uniform(0, w), rng.uniform(0, h), like.w, like.h, rng.uniform(-np.pi, np.pi))
        if _inside(cand, w, h, 1.0) and _apart(cand, targets):
            return cand
    return None


def composite(images: Sequence[np.ndarray], labels: Sequence[Sequence[OBB]], base: int, rng: np.random.Generator,
              P: PasteParams = PasteParams(), sizes: tuple[float, float] | None = None) -> tuple[np.ndarray, list[OBB]]:
    """Image ``base`` with targets of other images (or its own) pasted onto it, and decoys.

    Args:
        images: every training image, (H, W, 3) uint8 each.
        labels: their target boxes (px).
        base: the image pasted onto.
        rng: the random generator.
        P: how many, how large, how feathered.
        sizes: the long sides' range (px) pasted objects keep to (default: :func:`size_range`).

    Returns:
        The composite (H, W, 3) uint8 and its targets: ``base``'s own and the pasted ones.
    """
    out = images[base].copy()
    boxes = list(labels[base])
    donors = [i for i, lab in enumerate(labels) if lab]
    if not donors:
        return out, boxes
    sizes = sizes or size_range(labels)
    h, w = out.shape[:2]
    for _ in range(int(rng.integers(P.targets[0], P.targets[1] + 1))):
        d = donors[int(rng.integers(len(donors)))]
        box = labels[d][int(rng.integers(len(labels[d])))]
        to = _placement(box, w, h, sizes, boxes, P, rng)
        if to is not None:
            paste(out, images[d], box, to, P.feather)
            boxes.append(to)
    for _ in range(int(rng.integers(P.decoys[0], P.decoys[1] + 1))):
        d = int(rng.integers(len(images)))
        like = boxes[int(rng.integers(len(boxes)))] if boxes else labels[donors[0]][0]
        patch = _table_patch(images[d], labels[d], like, rng, P.tries)
        to = None if patch is None else _placement(patch, w, h, sizes, boxes, P, rng)
        if to is not None:
            paste(out, images[d], patch, to, P.feather)
    return out, boxes
