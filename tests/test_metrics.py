"""How a run is judged: t_settle on hand-made error series, the time bound t_bound part by part
(latency, translation, rotation, each joint; the maximum), and both in the run.json of a real run."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ravs_joint.core import LoopTiming, RobotState, run_loop
from ravs_joint.core.protocols import Frame
from ravs_joint.servo.mapping import CartesianLimits
from ravs_joint.sim.metrics import PHI_TOL, PX_TOL, first_landing, first_time, min_time_rest_to_rest, settle_time, time_bound
from ravs_joint.sim.run import resolve_config, run_servo

T = np.arange(11) * 0.1          # s
ZERO = np.zeros(11)              # rad
CART = CartesianLimits(v_max=0.05, a_max=0.5, j_max=10.0, w_max=0.5, alpha_max=3.0, zeta_max=30.0)


# ----------------------------------------------------------------------------- t_settle
def test_settle_time_of_a_monotone_approach_is_the_first_entry():
    px = np.array([50, 30, 10, 4, 1.5, 1.0, 0.6, 0.3, 0.2, 0.1, 0.1])
    assert settle_time(T, px, ZERO) == pytest.approx(0.5) == first_time(T, px <= PX_TOL)


def test_a_run_that_flies_through_the_target_and_comes_back_settles_after_t_r():
    #             in at 0.3, out again (overshoot), back in at 0.7 for good
    px = np.array([40, 12, 3, 0.8, 0.2, 2.5, 1.8, 0.9, 0.5, 0.3, 0.2])
    t_r = first_time(T, px <= PX_TOL)
    t_settle = settle_time(T, px, ZERO)
    assert t_r == pytest.approx(0.3) and t_settle == pytest.approx(0.7) and t_settle > t_r


def test_settling_needs_the_pixel_and_the_orientation_error():
    px = np.full(11, 0.2)                                   # within 1 px throughout
    dphi = np.radians([10, 6, 3, 1.5, 0.5, -0.9, -1.2, -0.8, 0.3, 0.1, 0.0])   # a 1.2° overshoot at 0.6 s
    assert settle_time(T, px, dphi) == pytest.approx(0.7)
    assert settle_time(T, px, ZERO) == pytest.approx(0.0)  # within from the first sample
    assert settle_time(T, px, np.radians(np.full(11, 1.0))) == pytest.approx(0.0)  # the tolerance is inclusive
    assert PHI_TOL == pytest.approx(math.radians(1.0)) and PX_TOL == 1.0


def test_a_run_that_ends_outside_never_settled():
    px = np.array([40, 10, 0.5, 0.4, 0.3, 0.2, 0.2, 0.3, 0.6, 0.9, 1.2])  # leaves at the last sample
    assert settle_time(T, px, ZERO) is None
    assert settle_time(T, np.full(11, 5.0), ZERO) is None
    assert settle_time(T, np.full(11, 0.1), np.full(11, 0.1)) is None     # 5.7° off throughout
    assert settle_time(T[:0], ZERO[:0], ZERO[:0]) is None
    lost = np.array([40, 10, 0.5, np.nan, 0.3, 0.2, 0.2, 0.3, 0.2, 0.1, 0.1])   # NaN counts as outside
    assert settle_time(T, lost, ZERO) == pytest.approx(0.4)
    assert settle_time(T, np.array([40, 10, 3, 2, 2, 2, 2, 2, 2, 2, 0.5]), ZERO, px_tol=2.0) == pytest.approx(0.3)


# ----------------------------------------------------------------------------- the landing
class _Ticks:
    """A driver that only counts ticks: t = k · T_R."""

    def __init__(self, T_R: float) -> None:
        self.T_R, self.k = T_R, 0

    def read_state(self) -> RobotState:
        return RobotState(self.k * self.T_R, np.zeros(1), np.zeros(1))

    def send_velocity(self, qd) -> None:
        self.k += 1

    def stop(self) -> None:
        pass


class _OneFrame:
    camera = None

    def __init__(self) -> None:
        self.done = False

    def next_capture(self):
        return None if self.done else 0.0

    def grab(self) -> Frame:
        self.done = True
        return Frame(0.0, None, None)


class _Detector:
    needs_image = False

    def detect_frame(self, frame):
        return None

    def reset(self) -> None:
        pass


class _Core:
    """Records when detections land."""

    def __init__(self) -> None:
        self.landed: list[float] = []

    def start(self, q) -> None:
        pass

    def on_detection(self, t_capture, t_now, q, qd, obb) -> None:
        self.landed.append(t_now)

    def command(self, t, q, qd):
        return np.zeros(1)


@pytest.mark.parametrize("latency, T_R, expected", [(0.0, 0.002, 0.0), (0.008, 0.002, 0.008), (0.009, 0.002, 0.010),
                                                    (0.0071, 0.002, 0.008), (0.006, 0.002, 0.006),
                                                    (0.03, 0.008, 0.032), (0.001, 0.004, 0.004)])
def test_first_landing_is_the_first_tick_at_or_after_the_latency_as_the_loop_runs(latency, T_R, expected):
    """The first frame is captured at t = 0; its detection lands at the first tick ≥ latency, and
    ``run_loop`` hands it to the core exactly then."""
    assert first_landing(latency, T_R) == pytest.approx(expected, abs=1e-12)
    core = _Core()
    run_loop(core, _Ticks(T_R), _OneFrame(), _Detector(), LoopTiming(duration=0.05, latency=latency))
    assert core.landed == [pytest.approx(first_landing(latency, T_R), abs=1e-12)]


# ----------------------------------------------------------------------------- the bound
def test_rest_to_rest_time_is_the_jerk_limited_profile():
    # velocity and acceleration both reached: d / v + v / a + a / j
    assert min_time_rest_to_rest(0.07, 0.05, 0.5, 10.0) == pytest.approx(0.07 / 0.05 + 0.05 / 0.5 + 0.5 / 10.0, abs=1e-6)
    # jerk only (short move): d = 2 j (T/4)^3 ... T = 4 (d / (2 j))^(1/3)
    assert min_time_rest_to_rest(1e-5, 1.0, 10.0, 10.0) == pytest.approx(4 * (1e-5 / 20.0) ** (1 / 3), rel=1e-6)
    assert min_time_rest_to_rest(0.0, 0.05, 0.5, 10.0) == 0.0


def test_time_bound_parts_and_their_maximum():
    dq = [0.3, -0.05, 0.0]
    v, a, j = [1.0, 2.0, 3.0], [5.0, 5.0, 5.0], [50.0, 60.0, 70.0]
    names = ["j1", "j2", "j3"]
    t_bound, parts = time_bound(0.008, 0.07, -math.radians(10), CART, dq, v, a, j, names)
    assert parts["latency"] == 0.008
    assert parts["translation"] == pytest.approx(min_time_rest_to_rest(0.07, 0.05, 0.5, 10.0))
    assert parts["rotation"] == pytest.approx(min_time_rest_to_rest(math.radians(10), 0.5, 3.0, 30.0))  # the sign is ignored
    assert parts["joints"] == pytest.approx([min_time_rest_to_rest(0.3, 1.0, 5.0, 50.0),
                                             min_time_rest_to_rest(0.05, 2.0, 5.0, 60.0), 0.0])
    assert parts["limiting"] == "translation" and t_bound == pytest.approx(0.008 + parts["translation"])
    assert json.loads(json.dumps(parts)) == parts                                   # run.json-ready

    # the rotation limits: a large turn at a slow w_max
    slow = CartesianLimits(0.05, 0.5, 10.0, 0.05, 3.0, 30.0)
    t_rot, p_rot = time_bound(0.008, 0.07, math.radians(30), slow, dq, v, a, j, names)
    assert p_rot["limiting"] == "rotation" and t_rot == pytest.approx(0.008 + p_rot["rotation"])
    assert p_rot["rotation"] > p_rot["translation"] > max(p_rot["joints"])

    # a joint: a slow joint that must turn far
    t_j, p_j = time_bound(0.004, 0.07, 0.1, CART, [0.3, -2.0, 0.0], [1.0, 0.2, 3.0], a, j, names)
    assert p_j["limiting"] == "joint j2" and p_j["joints"][1] > 10.0
    assert t_j == pytest.approx(0.004 + p_j["joints"][1]) == pytest.approx(0.004 + max(
        p_j["translation"], p_j["rotation"], *p_j["joints"]))

    # nothing to do: the landing alone
    t_0, p_0 = time_bound(0.01, 0.0, 0.0, CART, [0.0, 0.0], [1.0, 1.0], [5.0, 5.0], [50.0, 50.0], ["a", "b"])
    assert t_0 == 0.01 and p_0["limiting"] == "latency" and p_0["joints"] == [0.0, 0.0]


# ----------------------------------------------------------------------------- a real run
def test_run_json_has_t_settle_and_consistent_bound_parts(tmp_path):
    cfg = resolve_config(robot="ur5e", duration=6, initial="large", index=3, planner="joint", detector="oracle")
    summary, res = run_servo(cfg, out=tmp_path)
    doc = json.loads((tmp_path / "run.json").read_text())
    assert doc["t_settle"] == summary["t_settle"] and doc["t_bound_parts"] == summary["t_bound_parts"]
    assert doc["t_r"] is not None and doc["t_settle"] is not None and doc["t_settle"] >= doc["t_r"]
    assert doc["t_settle"] >= doc["t_phi"]
    assert doc["t_settle"] == settle_time(res.t, res.err[:, 3], res.err[:, 2])
    parts = doc["t_bound_parts"]
    assert set(parts) == {"latency", "translation", "rotation", "joints", "limiting"}
    assert parts["latency"] == pytest.approx(first_landing(cfg["detector"]["latency"], doc["sim"]["T_R"]))
    ini = cfg["initial"]
    assert parts["translation"] == pytest.approx(min_time_rest_to_rest(
        math.hypot(ini["dx_mm"], ini["dy_mm"]) / 1e3, *(cfg["robot"]["cartesian"][k] for k in ("v_max", "a_max", "j_max"))),
        abs=1e-6)
    assert parts["rotation"] == pytest.approx(min_time_rest_to_rest(
        math.radians(abs(ini["dphi_deg"])), *(cfg["robot"]["cartesian"][k] for k in ("w_max", "alpha_max", "zeta_max"))),
        abs=1e-6)
    z = np.load(tmp_path / "trajectory.npz", allow_pickle=False)
    assert len(parts["joints"]) == z["q"].shape[1] == 6
    for i, tj in enumerate(parts["joints"]):
        assert tj == pytest.approx(min_time_rest_to_rest(abs(z["q"][-1, i] - z["q"][0, i]), z["qd_max"][i], z["qdd_max"][i],
                                                         z["qddd_max"][i]))
    longest = max(parts["translation"], parts["rotation"], *parts["joints"])
    assert doc["t_bound"] == pytest.approx(parts["latency"] + longest)
    assert parts["limiting"] == "translation"              # 70 mm at 0.05 m/s: 1.55 s, the joints well below
    assert doc["t_bound_phi"] == pytest.approx(parts["latency"] + parts["rotation"])
