"""Recorded footage as a frame source: a video file or a folder of images, with timestamps.

A recording is either

* a folder of images (any format OpenCV reads, in name order) with ``timestamps.csv`` in it, or
* a video file (any container and codec OpenCV's FFmpeg reads) with ``NAME.timestamps.csv``
  beside ``NAME.EXT``.

The timestamps file has a header ``frame,t_capture`` and one row per frame: its index (0, 1, …)
and its capture time (s). Without it, frame ``i`` is taken at ``i / fps`` (the ``fps`` given, else
the video's own rate, else the camera's). Times are shifted so that the first frame is at
``start`` (s), the driver's clock when the replay begins. :class:`FrameRecorder` writes such a
recording from any loop (PNG folder: lossless; video: compressed).
"""

from __future__ import annotations

import csv
from pathlib import Path

import cv2
import numpy as np

from ..camera import Camera
from ..core.protocols import Frame
from ..errors import ConfigError
from ..perception.obb import OBB
from .capture import open_video
from .closing import ClosingSource

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")


def timestamps_path(recording: str | Path) -> Path:
    """Where the timestamps of ``recording`` (a folder or a video file) are kept."""
    p = Path(recording)
    return p / "timestamps.csv" if p.is_dir() or not p.suffix else p.with_name(p.stem + ".timestamps.csv")


def _read_timestamps(path: Path) -> np.ndarray | None:
    if not path.is_file():
        return None
    try:
        with path.open(newline="") as f:
            rows = list(csv.DictReader(f))
        t = np.array([float(r["t_capture"]) for r in rows])
    except (KeyError, ValueError, TypeError, UnicodeDecodeError, csv.Error) as exc:
        raise ConfigError(f"{path}: expected a CSV with columns frame,t_capture (s) ({exc})") from None
    if t.size and (not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0)):
        raise ConfigError(f"{path}: capture times must be finite and strictly increasing")
    return t


class ReplayFrames(ClosingSource):
    """A :class:`~ravs_joint.core.protocols.FrameSource` over a recording.

    Args:
        path: the image folder or the video file.
        camera: the camera model the images were taken with (its size must match theirs).
        fps: frame rate (Hz) when there is no timestamps file (default: the video's, else the camera's).
        start: the time (s) of the first frame on the driver's clock.

    Raises:
        ConfigError: the recording is missing or unreadable, or its image size is not the camera's.
    """

    def __init__(self, path: str | Path, camera: Camera, fps: float | None = None, start: float = 0.0) -> None:
        self.path = Path(path)
        self.camera = camera
        self._files: list[Path] | None = None
        self._cap: cv2.VideoCapture | None = None
        if self.path.is_dir():
            self._files = sorted(p for p in self.path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
            if not self._files:
                raise ConfigError(f"replay {self.path}: no images in the folder ({', '.join(IMAGE_SUFFIXES)})")
            count, rate = len(self._files), None
        elif self.path.is_file():
            self._cap = open_video(self.path)
            if not self._cap.isOpened():
                raise ConfigError(f"replay {self.path}: OpenCV cannot open it as a video")
            count = int(self._cap.get(cv2.CAP_PROP_FRAME_COUNT)) or None
            rate = float(self._cap.get(cv2.CAP_PROP_FPS)) or None
        else:
            raise ConfigError(f"replay {self.path}: no such file or folder")
        times = _read_timestamps(timestamps_path(self.path))
        self._start = float(start)
        self._period = 1.0 / float(fps or rate or camera.fps)
        self._count = count
        self._times = None if times is None else times - (times[0] if times.size else 0.0) + self._start
        self._index = 0
        self._ended = False

    def close(self) -> None:
        """Release the video file (an image folder holds nothing open)."""
        if self._cap is not None:
            self._cap.release()
            self._cap = None

    def next_capture(self) -> float | None:
        """The next frame's capture time (s), or None when the recording has ended."""
        i = self._index
        if self._ended or (self._files is not None and i >= len(self._files)):
            return None
        if self._times is not None:
            return float(self._times[i]) if i < self._times.size else None
        return None if self._count is not None and i >= self._count else self._start + i * self._period

    def grab(self) -> Frame | None:
        """The next frame (BGR uint8), or None at the end of the recording."""
        t = self.next_capture()
        if t is None:
            return None
        image = self._read()
        if image is None:
            self._ended = True
            self.close()
            return None
        if image.shape[:2] != (self.camera.height, self.camera.width):
            raise ConfigError(f"replay {self.path}: frame {self._index} is {image.shape[1]}x{image.shape[0]} px, "
                              f"the camera '{self.camera.name}' is {self.camera.width}x{self.camera.height}")
        self._index += 1
        return Frame(t, image, None)

    def skip(self) -> None:
        """Let the frame at :meth:`next_capture` go by unread (a real-time consumer that fell
        behind takes the newest frame due, as a live camera keeps only its latest)."""
        if self.next_capture() is None:
            return
        if self._cap is not None and not self._cap.grab():      # a video: demuxed, not decoded
            self._ended = True
            self.close()
            return
        self._index += 1

    def _read(self) -> np.ndarray | None:
        if self._files is not None:
            image = cv2.imread(str(self._files[self._index]), cv2.IMREAD_COLOR)
            if image is None:
                raise ConfigError(f"replay {self._files[self._index]}: OpenCV cannot read this image")
            return image
        assert self._cap is not None
        ok, image = self._cap.read()
        return image if ok else None


class FrameRecorder:
    """Writes the frames a loop sees as a recording :class:`ReplayFrames` reads back.

    Use :meth:`on_frame` as the loop's frame observer, then :meth:`close`.

    Args:
        path: a folder (PNG images, lossless) or a video file name (``.mp4``, mp4v codec).
        fps: the video's nominal frame rate (Hz); the timestamps file keeps the true times.
    """

    def __init__(self, path: str | Path, fps: float = 30.0) -> None:
        self.path = Path(path)
        self.fps = float(fps)
        self.video = self.path.suffix.lower() in (".mp4", ".avi", ".mkv", ".mov")
        self._writer: cv2.VideoWriter | None = None
        self._times: list[float] = []
        if not self.video:
            self.path.mkdir(parents=True, exist_ok=True)

    def on_frame(self, frame: Frame, obb: OBB | None = None) -> None:
        """Record ``frame`` (frames without pixels are skipped)."""
        if frame.image is None:
            return
        if self.video:
            if self._writer is None:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                h, w = frame.image.shape[:2]
                self._writer = cv2.VideoWriter(str(self.path), cv2.VideoWriter_fourcc(*"mp4v"), self.fps, (w, h))
                if not self._writer.isOpened():
                    raise ConfigError(f"record {self.path}: OpenCV cannot write this video (mp4v)")
            self._writer.write(frame.image)
        else:
            cv2.imwrite(str(self.path / f"{len(self._times):06d}.png"), frame.image)
        self._times.append(frame.t_capture)

    def close(self) -> None:
        """Finish the video and write the timestamps file."""
        if self._writer is not None:
            self._writer.release()
            self._writer = None
        with timestamps_path(self.path).open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["frame", "t_capture"])
            w.writerows([i, repr(t)] for i, t in enumerate(self._times))
