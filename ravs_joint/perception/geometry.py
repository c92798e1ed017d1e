"""Geometry of the network inputs: the locator's letterboxed image and the refiner's canonical crop.

The locator sees the whole image resized to :data:`LOC_SIZE` (aspect kept, centred); the refiner
sees a :data:`CROP` × :data:`CROP` crop centred on a guess, turned by its angle and scaled so its
long side spans :data:`CROP_SPAN` px. Both nets output maps at stride :data:`STRIDE`. Every map
here is a (2, 3) affine from original pixels to input pixels, pixel centres kept.

Torch-free: dataset tools (:mod:`ravs_joint.sim.datasets`) use these maps without a network.
"""

from __future__ import annotations

import cv2
import numpy as np

LOC_SIZE = (96, 128)       # locator input (H, W)
STRIDE = 4                 # output stride of both nets
CROP = 96                  # refiner crop side (px)
CROP_SPAN = 60.0           # px of the crop spanned by the guessed long side


def cell_centres(h: int, w: int) -> tuple[np.ndarray, np.ndarray]:
    """Input-pixel coordinates of the output cells' centres (stride 4): ``xs`` (w,), ``ys`` (h,)."""
    return np.arange(w) * STRIDE + (STRIDE - 1) / 2.0, np.arange(h) * STRIDE + (STRIDE - 1) / 2.0


def letterbox_affine(width: int, height: int, size: tuple[int, int] = LOC_SIZE) -> np.ndarray:
    """(2, 3) map from original pixels to the locator input (aspect kept, centred, pixel centres kept)."""
    s = min(size[1] / width, size[0] / height)
    ox = (size[1] - width * s) / 2.0
    oy = (size[0] - height * s) / 2.0
    return np.array([[s, 0, (0.5 * s - 0.5) + ox], [0, s, (0.5 * s - 0.5) + oy]])


def resize_affine(width: int, height: int, new_width: int, new_height: int, ox: float = 0.0,
                  oy: float = 0.0) -> np.ndarray:
    """(2, 3) map of an area resize of a ``width`` × ``height`` image to ``new_width`` ×
    ``new_height`` px (pixel centres kept), placed at offset (``ox``, ``oy``)."""
    sx, sy = new_width / width, new_height / height
    return np.array([[sx, 0, 0.5 * sx - 0.5 + ox], [0, sy, 0.5 * sy - 0.5 + oy]])


def letterbox(image: np.ndarray, size: tuple[int, int] = LOC_SIZE) -> tuple[np.ndarray, np.ndarray]:
    """The locator input (H, W, 3) uint8 by area resampling, and its (2, 3) affine from the original."""
    h, w = image.shape[:2]
    A = letterbox_affine(w, h, size)
    s = A[0, 0]
    nw, nh = max(1, int(round(w * s))), max(1, int(round(h * s)))
    small = cv2.resize(image, (nw, nh), interpolation=cv2.INTER_AREA)
    ox, oy = (size[1] - nw) // 2, (size[0] - nh) // 2
    if (nh, nw) == size:
        out = small                 # the image has the locator's aspect: no border
    else:
        out = np.zeros((size[0], size[1], 3), np.uint8)
        out[oy:oy + nh, ox:ox + nw] = small
    return out, resize_affine(w, h, nw, nh, ox, oy)   # the exact map of the resize actually done (rounded sizes)


def crop_affine(cx: float, cy: float, angle: float, long_side: float, size: int = CROP,
                span: float = CROP_SPAN) -> np.ndarray:
    """(2, 3) map from original pixels to the canonical crop: centre to the crop centre, the angle
    to +u, ``long_side`` (px) to ``span`` crop px."""
    s = span / max(long_side, 1e-6)
    c, sn = np.cos(angle), np.sin(angle)
    R = s * np.array([[c, sn], [-sn, c]])
    o = (size - 1) / 2.0
    return np.column_stack([R, np.array([o, o]) - R @ np.array([cx, cy])])


def affine_scale(A: np.ndarray) -> float:
    """The linear scale of a (2, 3) map: the square root of its determinant's magnitude."""
    return float(np.sqrt(abs(np.linalg.det(A[:, :2]))))
