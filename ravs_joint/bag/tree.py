"""The frames of a run as a tf tree: the robot's links by forward kinematics, the camera's optical
frame, the table and the object.

The tree is the URDF's: every link (a Pinocchio ``BODY`` frame) hangs from the link its joint
chain comes from, the root links from :data:`WORLD` (Pinocchio's ``universe``, the robot's base
frame, in which the scene is placed). A link whose transform to its parent depends on no joint
(a fixed joint, a locked one) is static; the others move. The camera frame hangs from the
end-effector frame's link as :data:`CAMERA` (the OpenCV optical frame: x right, y down, z along
the optical axis).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..robot import RobotModel
from ..sim.scene import Scene

#: The tree's root: the robot's base frame (Pinocchio's ``universe``).
WORLD = "world"
#: The camera's optical frame.
CAMERA = "camera_optical_frame"
#: The table's frame (origin below the camera at home, x, y in the plane, z the camera's home
#: optical axis, into the table) and the object's (its centre, x along its long side).
TABLE, OBJECT = "table", "object"


@dataclass(frozen=True)
class Edge:
    """One transform of the tree: ``child``'s pose in ``parent``'s frame is ``parent_frame⁻¹ · child_frame``
    (Pinocchio frame ids; ``parent_id`` None: the root)."""

    parent: str
    child: str
    parent_id: int | None
    child_id: int


class RobotTree:
    """The links of ``robot`` and its camera as tf edges, and their transforms at a configuration.

    Attributes:
        moving: the edges whose transform depends on a joint (one per link after a joint).
        fixed: the edges whose transform is constant (fixed and locked joints).
        camera: the camera's edge (from the end-effector frame's link).
    """

    def __init__(self, robot: RobotModel) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = self.model.createData()
        frames = self.model.frames
        moving, fixed = [], []
        for fid, f in enumerate(frames):
            if f.type != pin.FrameType.BODY:
                continue
            pid, joint_between = self._parent_link(fid)
            parent = WORLD if pid is None else frames[pid].name
            edge = Edge(parent, f.name, pid, fid)
            (moving if joint_between else fixed).append(edge)
        self.moving, self.fixed = tuple(moving), tuple(fixed)
        cam = robot.camera_frame_id
        link = self._link_of(cam)
        self.camera = Edge(frames[link].name, CAMERA, link, cam)

    def _parent_link(self, fid: int) -> tuple[int | None, bool]:
        """The nearest ``BODY`` frame above frame ``fid`` (None: the root) and whether a moving
        joint lies between them."""
        frames = self.model.frames
        joint_between = False
        p = frames[fid].parentFrame
        while True:
            f = frames[p]
            if f.type == pin.FrameType.JOINT:
                joint_between = True
            if f.type == pin.FrameType.BODY:
                return p, joint_between
            if p == 0:                               # universe
                return None, joint_between
            p = f.parentFrame

    def _link_of(self, fid: int) -> int:
        """The link (``BODY`` frame) an operational frame hangs from."""
        frames = self.model.frames
        p = frames[fid].parentFrame
        while frames[p].type != pin.FrameType.BODY:
            p = frames[p].parentFrame
        return p

    def links(self) -> list[str]:
        """Every link's name (the tree's frames but the root and the camera)."""
        return [e.child for e in (*self.fixed, *self.moving)]

    def transforms(self, q: np.ndarray, edges: tuple[Edge, ...]) -> list[pin.SE3]:
        """The transforms of ``edges`` at the configuration ``q`` (nq,)."""
        pin.framesForwardKinematics(self.model, self.data, q)
        oMf = self.data.oMf
        return [oMf[e.child_id] if e.parent_id is None else oMf[e.parent_id].actInv(oMf[e.child_id]) for e in edges]

    def poses(self, qs: np.ndarray, edges: tuple[Edge, ...]) -> np.ndarray:
        """The transforms of ``edges`` at each configuration of ``qs`` (K, nq) as ``(K, E, 7)``
        rows ``x, y, z, qx, qy, qz, qw`` (m; unit quaternion, ROS's order, w ≥ 0)."""
        K, E = qs.shape[0], len(edges)
        R, p = np.zeros((K, E, 3, 3)), np.zeros((K, E, 3))
        for k in range(K):
            for j, M in enumerate(self.transforms(qs[k], edges)):
                R[k, j], p[k, j] = M.rotation, M.translation
        return np.concatenate([p, quaternions(R)], axis=-1)


def quaternions(R: np.ndarray) -> np.ndarray:
    """Unit quaternions ``(..., 4)`` ``qx, qy, qz, qw`` (w ≥ 0) of the rotation matrices ``R`` (..., 3, 3)."""
    from scipy.spatial.transform import Rotation
    q = Rotation.from_matrix(R.reshape(-1, 3, 3)).as_quat().reshape(*R.shape[:-2], 4)
    return np.where(q[..., 3:] < 0, -q, q)


def scene_frames(scene: Scene) -> list[tuple[str, str, pin.SE3]]:
    """``(parent, child, pose)`` of the table and the object (in the base frame and the table's)."""
    table = pin.SE3(np.asarray(scene.axes, float), np.asarray(scene.origin, float))
    c, s = np.cos(scene.yaw), np.sin(scene.yaw)
    rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    obj = table.actInv(pin.SE3(np.asarray(scene.axes, float) @ rz, np.asarray(scene.center, float)))
    return [(WORLD, TABLE, table), (TABLE, OBJECT, obj)]
