"""MJCF (MuJoCo XML) robots through ``pin.buildModelFromMJCF``, with the top-level bodies' poses kept.

Pinocchio 4.1's MJCF reader drops the pose (``pos``/``quat``/``euler``/``axisangle``) of a
top-level body without a joint (MuJoCo Menagerie's UR5e base has ``quat="1 0 0 1"``): every
frame below it is then off by that transform against MuJoCo's own kinematics.
:func:`parse_mjcf` reads each top-level body's pose from the XML (``xml.etree``; MJCF's
``<compiler angle>`` default is degrees, ``eulerseq`` default ``xyz``) and, where Pinocchio's
pose of that body at the neutral configuration differs, composes the missing transform onto the
subtree's roots: the placements of its joints attached to the universe and of its frames
attached to the universe.

* :func:`is_mjcf`: the file's root element is ``<mujoco>``;
* :func:`home_keyframe`: the joint positions (rad or m, by joint name) of the keyframe ``home``.

Every refusal is one line (:class:`RobotModelError`) naming the file.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import RobotModelError

#: qpos entries per MuJoCo joint type.
_QPOS_SIZE = {"hinge": 1, "slide": 1, "ball": 4, "free": 7}


def _root(path: Path) -> ET.Element:
    """The root element of the XML file ``path``; a malformed file is refused in one line."""
    try:
        return ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise RobotModelError(f"cannot parse MJCF {path}: {exc}") from None


def is_mjcf(path: Path) -> bool:
    """``path`` is an XML file whose root element is ``<mujoco>`` (False for anything else)."""
    try:
        for _, elem in ET.iterparse(path, events=("start",)):
            return elem.tag == "mujoco"
    except (ET.ParseError, OSError, UnicodeDecodeError):
        return Path(path).suffix.lower() == ".xml" and Path(path).is_file()
    return False


def _floats(elem: ET.Element, key: str, n: int, path: Path) -> np.ndarray | None:
    """The attribute ``key`` of ``elem`` as ``n`` numbers, None when absent."""
    text = elem.get(key)
    if text is None:
        return None
    try:
        values = np.array([float(v) for v in text.split()], dtype=float)
    except ValueError:
        values = np.zeros(0)
    if values.size != n or not np.all(np.isfinite(values)):
        raise RobotModelError(f"MJCF {path}: body '{elem.get('name', '?')}' {key}=\"{text}\" is not {n} numbers")
    return values


def _axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix of ``angle`` (rad) about ``axis`` (normalised here)."""
    return pin.AngleAxis(angle, axis / np.linalg.norm(axis)).toRotationMatrix()


def body_pose(elem: ET.Element, degrees: bool, eulerseq: str, path: Path) -> pin.SE3:
    """The pose of the body ``elem`` in its parent (m, rad), as MuJoCo's compiler reads it.

    ``degrees``: ``<compiler angle="degree">`` (MJCF's default) for ``euler`` and ``axisangle``;
    ``eulerseq``: lower-case letters rotate with the frame, upper-case about fixed axes.
    """
    scale = math.pi / 180.0 if degrees else 1.0
    pos = _floats(elem, "pos", 3, path)
    rot = np.eye(3)
    quat, euler, axisangle = (_floats(elem, "quat", 4, path), _floats(elem, "euler", 3, path),
                              _floats(elem, "axisangle", 4, path))
    if sum(v is not None for v in (quat, euler, axisangle)) + sum(elem.get(k) is not None for k in ("xyaxes", "zaxis")) > 1:
        raise RobotModelError(f"MJCF {path}: body '{elem.get('name', '?')}' has more than one orientation attribute")
    if quat is not None:
        w, x, y, z = quat
        rot = pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
    elif euler is not None:
        for letter, angle in zip(eulerseq, euler * scale):
            step = _axis_rotation(np.eye(3)["xyz".index(letter.lower())], angle)
            rot = rot @ step if letter.islower() else step @ rot
    elif axisangle is not None:
        rot = _axis_rotation(axisangle[:3], axisangle[3] * scale)
    elif elem.get("xyaxes") is not None or elem.get("zaxis") is not None:
        raise RobotModelError(f"MJCF {path}: top-level body '{elem.get('name', '?')}' uses xyaxes/zaxis; "
                              "write its orientation as quat or euler")
    return pin.SE3(rot, np.zeros(3) if pos is None else pos)


def _compiler(root: ET.Element) -> tuple[bool, str]:
    """``(degrees, eulerseq)`` of the file's ``<compiler>`` (MJCF defaults: degrees, ``xyz``)."""
    comp = root.find("compiler")
    angle = (comp.get("angle") if comp is not None else None) or "degree"
    seq = (comp.get("eulerseq") if comp is not None else None) or "xyz"
    return angle == "degree", seq


def _subtree_names(body: ET.Element) -> tuple[set[str], set[str]]:
    """Names of the bodies and joints of the subtree rooted at ``body`` (itself included)."""
    bodies = {b.get("name") for b in body.iter("body") if b.get("name")}
    joints = {j.get("name") for j in body.iter("joint") if j.get("name")}
    return bodies, joints


def _restore_top_level_poses(model: pin.Model, root: ET.Element, path: Path) -> None:
    """Compose onto ``model`` the top-level body poses Pinocchio's reader dropped (see the module)."""
    world = root.find("worldbody")
    if world is None:
        raise RobotModelError(f"MJCF {path} has no <worldbody>")
    degrees, seq = _compiler(root)
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    for body in world.findall("body"):
        want = body_pose(body, degrees, seq, path)
        name = body.get("name")
        if not name or not model.existFrame(name, pin.FrameType.BODY):
            if not want.isIdentity(1e-12):
                raise RobotModelError(f"MJCF {path}: a top-level body with a pose needs a name (name=\"...\")")
            continue
        have = data.oMf[model.getFrameId(name, pin.FrameType.BODY)]
        fix = want * have.inverse()
        if fix.isIdentity(1e-12):
            continue
        bodies, joints = _subtree_names(body)
        for jid in range(1, model.njoints):
            if model.parents[jid] == 0 and model.names[jid] in joints:
                model.jointPlacements[jid] = fix * model.jointPlacements[jid]
        for frame in model.frames:
            if frame.parentJoint == 0 and frame.name in bodies | {f"{b}_fixed" for b in bodies}:
                frame.placement = fix * frame.placement


def parse_mjcf(path: Path) -> pin.Model:
    """The Pinocchio model of the MJCF file ``path``, its top-level bodies where MuJoCo puts them.

    Raises:
        RobotModelError: the file is not well-formed XML, Pinocchio refuses it, or a top-level
            body's pose cannot be read; one line naming the file.
    """
    root = _root(path)
    if root.tag != "mujoco":
        raise RobotModelError(f"MJCF {path}: the root element is <{root.tag}>, not <mujoco>")
    try:
        model = pin.buildModelFromMJCF(str(path))
    except (ValueError, RuntimeError, IndexError) as exc:
        detail = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise RobotModelError(f"cannot parse MJCF {path}: {detail}") from None
    _restore_top_level_poses(model, root, path)
    return model


def home_keyframe(path: Path) -> dict[str, float] | None:
    """Joint name -> position (rad or m) of the MJCF's keyframe named ``home``; None without one.

    Only hinge and slide joints are returned (a ball or free joint's values are skipped).

    Raises:
        RobotModelError: the keyframe's ``qpos`` is not as many numbers as the model's joints take.
    """
    root = _root(path)
    key = next((k for k in root.iter("key") if k.get("name") == "home"), None)
    if key is None or key.get("qpos") is None:
        return None
    world = root.find("worldbody")
    joints = [] if world is None else [(j.get("name"), "free" if j.tag == "freejoint" else j.get("type") or "hinge")
                                       for j in world.iter() if j.tag in ("joint", "freejoint")]
    try:
        qpos = [float(v) for v in key.get("qpos", "").split()]
    except ValueError:
        raise RobotModelError(f"MJCF {path}: keyframe 'home' qpos is not numbers") from None
    if len(qpos) != sum(_QPOS_SIZE.get(t, 1) for _, t in joints):
        raise RobotModelError(f"MJCF {path}: keyframe 'home' has {len(qpos)} qpos values, the joints take "
                              f"{sum(_QPOS_SIZE.get(t, 1) for _, t in joints)}")
    out, i = {}, 0
    for name, kind in joints:
        if kind in ("hinge", "slide") and name:
            out[name] = qpos[i]
        i += _QPOS_SIZE.get(kind, 1)
    return out
