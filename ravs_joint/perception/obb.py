"""Oriented bounding box and the one angle convention of the project.

``angle`` is the long axis (``w ≥ h``) measured from +u toward +v (image x right, y down), in
radians, wrapped to ``[−π/2, π/2)``; the target orientation sits at 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..transforms import wrap_angle


@dataclass(frozen=True)
class OBB:
    """An oriented bounding box in pixels.

    Attributes:
        cx, cy: centre (px).
        w, h: long and short side (px), ``w ≥ h``.
        angle: long-axis angle (rad) in ``[−π/2, π/2)``.
        score: confidence in [0, 1].
    """

    cx: float
    cy: float
    w: float
    h: float
    angle: float
    score: float = 1.0

    @classmethod
    def make(cls, cx: float, cy: float, w: float, h: float, angle: float, score: float = 1.0) -> "OBB":
        """Normalize any box to the convention: swap sides so ``w ≥ h`` and wrap the angle."""
        if h > w:
            w, h, angle = h, w, angle + 0.5 * np.pi
        return cls(float(cx), float(cy), float(w), float(h), float(wrap_angle(angle, np.pi)), float(score))

    @property
    def center(self) -> np.ndarray:
        return np.array([self.cx, self.cy])

    def corners(self) -> np.ndarray:
        """The four corners (4, 2) in px, counter-clockwise in the image starting at +long, +short."""
        c, s = np.cos(self.angle), np.sin(self.angle)
        a = np.array([c, s]) * 0.5 * self.w
        b = np.array([-s, c]) * 0.5 * self.h
        return self.center + np.array([a + b, -a + b, -a - b, a - b])

    def as_array(self) -> np.ndarray:
        """``[cx, cy, w, h, angle, score]`` (6,)."""
        return np.array([self.cx, self.cy, self.w, self.h, self.angle, self.score])
