"""Small rigid-body helpers: poses from (x, y, z, roll, pitch, yaw) and angle wrapping.

Conventions: metres and radians; roll, pitch, yaw about the fixed x, y, z axes,
``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)`` (the URDF ``rpy`` convention).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pinocchio as pin

from .errors import ConfigError


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Rotation matrix (3, 3) of fixed-axis roll, pitch, yaw (rad): ``Rz(yaw) Ry(pitch) Rx(roll)``."""
    return pin.rpy.rpyToMatrix(float(roll), float(pitch), float(yaw))


def pose_from_xyzrpy(values: Sequence[float], what: str = "pose") -> pin.SE3:
    """SE3 from six numbers ``x, y, z`` (m) and ``roll, pitch, yaw`` (rad).

    Raises:
        ConfigError: if ``values`` is not six finite numbers (``what`` names the field).
    """
    try:
        arr = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ConfigError(f"{what}: expected 6 numbers x,y,z,roll,pitch,yaw, got {values!r}") from None
    if arr.shape != (6,) or not np.all(np.isfinite(arr)):
        raise ConfigError(f"{what}: expected 6 finite numbers x,y,z,roll,pitch,yaw, got {values!r}")
    return pin.SE3(rpy_matrix(*arr[3:]), arr[:3].copy())


def wrap_angle(angle: np.ndarray | float, period: float = 2.0 * np.pi) -> np.ndarray | float:
    """Wrap ``angle`` (rad) into ``[-period/2, period/2)``.

    ``period`` is the symmetry period of the quantity: ``2π`` for a plain angle, ``π`` for the
    orientation of a box whose two ends look alike (period π).
    """
    half = 0.5 * period
    return (np.asarray(angle) + half) % period - half
