"""Build a planner by name from its configuration section.

Each planner module imports :mod:`.base`; this module imports the planners, so nothing imports
back up. A new planner is added to :data:`PLANNERS` and :func:`make_planner`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..robot import RobotModel
from ..servo.mapping import CartesianLimits
from .base import Planner, PlannerSpec
from .cartesian import CartesianPlanner
from .ibvs import IBVSPlanner
from .joint import JointPlanner
from .joint_position import JointPositionPlanner

PLANNERS = ("joint", "cartesian", "ibvs", "joint-position")


@dataclass(frozen=True)
class ImageGoal:
    """What an image-feature planner (ibvs) needs of the camera and the task.

    Attributes:
        fx, fy, cx, cy: camera intrinsics (px).
        depth: the features' depth Z (m): the working distance.
        target_px: the target pixel ξ (2,) px.
        phi_target: the target angle φ* (rad).
        period: the task's symmetry period (rad).
    """

    fx: float
    fy: float
    cx: float
    cy: float
    depth: float
    target_px: tuple[float, float]
    phi_target: float = 0.0
    period: float = float(np.pi)


def make_planner(spec: PlannerSpec, robot: RobotModel, cartesian: CartesianLimits, T_R: float, T_D: float,
                 goal: ImageGoal | None = None) -> Planner:
    """The planner ``spec.name`` (one of :data:`PLANNERS`).

    Args:
        spec: the ``planner`` section (name, diffik, guard, ibvs parameters).
        robot: the servoed robot.
        cartesian: the camera's twist limits.
        T_R, T_D: controller and detection periods (s).
        goal: the camera and the image goal; needed by ``ibvs`` and ``joint-position``.

    Raises:
        ConfigError: an unknown planner name.
        TypeError: ``ibvs`` without ``goal`` (a bug of the caller).
    """
    if spec.name == "joint":
        return JointPlanner(robot, cartesian, T_R, T_D, spec.diffik, spec.guard)
    if spec.name == "cartesian":
        return CartesianPlanner(robot, cartesian, T_R, T_D, spec.diffik)
    if spec.name == "ibvs":
        if goal is None:
            raise TypeError("make_planner: the ibvs planner needs goal= (camera intrinsics, depth, target)")
        return IBVSPlanner(robot, cartesian, T_R, T_D, spec.diffik, spec.ibvs, goal)
    if spec.name == "joint-position":
        if goal is None:
            raise TypeError("make_planner: the joint-position planner needs goal= (camera intrinsics, depth, target)")
        return JointPositionPlanner(robot, cartesian, T_R, T_D, spec.diffik, spec.guard, spec.position, goal)
    raise ConfigError(f"--planner: unknown planner '{spec.name}' (known: {', '.join(PLANNERS)})")
