"""The MuJoCo world (``--world mujoco``, ``run --driver mujoco``): the model, the physics, the camera, the loop."""

from __future__ import annotations

import dataclasses
import json
import math

import cv2
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

pytest.importorskip("mujoco")

from conftest import NO_DEADLINE, arm7_args, robot             # noqa: E402
from ravs_joint.cli import main                                # noqa: E402
from ravs_joint.robot import RobotModel                        # noqa: E402
from ravs_joint.sim.mujoco.driver import MujocoRobot           # noqa: E402
from ravs_joint.sim.mujoco.model import prepared_urdf          # noqa: E402
from ravs_joint.sim.mujoco.world import build_world            # noqa: E402
from ravs_joint.sim.run import build_run, resolve_config, run_servo    # noqa: E402
from ravs_joint.sim.scene import Scene                         # noqa: E402
from ravs_joint.camera import Camera                           # noqa: E402
from ravs_joint.config import load_named                       # noqa: E402


def mujoco_built(name: str = "ur5e", **kw):
    cfg = resolve_config(robot=name, world="mujoco", **kw)
    return build_run(cfg, robot(name))


# ------------------------------------------------------------------ the model
def test_urdf_meshes_resolved_and_unreadable_ones_dropped(tmp_path):
    pkg = tmp_path / "share" / "my_robot_description"
    (pkg / "meshes").mkdir(parents=True)
    (pkg / "meshes" / "link.stl").write_bytes(b"solid x\nendsolid x\n")
    (pkg / "meshes" / "link.dae").write_text("<COLLADA/>")
    urdf = pkg / "urdf" / "r.urdf"
    urdf.parent.mkdir()
    mesh = '<{k}><geometry><mesh filename="{f}"/></geometry></{k}>'
    urdf.write_text('<robot name="r"><link name="a">'
                    + mesh.format(k="visual", f="package://my_robot_description/meshes/link.dae")
                    + mesh.format(k="collision", f="package://my_robot_description/meshes/link.stl")
                    + mesh.format(k="visual", f="../meshes/link.stl")
                    + mesh.format(k="visual", f="package://other_pkg/meshes/none.stl")
                    + '</link><mujoco><compiler meshdir="x"/></mujoco></robot>')
    text, dropped = prepared_urdf(urdf)
    assert dropped == ("package://my_robot_description/meshes/link.dae", "package://other_pkg/meshes/none.stl")
    assert text.count(str((pkg / "meshes" / "link.stl").resolve())) == 2 and ".dae" not in text
    assert 'discardvisual="false"' in text and 'fusestatic="false"' in text and 'meshdir' not in text


@pytest.mark.parametrize("name", ["ur5e", "lrmate200id7l", "panda", "so101", "xarm7"])
def test_every_kind_of_robot_loads_with_the_robot_models_kinematics(name):
    """A packaged URDF, example-robot-data's meshes (.dae visuals dropped, fingers locked), an MJCF."""
    cam = "aca2040" if name == "lrmate200id7l" else "d435"
    b = build_run(resolve_config(robot=name, camera=cam, world="mujoco"), robot(name))
    w = b.world.physics
    assert w.kinematics_error[0] < 1e-9 and w.kinematics_error[1] < 1e-9
    assert all(f.endswith(".dae") for f in w.dropped)
    m = w.model
    assert m.opt.timestep == pytest.approx(b.spec.sim.T_R / w.substeps) and m.opt.timestep <= 1e-3 + 1e-12
    assert np.all(m.body_gravcomp[1:] == 1.0)
    for i, name_ in enumerate(b.robot.joint_names):
        j = m.joint(name_).id
        assert m.jnt_actgravcomp[j] == 1
        if np.isfinite(w.effort[i]):
            assert m.jnt_actfrclimited[j] and np.allclose(m.jnt_actfrcrange[j], [-w.effort[i], w.effort[i]])
    # only the scene's geoms are in the group the wrist camera renders, never a link's
    scene = {m.geom(n).id for n in ("table", "target")}
    assert all((m.geom_group[g] == 0) == (g in scene) for g in range(m.ngeom))
    # every joint's gain is its own inertia at home over tau: a light wrist gets a small one
    assert np.all(w.kv > 0) and w.kv[-1] < 0.1 * w.kv[1]


def _chain_urdf(draw) -> tuple[str, list[float]]:
    n = draw(st.integers(3, 7))
    links, joints, home = ['<link name="base"/>'], [], []
    for i in range(n):
        mass = draw(st.sampled_from([0.0, 0.3, 2.0]))
        inertial = "" if mass == 0.0 else (f'<inertial><origin xyz="0 0 0.05"/><mass value="{mass}"/>'
                                           '<inertia ixx="0.01" iyy="0.01" izz="0.005" ixy="0" ixz="0" iyz="0"/></inertial>')
        links.append(f'<link name="l{i}">{inertial}</link>')
        xyz = " ".join(f"{v:.3f}" for v in draw(st.lists(st.floats(-0.2, 0.2), min_size=3, max_size=3)))
        rpy = " ".join(f"{v:.3f}" for v in draw(st.lists(st.floats(-1.6, 1.6), min_size=3, max_size=3)))
        axis = draw(st.sampled_from(["1 0 0", "0 1 0", "0 0 1", "0.6 0 0.8"]))
        kind = draw(st.sampled_from(["revolute", "continuous", "prismatic"])) if i else "revolute"
        lim = {"revolute": '<limit lower="-2" upper="2" velocity="2" effort="40"/>',
               "prismatic": '<limit lower="-0.1" upper="0.1" velocity="0.2" effort="100"/>',
               "continuous": '<limit velocity="2" effort="10"/>'}[kind]
        parent = "base" if i == 0 else f"l{i - 1}"
        joints.append(f'<joint name="j{i}" type="{kind}"><parent link="{parent}"/><child link="l{i}"/>'
                      f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>{lim}</joint>')
        home.append(draw(st.floats(-0.05, 0.05)) if kind == "prismatic" else draw(st.floats(-1.0, 1.0)))
    links.append('<link name="tool"/>')
    joints.append(f'<joint name="tool_joint" type="fixed"><parent link="l{n - 1}"/><child link="tool"/>'
                  '<origin xyz="0 0 0.1" rpy="0.3 0 0"/></joint>')
    return f'<robot name="chain">{"".join(links)}{"".join(joints)}</robot>', home


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_random_chains_have_the_same_kinematics_in_mujoco(tmp_path, data):
    text, home = _chain_urdf(data.draw)
    path = tmp_path / "chain.urdf"
    path.write_text(text)
    rm = RobotModel(path, "tool", home=home, default_limits=True, camera_mount=(0.01, 0.02, 0.03, 0.1, 0.2, 0.3))
    camera = Camera.from_config(load_named("cameras", "d435"))
    pose = rm.camera_pose(rm.home_q)
    scene = Scene.place(pose, camera, 0.3, np.array([320.0, 240.0]), 0.0, (0.0, 0.0, 0.0), (0.04, 0.02))
    from ravs_joint.sim.render import Renderer
    w = build_world(rm, scene, Renderer(scene, "dsub", texture_px=64), camera, 0.3, 0.002, render=False)
    assert w.kinematics_error[0] < 1e-9 and w.kinematics_error[1] < 1e-9
    assert np.all(w.model.body_mass[1:] >= 0.01 - 1e-12)          # links without an inertial: the documented bound


# ------------------------------------------------------------------ the physics
def test_velocity_actuators_track_each_joint_and_hold_it_against_gravity():
    b = mujoco_built()
    drv = MujocoRobot(b.world.physics)
    T_R, nv = drv.T_R, drv.robot.nv
    cmd = np.array([0.2, -0.2, 0.3, -0.3, 0.4, -0.4])[:nv]
    errs = []
    for k in range(int(0.15 / T_R)):
        drv.send_velocity(cmd)
        errs.append(np.abs(drv.velocity - cmd))
    settled = np.array(errs[int(0.05 / T_R):])
    assert settled.max() < 1e-3, settled.max(axis=0)        # within 1e-3 rad/s after 50 ms, the light wrist included
    for _ in range(int(0.1 / T_R)):
        drv.send_velocity(np.zeros(nv))
    before = drv.angles.copy()
    for _ in range(int(0.2 / T_R)):
        drv.send_velocity(np.zeros(nv))
    assert np.abs(drv.angles - before).max() < 1e-6        # at rest, gravity compensated: no sag
    assert drv.report()["torque_ratio_max"] < 1.0


def test_torque_limit_bounds_the_actuators():
    b = mujoco_built()
    w = b.world.physics
    drv = MujocoRobot(w)
    drv.send_velocity(np.zeros(b.robot.nv))
    hold = abs(drv.data.qfrc_actuator[w.dof_adr[1]])             # what holding the shoulder at home takes
    assert hold > 1.0
    w.model.jnt_actfrcrange[w.model.joint(b.robot.joint_names[1]).id] = [-0.3 * hold, 0.3 * hold]
    drv = MujocoRobot(w)
    for _ in range(100):
        drv.send_velocity(np.zeros(b.robot.nv))
    tau = drv.data.qfrc_actuator[w.dof_adr[1]]
    assert abs(tau) <= 0.3 * hold + 1e-9 and abs(drv.velocity[1]) > 0.01    # saturated: the shoulder sags


# ------------------------------------------------------------------ the camera
def test_mujoco_image_is_the_scenes_image_to_a_tenth_of_a_pixel():
    b = mujoco_built(task="dsub", scene="clutter", detector="cnn", overrides=["sim.mujoco.noise=false"])
    w, spec = b.world, b.spec
    drv, frames = w.physics.start()
    frame = frames.grab()
    home = b.robot.camera_pose(b.robot.home_q)
    look = w.physics.look
    flat = dataclasses.replace(look, look=dataclasses.replace(look.look, shadow=0.0, noise=0.0))   # MuJoCo casts no shadow
    ref = flat.render(spec.camera, home)
    assert np.allclose(frame.truth.as_array(), w.scene.truth_obb(home, spec.camera).as_array(), atol=1e-9)   # MuJoCo's pose
    cx, cy = int(frame.truth.cx), int(frame.truth.cy)            # the target's neighbourhood: where the precision counts
    crop = (slice(max(cy - 64, 0), cy + 64), slice(max(cx - 64, 0), cx + 64))
    g = [cv2.cvtColor(im[crop], cv2.COLOR_BGR2GRAY).astype(np.float64) for im in (frame.image, ref)]
    (du, dv), _ = cv2.phaseCorrelate(g[0], g[1], cv2.createHanningWindow(g[0].shape[::-1], cv2.CV_64F))
    assert math.hypot(du, dv) < 0.1, (du, dv)
    assert np.abs(frame.image.astype(int) - ref.astype(int)).mean() < 8
    assert frames.report()["frames_rendered"] == 1
    frames.close()


# ------------------------------------------------------------------ the loop
def test_servo_in_mujoco_converges_with_the_cnn_within_every_limit(tmp_path):
    assert main(["servo", "--world", "mujoco", "--robot", "ur5e", "--detector", "cnn", "--scene", "clutter",
                 "--index", "3", "--duration", "4", "--out", str(tmp_path / "r"), "--quiet"]) == 0
    r = json.loads((tmp_path / "r" / "run.json").read_text())
    f = r["final_error"]
    assert r["converged"] and math.hypot(f["dx_mm"], f["dy_mm"]) < 0.3 and abs(f["dphi_deg"]) < 0.2
    assert max(r["limit_ratios"].values()) <= 1 + 1e-6
    ph = r["physics"]
    assert r["world"] == "mujoco" and ph["frames_rendered"] > 0 and ph["render_ms"]["median"] > 0
    assert ph["velocity_error_rad_s"]["max"] < 0.1 and r["sim"]["world"] == "mujoco" and r["sim"]["mujoco"]["tau"] > 0


def test_servo_in_mujoco_with_a_robot_only_a_urdf_describes():
    cfg = resolve_config(**arm7_args(), detector="oracle", index=7, duration=4.0, world="mujoco")
    s, res = run_servo(cfg)
    f = s["final_error"]
    assert s["converged"] and math.hypot(f["dx_mm"], f["dy_mm"]) < 0.3 and abs(f["dphi_deg"]) < 0.2
    assert max(s["limit_ratios"].values()) <= 1 + 1e-6
    assert s["physics"]["frames_rendered"] == 0                   # the oracle needs no image: nothing rendered


def test_run_driver_mujoco_in_real_time(tmp_path):
    assert main(["run", "--driver", "mujoco", "--robot", "ur5e", "--duration", "3.5", *NO_DEADLINE,
                 "--out", str(tmp_path / "rt"), "--quiet"]) == 0
    r = json.loads((tmp_path / "rt" / "run.json").read_text())
    assert r["realtime_loop"]["driver"] == "mujoco" and r["ended"] == "completed"
    assert max(r["limit_ratios"].values()) <= 1 + 1e-6
    assert r["final_error"]["px"] < 1.0          # from 70 mm (about 140 px) away: MuJoCo's arm reached the target


def test_run_on_mujocos_physics_and_mujocos_camera_in_real_time(tmp_path, capsys):
    """All OpenGL on the source's own thread: made before the clock starts, freed at the end."""
    assert main(["run", "--driver", "mujoco", "--camera-source", "mujoco", "--robot", "ur5e", "--detector", "cnn",
                 "--duration", "3.5", *NO_DEADLINE, "--out", str(tmp_path / "rt"), "--quiet"]) == 0
    r = json.loads((tmp_path / "rt" / "run.json").read_text())
    assert r["realtime_loop"]["camera_source"] == "mujoco" and max(r["limit_ratios"].values()) <= 1 + 1e-6
    assert r["ended"] == "completed" and r["final_error"]["px"] < 1.0, (r["ended"], r["final_error"])
    assert main(["run", "--driver", "sim", "--camera-source", "mujoco", "--robot", "ur5e", "--detector", "cnn",
                 "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "needs --driver mujoco" in err[0], err


@pytest.mark.parametrize("extra, says", [
    (["--fault", "dropout:1:0.5"], "faults are injected in the kinematic world only"),
    (["--set", "sim.lag_tau=0.01"], "are the kinematic world's"),
    (["--set", "sim.mujoco.tau=-1"], "sim.mujoco.tau"),
    (["--set", "sim.mujoco.noise=1"], "sim.mujoco.noise"),
])
def test_bad_mujoco_input_is_one_line(tmp_path, capsys, extra, says):
    assert main(["servo", "--world", "mujoco", "--robot", "ur5e", "--out", str(tmp_path / "x"), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and says in err[0], err
    assert not (tmp_path / "x").exists()


def test_unknown_world_is_one_line(tmp_path, capsys):
    assert main(["servo", "--robot", "ur5e", "--set", "sim.world=gazebo", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown world 'gazebo'" in err[0] and "kinematic, mujoco" in err[0], err


def test_bag_of_a_mujoco_run_is_written_live_and_not_replayed(tmp_path, capsys):
    out = tmp_path / "b"
    assert main(["servo", "--world", "mujoco", "--robot", "ur5e", "--detector", "oracle", "--duration", "0.5", "--bag",
                 "--out", str(out), "--quiet"]) == 0
    from rosbags.highlevel import AnyReader
    with AnyReader([out / "run.mcap"]) as reader:
        topics = {c.topic for c in reader.connections}
    assert "/joint_states" in topics and any("image" in t for t in topics), topics
    assert main(["export-bag", str(out), "--out", str(tmp_path / "x.mcap")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "mujoco world cannot be replayed" in err[0], err


def test_without_mujoco_the_world_is_refused_in_one_line(tmp_path, capsys, monkeypatch):
    import sys
    monkeypatch.setitem(sys.modules, "mujoco", None)          # import mujoco now raises ImportError
    assert main(["servo", "--world", "mujoco", "--robot", "ur5e", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install 'ravs-joint[mujoco]'" in err[0], err
