"""bench speed: the scaled limits, the joint limits' caps, a tiny sweep end to end and its resumption."""

from __future__ import annotations

import numpy as np
import pytest

from ravs_joint.cli import main
from ravs_joint.errors import ConfigError
from ravs_joint.experiments import bench, speed
from ravs_joint.experiments.speed import (COLUMNS, read_speed_results, robot_caps, scaled_limits, speed_jobs,
                                          speed_overrides, v_tag)
from ravs_joint.planning.diffik import damped_pinv
from ravs_joint.robot import RobotModel
from ravs_joint.sim.resolve import resolve_config

UR5E_JOINTS = {"shoulder_pan_joint": 10, "shoulder_lift_joint": 10, "elbow_joint": 10, "wrist_1_joint": 15,
               "wrist_2_joint": 15, "wrist_3_joint": 15}     # their acceleration limits (rad/s², jerk 10x)


def test_limits_scale_with_v_and_saturate():
    assert scaled_limits(0.3) == {"v_max": 0.3, "a_max": 3.0, "j_max": 60.0, "w_max": 3.0, "alpha_max": 30.0,
                                  "zeta_max": 600.0}
    assert scaled_limits(0.05) == {"v_max": 0.05, "a_max": 0.5, "j_max": 10.0, "w_max": 0.5, "alpha_max": 5.0,
                                   "zeta_max": 100.0}
    assert scaled_limits(0.5)["w_max"] == 3.0 and scaled_limits(0.5)["zeta_max"] == 600.0     # saturated
    caps = dict.fromkeys(scaled_limits(1.0), 2.0)
    assert scaled_limits(0.3, caps) == {"v_max": 0.3, "a_max": 2.0, "j_max": 2.0, "w_max": 2.0, "alpha_max": 2.0,
                                        "zeta_max": 2.0}
    # joint and cartesian follow the auto vicinities; the others do not use them
    assert "servo.U_r=auto" in speed_overrides(0.2, "joint", None) and "servo.U_phi=auto" in speed_overrides(0.2, "cartesian", None)
    assert not any("servo" in s for s in speed_overrides(0.2, "joint-position", None))
    assert v_tag(0.3) == "0.30" and v_tag(0.05) == "0.05" and v_tag(0.025) == "0.025"
    with pytest.raises(ConfigError, match="--v"):
        speed.check_speeds([0.1, -0.2])


def test_a_low_joint_velocity_limit_caps_v_max():
    slow = tuple(f"robot.joints.{j}={{velocity: 0.2, acceleration: {a}, jerk: {10 * a}}}"     # 0.2 rad/s, every joint
                 for j, a in UR5E_JOINTS.items())
    fast, capped = robot_caps("ur5e", "d435"), robot_caps("ur5e", "d435", slow)
    assert min(fast.v) > 1.0 and min(capped.v) == pytest.approx(min(fast.v) * 0.2 / np.pi, rel=1e-3)
    assert capped.a == fast.a and capped.j == fast.j      # the acceleration and jerk limits are unchanged
    # at the cap, the joint that limits it is at its velocity limit (rounded down: just below)
    cfg = resolve_config(robot="ur5e", overrides=slow)
    robot = RobotModel.from_config(cfg["robot"])
    pinv = damped_pinv(robot.camera_jacobian(robot.home_q), 0.02, 0.02).pinv
    for axis, cap in zip((0, 1), capped.v):
        use = np.max(np.abs(cap * pinv[:, axis]) / robot.limits.velocity)
        assert 0.999 < use <= 1.0
    # a sweep at 0.3 m/s on that robot runs at the cap
    (v, job), = speed_jobs([0.3], {"ur5e": "d435"}, ["joint"], {"ur5e": capped}, indices=[2], overrides=slow)[:1]
    c = job.config()
    assert v == 0.3 and job.system == "ur5e_v0.30" and c["robot"]["cartesian"]["v_max"] == min(capped.v) < 0.3
    assert c["servo"]["U_r"] == "auto" and c["robot"]["joints"]["elbow_joint"]["velocity"] == 0.2


def test_cli_bench_speed_tiny_sweep_and_resume(tmp_path, monkeypatch):
    out = tmp_path / "speed"
    argv = ["bench", "speed", "--robots", "ur5e", "--v", "0.1,0.3", "--planners", "joint,joint-position",
            "--indices", "7", "--duration", "2", "--jobs", "1", "--quiet", "--out", str(out)]
    assert main(argv) == 0
    text = (out / "results.csv").read_text()
    assert text.splitlines()[0].split(",") == list(COLUMNS) and COLUMNS[:len(bench.COLUMNS)] == bench.COLUMNS
    rows = read_speed_results(out / "results.csv")
    assert len(rows) == 8 and {r["v_max"] for r in rows} == {0.1, 0.3} and {r["initial"] for r in rows} == {"small", "large"}
    assert all(r["run_dir"].startswith(f"runs/ur5e_v{v_tag(r['v_max'])}/") for r in rows)
    assert all(r["v_max_used"] == r["v_max"] and r["twist_zeta"] > 0 for r in rows)
    jp = [r for r in rows if r["planner"] == "joint-position"]
    assert all(r["converged"] and r["ratio_j"] <= 1 + 1e-6 and r["twist_v"] <= 1 + 1e-6 for r in jp)
    report = (out / "report.md").read_text()
    assert "| `joint-position` | 0.3 | 2/2 |" in report and "caps" in report and "j_max" in report
    assert (out / "plots" / "speed_ur5e.png").is_file() and "](plots/speed_ur5e.png)" in report
    # resumed: nothing runs again, the same results.csv
    calls = []
    monkeypatch.setattr(bench, "run_job", lambda job, root: calls.append(job))
    assert main(argv) == 0
    assert calls == [] and (out / "results.csv").read_text() == text
    assert main([*argv[:-2], "--v", "0", "--out", str(out)]) == 2
    assert main([*argv[:-2], "--planners", "warp", "--out", str(out)]) == 2
