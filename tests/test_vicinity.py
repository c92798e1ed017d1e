"""`servo.U_r: auto` and `servo.U_phi: auto`: the paper's law made stable at a robot's real limits."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ravs_joint.planning import RATIO_TOLERANCE
from ravs_joint.servo.vicinity import LoopDelay, auto_vicinity_px, auto_vicinity_rad, loop_rate
from ravs_joint.sim.run import resolve_config, run_servo


def test_the_loop_rate_is_the_tightest_of_delay_acceleration_and_jerk():
    d = LoopDelay(latency=0.008, T_D=1 / 60, N=5)
    assert d.tau == pytest.approx(0.008 + 2 / 60 + 1 / 60)
    assert loop_rate(0.05, 0.5, 10.0, d) == pytest.approx(1 / (math.e * d.tau))      # slow: the delay binds
    assert loop_rate(0.5, 1.0, 1000.0, d) == pytest.approx(2.0)                       # a_max / v_max
    assert loop_rate(0.5, 100.0, 2.0, d) == pytest.approx(2.0)                        # sqrt(j_max / v_max)
    # U_r = v_max f / (Z k): twice the speed, twice the vicinity where the delay binds
    assert auto_vicinity_px(0.1, 10, 1e4, 600, 0.25, d) == pytest.approx(2 * auto_vicinity_px(0.05, 10, 1e4, 600, 0.25, d))
    assert auto_vicinity_rad(0.5, 3.0, 30.0, d) == pytest.approx(0.5 / loop_rate(0.5, 3.0, 30.0, d))


@pytest.mark.parametrize("v", [0.3, 0.5])
@pytest.mark.parametrize("initial,index", [("small", 2), ("large", 7)])
def test_joint_with_auto_vicinities_converges_at_speeds_where_the_fixed_ones_oscillate(tmp_path, v, initial, index):
    """The case that failed: UR5e, oracle, v_max 0.3 and 0.5 m/s (a_max 10 v, j_max 200 v)."""
    over = [f"robot.cartesian.v_max={v}", f"robot.cartesian.a_max={10 * v}", f"robot.cartesian.j_max={200 * v}"]
    cfg = resolve_config(robot="ur5e", planner="joint", initial=initial, index=index, duration=6.0,
                         overrides=[*over, "servo.U_r=auto", "servo.U_phi=auto"])
    s, _ = run_servo(cfg, tmp_path)
    fe = s["final_error"]
    assert s["converged"] and np.hypot(fe["dx_mm"], fe["dy_mm"]) <= 0.2 and abs(fe["dphi_deg"]) <= 0.1, fe
    assert max(s["limit_ratios"].values()) <= 1.0 + RATIO_TOLERANCE
    assert s["twist_limit_ratios"]["v"] <= 1.001, s["twist_limit_ratios"]
    doc = json.loads((tmp_path / "run.json").read_text())
    assert doc["servo"]["U_r"] > 30.0 and doc["servo"]["U_phi"] < 0.1745   # run.json records the vicinities chosen


def test_fixed_vicinities_still_oscillate_there():
    """Why auto exists (and is the default): with a fixed 30 px the same run does not converge."""
    v = 0.3
    cfg = resolve_config(robot="ur5e", planner="joint", initial="large", index=7, duration=6.0,
                         overrides=[f"robot.cartesian.v_max={v}", f"robot.cartesian.a_max={10 * v}",
                                    f"robot.cartesian.j_max={200 * v}", "servo.U_r=30", "servo.U_phi=0.1745"])
    s, _ = run_servo(cfg)
    assert not s["converged"]


def test_auto_is_the_default_and_the_paper_configuration_keeps_fixed_vicinities():
    from ravs_joint.experiments.bench import load_bench_config
    cfg = resolve_config(robot="ur5e", planner="joint")
    assert cfg["servo"]["U_r"] == "auto" and cfg["servo"]["U_phi"] == "auto"
    for system in load_bench_config("paper")["systems"].values():
        assert isinstance(system["set"]["servo.U_r"], float) and system["set"]["servo.U_phi"] == 0.1745
