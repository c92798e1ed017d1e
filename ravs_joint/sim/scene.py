"""The planar scene, placed from the robot (not the robot from the scene), and the
ground-truth errors in the table plane.

At the home configuration the table plane is perpendicular to the camera's optical axis at the
task's working distance; the *aligned* object pose has its centre on the ray through the target
pixel ξ and its long axis at the target orientation φ*. The object is then offset by the initial
error along the camera's home x and y axes and turned about the table normal. Table frame:
origin where the home optical axis meets the table, axes ``x_t, y_t`` = home camera ``x, y``,
``n`` = home camera ``z`` (pointing into the table).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..camera import Camera
from ..perception.obb import OBB
from ..transforms import wrap_angle


@dataclass(frozen=True)
class Scene:
    """A rectangular object on a table plane, in the robot's base frame.

    Attributes:
        origin: (3,) table-frame origin (m).
        axes: (3, 3) columns ``x_t, y_t, n`` (world).
        center: (3,) object centre (m).
        yaw: object long-axis angle in the table frame, from ``x_t`` toward ``y_t`` (rad).
        size: (long, short) side lengths (m).
        period: symmetry period of the object's orientation (rad).
        aligned_center: (3,) the aligned object centre (m).
        aligned_yaw: the aligned yaw (rad).
    """

    origin: np.ndarray
    axes: np.ndarray
    center: np.ndarray
    yaw: float
    size: tuple[float, float]
    period: float
    aligned_center: np.ndarray
    aligned_yaw: float

    @classmethod
    def place(cls, home_pose: pin.SE3, camera: Camera, working_distance: float, target_px: np.ndarray,
              phi_target: float, initial: tuple[float, float, float], size: tuple[float, float],
              period: float = np.pi) -> "Scene":
        """Place the table and the object from the camera's home pose.

        Args:
            home_pose: camera pose at home (base frame).
            working_distance: camera-to-table distance at home (m).
            target_px: ξ (2,) px.
            phi_target: φ* (rad).
            initial: ``(dx, dy, dφ)`` offset of the object from the aligned pose, m, m, rad.
            size: object's long and short side (m).
        """
        R, p = home_pose.rotation, home_pose.translation
        n = R[:, 2]
        origin = p + working_distance * n
        ray = R @ camera.ray(np.asarray(target_px, dtype=float))
        aligned = p + ray * (working_distance / float(ray @ n))
        dx, dy, dphi = initial
        center = aligned + dx * R[:, 0] + dy * R[:, 1]
        return cls(origin, R.copy(), center, float(phi_target + dphi), (float(size[0]), float(size[1])), float(period),
                   aligned, float(phi_target))

    # ------------------------------------------------------------------ geometry
    def corners(self) -> np.ndarray:
        """Object corners (4, 3) in the base frame."""
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        x_t, y_t = self.axes[:, 0], self.axes[:, 1]
        a = (c * x_t + s * y_t) * 0.5 * self.size[0]
        b = (-s * x_t + c * y_t) * 0.5 * self.size[1]
        return self.center + np.array([a + b, -a + b, -a - b, a - b])

    def truth_obb(self, pose: pin.SE3, camera: Camera) -> OBB | None:
        """The object's OBB in the image from camera ``pose``; None if it is not fully in view."""
        pts = (self.corners() - pose.translation) @ pose.rotation  # (4,3) in camera frame
        ctr = (self.center - pose.translation) @ pose.rotation
        if np.any(pts[:, 2] <= 1e-6):
            return None
        uv = camera.project(pts)
        if not all(camera.contains(p) for p in uv):
            return None
        c_uv = camera.project(ctr)
        long_axis = 0.5 * ((uv[0] + uv[3]) - (uv[1] + uv[2]))   # +long minus -long edge midpoints
        short_axis = 0.5 * ((uv[0] + uv[1]) - (uv[2] + uv[3]))
        return OBB.make(c_uv[0], c_uv[1], float(np.hypot(*long_axis)), float(np.hypot(*short_axis)),
                        float(np.arctan2(long_axis[1], long_axis[0])), 1.0)

    def errors(self, poses_R: np.ndarray, poses_p: np.ndarray, camera: Camera, target_px: np.ndarray,
               phi_target: float) -> np.ndarray:
        """Ground-truth errors (K, 4) for K camera poses: ``dx, dy`` (m), ``dφ`` (rad), pixel error (px).

        ``dx, dy``: object centre minus the table point imaged at ξ, along ``x_t, y_t``;
        ``dφ``: object yaw minus the camera's yaw about the table normal, minus φ*, wrapped over
        the symmetry period; px: distance of the object centre's image from ξ.

        Args:
            poses_R: (K, 3, 3) camera rotations; poses_p: (K, 3) positions (base frame).
        """
        n = self.axes[:, 2]
        x_t, y_t = self.axes[:, 0], self.axes[:, 1]
        ray_c = camera.ray(np.asarray(target_px, dtype=float))                 # (3,)
        rays = np.einsum("kij,j->ki", poses_R, ray_c)                          # (K,3)
        depth = ((self.origin - poses_p) @ n) / (rays @ n)                     # (K,)
        hit = poses_p + rays * depth[:, None]
        d = self.center - hit
        dx, dy = d @ x_t, d @ y_t
        cam_x = poses_R[:, :, 0]
        cam_yaw = np.arctan2(cam_x @ y_t, cam_x @ x_t)
        dphi = wrap_angle(self.yaw - cam_yaw - phi_target, self.period)
        ctr_c = np.einsum("kji,kj->ki", poses_R, self.center - poses_p)       # R^T (c - p)
        uv = camera.project(ctr_c)
        px = np.hypot(uv[:, 0] - target_px[0], uv[:, 1] - target_px[1])
        return np.column_stack([dx, dy, dphi, px])
