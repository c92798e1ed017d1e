"""Training examples for the two-stage OBB network from labelled images, and their augmentation.

A *source* yields examples for both stages:

- locator examples: a 96×128 uint8 input and the targets in it, ``(u, v, φ, w, h)`` in input px;
- refiner examples: a 96×96 canonical crop and its target ``(x, y, δ, w, h)`` in crop px, or
  None for a crop without the target (a look-alike, the table).

:class:`FolderSource` makes them from labelled images (a YOLO-OBB folder: a user's own photos or
an export), with the augmentation the prototypes found to matter: exact rotations of the whole
image for the locator, and crops from perturbed guesses (what the refiner meets at run time)
through the very crop function the detector uses. The rendered source of
:mod:`ravs_joint.sim.datasets` draws them from the renderer instead, with the same pieces.

Torch-free: only :mod:`.training` turns examples into tensors.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, Sequence

import cv2
import numpy as np

from ..transforms import wrap_angle
from .geometry import LOC_SIZE, affine_scale, crop_affine, letterbox, letterbox_affine, resize_affine
from .obb import OBB
from .pyramid import Pyramid

LocExample = tuple[np.ndarray, list[tuple[float, float, float, float, float]]]
RefExample = tuple[np.ndarray, "tuple[float, float, float, float, float] | None"]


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
    """Examples from labelled images (every OBB a target); ``images`` (H, W, 3) uint8 with ``labels``."""

    images: Sequence[np.ndarray]
    labels: Sequence[Sequence[OBB]]
    augment: bool = True
    _pyr: dict[int, Pyramid] = field(default_factory=dict)

    def _pyramid(self, i: int) -> Pyramid:
        if i not in self._pyr:
            self._pyr[i] = Pyramid(self.images[i])
        return self._pyr[i]

    def locator_examples(self, rng: np.random.Generator, n: int) -> list[LocExample]:
        out = []
        for _ in range(n):
            i = int(rng.integers(len(self.images)))
            out.append(locator_example(self.images[i], self.labels[i], rng, self.augment))
        return out

    def refiner_examples(self, rng: np.random.Generator, n: int) -> list[RefExample]:
        out: list[RefExample] = []
        for _ in range(n):
            i = int(rng.integers(len(self.images)))
            img, labels = self.images[i], self.labels[i]
            if not labels:
                continue
            pyr = self._pyramid(i)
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


def _turned_input(img: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, float]:
    """A locator input of ``img`` rescaled (0.8-1.25 of the letterbox), turned by a random angle
    and shifted, photometrically jittered; its (2, 3) map from ``img`` and the angle (rad)."""
    h, w = img.shape[:2]
    s0 = letterbox_affine(w, h)[0, 0] * rng.uniform(0.8, 1.25)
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


def locator_example(img: np.ndarray, labels: Sequence[OBB], rng: np.random.Generator, augment: bool = True) -> LocExample:
    """The locator input of ``img`` (letterboxed; turned by any angle, rescaled and shifted when
    ``augment``) and its targets in input px."""
    if augment:
        inp, A, dth = _turned_input(img, rng)
    else:
        inp, A = letterbox(img)
        dth = 0.0
    k = affine_scale(A)
    targets = []
    for o in labels:
        u, v = A @ np.array([o.cx, o.cy, 1.0])
        targets.append((float(u), float(v), float(wrap_angle(o.angle + dth, np.pi)), o.w * k, o.h * k))
    return inp, targets
