"""The vicinities U_r and U_φ chosen from the limits and the loop's delay (``servo.U_r: auto``).

Inside its vicinity the paper's law is proportional (eq. 2, 8): the camera moves at
``v = v_max · ‖r‖ / U_r`` toward the target, and the image error closes at ``ṙ = (f / Z) v``, so the
loop's rate is ``k = v_max f / (Z U_r)`` (1/s); likewise ``k_φ = ω_max / U_φ``. The paper names
choosing the constraints from the inference time as future work; this does it. Three things
bound the rate:

* **the delay** ``τ`` from a frame's capture to the motion it causes: the detection latency, the
  moving average's lag ``(N − 1) T_D / 2``, and one frame period for the re-plan at the next
  detection and the segment's ramp. A first-order loop with a delay does not overshoot while
  ``k τ ≤ 1/e`` (the critically damped limit), so ``k ≤ 1 / (e τ)``;
* **the acceleration limit**: decelerating along the law asks ``|v̇| = k v ≤ a_max``, so
  ``k ≤ a_max / v_max``;
* **the jerk limit**: ``|v̈| = k² v ≤ j_max``, so ``k ≤ √(j_max / v_max)``.

Then ``U_r = v_max f / (Z k)`` (px) and ``U_φ = ω_max / k_φ`` (rad).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class LoopDelay:
    """What delays the loop (s): ``latency`` capture to detection, ``T_D`` the frame period,
    ``N`` the moving-average size."""

    latency: float
    T_D: float
    N: int

    @property
    def tau(self) -> float:
        """The delay τ (s) from a capture to the motion it causes."""
        return self.latency + 0.5 * (self.N - 1) * self.T_D + self.T_D


def loop_rate(limit_v: float, limit_a: float, limit_j: float, delay: LoopDelay) -> float:
    """The largest loop rate k (1/s) that neither overshoots with the delay nor asks more than the
    acceleration or jerk limit (the module docstring); ``limit_*`` in consistent units (m or rad)."""
    return min(1.0 / (math.e * delay.tau), limit_a / limit_v, math.sqrt(limit_j / limit_v))


def auto_vicinity_px(v_max: float, a_max: float, j_max: float, focal_px: float, depth: float, delay: LoopDelay) -> float:
    """U_r (px) for the translation: ``v_max f / (Z k)``, ``f`` the focal length (px), ``Z`` the
    working distance (m), velocities in m/s."""
    return v_max * focal_px / (depth * loop_rate(v_max, a_max, j_max, delay))


def auto_vicinity_rad(w_max: float, alpha_max: float, zeta_max: float, delay: LoopDelay) -> float:
    """U_φ (rad) for the rotation: ``ω_max / k_φ``."""
    return w_max / loop_rate(w_max, alpha_max, zeta_max, delay)
