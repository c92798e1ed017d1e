"""Drawing detections on images (BGR uint8, in place): the annotated videos of ``detect`` and
``servo --video``."""

from __future__ import annotations

import cv2
import numpy as np

from .obb import OBB

_SHIFT = 4   # sub-pixel drawing: coordinates in 1/16 px


def _pt(x: float, y: float) -> tuple[int, int]:
    return int(round(x * 16)), int(round(y * 16))


def draw_obb(img: np.ndarray, obb: OBB | None, color=(0, 255, 0), label: bool = True, thickness: int = 2) -> np.ndarray:
    """The box, a line from its centre along its long axis (+u side of the angle) and, with
    ``label``, its angle (deg) and score; nothing for None. Returns ``img``."""
    if obb is not None:
        pts = np.round(obb.corners() * 16).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(img, [pts], True, color, thickness, cv2.LINE_AA, shift=_SHIFT)
        c, s = np.cos(obb.angle), np.sin(obb.angle)
        cv2.line(img, _pt(obb.cx, obb.cy), _pt(obb.cx + 0.5 * obb.w * c, obb.cy + 0.5 * obb.w * s), color, thickness,
                 cv2.LINE_AA, shift=_SHIFT)
        if label:
            cv2.putText(img, f"{np.rad2deg(obb.angle):+.1f} deg {obb.score:.2f}", (int(obb.cx) + 8, int(obb.cy) - 8),
                        cv2.FONT_HERSHEY_SIMPLEX, 0.5, color, 1, cv2.LINE_AA)
    return img


def draw_target(img: np.ndarray, target_px: np.ndarray, phi_target: float, size: float, color=(255, 160, 0)) -> np.ndarray:
    """A cross of ``size`` px at the target ξ, its long arm along φ*. Returns ``img``."""
    c, s = np.cos(phi_target), np.sin(phi_target)
    u, v = float(target_px[0]), float(target_px[1])
    cv2.line(img, _pt(u - size * c, v - size * s), _pt(u + size * c, v + size * s), color, 1, cv2.LINE_AA, shift=_SHIFT)
    cv2.line(img, _pt(u + 0.5 * size * s, v - 0.5 * size * c), _pt(u - 0.5 * size * s, v + 0.5 * size * c), color, 1,
             cv2.LINE_AA, shift=_SHIFT)
    return img


def draw_path(img: np.ndarray, points: np.ndarray, color=(0, 220, 255)) -> np.ndarray:
    """The polyline through ``points`` (N, 2) px (the OBB centre's path). Returns ``img``."""
    if len(points) >= 2:
        pts = np.round(np.asarray(points) * 16).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(img, [pts], False, color, 1, cv2.LINE_AA, shift=_SHIFT)
    return img
