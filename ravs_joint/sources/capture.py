"""Opening a video file with OpenCV without the decoder's own log lines on standard error.

FFmpeg, inside OpenCV, writes its complaint about a file it cannot parse (``moov atom not found``)
straight to the process's file descriptor 2, under Python's ``sys.stderr`` and out of reach of
OpenCV's log level (``cv2.utils.logging.setLogLevel`` does not silence it; ``OPENCV_FFMPEG_LOGLEVEL``
is read once, when FFmpeg is first used in the process, and cannot be restored after).
:func:`open_video` points descriptor 2 at the null device while the capture opens and restores it
at once, so a file that is not a video is reported by the caller's one line alone.
"""

from __future__ import annotations

import os
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

import cv2


@contextmanager
def native_stderr_silenced() -> Iterator[None]:
    """File descriptor 2 (where C libraries write) on the null device for the block, restored
    after; Python's own ``sys.stderr`` is flushed first and is not redirected. Anything another
    thread writes to descriptor 2 meanwhile is lost, so keep the block short."""
    if sys.stderr is not None:
        sys.stderr.flush()
    try:
        saved = os.dup(2)
    except OSError:   # no descriptor 2: nothing to silence
        yield
        return
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(null)


def open_video(path: str | Path) -> cv2.VideoCapture:
    """``cv2.VideoCapture(path)`` with FFmpeg's log silenced while it opens; the caller checks
    ``isOpened()`` and says what is wrong in its own words."""
    with native_stderr_silenced():
        return cv2.VideoCapture(str(path))
