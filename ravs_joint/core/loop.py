"""The servo core driven on a simulated clock by any robot driver, frame source and detector.

Clock: the driver's ticks, one :meth:`~.protocols.RobotDriver.send_velocity` each. At a tick
at time ``t``, every frame the source will have captured by ``t`` is grabbed and detected; a
detection lands ``latency`` after its capture, and at the first tick at or after the landing the
core re-plans; then the core's command is sent. Observers see every frame and every tick (for
recording), and change nothing.
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..perception.obb import OBB
from .protocols import Detector, Frame, FrameSource, RobotDriver, RobotState
from .servo import ServoCore

#: Time (s) within which a capture or a landing counts as at a tick, for float round-off.
TICK_EPS = 1e-12


@dataclass(frozen=True)
class LoopTiming:
    """How long to run and how late detections land.

    Attributes:
        duration: seconds to run; ``round(duration / T_R) + 1`` ticks.
        latency: seconds from a frame's capture to its detection landing (fixed per run).
    """

    duration: float
    latency: float = 0.0


@dataclass
class LoopRecord:
    """What the loop measured, beside what the observers recorded.

    Attributes:
        t: tick times (K,), s, as the driver read them.
        qd_cmd: the command sent at each tick (K, nv), rad/s.
        detector_seconds: wall time of each detection (F,), s.
    """

    t: np.ndarray
    qd_cmd: np.ndarray
    detector_seconds: np.ndarray = field(default_factory=lambda: np.zeros(0))


@dataclass
class _Ticks:
    """The loop's records as it fills them: ``done`` ticks of ``t`` and ``qd_cmd`` so far."""

    t: np.ndarray
    qd_cmd: np.ndarray
    seconds: list[float] = field(default_factory=list)
    done: int = 0

    def record(self) -> LoopRecord:
        """The ticks done."""
        return LoopRecord(self.t[:self.done], self.qd_cmd[:self.done], np.asarray(self.seconds))


def run_loop(core: ServoCore, driver: RobotDriver, source: FrameSource, detector: Detector, timing: LoopTiming, *,
             on_frame: Callable[[Frame, OBB | None], None] | None = None,
             on_tick: Callable[[RobotState, np.ndarray], None] | None = None,
             stop: Callable[[], bool] | None = None,
             on_abort: Callable[[LoopRecord, BaseException], None] | None = None) -> LoopRecord:
    """Run ``core`` for ``timing.duration`` seconds of the driver's clock, or until ``stop``.

    The driver is stopped on every way out, an exception's included.

    Args:
        on_frame: called with every frame and its detection.
        on_tick: called at every tick with the state read and the command about to be sent.
        stop: asked after every tick's command is sent; True ends the loop there (the record
            then holds the ticks done, at least one).
        on_abort: called with the record of the ticks done and the exception when one leaves
            the loop (after the driver is stopped, before the exception goes on).
    """
    n_ticks = int(round(timing.duration / driver.T_R)) + 1
    state = driver.read_state()
    core.start(state.q)
    ticks = _Ticks(np.zeros(n_ticks), np.zeros((n_ticks, state.qd.shape[0])))
    try:
        _run_ticks(core, driver, source, detector, timing, state, ticks, on_frame, on_tick, stop)
    except BaseException as exc:
        driver.stop()
        if on_abort is not None:
            on_abort(ticks.record(), exc)
        raise
    driver.stop()
    return ticks.record()


def _run_ticks(core: ServoCore, driver: RobotDriver, source: FrameSource, detector: Detector, timing: LoopTiming,
               state: RobotState, ticks: _Ticks, on_frame: Callable[[Frame, OBB | None], None] | None,
               on_tick: Callable[[RobotState, np.ndarray], None] | None, stop: Callable[[], bool] | None) -> None:
    """The ticks of :func:`run_loop` from ``state``, the first tick's, into ``ticks``."""
    t_hist, qd_cmd, seconds, n_ticks = ticks.t, ticks.qd_cmd, ticks.seconds, ticks.t.shape[0]
    pending: deque = deque()
    # bound once: the loop runs every tick (thousands a second of simulated time)
    read_state, send_velocity, next_capture, command = driver.read_state, driver.send_velocity, source.next_capture, core.command
    clock, latency = time.perf_counter, timing.latency
    for k in range(n_ticks):
        if k:
            state = read_state()
        t = state.t
        while (t_next := next_capture()) is not None and t_next <= t + TICK_EPS:
            frame = source.grab()
            if frame is None:
                break
            w0 = clock()
            obb = detector.detect_frame(frame)
            seconds.append(clock() - w0)
            if on_frame is not None:
                on_frame(frame, obb)
            pending.append((max(pending[-1][0] if pending else 0.0, frame.t_capture + latency + frame.delay), frame.t_capture, obb))
        while pending and pending[0][0] <= t + TICK_EPS:
            _, t_capture, obb = pending.popleft()
            core.on_detection(t_capture, t, state.q, state.qd, obb)
        qd = command(t, state.q, state.qd)
        if on_tick is not None:
            on_tick(state, qd)
        t_hist[k], qd_cmd[k] = t, qd
        send_velocity(qd)
        ticks.done = k + 1
        if stop is not None and stop():
            break
