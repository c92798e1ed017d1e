"""Where the camera must go, from one detection: the goal pose in the robot's base frame.

The table is the plane the scene was placed on: through ``origin`` with unit normal ``n``, the
reference (start) camera's optical axis. A detection's box centre ``c`` (px) and long-axis angle
``φ`` (rad) were seen from the camera pose at the frame's *capture* (so the detection's latency
does not enter): the rays through ``c`` and through a point along the box's long axis meet the
table at the object's centre ``P`` and give its axis ``a`` there. The goal camera keeps the
reference's height and tilt (optical axis along ``n``), is turned about ``n`` so that the box
appears at ``φ*``, and is placed so that ``P`` appears at the target pixel ``ξ``:

    R_goal = Rot_n(ψ) R_ref,   ψ = φ_ref(a) − φ*  (the nearest to the current turn, mod the period)
    p_goal = P − d · R_goal ray(ξ),   d = n · (origin − p_ref)

with ``ray(ξ)`` the camera-frame direction of ξ with z = 1. All lengths in m, angles in rad.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..camera import Camera
from ..transforms import wrap_angle


def ray_on_plane(pose: pin.SE3, ray: np.ndarray, origin: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """The point (3,) where the camera ray ``ray`` (3,) (camera frame) from ``pose`` meets the plane
    through ``origin`` (3,) with unit ``normal`` (3,), base frame (m).

    Raises:
        ValueError: the ray is parallel to the plane or points away from it.
    """
    d = pose.rotation @ np.asarray(ray, dtype=float)
    den = float(d @ normal)
    lam = float((np.asarray(origin) - pose.translation) @ normal) / den if den != 0.0 else -1.0
    if not lam > 0.0:
        raise ValueError("the camera ray does not meet the table in front of the camera")
    return pose.translation + lam * d


def turn_about(normal: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix (3, 3) of ``angle`` (rad) about the unit axis ``normal`` (3,)."""
    return pin.exp3(np.asarray(normal, dtype=float) * float(angle))


def camera_turn(rotation: np.ndarray, reference: np.ndarray) -> float:
    """The angle (rad) by which the camera ``rotation`` (3, 3) is turned about the reference
    optical axis from ``reference`` (3, 3), in (−π, π]."""
    # the camera's x axis in the reference's axes; its part along the normal does not enter the angle
    x_ref, y_ref, _ = (rotation[:, 0] @ reference).tolist()
    return math.atan2(y_ref, x_ref)


def goal_from_detection(capture: pin.SE3, camera: Camera, center_px: np.ndarray, angle: float,
                        reference: pin.SE3, origin: np.ndarray, target_px: np.ndarray, phi_target: float,
                        period: float, turn_now: float) -> tuple[np.ndarray, float]:
    """The goal of one detection as ``(p_goal (3,) m, ψ rad)`` (the module docstring's formulas).

    Args:
        capture: the camera pose when the frame was captured (base frame).
        camera: intrinsics (px).
        center_px: the box centre ``c`` (2,) px; ``angle``: its long-axis angle φ (rad).
        reference: the start camera pose: its height and tilt are kept, its optical axis is the
            table normal.
        origin: a point of the table plane (3,) m.
        target_px: ξ (2,) px; ``phi_target``: φ* (rad); ``period``: the task's symmetry (rad).
        turn_now: the current camera's turn about the normal from the reference (rad): of the
            equivalent goal turns (mod ``period``) the nearest is chosen.
    """
    R_ref = reference.rotation
    n = R_ref[:, 2]
    u, v = (float(x) for x in center_px)
    # the rays through c and through a point 20 px along the box's long axis (z = 1, camera frame)
    rays = np.array([[(u - camera.cx) / camera.fx, (u + 20.0 * math.cos(angle) - camera.cx) / camera.fx],
                     [(v - camera.cy) / camera.fy, (v + 20.0 * math.sin(angle) - camera.cy) / camera.fy],
                     [1.0, 1.0]])
    P, Q = _rays_on_plane(capture, rays, origin, n)
    a = Q - P
    a_x, a_y, _ = (a @ R_ref).tolist()
    phi_ref = math.atan2(a_y, a_x)
    psi = turn_now + float(wrap_angle(phi_ref - phi_target - turn_now, period))
    R_goal = turn_about(n, psi) @ R_ref
    depth = float((np.asarray(origin) - reference.translation) @ n)
    xi_u, xi_v = (float(x) for x in target_px)
    target_ray = np.array([(xi_u - camera.cx) / camera.fx, (xi_v - camera.cy) / camera.fy, 1.0])
    return P - depth * (R_goal @ target_ray), psi


def _rays_on_plane(pose: pin.SE3, rays: np.ndarray, origin: np.ndarray, normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`ray_on_plane` of the two camera rays, the columns of ``rays`` (3, 2), in one product."""
    d = pose.rotation @ rays
    den = normal @ d
    height = float((np.asarray(origin) - pose.translation) @ normal)
    points = []
    for k in (0, 1):
        lam = height / float(den[k]) if den[k] != 0.0 else -1.0
        if not lam > 0.0:
            raise ValueError("the camera ray does not meet the table in front of the camera")
        points.append(pose.translation + lam * d[:, k])
    return points[0], points[1]


def goal_pose(position: np.ndarray, psi: float, reference: pin.SE3) -> pin.SE3:
    """The camera pose at ``position`` (3,) m, turned by ``psi`` (rad) about the reference optical axis."""
    return pin.SE3(turn_about(reference.rotation[:, 2], psi) @ reference.rotation, np.asarray(position, dtype=float))
