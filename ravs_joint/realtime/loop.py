"""The servo core on the wall clock: one tick every ``T_R`` of the driver, frames on their own
thread, and the watchdog.

Tick ``k`` is due at ``k · T_R`` on the run's clock (a fixed-rate schedule from 0). At the tick
the loop sleeps until it is due, reads the driver's state, takes the detection the frame thread
left (never waiting for one), lands each detection at the first tick at or after
``max(done, capture + detector.latency)`` (the configured latency as in a simulated run; a
slower detector lands when it is done), and sends the core's command. The core is sampled at
the tick's due time, not at the wake-up: the commands are the planned sequence at ``T_R``, which
is what keeps the joint limits as a controller measures them; the lateness of a tick delays its
command, it does not change it. A late tick is not skipped: the next is due at its own time, so
the loop catches up.

The command of tick ``k`` is due by the end of its period, ``(k + 1) · T_R``; how late it went
out is its *lateness*, the period error is how far the time between two commands sent is from
``T_R``. Before each tick's command the :class:`~ravs_joint.core.watchdog.Watchdog` judges the
newest frame's age, the state's age and the lateness of the previous command (or of this one,
when the tick woke so late that it is already past its deadline). Once it trips (or the run
is asked to stop, or its duration ends with the arm still commanded to move), the loop sends the
jerk-limited stop (:func:`~ravs_joint.core.watchdog.stop_profile`) from the last command and the
commanded acceleration, one row a tick, and ends when it is at rest; the driver is stopped on
every way out.
"""

from __future__ import annotations

import gc
import sys
from collections import deque
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator

import numpy as np

from ..core.loop import TICK_EPS, LoopRecord
from ..core.protocols import RobotDriver, RobotState
from ..core.servo import ServoCore
from ..core.watchdog import Trip, Watchdog, stop_profile
from ..robot import JointLimits
from .clock import Clock

#: The interpreter's thread switch interval during a run (s): the control thread waits at most
#: about this long for the frame thread to let go of the interpreter (Python's default is 5 ms,
#: longer than a 2-ms controller period).
SWITCH_INTERVAL = 0.0005


@dataclass
class RealtimeRecord:
    """What the loop measured.

    Attributes:
        loop: the ticks' due times (s) and commands, as :class:`~ravs_joint.core.loop.LoopRecord`
            (with the detector's wall times).
        woke: when each tick woke (s); sent: when its command went out (s).
        trip: the watchdog's trip (None: it did not trip).
        stop_reason: why the final stop was sent: ``"watchdog"``, ``"signal"``, ``"duration"``
            (the arm still moving at the end), None when no stop was needed.
        stop_ticks: ticks of the final stop, from tick ``stop_from`` on; t_at_rest: the due time of
            its last (zero) command.
    """

    loop: LoopRecord
    woke: np.ndarray
    sent: np.ndarray
    trip: Trip | None = None
    stop_reason: str | None = None
    stop_ticks: int = 0
    stop_from: int | None = None
    t_at_rest: float | None = None
    frames: dict[str, Any] = field(default_factory=dict)


def percentiles_ms(x: np.ndarray, quantiles: tuple[float, ...] = (50, 99)) -> dict[str, float | None]:
    """Times ``x`` (s, shape ``(n,)``) in ms: ``{"p50": …, "p99": …, "max": …}`` for the given
    ``quantiles`` (``p99.9`` for 99.9), every value None when ``x`` is empty."""
    keys = [f"p{q:g}" for q in quantiles]
    if not x.size:
        return {**dict.fromkeys(keys), "max": None}
    return {**{k: float(np.percentile(x, q)) * 1e3 for k, q in zip(keys, quantiles)}, "max": float(np.max(x)) * 1e3}


def timing_stats(due: np.ndarray, woke: np.ndarray, sent: np.ndarray, T_R: float) -> dict[str, Any]:
    """The loop's timing in ms: the period error ``|Δsent − T_R|`` (p50, p99, max), the wake-up
    latency ``woke − due`` and the lateness ``sent − (due + T_R)`` (p50, p99, max), the missed
    deadlines (commands sent after the end of their period) and the longest run of them."""
    late = sent - (due + T_R)
    missed = late > 0
    longest = run = 0
    for m in missed.tolist():
        run = run + 1 if m else 0
        longest = max(longest, run)
    return {"T_R_ms": T_R * 1e3, "ticks": int(due.size), "period_error_ms": percentiles_ms(np.abs(np.diff(sent) - T_R)),
            "wake_latency_ms": percentiles_ms(woke - due), "lateness_ms": percentiles_ms(late),
            "missed_deadlines": int(np.sum(missed)), "longest_missed_run": int(longest)}


@contextmanager
def quiet_interpreter() -> Iterator[None]:
    """The interpreter set for a real-time loop for the block: a thread switch every
    :data:`SWITCH_INTERVAL` at most, and no cyclic garbage collection (a full one over the objects of
    torch, pinocchio and the rest takes tens of ms, in whichever thread happens to allocate;
    reference counting still frees nearly everything, the few cycles wait for the block's end)."""
    switch, collecting = sys.getswitchinterval(), gc.isenabled()
    gc.collect()
    gc.freeze()
    gc.disable()
    sys.setswitchinterval(min(switch, SWITCH_INTERVAL))
    try:
        yield
    finally:
        sys.setswitchinterval(switch)
        gc.unfreeze()
        if collecting:
            gc.enable()


def run_realtime(core: ServoCore, driver: RobotDriver, feed: Any, watchdog: Watchdog, limits: JointLimits,
                 duration: float, latency: float, clock: Clock, *, synchronized_stop: bool = False,
                 on_tick: Callable[[RobotState, np.ndarray], None] | None = None,
                 stop: Callable[[], bool] | None = None, lead: float = 0.05,
                 on_abort: Callable[[RealtimeRecord, BaseException], None] | None = None) -> RealtimeRecord:
    """Run ``core`` for ``duration`` s of the clock at ``driver.T_R`` (the module docstring).

    Args:
        feed: the frames (:class:`~.frames.FrameThread`, or :class:`~.frames.InlineFeed` in a test).
        limits: the joint limits of the stop.
        latency: the configured capture-to-landing latency (s).
        clock: the run's clock: restarted here so that the first tick is due at 0, ``lead`` s on.
        on_tick: called at every tick with the state and the command about to be sent.
        stop: asked at every tick; True brings the arm to rest and ends the run (a signal).
        on_abort: called with the record of the ticks done and the exception when one leaves the
            loop (after the driver is stopped, before the exception goes on).
    """
    with quiet_interpreter():
        return _run(core, driver, feed, watchdog, limits, duration, latency, clock, synchronized_stop, on_tick, stop,
                    lead, on_abort)


def _run(core: ServoCore, driver: RobotDriver, feed: Any, watchdog: Watchdog, limits: JointLimits, duration: float,
         latency: float, clock: Clock, synchronized_stop: bool, on_tick: Callable[[RobotState, np.ndarray], None] | None,
         stop: Callable[[], bool] | None, lead: float,
         on_abort: Callable[[RealtimeRecord, BaseException], None] | None) -> RealtimeRecord:
    T = float(driver.T_R)
    n_ticks = int(round(duration / T)) + 1
    clock.restart(lead)
    state = driver.read_state()
    core.start(state.q)
    nv = state.qd.shape[0]
    due_l, woke_l, sent_l, cmd_l = [], [], [], []
    pending: deque = deque()
    prev, prev2 = np.zeros(nv), np.zeros(nv)
    rows, row, reason = None, 0, None
    lateness = -T
    rec = RealtimeRecord(LoopRecord(np.zeros(0), np.zeros((0, nv))), np.zeros(0), np.zeros(0))
    aborted: BaseException | None = None
    feed.start()
    try:
        k = 0
        while True:
            due = k * T
            if rows is None and k >= n_ticks:
                if not np.any(prev):
                    break
                reason = "duration"
                rows, row = stop_profile(prev, (prev - prev2) / T, limits.velocity, limits.acceleration, limits.jerk, T,
                                         synchronized_stop), 0
            clock.sleep_until(due)
            now = clock.now()
            state = driver.read_state()
            if rows is None:
                for det in feed.poll(now):
                    pending.append((max(det.t_done, det.t_capture + latency), det))
                stats = feed.stats
                newest = stats.newest if stats.newest is not None else 0.0
                # the previous command's lateness, or this one's if it cannot go out in time any more
                trip = watchdog.check(now, now - newest, now - state.t, max(lateness, now - (due + T)))
                if trip is None and stats.error is not None:
                    trip = watchdog.fail(now, f"the frame thread failed: {' '.join(repr(stats.error).split())[:300]}")
                signalled = stop is not None and stop()
                if trip is not None or signalled:
                    reason = "watchdog" if trip is not None else "signal"
                    rows, row = stop_profile(prev, (prev - prev2) / T, limits.velocity, limits.acceleration,
                                             limits.jerk, T, synchronized_stop), 0
            if rows is None:
                while pending and pending[0][0] <= due + TICK_EPS:
                    _, det = pending.popleft()
                    core.on_detection(det.t_capture, due, state.q, state.qd, det.obb)
                qd = core.command(due, state.q, state.qd)
            else:
                qd = rows[row]
                row += 1
            if on_tick is not None:
                on_tick(state, qd)
            driver.send_velocity(qd)
            t_sent = clock.now()
            lateness = t_sent - (due + T)
            due_l.append(due), woke_l.append(now), sent_l.append(t_sent), cmd_l.append(qd)
            prev2, prev = prev, qd
            k += 1
            if rows is not None and row >= len(rows):
                rec.t_at_rest, rec.stop_ticks, rec.stop_from = due, len(rows), k - len(rows)
                break
    except BaseException as exc:
        aborted = exc
        raise
    finally:
        driver.stop()
        feed.close()
        rec.loop = LoopRecord(np.asarray(due_l), np.asarray(cmd_l).reshape(-1, nv), np.asarray(feed.stats.seconds))
        rec.woke, rec.sent = np.asarray(woke_l), np.asarray(sent_l)
        rec.trip, rec.stop_reason = watchdog.trip, reason
        s = feed.stats
        rec.frames = {"grabbed": s.grabbed, "skipped": s.skipped, "detections_overwritten": feed.slot.overwritten,
                      "stream_ended": s.exhausted,
                      "error": None if s.error is None else " ".join(repr(s.error).split())[:300]}
        if aborted is not None and on_abort is not None:
            on_abort(rec, aborted)
    return rec
