"""Frame sources outside the simulator: recorded footage (:mod:`.replay`); a video opened without FFmpeg's
log lines on stderr (:mod:`.capture`); cameras through their vendors' SDKs, each an optional extra
imported only when a source is made: Intel RealSense (:mod:`.realsense`, ``[realsense]``) and Basler
(:mod:`.basler`, ``[basler]``). The three close on leaving a ``with`` block (:mod:`.closing`)."""

from .basler import BaslerSource
from .realsense import RealSenseSource, SoftwareCamera
from .replay import FrameRecorder, ReplayFrames, timestamps_path

__all__ = ["BaslerSource", "FrameRecorder", "RealSenseSource", "ReplayFrames", "SoftwareCamera", "timestamps_path"]
