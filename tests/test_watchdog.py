"""The real-time watchdog: its stop profile within the joint limits from any commanded state, and
its three triggers (frames stop, state stale, deadline missed) on a manual clock, each ending with
the arm at rest within its limits and the driver stopped."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ravs_joint.core.watchdog import Halt, Watchdog, WatchdogParams, stop_profile
from ravs_joint.planning.limits import RATIO_TOLERANCE, limit_ratios
from ravs_joint.realtime.clock import ManualClock
from ravs_joint.realtime.frames import InlineFeed, LiveScene
from ravs_joint.realtime.loop import run_realtime
from ravs_joint.realtime.run import resolve_run_config
from ravs_joint.realtime.sim_driver import RealtimeSimRobot
from ravs_joint.sim.build import build
from ravs_joint.sim.spec import RunSpec

T_R = 0.002
# a UR5e's joint limits (rad/s, rad/s^2, rad/s^3) and a light 7th joint with a far lower jerk limit
VMAX = np.array([3.14, 3.14, 3.14, 6.28, 6.28, 6.28, 1.0])
AMAX = np.array([6.28, 6.28, 6.28, 12.6, 12.6, 12.6, 0.5])
JMAX = np.array([62.8, 62.8, 62.8, 126.0, 126.0, 126.0, 2.0])
LIM = 1.0 + RATIO_TOLERANCE

unit = st.floats(-1.0, 1.0, allow_nan=False)


def commanded_state(us: list[float], ws: list[float]) -> tuple[np.ndarray, np.ndarray]:
    """A commanded (v, a) from unit draws: |a| ≤ q̈max, and v in the range from which the joint can
    still brake within q̇max (a limit guard's commands always are; a start beyond it cannot keep
    q̇max, the module docstring says so)."""
    a = np.asarray(ws) * AMAX
    reach = a * np.abs(a) / (2.0 * JMAX)               # velocity added while the acceleration goes to zero
    lo, hi = np.maximum(-VMAX, -VMAX - reach), np.minimum(VMAX, VMAX - reach)
    v = lo + (np.asarray(us) + 1.0) / 2.0 * (hi - lo)
    return v, a


def ratios_from(v: np.ndarray, a: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Worst |v|/q̇max, |a|/q̈max, |j|/q⃛max of the commands ``rows`` sent after a tick that commanded
    ``v`` with finite-difference acceleration ``a`` (the previous command ``v − a T_R``)."""
    seq = np.vstack([v - a * T_R, v, rows])
    acc = np.diff(seq, axis=0) / T_R
    jerk = np.diff(acc, axis=0) / T_R
    return np.array([np.max(np.abs(seq[1:]) / VMAX), np.max(np.abs(acc) / AMAX), np.max(np.abs(jerk) / JMAX)])


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(unit, min_size=7, max_size=7), st.lists(unit, min_size=7, max_size=7), st.booleans(),
       st.sampled_from([1.0, 0.01, 0.0]))
def test_stop_profile_within_limits_and_exactly_at_rest(us, ws, synchronized, a_scale):
    v, a = commanded_state(us, [w * a_scale for w in ws])
    rows = stop_profile(v, a, VMAX, AMAX, JMAX, T_R, synchronized)
    assert np.all(rows[-1] == 0.0)                                   # exactly zero at the end
    moving = np.flatnonzero(np.any(rows != 0.0, axis=1))
    assert rows.shape[0] - (moving[-1] + 1 if moving.size else 0) <= 2  # not longer than the stop and a tick
    assert np.all(ratios_from(v, a, rows) <= LIM), ratios_from(v, a, rows)


def test_stop_profile_from_rest_is_one_zero_row_and_synchronized_ends_together():
    assert np.array_equal(stop_profile(np.zeros(7), np.zeros(7), VMAX, AMAX, JMAX, T_R), np.zeros((1, 7)))
    v = 0.5 * VMAX
    per_joint = stop_profile(v, np.zeros(7), VMAX, AMAX, JMAX, T_R, synchronized=False)
    sync = stop_profile(v, np.zeros(7), VMAX, AMAX, JMAX, T_R, synchronized=True)
    # per joint, the fast joints are at rest long before the slow 7th; synchronized, all end on the same tick
    first_zero = lambda rows: [int(np.flatnonzero(rows[:, i] == 0.0)[0]) for i in range(7)]
    assert len(set(first_zero(per_joint))) > 1
    assert len(set(first_zero(sync))) == 1
    with pytest.raises(ValueError):
        stop_profile(np.full(7, np.nan), np.zeros(7), VMAX, AMAX, JMAX, T_R)


def test_watchdog_triggers_and_trips_once():
    p = WatchdogParams(frame_timeout=0.2, stale_periods=5, deadline_margin=0.01, deadline_misses=3)
    ok = dict(frame_age=0.01, state_age=0.0, lateness=-0.001)
    assert Watchdog(p, T_R).check(1.0, **ok) is None
    assert Watchdog(p, T_R).check(1.0, **{**ok, "frame_age": 0.21}).halt is Halt.FRAMES_STOPPED
    assert Watchdog(p, T_R).check(1.0, **{**ok, "state_age": 6 * T_R}).halt is Halt.STATE_STALE
    assert Watchdog(p, T_R).check(1.0, **{**ok, "state_age": 5 * T_R}) is None
    assert Watchdog(p, T_R).check(1.0, **{**ok, "lateness": 0.011}).halt is Halt.DEADLINE_MISSED
    w = Watchdog(p, T_R)
    assert w.check(1.0, **{**ok, "lateness": 0.001}) is None and w.check(1.002, **{**ok, "lateness": 0.001}) is None
    assert w.check(1.004, **ok) is None                     # a tick in time starts the count again
    for t in (1.006, 1.008):
        assert w.check(t, **{**ok, "lateness": 0.001}) is None
    trip = w.check(1.010, **{**ok, "lateness": 0.001})
    assert trip.halt is Halt.DEADLINE_MISSED and "3 commands in a row" in trip.detail
    assert w.check(2.0, **{**ok, "frame_age": 9.0}) is trip          # once
    assert trip.as_dict()["code"] == 14 and trip.as_dict()["status"] == "DEADLINE_MISSED"


# --- the triggers in a run: the oracle, the UR5e, a manual clock ---------------------------------

@pytest.fixture(scope="module")
def built_cfg():
    cfg = resolve_run_config(robot="ur5e", initial="large", index=3, duration=4.0)
    return cfg


class StopsAfter:
    """A frame source whose frames stop at ``t_end`` (s): the camera died."""

    def __init__(self, source, t_end: float) -> None:
        self.source, self.t_end, self.camera = source, t_end, source.camera

    def next_capture(self):
        t = self.source.next_capture()
        return t if t <= self.t_end else None

    def grab(self):
        return self.source.grab() if self.next_capture() is not None else None


class StaleAfter(RealtimeSimRobot):
    """A driver whose state stops updating at ``t_stale`` (s): its feedback froze."""

    t_stale = 1.0

    def read_state(self):
        state = super().read_state()
        if state.t >= self.t_stale:
            self._frozen = getattr(self, "_frozen", None) or state
            return self._frozen
        return state


class Stalls(RealtimeSimRobot):
    """A driver whose ``send_velocity`` takes ``work`` s from ``t_slow`` on (``once``: a single stall)."""

    t_slow, work, once = 1.0, 0.0, True

    def send_velocity(self, qd):
        super().send_velocity(qd)
        if self.clock.now() >= self.t_slow and not getattr(self, "_done", False):
            self.clock.advance(self.work)
            self._done = self.once


def run_with(cfg, driver_type=RealtimeSimRobot, source_wrap=lambda s: s, stop_at=None, **driver_attrs):
    built = build(RunSpec.from_config(cfg))
    clock = ManualClock()
    driver = driver_type(built.robot, built.spec.sim.T_R, clock)
    for k, v in driver_attrs.items():
        setattr(driver, k, v)
    source = source_wrap(LiveScene(built.world.camera, built.world.scene, driver, None))
    wd = Watchdog(WatchdogParams(), built.spec.sim.T_R)
    stop = None if stop_at is None else (lambda: clock.now() >= stop_at)
    rec = run_realtime(built.core, driver, InlineFeed(source, built.detector, clock), wd, built.robot.limits,
                       built.spec.sim.duration, built.spec.detector.latency, clock, stop=stop)
    return built, driver, rec


def assert_stopped_within_limits(built, driver, rec, halt):
    lim = built.robot.limits
    qd = rec.loop.qd_cmd
    assert rec.trip is not None and rec.trip.halt is halt, rec.trip
    assert rec.stop_reason == "watchdog" and driver.stopped
    assert rec.trip.t < built.spec.sim.duration - 0.5              # tripped well before the run's end
    k = rec.stop_from
    assert rec.woke[k] == rec.trip.t                           # the stop starts at the tick that tripped
    assert np.any(qd[k - 1] != 0.0), "the arm was moving when the watchdog tripped"
    assert np.all(qd[-1] == 0.0) and rec.stop_ticks == qd.shape[0] - k
    r = limit_ratios(qd, built.spec.sim.T_R, lim.velocity, lim.acceleration, lim.jerk)   # from rest to rest
    assert r.velocity <= LIM and r.acceleration <= LIM and r.jerk <= LIM, r.as_dict()
    assert np.all(driver.velocity == 0.0)


def test_frames_stop_brings_the_arm_to_rest(built_cfg):
    built, driver, rec = run_with(built_cfg, source_wrap=lambda s: StopsAfter(s, 1.0))
    assert_stopped_within_limits(built, driver, rec, Halt.FRAMES_STOPPED)
    assert 1.2 < rec.trip.t <= 1.2 + 2 * T_R + 1e-9                  # frame_timeout 0.2 s after the last frame


def test_stale_state_brings_the_arm_to_rest(built_cfg):
    built, driver, rec = run_with(built_cfg, StaleAfter)
    assert_stopped_within_limits(built, driver, rec, Halt.STATE_STALE)
    assert 1.0 + 4.5 * T_R < rec.trip.t <= 1.0 + 7 * T_R + 1e-9      # 5 periods old (to round-off)


def test_a_missed_deadline_brings_the_arm_to_rest(built_cfg):
    built, driver, rec = run_with(built_cfg, Stalls, work=0.03)           # one tick takes 30 ms
    assert_stopped_within_limits(built, driver, rec, Halt.DEADLINE_MISSED)
    assert "after its deadline" in rec.trip.detail


def test_deadlines_missed_in_a_row_bring_the_arm_to_rest(built_cfg):
    built, driver, rec = run_with(built_cfg, Stalls, work=1.2 * T_R, once=False)   # every tick overruns a little
    assert_stopped_within_limits(built, driver, rec, Halt.DEADLINE_MISSED)
    assert "in a row" in rec.trip.detail


def test_a_run_without_trouble_does_not_trip(built_cfg):
    built, driver, rec = run_with(built_cfg)
    assert rec.trip is None and rec.stop_reason is None
    assert rec.loop.t.shape[0] == round(4.0 / T_R) + 1 and np.all(rec.loop.qd_cmd[-1] == 0.0)


def test_a_signal_brings_the_arm_to_rest_the_same_way(built_cfg):
    built, driver, rec = run_with(built_cfg, stop_at=1.0)
    assert rec.trip is None and rec.stop_reason == "signal" and driver.stopped
    k, qd, lim = rec.stop_from, rec.loop.qd_cmd, built.robot.limits
    assert rec.loop.t[k] == pytest.approx(1.0) and np.any(qd[k - 1] != 0.0) and np.all(qd[-1] == 0.0)
    r = limit_ratios(qd, built.spec.sim.T_R, lim.velocity, lim.acceleration, lim.jerk)
    assert r.velocity <= LIM and r.acceleration <= LIM and r.jerk <= LIM, r.as_dict()
