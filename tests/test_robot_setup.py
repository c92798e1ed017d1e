"""Setting a robot up (issue 12, points 3-5): limits one way (``default_limits`` in the limits YAML,
the robot YAML or ``--default-limits``, each defaulted value named; ``robot_defaults`` under any
robot YAML; implausible URDF velocities warned about), a home camera that must look down (within
2 deg of gravity, signed per axis), and Pinocchio's construction errors as one-line refusals."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
import yaml

from ravs_joint.cli import main
from ravs_joint.robot import RobotModel
from ravs_joint.robot.tilt import MAX_TILT_DEG
from ravs_joint.sim.resolve import resolve_robot

from conftest import ROBOTS, arm7_args
from test_bad_input import SHORT, refusal

_INERTIA = '<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>'
#: the 4-DoF test arm's camera mount: roll pi, so the optical axis is -z of the flange (down at j2 + j3 = 0)
DOWN_MOUNT = f"--camera-mount=0,0,0,{math.pi},0,0"


def arm4_urdf(folder: Path, root: str = "base", velocity: float = 2.0) -> Path:
    """A 4-DoF arm (yaw, pitch, pitch, yaw) with a prismatic finger, no acceleration or jerk limits.

    At ``j2 + j3 = θ`` the flange's z axis is ``(sin θ, 0, cos θ)`` turned by ``j1`` about z."""
    links = [root, "l1", "l2", "l3", "flange", "finger"]
    joints = [("j1", "revolute", root, "l1", "0 0 0.1", "0 0 1"), ("j2", "revolute", "l1", "l2", "0 0 0.4", "0 1 0"),
              ("j3", "revolute", "l2", "l3", "0.4 0 0", "0 1 0"), ("j4", "revolute", "l3", "flange", "0.3 0 0", "0 0 1"),
              ("finger_joint", "prismatic", "flange", "finger", "0 0 0.05", "1 0 0")]
    body = "".join(f'<link name="{link}">{_INERTIA}</link>' for link in links)
    for name, kind, parent, child, xyz, axis in joints:
        limit = (f'<limit lower="-2.5" upper="2.5" velocity="{velocity}" effort="10"/>' if kind == "revolute"
                 else '<limit lower="0" upper="0.04" velocity="0.1" effort="10"/>')
        body += (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
                 f'<origin xyz="{xyz}"/><axis xyz="{axis}"/>{limit}</joint>')
    path = folder / f"arm4_{root}.urdf"
    path.write_text(f'<?xml version="1.0"?><robot name="arm4">{body}</robot>')
    return path


def arm4(folder: Path, tilt_deg: float = 0.0, j1: float = 0.0, **urdf: object) -> list[str]:
    """check-robot options of the 4-DoF arm, its home camera leaning ``tilt_deg`` toward -x (turned by ``j1``)."""
    theta = math.radians(tilt_deg)
    return ["--urdf", str(arm4_urdf(folder, **urdf)), "--ee-frame", "flange", "--lock", "finger_joint",
            DOWN_MOUNT, f"--home-q={j1},0.6,{-0.6 + theta},0"]


def run(capsys: pytest.CaptureFixture[str], *args: object) -> tuple[int, str, str]:
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


# --- 3. limits, one way -----------------------------------------------------------------------

def test_default_limits_in_the_limits_yaml_is_honoured_and_named(tmp_path, capsys):
    limits = tmp_path / "limits.yaml"
    limits.write_text("default_limits: true\njoints:\n  j1: {acceleration: 3.0, jerk: 30.0}\n")
    code, out, err = run(capsys, "check-robot", *arm4(tmp_path), "--limits", limits)
    assert code == 0, err
    assert "limits defaulted" in out and "j2.acceleration = 4 rad/s^2" in out and "j2.jerk = 40 rad/s^3" in out, out
    assert "j1.acceleration" not in out, out         # given, not defaulted
    code, out, _ = run(capsys, "check-robot", *arm4(tmp_path), "--limits", limits, "--json")
    info = json.loads(out)
    assert code == 0
    assert [s.split(" =")[0] for s in info["limits_defaulted"]] == [f"j{i}.{k}" for i in (2, 3, 4)
                                                                    for k in ("acceleration", "jerk")]


def test_default_limits_false_in_the_limits_yaml_wins_over_the_robot_yaml(tmp_path, capsys):
    robot = tmp_path / "robot.yaml"
    robot.write_text(yaml.safe_dump({"name": "arm4", "urdf": str(arm4_urdf(tmp_path)), "ee_frame": "flange",
                                     "lock": {"finger_joint": None}, "camera_mount": [0, 0, 0, math.pi, 0, 0],
                                     "home_q": [0, 0.6, -0.6, 0], "default_limits": True}))
    assert run(capsys, "check-robot", "--robot", robot)[0] == 0
    limits = tmp_path / "limits.yaml"
    limits.write_text("default_limits: false\n")
    line = refusal(capsys, "check-robot", "--robot", robot, "--limits", limits)
    assert "no acceleration limit" in line, line
    assert run(capsys, "check-robot", "--robot", robot, "--limits", limits, "--default-limits")[0] == 0   # the flag wins


def test_the_default_limits_flag(tmp_path, capsys):
    line = refusal(capsys, "check-robot", *arm4(tmp_path))
    assert "default_limits" in line, line
    code, out, err = run(capsys, "check-robot", *arm4(tmp_path), "--default-limits")
    assert code == 0, err
    assert "j1.acceleration = 4 rad/s^2" in out, out


@pytest.mark.parametrize("value", ["maybe", "1"])
def test_default_limits_in_the_limits_yaml_takes_only_a_boolean(tmp_path, capsys, value):
    limits = tmp_path / "limits.yaml"
    limits.write_text(f"default_limits: {value}\n")
    line = refusal(capsys, "check-robot", *arm4(tmp_path), "--limits", limits)
    assert str(limits) in line and "default_limits" in line and "true or false" in line, line


def test_a_misspelt_key_of_the_limits_yaml_is_refused(tmp_path, capsys):
    limits = tmp_path / "limits.yaml"
    limits.write_text("default_limit: true\njoints: {}\n")
    line = refusal(capsys, "check-robot", *arm4(tmp_path), "--limits", limits)
    assert "default_limit" in line and "unknown key" in line, line


def _arm7_robot_yaml(tmp_path: Path, drop: str = "a3") -> Path:
    """The test arm as a robot YAML without cartesian or T_R, joint ``drop``'s acceleration and jerk left out."""
    a = arm7_args()
    joints = yaml.safe_load(Path(a["limits"]).read_text())["joints"]
    joints[drop] = {}
    path = tmp_path / "arm7.yaml"
    path.write_text(yaml.safe_dump({"name": "arm7", "urdf": a["urdf"], "ee_frame": "flange", "joints": joints,
                                    "home_q": [float(x) for x in a["home_q"].split(",")],
                                    "camera_mount": [float(x) for x in a["camera_mount"].split(",")]}))
    return path


def test_a_robot_yaml_without_cartesian_gets_the_robot_defaults(tmp_path, capsys):
    robot = _arm7_robot_yaml(tmp_path)
    cfg = resolve_robot(robot=str(robot), defaults={"robot_defaults": {"T_R": 0.002, "cartesian": {"v_max": 0.05}}},
                        default_limits=True)
    assert cfg["cartesian"] == {"v_max": 0.05} and cfg["T_R"] == 0.002
    out_dir = tmp_path / "out"
    code, out, err = run(capsys, "servo", "--robot", robot, "--default-limits", "--out", out_dir, *SHORT)
    assert code == 0, err
    assert "limits defaulted (default_limits): a3.acceleration = " in out and "a3.jerk = " in out, out
    doc = json.loads((out_dir / "run.json").read_text())
    assert [s.split(" =")[0] for s in doc["robot_info"]["limits_defaulted"]] == ["a3.acceleration", "a3.jerk"]
    assert doc["robot"]["cartesian"]["v_max"] == 0.05 and doc["robot"]["default_limits"] is True
    assert doc["robot_info"]["camera_tilt_deg"]["total"] < 1e-6 and doc["robot_info"]["gravity"] == [0.0, 0.0, -1.0]


def test_packaged_robots_keep_their_config_under_the_robot_defaults():
    from ravs_joint.config import load_named
    base = load_named("planner", "default")
    for name in ROBOTS:
        assert resolve_robot(robot=name, defaults=base) == resolve_robot(robot=name), name


def test_an_implausible_urdf_velocity_is_warned_about_in_one_line(tmp_path, capsys):
    code, out, err = run(capsys, "check-robot", *arm4(tmp_path, velocity=10.0), "--default-limits")
    assert code == 0, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "warning" in lines[0] and "j1 = 10 rad/s" in lines[0] and "j4 = 10 rad/s" in lines[0], err
    assert "--limits" in lines[0] and "error" not in lines[0], lines[0]
    limits = tmp_path / "limits.yaml"       # the user's own velocities: nothing to warn about
    limits.write_text("default_limits: true\njoints: {" + ", ".join(f"j{i}: {{velocity: 3.0}}" for i in range(1, 5)) + "}\n")
    code, out, err = run(capsys, "check-robot", *arm4(tmp_path, velocity=10.0), "--limits", limits)
    assert code == 0 and err == "", err
    code, out, err = run(capsys, "check-robot", *arm4(tmp_path, velocity=6.0), "--default-limits")
    assert code == 0 and err == "", err     # 6 rad/s: below 2 pi


def test_servo_warns_about_an_implausible_urdf_velocity_in_one_line(tmp_path, capsys):
    a = arm7_args()
    urdf = tmp_path / "arm7_fast.urdf"
    text = Path(a["urdf"]).read_text()
    urdf.write_text(text.replace('velocity="3.0"', 'velocity="10.0"'))
    code, out, err = run(capsys, "servo", "--urdf", urdf, "--ee-frame", "flange", f"--home-q={a['home_q']}",
                         f"--camera-mount={a['camera_mount']}", "--limits", a["limits"], "--out", tmp_path / "out", *SHORT)
    assert code == 0, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("ravs-joint servo: warning: ") and " = 10 rad/s" in lines[0], err
    assert "limits defaulted" not in out, out     # every value given: nothing defaulted, no line


def test_a_documented_fast_robot_is_not_warned_about(capsys):
    robot = RobotModel.from_config(resolve_robot(robot="lrmate200id7l"))
    assert robot.limits.fast_urdf_velocity and robot.limit_warning() is None   # its limits_source documents them
    code, _, err = run(capsys, "check-robot", "--robot", "lrmate200id7l")
    assert code == 0 and err == "", err


# --- 4. the camera must look down ------------------------------------------------------------

@pytest.mark.parametrize("tilt, j1, signed", [(5.0, 0.0, "toward base x -5.0 deg, y +0.0 deg"),
                                              (5.0, math.pi / 2, "toward base x +0.0 deg, y -5.0 deg"),
                                              (-3.0, 0.0, "toward base x +3.0 deg, y +0.0 deg")])
def test_check_robot_reports_the_signed_tilt_and_fails_above_2_deg(tmp_path, capsys, tilt, j1, signed):
    code, out, err = run(capsys, "check-robot", *arm4(tmp_path, tilt, j1), "--default-limits")
    assert code == 2, (code, err)
    assert f"camera tilt at home: {abs(tilt):.1f} deg from straight down ({signed})" in out, out
    assert f"tilted {abs(tilt):.1f} deg from straight down" in out.split("problems:")[1], out
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "error" in lines[0] and "add-robot" in lines[0], err


def test_a_camera_within_2_deg_passes(tmp_path, capsys):
    code, out, err = run(capsys, "check-robot", *arm4(tmp_path, 1.5), "--default-limits")
    assert code == 0, err
    assert "1.5 deg from straight down (toward base x -1.5 deg" in out and "servo refuses" not in out, out


def test_a_camera_looking_up_fails_check_robot(tmp_path, capsys):
    args = [a for a in arm4(tmp_path) if a != DOWN_MOUNT]
    code, out, err = run(capsys, "check-robot", *args, "--default-limits", "--json")
    assert code == 2, err
    assert json.loads(out)["camera_tilt_deg"] == pytest.approx({"total": 180.0, "toward_x": 180.0, "toward_y": 0.0})


@pytest.mark.parametrize("how", ["up", "tilted 5 deg"])
def test_servo_refuses_a_home_camera_that_does_not_look_down(tmp_path, capsys, how):
    a = arm7_args()
    mount = [float(x) for x in a["camera_mount"].split(",")]
    mount[3] += math.pi if how == "up" else math.radians(5.0)
    out_dir = tmp_path / "out"
    line = refusal(capsys, "servo", "--urdf", a["urdf"], "--ee-frame", "flange", f"--home-q={a['home_q']}",
                   "--limits", a["limits"], "--camera-mount=" + ",".join(map(str, mount)), "--out", out_dir, *SHORT)
    assert ("tilted 180.0 deg" if how == "up" else "tilted 5.0 deg") in line, line
    assert "add-robot" in line and "--home-q" in line and "--camera-mount" in line, line
    assert not out_dir.exists()


def test_gravity_in_the_robot_config_sets_down(tmp_path, capsys):
    robot = tmp_path / "robot.yaml"
    doc = {"name": "arm4", "urdf": str(arm4_urdf(tmp_path)), "ee_frame": "flange", "lock": {"finger_joint": None},
           "home_q": [0, 0.6, -0.6, 0], "default_limits": True}     # no mount: the camera looks up (+z)
    robot.write_text(yaml.safe_dump({**doc, "gravity": [0, 0, 1]}))
    code, out, err = run(capsys, "check-robot", "--robot", robot)
    assert code == 0, err
    assert "camera tilt at home: 0.0 deg" in out and "gravity (0, 0, 1)" in out, out
    robot.write_text(yaml.safe_dump({**doc, "gravity": [0, 0, 0]}))
    line = refusal(capsys, "check-robot", "--robot", robot)
    assert "robot.gravity" in line and "not all zero" in line, line


@pytest.mark.parametrize("name", ROBOTS)
def test_packaged_robots_look_down_at_home(name):
    robot = RobotModel.from_config(resolve_robot(robot=name))
    assert robot.home_tilt().total <= MAX_TILT_DEG, (name, robot.home_tilt())


@pytest.mark.parametrize("stem", ["arm7_rotcam", "arm12"])
def test_the_test_robots_look_down_at_home(stem):
    from ravs_joint.experiments.robots import urdf_robot_args
    from conftest import DATA
    a = urdf_robot_args(DATA, stem)
    robot = RobotModel.from_config(resolve_robot(urdf=a["urdf"], ee_frame="flange", home_q=a["home_q"],
                                                 camera_mount=a["camera_mount"], limits=a["limits"]))
    assert robot.home_tilt().total <= MAX_TILT_DEG, (stem, robot.home_tilt())


# --- 5. Pinocchio's construction errors are input errors --------------------------------------

def test_a_root_link_named_universe_with_lock_is_one_line(tmp_path, capsys):
    line = refusal(capsys, "check-robot", *arm4(tmp_path, root="universe"), "--default-limits")
    assert "--lock" in line and "universe" in line and "rename" in line, line


def test_a_root_link_named_universe_as_the_ee_frame_is_the_link(tmp_path, capsys):
    """Pinocchio's root frame is also named universe: getFrameId raised 'Several frames match'."""
    urdf = arm4_urdf(tmp_path, root="universe")
    robot = RobotModel(urdf, "universe", default_limits=True)
    assert robot.frame_pose(robot.home_q, "l1").translation[2] == pytest.approx(0.1)
    assert robot.camera_pose(robot.home_q).translation == pytest.approx([0.0, 0.0, 0.0])


def test_a_urdf_frame_named_camera_is_one_line(tmp_path, capsys):
    urdf = arm4_urdf(tmp_path)
    urdf.write_text(urdf.read_text().replace('"finger"', '"camera"'))
    line = refusal(capsys, "check-robot", "--urdf", urdf, "--ee-frame", "flange", "--lock", "finger_joint",
                   DOWN_MOUNT, "--home-q=0,0.6,-0.6,0", "--default-limits")
    assert "frame named 'camera'" in line, line


@pytest.mark.parametrize("bench", ["paper", "transfer", "speed"])
def test_every_bench_takes_default_limits_into_every_run(bench, monkeypatch):
    """``--default-limits`` on every command that loads a robot: the benches pass it to each run
    as ``robot.default_limits=true`` after the user's own ``--set``."""
    import ravs_joint.experiments.bench as bench_mod
    import ravs_joint.experiments.speed as speed_mod
    from ravs_joint.cli import main
    seen = {}

    def capture(out, **kwargs):
        seen.update(kwargs)
        return {}
    monkeypatch.setattr(bench_mod, f"bench_{bench}" if bench != "speed" else "bench_paper", capture)
    monkeypatch.setattr(speed_mod, "bench_speed", capture)
    assert main(["bench", bench, "--set", "sim.lag_tau=0.01", "--default-limits", "--out", "x", "--quiet"]) == 0
    assert seen["overrides"] == ["sim.lag_tau=0.01", "robot.default_limits=true"]
