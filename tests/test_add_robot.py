"""``ravs-joint add-robot``: a robot YAML from a URDF alone, loaded and servoed as it is written."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ravs_joint.cli import main
from ravs_joint.experiments.add_robot import AddRobotRequest, write_robot
from ravs_joint.robot import RobotModel
from ravs_joint.robot.chain import propose_chain, tool_axis, wrist_mount
from ravs_joint.robot.home import HomeSearch, axis_error, joint_margins, region_reached
from ravs_joint.robot.urdf import lock_joints, parse_urdf, resolve_urdf
from ravs_joint.sim.run import resolve_config, run_servo
from ravs_joint.transforms import pose_from_xyzrpy

DATA = Path(__file__).parent / "data"
ARM7 = str(DATA / "arm7_rotcam.urdf")
WD = 0.25   # the dsub task's working distance for the d435 camera


@pytest.fixture(scope="module")
def written(tmp_path_factory) -> dict[str, tuple[Path, object]]:
    """add-robot on the 7-DoF test arm (its limits YAML) and on example-robot-data's UR5 (defaults)."""
    folder = tmp_path_factory.mktemp("robots")
    out = {}
    for name, req in (("arm7", AddRobotRequest(ARM7, limits=str(DATA / "arm7_rotcam_limits.yaml"), name="arm7")),
                      ("ur5", AddRobotRequest("ur5", default_limits=True, name="ur5"))):
        path = folder / f"{name}.yaml"
        res, _ = write_robot(req, path)
        out[name] = (path, res)
    return out


@pytest.mark.parametrize("name", ["arm7", "ur5"])
def test_written_config_loads_looks_down_and_keeps_the_margin(written, name):
    path, _ = written[name]
    cfg = resolve_config(robot=str(path))
    robot = RobotModel.from_config(cfg["robot"])
    pose = robot.camera_pose(robot.home_q)
    tilt = np.degrees(np.arccos(np.clip(-pose.rotation[2, 2], -1.0, 1.0)))
    assert tilt < 0.1
    spec = HomeSearch(working_distance=WD)
    lo, hi = joint_margins(robot, spec)
    bounded = ~robot.limits.continuous
    a = robot.home_angles
    assert np.all(a[bounded] >= lo[bounded] - 1e-9) and np.all(a[bounded] <= hi[bounded] + 1e-9)
    assert np.all(np.minimum(a - robot.limits.lower, robot.limits.upper - a)[bounded] >= 0.1)
    assert region_reached(robot.with_own_data(), robot.home_q, spec, lo, hi) == 8


def test_home_is_at_the_working_distance_above_the_table(written):
    _, res = written["arm7"]
    h = res.home
    assert res.working_distance == WD
    assert h.camera.translation[2] - h.table_point[2] == pytest.approx(WD, abs=1e-6)
    assert np.allclose(h.camera.translation[:2], h.table_point[:2], atol=1e-6)
    assert h.table_point[0] > 0.1 and h.condition < 100


def test_written_config_servoes_to_convergence(written, tmp_path):
    path, _ = written["arm7"]
    cfg = resolve_config(robot=str(path), initial="large", index=3, duration=4.0)
    summary, _ = run_servo(cfg, tmp_path / "run")
    assert summary["converged"], summary.get("why_not_converged")
    assert summary["t_reached"] >= 3.99 and summary["position_limit_ok"]
    assert max(summary["limit_ratios"].values()) <= 1.0 + 1e-6


def test_check_robot_accepts_the_written_config(written, capsys):
    path, _ = written["ur5"]
    assert main(["check-robot", "--robot", str(path)]) == 0
    assert "problems: none" in capsys.readouterr().out


def test_ee_frame_proposal_locks_the_fingers_of_panda():
    full = parse_urdf(resolve_urdf("panda"))
    choice = propose_chain(full, None, {})
    assert choice.ee_proposed and choice.ee_frame == "panda_hand"
    assert set(choice.auto_locked) == {"panda_finger_joint1", "panda_finger_joint2"} == set(choice.grippers)
    assert lock_joints(full, choice.lock, "panda.urdf").nv == 7


@pytest.mark.parametrize("urdf, ee, axis", [(ARM7, "flange", [0, 0, 1]), (ARM7, "link7", [0, 0, 1]), ("ur5", "ee_link", [1, 0, 0])])
def test_tool_axis_points_out_of_the_flange(urdf, ee, axis):
    full = parse_urdf(resolve_urdf(urdf))
    choice = propose_chain(full, ee if ee != "flange" else None, {})
    assert choice.ee_frame == ee
    found = tool_axis(lock_joints(full, choice.lock, "x"), ee)
    assert np.allclose(found.axis, axis, atol=1e-9)
    mount = pose_from_xyzrpy(wrist_mount(found.axis))
    assert np.allclose(mount.rotation[:, 2], axis, atol=1e-9)        # optical axis along the tool axis
    off = mount.translation - (mount.translation @ found.axis) * found.axis
    assert np.linalg.norm(off) == pytest.approx(0.06)                 # beside the flange axis


@pytest.mark.parametrize("z", [[0, 0, -1], [0, 0, 1], [1, 0, 0], [0.6, 0, 0.8]])
def test_axis_error_turns_the_axis_onto_the_goal(z):
    z, down = np.asarray(z, float), np.array([0.0, 0.0, -1.0])
    w = axis_error(z, down)
    R = pin.exp3(w)
    assert np.allclose(R @ z, down, atol=1e-9)
    assert np.linalg.norm(w) == pytest.approx(np.arccos(np.clip(z @ down, -1, 1)))


@pytest.mark.parametrize("args, words", [
    (["--urdf", str(DATA / "nothing.urdf"), "--default-limits"], "not found"),
    (["--urdf", ARM7, "--ee-frame", "no_such_link", "--default-limits"], "unknown frame 'no_such_link'"),
    (["--urdf", ARM7], "--limits YAML"),
    (["--urdf", ARM7, "--lock", "zz", "--default-limits"], "unknown joint 'zz'"),
    (["--urdf", "so100", "--ee-frame", "gripper", "--default-limits"], "names several frames"),
])
def test_bad_input_is_exit_2_with_one_line(tmp_path, capsys, args, words):
    out = tmp_path / "r.yaml"
    assert main(["add-robot", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err
    assert not out.exists()


def test_no_urdf_is_a_usage_error(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["add-robot", "--default-limits", "--out", str(tmp_path / "r.yaml")])
    assert exc.value.code == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_a_continuous_joint_is_locked_at_an_angle_and_its_wheels_leave_the_servoed_model():
    """TIAGo's wheels are continuous joints (cos, sin): they were refused by --lock ("2
    configuration values") and stayed in the servoed model as zero Jacobian columns."""
    import math
    import pinocchio as pin
    from ravs_joint.robot.chain import propose_chain
    from ravs_joint.robot.urdf import lock_joints, parse_urdf, resolve_urdf
    path = resolve_urdf("tiago_no_hand")
    full = parse_urdf(path)
    wheels = [n for n in full.names[1:] if full.joints[full.getJointId(n)].nq == 2]
    assert wheels
    m = lock_joints(full, {w: 0.7 for w in wheels}, path.name)
    assert m.nv == full.nv - len(wheels) and m.nq == full.nq - 2 * len(wheels)
    # the locked angle is where the wheel stays: a child frame of the wheel turned by 0.7 rad
    child = next(f.name for f in full.frames if f.parentJoint == full.getJointId(wheels[0]) and f.type == pin.FrameType.BODY)
    q = pin.neutral(full)
    j = full.joints[full.getJointId(wheels[0])]
    q[j.idx_q:j.idx_q + 2] = (math.cos(0.7), math.sin(0.7))
    d_full, d_m = full.createData(), m.createData()
    pin.framesForwardKinematics(full, d_full, q)
    pin.framesForwardKinematics(m, d_m, pin.neutral(m))
    assert np.allclose(d_full.oMf[full.getFrameId(child)].rotation, d_m.oMf[m.getFrameId(child)].rotation, atol=1e-12)
    chain = propose_chain(full, None, {})
    assert set(wheels) <= set(chain.lock)


def test_a_prismatic_joint_is_measured_in_metres_by_check_robot(tmp_path, capsys):
    """TIAGo's torso lift (a 0.35 m stroke) 0.166 m from its limit was reported as '0.166 rad
    from a position limit' against the 0.3-rad threshold of a revolute joint."""
    out = tmp_path / "tiago.yaml"
    assert main(["add-robot", "--urdf", "tiago_no_hand", "--default-limits", "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["check-robot", "--robot", str(out)]) == 0
    text = capsys.readouterr().out
    assert "torso_lift_joint is" not in text and "problems: none" in text, text
