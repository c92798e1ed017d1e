"""The frames of a run as a tf tree: the robot's links by forward kinematics, the camera's optical
frame, the table and the object.

The tree is the URDF's: every link hangs from its joint's parent link, the root link from
:data:`WORLD` (Pinocchio's ``universe``, the robot's base frame, in which the scene is placed);
the transforms are those of the links' Pinocchio ``BODY`` frames. A link whose joint is fixed or
locked (not in the model) is static; the others move. A model without a URDF (MJCF) hangs every
link from :data:`WORLD`, static when it moves with no joint. The camera frame hangs from the
end-effector frame's link as :data:`CAMERA` (the OpenCV optical frame: x right, y down, z along
the optical axis).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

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
        self.model = m = robot.model
        self.data = m.createData()
        ids = {f.name: i for i, f in enumerate(m.frames) if f.type == pin.FrameType.BODY}
        moving, fixed = [], []
        for child, (parent, joint) in _urdf_parents(robot.urdf_path, set(ids)).items():
            if child == WORLD:
                continue
            pid = None if parent is None else ids[parent]
            edge = Edge(WORLD if parent is None else parent, child, pid, ids[child])
            (moving if joint is not None and m.existJointName(joint) else fixed).append(edge)
        self.moving, self.fixed = tuple(moving), tuple(fixed)
        link = self._link_of(robot.camera_frame_id)
        self.camera = Edge(WORLD if link is None else m.frames[link].name, CAMERA, link, robot.camera_frame_id)

    def _link_of(self, fid: int) -> int | None:
        """The link (``BODY`` frame) an operational frame hangs from; None if the walk up the
        frames does not reach one (then the frame hangs from the root)."""
        frames, seen = self.model.frames, {fid}
        p = frames[fid].parentFrame
        while frames[p].type != pin.FrameType.BODY:
            if p in seen:          # Pinocchio's reduced models leave some frames their own parent
                return None
            seen.add(p)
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


def _urdf_parents(path: str | Path, links: set[str]) -> dict[str, tuple[str | None, str | None]]:
    """link -> (parent link, joint name) of the URDF at ``path`` for the ``links`` the model has
    (a root: ``(None, None)``); an MJCF model (no URDF): every link from the root, with the name
    of a joint when it moves (``(None, "?")``) or none."""
    try:
        root = ET.parse(str(path)).getroot()
    except (ET.ParseError, OSError):
        root = None
    if root is None or root.tag != "robot":
        return {name: (None, None) for name in links}
    parents = {j.find("child").get("link"): (j.find("parent").get("link"), j.get("name"))
               for j in root.findall("joint") if j.find("child") is not None and j.find("parent") is not None}
    out: dict[str, tuple[str | None, str | None]] = {}
    for link in root.findall("link"):
        name = link.get("name")
        if name not in links:
            continue
        parent, joint = parents.get(name, (None, None))
        out[name] = (parent, joint) if parent in links else (None, None)
    return out
