"""The real-time watchdog: when to stop the robot, and the stop itself.

A real-time loop (:mod:`ravs_joint.realtime`) asks :meth:`Watchdog.check` at every controller
tick with three ages it measured: how long since the newest camera frame was captured, how old
the driver's state is, and how late the tick's command went out. Any of

* **frames stopped**: no new frame for ``frame_timeout`` seconds (the camera died, the cable came
  out, a replay ended);
* **state stale**: the driver's state is older than ``stale_periods`` controller periods (the
  robot's feedback stopped);
* **deadline missed**: a command went out more than ``deadline_margin`` seconds after its deadline
  (the end of its period), or ``deadline_misses`` ticks in a row missed their deadline at all;

trips it, once, with a :class:`Halt` code (numbered after the servo core's
:class:`~ravs_joint.planning.status.Status` codes, MoveIt Servo style) and a one-line detail.
The loop then sends :func:`stop_profile`: the robot brought to rest within its acceleration and
jerk limits from the commanded velocity and acceleration, open loop (it needs neither frames nor
state), and stops the driver.

Everything here is pure: no clock, no thread, no I/O; the ages come from the caller.

The stop profile. The controller sees the commanded velocities ``q̇_k`` every ``T_R`` and their
finite differences (:mod:`ravs_joint.planning.limits`). The stop starts from the last command
``v = q̇_k`` and the commanded acceleration ``a = (q̇_k − q̇_{k−1}) / T_R``, as a continuous
jerk-limited trajectory to zero velocity and zero acceleration (Ruckig's velocity interface), and
is sampled at ``T_R, 2 T_R, …``. Its velocity, acceleration and jerk are within the limits
everywhere, so the finite differences of the samples are too (each is an average of the
continuous quantity; the first acceleration of the stop differs from ``a`` by at most
``q⃛max T_R / 2``); from the end of the trajectory on, the command is exactly zero. Per joint
(``synchronized=False``, the default) each joint stops in its shortest time; synchronized, all
joints end together (Ruckig's phase synchronization where it exists, else time synchronization),
keeping the direction of motion of a straight start. The velocity limit holds when the start can
still brake within it, ``|v + a|a| / (2 q⃛max)| ≤ q̇max`` (every command of the joint planners'
limit guard can); from a start that cannot, the velocity overshoots by that much and no more.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np
from ruckig import ControlInterface, InputParameter, Result, Ruckig, RuckigError, Synchronization, Trajectory

from ..config import Params, at_least, boolean, non_negative, param, positive


class Halt(enum.IntEnum):
    """Why the watchdog stopped the robot (the codes continue the servo core's ``Status`` codes)."""

    OK = 0
    #: No new camera frame for longer than ``frame_timeout``.
    FRAMES_STOPPED = 12
    #: The driver's state is older than ``stale_periods`` controller periods.
    STATE_STALE = 13
    #: A command went out later than its deadline by more than ``deadline_margin``, or
    #: ``deadline_misses`` in a row went out late.
    DEADLINE_MISSED = 14


@dataclass(frozen=True)
class WatchdogParams(Params):
    """Section ``watchdog`` of a real-time run.

    Attributes:
        frame_timeout: s without a new frame after which the robot is stopped (0.2 s: 12 frames
            at 60 fps, 6 at 30 fps). The servo core's ``detector.gate.timeout`` (0.25 s) is another
            matter: it brakes for want of accepted *detections* and resumes when the target is
            seen again; frames that stop coming end the run.
        stale_periods: controller periods a driver state may be old.
        deadline_margin: s by which a command may go out after its deadline before the stop
            (10 ms: five 2-ms periods, one 8-ms period and a bit).
        deadline_misses: consecutive late commands (any lateness) that stop the robot (10: more
            than one stall within the margin makes, as the loop catches up, at 2 ms periods: a loop
            that stays behind).
        synchronized: all joints end their stop together (else each in its shortest time).
    """

    SECTION = "watchdog"
    frame_timeout: float = param(0.2, positive)
    stale_periods: int = param(5, at_least(1))
    deadline_margin: float = param(0.010, non_negative)
    deadline_misses: int = param(10, at_least(1))
    synchronized: bool = param(False, boolean)


@dataclass(frozen=True)
class Trip:
    """A watchdog decision: the code, when (s, the run's clock) and a one-line detail."""

    halt: Halt
    t: float
    detail: str

    def as_dict(self) -> dict:
        return {"status": self.halt.name, "code": int(self.halt), "t_trigger": self.t, "detail": self.detail}


class Watchdog:
    """The three triggers of :class:`WatchdogParams`, checked once per tick.

    Args:
        params: the thresholds.
        T_R: controller period (s).

    Attributes:
        trip: the first trip, None while none came (the watchdog trips once).
        consecutive: late commands in a row so far.
    """

    def __init__(self, params: WatchdogParams, T_R: float) -> None:
        self.params = params
        self.T_R = float(T_R)
        self.trip: Trip | None = None
        self.consecutive = 0

    def check(self, t: float, frame_age: float, state_age: float, lateness: float) -> Trip | None:
        """Tick at ``t`` (s): ``frame_age`` s since the newest frame's capture (or since the start
        before the first), ``state_age`` s since the driver's state was taken, ``lateness`` s a
        command went (or must go) out after its deadline, the end of its period (≤ 0: in time). The first trip, from
        this tick or an earlier one; None when all is well."""
        if self.trip is not None:
            return self.trip
        p = self.params
        self.consecutive = self.consecutive + 1 if lateness > 0.0 else 0
        if lateness > p.deadline_margin:
            self.trip = Trip(Halt.DEADLINE_MISSED, t, f"a command went out {lateness * 1e3:.2f} ms after its deadline "
                                                      f"(margin {p.deadline_margin * 1e3:g} ms)")
        elif self.consecutive >= p.deadline_misses:
            self.trip = Trip(Halt.DEADLINE_MISSED, t, f"{self.consecutive} commands in a row after their deadlines "
                                                      f"(at most {p.deadline_misses - 1} allowed)")
        elif state_age > p.stale_periods * self.T_R:
            self.trip = Trip(Halt.STATE_STALE, t, f"driver state {state_age * 1e3:.2f} ms old (more than "
                                                  f"{p.stale_periods} periods of {self.T_R * 1e3:g} ms)")
        elif frame_age > p.frame_timeout:
            self.trip = Trip(Halt.FRAMES_STOPPED, t, f"no new frame for {frame_age:.3f} s (timeout {p.frame_timeout:g} s)")
        return self.trip


    def fail(self, t: float, detail: str) -> Trip:
        """Trip now for want of frames, for a reason the caller knows (the frame thread failed);
        the first trip stays the trip."""
        if self.trip is None:
            self.trip = Trip(Halt.FRAMES_STOPPED, t, detail)
        return self.trip


def stop_profile(v: np.ndarray, a: np.ndarray, qd_max: np.ndarray, qdd_max: np.ndarray, qddd_max: np.ndarray,
                 T_R: float, synchronized: bool = False) -> np.ndarray:
    """The commands (M, n) rad/s that bring the robot to rest from commanded velocity ``v`` (n,)
    rad/s and commanded acceleration ``a`` (n,) rad/s² (the module docstring), to send at the ticks
    after the one that sent ``v``; it ends in an exactly zero row (M ≥ 1), and
    each joint's command is exactly zero from the end of its own stop on.

    Args:
        qd_max, qdd_max, qddd_max: the joint limits (n,), rad/s, rad/s², rad/s³.
        T_R: controller period (s).
        synchronized: all joints end together (else each in its shortest time).

    Raises:
        ValueError: ``v`` or ``a`` not finite, or Ruckig could not plan the stop.
    """
    v, a = np.asarray(v, dtype=float), np.asarray(a, dtype=float)
    n = v.shape[0]
    if not (np.all(np.isfinite(v)) and np.all(np.isfinite(a))):
        raise ValueError("stop_profile: the commanded velocity and acceleration must be finite")
    if not np.any(v) and not np.any(a):
        return np.zeros((1, n))
    amax = np.asarray(qdd_max, dtype=float) * (1.0 - 1e-9)
    inp = InputParameter(n)
    inp.control_interface = ControlInterface.Velocity
    inp.current_position = np.zeros(n)
    inp.current_velocity = v
    inp.current_acceleration = np.clip(a, -amax, amax)
    inp.target_velocity = np.zeros(n)
    inp.target_acceleration = np.zeros(n)
    inp.max_velocity = np.asarray(qd_max, dtype=float)
    inp.max_acceleration = amax * (1.0 + 1e-12)
    inp.max_jerk = np.asarray(qddd_max, dtype=float) * (1.0 - 1e-9)
    modes = (Synchronization.Phase, Synchronization.Time, Synchronization.No) if synchronized else (Synchronization.No,)
    traj = None
    for mode in modes:
        inp.synchronization = mode
        candidate = Trajectory(n)
        try:
            result = Ruckig(n).calculate(inp, candidate)
        except RuckigError:
            continue
        if result in (Result.Working, Result.Finished):
            traj = candidate
            break
    if traj is None:
        raise ValueError("stop_profile: Ruckig could not plan the stop")
    m = max(1, math.ceil(traj.duration / T_R - 1e-12))
    # each joint exactly zero from the end of its own stop (per joint: its own duration)
    ends = np.full(n, traj.duration) if synchronized else np.asarray(traj.independent_min_durations, dtype=float)
    rows = np.zeros((m, n))
    for k in range(1, m):           # samples strictly inside the stop; the last row stays exactly zero
        _, vel, _ = traj.at_time(k * T_R)
        rows[k - 1] = np.where(k * T_R < ends, vel, 0.0)
    return rows
