"""Frame sources outside the simulator: recorded footage (:mod:`.replay`); a video opened without FFmpeg's
log lines on stderr (:mod:`.capture`)."""

from .replay import FrameRecorder, ReplayFrames, timestamps_path

__all__ = ["FrameRecorder", "ReplayFrames", "timestamps_path"]
