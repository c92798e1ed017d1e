"""Classical image-based visual servoing (IBVS): the baseline a user would otherwise pick.

Features: the four corners of the detected OBB, in normalized image coordinates
``x = (u − c_x)/f_x``, ``y = (v − c_y)/f_y``, against the four corners of the desired OBB (centre
``ξ``, angle ``φ*``, the *detected* sides ``w, h`` so that the uncontrolled depth does not enter the
error). Control law: ViSP 3.5's ``vpServo::computeControlLaw`` (eye-in-hand, CURRENT interaction
matrix, the camera's DoF restricted by ``setCameraDoF``), as Chaumette & Hutchinson (2006) write it:

    e = s − s*,    e₁ = L⁺ e,    V = −λ(‖e₁‖∞) · e₁,

where ``L`` (8, 3) is the stacked point interaction matrix at the current corners and the
working distance ``Z``, reduced to the camera's servoed DoF ``(v_x, v_y, ω_z)``; ``e₁`` (3,) is
the velocity-space error (m, m, rad) and ``λ`` is ViSP's adaptive gain (:func:`adaptive_gain`) of
its *infinity norm*, as ``vpAdaptiveGain::operator()(const vpColVector &)`` takes it (not of
``‖e‖``). The twist is saturated as ``vpRobot::saturateVelocities`` does (:func:`saturate`: one
factor for the whole twist from the per-component limits ``|v_x|, |v_y| ≤ v_max``,
``|ω_z| ≤ w_max``), computed at each detection and held until the next (ViSP's simulator applies
each command for one period, as a constant twist in the camera frame); every tick it is turned
into joint velocities exactly like the Cartesian planner (damped pseudo-inverse, held DoF). No
joint limit is enforced: the method as a user would run it.

Signs (OpenCV optical frame, x along +u, y along +v): a static point moves as ``ẋ = −v_x / Z + …`` (so ``u̇ = −f_x v_x / Z``) and a
box rotates as ``φ̇ = −ω_z``.
"""

from __future__ import annotations

import numpy as np

from ..perception.obb import OBB
from ..robot import RobotModel
from ..servo.mapping import CartesianLimits
from ..transforms import wrap_angle
from .base import DiffIKParams, IBVSParams, ReplanInput, ReplanResult
from .diffik import camera_twist_to_joints, singularity_status, stopped_command

#: Columns of the point interaction matrix kept by the planner: v_x, v_y, ω_z.
SERVOED = (0, 1, 5)


def obb_corners(cx: float, cy: float, w: float, h: float, angle: float) -> np.ndarray:
    """The four corners (4, 2) in px of the box centred at ``(cx, cy)`` px, sides ``w, h`` px,
    long axis at ``angle`` rad (any value, not wrapped).

    Fixed order, that of :meth:`OBB.corners`: ``c + a + b, c − a + b, c − a − b, c + a − b``
    with ``a = (w/2)(cos φ, sin φ)`` and ``b = (h/2)(−sin φ, cos φ)``.
    """
    return OBB(float(cx), float(cy), float(w), float(h), float(angle)).corners()


def normalized_points(uv: np.ndarray, fx: float, fy: float, cx: float, cy: float) -> np.ndarray:
    """Pixels (n, 2) to normalized image coordinates (n, 2): ``((u − c_x)/f_x, (v − c_y)/f_y)``."""
    uv = np.asarray(uv, dtype=float).reshape(-1, 2)
    return np.column_stack([(uv[:, 0] - cx) / fx, (uv[:, 1] - cy) / fy])


def point_interaction(x: float, y: float, Z: float) -> np.ndarray:
    """Interaction matrix (2, 6) of an image point at normalized ``(x, y)`` and depth ``Z`` (m).

    ``(ẋ, ẏ) = L (v_x, v_y, v_z, ω_x, ω_y, ω_z)`` for a static point and the camera twist in the
    camera (OpenCV optical) frame, m/s and rad/s; rows in 1/s per m/s (v columns, 1/m) and per
    rad/s (ω columns, dimensionless)::

        L = [[−1/Z,    0, x/Z,    x y, −(1 + x²),  y],
             [   0, −1/Z, y/Z, 1 + y²,     −x y,  −x]]
    """
    x, y, iz = float(x), float(y), 1.0 / float(Z)
    return np.array([[-iz, 0.0, x * iz, x * y, -(1.0 + x * x), y],
                     [0.0, -iz, y * iz, 1.0 + y * y, -x * y, -x]])


def stacked_interaction(points: np.ndarray, Z: float) -> np.ndarray:
    """Interaction matrix (2n, 6) of ``n`` points (n, 2) normalized, all at depth ``Z`` (m)."""
    return np.vstack([point_interaction(x, y, Z) for x, y in np.asarray(points, dtype=float).reshape(-1, 2)])


def adaptive_gain(norm_e: float, lambda_0: float = 4.0, lambda_inf: float = 0.4, slope_0: float = 30.0) -> float:
    """ViSP's adaptive gain (1/s): ``λ(x) = (λ0 − λ∞) exp(−λ'0 x / (λ0 − λ∞)) + λ∞``.

    ``λ(0) = λ0`` (gain at convergence), ``λ → λ∞`` as ``x → ∞``, ``dλ/dx (0) = −λ'0``
    (``slope_0``). ``norm_e`` is the gain's input ``x``; the planner gives it ``‖L⁺ e‖∞`` (m or
    rad, see :func:`ibvs_twist`), as vpServo does. ``λ0 = λ∞`` gives the constant gain.
    """
    span = float(lambda_0) - float(lambda_inf)
    if span == 0.0:
        return float(lambda_0)
    return span * float(np.exp(-float(slope_0) * float(norm_e) / span)) + float(lambda_inf)


def saturate(twist: np.ndarray, v_max: float, w_max: float) -> np.ndarray:
    """The servoed twist (3,) ``(v_x, v_y, ω_z)`` scaled down as ``vpRobot::saturateVelocities``
    does: one factor ``min(1, v_max/|v_x|, v_max/|v_y|, w_max/|ω_z|)`` for the whole twist, so each
    component is within its limit (``v_max`` m/s on each of ``v_x`` and ``v_y`` separately,
    ``w_max`` rad/s on ``ω_z``) and the twist keeps its direction."""
    out = np.array(twist, dtype=float).reshape(3)
    limits = np.array([v_max, v_max, w_max], dtype=float)
    over = np.abs(out) > limits
    if np.any(over):
        out *= float(np.min(limits[over] / np.abs(out[over])))
    return out


def corner_features(detection: OBB, target_px: np.ndarray, phi_target: float, period: float) -> tuple[np.ndarray, np.ndarray]:
    """Current and desired corners (4, 2) px, in corresponding order.

    The current box is drawn at the angle equivalent to the detected one (over the symmetry
    ``period``, rad) that is nearest to ``phi_target``, so a box at +89.9° and a target at
    −89.9° (period π) are 0.2° apart, not 179.8°. The desired box has centre ``target_px``,
    angle ``phi_target`` and the detected sides. If the equivalent angle is an odd multiple of
    π/2 away (a period of π/2), the sides are swapped so the drawn box is still the detected one.
    """
    phi = float(phi_target) - float(wrap_angle(float(phi_target) - detection.angle, period))
    w, h = detection.w, detection.h
    if int(round((phi - detection.angle) / (0.5 * np.pi))) % 2:
        w, h = h, w
    current = obb_corners(detection.cx, detection.cy, w, h, phi)
    desired = obb_corners(float(target_px[0]), float(target_px[1]), w, h, float(phi_target))
    return current, desired


def ibvs_twist(current: np.ndarray, desired: np.ndarray, Z: float, gains: IBVSParams) -> tuple[np.ndarray, float]:
    """Unsaturated IBVS twist (3,) ``(v_x, v_y, ω_z)`` (m/s, rad/s) and the gain's input ``‖e₁‖∞``.

    ``e₁ = L⁺ (s − s*)`` (3,) is the velocity-space error, m for ``v_x, v_y`` and rad for ``ω_z``
    (a twist per unit gain); the twist is ``−λ(‖e₁‖∞) e₁``, ViSP's ``e = −lambda(e1) * e1``.

    Args:
        current, desired: normalized corners (n, 2) in corresponding order.
        Z: depth of the points (m).
        gains: adaptive-gain parameters.
    """
    s = np.asarray(current, dtype=float).reshape(-1)
    e = s - np.asarray(desired, dtype=float).reshape(-1)
    L = stacked_interaction(current, Z)[:, SERVOED]
    e1 = np.linalg.pinv(L) @ e
    norm_e1 = float(np.max(np.abs(e1)))
    lam = adaptive_gain(norm_e1, gains.lambda_0, gains.lambda_inf, gains.slope_0)
    return -lam * e1, norm_e1


class IBVSPlanner:
    """Point-feature IBVS on the OBB's corners, mapped to joints every tick like ``cartesian``.

    Args:
        robot: the servoed robot.
        cartesian: twist limits (v_max on each of v_x, v_y and w_max on ω_z saturate the twist).
        T_R, T_D: controller and detection periods (s).
        diffik: damping and held-DoF gains (null-space motion is not used).
        gains: adaptive gain λ0, λ∞, λ'0.
        goal: camera intrinsics (px), the points' depth Z (m: the working distance), the target
            pixel ξ, angle φ* (rad) and the task's symmetry period (rad), a
            :class:`~ravs_joint.planning.factory.ImageGoal`.
    """

    name = "ibvs"

    def __init__(self, robot: RobotModel, cartesian: CartesianLimits, T_R: float, T_D: float, diffik: DiffIKParams,
                 gains: IBVSParams, goal) -> None:
        self.robot = robot
        self.cartesian = cartesian
        self.diffik = diffik
        self.gains = gains
        self.T_R = float(T_R)
        self.T_D = float(T_D)
        self.intrinsics = (float(goal.fx), float(goal.fy), float(goal.cx), float(goal.cy))
        self.depth = float(goal.depth)
        self.target_px = np.asarray(goal.target_px, dtype=float).reshape(2)
        self.phi_target = float(goal.phi_target)
        self.period = float(goal.period)
        self._twist = np.zeros(3)
        self._reference = None
        self._stop = False

    def start(self, q: np.ndarray) -> None:
        """Begin at rest at configuration ``q`` (nq,); its camera height and tilt are held."""
        self._twist = np.zeros(3)
        self._reference = self.robot.camera_pose(q)
        self._stop = False

    def twist_for(self, detection: OBB | None) -> np.ndarray:
        """Saturated servoed twist (3,) ``(v_x, v_y, ω_z)`` for one detection (zero when None)."""
        if detection is None:
            return np.zeros(3)
        current, desired = corner_features(detection, self.target_px, self.phi_target, self.period)
        current, desired = (normalized_points(p, *self.intrinsics) for p in (current, desired))
        twist, _ = ibvs_twist(current, desired, self.depth, self.gains)
        return saturate(twist, self.cartesian.v_max, self.cartesian.w_max)

    def replan(self, inp: ReplanInput) -> ReplanResult:
        """New twist from ``inp.detection`` (the filtered ``r_nf``, ``phi_nf`` are not used); with
        ``inp.stop`` zero, and the held DoF's decaying command ends at zero."""
        self._twist = np.zeros(3) if inp.stop else self.twist_for(inp.detection)
        self._stop = inp.stop
        return ReplanResult(*singularity_status(self.robot, inp.q, self.diffik.epsilon))

    def command(self, t: float, q: np.ndarray) -> np.ndarray:
        """Joint velocities (nv,) rad/s to send at tick time ``t`` (s): the held twist mapped at ``q``."""
        qd = camera_twist_to_joints(self.robot, self.diffik, self._reference, q, self._twist[:2], float(self._twist[2]))
        return stopped_command(qd, self.robot.limits.velocity) if self._stop else qd


__all__ = ["IBVSPlanner", "adaptive_gain", "corner_features", "ibvs_twist", "normalized_points", "obb_corners",
           "point_interaction", "saturate", "stacked_interaction"]
