"""The joint-space planner of this project.

Per detection: the paper's twist targets ``(v_x, v_y, ω_z) = −(v_max r_n,f, ω_max φ_n,f)``
(eq. 8–9, signs toward the target: an object right of the image centre moves the camera +x), the held DoF from forward kinematics, mapped through the
damped pseudo-inverse of the camera Jacobian at the current configuration (plus null-space
motion away from joint limits on redundant arms) to joint-velocity targets; then the limit
guard (planning.guard) builds the segment: a quintic per joint over the shortest detection
interval, replaced by Ruckig where the quintic would break a limit, scaled down or braking
near a position limit. Near a singularity the Jacobian is damped and the servoed twist slowed
by ``σ_min / ε``.

The joint targets end with zero acceleration and jerk rather than the paper's
``v̇_t = v̇max·r``, ``v̈_t = v̈max·r``: a profile that ends accelerating cannot be held until the
next, asynchronous detection without breaking the jerk limit (the finite differences of the
commanded velocity at T_R must stay within it), and the Cartesian
planner keeps the paper's conditions for comparison.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..robot import RobotModel
from ..servo.mapping import CartesianLimits
from .base import DiffIKParams, GuardParams, ReplanInput, ReplanResult
from .diffik import damped_pinv, held_parts, joint_limit_gradient
from .guard import LimitGuard
from .segments import RestSegment, Segment
from .status import Status


#: Share of the camera's speed limits the joint targets are held to: room for the blend between
#: two targets and for J changing within a segment, so the commanded camera speed stays within them.
SPEED_SHARE = 0.99


def within_camera_speed(J: np.ndarray, qd: np.ndarray, v_max: float, w_max: float) -> np.ndarray:
    """Joint velocities ``qd`` (nv,) scaled down, direction kept, so that the camera's linear speed
    ``‖(J qd)[:3]‖ ≤ v_max`` (m/s) and angular speed ``‖(J qd)[3:]‖ ≤ w_max`` (rad/s); ``J`` (6, nv).
    Within both already: ``qd`` itself."""
    twist = J @ qd
    v, w = twist[:3], twist[3:]
    # the norms as numpy.linalg.norm computes them (sqrt of the dot product), without its wrapper
    over = max(math.sqrt(v.dot(v)) / v_max, math.sqrt(w.dot(w)) / w_max, 1.0)
    return qd if over == 1.0 else qd / over      # x / 1.0 == x


class JointPlanner:
    """Joint-space planner with the limit guard.

    Args:
        robot: the servoed robot (its limits are enforced).
        cartesian: twist limits that scale the paper's targets (v_max, w_max used).
        T_R, T_D: controller and detection periods (s).
        diffik: differential-kinematics parameters.
        guard: guard parameters.
    """

    name = "joint"

    def __init__(self, robot: RobotModel, cartesian: CartesianLimits, T_R: float, T_D: float,
                 diffik: DiffIKParams, guard: GuardParams) -> None:
        self.robot = robot
        self.cartesian = cartesian
        self.diffik = diffik
        self.guard = LimitGuard(robot.limits, T_R, T_D, guard.position_margin, guard.extra_ticks)
        self.redundant = robot.nv > 6
        w = np.asarray(diffik.weights, dtype=float)
        self._weights = None if (w == 1.0).all() else w      # unit weights change no number: skip them
        self._neutral = pin.neutral(robot.model)
        self._q_shape, self._eye = (robot.nq,), np.eye(robot.nv)
        # revolute and prismatic joints at a zero neutral: pin.difference(neutral, q) is q - 0 = q exactly
        self._angles_are_q = robot.nq == robot.nv and not np.any(self._neutral)
        lim = robot.limits
        finite = np.isfinite(lim.lower) & np.isfinite(lim.upper)     # as diffik.joint_limit_gradient
        lo, hi = np.where(finite, lim.lower, 0.0), np.where(finite, lim.upper, 0.0)
        self._gradient = (bool(finite.all()), list(zip((0.5 * (lo + hi)).tolist(), (0.5 * (hi - lo)).tolist())))
        self._segment: Segment = RestSegment(robot.nv)
        self._t0 = 0.0
        self._reference = None

    def start(self, q: np.ndarray) -> None:
        """Begin at rest at configuration ``q`` (nq,); its camera height and tilt are held."""
        self._segment = RestSegment(self.robot.nv)
        self._t0 = 0.0
        self._reference = self.robot.camera_pose(q)
        self._held = (self._reference.rotation[:, 2], self._reference.translation)   # optical axis, position

    def _kinematics(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The camera's rotation (3, 3), position (3,) and LOCAL Jacobian (6, nv) at ``q`` (nq,): the
        calls of ``RobotModel.camera_pose_and_jacobian``, without its checks and copies."""
        robot = self.robot
        if getattr(q, "shape", None) != self._q_shape:   # not an array of nq: the checked call (or its error)
            pose, J = robot.camera_pose_and_jacobian(q)
            return pose.rotation, pose.translation, J
        model, data, fid = robot.model, robot.data, robot.camera_frame_id
        pin.computeJointJacobians(model, data, q)
        M = pin.updateFramePlacement(model, data, fid)
        return M.rotation, M.translation, pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL)

    def joint_targets(self, q: np.ndarray, r_nf: np.ndarray, phi_nf: float,
                      angles: np.ndarray | None = None, reserve: np.ndarray | None = None) -> tuple[np.ndarray, set, dict]:
        """Joint-velocity targets (nv,) rad/s for the filtered direction and orientation at ``q``
        (``angles``: its joint values, ``robot.angles_from_q(q)``, if known; ``reserve`` (nv,):
        joint velocities the motion under way will still add before its acceleration is gone,
        kept out of the camera's speed budget)."""
        p = self.diffik
        R, position, J = self._kinematics(q)
        inv = damped_pinv(J, p.epsilon, p.lambda_max, self._weights)
        statuses, details = set(), {}
        slow = 1.0
        if inv.sigma_min < p.epsilon:
            slow = inv.sigma_min / p.epsilon
            statuses.add(Status.SINGULARITY)
            details[Status.SINGULARITY] = f"sigma_min {inv.sigma_min:.4g} < {p.epsilon:g}: damped, slowed x{slow:.2f}"
        v, w = held_parts(R, position, *self._held, p.hold_gain_height, p.hold_gain_tilt)
        c = self.cartesian
        k = -c.v_max * slow
        r_x, r_y = np.asarray(r_nf, dtype=float).tolist()
        # diffik.servo_twist of (k r_nf, -ω_max slow φ_nf), assembled from the held parts directly
        V = np.array([k * r_x, k * r_y, v[2], w[0], w[1], -c.w_max * slow * float(phi_nf)], dtype=float)
        target = inv.pinv @ V
        if self.redundant and p.null_speed > 0:
            angles = self._angles(q) if angles is None else angles
            all_finite, ranges = self._gradient
            if all_finite:   # diffik.joint_limit_gradient's numbers (per joint, in plain floats), its ranges kept
                speed = -p.null_speed
                gradient = np.array([speed * (x - mid) / half for x, (mid, half) in zip(angles.tolist(), ranges)])
            else:
                lim = self.robot.limits
                gradient = joint_limit_gradient(angles, lim.lower, lim.upper, p.null_speed)
            target = target + (self._eye - inv.pinv @ J) @ gradient     # inv.null, with I kept
        v_budget, w_budget = SPEED_SHARE * c.v_max, SPEED_SHARE * c.w_max
        if reserve is not None:
            extra = J @ reserve
            v_budget = max(0.5 * v_budget, v_budget - float(np.linalg.norm(extra[:3])))
            w_budget = max(0.5 * w_budget, w_budget - float(np.linalg.norm(extra[3:])))
        return within_camera_speed(J, target, v_budget, w_budget), statuses, details

    def replan(self, inp: ReplanInput) -> ReplanResult:
        """Start a new segment at ``inp.t`` (s) from configuration ``inp.q`` (nq,), continuing from
        the exact state of the segment being left (the measured ``inp.qd`` is not used)."""
        angles = self._angles(inp.q)
        _, _, a0, _ = self._segment.state(inp.t - self._t0)
        # the velocity the current acceleration still adds when jerked to zero at the limit: a|a|/(2 j)
        reserve = a0 * np.abs(a0) / (2.0 * self.guard.jmax)
        target, statuses, details = self.joint_targets(inp.q, inp.r_nf, inp.phi_nf, angles, reserve)
        result = self.guard.plan(angles, self._segment, inp.t - self._t0, target)
        statuses |= result.statuses
        details.update(result.details)
        if Status.PLAN_FAILED not in result.statuses:
            self._segment, self._t0 = result.segment, inp.t
        return ReplanResult(statuses, details, result.ruckig_result)

    def _angles(self, q: np.ndarray) -> np.ndarray:
        """``robot.angles_from_q(q)``: the same ``pin.difference`` from the neutral configuration."""
        if getattr(q, "shape", None) != self._q_shape:   # not an array of nq: the checked call (or its error)
            return self.robot.angles_from_q(q)
        if self._angles_are_q:
            return np.asarray(q, dtype=float)       # read only, by the guard and the null-space term
        return pin.difference(self.robot.model, self._neutral, np.asarray(q, dtype=float))

    def command(self, t: float, q: np.ndarray) -> np.ndarray:
        """Joint velocities (nv,) rad/s to send at tick time ``t`` (s)."""
        return self._segment.velocity(t - self._t0)
