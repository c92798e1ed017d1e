"""The servo core and the protocols a world implements to drive it.

* :mod:`.protocols` — :class:`RobotDriver`, :class:`FrameSource`, :class:`Detector`, :class:`Frame`;
* :mod:`.servo` — :class:`ServoCore`: front end, planner, statuses and events, no clock, no I/O;
* :mod:`.loop` — :func:`run_loop`: the core driven by any driver, source and detector on a
  simulated clock, with the capture-to-landing latency.
"""

from .loop import LoopRecord, LoopTiming, run_loop
from .protocols import Detector, Frame, FrameSource, RobotDriver, RobotState
from .servo import ImageTarget, ServoCore

__all__ = ["Detector", "Frame", "FrameSource", "ImageTarget", "LoopRecord", "LoopTiming", "RobotDriver", "RobotState",
           "ServoCore", "run_loop"]
