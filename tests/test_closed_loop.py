"""Closed loop with the oracle detector: convergence, precision, limits recomputed from trajectory.npz."""

from __future__ import annotations

import json

import yaml

import numpy as np
import pytest

from ravs_joint.camera import Camera
from ravs_joint.planning import RATIO_TOLERANCE, limit_ratios
from ravs_joint.robot import RobotModel
from ravs_joint.servo.task import TaskSpec
from ravs_joint.sim.run import resolve_config, run_servo

from conftest import ROBOTS, arm7_args, robot

LIMIT = 1.0 + RATIO_TOLERANCE


def ratios_from_npz(path):
    """Limit ratios recomputed from the written trajectory, never read from run.json."""
    z = np.load(path, allow_pickle=False)
    r = limit_ratios(z["qd_cmd"], float(z["T_R"]), z["qd_max"], z["qdd_max"], z["qddd_max"], z["q"], z["q_lo"], z["q_hi"])
    return r, z


def run(tmp_path, name="run", rob=None, **kw):
    cfg = resolve_config(**kw)
    out = tmp_path / name
    summary, res = run_servo(cfg, out, robot=rob)
    return summary, out, cfg


def camera_moved_by_initial_error(cfg, out):
    """A converged run moved the camera, from home, by the initial error and kept height and tilt:
    checked with forward kinematics alone on the recorded joint positions. What moved by exactly
    (dx, dy) is the table point imaged at the target pixel ξ (ξ need not be the principal point)."""
    r = RobotModel.from_config(cfg["robot"])
    cam = Camera.from_config(cfg["camera"])
    z = np.load(out / "trajectory.npz", allow_pickle=False)
    home = r.camera_pose(r.home_q)
    end = r.camera_pose(r.q_from_angles(z["q"][-1]))
    xi = np.array(cfg["task"]["target_px"] or [cam.width / 2, cam.height / 2], float)
    n = home.rotation[:, 2]
    wd = TaskSpec.from_config(cfg["task"]).distance(cam.name)

    def hit(pose):
        ray = pose.rotation @ cam.ray(xi)
        return pose.translation + ray * ((home.translation + wd * n - pose.translation) @ n / (ray @ n))

    delta = home.rotation.T @ (hit(end) - hit(home)) * 1000.0
    height = float(n @ (end.translation - home.translation)) * 1000.0
    yaw = np.degrees(np.arctan2(home.rotation[:, 1] @ end.rotation[:, 0], home.rotation[:, 0] @ end.rotation[:, 0]))
    return delta[:2], height, yaw, cfg["initial"]


@pytest.mark.parametrize("dx, dy, dphi", [(30, 20, 12), (-30, 20, -12), (-30, -20, 8), (30, -20, -8)])
def test_converges_from_all_four_quadrants_and_both_rotation_signs(tmp_path, dx, dy, dphi):
    summary, out, cfg = run(tmp_path, robot="ur5e", initial=f"{dx},{dy},{dphi}", duration=8.0)
    assert summary["converged"]
    fe = summary["final_error"]
    assert abs(fe["dx_mm"]) < 0.2 and abs(fe["dy_mm"]) < 0.2 and abs(fe["dphi_deg"]) < 0.1
    delta, height, yaw, ini = camera_moved_by_initial_error(cfg, out)
    np.testing.assert_allclose(delta, [dx, dy], atol=0.2)           # moved toward the object (mm)
    assert abs(height) < 0.2                                        # height held (mm)
    assert yaw == pytest.approx(dphi, abs=0.1)                      # turned by the initial rotation (deg)
    r, _ = ratios_from_npz(out / "trajectory.npz")
    assert r.ok


def _grid(tmp_path, robot_name, camera):
    rows = []
    for initial in ("small", "large"):
        for i in range(11):
            s, out, _ = run(tmp_path, f"{initial}{i}", rob=robot(robot_name), robot=robot_name, camera=camera,
                            initial=initial, index=i)
            r, _ = ratios_from_npz(out / "trajectory.npz")
            rows.append((initial, s, r))
    return rows


@pytest.mark.parametrize("robot_name, camera", [("ur5e", "d435"), ("lrmate200id7l", "aca2040")])
def test_paper_grid_joint_planner_precision_and_limits(tmp_path, robot_name, camera):
    rows = _grid(tmp_path, robot_name, camera)
    for initial in ("small", "large"):
        sel = [(s, r) for ini, s, r in rows if ini == initial]
        assert all(s["converged"] for s, _ in sel)
        fe = np.array([[s["final_error"]["dx_mm"], s["final_error"]["dy_mm"], s["final_error"]["dphi_deg"]] for s, _ in sel])
        mae = np.abs(fe).mean(axis=0)
        assert mae[0] <= 0.1 and mae[1] <= 0.1 and mae[2] <= 0.05, f"MAE {mae}"
        assert np.abs(fe[:, :2]).max() <= 0.2 and np.abs(fe[:, 2]).max() <= 0.1
        for s, r in sel:
            assert r.velocity <= LIMIT and r.acceleration <= LIMIT and r.jerk <= LIMIT and r.position_ok
            assert s["limit_ratios"]["jerk"] == pytest.approx(r.jerk)   # run.json agrees with the file


@pytest.mark.parametrize("name", ROBOTS)
def test_every_robot_config_small_and_large(tmp_path, name):
    for initial, index in (("small", 2), ("large", 7)):
        s, out, _ = run(tmp_path, f"{name}-{initial}", rob=robot(name), robot=name, initial=initial, index=index)
        assert s["converged"], f"{name} {initial}: {s['final_error']}"
        fe = s["final_error"]
        assert abs(fe["dx_mm"]) <= 0.2 and abs(fe["dy_mm"]) <= 0.2 and abs(fe["dphi_deg"]) <= 0.1
        r, _ = ratios_from_npz(out / "trajectory.npz")
        assert r.ok, f"{name}: ratios v {r.velocity} a {r.acceleration} j {r.jerk}, positions {r.position_ok}"


def test_urdf_only_robot_with_rotated_offset_camera(tmp_path):
    for initial, index in (("small", 4), ("large", 9)):
        s, out, cfg = run(tmp_path, f"arm7-{initial}", initial=initial, index=index, **arm7_args())
        assert s["converged"]
        fe = s["final_error"]
        assert abs(fe["dx_mm"]) <= 0.2 and abs(fe["dy_mm"]) <= 0.2 and abs(fe["dphi_deg"]) <= 0.1
        r, _ = ratios_from_npz(out / "trajectory.npz")
        assert r.ok
        delta, height, yaw, ini = camera_moved_by_initial_error(cfg, out)
        np.testing.assert_allclose(delta, [ini["dx_mm"], ini["dy_mm"]], atol=0.2)
        assert abs(height) < 0.2
        assert yaw == pytest.approx(ini["dphi_deg"], abs=0.1)


def test_cartesian_planner_is_the_paper_and_breaks_its_jerk_limit(tmp_path):
    s, out, _ = run(tmp_path, robot="ur5e", planner="cartesian", initial="large", index=3, duration=6.0)
    assert s["converged"]
    r, _ = ratios_from_npz(out / "trajectory.npz")
    assert r.jerk > 5.0, "the paper's boundary conditions break the jerk limit: shown, not hidden"


def test_same_seed_same_run_and_detection_loss_is_survived(tmp_path):
    a, _, _ = run(tmp_path, "a", robot="ur5e", initial="small", index=5, duration=4.0, seed=7)
    b, _, _ = run(tmp_path, "b", robot="ur5e", initial="small", index=5, duration=4.0, seed=7)
    assert a["final_error"] == b["final_error"]
    c, out, _ = run(tmp_path, "c", robot="ur5e", initial="large", index=1, duration=10.0,
                    overrides=["detector.oracle.dropout=0.3"])
    assert c["converged"] and c["event_counts"].get("DETECTION_LOST", 0) > 0
    r, _ = ratios_from_npz(out / "trajectory.npz")
    assert r.ok
    doc = json.loads((out / "run.json").read_text())
    assert any(e["status"] == "DETECTION_LOST" for e in doc["events"])


def test_robot_lag_and_latency_still_converge(tmp_path):
    s, _, _ = run(tmp_path, robot="ur5e", initial="large", index=6, duration=10.0,
                  overrides=["sim.lag_tau=0.01", "sim.dead_ticks=2", "detector.latency=0.03"])
    assert s["converged"]


def test_software_joint_limit_brakes_in_the_closed_loop(tmp_path):
    """A narrowed position range right next to home on the servo's path: the run stays inside it,
    and run.json says why it slowed (JOINT_LIMIT events)."""
    r = robot("ur5e")
    home = r.home_angles
    lim = tmp_path / "tight.yaml"
    # the large run 0 (+70 mm in camera x) turns shoulder_pan; leave it 0.02 rad of room
    doc = {"joints": {"shoulder_pan_joint": {"lower": float(home[0] - 0.5), "upper": float(home[0] + 0.02)}}}
    lim.write_text(yaml.safe_dump(doc))
    braked = []
    for sign in (+1, -1):
        s, out, _ = run(tmp_path, f"tight{sign}", robot="ur5e", limits=str(lim), initial=f"{70 * sign},0,0", duration=6.0)
        ratios, z = ratios_from_npz(out / "trajectory.npz")
        assert ratios.ok
        assert np.all(z["q"][:, 0] <= home[0] + 1e-6)                 # the 0.02 rad guard margin is kept too
        events = json.loads((out / "run.json").read_text())["events"]
        braked.append(any(e["status"] == "JOINT_LIMIT" for e in events))
    assert any(braked), "one of the two directions must run into the narrowed limit"
