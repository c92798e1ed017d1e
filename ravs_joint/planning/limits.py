"""Limit ratios measured on the commanded signal, as a robot controller sees it.

From the joint velocities ``q̇_k`` sent every ``T_R`` (the robot at rest before the first one):
``a_k = (q̇_k − q̇_{k−1}) / T_R``, ``j_k = (a_k − a_{k−1}) / T_R``; the ratios are
``max |q̇|/q̇max``, ``max |a|/q̈max``, ``max |j|/q⃛max`` over ticks and joints, and the position
check is that the commanded positions stay in ``[q_lo, q_hi]``. This is what a robot controller
sees; tests, benchmarks and logs all use this one function.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: A ratio up to 1 + RATIO_TOLERANCE counts as within the limit (floating-point slack).
RATIO_TOLERANCE = 1e-6


@dataclass(frozen=True)
class LimitRatios:
    """Worst ratios over ticks; ``*_per_joint`` arrays have shape (n,)."""

    velocity: float
    acceleration: float
    jerk: float
    velocity_per_joint: np.ndarray
    acceleration_per_joint: np.ndarray
    jerk_per_joint: np.ndarray
    position_ok: bool

    @property
    def ok(self) -> bool:
        lim = 1.0 + RATIO_TOLERANCE
        return self.velocity <= lim and self.acceleration <= lim and self.jerk <= lim and self.position_ok

    def as_dict(self) -> dict:
        return {"velocity": self.velocity, "acceleration": self.acceleration, "jerk": self.jerk}


def finite_differences(qd_cmd: np.ndarray, T_R: float) -> tuple[np.ndarray, np.ndarray]:
    """Accelerations and jerks (K, n) of the commanded velocities (K, n), rest before tick 0."""
    qd = np.asarray(qd_cmd, dtype=float)
    if qd.ndim != 2:
        raise ValueError(f"qd_cmd must have shape (K, n), got {qd.shape}")
    padded = np.vstack([np.zeros((2, qd.shape[1])), qd])
    acc = np.diff(padded, axis=0) / T_R           # (K+1, n): a_{-1}=0, a_0, ..., a_{K-1}
    jerk = np.diff(acc, axis=0) / T_R             # (K, n)
    return acc[1:], jerk


def limit_ratios(qd_cmd: np.ndarray, T_R: float, qd_max: np.ndarray, qdd_max: np.ndarray, qddd_max: np.ndarray,
                 q: np.ndarray | None = None, q_lo: np.ndarray | None = None, q_hi: np.ndarray | None = None) -> LimitRatios:
    """Limit ratios of a commanded velocity sequence.

    Args:
        qd_cmd: (K, n) commanded joint velocities, rad/s, one row per tick.
        T_R: tick period, s.
        qd_max, qdd_max, qddd_max: (n,) limits, rad/s, rad/s², rad/s³.
        q: optional (K, n) commanded joint positions (rad) to check against ``q_lo``/``q_hi`` (n,).
    """
    qd = np.asarray(qd_cmd, dtype=float)
    n = qd.shape[1] if qd.ndim == 2 else -1
    for name, arr in (("qd_max", qd_max), ("qdd_max", qdd_max), ("qddd_max", qddd_max)):
        if np.shape(arr) != (n,):
            raise ValueError(f"{name} must have shape ({n},), got {np.shape(arr)}")
    acc, jerk = finite_differences(qd, T_R)
    if qd.shape[0] == 0:
        zeros = np.zeros(n)
        return LimitRatios(0.0, 0.0, 0.0, zeros, zeros, zeros, True)
    rv = np.max(np.abs(qd), axis=0) / qd_max
    ra = np.max(np.abs(acc), axis=0) / qdd_max
    rj = np.max(np.abs(jerk), axis=0) / qddd_max
    pos_ok = True
    if q is not None:
        qa = np.asarray(q, dtype=float)
        lo = np.asarray(q_lo, dtype=float)
        hi = np.asarray(q_hi, dtype=float)
        pos_ok = bool(np.all(qa >= lo - 1e-9) and np.all(qa <= hi + 1e-9))
    bad = not (np.all(np.isfinite(rv)) and np.all(np.isfinite(ra)) and np.all(np.isfinite(rj)))
    worst = (lambda r: float("inf")) if bad else (lambda r: float(np.max(r)))
    return LimitRatios(worst(rv), worst(ra), worst(rj), rv, ra, rj, pos_ok)


def twist_limit_ratios(twist: np.ndarray, T_R: float, limits) -> dict[str, float]:
    """The camera's own limit ratios (the paper's Cartesian constraints) of commanded twists.

    Args:
        twist: (K, 6) camera twists ``[v; ω]`` (camera frame) commanded at each tick.
        limits: :class:`~ravs_joint.servo.mapping.CartesianLimits`.

    Returns:
        ``v, a, j`` for the camera's translation ``(v_x, v_y, v_z)`` (Euclidean norms of the
        velocity and of its finite differences, rest before the first tick, as in
        :func:`finite_differences`) against ``v_max, a_max, j_max``; ``w, alpha, zeta`` for its
        rotation ``(ω_x, ω_y, ω_z)`` against ``w_max, alpha_max, zeta_max``: a tool-speed limit
        holds for the whole motion, the held height and tilt included.
    """
    tw = np.asarray(twist, dtype=float)
    if tw.ndim != 2 or tw.shape[1] != 6:
        raise ValueError(f"twist must have shape (K, 6), got {tw.shape}")
    if tw.shape[0] == 0:
        return dict.fromkeys(("v", "a", "j", "w", "alpha", "zeta"), 0.0)
    lin, rot = tw[:, :3], tw[:, 3:]
    la, lj = finite_differences(lin, T_R)
    ra, rj = finite_differences(rot, T_R)
    def norm(x: np.ndarray) -> float:
        return float(np.max(np.linalg.norm(x, axis=1)))

    return {"v": norm(lin) / limits.v_max, "a": norm(la) / limits.a_max, "j": norm(lj) / limits.j_max,
            "w": norm(rot) / limits.w_max, "alpha": norm(ra) / limits.alpha_max, "zeta": norm(rj) / limits.zeta_max}
