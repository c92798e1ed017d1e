"""SO-101 (5 DoF after locking the gripper): model, camera looking down at home, one closed-loop run."""

from __future__ import annotations

import numpy as np
import pytest

from ravs_joint.planning import RATIO_TOLERANCE, limit_ratios
from ravs_joint.sim.run import resolve_config, run_servo

from conftest import robot

LIMIT = 1.0 + RATIO_TOLERANCE


def test_so101_loads_with_five_dof_and_the_gripper_locked():
    r = robot("so101")
    assert r.nv == r.nq == 5
    assert r.joint_names == ("shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex", "wrist_roll")
    assert r.ee_frame == "gripper_frame_link"
    assert np.all(r.limits.velocity == 3.0) and np.all(r.limits.acceleration == 10.0) and np.all(r.limits.jerk == 200.0)
    clearance = np.minimum(r.home_angles - r.limits.lower, r.limits.upper - r.home_angles)
    assert clearance.min() > 0.3


def test_so101_camera_looks_straight_down_at_home():
    r = robot("so101")
    pose = r.camera_pose(r.home_q)
    z = pose.rotation[:, 2]
    assert z @ np.array([0.0, 0.0, 1.0]) == pytest.approx(-1.0, abs=1e-9)
    np.testing.assert_allclose(pose.translation, [0.165, 0.0, 0.13], atol=1e-6)
    # the optical axis is parallel to the wrist_roll axis: the twist direction the 5 joints lack
    # (tilt about the camera's y axis, the horizontal axis in the arm plane) is never needed
    U, s, _ = np.linalg.svd(r.camera_jacobian(r.home_q))
    assert abs(U[4, -1]) == pytest.approx(1.0, abs=1e-4)


def test_so101_large_error_joint_planner_converges_within_limits(tmp_path):
    cfg = resolve_config(robot="so101", camera="d435", task="dsub", detector="oracle", planner="joint",
                         initial="large", index=8, duration=6.0)
    s, _ = run_servo(cfg, tmp_path, robot=robot("so101"))
    assert s["converged"], s["final_error"]
    fe = s["final_error"]
    assert abs(fe["dx_mm"]) <= 0.1 and abs(fe["dy_mm"]) <= 0.1 and abs(fe["dphi_deg"]) <= 0.1
    z = np.load(tmp_path / "trajectory.npz", allow_pickle=False)
    rr = limit_ratios(z["qd_cmd"], float(z["T_R"]), z["qd_max"], z["qdd_max"], z["qddd_max"], z["q"], z["q_lo"], z["q_hi"])
    assert rr.velocity <= LIMIT and rr.acceleration <= LIMIT and rr.jerk <= LIMIT and rr.position_ok
    # forward kinematics alone: the camera kept its height and stayed looking down
    r = robot("so101")
    home, end = r.camera_pose(r.home_q), r.camera_pose(r.q_from_angles(z["q"][-1]))
    n = home.rotation[:, 2]
    assert abs(n @ (end.translation - home.translation)) < 2e-4
    assert end.rotation[:, 2] @ n == pytest.approx(1.0, abs=1e-6)
