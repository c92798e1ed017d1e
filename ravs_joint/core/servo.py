"""The servo core: one object from detections to joint-velocity commands, with no clock and no I/O.

Per detection, :meth:`ServoCore.on_detection` computes the image error ``r = ξ − c``,
``e_φ = wrap(φ* − φ)`` (Algorithm 1), normalizes and filters it (eq. 2–5), re-plans, and decides
every status of that re-plan: the planner's own (joint limit, singularity, fallback, velocity
scaled, plan failed) and the core's (detection lost or rejected, aligned). At every controller
tick :meth:`ServoCore.command` gives the joint velocities to send. Whoever drives it owns the
clock: the simulated loop (:mod:`.loop`), a test with a hand-written robot, or a real-time runner.

With a :class:`~.gate.DetectionGate`, a box that fails its tests is handled as a missing one
(``DETECTION_REJECTED``), never filtered; and the core keeps the detections' clock in
:meth:`ServoCore.command`, which runs at every tick whether frames arrive or not: ``timeout``
seconds without an accepted detection, it re-plans once with a zero direction and ``stop``
(``DETECTION_TIMEOUT``: the planner brakes to rest within the joint limits, and stays there);
``lost_after`` seconds, the target is lost for good (``TARGET_LOST``). The next accepted
detection resumes the servo, its filter started afresh.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..perception.obb import OBB
from ..planning.base import Planner, ReplanInput, ReplanResult
from ..planning.frontend import ServoFrontEnd
from ..planning.status import EventLog, Status, dominant
from ..servo import image_errors
from .gate import DetectionGate


@dataclass(frozen=True)
class ImageTarget:
    """Where the target must end up in the image.

    Attributes:
        target_px: the pixel ξ ``(u, v)`` the box centre is brought to (px).
        phi_target: the box angle φ* to reach (rad).
        period: the angle by which the object looks the same (rad), π for a box.
    """

    target_px: tuple[float, float]
    phi_target: float = 0.0
    period: float = float(np.pi)


Interpolate = Callable[[np.ndarray, np.ndarray, float], np.ndarray]


def _blend(q0: np.ndarray, q1: np.ndarray, s: float) -> np.ndarray:
    return q0 + (q1 - q0) * s


class StateHistory:
    """The configurations seen at the last ticks, to know where the camera was at a capture time.

    Args:
        horizon: how far back to keep (s).
        interpolate: ``(q0, q1, s) -> q`` between two configurations (nq,), ``s`` in [0, 1]; the
            robot's own (``RobotModel.integrate`` of ``difference``) for continuous joints,
            linear by default.
    """

    def __init__(self, horizon: float = 1.0, interpolate: Interpolate = _blend) -> None:
        self.horizon = float(horizon)
        self.interpolate = interpolate
        self._samples: deque[tuple[float, np.ndarray]] = deque()

    def push(self, t: float, q: np.ndarray) -> None:
        """Record configuration ``q`` (nq,) at time ``t`` (s); times must not decrease (a second
        sample at the same time is ignored)."""
        if self._samples and self._samples[-1][0] >= t:
            return
        self._samples.append((float(t), np.array(q, dtype=float)))
        while self._samples and self._samples[0][0] < t - self.horizon:
            self._samples.popleft()

    def at(self, t: float) -> np.ndarray | None:
        """The configuration at ``t`` (s), interpolated between the samples around it; the newest
        one for a later time; None when ``t`` is older than every sample kept."""
        samples = self._samples
        if not samples or t < samples[0][0]:
            return None
        if t >= samples[-1][0]:
            return samples[-1][1]
        for (t0, q0), (t1, q1) in zip(reversed(list(samples)[:-1]), reversed(samples)):
            if t0 <= t:
                return q0 if t1 == t0 else self.interpolate(q0, q1, (t - t0) / (t1 - t0))
        return None  # pragma: no cover - t >= samples[0][0] is always bracketed


class ServoCore:
    """Front end, planner, statuses and event log of one servo session.

    Args:
        planner: any :class:`~ravs_joint.planning.base.Planner`.
        frontend: normalization and filter of the paper's pipeline.
        target: the image goal.
        history: where the configurations of the last ticks are kept (for ``q_capture``).
        gate: the tests of every detection and the timeouts (None: every box is taken, no timeout).

    Attributes:
        events: the timed status events.
        status: the dominant status of the last re-plan (``OK`` before any).
        last: the planner's result of the last re-plan (None before any).
        detections: ``(t_capture, OBB or None)`` of every detection handled, in order (None for a
            missing or rejected one).
        replans: how many re-plans were made.
        waiting: ``DETECTION_TIMEOUT`` or ``TARGET_LOST`` while the arm is stopped for want of a
            detection, else None.
    """

    def __init__(self, planner: Planner, frontend: ServoFrontEnd, target: ImageTarget,
                 history: StateHistory | None = None, gate: DetectionGate | None = None) -> None:
        self.planner = planner
        self.history = history or StateHistory()
        self.frontend = frontend
        self.target = target
        self._xi = np.asarray(target.target_px, dtype=float).reshape(2)
        self.events = EventLog()
        self.status = Status.OK
        self.last: ReplanResult | None = None
        self.detections: list[tuple[float, OBB | None]] = []
        self.replans = 0
        self.gate = gate
        self.waiting: Status | None = None
        self._last_ok: float | None = None      # tick time (s) of the last accepted detection or the session's start

    def start(self, q: np.ndarray) -> None:
        """Begin a session at rest at configuration ``q`` (nq,)."""
        self.planner.start(q)
        self.waiting, self._last_ok = None, None
        if self.gate is not None:
            self.gate.reset()

    def on_detection(self, t_capture: float, t_now: float, q: np.ndarray, qd: np.ndarray, obb: OBB | None) -> Status:
        """Take one detection and re-plan.

        Args:
            t_capture: when its frame was captured (s).
            t_now: now (s), the tick at which it is used; ``t_now − t_capture`` is its latency.
            q: configuration now (nq,).
            qd: measured joint velocities now (nv,), rad/s.
            obb: the detected box, or None when the target was not seen.

        Returns:
            The dominant status of this re-plan (``OK`` when it went as planned); while the arm is
            stopped for want of a detection (:attr:`waiting`), no re-plan is made and that status is returned.
        """
        statuses: set[Status] = set()
        details: dict[Status, str] = {}
        if obb is not None and self.gate is not None:
            accepted, reason = self.gate.check(obb, t_capture)
            if not accepted:
                statuses.add(Status.DETECTION_REJECTED)
                details[Status.DETECTION_REJECTED] = reason
                obb = None
        self.history.push(t_now, q)
        self.detections.append((t_capture, obb))
        if obb is not None:
            self._last_ok, self.waiting = t_now, None
        elif self.waiting is not None:      # stopped: the brake (or the rest) goes on
            statuses |= {Status.DETECTION_LOST, self.waiting}
            self.events.update(t_now, statuses, details)
            self.status = dominant(statuses)
            return self.status
        t = self.target
        err = None if obb is None else image_errors(obb.center, obb.angle, self._xi, t.phi_target, t.period)
        r_nf, phi_nf, aligned, at_rest = self.frontend.update(err)
        result = self.planner.replan(ReplanInput(t_now, q, qd, r_nf, phi_nf, obb, t_capture, self.history.at(t_capture)))
        statuses |= result.statuses
        if obb is None:
            statuses.add(Status.DETECTION_LOST)
        if aligned:
            statuses.add(Status.ALIGNED)
        if at_rest:
            statuses.add(Status.AT_REST)
        self._record(t_now, statuses, {**result.details, **details}, result)
        return self.status

    def _record(self, t: float, statuses: set[Status], details: dict[Status, str], result: ReplanResult) -> None:
        self.events.update(t, statuses, details)
        self.replans += 1
        self.last = result
        self.status = dominant(statuses)

    def _watch(self, t: float, q: np.ndarray, qd: np.ndarray) -> None:
        """The detections' clock at tick ``t`` (s): brake to rest after ``timeout`` seconds without an
        accepted detection, declare the target lost after ``lost_after``."""
        if self._last_ok is None:
            self._last_ok = t
        p, quiet = self.gate.params, t - self._last_ok
        if self.waiting is None and quiet > p.timeout:
            self.waiting = Status.DETECTION_TIMEOUT
            self.frontend.reset()
            result = self.planner.replan(ReplanInput(t, q, qd, np.zeros(2), 0.0, None, stop=True))
            details = {**result.details, Status.DETECTION_TIMEOUT:
                       f"no accepted detection since {self._last_ok:.3f} s (timeout {p.timeout:g} s): braking to rest"}
            self._record(t, set(result.statuses) | {Status.DETECTION_TIMEOUT, Status.DETECTION_LOST}, details, result)
        elif self.waiting is Status.DETECTION_TIMEOUT and quiet > p.lost_after:
            self.waiting = Status.TARGET_LOST
            self.events.update(t, {Status.TARGET_LOST, Status.DETECTION_LOST},
                               {Status.TARGET_LOST: f"no accepted detection for {p.lost_after:g} s, the last at {self._last_ok:.3f} s"})
            self.status = Status.TARGET_LOST

    def command(self, t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Joint velocities (nv,) rad/s to send at tick time ``t`` (s), at configuration ``q`` (nq,)
        with measured velocities ``qd`` (nv,); with a gate, it keeps the detections' clock (the
        module docstring) even when no frame arrives."""
        self.history.push(t, q)
        if self.gate is not None:
            self._watch(t, q, qd)
        return np.asarray(self.planner.command(t, q), dtype=float)
