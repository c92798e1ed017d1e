"""The small parts the planners rest on: the damped inverse, the goal window, the camera-speed checks."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ravs_joint.planning.diffik import DampedSolver, damped_pinv
from ravs_joint.planning.goals import GoalWindow
from ravs_joint.planning.position import camera_turn, turn_about
from ravs_joint.sim.run import resolve_config, run_servo


def _svd_reference(J: np.ndarray, epsilon: float, lambda_max: float) -> tuple[np.ndarray, float]:
    """The damped least-squares inverse written out from numpy's SVD."""
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    lam2 = lambda_max**2 * (1.0 - (s[-1] / epsilon) ** 2) if s[-1] < epsilon else 0.0
    return (Vt.T * (s / (s**2 + lam2))) @ U.T, float(s[-1])


@settings(max_examples=200, deadline=None)
@given(n=st.sampled_from([3, 5, 6, 7, 12]), seed=st.integers(0, 2**31), rank_drop=st.booleans(),
       scale=st.floats(1e-3, 10.0))
def test_the_damped_inverse_is_the_svd_formula(n, seed, rank_drop, scale):
    """Through the Gram matrix's eigen-decomposition, the same inverse and σ_min as through the SVD,
    for short, square and redundant chains, near and at singularities."""
    rng = np.random.default_rng(seed)
    J = rng.normal(size=(6, n)) * scale
    if rank_drop:
        J[:, -1] = J[:, 0] * (1.0 + 1e-9)
    pinv, sigma_min = _svd_reference(J, 0.02 * scale, 0.02 * scale)
    inv = damped_pinv(J, 0.02 * scale, 0.02 * scale)
    assert inv.pinv.shape == (n, 6)
    assert inv.sigma_min == pytest.approx(sigma_min, abs=1e-7 * scale)
    np.testing.assert_allclose(inv.pinv, pinv, atol=1e-8 * max(1.0, np.abs(pinv).max()))


@settings(max_examples=200, deadline=None)
@given(n=st.sampled_from([3, 5, 6, 7, 12]), seed=st.integers(0, 2**31), weak=st.floats(0.0, 3.0),
       weighted=st.booleans(), scale=st.floats(1e-3, 10.0))
def test_the_solver_applies_the_damped_inverse(n, seed, weak, weighted, scale):
    """``DampedSolver.solve(V)`` is ``damped_pinv(...).pinv @ V``, with the same σ_min and λ, on both
    sides of ε: a column scaled by ``weak`` puts σ_min anywhere from 0 to well above ε."""
    rng = np.random.default_rng(seed)
    J = rng.normal(size=(6, n)) * scale
    J[:, 0] *= weak * 0.02
    W = np.array([1.0, 1.0, 2.0, 0.5, 1.0, 1.0]) if weighted else None
    V = rng.normal(size=6)
    inv, dls = damped_pinv(J, 0.02 * scale, 0.02 * scale, W), DampedSolver(J, 0.02 * scale, 0.02 * scale, W)
    want = inv.pinv @ V
    np.testing.assert_allclose(dls.solve(V), want, atol=1e-9 * max(1.0, np.abs(want).max()))
    assert dls.sigma_min == pytest.approx(inv.sigma_min, rel=1e-9, abs=1e-12) and dls.damping == pytest.approx(inv.damping)


def test_the_damped_inverse_refuses_bad_input_in_one_line():
    with pytest.raises(ValueError, match=r"J must have shape \(6, n\), got \(5, 6\)"):
        damped_pinv(np.zeros((5, 6)), 0.02, 0.02)
    with pytest.raises(np.linalg.LinAlgError, match="not finite"):
        damped_pinv(np.full((6, 6), np.nan), 0.02, 0.02)
    with pytest.raises(np.linalg.LinAlgError, match="not finite"):
        DampedSolver(np.full((6, 7), np.inf), 0.02, 0.02)
    with pytest.raises(ValueError, match=r"V must have shape \(6,\), got \(3,\)"):
        DampedSolver(np.eye(6), 0.02, 0.02).solve(np.zeros(3))


@settings(max_examples=60, deadline=None)
@given(window=st.integers(1, 40), n=st.integers(1, 200), seed=st.integers(0, 2**31))
def test_the_goal_window_is_the_mean_and_spread_of_its_last_goals(window, n, seed):
    """Running sums give what numpy gives over the last ``window`` goals, however long the stream
    (goals far from the origin with micrometre noise: the cancellation a naive sum would suffer)."""
    rng = np.random.default_rng(seed)
    positions = np.array([0.4, -0.2, 0.6]) + rng.normal(0, 1e-3, size=3) + rng.normal(0, 5e-6, size=(n, 3))
    turns = 2.5 + rng.normal(0, 1e-4, size=n)
    goals = GoalWindow(window)
    for k in range(n):
        goals.append(positions[k], turns[k])
        last_p, last_t = positions[max(0, k + 1 - window):k + 1], turns[max(0, k + 1 - window):k + 1]
        mean_p, mean_t = goals.mean()
        spread_p, spread_t = goals.spread()
        assert len(goals) == len(last_t) and goals.last_turn == turns[k]
        np.testing.assert_allclose(mean_p, last_p.mean(axis=0), rtol=0, atol=1e-12)
        assert mean_t == pytest.approx(last_t.mean(), abs=1e-12)
        assert spread_p == pytest.approx(float(np.linalg.norm(last_p.std(axis=0))), abs=1e-9 * 5e-6 + 1e-12)
        assert spread_t == pytest.approx(float(last_t.std()), abs=1e-10)
        probe_p, probe_t = positions[0] + 1e-3, turns[0] - 0.01
        off_p, off_t = goals.offset(probe_p, probe_t)
        assert off_p == pytest.approx(float(np.linalg.norm(probe_p - last_p.mean(axis=0))), abs=1e-12)
        assert off_t == pytest.approx(abs(probe_t - last_t.mean()), abs=1e-12)


def test_an_empty_goal_window_says_so():
    with pytest.raises(ValueError, match="goal window must be >= 1"):
        GoalWindow(0)
    with pytest.raises(IndexError, match="empty"):
        GoalWindow(3).mean()


@given(angle=st.floats(-3.1, 3.1), tilt=st.floats(-0.3, 0.3))
def test_the_camera_turn_is_the_angle_about_the_reference_axis(angle, tilt):
    reference = turn_about(np.array([1.0, 0.0, 0.0]), np.pi)          # looking down
    n = reference[:, 2]
    tilted = turn_about(reference[:, 0], tilt) @ turn_about(n, angle) @ reference
    assert camera_turn(turn_about(n, angle) @ reference, reference) == pytest.approx(angle, abs=1e-12)
    assert abs(camera_turn(tilted, reference) - angle) < abs(tilt) + 1e-12   # a tilt changes it little


@pytest.mark.parametrize("robot,camera,v,initial,index", [
    ("lrmate200id7l", "aca2040", 0.05, "large", 2),   # a quintic that took over mid-acceleration: 1.012 before
    ("panda", "d435", 0.2, "large", 2),               # likewise: 1.013
    ("ur5e", "d435", 0.1, "large", 2),                # the camera turning fast: its linear speed grew 1.004
])
def test_joint_keeps_the_camera_speed_in_the_runs_that_broke_it(robot, camera, v, initial, index):
    from ravs_joint.experiments.speed import robot_caps, speed_overrides
    cfg = resolve_config(robot=robot, camera=camera, planner="joint", initial=initial, index=index, duration=1.5,
                         overrides=speed_overrides(v, "joint", robot_caps(robot, camera).limits()))
    s, _ = run_servo(cfg)
    tw = s["twist_limit_ratios"]
    assert tw["v"] <= 1.001 and tw["w"] <= 1.001, tw
