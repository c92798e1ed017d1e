"""Planners: the paper's Cartesian one, this project's joint one, the IBVS baseline, the limit
guard, differential kinematics, status codes."""

from .base import (DiffIKParams, GuardParams, IBVSParams, Planner, PlannerSpec, ReplanInput, ReplanResult,
                   cartesian_limits_from_config)
from .factory import PLANNERS, ImageGoal, make_planner
from .frontend import FrontEndOutput, ServoFrontEnd, ServoParams
from .limits import RATIO_TOLERANCE, LimitRatios, limit_ratios
from .status import EventLog, Status

__all__ = ["PLANNERS", "DiffIKParams", "GuardParams", "IBVSParams", "ImageGoal", "Planner", "PlannerSpec",
           "ReplanInput", "ReplanResult", "cartesian_limits_from_config", "make_planner", "FrontEndOutput", "ServoFrontEnd",
           "ServoParams", "RATIO_TOLERANCE", "LimitRatios", "limit_ratios", "EventLog", "Status"]
