"""The servo core: one object from detections to joint-velocity commands, with no clock and no I/O.

Per detection, :meth:`ServoCore.on_detection` computes the image error ``r = ξ − c``,
``e_φ = wrap(φ* − φ)`` (Algorithm 1), normalizes and filters it (eq. 2–5), re-plans, and decides
every status of that re-plan: the planner's own (joint limit, singularity, fallback, velocity
scaled, plan failed) and the core's (detection lost, aligned). At every controller tick
:meth:`ServoCore.command` gives the joint velocities to send. Whoever drives it owns the clock:
the simulated loop (:mod:`.loop`), a test with a hand-written robot, or a real-time runner.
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

    Attributes:
        events: the timed status events.
        status: the dominant status of the last re-plan (``OK`` before any).
        last: the planner's result of the last re-plan (None before any).
        detections: ``(t_capture, OBB or None)`` of every detection handled, in order.
        replans: how many re-plans were made.
    """

    def __init__(self, planner: Planner, frontend: ServoFrontEnd, target: ImageTarget,
                 history: StateHistory | None = None) -> None:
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

    def start(self, q: np.ndarray) -> None:
        """Begin a session at rest at configuration ``q`` (nq,)."""
        self.planner.start(q)

    def on_detection(self, t_capture: float, t_now: float, q: np.ndarray, qd: np.ndarray, obb: OBB | None) -> Status:
        """Take one detection and re-plan.

        Args:
            t_capture: when its frame was captured (s).
            t_now: now (s), the tick at which it is used; ``t_now − t_capture`` is its latency.
            q: configuration now (nq,).
            qd: measured joint velocities now (nv,), rad/s.
            obb: the detected box, or None when the target was not seen.

        Returns:
            The dominant status of this re-plan (``OK`` when it went as planned).
        """
        t = self.target
        err = None if obb is None else image_errors(obb.center, obb.angle, self._xi, t.phi_target, t.period)
        r_nf, phi_nf, aligned, at_rest = self.frontend.update(err)
        self.history.push(t_now, q)
        result = self.planner.replan(ReplanInput(t_now, q, qd, r_nf, phi_nf, obb, t_capture, self.history.at(t_capture)))
        statuses = set(result.statuses)
        if obb is None:
            statuses.add(Status.DETECTION_LOST)
        if aligned:
            statuses.add(Status.ALIGNED)
        if at_rest:
            statuses.add(Status.AT_REST)
        self.events.update(t_now, statuses, result.details)
        self.detections.append((t_capture, obb))
        self.replans += 1
        self.last = result
        self.status = dominant(statuses)
        return self.status

    def command(self, t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Joint velocities (nv,) rad/s to send at tick time ``t`` (s), at configuration ``q`` (nq,)
        with measured velocities ``qd`` (nv,)."""
        self.history.push(t, q)
        return np.asarray(self.planner.command(t, q), dtype=float)
