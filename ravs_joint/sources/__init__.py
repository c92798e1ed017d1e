"""Frame sources outside the simulator: recorded footage (:mod:`.replay`)."""

from .replay import FrameRecorder, ReplayFrames, timestamps_path

__all__ = ["FrameRecorder", "ReplayFrames", "timestamps_path"]
