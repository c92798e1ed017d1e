"""The limit guard: per-joint velocity segments that never break a limit.

"Never break" is measured as a robot controller sees it: on the velocities commanded every T_R,
their finite differences (acceleration, jerk) over the limits stay ≤ 1, and the integrated
positions stay in range.

A *segment* is a continuous joint-velocity profile in local time τ ≥ 0 (s), started at a
re-plan and followed until the next one; it is sampled on the robot's T_R clock. The guard
builds each segment so that, everywhere in continuous time,

* ``|q̇| ≤ q̇max``, ``|q̈| ≤ q̈max``, ``|q⃛| ≤ q⃛max`` per joint, and
* from the state at any tick at which the next re-plan may come, the arm can still stop, within
  its acceleration and jerk limits, before any joint reaches its position limit (minus a margin).

Every segment starts from the exact continuous state (v, a) of the segment it replaces, so the
finite differences the robot sees are averages of the continuous quantities and stay within
the limits too. Positions are predicted as the robot integrates its commands, the sum of the
velocities sent at the ticks times T_R (not the integral of the continuous profile, which
differs by up to T_R·|v| over a stop); a joint already inside its margin may stay there or
leave it, never go deeper.

The preferred segment is the quintic of eq. (10)–(11) per joint, from the current state to the
target velocity with zero acceleration and jerk, over the shortest detection interval, then
held at constant velocity. Its extrema are checked exactly (roots of the derivatives). If it
breaks a limit it is replaced by a Ruckig trajectory (velocity interface, phase-synchronized
so all joints keep the direction of the target, target clipped to the velocity limits since
the velocity interface does not check them). If the resulting motion would leave no room to
stop before a position limit, the target is scaled down, and at last the arm brakes
(time-optimal per joint, which is the stop the previous check proved possible).

Every check first tries a sufficient test that costs a few operations per joint: the quintic is
linear in its boundary values, ``v0 + a0 u_a(τ) + j0 u_j(τ) + (v_target − v0) u_Δ(τ)`` with three
fixed profiles on [0, T], so the largest ``|v|``, ``|a|`` and ``|j|`` of those profiles (found
exactly once) bound the quintic's from above, and from those bounds the stopping distance at
every tick of the guard's horizon is bounded too. Only when such a bound comes within its limit
(less a round-off allowance, :data:`SURE_MARGIN`) is the exact check run, so the decisions, and
the segments, are those of the exact checks alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from ruckig import ControlInterface, InputParameter, Result, Ruckig, RuckigError, Synchronization, Trajectory

from ..robot import JointLimits
from ..servo.quintic import Quintic, quintic_matrix
from .segments import QuinticSegment, RestSegment, RuckigSegment, Segment
from .quintic_checks import SURE_MARGIN, profile_maxima, solve as _solve
from .status import Status

#: Limits used for planning are the robot's times (1 − PLAN_SLACK): room for round-off.
PLAN_SLACK = 1e-9
@dataclass(slots=True)
class GuardResult:
    """What :meth:`LimitGuard.plan` chose and why."""

    segment: Segment
    statuses: set = field(default_factory=set)
    details: dict = field(default_factory=dict)
    target: np.ndarray | None = None
    ruckig_result: int | None = None


class LimitGuard:
    """Builds segments within the joint limits.

    Args:
        limits: the robot's joint limits.
        T_R: controller period (s).
        T_D: detection period (s): re-plans come every T_D.
        position_margin: distance (rad or m) kept from every position limit.
        extra_ticks: ticks beyond ceil(T_D / T_R) for which stopping must stay possible (a late frame).
        scales: target scale factors tried, in order, when the full target leaves no room to stop.
    """

    def __init__(self, limits: JointLimits, T_R: float, T_D: float, position_margin: float = 0.02,
                 extra_ticks: int = 2, scales: tuple[float, ...] = (1.0, 0.5, 0.25, 0.0)) -> None:
        self.limits = limits
        self.n = limits.n
        self.T_R = float(T_R)
        self.T_D = float(T_D)
        ratio = T_D / T_R
        self.n_min = max(1, int(math.floor(ratio + 1e-9)))
        self.n_guard = int(math.ceil(ratio - 1e-9)) + int(extra_ticks)
        self.T_quintic = self.n_min * self.T_R
        self.margin = float(position_margin)
        self.scales = scales
        self.vmax = limits.velocity * (1.0 - PLAN_SLACK)
        self.amax = limits.acceleration * (1.0 - PLAN_SLACK)
        self.jmax = limits.jerk * (1.0 - PLAN_SLACK)
        self.lo = np.where(limits.continuous, -np.inf, limits.lower + self.margin)
        self.hi = np.where(limits.continuous, np.inf, limits.upper - self.margin)
        self.bounded = ~limits.continuous
        self._otg = Ruckig(self.n)
        #: Ruckig's result code (int) of the last trajectory it was asked for, None before any.
        self.last_result: int | None = None
        self._sync_input = self._velocity_input(Synchronization.Phase)
        self._stop_input = self._velocity_input(Synchronization.No)
        self._M = quintic_matrix(0.0, self.T_quintic)          # eq. (10) on [0, T], as Quintic.from_boundary
        self._boundary = np.zeros((6, self.n))
        self._boundary_still = True        # its rows 1 and 2 (a0, j0) are zero
        self._vmax_list = self.vmax.tolist()
        self._zeros = np.zeros(self.n)
        self._zeros.flags.writeable = False
        self._zero_list = [0.0] * self.n
        self._sure_terms()

    def _sure_terms(self) -> None:
        """The constants of the sufficient tests (:meth:`_screen`), per joint as plain floats: the
        limits less :data:`SURE_MARGIN`, the terms of a stop's reach more by it, the position range
        as middle ± half (a continuous joint: 0 ± ∞)."""
        up, down = 1.0 + SURE_MARGIN, 1.0 - SURE_MARGIN
        K = profile_maxima(self.T_quintic) * up                    # (derivative, a0 | j0 | Δ)
        self._profiles = tuple(K.ravel().tolist())
        #: max |u_a| (s) and max |u_j| (s²) of the velocity profiles: a quintic segment's velocity
        #: departs from the blend of v0 and its target by at most ``|a0| u_a + |j0| u_j`` per joint
        self.velocity_peaks = (self._profiles[0], self._profiles[1])
        self._horizon = self.n_guard * self.T_R * up
        finite = np.abs(np.concatenate([self.limits.lower[self.bounded], self.limits.upper[self.bounded], [1.0]]))
        self._stop_margin = 1e-9 * float(np.max(finite))   # rad: the round-off of the positions' sums, and more
        self._any_bounded = bool(self.bounded.any())
        lo, hi = np.where(self.bounded, self.lo, 0.0), np.where(self.bounded, self.hi, 0.0)
        mid, half = 0.5 * (lo + hi), np.where(self.bounded, 0.5 * (hi - lo), np.inf)
        self._sure = list(zip(*(x.tolist() for x in (
            self.vmax * down, self.amax * down, self.jmax * down, 0.5 / self.jmax * up, up / self.jmax, up / self.amax,
            (self.amax / self.jmax + self.T_R) * up, mid, half))))

    def _velocity_input(self, sync: Synchronization) -> InputParameter:
        inp = InputParameter(self.n)
        inp.control_interface = ControlInterface.Velocity
        inp.synchronization = sync
        inp.max_velocity = self.vmax
        # a hair above the planning limit (still 1e-9 below the robot's) so that a start state at
        # exactly the acceleration limit is strictly feasible for Ruckig
        inp.max_acceleration = self.amax * (1.0 + 1e-12)
        inp.max_jerk = self.jmax
        inp.target_acceleration = np.zeros(self.n)
        return inp

    # ------------------------------------------------------------------ velocity limits
    def clip_target(self, target: np.ndarray) -> tuple[np.ndarray, bool]:
        """Scale ``target`` (n,) uniformly into the velocity limits; True if it was scaled."""
        t = np.asarray(target, dtype=float)
        # max |t_i| / q̇max_i in plain floats (each quotient and the max exact, as numpy's)
        ratios = [abs(x) / v for x, v in zip(t.tolist(), self._vmax_list)]
        if not all(map(math.isfinite, ratios)):         # a NaN or an infinite target
            return np.zeros(self.n), True
        over = max(ratios)
        if over <= 1.0:
            return t, False
        return t / over, True

    def _ruckig(self, inp: InputParameter, p0: np.ndarray, v0: np.ndarray, a0: np.ndarray, v_target: np.ndarray) -> Trajectory | None:
        """A Ruckig velocity-interface trajectory, or None if Ruckig cannot compute one.

        With phase synchronization requested, falls back to time synchronization, then to none
        (each DoF on its own), since Ruckig's synchronization step can fail for very uneven
        per-joint limits.
        """
        inp.current_position = p0
        inp.current_velocity = v0
        inp.current_acceleration = np.clip(a0, -self.amax, self.amax)
        inp.target_velocity = v_target
        modes = (inp.synchronization,) if inp.synchronization == Synchronization.No else \
            (inp.synchronization, Synchronization.Time, Synchronization.No)
        requested = inp.synchronization
        try:
            for mode in modes:
                inp.synchronization = mode
                traj = Trajectory(self.n)
                try:
                    result = self._otg.calculate(inp, traj)
                except RuckigError:
                    self.last_result = int(Result.Error)
                    continue
                self.last_result = int(result)
                if result in (Result.Working, Result.Finished):
                    return traj
            return None
        finally:
            inp.synchronization = requested

    def velocity_segment(self, v0: np.ndarray, a0: np.ndarray, j0: np.ndarray, v_target: np.ndarray) -> tuple[Segment | None, bool]:
        """Quintic from (v0, a0, j0) to (v_target, 0, 0), or Ruckig if the quintic breaks a limit.

        Returns the segment (None if Ruckig cannot compute one either) and whether it fell back
        to Ruckig.
        """
        seg, fell_back, _ = self._velocity_segment(v0, a0, j0, v_target)
        return seg, fell_back

    def _quintic(self, v0: np.ndarray, a0: np.ndarray, j0: np.ndarray, v_target: np.ndarray) -> Quintic:
        """``Quintic.from_boundary([v0; a0; j0], [v_target; 0; 0], T)``: the same solve of eq. (10)."""
        b = self._boundary
        b[0], b[3] = v0, v_target
        if not (a0 is self._zeros and j0 is self._zeros and self._boundary_still):   # rows 1, 2 not already zero
            b[1], b[2] = a0, j0
        self._boundary_still = a0 is self._zeros and j0 is self._zeros
        return Quintic(_solve(self._M, b).T.copy(), self.T_quintic)

    def _velocity_segment(self, v0: np.ndarray, a0: np.ndarray, j0: np.ndarray, v_target: np.ndarray,
                          angles: np.ndarray | None = None, ruckig: bool = False) -> tuple[Segment | None, bool, bool]:
        """:meth:`velocity_segment`, each exact check of the quintic made only where :meth:`_screen`
        cannot settle it; with ``angles``, also whether the screen settles :meth:`can_stop` of the
        quintic (False: not settled, or not a quintic)."""
        if ruckig:
            traj = self._ruckig(self._sync_input, np.zeros(self.n), v0, a0, v_target)
            return (RuckigSegment(traj) if traj is not None else None), True, False
        quintic = self._quintic(v0, a0, j0, v_target)
        v_sure, a_sure, j_sure, peak_sure, stops = self._screen(v0, a0, j0, v_target, angles)
        if ((j_sure or np.all(quintic.abs_max(2) <= self.jmax)) and (a_sure or np.all(quintic.abs_max(1) <= self.amax))
                and (v_sure or np.all(quintic.abs_max(0) <= self.vmax)) and (peak_sure or self._recoverable(quintic))):
            return QuinticSegment(quintic, np.asarray(v_target, dtype=float).copy()), False, stops
        traj = self._ruckig(self._sync_input, np.zeros(self.n), v0, a0, v_target)
        return (RuckigSegment(traj) if traj is not None else None), True, False

    def _screen(self, v0: np.ndarray, a0: np.ndarray, j0: np.ndarray, v_target: np.ndarray,
                angles: np.ndarray | None) -> tuple[bool, bool, bool, bool, bool]:
        """The sufficient tests of the quintic from ``(v0, a0, j0)`` to ``(v_target, 0, 0)``, from the
        bounds ``V = |v0| + Σ_b |b| K[0, b]``, ``A = Σ_b |b| K[1, b]``, ``J = Σ_b |b| K[2, b]`` over
        ``b = a0, j0, v_target − v0`` (:func:`profile_maxima`, raised by :data:`SURE_MARGIN`):
        whether ``max|v|``, ``max|v̇|``, ``max|v̈|`` are surely within their limits, whether
        :meth:`_recoverable` surely holds (``V + A²/(2 q⃛max) ≤ q̇max``) and, with ``angles``,
        whether :meth:`can_stop` surely holds: with ``|v| ≤ V`` and ``|a| ≤ A`` over the whole
        horizon (after the quintic ``v_end``, within ``V``, and ``a = 0``), every commanded position
        is within ``n_guard T_R V`` of ``angles`` and every stop's reach within the exact check's
        bound at ``(V, A)`` (it increases in both); if ``angles`` ± their sum is inside the range
        less the margin, every tick is in range and far from the limits (a joint inside the margin
        never passes). Plain floats per joint: a handful of joints, where array calls cost more
        than the arithmetic. Every comparison is written so that a NaN fails it."""
        v_ok = a_ok = j_ok = peak_ok = True
        stop_ok = angles is not None
        k, m = self._horizon, self._stop_margin
        kva, kvj, kvd, kaa, kaj, kad, kja, kjj, kjd = self._profiles
        zeros = self._zero_list
        xs = angles.tolist() if stop_ok else zeros
        steady = a0 is self._zeros and j0 is self._zeros       # a segment past its end: (v_end, 0, 0)
        a0s, j0s = (zeros, zeros) if steady else (a0.tolist(), j0.tolist())
        for v, a, j, vt, (lv, la, lj, h, i_j, i_a, c, mid, half), x in zip(
                v0.tolist(), a0s, j0s, v_target.tolist(), self._sure, xs):
            d = abs(vt - v)
            if steady:
                V, A, J = abs(v) + d * kvd, d * kad, d * kjd
            else:
                a, j = abs(a), abs(j)
                V = abs(v) + a * kva + j * kvj + d * kvd
                A = a * kaa + j * kaj + d * kad
                J = a * kja + j * kjj + d * kjd
            v_ok = v_ok and V <= lv
            a_ok = a_ok and A <= la
            j_ok = j_ok and J <= lj
            peak = V + A * A * h
            peak_ok = peak_ok and peak <= lv
            # n_guard T_R V + peak (A/q⃛ + peak/q̈ + q̈/q⃛ + T_R), each raised by SURE_MARGIN, and the sums' round-off
            stop_ok = stop_ok and abs(x - mid) + k * V + peak * (A * i_j + peak * i_a + c) + m <= half
        return v_ok, a_ok, j_ok, peak_ok, stop_ok

    def _recoverable(self, quintic: Quintic) -> bool:
        """True if at every tick inside the quintic (where an early re-plan could take over) the
        acceleration can be brought to zero without the velocity passing its limit:
        ``|v + a|a| / (2 q⃛max)| ≤ q̇max``. At and after the quintic's end ``a = 0``."""
        if self.n_min <= 1:
            return True
        taus = np.arange(1, self.n_min) * self.T_R
        v, a = quintic(taus), quintic(taus, 1)
        return bool(np.all(np.abs(v + a * np.abs(a) / (2.0 * self.jmax)) <= self.vmax))

    # ------------------------------------------------------------------ position limits
    def can_stop(self, angles: np.ndarray, segment: Segment) -> bool:
        """True if, from every tick 1 … n_guard of ``segment`` started at ``angles`` (n,), the arm
        can still stop inside the position limits (minus the margin), and the ticks on the way
        stay inside too.

        Positions are those the robot commands: ``angles + T_R · Σ v(τ_k)`` over the ticks sent.
        A stop's commanded positions differ from its integral by less than ``T_R · v_peak``, which
        is added to every stopping distance. A tick whose state is far from every limit by a
        conservative bound is accepted without asking Ruckig: from ``(v, a)`` the time-optimal
        stop never moves faster than ``v_peak = |v| + a²/(2 q⃛max)`` and takes less than the stop
        that first brings the acceleration to zero and then brakes at full acceleration.
        A joint already inside its margin is bounded by where it is now instead.
        """
        return self._can_stop(angles, segment)

    def _can_stop(self, angles: np.ndarray, segment: Segment) -> bool:
        """:meth:`can_stop` (checked exactly)."""
        if not self._any_bounded:
            return True
        b = self.bounded
        lo = np.minimum(self.lo, angles)   # inside the margin already: may not go deeper
        hi = np.maximum(self.hi, angles)
        taus = np.arange(0, self.n_guard + 1) * self.T_R
        _, vel, acc = segment.states(taus)
        pos = angles + self.T_R * np.cumsum(vel[:-1], axis=0)           # commanded positions, ticks 1..n_guard
        vel, acc = vel[1:], acc[1:]
        if np.any(pos[:, b] < lo[b]) or np.any(pos[:, b] > hi[b]):
            return False
        vp = np.abs(vel) + acc**2 / (2.0 * self.jmax)
        slack = self.T_R * vp                                          # commanded sum vs integral
        t_stop = np.abs(acc) / self.jmax + vp / self.amax + self.amax / self.jmax
        reach = vp * t_stop + slack
        far = np.all((pos - reach >= lo) | ~b, axis=1) & np.all((pos + reach <= hi) | ~b, axis=1)
        for m in np.flatnonzero(~far):
            traj = self._ruckig(self._stop_input, pos[m], vel[m], acc[m], np.zeros(self.n))
            if traj is None:
                return False
            ext = traj.position_extrema
            for i in np.flatnonzero(b):
                # an extremum at the stop's start is a commanded position already checked above
                low = pos[m, i] if ext[i].min >= pos[m, i] else ext[i].min - slack[m, i]
                high = pos[m, i] if ext[i].max <= pos[m, i] else ext[i].max + slack[m, i]
                if low < lo[i] or high > hi[i]:
                    return False
        return True

    def brake(self, v0: np.ndarray, a0: np.ndarray) -> Segment | None:
        """Time-optimal stop per joint (no synchronization): the shortest stopping distance."""
        traj = self._ruckig(self._stop_input, np.zeros(self.n), v0, a0, np.zeros(self.n))
        return RuckigSegment(traj) if traj is not None else None

    # ------------------------------------------------------------------ the whole guard
    def start_state(self, current: Segment, tau: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(v, a, j)`` (n,) of ``current`` at local time ``tau`` (s), where a new segment starts.
        A quintic at or past its end gives ``(v_end, 0, 0)`` with the guard's own zeros (read only), which
        its checks recognise as a steady start."""
        if isinstance(current, QuinticSegment):
            # at its end to round-off (a re-plan on the tick the quintic ends): its end state exactly
            past = tau > current.quintic.T * (1.0 - 1e-9)
            return (current.v_end, self._zeros, self._zeros) if past else current.motion(tau)
        return current.state(tau)[1:]

    def plan(self, angles: np.ndarray, current: Segment, tau: float, target: np.ndarray,
             start: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None, ruckig: bool = False) -> GuardResult:
        """Next segment from the state of ``current`` at local time ``tau`` toward ``target`` (n,) rad/s.

        Args:
            angles: joint positions now (n,), rad (continuous joints: any unwrapped value).
            current: the segment being followed.
            tau: time since ``current`` started (s).
            target: desired joint velocities (n,), rad/s.
            start: ``start_state(current, tau)`` if the caller has it already.
            ruckig: plan with Ruckig even where the quintic fits (it brakes an acceleration under
                way time-optimally, the quintic over its fixed duration).
        """
        v0, a0, j0 = self.start_state(current, tau) if start is None else start
        self.last_result = None
        out = self._plan(angles, current, v0, a0, j0, target, ruckig)
        out.ruckig_result = self.last_result
        return out

    def _plan(self, angles: np.ndarray, current: Segment, v0: np.ndarray, a0: np.ndarray, j0: np.ndarray,
              target: np.ndarray, ruckig: bool = False) -> GuardResult:
        out = GuardResult(segment=current)
        target, scaled = self.clip_target(target)
        if scaled:
            out.statuses.add(Status.VELOCITY_SCALED)
        for k, s in enumerate(self.scales):
            seg, fell_back, surely_stops = self._velocity_segment(v0, a0, j0, s * target, angles, ruckig)
            if seg is None:
                continue
            if surely_stops or self._can_stop(angles, seg):
                out.segment, out.target = seg, s * target
                if fell_back:
                    out.statuses.add(Status.FALLBACK_RUCKIG)
                    out.details[Status.FALLBACK_RUCKIG] = "quintic breaks a joint limit"
                if k > 0:
                    out.statuses.add(Status.JOINT_LIMIT)
                    out.details[Status.JOINT_LIMIT] = f"target scaled by {s:g} to keep room to stop"
                return out
        seg = self.brake(v0, a0)
        if seg is None:
            out.statuses.add(Status.PLAN_FAILED)
            out.details[Status.PLAN_FAILED] = "no valid segment; previous segment continues"
            return out
        out.segment, out.target = seg, np.zeros(self.n)
        out.statuses.add(Status.JOINT_LIMIT)
        out.details[Status.JOINT_LIMIT] = "braking before a position limit"
        return out
