"""The MuJoCo world of a run: the robot's model, the scene and the wrist camera, compiled once.

:func:`build_world` makes a :class:`MujocoWorld` from the run's robot, scene and look; each run
then :meth:`~MujocoWorld.start`\\ s a fresh :class:`~.driver.MujocoRobot` and
:class:`~.frames.MujocoFrames` from it. Once compiled, the camera's pose in MuJoCo is checked
against the :class:`~ravs_joint.robot.RobotModel`'s camera frame at home and at random
configurations: the two models must have the same kinematics (to 1e-6 m and 1e-6 rad), or the
ground truth of one would not be the other's.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
import pinocchio as pin

from ...camera import Camera
from ...errors import ConfigError
from ...robot import RobotModel
from ..render import Renderer
from ..scene import Scene
from .model import Physics, add_actuators, configure, joint_effort, robot_spec
from .scene import add_camera, add_scene

#: The largest disagreement of MuJoCo's camera pose from Pinocchio's accepted (m, rad).
KINEMATICS_TOL = 1e-6


@dataclass
class MujocoWorld:
    """A compiled MuJoCo model of the robot in its scene.

    Attributes:
        robot: the robot model; ``T_R`` the controller period (s); ``substeps`` physics steps per period.
        model: the ``mujoco.MjModel``.
        home_qpos: MuJoCo's ``qpos`` at the robot's home (locked joints at their positions).
        qpos_adr, dof_adr, actuators: per servoed joint (:class:`RobotModel` order), its ``qpos``
            and ``qvel`` index and its velocity actuator's index.
        kv: the actuators' gains (nv,) N m s/rad; ``effort`` the torque limits (nv,), inf when none.
        camera_id: the wrist camera's MuJoCo id.
        scene, camera, look: the scene, the camera model and the renderer whose table and objects
            the world's textures are (its sensor noise is added to the frames).
        physics: the ``sim.mujoco`` settings.
        render: frames carry MuJoCo's images (False for a detector that needs none).
        dropped: mesh files left out of the model.
        kinematics_error: the largest distance (m) and angle (rad) of MuJoCo's camera pose from
            the robot model's over the configurations checked (:func:`kinematics_error`).
    """

    robot: RobotModel
    T_R: float
    substeps: int
    model: Any
    home_qpos: np.ndarray
    qpos_adr: np.ndarray
    dof_adr: np.ndarray
    actuators: np.ndarray
    kv: np.ndarray
    effort: np.ndarray
    camera_id: int
    scene: Scene
    camera: Camera
    look: Renderer
    physics: Physics
    render: bool = True
    dropped: tuple[str, ...] = ()
    kinematics_error: tuple[float, float] = (0.0, 0.0)

    def start(self) -> tuple[Any, Any]:
        """A fresh robot at home and its camera's frames (images when :attr:`render`)."""
        from .driver import MujocoRobot
        from .frames import MujocoFrames
        driver = MujocoRobot(self)
        frames = MujocoFrames(self.camera, self.scene, driver, self.look if self.render else None, self.physics.noise)
        return driver, frames

    def new_data(self) -> Any:
        """A fresh ``mujoco.MjData`` at home, at rest, its kinematics computed."""
        import mujoco
        d = mujoco.MjData(self.model)
        d.qpos[:] = self.home_qpos
        mujoco.mj_forward(self.model, d)
        return d

    def describe(self) -> dict[str, Any]:
        """What run.json records of the model: step, gains, limits, dropped meshes."""
        return {"timestep": float(self.model.opt.timestep), "substeps": self.substeps,
                "kv": self.kv.tolist(), "effort": [float(e) if np.isfinite(e) else None for e in self.effort],
                "tau": self.physics.tau, "dropped_meshes": list(self.dropped),
                "kinematics_error": {"m": self.kinematics_error[0], "rad": self.kinematics_error[1]},
                "gl": os.environ.get("MUJOCO_GL", "")}


def require_mujoco() -> None:
    """Refuse in one line when MuJoCo is not installed.

    Raises:
        ConfigError: ``--world mujoco needs MuJoCo (...): pip install 'ravs-joint[mujoco]'``.
    """
    try:
        import mujoco  # noqa: F401
    except ImportError as exc:
        raise ConfigError(f"--world mujoco needs MuJoCo ({exc}): pip install 'ravs-joint[mujoco]'") from None


def build_world(robot: RobotModel, scene: Scene, look: Renderer, camera: Camera, working_distance: float,
                T_R: float, physics: Physics = Physics(), lock: Mapping[str, float | None] | None = None,
                render: bool = True) -> MujocoWorld:
    """Compile the robot (:mod:`.model`), the scene and the camera (:mod:`.scene`) into a
    :class:`MujocoWorld`.

    Raises:
        ConfigError: MuJoCo is missing or cannot load the robot, or its kinematics disagree with
            the robot model's.
    """
    require_mujoco()
    rs = robot_spec(robot, lock)
    spec = rs.spec
    substeps = configure(spec, robot, physics, T_R)
    add_scene(spec, scene, look, camera, working_distance)
    m0 = spec.compile()
    qadr = np.array([m0.joint(n).qposadr[0] for n in robot.joint_names])
    vadr = np.array([m0.joint(n).dofadr[0] for n in robot.joint_names])
    home = m0.qpos0.copy()
    for name, value in rs.locked.items():
        home[m0.joint(name).qposadr[0]] = value
    home[qadr] = robot.home_angles
    body, in_body = _camera_mount(robot, m0, home)
    add_camera(spec, camera, body, in_body)
    kv = add_actuators(spec, robot, physics, m0, home, vadr)
    try:
        model = spec.compile()
    except Exception as exc:
        raise ConfigError(f"MuJoCo cannot compile {robot.name}: {str(exc).strip().splitlines()[0]}") from None
    acts = np.array([model.actuator(f"velocity:{n}").id for n in robot.joint_names])
    cam = model.camera("wrist").id
    err = kinematics_error(robot, model, home, qadr, cam)
    if err[0] > KINEMATICS_TOL or err[1] > KINEMATICS_TOL:
        raise ConfigError(f"MuJoCo's model of {robot.name} puts the camera {err[0] * 1e3:.3g} mm and "
                          f"{np.rad2deg(err[1]):.3g} deg from Pinocchio's: the two read the file differently")
    return MujocoWorld(robot, float(T_R), substeps, model, home, qadr, vadr, acts, kv, joint_effort(robot), cam,
                       scene, camera, look, physics, render, rs.dropped, err)


def _camera_mount(robot: RobotModel, m: Any, home: np.ndarray) -> tuple[str, pin.SE3]:
    """The MuJoCo body carrying the camera (its frame's parent joint's body) and the camera's
    optical frame in that body's frame, from the two models at home."""
    import mujoco
    pj = robot.model.frames[robot.camera_frame_id].parentJoint
    if pj == 0:
        return "world", robot.camera_pose(robot.home_q)
    bid = int(m.jnt_bodyid[m.joint(robot.model.names[pj]).id])
    d = mujoco.MjData(m)
    d.qpos[:] = home
    mujoco.mj_kinematics(m, d)
    X_body = pin.SE3(d.xmat[bid].reshape(3, 3).copy(), d.xpos[bid].copy())
    return m.body(bid).name, X_body.actInv(robot.camera_pose(robot.home_q))


def kinematics_error(robot: RobotModel, model: Any, home: np.ndarray, qadr: np.ndarray, cam: int,
                     samples: int = 4, seed: int = 0) -> tuple[float, float]:
    """The largest distance (m) and angle (rad) between MuJoCo's camera pose and Pinocchio's, at
    home and at ``samples`` random configurations within the joint limits (±1 rad around home
    for unlimited joints)."""
    import mujoco
    from .scene import CV_TO_MJ
    d = mujoco.MjData(model)
    rng = np.random.default_rng(seed)
    lim = robot.limits
    lo = np.where(np.isfinite(lim.lower), lim.lower, robot.home_angles - 1.0)
    hi = np.where(np.isfinite(lim.upper), lim.upper, robot.home_angles + 1.0)
    worst = [0.0, 0.0]
    for k in range(samples + 1):
        angles = robot.home_angles if k == 0 else rng.uniform(lo, hi)
        d.qpos[:] = home
        d.qpos[qadr] = angles
        mujoco.mj_kinematics(model, d)
        mujoco.mj_camlight(model, d)
        R = d.cam_xmat[cam].reshape(3, 3) @ CV_TO_MJ
        ref = robot.camera_pose(robot.q_from_angles(angles))
        worst[0] = max(worst[0], float(np.linalg.norm(d.cam_xpos[cam] - ref.translation)))
        worst[1] = max(worst[1], float(np.linalg.norm(pin.log3(ref.rotation.T @ R))))
    return worst[0], worst[1]
