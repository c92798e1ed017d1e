"""RobotModel: FK against FACTS.md, Jacobians against finite differences, limits, refusals."""

from __future__ import annotations

import re

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ravs_joint.errors import RobotModelError
from ravs_joint.robot import RobotModel

from conftest import DATA, ROBOTS, arm7_args, robot


def test_ur5e_fk_matches_facts():
    r = robot("ur5e")
    p0 = r.frame_pose(np.zeros(6), "tool0").translation
    np.testing.assert_allclose(p0, [0.8172, 0.2329, 0.0628], atol=1e-4)
    p1 = r.frame_pose(np.array([0, -np.pi / 2, 0, -np.pi / 2, 0, 0]), "tool0").translation
    np.testing.assert_allclose(p1, [0.0, 0.2329, 1.0794], atol=1e-4)


def test_lrmate_fk_matches_facts():
    r = robot("lrmate200id7l")
    M = r.frame_pose(np.zeros(6), "tool0")
    np.testing.assert_allclose(M.translation, [0.55, 0.0, 0.805], atol=1e-4)
    np.testing.assert_allclose(M.rotation[:, 2], [1.0, 0.0, 0.0], atol=1e-9)


def test_lrmate_limits_are_the_published_ones():
    lim = robot("lrmate200id7l").limits
    np.testing.assert_allclose(np.rad2deg(lim.lower), [-170, -100, -70, -190, -125, -360], atol=1e-6)
    np.testing.assert_allclose(np.rad2deg(lim.upper), [170, 145, 213, 190, 125, 360], atol=1e-6)
    np.testing.assert_allclose(np.rad2deg(lim.velocity), [370, 310, 410, 550, 545, 1000], rtol=1e-6)


@pytest.mark.parametrize("name", ROBOTS)
def test_every_config_looks_down_at_home_with_limits(name):
    r = robot(name)
    pose = r.camera_pose(r.home_q)
    assert pose.rotation[2, 2] == pytest.approx(-1.0, abs=1e-6), "camera must look straight down at home"
    assert np.all(r.limits.acceleration > 0) and np.all(r.limits.jerk > 0) and np.all(r.limits.velocity > 0)
    clearance = np.minimum(r.home_angles - r.limits.lower, r.limits.upper - r.home_angles)
    assert np.all(clearance > 0.25), f"home too close to a joint limit: {clearance}"
    assert r.describe()["jacobian_condition"] < 60


def _fd_jacobian(r: RobotModel, q: np.ndarray, h: float = 1e-7) -> np.ndarray:
    M0 = r.camera_pose(q)
    J = np.zeros((6, r.nv))
    for i in range(r.nv):
        dq = np.zeros(r.nv)
        dq[i] = h
        Mp = r.camera_pose(r.integrate(q, dq))
        Mm = r.camera_pose(r.integrate(q, -dq))
        J[:, i] = (pin.log6(M0.inverse() * Mp).vector - pin.log6(M0.inverse() * Mm).vector) / (2 * h)
    return J


@pytest.mark.parametrize("name", ROBOTS)
@settings(max_examples=5, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_camera_jacobian_matches_finite_differences(name, seed):
    r = robot(name)
    rng = np.random.default_rng(seed)
    q = r.integrate(r.home_q, rng.uniform(-0.3, 0.3, r.nv))
    J = r.camera_jacobian(q)
    assert J.shape == (6, r.nv)
    np.testing.assert_allclose(J, _fd_jacobian(r, q), atol=1e-6)
    pose, J2 = r.camera_pose_and_jacobian(q)
    np.testing.assert_allclose(J2, J, atol=1e-12)
    np.testing.assert_allclose(pose.homogeneous, r.camera_pose(q).homogeneous, atol=1e-12)


def test_continuous_joints_have_nq_ne_nv_and_no_position_limits():
    r = robot("kinova")
    assert (r.nq, r.nv) == (9, 6)
    assert r.limits.continuous.sum() == 3
    assert np.all(np.isinf(r.limits.lower[r.limits.continuous]))
    angles = np.array([3.0, 2.0, 1.5, -3.1, 2.5, 0.3])
    np.testing.assert_allclose(r.angles_from_q(r.q_from_angles(angles)), angles, atol=1e-12)
    q = r.q_from_angles(angles)
    np.testing.assert_allclose(r.difference(q, r.integrate(q, np.full(6, 0.1))), np.full(6, 0.1), atol=1e-12)


def test_locked_joints_are_removed():
    r = robot("panda")
    assert r.nv == 7 and not any("finger" in n for n in r.joint_names)


def test_camera_mount_rotation_and_offset():
    a = arm7_args()
    r = RobotModel(a["urdf"], "flange", camera_mount=[float(x) for x in a["camera_mount"].split(",")],
                   joint_limits={f"a{i}": {"acceleration": 5, "jerk": 50} for i in range(1, 8)})
    q = r.home_q
    flange, cam = r.frame_pose(q, "flange"), r.camera_pose(q)
    rel = flange.inverse() * cam
    np.testing.assert_allclose(rel.translation, [0.04, 0.0, 0.03], atol=1e-12)
    np.testing.assert_allclose(rel.rotation[:, 2], [0, 0, 1], atol=1e-12)   # optical axis along the flange z
    np.testing.assert_allclose(rel.rotation[:, 0], [0, 1, 0], atol=1e-12)   # turned 90 deg about it


def test_yaml_velocity_overrides_urdf():
    a = arm7_args()
    import yaml
    lim = yaml.safe_load(open(a["limits"]))["joints"]
    r = RobotModel(a["urdf"], "flange", joint_limits=lim)
    for i, n in enumerate(r.joint_names):
        if "velocity" in lim[n]:
            assert r.limits.velocity[i] == pytest.approx(lim[n]["velocity"])


@pytest.mark.parametrize("kwargs, message", [
    (dict(urdf=str(DATA / "malformed.urdf"), ee_frame="b"), "cannot parse URDF"),
    (dict(urdf="ur5e.urdf", ee_frame="no_such_frame"), "unknown ee frame 'no_such_frame'"),
    (dict(urdf="ur5e.urdf", ee_frame="tool0"), "has no acceleration limit"),
    (dict(urdf="ur5e.urdf", ee_frame="tool0", joint_limits={"elbow_joint": {"acceleration": -1, "jerk": 1}},
          default_limits=True), "acceleration limit must be positive"),
    (dict(urdf="ur5e.urdf", ee_frame="tool0", default_limits=True, home=[0, 0, 0]), "has 3 values"),
    (dict(urdf="ur5e.urdf", ee_frame="tool0", default_limits=True, home=[0, 0, 4.0, 0, 0, 0]), "outside the joint limits"),
    (dict(urdf="ur5e.urdf", ee_frame="tool0", default_limits=True, lock={"nope": 0.0}), "unknown joint 'nope'"),
    (dict(urdf=str(DATA / "two_dof.urdf"), ee_frame="l2", default_limits=True), "at least 3"),
    (dict(urdf="/no/such/file.urdf", ee_frame="x"), "not found"),
])
def test_refusals_are_one_clear_line(kwargs, message):
    urdf = kwargs.pop("urdf")
    ee = kwargs.pop("ee_frame")
    with pytest.raises(RobotModelError) as info:
        RobotModel(urdf, ee, **kwargs)
    assert message in str(info.value)
    assert "\n" not in str(info.value)


def test_default_limits_are_documented_multiples():
    r = RobotModel("ur5e.urdf", "tool0", default_limits=True)
    np.testing.assert_allclose(r.limits.acceleration, 2.0 * r.limits.velocity)
    np.testing.assert_allclose(r.limits.jerk, 10.0 * r.limits.acceleration)


def test_example_robot_data_by_name():
    r = RobotModel("ur10", "tool0", default_limits=True)
    assert r.nv == 6 and r.urdf_path.name == "ur10_robot.urdf"


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_with_own_data_shares_the_model_not_the_kinematics_cache(seed):
    original = robot("kinova")  # continuous joints: nq != nv
    copy = original.with_own_data()
    assert copy.model is original.model and copy.limits is original.limits
    assert copy.data is not original.data
    rng = np.random.default_rng(seed)
    q = original.integrate(original.home_q, rng.uniform(-1.0, 1.0, original.nv))
    np.testing.assert_allclose(copy.camera_pose(q).homogeneous, original.camera_pose(q).homogeneous, atol=1e-12)
    before = original.data.oMf[original.camera_frame_id].homogeneous.copy()
    copy.camera_pose_and_jacobian(copy.integrate(q, rng.uniform(-1.0, 1.0, copy.nv)))
    copy.frame_pose(copy.home_q, copy.ee_frame)
    np.testing.assert_array_equal(original.data.oMf[original.camera_frame_id].homogeneous, before)


@pytest.mark.parametrize("call", [
    lambda r, q: r.camera_pose(q),
    lambda r, q: r.camera_jacobian(q),
    lambda r, q: r.camera_pose_and_jacobian(q),
    lambda r, q: r.frame_pose(q, r.ee_frame),
    lambda r, q: r.integrate(q, np.zeros(r.nv)),
    lambda r, q: r.difference(q, r.home_q),
    lambda r, q: r.difference(r.home_q, q),
    lambda r, q: r.angles_from_q(q),
], ids=["camera_pose", "camera_jacobian", "camera_pose_and_jacobian", "frame_pose", "integrate",
        "difference_q0", "difference_q1", "angles_from_q"])
@pytest.mark.parametrize("shape", [(6,), (10,), (9, 1), ()])
def test_a_wrong_q_shape_is_a_value_error_naming_the_shapes(call, shape):
    r = robot("kinova")  # nq = 9, nv = 6: the angles (6,) are the likely mistake
    with pytest.raises(ValueError, match=rf"must have shape \(nq,\) = \(9,\), got {re.escape(str(shape))}$"):
        call(r, np.zeros(shape))


def test_a_wrong_motion_shape_is_a_value_error_naming_the_shapes():
    r = robot("kinova")
    with pytest.raises(ValueError, match=r"dq must have shape \(nv,\) = \(6,\), got \(9,\)"):
        r.integrate(r.home_q, np.zeros(9))
