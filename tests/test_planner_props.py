"""Property tests of the limit guard and the joint planner: whatever the targets, no limit breaks.

Limits are measured as a robot controller sees them, on the commanded signal: finite differences of the
velocities sent every T_R, and the commanded positions.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ravs_joint.camera import Camera
from ravs_joint.core import ImageTarget, LoopTiming, ServoCore, run_loop
from ravs_joint.perception.obb import OBB
from ravs_joint.planning import (RATIO_TOLERANCE, PlannerSpec, ReplanInput, ServoFrontEnd, ServoParams, Status,
                                 limit_ratios, make_planner)
from ravs_joint.planning.guard import LimitGuard
from ravs_joint.planning.segments import RestSegment
from ravs_joint.robot import JointLimits
from ravs_joint.servo.mapping import CartesianLimits

from conftest import ROBOTS, IntegratingArm, ScriptedFrames, TruthDetector, drive_guard, robot

LIMIT = 1.0 + RATIO_TOLERANCE


def _sequence(draw, n_frames: int, dim: int, scale: float) -> list[np.ndarray]:
    """Targets with jumps, sign flips, zeros and long runs of the same value."""
    out: list[np.ndarray] = []
    prev = np.zeros(dim)
    while len(out) < n_frames:
        kind = draw(st.sampled_from(["jump", "flip", "zero", "run", "tiny"]))
        if kind == "jump":
            prev = np.array(draw(st.lists(st.floats(-scale, scale), min_size=dim, max_size=dim)))
            out.append(prev)
        elif kind == "flip":
            prev = -prev
            out.append(prev)
        elif kind == "zero":
            prev = np.zeros(dim)
            out.append(prev)
        elif kind == "tiny":
            prev = prev + np.array(draw(st.lists(st.floats(-1e-3, 1e-3), min_size=dim, max_size=dim))) * scale
            out.append(prev)
        else:
            out.extend([prev] * draw(st.integers(5, 60)))
    return out[:n_frames]


def _check(qd: np.ndarray, q: np.ndarray, lim: JointLimits, T_R: float) -> None:
    assert np.all(np.isfinite(qd)), "NaN or inf in the commanded velocities"
    r = limit_ratios(qd, T_R, lim.velocity, lim.acceleration, lim.jerk, q, lim.lower, lim.upper)
    assert r.velocity <= LIMIT, f"velocity ratio {r.velocity}"
    assert r.acceleration <= LIMIT, f"acceleration ratio {r.acceleration}"
    assert r.jerk <= LIMIT, f"jerk ratio {r.jerk}"
    assert r.position_ok, "a commanded position left its range"


@st.composite
def guard_case(draw):
    n = draw(st.integers(1, 7))
    vel = np.array(draw(st.lists(st.floats(0.1, 20.0), min_size=n, max_size=n)))
    acc = np.array(draw(st.lists(st.floats(0.5, 50.0), min_size=n, max_size=n)))
    # very uneven jerk/acceleration ratios across joints (1/s) stress Ruckig's synchronization
    jerk = acc * np.array(draw(st.lists(st.floats(0.3, 2000.0), min_size=n, max_size=n)))
    cont = np.array(draw(st.lists(st.booleans(), min_size=n, max_size=n)))
    half = np.array(draw(st.lists(st.floats(0.2, 3.0), min_size=n, max_size=n)))
    # anywhere in range, the margins included
    start = np.array(draw(st.lists(st.floats(-1.0, 1.0), min_size=n, max_size=n))) * half
    lo = np.where(cont, -np.inf, -half)
    hi = np.where(cont, np.inf, half)
    lim = JointLimits(tuple(f"j{i}" for i in range(n)), vel, acc, jerk, lo, hi, cont)
    T_R = draw(st.sampled_from([0.001, 0.002, 0.004, 0.008]))
    fps = draw(st.sampled_from([15.0, 30.0, 60.0, 90.0]))
    frames = draw(st.integers(20, 160))
    targets = _sequence(draw, frames, n, float(np.max(vel)) * draw(st.sampled_from([0.05, 1.0, 10.0])))
    margin = draw(st.sampled_from([0.0, 0.005, 0.02]))
    return lim, T_R, 1.0 / fps, start, targets, margin


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(case=guard_case())
def test_guard_never_breaks_a_limit(case):
    lim, T_R, T_D, start, targets, margin = case
    qd, q, _ = drive_guard(LimitGuard(lim, T_R, T_D, position_margin=margin), start, targets, T_R, T_D)
    _check(qd, q, lim, T_R)


def _boxes(draw, camera: Camera, n: int) -> list:
    """Detections as the core gets them: boxes anywhere in the image at any angle, with jumps,
    sign flips, long runs of the same box, tiny moves and lost frames (None)."""
    out = []
    for d in _sequence(draw, n, 3, 1.0):
        if draw(st.integers(0, 19)) == 0:
            out.append(None)
            continue
        d = np.clip(d, -1.0, 1.0)
        out.append(OBB.make(camera.cx + 0.45 * camera.width * d[0], camera.cy + 0.45 * camera.height * d[1], 60.0, 25.0,
                            0.5 * np.pi * d[2]))
    return out


def _servo(r, cart, T_R, camera, boxes):
    """The servo core with the joint planner on ``r`` through the scripted ``boxes``: its re-plans,
    the commanded velocities (K, nv), the arm's angles (K, nv) and the camera twists of the
    commands at each tick's q (K, 6)."""
    core = ServoCore(make_planner(PlannerSpec(), r, cart, T_R, camera.T_D), ServoFrontEnd(ServoParams()),
                     ImageTarget((camera.cx, camera.cy)))
    arm = IntegratingArm(r, T_R)
    angles, twists = [], []

    def tick(state, qd):
        angles.append(arm.angles.copy())
        twists.append(r.camera_jacobian(state.q) @ qd)     # the camera twist of the command, at the tick's q

    out = run_loop(core, arm, ScriptedFrames(camera, boxes), TruthDetector(), LoopTiming(len(boxes) * camera.T_D),
                   on_tick=tick)
    return core.replans, out.qd_cmd, np.array(angles), np.array(twists)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(data=st.data())
def test_joint_planner_never_breaks_a_limit_on_random_robots_and_detections(data):
    """The servo core with the joint planner, driven by random detection sequences on random
    robots with random (often very low) limits: the commanded signal stays within every limit."""
    base = robot(data.draw(st.sampled_from(ROBOTS), label="robot"))
    r = copy.copy(base)
    n = r.nv
    f = lambda lo, hi: np.array(data.draw(st.lists(st.floats(lo, hi), min_size=n, max_size=n)))
    r.limits = JointLimits(base.limits.names, base.limits.velocity * f(0.02, 1.0), base.limits.acceleration * f(0.01, 1.0),
                           base.limits.jerk * f(0.01, 1.0), base.limits.lower, base.limits.upper, base.limits.continuous)
    s = data.draw(st.sampled_from([0.1, 1.0, 20.0]), label="cartesian scale")
    cart = CartesianLimits(0.05 * s, 0.5 * s, 10 * s, 0.5 * s, 3 * s, 30 * s)
    T_R = 0.002
    camera = Camera(640, 480, 615.0, 615.0, 320.0, 240.0, data.draw(st.sampled_from([30.0, 60.0])))
    boxes = _boxes(data.draw, camera, data.draw(st.integers(30, 120)))
    replans, qd, angles, tw = _servo(r, cart, T_R, camera, boxes)
    assert replans == len(boxes)
    _check(qd, angles, r.limits, T_R)
    # the camera's speed limits hold too, for any jumps of the detections
    assert np.linalg.norm(tw[:, :3], axis=1).max() <= 1.001 * cart.v_max
    assert np.linalg.norm(tw[:, 3:], axis=1).max() <= 1.001 * cart.w_max


def test_arm_brakes_before_a_position_limit():
    """Targets that push one joint into a limit for seconds: it stops short, within every limit."""
    base = robot("ur5e")
    r = copy.copy(base)
    lim = base.limits
    lo, hi = lim.lower.copy(), lim.upper.copy()
    hi[0] = r.home_angles[0] + 0.05                                   # shoulder_pan limit 0.05 rad away
    r.limits = JointLimits(lim.names, lim.velocity, lim.acceleration, lim.jerk, lo, hi, lim.continuous)
    T_R, T_D = 0.002, 1 / 60
    target = np.zeros(6)
    target[0] = 2.0                                                   # rad/s toward the limit
    qd, q, seen = drive_guard(LimitGuard(r.limits, T_R, T_D, position_margin=0.01), r.home_angles, [target], T_R, T_D,
                              seconds=3.0)
    _check(qd, q, r.limits, T_R)
    final = q[-1] + qd[-1] * T_R
    assert Status.JOINT_LIMIT in seen
    assert hi[0] - 0.03 < final[0] <= hi[0] - 0.01 + 1e-6             # it got close, kept the margin
    assert abs(qd[-1][0]) < 1e-9                                      # and stopped


def test_quintic_is_used_when_it_fits_and_ruckig_replaces_it_when_not():
    lim = JointLimits(("a",), np.array([1.0]), np.array([10.0]), np.array([100.0]), np.array([-np.inf]),
                      np.array([np.inf]), np.array([True]))
    guard = LimitGuard(lim, 0.002, 1 / 60)
    small = guard.plan(np.zeros(1), RestSegment(1), 0.0, np.array([1e-3]))
    assert Status.FALLBACK_RUCKIG not in small.statuses
    big = guard.plan(np.zeros(1), RestSegment(1), 0.0, np.array([0.9]))
    assert Status.FALLBACK_RUCKIG in big.statuses
    scaled = guard.plan(np.zeros(1), RestSegment(1), 0.0, np.array([5.0]))
    assert Status.VELOCITY_SCALED in scaled.statuses
    assert scaled.target[0] == pytest.approx(1.0, rel=1e-6)


def test_near_a_singularity_the_joint_planner_damps_and_slows():
    r = robot("ur5e")
    planner = make_planner(PlannerSpec(), r, CartesianLimits(0.05, 0.5, 10, 0.5, 3, 30), 0.002, 1 / 60)
    q = r.home_q.copy()
    planner.start(q)
    regular, st_regular, _ = planner.joint_targets(q, np.array([1.0, 0.0]), 0.0)
    q_sing = q.copy()
    q_sing[4] = 1e-4                                                  # wrist_2 at 0: wrist singularity
    target, statuses, details = planner.joint_targets(q_sing, np.array([1.0, 0.0]), 0.0)
    assert Status.SINGULARITY not in st_regular and Status.SINGULARITY in statuses
    assert np.all(np.isfinite(target)) and np.max(np.abs(target)) < 3.0
    assert "sigma_min" in details[Status.SINGULARITY]
    res = planner.replan(ReplanInput(0.0, q_sing, np.zeros(6), np.array([1.0, 0.0]), 0.0))
    assert Status.SINGULARITY in res.statuses


def test_a_joint_inside_its_margin_may_leave_it_but_not_go_deeper():
    lim = JointLimits(("a", "b"), np.array([3.14, 3.14]), np.array([10.0, 10.0]), np.array([100.0, 100.0]),
                      np.array([-1.0, -1.0]), np.array([1.0, 1.0]), np.zeros(2, bool))
    guard = LimitGuard(lim, 0.002, 1 / 60, position_margin=0.02)
    start = np.array([0.99, 0.0])                                   # 0.01 from the limit: inside the margin
    away = guard.plan(start, RestSegment(2), 0.0, np.array([-0.5, 0.5]))
    assert Status.JOINT_LIMIT not in away.statuses and away.segment.velocity(0.1)[0] < -0.1
    deeper = guard.plan(start, RestSegment(2), 0.0, np.array([0.5, 0.5]))
    assert Status.JOINT_LIMIT in deeper.statuses and np.all(np.abs(deeper.target) < 1e-12)


def test_joint_planner_keeps_the_camera_within_v_max_when_the_target_turns_under_way():
    """The case a random draw found: UR5e at its own limits, 30 fps, 17 lost frames, one box
    200 px right of the centre at -63.8°, five at +31.4°, then lost again. The camera speeds up
    toward v_max while the box turns; at the re-plan of 0.768 s the acceleration under way left
    every new target over v_max (1.0107 v_max at 0.79 s), until the planner held the previous
    target one period more."""
    r = robot("ur5e")
    cart = CartesianLimits(0.05, 0.5, 10.0, 0.5, 3.0, 30.0)
    T_R = 0.002
    camera = Camera(640, 480, 615.0, 615.0, 320.0, 240.0, 30.0)

    def box(d0, d2):
        return OBB.make(camera.cx + 0.45 * camera.width * d0, camera.cy, 60.0, 25.0, 0.5 * np.pi * d2)
    boxes = [None] * 17 + [box(0.696809056950348, -0.7086639084255464)] + [box(0.7217903092183415, 0.3484639615163847)] * 5
    boxes += [None] * 7
    _, qd, angles, tw = _servo(r, cart, T_R, camera, boxes)
    _check(qd, angles, r.limits, T_R)          # the joint limits hold
    assert np.linalg.norm(tw[:, 3:], axis=1).max() <= 1.001 * cart.w_max
    assert np.linalg.norm(tw[:, :3], axis=1).max() <= 1.001 * cart.v_max
