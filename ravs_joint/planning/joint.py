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

import numpy as np

from ..robot import RobotModel
from ..servo.mapping import CartesianLimits
from .base import DiffIKParams, GuardParams, ReplanInput, ReplanResult
from .diffik import damped_pinv, hold_twist, joint_limit_gradient, servo_twist
from .guard import LimitGuard
from .segments import RestSegment, Segment
from .status import Status


#: Share of the camera's speed limits the joint targets are held to: room for the blend between
#: two targets and for J changing within a segment, so the commanded camera speed stays within them.
SPEED_SHARE = 0.99


def within_camera_speed(J: np.ndarray, qd: np.ndarray, v_max: float, w_max: float) -> np.ndarray:
    """Joint velocities ``qd`` (nv,) scaled down, direction kept, so that the camera's linear speed
    ``‖(J qd)[:3]‖ ≤ v_max`` (m/s) and angular speed ``‖(J qd)[3:]‖ ≤ w_max`` (rad/s); ``J`` (6, nv)."""
    twist = J @ qd
    over = max(float(np.linalg.norm(twist[:3])) / v_max, float(np.linalg.norm(twist[3:])) / w_max, 1.0)
    return qd / over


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
        self._segment: Segment = RestSegment(robot.nv)
        self._t0 = 0.0
        self._reference = None

    def start(self, q: np.ndarray) -> None:
        """Begin at rest at configuration ``q`` (nq,); its camera height and tilt are held."""
        self._segment = RestSegment(self.robot.nv)
        self._t0 = 0.0
        self._reference = self.robot.camera_pose(q)

    def joint_targets(self, q: np.ndarray, r_nf: np.ndarray, phi_nf: float) -> tuple[np.ndarray, set, dict]:
        """Joint-velocity targets (nv,) rad/s for the filtered direction and orientation at ``q``."""
        p = self.diffik
        pose, J = self.robot.camera_pose_and_jacobian(q)
        inv = damped_pinv(J, p.epsilon, p.lambda_max, np.asarray(p.weights))
        statuses, details = set(), {}
        slow = 1.0
        if inv.sigma_min < p.epsilon:
            slow = inv.sigma_min / p.epsilon
            statuses.add(Status.SINGULARITY)
            details[Status.SINGULARITY] = f"sigma_min {inv.sigma_min:.4g} < {p.epsilon:g}: damped, slowed x{slow:.2f}"
        hold = hold_twist(pose, self._reference, p.hold_gain_height, p.hold_gain_tilt)
        c = self.cartesian
        V = servo_twist(-c.v_max * slow * np.asarray(r_nf), -c.w_max * slow * float(phi_nf), hold)
        target = inv.pinv @ V
        if self.redundant and p.null_speed > 0:
            lim = self.robot.limits
            target = target + inv.null @ joint_limit_gradient(self.robot.angles_from_q(q), lim.lower, lim.upper, p.null_speed)
        return within_camera_speed(J, target, SPEED_SHARE * c.v_max, SPEED_SHARE * c.w_max), statuses, details

    def replan(self, inp: ReplanInput) -> ReplanResult:
        """Start a new segment at ``inp.t`` (s) from configuration ``inp.q`` (nq,), continuing from
        the exact state of the segment being left (the measured ``inp.qd`` is not used)."""
        target, statuses, details = self.joint_targets(inp.q, inp.r_nf, inp.phi_nf)
        result = self.guard.plan(self.robot.angles_from_q(inp.q), self._segment, inp.t - self._t0, target)
        statuses |= result.statuses
        details.update(result.details)
        if Status.PLAN_FAILED not in result.statuses:
            self._segment, self._t0 = result.segment, inp.t
        return ReplanResult(statuses, details, result.ruckig_result)

    def command(self, t: float, q: np.ndarray) -> np.ndarray:
        """Joint velocities (nv,) rad/s to send at tick time ``t`` (s)."""
        return self._segment.velocity(t - self._t0)
