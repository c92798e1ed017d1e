"""Direction and orientation from an OBB, and their normalization: eq. (2) and (3).

Signs: ``r = ξ − c`` (px) and ``e_φ = wrap(φ* − φ)`` over the task's symmetry
period (rad). Both are normalized to unit size far from the target and scaled down linearly
inside the vicinities ``U_r`` (px) and ``U_φ`` (rad), so the planner slows on the approach; within
the aligned tolerance they are zero ("0, if aligned").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..transforms import wrap_angle


@dataclass(frozen=True)
class ServoError:
    """Image-space error of one detection.

    Attributes:
        r: direction ``ξ − c`` (2,), px.
        e_phi: orientation error ``wrap(φ* − φ)``, rad.
    """

    r: np.ndarray
    e_phi: float


def image_errors(center: np.ndarray, angle: float, target: np.ndarray, phi_target: float = 0.0,
                 period: float = np.pi) -> ServoError:
    """Direction ``r = ξ − c`` (px) and orientation error ``e_φ = wrap(φ* − φ)`` (rad), Algorithm 1.

    Args:
        center: OBB centre ``c`` (2,), px.
        angle: OBB angle ``φ`` (rad): the long axis from +u toward +v, in [−π/2, π/2).
        target: target pixel ``ξ`` (2,).
        phi_target: target orientation ``φ*`` (rad).
        period: symmetry period of the object's orientation (rad), π for a box.
    """
    c = np.asarray(center, dtype=float).reshape(2)
    xi = np.asarray(target, dtype=float).reshape(2)
    return ServoError(xi - c, float(wrap_angle(phi_target - angle, period)))


def normalize_direction(r: np.ndarray, U_r: float, aligned_tol: float = 0.0) -> np.ndarray:
    """Normalized direction ``r_n`` (2,), eq. (2).

    ``r_n = r / ‖r‖`` if ``‖r‖ ≥ U_r``; ``r / U_r`` if ``‖r‖ < U_r``; ``0`` if aligned
    (``‖r‖ ≤ aligned_tol``). So ``‖r_n‖ ≤ 1``.

    Args:
        r: direction (2,), px.
        U_r: vicinity (px), > 0.
        aligned_tol: aligned tolerance (px), ≥ 0.
    """
    r = np.asarray(r, dtype=float)
    if r.shape != (2,):
        raise ValueError(f"r must have shape (2,), got {r.shape}")
    if U_r <= 0:
        raise ValueError(f"U_r must be positive, got {U_r}")
    norm = float(np.hypot(r[0], r[1]))
    if not np.isfinite(norm) or norm <= aligned_tol:
        return np.zeros(2)
    return r / norm if norm >= U_r else r / U_r


def normalize_orientation(e_phi: float, U_phi: float, aligned_tol: float = 0.0) -> float:
    """Normalized orientation ``φ_n``, eq. (3).

    ``φ_n = φ / |φ|`` if ``|φ| ≥ U_φ``; ``φ / U_φ`` if ``|φ| < U_φ``; ``0`` if aligned
    (``|φ| ≤ aligned_tol``), with ``φ`` the orientation error ``e_φ`` (rad). So ``|φ_n| ≤ 1``.
    """
    if U_phi <= 0:
        raise ValueError(f"U_phi must be positive, got {U_phi}")
    e = float(e_phi)
    if not np.isfinite(e) or abs(e) <= aligned_tol:
        return 0.0
    return float(np.sign(e)) if abs(e) >= U_phi else e / U_phi
