"""The robot layer: any URDF through Pinocchio, with a camera frame and per-joint limits.

* :mod:`.urdf`: resolving a URDF source, parsing it, locking joints, the joint kinds;
* :mod:`.limits`: :class:`JointLimits` and the merging of the URDF's limits with the YAML's;
* :mod:`.tilt`: the home camera's tilt from straight down (gravity), refused above 2 deg;
* :mod:`.model`: :class:`RobotModel` (construction, home check, kinematics, ``describe``).

Every name of the former single module ``ravs_joint.robot`` is importable from here.
"""

from __future__ import annotations

from ..config import URDF_DIR
from ..errors import ConfigError, RobotModelError
from ..transforms import pose_from_xyzrpy
from .limits import DEFAULT_ACCEL_PER_VEL, DEFAULT_JERK_PER_ACCEL, JointLimits
from .model import CAMERA_FRAME, MIN_DOF, RobotModel
from .urdf import resolve_urdf

__all__ = [
    "CAMERA_FRAME",
    "DEFAULT_ACCEL_PER_VEL",
    "DEFAULT_JERK_PER_ACCEL",
    "MIN_DOF",
    "URDF_DIR",
    "ConfigError",
    "JointLimits",
    "RobotModel",
    "RobotModelError",
    "pose_from_xyzrpy",
    "resolve_urdf",
]
