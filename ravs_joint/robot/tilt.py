"""How far the camera's optical axis is from straight down: the camera must look at the table.

The simulated table is placed perpendicular to the home optical axis, so a camera that looks up
or sideways would still "converge"; a real one would not see the table. The optical axis is the
camera frame's +z (OpenCV); *down* is the robot config's ``gravity`` direction, −z of the base
frame unless it says otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import RobotModelError

#: deg: the largest tilt of the home optical axis from straight down that is servoed.
MAX_TILT_DEG = 2.0
DOWN = (0.0, 0.0, -1.0)


def gravity_direction(value: Any, where: str = "robot.gravity") -> np.ndarray:
    """The unit gravity direction (3,) in the base frame from ``value`` (None: −z).

    Raises:
        RobotModelError: not three finite numbers, or zero.
    """
    if value is None:
        return np.array(DOWN)
    try:
        g = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise RobotModelError(f"{where}: expected three numbers (a direction in the base frame), got {value!r}") from None
    if g.shape != (3,) or not np.all(np.isfinite(g)) or np.linalg.norm(g) < 1e-9:
        raise RobotModelError(f"{where}: expected three finite numbers, not all zero (e.g. [0, 0, -1]), got {value!r}")
    return g / np.linalg.norm(g)


@dataclass(frozen=True)
class Tilt:
    """The optical axis's angle from straight down, deg.

    Attributes:
        total: the angle between the optical axis and gravity (0 straight down, 180 straight up).
        toward_x, toward_y: the signed parts of ``total`` along two horizontal axes, the direction
            the axis ``z`` leans in (its horizontal part) times ``total``: toward base x made
            horizontal (base y if x is nearly vertical) and toward up × that one (base x and y
            themselves for the default gravity). A camera looking straight up: (180, 0).
    """

    total: float
    toward_x: float
    toward_y: float

    def text(self) -> str:
        x, y = (round(v, 1) + 0.0 for v in (self.toward_x, self.toward_y))   # + 0.0: no "-0.0"
        return f"{self.total:.1f} deg from straight down (toward base x {x:+.1f} deg, y {y:+.1f} deg)"

    def as_dict(self) -> dict[str, float]:
        return {"total": self.total, "toward_x": self.toward_x, "toward_y": self.toward_y}


def camera_tilt(axis: np.ndarray, gravity: np.ndarray) -> Tilt:
    """The tilt of the optical axis ``axis`` (3,) (base frame) from the unit ``gravity`` (3,)."""
    z = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    down = float(z @ gravity)
    first = np.eye(3)[0] if abs(gravity[0]) < 0.9 else np.eye(3)[1]   # base x, or y if x is nearly vertical
    h1 = first - (first @ gravity) * gravity
    h1 /= np.linalg.norm(h1)
    h2 = np.cross(-gravity, h1)         # up x h1: base y for the default gravity
    lean = np.array([z @ h1, z @ h2])
    norm = float(np.linalg.norm(lean))
    total = float(np.degrees(np.arctan2(norm, down)))     # not arccos(down): exact for small tilts too
    lean = lean / norm if norm > 1e-12 else np.array([1.0 if down < 0 else 0.0, 0.0])
    return Tilt(total, float(total * lean[0]), float(total * lean[1]))


def refuse_tilted(tilt: Tilt, robot_name: str) -> None:
    """Refuse a home whose camera is tilted more than :data:`MAX_TILT_DEG` (one line naming the fix).

    Raises:
        RobotModelError: the camera does not look down.
    """
    if tilt.total > MAX_TILT_DEG:
        raise RobotModelError(
            f"robot {robot_name}: the camera at home is tilted {tilt.text()}, more than {MAX_TILT_DEG:g} deg: fix "
            "--home-q or --camera-mount (the optical axis is the camera frame's +z), or write the robot config with "
            "`ravs-joint add-robot`")
