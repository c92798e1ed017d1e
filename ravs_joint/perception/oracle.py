"""The oracle detector: the ground-truth OBB projected through the camera, plus noise.

It stands in for a learned detector while the kinematics and the closed loop are checked, so it
sees no image: its :meth:`OracleDetector.detect_frame` takes the rendered frame's ground truth.
Noise is Gaussian, independent per detection, from a seeded generator (reproducible runs).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..config import Params, non_negative, param
from ..errors import ConfigError
from .obb import OBB


@dataclass(frozen=True)
class OracleParams(Params):
    """Attributes: ``noise_px`` centre noise σ (px, per axis); ``noise_angle`` angle noise σ (rad);
    ``dropout`` probability that a frame gives no detection (below 1)."""

    SECTION = "detector.oracle"

    noise_px: float = param(0.3, non_negative)
    noise_angle: float = param(float(np.deg2rad(0.2)), non_negative)
    dropout: float = param(0.0, non_negative)

    def __post_init__(self) -> None:
        if self.dropout >= 1.0:
            raise ConfigError(f"{self.SECTION}.dropout: must be below 1, got {self.dropout}")


class OracleDetector:
    """Ground truth plus noise. ``detect_frame(frame)`` reads ``frame.truth`` (an :class:`OBB` or None)."""

    kind = "oracle"
    needs_image = False     # it reads the frame's ground truth: the loop need not render for it

    def __init__(self, params: OracleParams | None = None, seed: int = 0) -> None:
        self.params = params or OracleParams()
        self._rng = np.random.default_rng(seed)

    def reset(self) -> None:
        """A new sequence: nothing to forget. The noise stream is kept, not reseeded (a no-op),
        so the draws of a run do not depend on where its sequences start."""

    def settings(self) -> dict[str, Any]:
        """The effective ``detector.oracle`` settings as plain values for run.json (the seed is the run's)."""
        return self.params.as_config()

    def detect_frame(self, frame: Any) -> OBB | None:
        truth = frame.truth
        # draw the noise for every frame, seen or not, so runs stay comparable across scenes
        noise = self._rng.normal(size=3)
        drop = self._rng.random() < self.params.dropout
        if truth is None or drop:
            return None
        p = self.params
        return OBB.make(truth.cx + p.noise_px * noise[0], truth.cy + p.noise_px * noise[1], truth.w, truth.h,
                        truth.angle + p.noise_angle * noise[2], 1.0)

    def detect(self, image: np.ndarray) -> OBB | None:
        raise TypeError("the oracle detector sees no image: call detect_frame(frame) with a simulated frame")
