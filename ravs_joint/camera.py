"""Pinhole camera: intrinsics, projection, rays.

Image pixels (u, v): u right, v down (OpenCV). Camera frame: OpenCV optical frame, x ∥ +u,
y ∥ +v, z along the optical axis into the scene. No distortion (the D435 colour stream and a
machine-vision lens at this working distance are modelled without it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from .config import check_keys, mapping, number, positive
from .errors import ConfigError

#: Highest frame rate accepted (Hz). The servo re-plans once per frame and the robot's controller
#: must tick several times per frame (T_R << T_D); the fastest packaged controller runs at 1 kHz
#: (Franka's FCI), so a faster camera could not be followed by any of them.
MAX_FPS = 1000.0
#: The largest image side (px): 16k, beyond any machine-vision sensor (a 16384² BGR frame is 768 MiB).
MAX_SIDE = 16384

_KEYS = {"name", "width", "height", "fx", "fy", "cx", "cy", "fps", "description", "lens", "shutter", "servo", "exposure"}


@dataclass(frozen=True)
class Camera:
    """Pinhole intrinsics.

    Attributes:
        width, height: image size (px).
        fx, fy: focal lengths (px).
        cx, cy: principal point (px).
        fps: frame rate (Hz), at most :data:`MAX_FPS`; the detection period is ``T_D = 1 / fps``.

    Optional YAML keys: ``name``, ``description``, ``lens``, ``shutter`` (documentation only),
    ``servo`` (pipeline parameters for this camera, e.g. ``U_r`` in its pixels) and ``exposure``
    (s, for the renderer's motion blur; read by the simulation, not by this class).
        name: a label.
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    fps: float
    name: str = "camera"

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], where: str = "camera") -> "Camera":
        """Build from a camera YAML mapping (width, height, fx, fy, cx, cy in px; fps in Hz)."""
        mapping(cfg, where)
        check_keys(cfg, _KEYS, where)
        missing = [k for k in ("width", "height", "fx", "fy", "cx", "cy", "fps") if k not in cfg]
        if missing:
            raise ConfigError(f"{where}: missing key(s) {', '.join(missing)}")
        width = int(positive(cfg["width"], f"{where}.width"))
        height = int(positive(cfg["height"], f"{where}.height"))
        for side, v in (("width", width), ("height", height)):
            if v > MAX_SIDE:
                raise ConfigError(f"{where}.{side}: at most {MAX_SIDE} px, got {v} (is it in pixels?)")
        cam = cls(width, height, positive(cfg["fx"], f"{where}.fx"), positive(cfg["fy"], f"{where}.fy"),
                  number(cfg["cx"], f"{where}.cx"), number(cfg["cy"], f"{where}.cy"),
                  frame_rate(cfg["fps"], f"{where}.fps"), str(cfg.get("name", where)))
        if not (0 <= cam.cx <= width and 0 <= cam.cy <= height):
            raise ConfigError(f"{where}: principal point ({cam.cx}, {cam.cy}) outside the {width}x{height} image")
        return cam

    @property
    def T_D(self) -> float:
        """Detection period (s): one frame."""
        return 1.0 / self.fps

    @property
    def K(self) -> np.ndarray:
        """Intrinsic matrix (3, 3)."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def project(self, p_cam: np.ndarray) -> np.ndarray:
        """Pixels (..., 2) of points ``p_cam`` (..., 3) in the camera frame (m); z must be > 0."""
        p = np.asarray(p_cam, dtype=float)
        z = p[..., 2]
        return np.stack([self.fx * p[..., 0] / z + self.cx, self.fy * p[..., 1] / z + self.cy], axis=-1)

    def ray(self, uv: np.ndarray) -> np.ndarray:
        """Direction (..., 3) in the camera frame, with z = 1, of the ray through pixel ``uv`` (..., 2)."""
        uv = np.asarray(uv, dtype=float)
        return np.stack([(uv[..., 0] - self.cx) / self.fx, (uv[..., 1] - self.cy) / self.fy, np.ones(uv.shape[:-1])], axis=-1)

    def contains(self, uv: np.ndarray, margin: float = 0.0) -> bool:
        """True if pixel ``uv`` (2,) lies inside the image, ``margin`` px from the border."""
        return bool(margin <= uv[0] <= self.width - margin and margin <= uv[1] <= self.height - margin)


def frame_rate(value: Any, where: str) -> float:
    """``value`` as a frame rate (Hz): positive, finite and at most :data:`MAX_FPS`.

    Raises:
        ConfigError: not such a number; the message prints the rate as given.
    """
    fps = positive(value, where)
    if fps > MAX_FPS:
        raise ConfigError(f"{where}: {fps:.15g} Hz is above the maximum of {MAX_FPS:g} Hz (the servo plans once per "
                          f"frame and no packaged robot's controller ticks faster than {MAX_FPS:g} Hz); "
                          "give the camera's real frame rate")
    return fps
