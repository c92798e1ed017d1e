"""MJCF input (issue 12, point 2): the camera pose against MuJoCo's own kinematics, the top-level
body's pose kept, the ``home`` keyframe as the first IK seed, one-line errors, check-robot."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ravs_joint.errors import RobotModelError
from ravs_joint.robot.home import HomeSearch, seeds
from ravs_joint.robot.mjcf import home_keyframe, parse_mjcf
from ravs_joint.robot.model import RobotModel

mujoco = pytest.importorskip("mujoco")

# A fixed top-level body rotated and offset (the case Pinocchio 4.1 drops), angles in degrees
# (MJCF's default), a 5-joint arm, a tool body the camera is mounted on, a home keyframe.
ARM = """<mujoco model="arm5">
  <worldbody>
    <body name="base" pos="0.3 -0.2 0.1" quat="0.9 0.1 0.3 0.2">
      <geom type="box" size="0.1 0.1 0.02"/>
      <body name="shoulder" pos="0 0 0.05" quat="1 0 0 1">
        <joint name="j1" type="hinge" axis="0 0 1" range="-170 170"/>
        <geom type="cylinder" size="0.05 0.05"/>
        <body name="upper" pos="0 0 0.1" euler="10 20 30">
          <joint name="j2" type="hinge" axis="0 1 0" range="-120 120"/>
          <geom type="capsule" size="0.03" fromto="0 0 0 0 0 0.3"/>
          <body name="fore" pos="0 0 0.3">
            <joint name="j3" type="hinge" axis="0 1 0" range="-150 150"/>
            <geom type="capsule" size="0.03" fromto="0 0 0 0.3 0 0"/>
            <body name="wrist" pos="0.3 0 0">
              <joint name="j4" type="hinge" axis="0 1 0" range="-170 170"/>
              <geom type="sphere" size="0.03"/>
              <body name="hand" pos="0.05 0 0">
                <joint name="j5" type="hinge" axis="1 0 0" range="-170 170"/>
                <geom type="sphere" size="0.02"/>
                <body name="tool" pos="0.04 0 0" axisangle="0 1 0 90"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <keyframe><key name="home" qpos="0.1 0.5 -1.0 0.2 0.3"/></keyframe>
</mujoco>
"""
LIMITS = "joints:\n" + "".join(f"  j{i}: {{velocity: 2.0, acceleration: 4.0, jerk: 40.0}}\n" for i in range(1, 6))
MOUNT = (0.01, -0.02, 0.03, 0.1, -0.2, 0.3)


@pytest.fixture()
def arm(tmp_path: Path) -> Path:
    path = tmp_path / "arm5.xml"
    path.write_text(ARM, encoding="utf-8")
    (tmp_path / "limits.yaml").write_text(LIMITS, encoding="utf-8")
    return path


def _mujoco_pose(mm, md, body: str) -> pin.SE3:
    b = mm.body(body).id
    return pin.SE3(md.xmat[b].reshape(3, 3).copy(), md.xpos[b].copy())


def test_camera_pose_matches_mujoco_forward_kinematics(arm: Path) -> None:
    robot = RobotModel(arm, "tool", camera_mount=MOUNT, joint_limits={f"j{i}": {"velocity": 2.0} for i in range(1, 6)},
                       default_limits=True)
    mm = mujoco.MjModel.from_xml_path(str(arm))
    md = mujoco.MjData(mm)
    mount = pin.SE3(pin.rpy.rpyToMatrix(*MOUNT[3:]), np.array(MOUNT[:3]))
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = rng.uniform(robot.limits.lower, robot.limits.upper)
        md.qpos[:] = q
        mujoco.mj_kinematics(mm, md)
        want = _mujoco_pose(mm, md, "tool") * mount
        got = robot.camera_pose(q)
        assert np.abs(got.translation - want.translation).max() < 1e-9
        assert np.abs(got.rotation - want.rotation).max() < 1e-9
    assert np.allclose(robot.limits.upper, np.radians([170, 120, 150, 170, 170]))


def test_pinocchio_alone_drops_the_top_level_pose(arm: Path) -> None:
    """The defect the fix is for: without it the tool is off by the base body's transform."""
    raw = pin.buildModelFromMJCF(str(arm))
    fixed = parse_mjcf(arm)
    q = np.full(5, 0.3)
    poses = []
    for m in (raw, fixed):
        d = m.createData()
        pin.framesForwardKinematics(m, d, q)
        poses.append(d.oMf[m.getFrameId("tool")])
    base = pin.SE3(pin.Quaternion(0.9, 0.1, 0.3, 0.2).normalized().toRotationMatrix(), np.array([0.3, -0.2, 0.1]))
    assert np.allclose((base * poses[0]).homogeneous, poses[1].homogeneous, atol=1e-12)
    assert np.linalg.norm(poses[0].translation - poses[1].translation) > 0.1


def test_home_keyframe_is_the_first_seed(arm: Path) -> None:
    assert home_keyframe(arm) == {"j1": 0.1, "j2": 0.5, "j3": -1.0, "j4": 0.2, "j5": 0.3}
    robot = RobotModel(arm, "tool", joint_limits={f"j{i}": {"velocity": 2.0} for i in range(1, 6)}, default_limits=True)
    first = seeds(robot, HomeSearch(working_distance=0.3))[0]
    assert np.allclose(first, [0.1, 0.5, -1.0, 0.2, 0.3])


def test_missing_velocity_asks_for_limits(arm: Path) -> None:
    with pytest.raises(RobotModelError, match="velocity"):
        RobotModel(arm, "tool", default_limits=True)


def test_malformed_mjcf_is_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.xml"
    bad.write_text(ARM.replace("</worldbody>", ""), encoding="utf-8")
    with pytest.raises(RobotModelError) as err:
        RobotModel(bad, "tool")
    assert "bad.xml" in str(err.value) and "\n" not in str(err.value)


def test_mjcf_key_refuses_a_urdf(tmp_path: Path) -> None:
    urdf = tmp_path / "r.urdf"
    urdf.write_text("<robot name='r'><link name='a'/></robot>", encoding="utf-8")
    with pytest.raises(RobotModelError, match="not an MJCF"):
        RobotModel.from_config({"mjcf": str(urdf), "ee_frame": "a"})


def test_check_robot_accepts_mjcf(arm: Path) -> None:
    out = subprocess.run([sys.executable, "-m", "ravs_joint.cli", "check-robot", "--mjcf", str(arm), "--ee-frame", "tool",
                          "--limits", str(arm.parent / "limits.yaml")], capture_output=True, text=True, timeout=120)
    assert "Traceback" not in out.stderr, out.stderr
    assert "arm5" in out.stdout and "j5" in out.stdout, out.stdout + out.stderr



# A UR-like 6-DoF arm whose fixed base body is turned 90 deg about z and offset (Menagerie's UR5e
# base has quat="1 0 0 1"), with a home keyframe: add-robot writes a config that servoes.
UR_LIKE = """<mujoco model="ur_like">
  <compiler angle="radian"/>
  <worldbody>
    <body name="base" pos="0.1 0.2 0.0" quat="1 0 0 1">
      <geom type="cylinder" size="0.06 0.04"/>
      <body name="shoulder_link" pos="0 0 0.163">
        <joint name="shoulder_pan" axis="0 0 1" range="-6.28 6.28"/>
        <geom type="cylinder" size="0.06 0.06"/>
        <body name="upper_arm_link" pos="0 0.138 0" quat="1 0 1 0">
          <joint name="shoulder_lift" axis="0 1 0" range="-6.28 6.28"/>
          <geom type="capsule" size="0.05" fromto="0 0 0 0 0 0.425"/>
          <body name="forearm_link" pos="0 -0.131 0.425">
            <joint name="elbow" axis="0 1 0" range="-3.14 3.14"/>
            <geom type="capsule" size="0.04" fromto="0 0 0 0 0 0.392"/>
            <body name="wrist_1_link" pos="0 0 0.392" quat="1 0 1 0">
              <joint name="wrist_1" axis="0 1 0" range="-6.28 6.28"/>
              <geom type="cylinder" size="0.04 0.04"/>
              <body name="wrist_2_link" pos="0 0.127 0">
                <joint name="wrist_2" axis="0 0 1" range="-6.28 6.28"/>
                <geom type="cylinder" size="0.04 0.04"/>
                <body name="wrist_3_link" pos="0 0 0.1">
                  <joint name="wrist_3" axis="0 1 0" range="-6.28 6.28"/>
                  <geom type="cylinder" size="0.04 0.02"/>
                  <body name="flange" pos="0 0.1 0" quat="1 -1 0 0"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <keyframe><key name="home" qpos="0 -1.57 1.57 -1.57 -1.57 0"/></keyframe>
</mujoco>
"""
UR_LIMITS = """joints:
  shoulder_pan: {velocity: 3.14, acceleration: 10.0, jerk: 100.0}
  shoulder_lift: {velocity: 3.14, acceleration: 10.0, jerk: 100.0}
  elbow: {velocity: 3.14, acceleration: 10.0, jerk: 100.0}
  wrist_1: {velocity: 3.14, acceleration: 10.0, jerk: 100.0}
  wrist_2: {velocity: 3.14, acceleration: 10.0, jerk: 100.0}
  wrist_3: {velocity: 3.14, acceleration: 10.0, jerk: 100.0}
"""


def test_add_robot_from_mjcf_then_servo_converges(tmp_path: Path) -> None:
    from ravs_joint.cli import main
    from ravs_joint.sim.run import resolve_config, run_servo
    (tmp_path / "ur_like.xml").write_text(UR_LIKE, encoding="utf-8")
    (tmp_path / "limits.yaml").write_text(UR_LIMITS, encoding="utf-8")
    out = tmp_path / "ur_like.yaml"
    assert main(["add-robot", "--mjcf", str(tmp_path / "ur_like.xml"), "--limits", str(tmp_path / "limits.yaml"),
                 "--out", str(out)]) == 0
    assert main(["check-robot", "--robot", str(out)]) == 0
    s, _ = run_servo(resolve_config(robot=str(out), initial="large", index=7, detector="oracle", duration=5.0))
    fe = s["final_error"]
    assert s["converged"] and np.hypot(fe["dx_mm"], fe["dy_mm"]) <= 0.2 and abs(fe["dphi_deg"]) <= 0.1, fe
    assert max(s["limit_ratios"].values()) <= 1 + 1e-6 and s["position_limit_ok"]
