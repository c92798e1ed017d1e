"""The command line: its contracts (exit status, one-line errors, output files)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import yaml

from ravs_joint.cli import main

from conftest import DATA, arm7_args

TRAJECTORY_KEYS = {"t", "q", "qd_cmd", "joint_names", "qd_max", "qdd_max", "qddd_max", "q_lo", "q_hi", "T_R", "err",
                   "det_t", "det_obb"}


def cli(*args: str) -> subprocess.CompletedProcess:
    """Run the installed entry point's code in a fresh interpreter (what a user sees)."""
    return subprocess.run([sys.executable, "-c", "import sys; from ravs_joint.cli import main; sys.exit(main())", *args],
                          capture_output=True, text=True, timeout=300)


def assert_one_line_error(p: subprocess.CompletedProcess, needle: str) -> None:
    assert p.returncode == 2, (p.returncode, p.stderr)
    assert "Traceback" not in p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, p.stderr
    assert needle in lines[0], lines[0]


@pytest.mark.parametrize("command", ["check-robot", "servo"])
def test_malformed_urdf(tmp_path, command):
    extra = ["--out", str(tmp_path)] if command == "servo" else []
    p = cli(command, "--urdf", str(DATA / "malformed.urdf"), "--ee-frame", "b", *extra)
    assert_one_line_error(p, "cannot parse URDF")
    assert "does not specify limits" in p.stderr


@pytest.mark.parametrize("command", ["check-robot", "servo"])
def test_unknown_ee_frame(tmp_path, command):
    a = arm7_args()
    extra = ["--out", str(tmp_path)] if command == "servo" else []
    p = cli(command, "--urdf", a["urdf"], "--ee-frame", "nope", "--limits", a["limits"], *extra)
    assert_one_line_error(p, "unknown ee frame 'nope'")


@pytest.mark.parametrize("command", ["check-robot", "servo"])
def test_robot_without_acceleration_or_jerk_limits(tmp_path, command):
    a = arm7_args()
    extra = ["--out", str(tmp_path)] if command == "servo" else []
    p = cli(command, "--urdf", a["urdf"], "--ee-frame", "flange", *extra)
    assert_one_line_error(p, "has no acceleration limit")
    lim = tmp_path / "nojerk.yaml"
    lim.write_text(yaml.safe_dump({"joints": {f"a{i}": {"acceleration": 5.0} for i in range(1, 8)}}))
    p = cli(command, "--urdf", a["urdf"], "--ee-frame", "flange", "--limits", str(lim), *extra)
    assert_one_line_error(p, "has no jerk limit")


@pytest.mark.parametrize("args, needle", [
    (["servo", "--robot", "nosuchbot", "--out", "x"], "unknown robot 'nosuchbot'"),
    (["servo", "--robot", "ur5e", "--initial", "1,2", "--out", "x"], "--initial"),
    (["servo", "--robot", "ur5e", "--index", "11", "--out", "x"], "--index"),
    (["servo", "--robot", "ur5e", "--planner", "magic", "--out", "x"], "unknown planner 'magic'"),
    (["servo", "--robot", "ur5e", "--set", "planner.nonsense=3", "--out", "x"], "unknown key"),
    (["servo", "--robot", "ur5e", "--set", "servo.U_r=-1", "--out", "x"], "servo.U_r"),
    (["servo", "--robot", "ur5e", "--camera", "nocam", "--out", "x"], "unknown camera 'nocam'"),
    (["servo", "--robot", "ur5e", "--out"], "expected one argument"),
    (["check-robot", "--robot", "ur5e", "--home-q", "0,0"], "has 2 values"),
    (["servo", "--robot", "ur5e", "--initial", "200,0,0", "--out", "x"], "outside the d435 image"),
    (["servo", "--robot", "ur5e", "--set", "task.phi_target=abc", "--out", "x"], "task.phi_target"),
    (["servo", "--robot", "ur5e", "--set", "task.target_px=abc", "--out", "x"], "task.target_px"),
    (["servo", "--robot", "ur5e", "--set", "sim.dead_ticks=-3", "--out", "x"], "sim.dead_ticks"),
    (["servo", "--robot", "ur5e", "--set", "sim.dead_ticks=1.7", "--out", "x"], "sim.dead_ticks"),
    (["servo", "--robot", "ur5e", "--set", "initial.dx_mm=abc", "--out", "x"], "initial.dx_mm"),
    (["servo", "--robot", "ur5e", "--set", "camera.cx=abc", "--out", "x"], "camera.cx"),
    (["servo", "--robot", "ur5e", "--set", "robot.camera_mount=abc", "--out", "x"], "camera mount"),
    (["servo", "--robot", "ur5e", "--set", "robot.lock=abc", "--out", "x"], "'lock' must be a mapping"),
    (["servo", "--robot", "ur5e", "--set", "planner.diffik.weights=abc", "--out", "x"], "planner.diffik.weights"),
    (["servo", "--robot", "ur5e", "--set", "planner=abc", "--out", "x"], "planner"),
    (["servo", "--robot", "ur5e", "--set", "servo=5", "--out", "x"], "servo"),
    (["servo", "--robot", "ur5e", "--set", "detector.oracle=3", "--out", "x"], "detector.oracle"),
    (["servo", "--robot", "ur5e", "--set", "run.settle_window=abc", "--out", "x"], "run.settle_window"),
    (["servo", "--robot", "ur5e", "--set", "planner.guard.extra_ticks=true", "--out", "x"], "extra_ticks"),
    (["servo", "--robot", "ur5e", "--out", "/proc/nope"], "cannot write"),
    (["servo", "--robot", "panda", "--lock", "panda_finger_joint1=0.5", "--out", "x"], "outside its range"),
    (["servo", "--robot", "ur5e", "--detector", "yolov9", "--out", "x"], "unknown detector 'yolov9'"),
    (["servo", "--robot", "ur5e", "--scene", "busy", "--out", "x"], "unknown scene 'busy'"),
    (["servo", "--robot", "ur5e", "--task", "usb", "--detector", "cnn", "--out", "x"], "no shipped weights for task 'usb'"),
    (["servo", "--robot", "ur5e", "--detector", "cnn", "--set", "detector.cnn.passes=0", "--out", "x"], "detector.cnn.passes"),
    (["servo", "--robot", "ur5e", "--detector", "cnn", "--set", "detector.weights=/no/such.pt", "--out", "x"], "no such file"),
    (["servo", "--robot", "ur5e", "--detector", "classical", "--set", "detector.classical.aspect=-2", "--out", "x"],
     "detector.classical.aspect"),
    (["servo", "--robot", "ur5e", "--detector", "cnn", "--set", "scene.distractors=0", "--scene", "clutter", "--out", "x"],
     "scene.distractors"),
])
def test_bad_input_is_one_line_exit_2(tmp_path, args, needle):
    p = cli(*[str(tmp_path / a) if a == "x" else a for a in args])
    assert_one_line_error(p, needle)


def test_servo_writes_run_json_and_trajectory(tmp_path, capsys):
    out = tmp_path / "run"
    a = arm7_args()
    code = main(["servo", "--out", str(out), "--urdf", a["urdf"], "--ee-frame", a["ee_frame"], "--home-q", a["home_q"],
                 f"--camera-mount={a['camera_mount']}", "--limits", a["limits"], "--initial", "10,-5,4", "--duration", "4",
                 "--seed", "3", "--set", "detector.latency=0.02", "--set", "servo.N=4"])
    assert code == 0
    doc = json.loads((out / "run.json").read_text())
    for key in ("final_error", "t_r", "t_phi", "converged", "limit_ratios", "position_limit_ok", "events", "detector_timing",
                "t_settle", "t_bound", "t_bound_phi", "t_bound_parts", "robot", "camera", "planner", "servo", "detector",
                "sim"):
        assert key in doc
    assert set(doc["final_error"]) == {"dx_mm", "dy_mm", "dphi_deg", "px"}
    assert set(doc["limit_ratios"]) == {"velocity", "acceleration", "jerk"}
    assert doc["detector"]["latency"] == 0.02 and doc["servo"]["N"] == 4 and doc["run"]["seed"] == 3
    assert doc["initial"] == {"set": "custom", "index": 0, "dx_mm": 10.0, "dy_mm": -5.0, "dphi_deg": 4.0}
    z = np.load(out / "trajectory.npz", allow_pickle=False)
    assert TRAJECTORY_KEYS <= set(z.files)
    k, n = z["qd_cmd"].shape
    assert n == 7 and z["q"].shape == (k, 7) and z["t"].shape == (k,) and z["err"].shape == (k, 4)
    assert list(z["joint_names"]) == [f"a{i}" for i in range(1, 8)]
    assert float(z["T_R"]) == pytest.approx(0.002)
    assert z["det_obb"].shape == (z["det_t"].size, 6)
    assert len(doc["t_bound_parts"]["joints"]) == 7
    text = capsys.readouterr().out
    assert "converged" in text and "t_settle" in text
    assert f"(bound {doc['t_bound']:.3f} s, limited by {doc['t_bound_parts']['limiting']})" in text


def test_demo_prints_both_planners_side_by_side(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path / "demo")]) == 0
    text = capsys.readouterr().out
    assert "cartesian (paper)" in text and "joint (ravs-joint)" in text and "joint jerk / limit" in text
    assert "camera jerk / own limit" in text
    for planner in ("cartesian", "joint"):
        doc = json.loads((tmp_path / "demo" / planner / "run.json").read_text())
        assert doc["planner"]["name"] == planner and doc["converged"]
        assert set(doc["twist_limit_ratios"]) == {"v", "a", "j", "w", "alpha", "zeta"}
    cart = json.loads((tmp_path / "demo" / "cartesian" / "run.json").read_text())
    assert cart["twist_limit_ratios"]["j"] > 20, "the paper's planner breaks its own jerk limit: shown, not hidden"


def test_check_robot_reports(capsys):
    assert main(["check-robot", "--robot", "ur5e"]) == 0
    text = capsys.readouterr().out
    assert "DoF 6" in text and "condition number" in text and "problems: none" in text
    assert main(["check-robot", "--robot", "ur5e", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["dof"] == 6 and info["problems"] == [] and len(info["limits"]) == 6


def test_servo_video_draws_every_camera_frame(tmp_path):
    import cv2
    out = tmp_path / "v"
    assert main(["servo", "--robot", "ur5e", "--task", "dsub", "--initial", "large", "--index", "2", "--duration", "1.0",
                 "--video", "--quiet", "--out", str(out)]) == 0
    cap = cv2.VideoCapture(str(out / "video.mp4"))
    n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
    assert n == 61 and cap.get(cv2.CAP_PROP_FPS) == pytest.approx(60.0)     # 1 s at 60 fps, both ends
    ok, first = cap.read()
    assert ok and first.shape == (480, 640, 3)
    # the drawn OBB (pure green) is on the first frame, near the object's true centre
    green = (first[..., 1] > 200) & (first[..., 0] < 90) & (first[..., 2] < 90)
    assert green.sum() > 100
    ys, xs = np.nonzero(green)
    obb = np.load(out / "trajectory.npz")["det_obb"][0]
    assert abs(np.median(xs) - obb[0]) < 0.6 * obb[2] and abs(np.median(ys) - obb[1]) < 0.6 * obb[2]


def test_a_run_that_does_not_converge_says_why(tmp_path, capsys):
    """The summary line names the dominant status of a run that did not converge, not only run.json."""
    from ravs_joint.planning.status import why_not_converged
    events = [{"t": 0.1, "status": "JOINT_LIMIT", "event": "start", "detail": "braking before a position limit"},
              {"t": 0.1, "status": "FALLBACK_RUCKIG", "event": "segment", "detail": "quintic breaks a joint limit"}]
    line = why_not_converged({"JOINT_LIMIT": 60, "FALLBACK_RUCKIG": 3, "SINGULARITY": 2, "AT_REST": 1}, events)
    assert line == "JOINT_LIMIT x60 (braking before a position limit); also SINGULARITY"
    assert why_not_converged({"FALLBACK_RUCKIG": 3}, events).startswith("no status stopped or slowed the arm")
    # a fifth of a second cannot bring the large error in: the line says so
    assert main(["servo", "--robot", "ur5e", "--initial", "large", "--index", "7", "--duration", "0.2",
                 "--out", str(tmp_path / "short")]) == 0
    out = capsys.readouterr().out
    assert "converged False" in out and "  not converged: the run (0.2 s) is shorter than its time bound" in out, out


def test_a_camera_mounted_a_kilometre_away_says_why_the_arm_does_not_move(tmp_path, capsys):
    """Issue case 6: ``--camera-mount=1000,0,0,0,0,0`` ran to its end with no motion and a summary
    that never said why; the line now names the status that held the arm."""
    assert main(["servo", "--robot", "ur5e", "--camera-mount=1000,0,0,0,0,0", "--duration", "2",
                 "--out", str(tmp_path / "far")]) == 0
    out = capsys.readouterr().out
    assert "converged False" in out and "  not converged: SINGULARITY x" in out and "slowed x0.0" in out, out
