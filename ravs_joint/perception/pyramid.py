"""An image pyramid for crops without aliasing, whole or local to a crop's footprint (torch-free)."""

from __future__ import annotations

import cv2
import numpy as np

from .geometry import CROP, affine_scale


class Pyramid:
    """An image and its halvings (``cv2.pyrDown``), built on demand; a crop reads the level that
    leaves a resampling factor in (1/2, 1], so no level is aliased.

    ``local``: halve only the crop's footprint (with a margin wider than the pyramid kernel's
    reach, so the pixels read are those of the whole-image level): for one or two crops of a
    frame that is much cheaper than halving the whole frame. Without it the levels are built
    whole and kept, for many crops of one image (training)."""

    MARGIN = 8          # px of a level around a local footprint (the 5-tap kernel reaches 2 per level)

    def __init__(self, image: np.ndarray, local: bool = False) -> None:
        self.levels = [image]
        self.local = local
        self._part: tuple[int, int, int, int, int, np.ndarray] | None = None   # lv, x0, y0, x1, y1, level

    def _local_level(self, A: np.ndarray, size: int, lv: int) -> tuple[int, int, np.ndarray]:
        """Level ``lv`` over the footprint of the crop ``A``: its origin (x0, y0) in original
        pixels and its pixels. The part built last is kept, a little wider than the footprint
        (5 % and 4 px of the level on each side), so a second pass near the first reuses it."""
        H, W = self.levels[0].shape[:2]
        f = 2 ** lv
        Ai = cv2.invertAffineTransform(A)
        c = Ai[:, :2] @ np.array([[0, size - 1, 0, size - 1], [0, 0, size - 1, size - 1]], float) + Ai[:, 2:]
        m = self.MARGIN * f
        lo, hi = c.min(1) - m, c.max(1) + m                     # (x, y) of the footprint with margin
        part = self._part
        if part is not None and part[0] == lv and part[1] <= max(lo[0], 0) and part[2] <= max(lo[1], 0) \
                and part[3] >= min(hi[0], W) and part[4] >= min(hi[1], H):
            return part[1], part[2], part[5]
        slack = 0.05 * (hi - lo) + 4 * f
        x0 = int(np.clip(np.floor((lo[0] - slack[0]) / f) * f, 0, max(W - f, 0)))
        y0 = int(np.clip(np.floor((lo[1] - slack[1]) / f) * f, 0, max(H - f, 0)))
        x1 = int(np.clip(np.ceil(hi[0] + slack[0]), x0 + f, W))
        y1 = int(np.clip(np.ceil(hi[1] + slack[1]), y0 + f, H))
        src = self.levels[0][y0:y1, x0:x1]
        for _ in range(lv):
            src = cv2.pyrDown(src)
        self._part = (lv, x0, y0, x1, y1, src)
        return x0, y0, src

    def _level(self, scale: float) -> int:
        h, w = self.levels[0].shape[:2]
        lv = 0
        while scale * 2 ** lv < 0.5 and min(h, w) / 2 ** (lv + 1) > 16:
            lv += 1
        return lv

    def crop(self, A: np.ndarray, size: int = CROP) -> np.ndarray:
        """The ``size``×``size`` crop of the map ``A`` (2, 3) from original pixels to crop pixels."""
        lv = self._level(affine_scale(A))
        f = 2 ** lv
        x0 = y0 = 0
        if lv == 0:
            src = self.levels[0]
        elif self.local:
            x0, y0, src = self._local_level(A, size, lv)
        else:
            while len(self.levels) <= lv:
                self.levels.append(cv2.pyrDown(self.levels[-1]))
            src = self.levels[lv]
        # cv2.pyrDown centres its output pixel x on input pixel 2x, so u = x0 + f · u_lv
        up = np.array([[f, 0, x0], [0, f, y0], [0, 0, 1.0]])
        M = np.vstack([A, [0, 0, 1.0]]) @ up
        return cv2.warpAffine(src, M[:2], (size, size), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
