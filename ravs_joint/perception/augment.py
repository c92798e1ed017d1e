"""Training examples for the two-stage OBB network from labelled images, and their augmentation.

A *source* yields examples for both stages:

- locator examples: a 96×128 uint8 input and the targets in it, ``(u, v, φ, w, h)`` in input px;
- refiner examples: a 96×96 canonical crop and its target ``(x, y, δ, w, h)`` in crop px, or
  None for a crop without the target (a look-alike, the table).

:class:`FolderSource` makes them from labelled images (a YOLO-OBB folder: a user's own photos or
an export), with the augmentation the prototypes found to matter: exact rotations of the whole
image for the locator, and crops from perturbed guesses (what the refiner meets at run time)
through the very crop function the detector uses. For a few hundred photos of one object it
adds what makes the detector refuse the other objects: images re-composited with targets of
other images pasted onto them (:mod:`.composite`), and refiner crops on the hard negatives the
locator has been mined for (:mod:`.mining`). The rendered source of
:mod:`ravs_joint.sim.datasets` draws them from the renderer instead, with the same pieces.

Torch-free: only :mod:`.training` turns examples into tensors.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, Sequence

import cv2
import numpy as np

from ..transforms import wrap_angle
from .composite import PasteParams, composite, size_range
from .geometry import LOC_SIZE, affine_scale, crop_affine, letterbox, letterbox_affine, resize_affine
from .obb import OBB
from .pyramid import Pyramid

LocExample = tuple[np.ndarray, list[tuple[float, float, float, float, float]]]
RefExample = tuple[np.ndarray, "tuple[float, float, float, float, float] | None"]
#: A hard negative (:mod:`.mining`): a guess ``(cx, cy, angle, long side)`` in an image's px and rad.
Negative = tuple[float, float, float, float]


class Source(Protocol):
    """Anything that yields training examples."""

    def locator_examples(self, rng: np.random.Generator, n: int) -> list[LocExample]: ...

    def refiner_examples(self, rng: np.random.Generator, n: int) -> list[RefExample]: ...


def photometric(img: np.ndarray, rng: np.random.Generator, strength: float = 1.0) -> np.ndarray:
    """Brightness, contrast, per-channel gain, blur and noise jitter (uint8 in, uint8 out)."""
    f = img.astype(np.float32)
    gain = rng.uniform(1 - 0.3 * strength, 1 + 0.3 * strength) * rng.uniform(1 - 0.08 * strength, 1 + 0.08 * strength, 3)
    mean = f.mean((0, 1))
    f = (f - mean) * rng.uniform(1 - 0.25 * strength, 1 + 0.2 * strength) + mean
    f = f * gain.astype(np.float32) + rng.uniform(-12, 12) * strength
    if rng.random() < 0.25 * strength:
        f = cv2.GaussianBlur(f, (0, 0), rng.uniform(0.3, 1.0))
    if rng.random() < 0.5:
        f += rng.normal(0, rng.uniform(0.5, 4.0) * strength, f.shape).astype(np.float32)
    return np.clip(f, 0, 255).astype(np.uint8)


def perturbed_guess(obb: OBB, rng: np.random.Generator, fine: bool) -> tuple[float, float, float, float]:
    """A guess ``(cx, cy, angle, w)`` around ``obb``: a locator's error (coarse) or a first pass's (fine)."""
    if fine:
        d, a, s = 0.015, np.deg2rad(0.8), 0.03
    else:
        d, a, s = 0.10, np.deg2rad(6.0), 0.12
    cx = obb.cx + rng.normal(0, d) * obb.w
    cy = obb.cy + rng.normal(0, d) * obb.w
    ang = obb.angle + rng.normal(0, a) + (np.pi if rng.random() < 0.5 else 0.0)
    return cx, cy, ang, obb.w * float(np.exp(rng.normal(0, s)))


def crop_target(A: np.ndarray, obb: OBB, guess_angle: float) -> tuple[float, float, float, float, float]:
    """The refiner target ``(x, y, δ, w, h)`` (crop px, rad) of ``obb`` in the crop ``A`` (2, 3)."""
    x, y = A @ np.array([obb.cx, obb.cy, 1.0])
    s = affine_scale(A)
    return float(x), float(y), float(wrap_angle(obb.angle - guess_angle, np.pi)), obb.w * s, obb.h * s


@dataclass
class FolderSource:
    """Examples from labelled images (every OBB a target); ``images`` (H, W, 3) uint8 with ``labels``.

    Attributes:
        augment: rotate, rescale and jitter (off: the images as they are, for tests).
        paste: how targets are pasted into re-composited images (None: never).
        paste_share: the share of locator inputs and refiner crops taken from a composite.
        negatives: hard negatives per image index (:func:`.mining.mine_negatives`), set
            between epochs.
        negative_share: the share of refiner crops centred on a hard negative (when any).
        scale: (min, max) rescaling of a locator input relative to the letterbox.
    """

    images: Sequence[np.ndarray]
    labels: Sequence[Sequence[OBB]]
    augment: bool = True
    paste: PasteParams | None = None
    paste_share: float = 0.5
    negatives: dict[int, list[Negative]] = field(default_factory=dict)
    negative_share: float = 0.2
    scale: tuple[float, float] = (0.8, 1.25)
    _pyr: dict[int, Pyramid] = field(default_factory=dict)
    _sizes: tuple[float, float] | None = None

    def _pyramid(self, i: int) -> Pyramid:
        if i not in self._pyr:
            self._pyr[i] = Pyramid(self.images[i])
        return self._pyr[i]

    def _image(self, rng: np.random.Generator) -> tuple[np.ndarray, Sequence[OBB], "Pyramid | None"]:
        """A training image, its targets and its kept pyramid (None for a composite, which is
        used once): a re-composited image for ``paste_share`` of the draws when pasting is on."""
        i = int(rng.integers(len(self.images)))
        if self.paste is None or not self.augment or rng.random() >= self.paste_share:
            return self.images[i], self.labels[i], self._pyramid(i)
        if self._sizes is None:
            self._sizes = size_range(self.labels)
        img, boxes = composite(self.images, self.labels, i, rng, self.paste, self._sizes)
        return img, boxes, None

    def locator_examples(self, rng: np.random.Generator, n: int) -> list[LocExample]:
        out = []
        for _ in range(n):
            img, labels, _ = self._image(rng)
            out.append(locator_example(img, labels, rng, self.augment, self.scale))
        return out

    def _negative(self, rng: np.random.Generator) -> RefExample:
        """A crop on a hard negative, from a guess perturbed as a locator's would be."""
        keys = list(self.negatives)
        i = keys[int(rng.integers(len(keys)))]
        negs = self.negatives[i]
        cx, cy, ang, w = negs[int(rng.integers(len(negs)))]
        g = perturbed_guess(OBB.make(cx, cy, w, 0.5 * w, ang), rng, fine=rng.random() < 0.5)
        crop = self._pyramid(i).crop(crop_affine(*g))
        return (photometric(crop, rng, 0.7) if self.augment else crop), None

    def refiner_examples(self, rng: np.random.Generator, n: int) -> list[RefExample]:
        out: list[RefExample] = []
        for _ in range(n):
            if self.negatives and rng.random() < self.negative_share:
                out.append(self._negative(rng))
                continue
            img, labels, kept = self._image(rng)
            if not labels:
                continue
            pyr = kept if kept is not None else Pyramid(img)
            obb = labels[int(rng.integers(len(labels)))]
            if rng.random() < 0.15:     # a crop beside the target: teaches presence
                h, w = img.shape[:2]
                for _ in range(10):
                    cx, cy = rng.uniform(0, w), rng.uniform(0, h)
                    if all(np.hypot(cx - o.cx, cy - o.cy) > 0.7 * o.w for o in labels):
                        break
                A = crop_affine(cx, cy, rng.uniform(-np.pi, np.pi), obb.w * float(np.exp(rng.normal(0, 0.2))))
                out.append((photometric(pyr.crop(A), rng, 0.7 if self.augment else 0.0), None))
                continue
            g = perturbed_guess(obb, rng, fine=rng.random() < 0.4)
            A = crop_affine(*g)
            crop = pyr.crop(A)
            out.append((photometric(crop, rng, 0.7) if self.augment else crop, crop_target(A, obb, g[2])))
        return out


def _turned_input(img: np.ndarray, rng: np.random.Generator,
                  scale: tuple[float, float] = (0.8, 1.25)) -> tuple[np.ndarray, np.ndarray, float]:
    """A locator input of ``img`` rescaled (``scale`` of the letterbox), turned by a random angle
    and shifted, photometrically jittered; its (2, 3) map from ``img`` and the angle (rad)."""
    h, w = img.shape[:2]
    s0 = letterbox_affine(w, h)[0, 0] * rng.uniform(*scale)
    # area-resample to the final scale first, then an exact rotation at unit scale
    nw, nh = max(8, int(round(w * s0))), max(8, int(round(h * s0)))
    small = cv2.resize(img, (nw, nh), interpolation=cv2.INTER_AREA)
    S = np.vstack([resize_affine(w, h, nw, nh), [0, 0, 1.0]])
    th = rng.uniform(-np.pi, np.pi)
    c, s = np.cos(th), np.sin(th)
    centre = np.array([(nw - 1) / 2, (nh - 1) / 2])
    t = np.array([(LOC_SIZE[1] - 1) / 2, (LOC_SIZE[0] - 1) / 2]) + rng.uniform(-0.15, 0.15, 2) * np.array(LOC_SIZE[::-1])
    R = np.array([[c, -s], [s, c]])
    M = np.vstack([np.column_stack([R, t - R @ centre]), [0, 0, 1]])
    inp = cv2.warpAffine(small, M[:2], (LOC_SIZE[1], LOC_SIZE[0]), flags=cv2.INTER_LINEAR,
                         borderMode=int(rng.choice([cv2.BORDER_REFLECT, cv2.BORDER_CONSTANT])))
    return photometric(inp, rng), (M @ S)[:2], th


def locator_example(img: np.ndarray, labels: Sequence[OBB], rng: np.random.Generator, augment: bool = True,
                    scale: tuple[float, float] = (0.8, 1.25)) -> LocExample:
    """The locator input of ``img`` (letterboxed; turned by any angle, rescaled by ``scale`` and
    shifted when ``augment``) and its targets in input px."""
    if augment:
        inp, A, dth = _turned_input(img, rng, scale)
    else:
        inp, A = letterbox(img)
        dth = 0.0
    k = affine_scale(A)
    targets = []
    for o in labels:
        u, v = A @ np.array([o.cx, o.cy, 1.0])
        targets.append((float(u), float(v), float(wrap_angle(o.angle + dth, np.pi)), o.w * k, o.h * k))
    return inp, targets
