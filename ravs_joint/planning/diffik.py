"""Differential kinematics: camera twists to joint velocities.

* :func:`damped_pinv` — damped least squares ``J⁺ = Jᵀ (J Jᵀ + λ² I)⁻¹`` from the singular values, with
  the damping raised smoothly as the smallest singular value falls below a threshold
  (Nakamura & Hanafusa; Chiaverini): ``λ² = λ_max² (1 − (σ_min/ε)²)`` for ``σ_min < ε``;
  :class:`DampedSolver` — the same inverse applied to twists, without forming it.
* :func:`hold_twist` — the camera's uncommanded DoF (height along the table normal, tilt about
  x and y) driven back to their start values, so long runs do not drift (:func:`held_parts`: the
  same from the poses' arrays, in two parts).
* :func:`joint_limit_gradient` — a null-space velocity away from the joint limits on redundant
  arms.
* :func:`camera_twist_to_joints` — the servoed twist with the held DoF, through the damped
  pseudo-inverse at the current configuration (what the Cartesian and IBVS planners send);
  :func:`singularity_status` — the status code when that inverse is damped.
* :func:`servo_twist` — assembles the 6-D camera twist ``[v; ω]`` (camera frame, Pinocchio
  LOCAL) from the servoed components ``(v_x, v_y, ω_z)`` and the held ones.

Units: J is (6, n) with rows m/s and rad/s per rad/s of joint velocity.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

try:   # numpy.linalg's LAPACK gufuncs (private): numpy.linalg.eigh and eigvalsh call the same ones
    from numpy.linalg import _umath_linalg
    _EIGH = getattr(_umath_linalg, "eigh_lo", None)
    _EIGVALSH = getattr(_umath_linalg, "eigvalsh_lo", None)
except ImportError:  # pragma: no cover - a numpy without the private module
    _EIGH = _EIGVALSH = None

from ..robot import RobotModel
from .base import DiffIKParams
from .quintic_checks import solve
from .status import Status


class DampedInverse:
    """Result of :func:`damped_pinv`.

    Attributes:
        pinv: (n, 6) damped pseudo-inverse.
        sigma_min: smallest singular value of J (of the min(6, n) ones).
        damping: λ used (same units as σ).
        null: (n, n) null-space projector ``I − J⁺ J`` (zero-ish for n ≤ 6), computed when first read.
    """

    __slots__ = ("pinv", "sigma_min", "damping", "_J", "_null")

    def __init__(self, pinv: np.ndarray, sigma_min: float, damping: float, J: np.ndarray) -> None:
        self.pinv, self.sigma_min, self.damping, self._J, self._null = pinv, sigma_min, damping, J, None

    @property
    def null(self) -> np.ndarray:
        if self._null is None:
            self._null = np.eye(self._J.shape[1]) - self.pinv @ self._J
        return self._null


def _gram_eigvalsh(G: np.ndarray) -> np.ndarray:
    """``numpy.linalg.eigvalsh(G)``: the ascending eigenvalues (k,) of a real symmetric (k, k)
    matrix, from its LAPACK call without the Python wrapper.

    Raises:
        numpy.linalg.LinAlgError: ``G`` is not finite.
    """
    _check_finite(G)
    w = None
    if _EIGVALSH is not None:
        try:
            w = _EIGVALSH(G, signature="d->d")
        except (TypeError, ValueError):   # pragma: no cover - another numpy's gufunc signature
            w = None
    return np.linalg.eigvalsh(G) if w is None else w


def _check_finite(G: np.ndarray) -> None:
    """LinAlgError unless the Gram matrix ``G`` of a Jacobian is finite: its diagonal holds the
    squares of every entry of the Jacobian, so one non-finite entry makes the trace non-finite."""
    t = float(G.trace())
    if not t - t == 0.0:
        raise np.linalg.LinAlgError("the Jacobian is not finite")


def _gram_eigh(G: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``numpy.linalg.eigh(G)`` of a real symmetric (k, k) matrix: its LAPACK call without the
    Python wrapper; ascending eigenvalues (k,) and their eigenvectors as columns (k, k).

    Raises:
        numpy.linalg.LinAlgError: ``G`` is not finite.
    """
    _check_finite(G)
    if _EIGH is not None:
        try:
            return _EIGH(G, signature="d->dd")
        except (TypeError, ValueError):   # pragma: no cover - another numpy's gufunc signature
            pass
    return np.linalg.eigh(G)  # pragma: no cover


def damped_pinv(J: np.ndarray, epsilon: float, lambda_max: float, weights: np.ndarray | None = None) -> DampedInverse:
    """Damped least-squares pseudo-inverse of ``J`` (6, n).

    The singular values σ and singular vectors come from the eigen-decomposition of the smaller
    Gram matrix (``Jᵀ J`` for n ≤ 6, ``J Jᵀ`` otherwise; its eigenvalues are σ²): it costs less
    than the SVD of a (6, n) matrix, and the squared condition number it works with is harmless,
    since below ``epsilon`` the inverse is damped anyway (agreement with the SVD: 1e-11 relative).

    Args:
        J: task Jacobian (6, n).
        epsilon: σ_min below which damping starts (> 0).
        lambda_max: damping at σ_min = 0.
        weights: optional (6,) task-row weights (least squares ``min ‖W (J q̇ − V)‖``): the
            relative importance of twist rows when the arm cannot do all six (n < 6).

    Raises:
        ValueError: ``J`` or ``weights`` of the wrong shape.
        numpy.linalg.LinAlgError: ``J`` is not finite.
    """
    J, W = _checked(J, weights)
    Jw = J if W is None else J * W[:, None]
    JT, tall, vectors, inv, sigma_min, lam2 = _spectrum(Jw, epsilon, lambda_max)
    # (Jᵀ J + λ² I)⁻¹ Jᵀ = V diag(1/(σ²+λ²)) Vᵀ Jᵀ, or Jᵀ (J Jᵀ + λ² I)⁻¹ = Jᵀ U diag(1/(σ²+λ²)) Uᵀ
    pinv_w = ((vectors * inv) @ (vectors.T @ JT)) if tall else ((JT @ vectors) * inv) @ vectors.T
    pinv = pinv_w if W is None else pinv_w * W[None, :]
    return DampedInverse(pinv, sigma_min, math.sqrt(lam2), J)


class DampedSolver:
    """The damped least-squares map of :func:`damped_pinv` applied to twists without forming the
    (n, 6) inverse: ``solve(V)`` is ``damped_pinv(J, …).pinv @ V`` (what a planner that maps one
    twist a detection needs). Where ``σ_min ≥ epsilon`` (no damping, the usual case) it needs only
    the Gram matrix's eigenvalues and one linear solve, ``Jᵀ (J Jᵀ)⁻¹ V`` or ``(Jᵀ J)⁻¹ Jᵀ V``;
    below, the eigenvectors of :func:`damped_pinv`.

    Attributes:
        sigma_min: smallest singular value of J (of the min(6, n) ones).
        damping: λ used (same units as σ).

    Raises (at construction):
        ValueError: ``J`` (6, n) or ``weights`` (6,) of the wrong shape.
        numpy.linalg.LinAlgError: ``J`` is not finite.
    """

    __slots__ = ("sigma_min", "damping", "_W", "_JT", "_tall", "_G", "_vectors", "_inv")

    def __init__(self, J: np.ndarray, epsilon: float, lambda_max: float, weights: np.ndarray | None = None) -> None:
        J, self._W = _checked(J, weights)
        Jw = J if self._W is None else J * self._W[:, None]
        self._tall = tall = Jw.shape[1] <= 6
        self._JT = JT = Jw.T
        G = JT @ Jw if tall else Jw @ JT
        s2 = _gram_eigvalsh(G)
        if s2[0] >= epsilon * epsilon:          # σ_min ≥ ε: λ = 0, a plain least-squares solve
            self.sigma_min, self.damping, self._G, self._vectors, self._inv = math.sqrt(float(s2[0])), 0.0, G, None, None
        else:
            self._JT, _, self._vectors, self._inv, self.sigma_min, lam2 = _spectrum(Jw, epsilon, lambda_max)
            self.damping, self._G = math.sqrt(lam2), None

    def solve(self, V: np.ndarray) -> np.ndarray:
        """Joint velocities (n,) rad/s for the twist ``V`` (6,) m/s, rad/s (ValueError naming another shape)."""
        V = np.asarray(V, dtype=float)
        if V.shape != (6,):
            raise ValueError(f"V must have shape (6,), got {V.shape}")
        if self._W is not None:
            V = V * self._W
        JT = self._JT
        if self._G is not None:
            return solve(self._G, (JT @ V)[:, None])[:, 0] if self._tall else JT @ solve(self._G, V[:, None])[:, 0]
        E = self._vectors
        return (E @ (self._inv * (E.T @ (JT @ V)))) if self._tall else JT @ (E @ (self._inv * (E.T @ V)))


def _checked(J: np.ndarray, weights: np.ndarray | None) -> tuple[np.ndarray, np.ndarray | None]:
    """``J`` (6, n) as floats and the row weights (6,), None where they are all 1 (x * 1.0 == x:
    the same numbers, fewer operations); ValueError naming a wrong shape."""
    J = np.asarray(J, dtype=float)
    if J.ndim != 2 or J.shape[0] != 6:
        raise ValueError(f"J must have shape (6, n), got {J.shape}")
    W = None if weights is None else np.asarray(weights, dtype=float)
    if W is not None and W.shape != (6,):
        raise ValueError(f"weights must have shape (6,), got {W.shape}")
    return J, (None if W is not None and (W == 1.0).all() else W)


def _spectrum(Jw: np.ndarray, epsilon: float, lambda_max: float) -> tuple:
    """What :func:`damped_pinv` and :func:`damped_solve` build on: ``Jwᵀ`` (n, 6), whether ``Jw``
    is tall (n ≤ 6: the Gram matrix is ``Jᵀ J``), the Gram matrix's eigenvectors (k, k), the
    damped inverse eigenvalues ``1/(σ² + λ²)`` (k,) (0 for an undamped σ = 0: no gain on a
    direction J cannot move), σ_min and λ²."""
    tall = Jw.shape[1] <= 6
    JT = Jw.T
    s2, vectors = _gram_eigh(JT @ Jw if tall else Jw @ JT)     # ascending σ², (k, k)
    if s2[0] < 0.0:                                            # round-off below an exact zero (ascending:
        s2 = np.maximum(s2, 0.0)                               # the smallest first)
    sigma_min = math.sqrt(float(s2[0]))
    lam2 = 0.0
    if sigma_min < epsilon:
        lam2 = lambda_max**2 * (1.0 - (sigma_min / epsilon) ** 2)
    d = s2 + lam2 if lam2 else s2
    inv = 1.0 / d if d[0] > 0.0 else np.divide(1.0, d, out=np.zeros_like(d), where=d > 0.0)
    return JT, tall, vectors, inv, sigma_min, lam2


def hold_twist(pose: pin.SE3, reference: pin.SE3, gain_height: float, gain_tilt: float) -> np.ndarray:
    """Twist (6,) in the camera frame that brings the held DoF back to ``reference``.

    The held DoF are the camera's distance along the reference optical axis ``n`` (the table
    normal) and the tilt of its optical axis away from ``n``. Only components 2 (v_z), 3 and
    4 (ω_x, ω_y) are used by :func:`servo_twist`.

    Args:
        pose: current camera pose in the base frame.
        reference: camera pose whose height and tilt are held (the start pose).
        gain_height, gain_tilt: proportional gains (1/s).
    """
    return np.concatenate(held_parts(pose.rotation, pose.translation, reference.rotation[:, 2], reference.translation,
                                     gain_height, gain_tilt))


def held_parts(R: np.ndarray, p: np.ndarray, n: np.ndarray, p_ref: np.ndarray, gain_height: float,
               gain_tilt: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`hold_twist` as its linear and angular parts (3,) each, from the arrays of the poses:
    the camera's rotation ``R`` (3, 3) and position ``p`` (3,), the reference's optical axis ``n``
    (3,) and position ``p_ref`` (3,) (a planner keeps the reference's once)."""
    (z0, z1, z2), (n0, n1, n2) = R[:, 2].tolist(), n.tolist()
    (p0, p1, p2), (r0, r1, r2) = p.tolist(), p_ref.tolist()
    k = gain_height * (n0 * (r0 - p0) + n1 * (r1 - p1) + n2 * (r2 - p2))   # 1/s · m, + means move along n
    # in the base frame v = k n and ω = gain_tilt (z × n) (rotates z toward n); in the camera's, Rᵀ v and Rᵀ ω
    v = (k * n0, k * n1, k * n2)
    w = (gain_tilt * (z1 * n2 - z2 * n1), gain_tilt * (z2 * n0 - z0 * n2), gain_tilt * (z0 * n1 - z1 * n0))
    (a, b, c), (d, e, f), (g, h, i) = R.tolist()
    return (np.array([a * v[0] + d * v[1] + g * v[2], b * v[0] + e * v[1] + h * v[2], c * v[0] + f * v[1] + i * v[2]]),
            np.array([a * w[0] + d * w[1] + g * w[2], b * w[0] + e * w[1] + h * w[2], c * w[0] + f * w[1] + i * w[2]]))


def servo_twist(v_xy: np.ndarray, w_z: float, hold: np.ndarray) -> np.ndarray:
    """Camera twist ``[v_x, v_y, v_z, ω_x, ω_y, ω_z]`` (6,): servoed ``v_xy`` (2,) m/s and
    ``w_z`` rad/s, held components (v_z, ω_x, ω_y) from ``hold`` (6,)."""
    return np.array([v_xy[0], v_xy[1], hold[2], hold[3], hold[4], w_z], dtype=float)


def joint_limit_gradient(angles: np.ndarray, lower: np.ndarray, upper: np.ndarray, speed: float) -> np.ndarray:
    """Null-space velocity (n,) rad/s pushing each joint toward the middle of its range.

    ``q̇_0,i = −speed · (q_i − mid_i) / half_range_i``: ``speed`` (rad/s) at a limit, zero in the
    middle and for joints without limits.
    """
    finite = np.isfinite(lower) & np.isfinite(upper)
    out = np.zeros_like(np.asarray(angles, dtype=float))
    mid = 0.5 * (lower[finite] + upper[finite])
    half = 0.5 * (upper[finite] - lower[finite])
    out[finite] = -speed * (angles[finite] - mid) / half
    return out


def camera_twist_to_joints(robot: RobotModel, diffik: DiffIKParams, reference: pin.SE3, q: np.ndarray,
                           v_xy: np.ndarray, w_z: float) -> np.ndarray:
    """Joint velocities (nv,) rad/s at configuration ``q`` (nq,) for the camera twist ``v_xy`` (2,)
    m/s, ``w_z`` rad/s (camera frame), the uncommanded DoF held at ``reference`` (the start pose),
    through the damped pseudo-inverse of the camera Jacobian (no null-space motion)."""
    p = diffik
    pose, J = robot.camera_pose_and_jacobian(q)
    inv = damped_pinv(J, p.epsilon, p.lambda_max, np.asarray(p.weights))
    V = servo_twist(v_xy, w_z, hold_twist(pose, reference, p.hold_gain_height, p.hold_gain_tilt))
    return inv.pinv @ V


#: Stopped (the core's detection timeout) or, for ``joint``, aligned or resting, a command below this
#: share of every joint's speed limit is zero: the held height and tilt corrections decay toward zero
#: but never reach it (1e-14 rad/s after 15 s), and an arm told 1e-14 rad/s never stops.
STOP_FLOOR = 1e-6


def stopped_command(qd: np.ndarray, v_max: np.ndarray) -> np.ndarray:
    """``qd`` (nv,) rad/s, or exact zeros once every joint is below :data:`STOP_FLOOR` of its speed
    limit ``v_max`` (nv,) rad/s (a step of at most 1e-6 of it: far inside the acceleration and jerk limits)."""
    return np.zeros_like(qd) if bool(np.all(np.abs(qd) <= STOP_FLOOR * v_max)) else qd


def singularity_status(robot: RobotModel, q: np.ndarray, epsilon: float) -> tuple[set, dict]:
    """``({SINGULARITY}, detail)`` when the camera Jacobian's σ_min at ``q`` is below ``epsilon``
    (the pseudo-inverse is damped there), else ``(set(), {})``."""
    sigma_min = float(np.linalg.svd(robot.camera_jacobian(q), compute_uv=False)[-1])
    if sigma_min < epsilon:
        return {Status.SINGULARITY}, {Status.SINGULARITY: f"sigma_min {sigma_min:.4g} < {epsilon:g}: damped"}
    return set(), {}
