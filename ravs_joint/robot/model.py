"""RobotModel: any URDF through Pinocchio, with a camera frame and per-joint limits.

What it does (it is the package's one robot layer: the planners and the simulator see a robot
only through it; the limits it merges are the limits as the controller sees them, against which
the finite differences of the commanded velocities are checked):

* loads a URDF from a file, from the package's ``urdf/`` folder, or from example-robot-data
  (``erd:<path inside its robots/ folder>`` or a loader name such as ``panda``), see
  :mod:`.urdf`;
* locks named joints at given positions (grippers, fingers) with ``pin.buildReducedModel``;
* adds the camera optical frame ``camera`` on the end-effector frame through the hand-eye mount;
* merges the limits (:mod:`.limits`): URDF position and velocity, YAML velocity override, YAML
  acceleration and jerk (URDFs have none: a robot without them is refused unless documented
  defaults are asked for);
* handles continuous joints (``nq != nv``): configurations are Pinocchio ``q`` (size ``nq``),
  motions are size ``nv``; :meth:`RobotModel.integrate` / :meth:`RobotModel.difference` wrap
  ``pin.integrate`` / ``pin.difference``, and :meth:`RobotModel.q_from_angles` turns one angle
  per joint (rad, what a user writes) into ``q``;
* refuses what it cannot servo with one clear line (:class:`RobotModelError`).

Twists and Jacobians are in the camera frame (Pinocchio ``LOCAL``), linear part first. The
kinematics methods check the shape of ``q`` (``(nq,)``) and raise ``ValueError`` naming it.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import pinocchio as pin

from ..config import boolean
from ..errors import ConfigError, RobotModelError
from ..transforms import pose_from_xyzrpy
from .mjcf import is_mjcf
from .limits import JointLimits, merge_limits, velocity_warning
from .tilt import Tilt, camera_tilt, gravity_direction
from .urdf import joint_table, lock_joints, parse_robot, resolve_urdf

CAMERA_FRAME = "camera"
#: The visual task moves the camera in x, y and about its optical axis: fewer DoF cannot do it.
MIN_DOF = 3


class RobotModel:
    """A servoable robot: Pinocchio model with a camera frame, limits and a home configuration.

    Args:
        urdf: URDF source (see :func:`resolve_urdf`), or an MJCF file (root element ``<mujoco>``,
            :func:`.mjcf.parse_mjcf`).
        ee_frame: name of the frame the camera is mounted on.
        camera_mount: camera optical frame in ``ee_frame``: ``pin.SE3`` or
            ``(x, y, z, roll, pitch, yaw)`` in m and rad.
        lock: joint name -> locked position (rad or m; None: 0, or the middle of a range without
            0), removed from the servoed model.
        joint_limits: joint name -> ``{velocity, acceleration, jerk, lower, upper}`` (rad/s,
            rad/s², rad/s³, rad): ``velocity`` overrides the URDF's; ``lower``/``upper`` may
            narrow the URDF's position range (software limits), never widen it.
        home: home joint angles, one value per joint of the servoed model (rad; a continuous
            joint's angle), or None for the neutral configuration.
        default_limits: opt into the documented default acceleration and jerk limits
            (``DEFAULT_ACCEL_PER_VEL``, ``DEFAULT_JERK_PER_ACCEL``) for joints that have none.
        name: a label for messages and reports.
        gravity: the direction of gravity in the base frame (3 numbers; None: −z), which the
            camera must look along at home (:mod:`.tilt`).
        limits_documented: the robot config documents its limits (``limits_source``): its URDF
            velocities are not warned about (:meth:`limit_warning`).

    Raises:
        RobotModelError: the URDF cannot be parsed, a frame or joint is unknown, a limit is
            missing or not positive, the home configuration is malformed or outside the
            limits, a joint type cannot be servoed, or the model has fewer than 3 DoF.

    The Pinocchio model, the limits and the home configuration are read-only once built; the
    ``pin.Data`` (kinematics cache) is not: see :meth:`with_own_data`.
    """

    def __init__(
        self,
        urdf: str | Path,
        ee_frame: str,
        *,
        camera_mount: pin.SE3 | Sequence[float] | None = None,
        lock: Mapping[str, float | None] | None = None,
        joint_limits: Mapping[str, Mapping[str, Any]] | None = None,
        home: Sequence[float] | None = None,
        default_limits: bool = False,
        name: str | None = None,
        gravity: Sequence[float] | None = None,
        limits_documented: bool = False,
    ) -> None:
        self.urdf_path = resolve_urdf(urdf)
        self.name = name or self.urdf_path.stem
        self.gravity = gravity_direction(gravity)
        self.limits_documented = limits_documented
        self.model = lock_joints(parse_robot(self.urdf_path), dict(lock or {}), self.urdf_path.name)
        m = self.model
        if not m.existFrame(ee_frame):
            frames = [f.name for f in m.frames if f.type in (pin.FrameType.BODY, pin.FrameType.FIXED_JOINT, pin.FrameType.OP_FRAME)]
            raise RobotModelError(f"unknown ee frame '{ee_frame}' in {self.urdf_path.name} (frames: {', '.join(frames[-8:])})")
        self.ee_frame = ee_frame
        self.joint_names, self._kinds = joint_table(m)
        if m.nv < MIN_DOF:
            raise RobotModelError(f"{self.name}: {m.nv} DoF after locking; the task needs at least {MIN_DOF} (x, y, yaw)")
        self.camera_mount = _mount_pose(camera_mount)
        ee_id = _frame_id(m, ee_frame, self.urdf_path.name)
        ee = m.frames[ee_id]
        if m.existFrame(CAMERA_FRAME):
            raise RobotModelError(f"{self.urdf_path.name} already has a frame named '{CAMERA_FRAME}': the camera frame "
                                  "needs that name (rename the URDF's link or joint)")
        self.camera_frame_id = m.addFrame(
            pin.Frame(CAMERA_FRAME, ee.parentJoint, ee_id, ee.placement * self.camera_mount, pin.FrameType.OP_FRAME))
        self._q_shape = (m.nq,)
        self._v_shape = (m.nv,)
        self.data = m.createData()
        self.limits = merge_limits(m, self.joint_names, self._kinds, dict(joint_limits or {}), default_limits)
        self.home_angles = self._check_home(home)
        self.home_q = self.q_from_angles(self.home_angles)

    def with_own_data(self) -> "RobotModel":
        """A shallow copy with its own ``pin.Data`` (``self.model.createData()``).

        One pin.Data per consumer: a planner, a frame source and a recorder each call this so
        none of them changes another's kinematics cache. The copy shares everything else (the
        Pinocchio model, the limits, the home configuration, the names), all read-only.
        """
        other = copy.copy(self)
        other.data = self.model.createData()
        return other

    # ------------------------------------------------------------------ construction helpers
    def _check_home(self, home: Sequence[float] | None) -> np.ndarray:
        lim = self.limits
        if home is None:
            angles = np.zeros(self.nv)
            for i in range(self.nv):
                if not lim.continuous[i] and not (lim.lower[i] <= 0.0 <= lim.upper[i]):
                    angles[i] = 0.5 * (lim.lower[i] + lim.upper[i])
            return angles
        try:
            angles = np.asarray(home, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise RobotModelError(f"home configuration must be numbers, got {home!r}") from None
        if angles.shape != (self.nv,):
            raise RobotModelError(
                f"home configuration has {angles.size} values, the servoed model has {self.nv} joints ({', '.join(self.joint_names)})")
        if not np.all(np.isfinite(angles)):
            raise RobotModelError("home configuration must be finite")
        outside = [f"{n}={a:.4f} not in [{lo:.4f}, {hi:.4f}]" for n, a, lo, hi in
                   zip(self.joint_names, angles, lim.lower, lim.upper) if not (lo <= a <= hi)]
        if outside:
            raise RobotModelError(f"home configuration outside the joint limits: {'; '.join(outside)}")
        return angles

    # ------------------------------------------------------------------ from configuration
    @classmethod
    def from_config(cls, cfg: Mapping[str, Any]) -> "RobotModel":
        """Build from a robot configuration mapping (``configs/robots/*.yaml`` schema).

        Keys: ``urdf`` or ``mjcf`` (an MJCF file, checked to be one), ``ee_frame``, ``camera_mount`` (6 numbers), ``lock``, ``home_q``,
        ``joints`` (per-joint limits), ``default_limits`` (true or false, nothing else: a
        misspelt ``flase`` must not opt into the defaults), ``name``. Other keys (``T_R``,
        ``cartesian``, ``servo``, ``description``, ``limits_source``) belong to other modules.
        """
        if bool(cfg.get("urdf")) == bool(cfg.get("mjcf")):
            raise RobotModelError("robot config: give one of 'urdf' and 'mjcf'" if cfg.get("urdf") else
                                  "robot config: missing 'urdf' (or 'mjcf')")
        if not cfg.get("ee_frame"):
            raise RobotModelError("robot config: missing 'ee_frame'")
        for key, what in (("urdf", "a URDF file or name"), ("mjcf", "an MJCF file"), ("ee_frame", "a frame name of the URDF"), ("name", "a label")):
            if cfg.get(key) is not None and not isinstance(cfg[key], (str, Path)):
                raise RobotModelError(f"robot config: '{key}' must be {what} (text), got {cfg[key]!r}")
        for key in ("lock", "joints"):
            if cfg.get(key) is not None and not isinstance(cfg[key], Mapping):
                raise RobotModelError(f"robot config: '{key}' must be a mapping of joint names, got {cfg[key]!r}")
        joints = cfg.get("joints") or {}
        if not isinstance(joints, Mapping) or not all(isinstance(v, Mapping) for v in joints.values()):
            raise RobotModelError("robot config: 'joints' must map joint names to {velocity, acceleration, jerk}")
        default_limits = boolean(cfg.get("default_limits", False), "robot.default_limits")
        source = cfg.get("urdf") or cfg["mjcf"]
        if cfg.get("mjcf") and not is_mjcf(resolve_urdf(source)):
            raise RobotModelError(f"robot config: mjcf {source} is not an MJCF file (its root element is not <mujoco>)")
        return cls(source, cfg["ee_frame"], camera_mount=cfg.get("camera_mount"), lock=cfg.get("lock") or {},
                   joint_limits=joints, home=cfg.get("home_q"), default_limits=default_limits, name=cfg.get("name"),
                   gravity=cfg.get("gravity"), limits_documented=bool(cfg.get("limits_source")))

    def home_tilt(self) -> Tilt:
        """The home camera's optical axis (+z) from straight down (along :attr:`gravity`), deg."""
        return camera_tilt(self.camera_pose(self.home_q).rotation[:, 2], self.gravity)

    def limit_warning(self) -> str | None:
        """One line on the URDF velocity limits implausible for an arm (above 2π rad/s), unless
        the robot config documents its limits; None when there is nothing to say."""
        return None if self.limits_documented else velocity_warning(self.limits, self.name)

    # ------------------------------------------------------------------ kinematics
    @property
    def joint_kinds(self) -> tuple[str, ...]:
        """The kind of each joint after locking, in model order: ``revolute``, ``prismatic`` or ``continuous``."""
        return self._kinds

    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def nv(self) -> int:
        return self.model.nv

    def _shape_error(self, what: str, value: Any, size: str) -> ValueError:
        """The error of a wrong-shaped ``q`` (``size`` ``nq``) or motion (``nv``), naming both shapes."""
        expected = self._q_shape if size == "nq" else self._v_shape
        return ValueError(f"{what} must have shape ({size},) = {expected}, got {np.shape(value)}")

    def q_from_angles(self, angles: np.ndarray) -> np.ndarray:
        """Pinocchio configuration ``q`` (nq,) from one value per joint ``angles`` (nv,), rad or m."""
        angles = np.asarray(angles, dtype=float)
        if angles.shape != self._v_shape:
            raise ValueError(f"angles must have shape ({self.nv},), got {angles.shape}")
        if self.model.nq == self.model.nv:
            return angles.copy()
        return pin.integrate(self.model, pin.neutral(self.model), angles)

    def angles_from_q(self, q: np.ndarray) -> np.ndarray:
        """One value per joint (nv,) from ``q`` (nq,): continuous joints as atan2 in (-π, π]."""
        if np.shape(q) != self._q_shape:
            raise self._shape_error("q", q, "nq")
        return pin.difference(self.model, pin.neutral(self.model), np.asarray(q, dtype=float))

    def integrate(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """``q ⊕ dq``: configuration (nq,) after the motion ``dq`` (nv,) (``pin.integrate``)."""
        if np.shape(q) != self._q_shape:
            raise self._shape_error("q", q, "nq")
        if np.shape(dq) != self._v_shape:
            raise self._shape_error("dq", dq, "nv")
        return pin.integrate(self.model, q, dq)

    def difference(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """Motion (nv,) from ``q0`` to ``q1`` (both (nq,), ``pin.difference``)."""
        if np.shape(q0) != self._q_shape:
            raise self._shape_error("q0", q0, "nq")
        if np.shape(q1) != self._q_shape:
            raise self._shape_error("q1", q1, "nq")
        return pin.difference(self.model, q0, q1)

    def camera_pose(self, q: np.ndarray) -> pin.SE3:
        """Pose of the camera optical frame in the base frame at ``q`` (nq,)."""
        if np.shape(q) != self._q_shape:
            raise self._shape_error("q", q, "nq")
        pin.forwardKinematics(self.model, self.data, q)
        return pin.SE3(pin.updateFramePlacement(self.model, self.data, self.camera_frame_id))

    def frame_pose(self, q: np.ndarray, frame: str) -> pin.SE3:
        """Pose of any frame of the model in the base frame at ``q`` (nq,)."""
        if np.shape(q) != self._q_shape:
            raise self._shape_error("q", q, "nq")
        pin.framesForwardKinematics(self.model, self.data, q)
        return pin.SE3(self.data.oMf[self.model.getFrameId(frame)])

    def camera_jacobian(self, q: np.ndarray) -> np.ndarray:
        """Camera-frame (LOCAL) Jacobian (6, nv) at ``q`` (nq,): twist ``[v; ω]`` of the camera = J @ q̇."""
        if np.shape(q) != self._q_shape:
            raise self._shape_error("q", q, "nq")
        return pin.computeFrameJacobian(self.model, self.data, q, self.camera_frame_id, pin.ReferenceFrame.LOCAL)

    def camera_pose_and_jacobian(self, q: np.ndarray) -> tuple[pin.SE3, np.ndarray]:
        """Both of the above with one kinematics pass."""
        if np.shape(q) != self._q_shape:
            raise self._shape_error("q", q, "nq")
        pin.computeJointJacobians(self.model, self.data, q)  # also the joint placements
        M = pin.updateFramePlacement(self.model, self.data, self.camera_frame_id)
        J = pin.getFrameJacobian(self.model, self.data, self.camera_frame_id, pin.ReferenceFrame.LOCAL)
        return pin.SE3(M), J

    def describe(self) -> dict[str, Any]:
        """Facts printed by ``check-robot`` and stored in run.json."""
        pose, J = self.camera_pose_and_jacobian(self.home_q)
        sv = np.linalg.svd(J, compute_uv=False)
        return {
            "name": self.name,
            "urdf": str(self.urdf_path),
            "ee_frame": self.ee_frame,
            "dof": self.nv,
            "nq": self.nq,
            "joints": list(self.joint_names),
            "home_q": self.home_angles.tolist(),
            "camera_position": pose.translation.tolist(),
            "camera_z_axis": pose.rotation[:, 2].tolist(),
            "gravity": self.gravity.tolist(),
            "camera_tilt_deg": camera_tilt(pose.rotation[:, 2], self.gravity).as_dict(),
            "limits_defaulted": list(self.limits.defaulted),
            "jacobian_condition": float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf"),
            "jacobian_sigma_min": float(sv[-1]),
        }


def _frame_id(m: pin.Model, name: str, urdf_name: str) -> int:
    """The id of the frame ``name`` of ``m``: the link's when a joint or Pinocchio's root frame
    (``universe``) has the same name, else a refusal (``pin.Model.getFrameId`` raises then)."""
    ids = [i for i, f in enumerate(m.frames) if f.name == name]
    if len(ids) > 1:
        ids = [i for i in ids if m.frames[i].type == pin.FrameType.BODY]
    if len(ids) != 1:
        raise RobotModelError(f"ee frame '{name}' is ambiguous in {urdf_name}: several frames of that name and none "
                              "or several of them a link; rename them in the URDF")
    return ids[0]


def _mount_pose(camera_mount: pin.SE3 | Sequence[float] | None) -> pin.SE3:
    """The camera optical frame in the ee frame: identity, an SE3, or ``(x, y, z, roll, pitch, yaw)``."""
    if camera_mount is None:
        return pin.SE3.Identity()
    if isinstance(camera_mount, pin.SE3):
        return camera_mount
    try:
        return pose_from_xyzrpy(camera_mount, what="camera mount")
    except ConfigError as exc:
        raise RobotModelError(str(exc)) from None
