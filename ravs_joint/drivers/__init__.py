"""Robot drivers for real hardware, behind the :class:`~ravs_joint.core.protocols.RobotDriver`
protocol: a Universal Robots arm through ur_rtde (:mod:`.ur`, extra ``[ur]``)."""

from .ur import CB3_T_R, E_SERIES_T_R, URDriver

__all__ = ["CB3_T_R", "E_SERIES_T_R", "URDriver"]
