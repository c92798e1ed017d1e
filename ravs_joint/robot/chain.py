"""The arm in a URDF: its end-effector frame, the joints to lock, the tool axis and a wrist-camera mount.

Used by ``ravs-joint add-robot`` on a model it has never seen:

* :func:`propose_chain`: the end-effector frame (given, or the tip of the kinematic chain: the
  deepest link carried by the last revolute joint of the longest root-to-leaf path) and the
  joints to lock (every movable joint that does not move that frame: fingers, a second arm, a
  head; locked automatically, since a joint that does not move the camera cannot be servoed);
* :func:`tool_axis`: the axis of the last revolute joint before the ee frame, expressed in the ee
  frame (unit (3,)), its sign chosen pointing away from the arm;
* :func:`wrist_mount`: a camera mount ``[x, y, z, roll, pitch, yaw]`` (m, rad) in the ee frame
  whose optical axis (camera +z) is the tool axis, offset beside the flange like a real wrist camera.

All functions are pure: they read a ``pin.Model`` (the full one, or the one after locking) at its
neutral configuration and return values. Refusals are one line (:class:`RobotModelError`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np
import pinocchio as pin

from ..errors import RobotModelError

_GRIPPER_WORDS = ("finger", "gripper", "knuckle", "jaw", "claw", "thumb", "hand_")
#: Links never proposed as the ee frame (they belong to a gripper's fingers).
_FINGER_WORDS = ("finger", "knuckle", "jaw", "claw", "thumb", "tip")
#: Link names that say "the tool flange" (preferred as the ee frame, in this order).
_TOOL_WORDS = ("tool0", "flange", "end_effector", "eef", "ee_link", "_ee", "tool")
_FRAME_TYPES = (pin.FrameType.BODY, pin.FrameType.FIXED_JOINT, pin.FrameType.OP_FRAME)
#: Wrist camera offset of :func:`wrist_mount`: beside the flange axis and out along it (m).
MOUNT_SIDE, MOUNT_OUT = 0.06, 0.03


@dataclass(frozen=True)
class ChainChoice:
    """What :func:`propose_chain` chose.

    Attributes:
        ee_frame: the frame the camera is mounted on.
        ee_proposed: True if it was proposed here (no ``--ee-frame`` given).
        lock: joint name -> locked position (rad or m), the user's and the automatic ones.
        auto_locked: the joints locked here because they do not move the ee frame.
        grippers: the locked joints that look like a gripper's (prismatic, or finger-like names).
    """

    ee_frame: str
    ee_proposed: bool
    lock: dict[str, float]
    auto_locked: tuple[str, ...]
    grippers: tuple[str, ...]


@dataclass(frozen=True)
class ToolAxis:
    """The tool axis found by :func:`tool_axis`.

    Attributes:
        axis: unit vector (3,) in the ee frame, pointing away from the arm.
        joint: the revolute joint whose axis it is.
        how: how the sign was chosen (for the printed report).
    """

    axis: np.ndarray
    joint: str
    how: str


def _is_revolute(m: pin.Model, jid: int) -> bool:
    """A revolute or continuous 1-DoF joint (``JointModelR*``, ``*Revolute*``)."""
    short = m.joints[jid].shortname().replace("JointModel", "")
    return short.startswith("R") or "Revolute" in short


def _is_gripper(m: pin.Model, jid: int) -> bool:
    """A joint that looks like a gripper's: prismatic, or named like a finger."""
    name = m.names[jid].lower()
    return not _is_revolute(m, jid) or any(w in name for w in _GRIPPER_WORDS)


def _ancestors(m: pin.Model, jid: int) -> list[int]:
    """Movable joints from the root to ``jid`` included, root first."""
    out = []
    while jid > 0:
        out.append(jid)
        jid = m.parents[jid]
    return out[::-1]


def _arm_joints(m: pin.Model, jid: int) -> list[int]:
    return [j for j in _ancestors(m, jid) if not _is_gripper(m, j)]


def _frame_depth(m: pin.Model, fid: int) -> int:
    depth = 0
    while m.frames[fid].parentFrame != fid and fid > 0:
        fid = m.frames[fid].parentFrame
        depth += 1
    return depth


def _tip_frame(m: pin.Model) -> str:
    """The deepest link carried by the last arm (non-gripper) joint of the longest chain of ``m``."""
    if m.njoints < 2:
        raise RobotModelError("the URDF has no movable joint")
    leaves = [j for j in range(1, m.njoints) if j not in set(m.parents[1:])]
    best_leaf = max(leaves, key=lambda j: (len(_arm_joints(m, j)), -j))
    arm = _arm_joints(m, best_leaf)
    if not arm:
        raise RobotModelError("no revolute arm joint found in the URDF: give --ee-frame")
    last = arm[-1]
    count: dict[str, int] = {}
    for f in m.frames:
        count[f.name] = count.get(f.name, 0) + 1
    cands = [i for i, f in enumerate(m.frames) if f.parentJoint == last and f.type == pin.FrameType.BODY
             and count[f.name] == 1 and not any(w in f.name.lower() for w in _FINGER_WORDS)]
    if not cands:
        raise RobotModelError(f"no link to mount the camera on after joint '{m.names[last]}': give --ee-frame")
    return m.frames[max(cands, key=lambda i: _frame_rank(m, i))].name


def _frame_rank(m: pin.Model, fid: int) -> tuple[int, bool, int, int]:
    """Sort key of an ee-frame candidate: a tool-like name first, a TCP last, then the deepest."""
    name = m.frames[fid].name.lower()
    tool = next((len(_TOOL_WORDS) - k for k, w in enumerate(_TOOL_WORDS) if w in name), 0)
    return tool, "tcp" not in name, _frame_depth(m, fid), -fid


def _lock_value(m: pin.Model, jid: int) -> float:
    """Where :func:`.urdf.lock_joints` puts a joint given without a position: 0, or the middle of its range."""
    j = m.joints[jid]
    if j.nq == 2 and j.nv == 1:          # continuous: locked at angle 0
        return 0.0
    lo, hi = float(m.lowerPositionLimit[j.idx_q]), float(m.upperPositionLimit[j.idx_q])
    return 0.0 if lo <= 0.0 <= hi else 0.5 * (lo + hi)


def propose_chain(full: pin.Model, ee_frame: str | None, lock: Mapping[str, float | None]) -> ChainChoice:
    """The ee frame and the joints to lock of the full URDF model ``full``.

    Args:
        ee_frame: the user's ``--ee-frame``, or None to propose the tip of the chain.
        lock: the user's ``--lock`` (joint name -> position, or None for the default position).

    Raises:
        RobotModelError: ``ee_frame`` or a locked joint is unknown, or no arm joint moves the frame.
    """
    proposed = ee_frame is None
    name = _tip_frame(full) if proposed else ee_frame
    if not full.existFrame(name):
        names = [f.name for f in full.frames if f.type == pin.FrameType.BODY]
        raise RobotModelError(f"--ee-frame: unknown frame '{name}' (links: {', '.join(names[-8:])})")
    if sum(f.name == name for f in full.frames) > 1:
        raise RobotModelError(f"--ee-frame: '{name}' names several frames of the URDF (a link and a joint): "
                              "choose a link whose name is its own")
    for jname in lock:
        if not full.existJointName(jname):
            raise RobotModelError(f"--lock: unknown joint '{jname}'")
    moving = set(_ancestors(full, full.frames[full.getFrameId(name)].parentJoint))
    if not moving:
        raise RobotModelError(f"frame '{name}' is not moved by any joint: choose another --ee-frame")
    out = {k: (float(v) if v is not None else _lock_value(full, full.getJointId(k))) for k, v in lock.items()}
    auto = []
    for jid in range(1, full.njoints):
        jname = full.names[jid]
        if jid not in moving and jname not in out and full.joints[jid].nv == 1:   # 1-DoF: revolute, prismatic, continuous
            out[jname] = _lock_value(full, jid)
            auto.append(jname)
    grippers = tuple(k for k in out if _is_gripper(full, full.getJointId(k)))
    return ChainChoice(name, proposed, out, tuple(auto), grippers)


def tool_axis(m: pin.Model, ee_frame: str) -> ToolAxis:
    """The tool axis of ``ee_frame`` in the model ``m`` (after locking), a unit vector (3,) in the
    ee frame pointing away from the arm: the axis of the last revolute joint moving the frame.

    At the neutral configuration, with ``d`` the offset from that joint's origin to the ee frame's:
    * ``d`` under 1 cm or not across the axis (more than 0.3 of it along the axis): the joint is
      the wrist's roll; the sign is that of ``d`` along the axis, else of the arm's last link
      (previous joint to this one) along it;
    * ``d`` across the axis (the last joint bends the wrist, e.g. a pitch): the axis of the last
      earlier revolute joint parallel to ``d`` (the roll), signed along ``d``; if none, ``d`` itself.

    Raises:
        RobotModelError: no revolute joint moves the frame.
    """
    data = m.createData()
    pin.framesForwardKinematics(m, data, pin.neutral(m))
    fid = m.getFrameId(ee_frame)
    revs = [j for j in _ancestors(m, m.frames[fid].parentJoint) if _is_revolute(m, j)]
    if not revs:
        raise RobotModelError(f"no revolute joint moves the ee frame '{ee_frame}'")
    oMe = data.oMf[fid]
    axes = {j: data.oMi[j].rotation @ _joint_axis(m, j) for j in revs}
    jid = revs[-1]
    d = oMe.translation - data.oMi[jid].translation
    axis_w, how = axes[jid], "the ee frame's offset from the joint"
    if np.linalg.norm(d) > 0.01 and abs(axes[jid] @ d) < 0.3 * np.linalg.norm(d):
        u = d / np.linalg.norm(d)
        roll = next((j for j in reversed(revs) if abs(axes[j] @ u) > 0.99), None)
        jid = roll if roll is not None else jid
        axis_w = axes[roll] if roll is not None else u
        how = "the ee frame's offset from the wrist" + ("" if roll is not None else " (no joint along it)")
    along = float(axis_w @ d)
    if abs(along) < 1e-3:
        prev = m.parents[jid]
        along = float(axis_w @ (data.oMi[jid].translation - data.oMi[prev].translation)) if prev > 0 else 0.0
        how = "the arm's last link"
    if abs(along) < 1e-3:
        along, how = 1.0, "the joint's own axis (no offset along it: check the sign)"
    axis_e = oMe.rotation.T @ (axis_w * np.sign(along))
    return ToolAxis(axis_e / np.linalg.norm(axis_e), m.names[jid], how)


def _joint_axis(m: pin.Model, jid: int) -> np.ndarray:
    """A revolute joint's axis (3,) in its own frame: the angular part of its LOCAL Jacobian column."""
    J = pin.computeJointJacobian(m, m.createData(), pin.neutral(m), jid)     # LOCAL, (6, nv)
    col = J[3:, m.joints[jid].idx_v]
    return col / np.linalg.norm(col)


def wrist_mount(axis: np.ndarray, side: float = MOUNT_SIDE, out: float = MOUNT_OUT) -> list[float]:
    """A camera mount ``[x, y, z, roll, pitch, yaw]`` (m, rad; R = Rz(yaw) Ry(pitch) Rx(roll)) in the
    ee frame: optical axis (camera +z) along ``axis`` (3,), the camera ``side`` m beside the axis
    (along camera −y, the ee-frame axis most perpendicular to ``axis``) and ``out`` m along it."""
    z = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    e = np.eye(3)[int(np.argmin(np.abs(z)))]
    y = e - (e @ z) * z
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    R = np.column_stack([x, y, z])
    p = -side * y + out * z
    rpy = pin.rpy.matrixToRpy(R)
    return [float(v) for v in np.concatenate([p, rpy])]
