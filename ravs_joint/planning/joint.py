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
from .diffik import STOP_FLOOR, DampedSolver, held_parts, joint_limit_gradient
from .guard import LimitGuard
from .segments import RestSegment, RuckigSegment, Segment
from .status import Status


#: Share of the camera's speed limits the joint targets are held to: room for the blend between
#: two targets and for J changing within a segment, so the commanded camera speed stays within them.
SPEED_SHARE = 0.99
#: Re-plans of a segment whose camera speed on the way is above the share (with Ruckig, then the target scaled).
CAMERA_TRIES = 4


#: Below this share of its speed budget a target's camera speed cannot reach the budget through the
#: change of the Jacobian within one hold horizon (about a percent at the camera's own limits).
AHEAD_FROM = 0.5


def camera_speed_ratio(J: np.ndarray, qd: np.ndarray, v_max: float, w_max: float) -> float:
    """``max(‖(J qd)[:3]‖ / v_max, ‖(J qd)[3:]‖ / w_max)``: the camera's linear (m/s) and angular
    (rad/s) speed of the joint velocities ``qd`` (nv,) over their limits; ``J`` (6, nv)."""
    vx, vy, vz, wx, wy, wz = (J @ qd).tolist()      # six numbers: plain floats cost less than arrays
    return max(math.sqrt(vx * vx + vy * vy + vz * vz) / v_max, math.sqrt(wx * wx + wy * wy + wz * wz) / w_max)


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
        self._half_inv_jerk = (0.5 / self.guard.jmax).tolist()     # s³/rad: a²/(2 q⃛max) per joint
        self._rest_floor = STOP_FLOOR * self.guard.vmax             # (nv,) rad/s: below it, a resting target is zero
        self.redundant = robot.nv > 6
        w = np.asarray(diffik.weights, dtype=float)
        self._weights = None if (w == 1.0).all() else w      # unit weights change no number: skip them
        self._neutral = pin.neutral(robot.model)
        self._q_shape = (robot.nq,)
        # revolute and prismatic joints at a zero neutral: pin.difference(neutral, q) is q - 0 = q exactly
        self._angles_are_q = robot.nq == robot.nv and not np.any(self._neutral)
        lim = robot.limits
        finite = np.isfinite(lim.lower) & np.isfinite(lim.upper)     # as diffik.joint_limit_gradient
        lo, hi = np.where(finite, lim.lower, 0.0), np.where(finite, lim.upper, 0.0)
        self._gradient = (bool(finite.all()), 0.5 * (lo + hi), 0.5 * (hi - lo))
        self._segment: Segment = RestSegment(robot.nv)
        self._t0 = 0.0
        self._now, self._last_jacobian = 0.0, None
        self._last_target: np.ndarray | None = None
        self._reference = None

    def start(self, q: np.ndarray) -> None:
        """Begin at rest at configuration ``q`` (nq,); its camera height and tilt are held."""
        self._segment = RestSegment(self.robot.nv)
        self._t0 = 0.0
        self._now, self._last_jacobian = 0.0, None
        self._last_target = None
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

    def joint_targets(self, q: np.ndarray, r_nf: np.ndarray, phi_nf: float, angles: np.ndarray | None = None,
                      start: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[np.ndarray, set, dict]:
        """Joint-velocity targets (nv,) rad/s for the filtered direction and orientation at ``q``
        (``angles``: its joint values, ``robot.angles_from_q(q)``, if known; ``start``: the
        acceleration (nv,) rad/s² and jerk (nv,) rad/s³ the new segment starts from, whose effect
        on the way, :meth:`speed_reserve`, is kept out of the camera's speed budget)."""
        p = self.diffik
        R, position, J = self._kinematics(q)
        dls = DampedSolver(J, p.epsilon, p.lambda_max, self._weights)
        statuses, details = set(), {}
        slow = 1.0
        if dls.sigma_min < p.epsilon:
            slow = dls.sigma_min / p.epsilon
            statuses.add(Status.SINGULARITY)
            details[Status.SINGULARITY] = f"sigma_min {dls.sigma_min:.4g} < {p.epsilon:g}: damped, slowed x{slow:.2f}"
        v, w = held_parts(R, position, *self._held, p.hold_gain_height, p.hold_gain_tilt)
        c = self.cartesian
        k = -c.v_max * slow
        r_x, r_y = np.asarray(r_nf, dtype=float).tolist()
        # diffik.servo_twist of (k r_nf, -ω_max slow φ_nf), assembled from the held parts directly
        V = np.array([k * r_x, k * r_y, v[2], w[0], w[1], -c.w_max * slow * float(phi_nf)], dtype=float)
        if self.redundant and p.null_speed > 0:
            angles = self._angles(q) if angles is None else angles
            all_finite, mid, half = self._gradient
            if all_finite:   # diffik.joint_limit_gradient's numbers, its ranges kept
                gradient = -p.null_speed * (angles - mid) / half
            else:
                lim = self.robot.limits
                gradient = joint_limit_gradient(angles, lim.lower, lim.upper, p.null_speed)
            target = dls.solve(V - J @ gradient) + gradient      # J⁺ V + (I − J⁺ J) gradient
        else:
            target = dls.solve(V)
        # aligned or resting: a target that only decays stops (diffik.stopped_command, its floor kept per joint)
        if r_x == r_y == 0.0 and phi_nf == 0.0 and bool((np.abs(target) <= self._rest_floor).all()):
            target = np.zeros_like(target)
        v_budget, w_budget = SPEED_SHARE * c.v_max, SPEED_SHARE * c.w_max
        if start is not None:
            v_extra, w_extra = self.speed_reserve(J, *start)
            v_budget = max(0.5 * v_budget, v_budget - v_extra)
            w_budget = max(0.5 * w_budget, w_budget - w_extra)
        previous, self._last_jacobian = self._last_jacobian, (self._now, J)
        over = camera_speed_ratio(J, target, v_budget, w_budget)
        if over > AHEAD_FROM and previous is not None and self._now > previous[0]:
            # the Jacobian one hold horizon (n_guard T_R, until the latest next re-plan) ahead, from its
            # change since the last re-plan: at the camera's own limits a turn alone changes its linear
            # speed by a percent within a detection period
            ahead = J + (J - previous[1]) * (self.guard.n_guard * self.guard.T_R / (self._now - previous[0]))
            over = max(over, camera_speed_ratio(ahead, target, v_budget, w_budget))
        return (target if over <= 1.0 else target / over), statuses, details

    def speed_reserve(self, J: np.ndarray, a0: np.ndarray, j0: np.ndarray) -> tuple[float, float]:
        """How much linear (m/s) and angular (rad/s) camera speed a segment starting with
        acceleration ``a0`` (nv,) rad/s² and jerk ``j0`` (nv,) rad/s³ may add on the way to its
        target, through the camera Jacobian ``J`` (6, nv), beyond the blend of its start and target.

        A quintic's velocity is ``(1 − u_Δ) v0 + u_Δ v_t + u_a a0 + u_j j0`` with ``0 ≤ u_Δ ≤ 1``, so
        its camera speed stays within the larger of start's and target's plus
        ``max|u_a| ‖J a0‖ + max|u_j| ‖J j0‖``; Ruckig's fallback, which brings the acceleration to
        zero at the jerk limit, adds ``a|a| / (2 q⃛max)`` per joint. The larger of the two."""
        k_a, k_j = self.guard.velocity_peaks
        ruckig = a0 * np.abs(a0) / (2.0 * self.guard.jmax)
        tw = J @ np.stack([a0, j0, ruckig], axis=1)                       # (6, 3)
        lin, ang = np.sqrt((tw[:3] ** 2).sum(axis=0)), np.sqrt((tw[3:] ** 2).sum(axis=0))
        return max(k_a * lin[0] + k_j * lin[1], lin[2]), max(k_a * ang[0] + k_j * ang[1], ang[2])

    def replan(self, inp: ReplanInput) -> ReplanResult:
        """Start a new segment at ``inp.t`` (s) from configuration ``inp.q`` (nq,), continuing from
        the exact state of the segment being left (the measured ``inp.qd`` is not used); with
        ``inp.stop`` toward zero joint velocities."""
        angles = self._angles(inp.q)
        self._now = inp.t
        tau = inp.t - self._t0
        start = self.guard.start_state(self._segment, tau)
        moving = start[1:] if (start[1].any() or start[2].any()) else None     # an acceleration or jerk under way
        target, statuses, details = self.joint_targets(inp.q, inp.r_nf, inp.phi_nf, angles, moving)
        if inp.stop:     # to rest: the held corrections too (a target held to the next re-plan would drift)
            target = np.zeros_like(target)
        result = self.guard.plan(angles, self._segment, tau, target, start)
        if result.target is not None and (moving is not None or Status.FALLBACK_RUCKIG in result.statuses):
            result = self._camera_speed_on_the_way(angles, tau, start, result)
        statuses |= result.statuses
        details.update(result.details)
        if inp.stop and isinstance(result.segment, RuckigSegment):     # at rest exactly once it ends
            result.segment = RuckigSegment(result.segment.trajectory, to_rest=True)
        if Status.PLAN_FAILED not in result.statuses:
            self._segment, self._t0 = result.segment, inp.t
            self._last_target = result.target
        return ReplanResult(statuses, details, result.ruckig_result)

    def _camera_speed_on_the_way(self, angles: np.ndarray, tau: float, start: tuple, result):
        """Keep the camera within :data:`SPEED_SHARE` of its speed limits between a segment's start
        and its target, where the target's own budget does not reach: a quintic that starts with
        an acceleration under way carries it on for part of its fixed duration, and a Ruckig
        fallback's joints do not change in step (each reaches its target when its own limits let
        it). The camera's speed is sampled at the segment's ticks (through this re-plan's
        Jacobian); above the share the segment is planned again with Ruckig, which brakes an
        acceleration time-optimally, first with the same target, then with the target scaled
        down. When every try is still above (the target turned while the camera sped up toward
        its limit: the acceleration under way overshoots any new target), the previous re-plan's
        target is held one period more. The least fast of the tries is kept (``VELOCITY_SCALED``
        if it is not the first)."""
        J, c = self._last_jacobian[1], self.cartesian
        if self._surely_within(J, start, result):
            return result
        best, best_peak = result, self._camera_peak(result.segment, J)
        target = result.target
        for k in range(CAMERA_TRIES):
            if best_peak <= 1.0:
                break
            if k > 0:
                target = target * min(0.5 if best_peak > 2.0 else 1.0 / best_peak, 0.999)
            again = self.guard.plan(angles, self._segment, tau, target, start, ruckig=True)
            if Status.PLAN_FAILED in again.statuses:
                break
            peak = self._camera_peak(again.segment, J)
            if peak < best_peak:
                best, best_peak = again, peak
        held = False
        if best_peak > 1.0 and self._last_target is not None:
            # the acceleration under way toward the previous target overshoots every new one (the
            # target turned while the camera sped up): hold that target one period more, from
            # where its own segment was planned within the limits
            again = self.guard.plan(angles, self._segment, tau, self._last_target, start, ruckig=True)
            if Status.PLAN_FAILED not in again.statuses:
                peak = self._camera_peak(again.segment, J)
                if peak < best_peak:
                    best, best_peak, held = again, peak, True
        if best is not result:
            best.statuses.add(Status.VELOCITY_SCALED)
            best.details[Status.VELOCITY_SCALED] = (
                f"{'held the previous target' if held else 're-planned'} to keep the camera within {SPEED_SHARE:g} "
                f"of v_max {c.v_max:g} m/s and w_max {c.w_max:g} rad/s on the way")
        return best

    def _surely_within(self, J: np.ndarray, start: tuple, result) -> bool:
        """True if a bound of the camera's speed over ``result.segment`` from ``start`` (v0, a0, j0)
        is within :data:`SPEED_SHARE` of the limits (then no sampling is needed). Per joint, either
        segment stays between its start and target velocity but for what the acceleration under way
        adds: a Ruckig fallback at most ``a0²/(2 q⃛max)``, a quintic at most ``max|u_a| |a0| + max|u_j| |j0|``
        (:meth:`speed_reserve`); through the Jacobian's columns ``J_i``, the camera's speed is at most
        ``Σ_i ‖J_i‖ b_i`` for those per-joint bounds ``b_i``."""
        v0, a0, j0 = start
        k_a, k_j = self.guard.velocity_peaks
        ruckig = Status.FALLBACK_RUCKIG in result.statuses
        b = []
        for v, t, a, j, h in zip(v0.tolist(), result.target.tolist(), a0.tolist(), j0.tolist(), self._half_inv_jerk):
            b.append(max(abs(v), abs(t)) + (a * a * h if ruckig else k_a * abs(a) + k_j * abs(j)))
        squares = J * J
        c = self.cartesian
        return (float(np.sqrt(squares[:3].sum(axis=0)) @ b) <= SPEED_SHARE * c.v_max
                and float(np.sqrt(squares[3:].sum(axis=0)) @ b) <= SPEED_SHARE * c.w_max)

    def _camera_peak(self, segment: Segment, J: np.ndarray) -> float:
        """The camera's largest speed over :data:`SPEED_SHARE` of its limits, at the ticks of
        ``segment`` (through ``J`` (6, nv)) until its end (at most 5 s ahead) and one tick more."""
        quintic = getattr(segment, "quintic", None)
        end = quintic.T if quintic is not None else float(getattr(getattr(segment, "trajectory", None), "duration", 0.0))
        T_R = self.guard.T_R
        taus = np.arange(1, int(math.ceil(min(end, 5.0) / T_R)) + 2) * T_R
        tw = segment.states(taus)[1] @ J.T                              # (K, 6)
        c = self.cartesian
        return max(float(np.sqrt((tw[:, :3] ** 2).sum(axis=1)).max()) / (SPEED_SHARE * c.v_max),
                   float(np.sqrt((tw[:, 3:] ** 2).sum(axis=1)).max()) / (SPEED_SHARE * c.w_max))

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
