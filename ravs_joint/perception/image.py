"""What a detector accepts as an image, checked once for every detector (the detector API: BGR
uint8 H×W×3 in, OBB or None out).

A detector takes BGR ``uint8`` arrays ``(H, W, 3)``; a grey ``(H, W)`` or ``(H, W, 1)`` image is
accepted and expanded. Anything else raises :class:`ImageError` with one line saying what was
given. A uniform image (all black, saturated, or any flat colour) carries no target: it gives None
without running a network.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import ImageError

MIN_SIDE = 16          # px, the smallest image a detector looks at
FLAT_STD = 0.5         # grey levels: an image whose spread is below this is uniform


def check_image(image: Any) -> np.ndarray | None:
    """The image as a contiguous BGR uint8 (H, W, 3) array, or None when it is uniform.

    Raises:
        ImageError: not an array, wrong dtype or shape, or smaller than 16 px a side.
    """
    if not isinstance(image, np.ndarray):
        raise ImageError(f"image: expected a numpy array (BGR uint8 HxWx3), got {type(image).__name__}")
    if image.dtype != np.uint8:
        raise ImageError(f"image: expected dtype uint8 (BGR 0-255), got {image.dtype} with shape {image.shape}")
    if image.ndim == 3 and image.shape[2] == 1:
        image = image[..., 0]
    if image.ndim == 2:
        image = np.repeat(image[..., None], 3, axis=2)
    if image.ndim != 3 or image.shape[2] != 3:
        raise ImageError(f"image: expected shape (H, W, 3) BGR, got {image.shape}")
    if min(image.shape[:2]) < MIN_SIDE:
        raise ImageError(f"image: {image.shape[1]}x{image.shape[0]} px is empty or too small (at least {MIN_SIDE} px a side)")
    sub = image[:: max(1, image.shape[0] // 64), :: max(1, image.shape[1] // 64)]
    if float(sub.std()) < FLAT_STD and int(image.max()) - int(image.min()) <= 2:
        return None
    return np.ascontiguousarray(image)


class ImageDetector:
    """What the image detectors share: the image check, the previous detection (consistency
    and tracking) and the loop adapter. A subclass implements :meth:`_detect` on a checked image
    and :meth:`settings`."""

    kind = "image"
    needs_image = True      # the loop must render a frame for it

    def __init__(self) -> None:
        self._prev = None

    def reset(self) -> None:
        """Forget the previous detection (a new sequence)."""
        self._prev = None

    def detect(self, image: Any):
        """The target's OBB in a BGR uint8 image (H, W, 3), or None when it is not seen.

        Raises:
            ImageError: not an image (wrong type, shape or dtype, or empty).
        """
        img = check_image(image)
        obb = None if img is None else self._detect(img)
        self._prev = obb
        return obb

    def detect_frame(self, frame: Any):
        """Loop adapter: detect in ``frame.image`` (BGR uint8 H×W×3); a frame without an image
        (``image`` None) gives None and leaves the previous detection as it was."""
        return None if frame.image is None else self.detect(frame.image)

    def settings(self) -> dict[str, Any]:  # pragma: no cover - abstract
        """The effective settings as plain (JSON-able) values, as run.json records them."""
        raise NotImplementedError

    def _detect(self, img: np.ndarray):  # pragma: no cover - abstract
        raise NotImplementedError
