"""The position-aware joint planner (`--planner joint-position`): fast and within both limit sets."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from ravs_joint.planning import RATIO_TOLERANCE
from ravs_joint.sim.run import resolve_config, run_servo

LIMIT = 1.0 + RATIO_TOLERANCE


def _fast(v: float) -> list[str]:
    """The UR5e's Cartesian limits scaled from v_max as a user would set them."""
    return [f"robot.cartesian.v_max={v}", f"robot.cartesian.a_max={10 * v}", f"robot.cartesian.j_max={200 * v}",
            f"robot.cartesian.w_max={min(3.0, 10 * v)}", f"robot.cartesian.alpha_max={min(30.0, 100 * v)}",
            f"robot.cartesian.zeta_max={min(600.0, 2000 * v)}"]


def _run(initial: str, v: float = 0.3, duration: float = 4.0, extra=(), robot="ur5e"):
    cfg = resolve_config(robot=robot, planner="joint-position", initial=initial, duration=duration,
                         overrides=[*_fast(v), *extra])
    return run_servo(cfg)


def _time_to_cover(distance: float, v_max: float, a_max: float, j_max: float, dt: float = 1e-4) -> float:
    """The least time (s) to cover ``distance`` from rest within the limits, arriving at any speed:
    full jerk, then full acceleration, then full speed (integrated at ``dt``, which errs low)."""
    x = v = a = t = 0.0
    while x < distance:
        a = min(a_max, a + j_max * dt) if v < v_max else 0.0
        v = min(v_max, v + a * dt)
        x += v * dt
        t += dt
    return max(0.0, t - dt)


def _jerk_sign_changes(qd: np.ndarray, T_R: float, jerk_max: np.ndarray) -> np.ndarray:
    """Per joint: sign changes of the commanded jerk over the ticks where |jerk| > 5 % of its limit."""
    j = np.diff(qd, n=2, axis=0) / T_R**2
    out = []
    for i in range(qd.shape[1]):
        big = j[np.abs(j[:, i]) > 0.05 * jerk_max[i], i]
        out.append(int(np.sum(np.diff(np.sign(big)) != 0)))
    return np.array(out)


@pytest.mark.parametrize("initial", ["30,20,12", "-30,20,-12", "-30,-20,8", "30,-20,-8", "70,0,-25"])
def test_converges_fast_within_both_limit_sets_at_real_speeds(initial):
    s, res = _run(initial)
    fe = s["final_error"]
    assert s["converged"] and np.hypot(fe["dx_mm"], fe["dy_mm"]) <= 0.2 and abs(fe["dphi_deg"]) <= 0.1, fe
    assert max(s["limit_ratios"].values()) <= LIMIT and s["position_limit_ok"]
    tw = s["twist_limit_ratios"]
    assert tw["v"] <= 1.001 and tw["w"] <= 1.001, tw
    assert max(tw["a"], tw["j"], tw["alpha"], tw["zeta"]) <= 1.05, tw
    assert s["t_settle"] is not None and s["t_settle"] / s["t_bound"] <= 1.5, (s["t_settle"], s["t_bound"])


def test_smooth_and_at_rest_once_there():
    """No acceleration ripple at the detection rate, and after arriving the command is exactly zero
    although every detection carries 0.3 px of noise."""
    s, res = _run("large", duration=8.0)
    T_R = float(res.t[1] - res.t[0])
    from conftest import robot
    changes = _jerk_sign_changes(res.qd_cmd, T_R, robot("ur5e").limits.jerk)
    assert np.all(changes <= 10), changes
    tail = res.t >= res.t[-1] - 3.0
    assert np.all(res.qd_cmd[tail] == 0.0)


def test_latency_and_a_lagging_robot_do_not_make_it_overshoot():
    s, res = _run("large", extra=["detector.latency=0.05", "sim.lag_tau=0.02", "sim.dead_ticks=4"], duration=6.0)
    fe = s["final_error"]
    assert s["converged"] and np.hypot(fe["dx_mm"], fe["dy_mm"]) <= 0.2 and abs(fe["dphi_deg"]) <= 0.1, fe
    assert max(s["limit_ratios"].values()) <= LIMIT


def test_a_robot_given_only_by_urdf():
    from conftest import arm7_args
    cfg = resolve_config(**arm7_args(), planner="joint-position", initial="large", index=3, duration=5.0,
                         overrides=_fast(0.2))
    s, _ = run_servo(cfg)
    fe = s["final_error"]
    assert s["converged"] and np.hypot(fe["dx_mm"], fe["dy_mm"]) <= 0.2 and abs(fe["dphi_deg"]) <= 0.1, fe
    assert max(s["limit_ratios"].values()) <= LIMIT and s["position_limit_ok"]


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(robot_name=st.sampled_from(["ur5e", "panda", "xarm7", "lrmate200id7l", "ur10"]),
       dx=st.floats(-50, 50), dy=st.floats(-50, 50), dphi=st.floats(-25, 25),
       v=st.sampled_from([0.05, 0.1, 0.2, 0.3, 0.5]), latency=st.sampled_from([0.0, 0.008, 0.03]))
def test_both_limit_sets_hold_and_nothing_settles_before_the_cartesian_bound(robot_name, dx, dy, dphi, v, latency):
    """Random robots, initial errors, speeds and latencies: every joint ratio within 1 + 1e-6, the
    camera within its speed limits and 5 % of its acceleration and jerk limits, positions in
    range, and a run that settles does so no earlier than the time bound."""
    assume(np.hypot(dx, dy) > 3.0 or abs(dphi) > 3.0)      # a run that starts within 1 px and 1 deg has settled at 0
    camera = "aca2040" if robot_name == "lrmate200id7l" else "d435"
    cfg = resolve_config(robot=robot_name, camera=camera, planner="joint-position", initial=f"{dx},{dy},{dphi}",
                         duration=3.0, overrides=[*_fast(v), f"detector.latency={latency}"])
    s, _ = run_servo(cfg)
    assert max(s["limit_ratios"].values()) <= LIMIT and s["position_limit_ok"], s["limit_ratios"]
    tw = s["twist_limit_ratios"]
    assert tw["v"] <= 1.001 and tw["w"] <= 1.001 and max(tw["a"], tw["j"], tw["alpha"], tw["zeta"]) <= 1.05, tw
    if s["t_settle"] is not None:
        # no camera within its Cartesian limits gets the error into the settle band sooner: it
        # must cover the translation less the band (1 px, and 2 px more for ξ off the principal
        # point) and the rotation less 1 deg, from rest, however fast it arrives
        c, wd, f = cfg["robot"]["cartesian"], 0.25 if camera == "d435" else 0.40, 612.0 if camera == "d435" else 3478.0
        move = max(0.0, np.hypot(dx, dy) / 1e3 - 3.0 * wd / f)
        turn = max(0.0, np.radians(abs(dphi) - 1.0))
        lower = latency + max(_time_to_cover(move, c["v_max"], c["a_max"], c["j_max"]),
                              _time_to_cover(turn, c["w_max"], c["alpha_max"], c["zeta_max"]))
        assert s["t_settle"] >= lower - 1e-9, (s["t_settle"], lower)


def test_a_target_that_moved_is_followed_and_single_outliers_are_not():
    """The goal window averages one static target: after the object moves (20 px at 2.5 s) the
    window starts again from the new goals, so the arm follows at once instead of as the old
    goals age out of a 5-s window; goals of random boxes (20 %) never join it."""
    jumped = resolve_config(robot="ur5e", planner="joint-position", detector="oracle", initial="large", index=7,
                            duration=5.0, faults=["jump:2.5:20"])
    s, res = run_servo(jumped)
    assert s["converged"] and res.err[-1, 3] < 0.5, s["final_error"]
    assert np.all(res.err[res.t > 3.5, 3] < 1.0)                       # within 1 s of the move
    noisy = resolve_config(robot="ur5e", planner="joint-position", detector="oracle", initial="large", index=7,
                           duration=5.0, faults=["outlier:0.2"], overrides=["detector.gate.jump_margin_px=1e6",
                                                                            "detector.gate.size_ratio=1e6",
                                                                            "detector.gate.aspect_ratio=1e6",
                                                                            "detector.gate.track_size_ratio=1e6"])
    s, res = run_servo(noisy)
    assert s["converged"] and abs(s["final_error"]["dphi_deg"]) < 0.1 and res.err[-1, 3] < 0.5, s["final_error"]
