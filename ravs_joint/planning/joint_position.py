"""The position-aware joint planner: each detection gives a goal pose; Ruckig plans to it in joints.

Per detection:

1. **The goal, latency compensated.** The box is seen from the camera pose at the frame's
   capture (the configuration the servo core kept for that time), so the goal camera pose in
   the base frame (:mod:`.position`) does not depend on how long detection took or how far the
   arm moved since. The target is static: the goals of the last ``goal_window`` detections are
   averaged, which removes detection noise without lag. A goal far from their mean stays out
   (an outlier); a few in a row at one new place mean the target moved, and the window starts
   again from them.
2. **Re-plan only when the goal moved** by more than ``replan_mm`` / ``replan_deg`` from the one
   being followed (a noise-aware final approach: at rest the arm stays at rest, no chatter).
3. **Inverse kinematics** (damped Newton on the camera pose, from the current configuration)
   gives the joint goal, clipped ``position_margin`` inside the position limits.
4. **Ruckig, position interface**, from the exact state (position, velocity, acceleration) of
   the trajectory being followed to the joint goal at rest, phase-synchronized where it can be
   (a straight line in joint space), within each joint's velocity, acceleration and jerk limits
   and within the camera's Cartesian limits: along the motion's direction ``u`` (nv,) the
   camera's linear and angular speed is ``‖J_v u‖ ṡ`` and ``‖J_ω u‖ ṡ``, so each joint's limits are
   capped at ``ṡ_max |u_i|`` with ``ṡ_max = min(v_max / ‖J_v u‖, ω_max / ‖J_ω u‖)`` (likewise for
   acceleration and jerk; the change of J along the way is the slack).

If the trajectory would pass a position limit, the arm brakes instead (``JOINT_LIMIT``); near a
singularity the inverse kinematics is damped (``SINGULARITY``); an unreachable goal keeps the
trajectory being followed (``PLAN_FAILED``).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from ruckig import ControlInterface, InputParameter, Ruckig, Synchronization, Trajectory

from ..camera import Camera
from ..robot import RobotModel
from ..servo.mapping import CartesianLimits
from .base import DiffIKParams, GuardParams, PositionParams, ReplanInput, ReplanResult
from .diffik import damped_pinv
from .goals import GoalWindow
from .guard import PLAN_SLACK, LimitGuard
from .position import camera_turn, goal_from_detection, goal_pose
from .profiles import POSITION_SYNCS, AbsoluteSegment, calculate, cartesian_caps, duration, ruckig_1d, sampled_displacement
from .segments import LineSegment, RestSegment, RuckigSegment, Segment, SumSegment
from .status import Status

#: Share of the Cartesian limits the joint limits are capped to (room for J changing on the way).
CARTESIAN_SHARE = 0.95
#: Share of every limit given to braking what the current motion has across the new direction.
RESIDUAL_SHARE = 0.1
#: Above this share of the current motion across the new direction, one multi-joint trajectory is planned.
CROSS_SHARE = 0.2


class JointPositionPlanner:
    """Position-aware planner in joint space (the module docstring).

    Args:
        robot: the servoed robot (its limits are enforced).
        cartesian: the camera's limits (all six kept).
        T_R, T_D: controller and detection periods (s).
        diffik: damping of the inverse kinematics.
        guard: position margin (rad).
        params: goal averaging, re-plan threshold, inverse kinematics.
        goal: the camera intrinsics and the image goal (an ``ImageGoal``).
    """

    name = "joint-position"

    def __init__(self, robot: RobotModel, cartesian: CartesianLimits, T_R: float, T_D: float, diffik: DiffIKParams,
                 guard: GuardParams, params: PositionParams, goal) -> None:
        self.robot, self.cartesian, self.diffik, self.params = robot, cartesian, diffik, params
        self.T_R, self.T_D = float(T_R), float(T_D)
        self.camera = Camera(1, 1, goal.fx, goal.fy, goal.cx, goal.cy, 1.0 / T_D)
        self.depth = float(goal.depth)
        self.target_px = np.asarray(goal.target_px, dtype=float)
        self.phi_target, self.period = float(goal.phi_target), float(goal.period)
        lim = robot.limits
        self.vmax, self.amax, self.jmax = (x * (1.0 - PLAN_SLACK) for x in (lim.velocity, lim.acceleration, lim.jerk))
        self.lo = np.where(lim.continuous, -np.inf, lim.lower + guard.position_margin)
        self.hi = np.where(lim.continuous, np.inf, lim.upper - guard.position_margin)
        self._stopper = LimitGuard(lim, T_R, T_D, guard.position_margin, guard.extra_ticks)
        self._otg = Ruckig(robot.nv)
        self._otg1 = Ruckig(1)
        self.start(robot.home_q)

    # ------------------------------------------------------------------ state
    def start(self, q: np.ndarray) -> None:
        """Begin at rest at ``q`` (nq,); its camera height and tilt are held, its optical axis is the table normal."""
        self.reference = self.robot.camera_pose(q)
        self.origin = self.reference.translation + self.depth * self.reference.rotation[:, 2]
        self._goals = GoalWindow(self.params.goal_window)
        self._outside: list[tuple[np.ndarray, float]] = []     # goals in a row that stayed out of the window
        self._segment: Segment = RestSegment(self.robot.nv)
        self._t0 = 0.0
        self._start_angles = self.robot.angles_from_q(q)
        self._planned: tuple[np.ndarray, float] | None = None
        self._t_end = 0.0

    def command(self, t: float, q: np.ndarray) -> np.ndarray:
        """Joint velocities (nv,) rad/s at tick time ``t`` (s): the trajectory sampled."""
        return self._segment.velocity(t - self._t0)

    # ------------------------------------------------------------------ re-plan
    def replan(self, inp: ReplanInput) -> ReplanResult:
        """Update the goal from ``inp.detection`` seen at ``inp.q_capture`` and re-plan if it moved;
        with ``inp.stop``, brake to rest instead (the goals are kept for when detections resume)."""
        out = ReplanResult()
        if inp.stop:
            self._brake(inp.t, out)
            return out
        now = self.robot.camera_pose(inp.q)
        if inp.detection is not None:
            self._add_goal(inp, now)
        if not len(self._goals):
            return out
        position, psi = self._goals.mean()
        if self._planned is not None:
            root_n = math.sqrt(len(self._goals))
            spread_p, spread_psi = self._goals.spread()
            # the mean's own noise: a goal that moved less than 3 standard errors has not moved
            tol_p = max(self.params.replan_mm * 1e-3, 3.0 * spread_p / root_n)
            tol_psi = max(math.radians(self.params.replan_deg), 3.0 * spread_psi / root_n)
            shift, turn = float(np.linalg.norm(position - self._planned[0])), abs(psi - self._planned[1])
            if shift <= tol_p and turn <= tol_psi and not self._arrived_off(inp.t, now, tol_p, tol_psi):
                return out
            # a small correction waits for the arm to arrive, then starts from rest (a straight line)
            if inp.t < self._t_end and shift <= 1e-3 * self.params.defer_mm and turn <= np.radians(self.params.defer_deg):
                return out
        self._plan(inp, position, psi, out)
        return out

    def _brake(self, t: float, out: ReplanResult) -> None:
        """Stop the trajectory being followed at ``t`` (s), time optimally per joint within its limits."""
        _, v0, a0, _ = self._segment.state(t - self._t0)
        self._planned, self._t_end = None, t      # the next detection plans anew from the brake's state
        brake = self._stopper.brake(v0, a0) if (v0.any() or a0.any()) else RestSegment(self.robot.nv)
        if brake is None:
            out.statuses.add(Status.PLAN_FAILED)
            out.details[Status.PLAN_FAILED] = "Ruckig could not plan the stop: the trajectory being followed continues"
        else:
            self._segment, self._t0 = RuckigSegment(brake.trajectory, to_rest=True) if isinstance(brake, RuckigSegment) else brake, t

    def _arrived_off(self, t: float, pose: pin.SE3, tol_p: float, tol_psi: float) -> bool:
        """True once the arm has arrived (at time ``t``, s) and the camera, at ``pose``, is not where
        the plan was to take it (what the robot integrated, or a lag, can end off the planned goal)."""
        if t < self._t_end or self._planned is None:
            return False
        off = float(np.linalg.norm(pose.translation - self._planned[0]))
        turn = abs(camera_turn(pose.rotation, self.reference.rotation) - self._planned[1])
        return off > tol_p or turn > tol_psi

    def _add_goal(self, inp: ReplanInput, now: pin.SE3) -> None:
        """Add the goal of ``inp.detection``, seen from the camera at ``inp.q_capture``; ``now``: the camera's pose at ``inp.q``."""
        capture = now if inp.q_capture is None else self.robot.camera_pose(inp.q_capture)
        turn_now = camera_turn(now.rotation, self.reference.rotation)
        try:
            goal = goal_from_detection(capture, self.camera, inp.detection.center, inp.detection.angle, self.reference,
                                       self.origin, self.target_px, self.phi_target, self.period, turn_now)
        except ValueError:
            return
        if len(self._goals):   # goals of one static target: keep the turns on one branch of the period
            ref = self._goals.last_turn
            goal = (goal[0], ref + float(np.remainder(goal[1] - ref + self.period / 2, self.period) - self.period / 2))
            if self._moved(goal):
                return
        self._goals.append(*goal)

    def _moved(self, goal: tuple[np.ndarray, float]) -> bool:
        """True if ``goal`` (position (3,) m, turn rad) stays out of the window: farther from its mean
        than ``moved_mm`` / ``moved_deg`` and six spreads. ``moved_after`` such goals in a row that
        agree with each other mean the target moved: the window then starts again from them."""
        p = self.params
        off_p, off_psi = self._goals.offset(*goal)
        near_p, near_psi = 1e-3 * p.moved_mm, math.radians(p.moved_deg)
        if off_p <= near_p and off_psi <= near_psi:        # within the fixed bounds: no spread needed
            self._outside.clear()
            return False
        spread_p, spread_psi = self._goals.spread()
        if off_p <= max(near_p, 6.0 * spread_p) and off_psi <= max(near_psi, 6.0 * spread_psi):
            self._outside.clear()
            return False
        first = self._outside[0] if self._outside else goal
        if float(np.linalg.norm(goal[0] - first[0])) > near_p or abs(goal[1] - first[1]) > near_psi:
            self._outside.clear()             # not the same new place as the goals before it
        self._outside.append(goal)
        if len(self._outside) >= p.moved_after:
            self._goals = GoalWindow(p.goal_window)
            for g in self._outside:
                self._goals.append(*g)
            self._outside.clear()
        return True

    def _plan(self, inp: ReplanInput, position: np.ndarray, psi: float, out: ReplanResult) -> None:
        q_goal, sigma_min, ok = self._inverse_kinematics(inp.q, goal_pose(position, psi, self.reference))
        if sigma_min < self.diffik.epsilon:
            out.statuses.add(Status.SINGULARITY)
            out.details[Status.SINGULARITY] = f"sigma_min {sigma_min:.4g} < {self.diffik.epsilon:g}: damped"
        if not ok:
            out.statuses.add(Status.PLAN_FAILED)
            out.details[Status.PLAN_FAILED] = "the goal pose is out of reach: the trajectory being followed continues"
            return
        tau = inp.t - self._t0
        _, v0, a0, _ = self._segment.state(tau)
        angles = self.robot.angles_from_q(inp.q)
        lo, hi = np.minimum(self.lo, angles), np.maximum(self.hi, angles)   # inside a margin: stay, not deeper
        wanted = angles + self.robot.difference(inp.q, q_goal)
        goal = np.clip(wanted, lo, hi)
        if np.any(goal != wanted):
            out.statuses.add(Status.JOINT_LIMIT)
            out.details[Status.JOINT_LIMIT] = "goal clipped inside the position limits"
        seg, code, (low, high) = self._trajectory(inp.q, angles, v0, a0, goal)
        out.ruckig_result = code
        if seg is None:
            out.statuses.add(Status.PLAN_FAILED)
            out.details[Status.PLAN_FAILED] = f"Ruckig could not plan (result {code}): the trajectory being followed continues"
            return
        if np.any(low < lo - 1e-9) or np.any(high > hi + 1e-9):
            brake = self._stopper.brake(v0, a0)
            if brake is not None:
                self._segment, self._t0 = brake, inp.t
            out.statuses.add(Status.JOINT_LIMIT)
            out.details[Status.JOINT_LIMIT] = "braking: the trajectory would pass a position limit"
            return
        self._segment, self._t0 = seg, inp.t
        self._t_end = inp.t + duration(seg)
        self._planned = (position, psi)

    def _inverse_kinematics(self, q: np.ndarray, target: pin.SE3) -> tuple[np.ndarray, float, bool]:
        """Damped Newton on the camera pose from ``q`` (nq,): ``(q_goal, σ_min at q, converged)``."""
        p = self.diffik
        q_i = np.array(q, dtype=float)
        sigma0 = None
        for _ in range(self.params.ik_iterations):
            pose, J = self.robot.camera_pose_and_jacobian(q_i)
            err = pin.log6(pose.actInv(target)).vector
            inv = damped_pinv(J, p.epsilon, p.lambda_max, np.asarray(p.weights))
            sigma0 = inv.sigma_min if sigma0 is None else sigma0
            if np.max(np.abs(err)) <= self.params.ik_tolerance:
                return q_i, sigma0, True
            q_i = self.robot.integrate(q_i, inv.pinv @ err)
        pose = self.robot.camera_pose(q_i)
        err = pin.log6(pose.actInv(target)).vector
        return q_i, float(sigma0), bool(np.max(np.abs(err)) <= max(1e-6, 1e3 * self.params.ik_tolerance))

    def _trajectory(self, q: np.ndarray, angles: np.ndarray, v0: np.ndarray, a0: np.ndarray,
                    goal: np.ndarray) -> tuple[Segment | None, int | None, tuple[np.ndarray, np.ndarray]]:
        """The segment from ``(angles, v0, a0)`` to ``goal`` at rest (nv,): a straight line in joint
        space (a 1-D Ruckig position profile along ``u``, the unit direction to the goal) plus the
        braking of what the current velocity and acceleration have across ``u``; the line gets
        ``1 − RESIDUAL_SHARE`` of every joint limit and every Cartesian cap, the braking the rest, so
        their sum keeps both limit sets. Returns the segment (None if Ruckig cannot plan), Ruckig's
        code, and the lowest and highest joint positions (nv,) on the way."""
        J = self.robot.camera_jacobian(q)
        target, brake, code = goal, None, None
        for _ in range(3):   # the line aims where the braking across it does not take the arm
            delta = target - angles
            norm = float(np.linalg.norm(delta))
            u = delta / norm if norm > 1e-12 else np.zeros_like(delta)
            v_perp, a_perp = v0 - float(u @ v0) * u, a0 - float(u @ a0) * u
            if np.linalg.norm(v_perp) > CROSS_SHARE * np.linalg.norm(v0) or \
                    np.linalg.norm(a_perp) > CROSS_SHARE * np.linalg.norm(a0):
                return self._joint_trajectory(J, angles, v0, a0, goal)
            brake, shift = None, np.zeros_like(goal)
            if max(np.max(np.abs(v_perp)), np.max(np.abs(a_perp))) > 1e-12:
                brake, code = self._brake_across(J, v_perp, a_perp)
                if brake is None:
                    return None, code, (angles, angles)
                shift = sampled_displacement(brake, self.T_R)
            if np.max(np.abs(goal - shift - target)) <= 1e-10:
                break
            target = goal - shift
        dist = float(u @ (target - angles))
        lo = hi = np.zeros_like(goal)
        line = None
        if abs(dist) > 1e-12:
            share = 1.0 - RESIDUAL_SHARE
            limits = [share * self._line_limit(J, u, joint, lin, ang) for joint, lin, ang in self._limit_sets()]
            along_a = float(u @ a0)
            limits[1] = max(limits[1], abs(along_a) * (1 + 1e-9))     # a start above the share: Ruckig's brake handles it
            start = (0.0, float(u @ v0), along_a)
            traj, code1 = self._line_profile(start, dist, limits)
            for _ in range(2):   # the camera's own rates along the planned line, measured: J changes on the way
                over = self._camera_excess(q, u, traj) if traj is not None else None
                if over is None or max(over) <= 1.0:
                    break
                limits = [lim / max(1.0, o) for lim, o in zip(limits, over)]
                limits[1] = max(limits[1], abs(along_a) * (1 + 1e-9))
                traj, code1 = self._line_profile(start, dist, limits)
            if traj is None:
                return None, code1, (angles, angles)
            code = code1
            ext = traj.position_extrema[0]
            line = LineSegment(traj, u)
            lo, hi = np.minimum(u * ext.min, u * ext.max), np.maximum(u * ext.min, u * ext.max)
        if brake is None:
            return (line or RestSegment(self.robot.nv)), code, (angles + lo, angles + hi)
        ext = brake.position_extrema
        lo = lo + np.array([e.min for e in ext])
        hi = hi + np.array([e.max for e in ext])
        seg = RuckigSegment(brake) if line is None else SumSegment(line, RuckigSegment(brake))
        return seg, code, (angles + lo, angles + hi)

    def _camera_excess(self, q: np.ndarray, u: np.ndarray, traj: Trajectory) -> list[float]:
        """How far the camera's speed, acceleration and jerk along the planned line exceed their
        limits, as factors (velocity, acceleration, jerk; ≤ 1 within): the commanded twist
        ``J(q_k) u ṡ_k`` at every tick, its finite differences, against the Cartesian limits
        (linear and angular, the larger counts), with ``CARTESIAN_SHARE`` of room kept."""
        ticks = np.arange(int(np.ceil(traj.duration / self.T_R)) + 2) * self.T_R
        twist = np.zeros((ticks.size, 6))
        for k, t in enumerate(ticks):
            p, v, _ = (float(x[0]) for x in traj.at_time(float(t)))
            twist[k] = self.robot.camera_jacobian(self.robot.integrate(q, u * p)) @ (u * v)
        c, k = self.cartesian, CARTESIAN_SHARE
        ratios = []
        for order, (lin, ang) in enumerate(((c.v_max, c.w_max), (c.a_max, c.alpha_max), (c.j_max, c.zeta_max))):
            x = np.diff(twist, n=order, axis=0) / self.T_R**order if order else twist
            ratios.append(max(float(np.max(np.linalg.norm(x[:, :3], axis=1))) / (k * lin),
                              float(np.max(np.linalg.norm(x[:, 3:], axis=1))) / (k * ang)))
        return ratios

    def _line_profile(self, start: tuple[float, float, float], dist: float, limits: list[float]):
        """The 1-D profile along the line whose velocities, *as the robot integrates them* (one
        sample per T_R held for the period), add up to ``dist``: at a coarse T_R and a high jerk
        that sum differs from the profile's integral, so the target is corrected by the difference
        (twice: it converges fast)."""
        target = dist
        for _ in range(3):
            traj, code = ruckig_1d(self._otg1, start, target, limits)
            if traj is None:
                return None, code
            moved = float(sampled_displacement(traj, self.T_R)[0])
            if abs(moved - dist) <= 1e-9:
                break
            target += dist - moved
        return traj, code

    def _joint_trajectory(self, J: np.ndarray, angles: np.ndarray, v0: np.ndarray, a0: np.ndarray,
                          goal: np.ndarray) -> tuple[Segment | None, int | None, tuple[np.ndarray, np.ndarray]]:
        """A multi-DoF Ruckig position trajectory to ``goal`` when the motion turns sharply (a goal
        update near the end): each joint within its limits and the Cartesian caps along the blend
        of the way to the goal and the current motion."""
        u = (goal - angles) + v0 * self.T_D + 0.5 * a0 * self.T_D ** 2
        inp = InputParameter(self.robot.nv)
        inp.control_interface = ControlInterface.Position
        inp.current_position, inp.current_velocity, inp.current_acceleration = angles, v0, a0
        inp.target_position, inp.target_velocity, inp.target_acceleration = goal, np.zeros_like(goal), np.zeros_like(goal)
        caps = [np.maximum(np.minimum(joint, cartesian_caps(J, u, CARTESIAN_SHARE * lin, CARTESIAN_SHARE * ang)), floor)
                for (joint, lin, ang), floor in zip(self._limit_sets(), (np.abs(v0), np.abs(a0) * (1 + 1e-9), 1e-6 * self.jmax))]
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = caps
        for _ in range(3):   # aim so that the velocities as the robot integrates them end at the goal
            traj, code = calculate(self._otg, inp, POSITION_SYNCS)
            if traj is None:
                return None, code, (angles, angles)
            miss = goal - angles - sampled_displacement(traj, self.T_R)
            if np.max(np.abs(miss)) <= 1e-9:
                break
            inp.target_position = np.asarray(inp.target_position) + miss
        ext = traj.position_extrema
        return AbsoluteSegment(traj, angles), code, (np.array([e.min for e in ext]), np.array([e.max for e in ext]))

    def _limit_sets(self):
        c = self.cartesian
        return ((self.vmax, c.v_max, c.w_max), (self.amax, c.a_max, c.alpha_max), (self.jmax, c.j_max, c.zeta_max))

    @staticmethod
    def _line_limit(J: np.ndarray, u: np.ndarray, joint: np.ndarray, linear: float, angular: float) -> float:
        """The largest rate of ``s`` along the unit direction ``u`` (nv,) that keeps every joint within
        ``joint`` (nv,) and the camera within ``linear``, ``angular`` (``J`` (6, nv))."""
        moving = np.abs(u) > 1e-12
        rate = float(np.min(joint[moving] / np.abs(u[moving])))
        for lim, g in ((linear, np.linalg.norm(J[:3] @ u)), (angular, np.linalg.norm(J[3:] @ u))):
            if g > 0:
                rate = min(rate, CARTESIAN_SHARE * lim / float(g))
        return rate

    def _brake_across(self, J: np.ndarray, v: np.ndarray, a: np.ndarray) -> tuple[Trajectory | None, int | None]:
        """Ruckig's velocity-interface stop of ``(v, a)`` (nv,), each joint within ``RESIDUAL_SHARE``
        of its limits and of the Cartesian caps along the motion being stopped."""
        k = RESIDUAL_SHARE * CARTESIAN_SHARE
        u = v if np.any(v) else a
        inp = InputParameter(self.robot.nv)
        inp.control_interface = ControlInterface.Velocity
        inp.synchronization = Synchronization.No
        inp.current_position, inp.current_velocity, inp.current_acceleration = np.zeros_like(v), v, a
        inp.target_velocity, inp.target_acceleration = np.zeros_like(v), np.zeros_like(v)
        inp.max_velocity = np.maximum(RESIDUAL_SHARE * self.vmax, np.abs(v))
        caps_a = np.minimum(RESIDUAL_SHARE * self.amax, cartesian_caps(J, u, k * self.cartesian.a_max, k * self.cartesian.alpha_max))
        inp.max_acceleration = np.maximum(np.maximum(caps_a, 1e-6 * self.amax), np.abs(a) * (1 + 1e-9))
        caps_j = np.minimum(RESIDUAL_SHARE * self.jmax, cartesian_caps(J, u, k * self.cartesian.j_max, k * self.cartesian.zeta_max))
        inp.max_jerk = np.maximum(caps_j, 1e-6 * self.jmax)
        return calculate(self._otg, inp)
