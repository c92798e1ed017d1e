"""The classical IBVS baseline (`--planner ibvs`): interaction matrix, adaptive gain and its input,
saturation, corner correspondence over the symmetry period, closed-loop convergence, the times of
ViSP 3.5's vpServo on the same 22 runs, configuration and the CLI."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

from ravs_joint.cli import main
from ravs_joint.errors import ConfigError
from ravs_joint.perception.obb import OBB
from ravs_joint.planning import PLANNERS
from ravs_joint.planning.base import IBVSParams, ReplanInput
from ravs_joint.planning.ibvs import (SERVOED, adaptive_gain, corner_features, ibvs_twist, normalized_points, obb_corners,
                                      point_interaction, saturate, stacked_interaction)
from ravs_joint.robot import RobotModel
from ravs_joint.sim.run import build_run, resolve_config, run_servo

FX, FY, CX, CY = 615.0, 612.0, 320.0, 240.0
Z = 0.25


def project(P: np.ndarray) -> np.ndarray:
    """Normalized image coordinates (2,) of a point P (3,) in the camera frame."""
    return P[:2] / P[2]


@pytest.mark.parametrize("P", [(0.02, -0.03, 0.25), (-0.05, 0.04, 0.4), (0.0, 0.0, 0.3)])
@pytest.mark.parametrize("axis", range(6))
def test_point_interaction_matches_finite_differences(P, axis):
    """L · V equals d/dt of the projection of a static point while the camera moves with the
    twist V (camera frame): each column of v_x v_y v_z ω_x ω_y ω_z on its own."""
    P = np.asarray(P, dtype=float)
    V = np.zeros(6)
    V[axis] = 0.7 if axis < 3 else 1.3
    dt = 1e-6

    def seen_after(s):
        M = pin.exp6(pin.Motion(V[:3] * s, V[3:] * s))  # camera pose after s seconds, in the old camera frame
        return project(M.actInv(P))

    numeric = (seen_after(dt) - seen_after(-dt)) / (2 * dt)
    x, y = project(P)
    analytic = point_interaction(x, y, P[2]) @ V
    np.testing.assert_allclose(analytic, numeric, rtol=1e-6, atol=1e-7)


def test_point_interaction_signs_of_design():
    """The signs: u̇ = −f_x v_x / Z, and a box rotates as φ̇ = −ω_z."""
    L = point_interaction(0.1, 0.0, Z)
    assert L[0, 0] * FX == pytest.approx(-FX / Z)
    assert L[1, 1] == pytest.approx(-1.0 / Z)
    # a point on the +x axis moves toward −y (the long-axis angle decreases) under +ω_z
    assert L[1, 5] < 0 and L[0, 5] == 0


def test_adaptive_gain_values_and_slope():
    assert adaptive_gain(0.0) == pytest.approx(4.0)
    assert adaptive_gain(0.0, 2.0, 0.5, 10.0) == pytest.approx(2.0)
    h = 1e-7
    assert (adaptive_gain(h) - adaptive_gain(0.0)) / h == pytest.approx(-30.0, rel=1e-4)
    assert (adaptive_gain(h, 2.0, 0.5, 10.0) - adaptive_gain(0.0, 2.0, 0.5, 10.0)) / h == pytest.approx(-10.0, rel=1e-4)
    assert adaptive_gain(10.0) == pytest.approx(0.4, abs=1e-12)
    g = [adaptive_gain(e) for e in np.linspace(0, 1, 50)]
    assert all(a > b for a, b in zip(g, g[1:]))          # decreasing from λ0 toward λ∞
    assert adaptive_gain(0.3, 1.0, 1.0, 30.0) == 1.0     # λ0 = λ∞: constant gain


def test_obb_corners_fixed_order():
    c = obb_corners(100.0, 50.0, 40.0, 10.0, 0.0)
    np.testing.assert_allclose(c, [[120, 55], [80, 55], [80, 45], [120, 45]])
    np.testing.assert_allclose(c, OBB(100.0, 50.0, 40.0, 10.0, 0.0).corners())


def test_corner_correspondence_across_the_angle_wrap():
    """A box at +89.9° against a target at −89.9° is 0.2° off (period π), not 179.8°."""
    det = OBB(CX, CY, 120.0, 50.0, np.deg2rad(89.9))
    current, desired = corner_features(det, np.array([CX, CY]), np.deg2rad(-89.9), np.pi)
    gap = np.linalg.norm(current - desired, axis=1).max()
    assert gap < 60.0 * np.deg2rad(0.25)     # half-diagonal × 0.2°: well under a pixel
    naive = obb_corners(det.cx, det.cy, det.w, det.h, det.angle)
    assert np.linalg.norm(naive - desired, axis=1).max() > 100.0
    # the same physical box, drawn from the detection: same corners as a set
    assert sorted(map(tuple, np.round(current, 6))) == sorted(map(tuple, np.round(det.corners(), 6)))
    # and the resulting twist turns the short way: φ must grow by 0.2°, so ω_z < 0 (φ̇ = −ω_z), and small
    n = [normalized_points(p, FX, FY, CX, CY) for p in (current, desired)]
    twist, _ = ibvs_twist(n[0], n[1], Z, IBVSParams())
    assert twist[2] < 0 and abs(twist[2]) < 4.0 * np.deg2rad(0.3)
    np.testing.assert_allclose(twist[:2], 0.0, atol=1e-9)


@pytest.mark.parametrize("du, dv", [(40, 0), (-40, 0), (0, 30), (0, -30)])
def test_twist_moves_toward_the_object(du, dv):
    """An object right of (below) the target pixel makes the camera move +x (+y), toward it."""
    det = OBB(CX + du, CY + dv, 100.0, 40.0, 0.0)
    n = [normalized_points(p, FX, FY, CX, CY) for p in corner_features(det, np.array([CX, CY]), 0.0, np.pi)]
    twist, _ = ibvs_twist(n[0], n[1], Z, IBVSParams())
    for v, d in ((twist[0], du), (twist[1], dv)):
        assert (v > 1e-3 if d > 0 else v < -1e-3 if d < 0 else abs(v) < 1e-12), (twist, du, dv)
    assert abs(twist[2]) < 1e-9


@pytest.mark.parametrize("du, dv, angle_deg, largest", [(60, -25, 12.0, 2), (60, 0, 0.0, 0)])
def test_gain_takes_the_infinity_norm_of_the_velocity_error(du, dv, angle_deg, largest):
    """As vpServo: ``V = −λ(‖e₁‖∞) e₁`` with ``e₁ = L⁺ e`` (m, m, rad), not ``λ(‖e‖)``: 12° (rad)
    outweighs 24 mm (m); a pure 60 px shift gives the camera's 24 mm, not the corners' ‖e‖ ≈ 0.2."""
    det = OBB(CX + du, CY + dv, 100.0, 40.0, np.deg2rad(angle_deg))
    current, desired = (normalized_points(p, FX, FY, CX, CY) for p in corner_features(det, np.array([CX, CY]), 0.0, np.pi))
    e1 = np.linalg.pinv(stacked_interaction(current, Z)[:, SERVOED]) @ (current - desired).reshape(-1)
    twist, x = ibvs_twist(current, desired, Z, IBVSParams())
    assert x == pytest.approx(np.max(np.abs(e1))) and x == pytest.approx(abs(e1[largest]))
    np.testing.assert_allclose(twist, -adaptive_gain(x) * e1, rtol=1e-12)
    if angle_deg == 0.0:
        assert x == pytest.approx(Z * du / FX, rel=1e-9)
        assert np.linalg.norm((current - desired).reshape(-1)) > 5 * x


def test_saturation_scales_the_whole_twist_from_per_component_limits():
    """vpRobot::saturateVelocities: one factor, v_max on each of v_x and v_y, w_max on ω_z."""
    s = saturate(np.array([0.3, -0.4, -2.0]), 0.05, 0.5)
    np.testing.assert_allclose(s, np.array([0.3, -0.4, -2.0]) * 0.05 / 0.4)   # v_y is the most over
    s = saturate(np.array([0.04, 0.04, 1.0]), 0.05, 0.5)                      # ω_z over: translation slowed too
    np.testing.assert_allclose(s, [0.02, 0.02, 0.5])
    s = saturate(np.array([0.05, -0.05, 0.2]), 0.05, 0.5)                     # ‖v‖ = 7 cm/s is within the limits
    np.testing.assert_array_equal(s, [0.05, -0.05, 0.2])
    np.testing.assert_array_equal(saturate(np.array([0.01, 0.0, 0.1]), 0.05, 0.5), [0.01, 0.0, 0.1])


def test_planner_registered_and_lost_detection_commands_rest():
    assert "ibvs" in PLANNERS
    built = build_run(resolve_config(robot="ur5e", camera="d435", task="dsub", planner="ibvs", initial="large", duration=1.0))
    planner = built.core.planner
    assert planner.name == "ibvs"
    q = built.robot.home_q.copy()
    planner.start(q)
    cam = built.spec.camera
    qd = np.zeros(built.robot.nv)
    planner.replan(ReplanInput(0.0, q, qd, np.zeros(2), 0.0, OBB(cam.cx + 80, cam.cy, 100.0, 40.0, 0.3)))
    assert np.linalg.norm(planner.command(0.0, q)) > 0
    planner.replan(ReplanInput(0.02, q, qd, np.zeros(2), 0.0, None))
    np.testing.assert_allclose(planner.command(0.02, q), 0.0, atol=1e-12)   # at the start pose the hold is zero too


def test_ibvs_config_keys():
    cfg = resolve_config(robot="ur5e", planner="ibvs", duration=0.5, overrides=["planner.ibvs.lambda_0=2.5"])
    assert build_run(cfg).core.planner.gains == IBVSParams(2.5, 0.4, 30.0)
    cfg["planner"]["ibvs"]["lambda_zero"] = 3.0
    with pytest.raises(ConfigError, match=r"planner\.ibvs: unknown key\(s\) lambda_zero"):
        build_run(cfg)
    cfg = resolve_config(robot="ur5e", planner="ibvs", overrides=["planner.ibvs.lambda_inf=5"])
    with pytest.raises(ConfigError, match=r"planner\.ibvs\.lambda_inf"):
        build_run(cfg)
    with pytest.raises(ConfigError, match=r"planner\.ibvs\.slope_0"):
        build_run(resolve_config(robot="ur5e", planner="ibvs", overrides=["planner.ibvs.slope_0=-1"]))


@pytest.mark.parametrize("initial, index", [("small", 0), ("large", 7), ("large", 3)])
def test_closed_loop_converges(initial, index):
    """Oracle detector, UR5e + D435, dsub: small 0 (−15°), large 7 (+10°), large 3 (−10°)."""
    cfg = resolve_config(robot="ur5e", camera="d435", task="dsub", detector="oracle", planner="ibvs",
                         initial=initial, index=index, duration=8.0)
    assert cfg["initial"]["dphi_deg"] != 0
    summary, _ = run_servo(cfg)
    e = summary["final_error"]
    assert np.hypot(e["dx_mm"], e["dy_mm"]) < 0.1, e
    assert abs(e["dphi_deg"]) < 0.1, e
    assert summary["t_r"] is not None and summary["t_phi"] is not None
    assert summary["converged"]


#: ViSP 3.5 on the same runs (the peer program ibvs_grid.cpp, its README): t_r per run i = 0..10
#: and the mean t_φ (s). Run i displaces the camera by R (m) at θ_i = 2πi/11 in the desired camera
#: frame, then turns it by Δφ_i = first + i·step (deg) about its own optical axis.
VISP = {"small": (0.035, -15.0, 3.0, (1.83, 1.65, 1.47, 1.37, 1.23, 1.28, 1.32, 1.32, 1.47, 1.65, 1.83), 0.82),
        "large": (0.070, -25.0, 5.0, (2.70, 2.35, 2.07, 2.03, 1.73, 1.97, 1.98, 1.80, 2.10, 2.35, 2.70), 1.39)}
VISP_CAMERA = (612.405, 610.649, 314.251, 237.778)          # fx, fy, u0, v0 (px): the D435 of the program
#: No noise, latency or lag; ViSP's desired features are centred on the optical axis.
VISP_OVERRIDES = ["detector.oracle.noise_px=0", "detector.oracle.noise_angle=0", "detector.latency=0", "sim.lag_tau=0",
                  "sim.dead_ticks=0", f"task.target_px=[{VISP_CAMERA[2]}, {VISP_CAMERA[3]}]"]


def visp_geometry(name: str, i: int) -> tuple[np.ndarray, float]:
    """ViSP's camera displacement ``t`` (2,) m and turn ``Δφ`` (rad) of run ``i`` of set ``name``."""
    radius, first, step = VISP[name][:3]
    theta = 2.0 * np.pi * i / 11
    return radius * np.array([np.cos(theta), np.sin(theta)]), float(np.deg2rad(first + step * i))


def visp_initial(name: str, i: int) -> str:
    """Our initial error for ViSP's run: ``cdMc = [Rz(Δφ) | t]`` puts the object at ``−Rz(−Δφ) t``
    in the displaced camera, turned by ``−Δφ``; as ``DX_MM,DY_MM,DPHI_DEG``."""
    t, dphi = visp_geometry(name, i)
    c, s = np.cos(dphi), np.sin(dphi)
    d = -np.array([c * t[0] + s * t[1], -s * t[0] + c * t[1]]) * 1e3
    return f"{float(d[0])!r},{float(d[1])!r},{float(-np.rad2deg(dphi)) + 0.0!r}"


def test_visp_runs_mapped_to_initial_errors_give_its_initial_image():
    """The box's corners at the start of our run, at home, are those of ViSP's run (to 1e-9 px)."""
    fx, fy, u0, v0 = VISP_CAMERA
    robot = None
    for name in VISP:
        for i in range(11):
            t, dphi = visp_geometry(name, i)
            cdMc = pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, dphi), np.array([t[0], t[1], 0.0]))
            cMo = cdMc.inverse() * pin.SE3(np.eye(3), np.array([0.0, 0.0, Z]))
            P = [cMo.act(np.array([sx * 0.0205, sy * 0.0085, 0.0])) for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
            visp = np.array([[fx * p[0] / p[2] + u0, fy * p[1] / p[2] + v0] for p in P])
            cfg = resolve_config(robot="ur5e", camera="d435", task="dsub", planner="ibvs", initial=visp_initial(name, i),
                                 overrides=VISP_OVERRIDES)
            robot = robot or RobotModel.from_config(cfg["robot"])
            built = build_run(cfg, robot)
            home = robot.camera_pose(robot.home_q)
            ours = built.world.camera.project((built.world.scene.corners() - home.translation) @ home.rotation)
            gap = max(np.min(np.linalg.norm(ours - p, axis=1)) for p in visp)      # the same four points
            assert gap < 1e-9, (name, i, ours, visp)


@pytest.mark.parametrize("name", ["small", "large"])
def test_times_match_visp_run_by_run(name):
    """UR5e + D435 against ViSP's vpServo on the same 11 runs: each t_r within 15 % of ViSP's, the
    set's mean t_r and mean t_φ within 10 %."""
    radius, first, step, visp_t_r, visp_mean_t_phi = VISP[name]
    robot, t_r, t_phi = None, [], []
    for i in range(11):
        cfg = resolve_config(robot="ur5e", camera="d435", task="dsub", planner="ibvs", detector="oracle",
                             initial=visp_initial(name, i), duration=3.5, overrides=VISP_OVERRIDES)
        robot = robot or RobotModel.from_config(cfg["robot"])
        summary, _ = run_servo(cfg, robot=robot)
        assert summary["t_r"] is not None and summary["t_phi"] is not None, (name, i, summary["final_error"])
        t_r.append(summary["t_r"])
        t_phi.append(summary["t_phi"])
    ratios = np.array(t_r) / np.array(visp_t_r)
    assert np.all(np.abs(ratios - 1.0) <= 0.15), dict(enumerate(np.round(ratios, 3)))
    assert np.mean(t_r) == pytest.approx(np.mean(visp_t_r), rel=0.10)
    assert np.mean(t_phi) == pytest.approx(visp_mean_t_phi, rel=0.10)


def test_cli_servo_ibvs_writes_run_json(tmp_path, capsys):
    out = tmp_path / "ibvs"
    assert main(["servo", "--robot", "ur5e", "--planner", "ibvs", "--initial", "small", "--duration", "1.5",
                 "--set", "planner.ibvs.slope_0=20", "--out", str(out), "--quiet"]) == 0
    run = json.loads((out / "run.json").read_text())
    assert run["planner"]["name"] == "ibvs"
    assert run["planner"]["ibvs"] == {"lambda_0": 4.0, "lambda_inf": 0.4, "slope_0": 20}
    assert set(run["limit_ratios"]) == {"velocity", "acceleration", "jerk"}
    assert (out / "trajectory.npz").exists()
