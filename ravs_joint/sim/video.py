"""``servo --video``: an MP4 of the simulated camera view with the detected OBB, the target ξ
(a cross along φ*), the path of the OBB's centre so far, and the time and errors of the frame."""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from ..core.protocols import Frame
from ..errors import ConfigError
from ..outdir import partial_path
from ..perception.draw import draw_obb, draw_path, draw_target
from ..perception.obb import OBB
from ..servo import image_errors


#: The caption's font, scale and colours (BGR): white text on a dark grey box.
CAPTION_FONT, CAPTION_SCALE = cv2.FONT_HERSHEY_SIMPLEX, 0.6
CAPTION_TEXT, CAPTION_BOX = (255, 255, 255), (32, 32, 32)


def draw_caption(img: np.ndarray, text: str, org: tuple[int, int] = (10, 22), pad: int = 4) -> tuple[int, int, int, int]:
    """Draw ``text`` with its baseline's left end at ``org`` (px) on a filled box ``pad`` px wider
    than the text's extent (``cv2.getTextSize``) on each side, in place; returns the box
    ``(x0, y0, x1, y1)``, corners included.

    The text is drawn once, in one thickness: a shadow drawn thicker does not match the text's
    glyph widths under every OpenCV version (OpenCV 5 spaces a thicker text wider).
    """
    (w, h), baseline = cv2.getTextSize(text, CAPTION_FONT, CAPTION_SCALE, 1)
    x, y = org
    box = (max(0, x - pad), max(0, y - h - pad), min(img.shape[1] - 1, x + w + pad), min(img.shape[0] - 1, y + baseline + pad))
    cv2.rectangle(img, box[:2], box[2:], CAPTION_BOX, cv2.FILLED)
    cv2.putText(img, text, org, CAPTION_FONT, CAPTION_SCALE, CAPTION_TEXT, 1, cv2.LINE_AA)
    return box


class ServoVideo:
    """Writes one frame per camera image (``frame``, or ``on_frame`` as the loop's observer), then ``close()``.

    The frames go to a temporary file beside ``path`` that ``close()`` finishes and moves onto
    ``path``: a video under its name is always complete and plays.

    Args:
        path: the MP4 file (mp4v codec).
        fps: the camera's frame rate (the video plays in real time).
        target_px: (2,) ξ in px; ``phi_target`` φ* (rad); ``period`` the task's symmetry period (rad).
        max_width: frames wider than this are scaled down (the 2048 px camera) to keep files small.
    """

    def __init__(self, path: str | Path, fps: float, target_px: np.ndarray, phi_target: float, period: float = np.pi,
                 max_width: int = 1024) -> None:
        self.path = Path(path)
        self.fps = float(fps)
        self.target_px = np.asarray(target_px, float)
        self.phi_target = float(phi_target)
        self.period = float(period)
        self.max_width = int(max_width)
        self._writer: cv2.VideoWriter | None = None
        self._path_px: list[np.ndarray] = []
        self.frames = 0

    def on_frame(self, frame: Frame, obb: OBB | None) -> None:
        """The loop's frame observer: every frame with pixels is written, with its truth."""
        if frame.image is not None:
            self.frame(frame.t_capture, frame.image, obb, frame.truth)

    def frame(self, t: float, image: np.ndarray, obb: OBB | None, truth: OBB | None) -> None:
        """Draw and write the image (BGR uint8 H×W×3) captured at ``t`` s with its detection."""
        img = self.draw(t, image, obb, truth)
        if self._writer is None:
            self._writer = self._open(img.shape[1], img.shape[0])
        self._writer.write(img)
        self.frames += 1

    def draw(self, t: float, image: np.ndarray, obb: OBB | None, truth: OBB | None) -> np.ndarray:
        """The video's frame of the image captured at ``t`` s: a drawn copy, scaled to ``max_width``."""
        img = image.copy()
        if obb is not None:
            self._path_px.append(obb.center)
        scale = min(1.0, self.max_width / img.shape[1])
        draw_path(img, np.array(self._path_px))
        size = 0.6 * obb.w if obb is not None else 0.05 * img.shape[1]
        draw_target(img, self.target_px, self.phi_target, size)
        draw_obb(img, obb, (0, 255, 0), label=False, thickness=max(1, int(round(2 / scale))))
        if scale < 1.0:
            img = cv2.resize(img, (int(round(img.shape[1] * scale)), int(round(img.shape[0] * scale))), interpolation=cv2.INTER_AREA)
        text = f"t {t:6.3f} s"
        if truth is not None:
            e = image_errors(truth.center, truth.angle, self.target_px, self.phi_target, self.period)
            text += f"   true error {np.hypot(*e.r):7.2f} px  {np.rad2deg(-e.e_phi):+6.2f} deg"
        if obb is None:
            text += "   no detection"
        draw_caption(img, text)
        return img

    def _open(self, width: int, height: int) -> cv2.VideoWriter:
        """The writer of the video's temporary file (:func:`~ravs_joint.outdir.partial_path`)."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        writer = cv2.VideoWriter(str(partial_path(self.path)), cv2.VideoWriter_fourcc(*"mp4v"), self.fps, (width, height))
        if not writer.isOpened():
            raise ConfigError(f"--video: cannot write {self.path} (OpenCV VideoWriter, mp4v)")
        return writer

    def close(self) -> None:
        """Finish the file (its index written: it plays) and move it onto ``path``; again: nothing."""
        if self._writer is not None:
            self._writer.release()
            self._writer = None
            os.replace(partial_path(self.path), self.path)
