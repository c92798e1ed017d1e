"""A run as a ROS 2 bag (MCAP storage, standard message types) for Foxglove, RViz 2 and
PlotJuggler: ``servo --bag`` and ``export-bag``. Needs the ``bag`` extra (``rosbags``).

Modules: :mod:`.tree` (the tf tree of the robot, its camera and the scene), :mod:`.messages` (the
ROS messages), :mod:`.description` (the URDF, links drawn), :mod:`.images` (the camera images, kept or drawn again), :mod:`.write` (the topics
and the file), :mod:`.record` (from a live run or a run's folder).
"""

from .record import BagSink, export_bag
from .write import TOPICS, require_rosbags, write_bag

__all__ = ["BagSink", "TOPICS", "export_bag", "require_rosbags", "write_bag"]
