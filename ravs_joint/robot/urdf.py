"""From a URDF source to the Pinocchio model that is servoed.

* :func:`resolve_urdf`: a file, a name in the package's ``urdf/`` folder, ``erd:<path inside
  example-robot-data's robots/ folder>`` or an example-robot-data loader name such as ``panda``;
* :func:`parse_urdf`: ``pin.buildModelFromUrdf`` with urdfdom's error line as the message;
* :func:`parse_robot`: :func:`parse_urdf`, or :func:`.mjcf.parse_mjcf` for an MJCF file (root
  element ``<mujoco>``);
* :func:`lock_joints`: named 1-DoF joints fixed at given positions (grippers, fingers) with
  ``pin.buildReducedModel``;
* :func:`joint_table`: the joint names and kinds (revolute, prismatic, continuous) of the model,
  refusing any other joint type.

Every refusal is one line (:class:`RobotModelError`).
"""

from __future__ import annotations

import contextlib
import math
import os
import tempfile
from pathlib import Path
from typing import Iterator, Mapping

import pinocchio as pin

from ..config import URDF_DIR, file_kind, refuse_folder
from ..errors import RobotModelError
from .mjcf import is_mjcf, parse_mjcf

_REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}
_PRISMATIC = {"JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"}
_CONTINUOUS = {"JointModelRUBX", "JointModelRUBY", "JointModelRUBZ", "JointModelRevoluteUnboundedUnaligned"}


@contextlib.contextmanager
def _captured_stderr() -> Iterator[list[str]]:
    """Capture what C++ code (urdfdom) prints on file descriptor 2 into a list of lines."""
    lines: list[str] = []
    try:
        fd = 2
        saved = os.dup(fd)
    except OSError:  # no real stderr (embedded interpreters): capture nothing
        yield lines
        return
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), fd)
        try:
            yield lines
        finally:
            os.dup2(saved, fd)
            os.close(saved)
            tmp.seek(0)
            lines.extend(tmp.read().decode(errors="replace").splitlines())


def resolve_urdf(source: str | Path) -> Path:
    """Path of a URDF given as a file, a packaged name, ``erd:<relative path>`` or an example-robot-data name.

    Raises:
        RobotModelError: nothing matches, or ``source`` is a folder (and no example-robot-data
            name); the message says what was tried.
    """
    s = str(source)
    p = Path(s).expanduser()
    if file_kind(p, "URDF", RobotModelError) == "file":
        return p.resolve()
    if file_kind(URDF_DIR / s, "URDF", RobotModelError) == "file":
        return URDF_DIR / s
    if s.startswith("erd:") or not s.endswith(".urdf"):
        try:
            return _example_robot_data_urdf(s)
        except RobotModelError:
            refuse_folder(p, "URDF", (".urdf",), RobotModelError)   # a folder, not an example-robot-data name
            raise
    refuse_folder(p, "URDF", (".urdf",), RobotModelError)
    raise RobotModelError(f"URDF file not found: {s}")


def _example_robot_data_urdf(s: str) -> Path:
    """Path of ``erd:<relative path>`` or of an example-robot-data loader name's URDF."""
    rel = s[4:] if s.startswith("erd:") else None
    try:
        import example_robot_data as erd
        from example_robot_data.robots_loader import ROBOTS
    except ImportError:  # pragma: no cover - a declared dependency
        raise RobotModelError(f"URDF '{s}': example-robot-data is not installed") from None
    if rel is None:
        loader = ROBOTS.get(s)
        if loader is None:
            raise RobotModelError(f"URDF '{s}' is neither a file nor an example-robot-data robot name")
        rel = str(Path(loader.path) / loader.urdf_subpath / loader.urdf_filename)
    try:
        with _captured_stderr():
            root = erd.getModelPath(rel)
    except (IOError, OSError, ValueError):
        raise RobotModelError(f"URDF '{s}': not found in example-robot-data") from None
    return Path(root) / rel


#: The largest URDF read (bytes): a robot's URDF is tens of kB, meshes are separate files.
MAX_URDF_BYTES = 64 * 1024 * 1024


def parse_urdf(path: Path) -> pin.Model:
    """The Pinocchio model of the URDF file ``path``; a parse error is refused with urdfdom's own
    line, a file larger than :data:`MAX_URDF_BYTES` before it is read."""
    size = Path(path).stat().st_size
    if size > MAX_URDF_BYTES:
        raise RobotModelError(f"URDF {path} is {size / 2**20:.0f} MiB: a URDF is at most {MAX_URDF_BYTES // 2**20} MiB "
                              "(is it the right file?)")
    try:
        with _captured_stderr() as lines:
            model = pin.buildModelFromUrdf(str(path))
    except (ValueError, RuntimeError) as exc:
        detail = next((ln.split("Error:", 1)[1].strip() for ln in lines if "Error:" in ln), str(exc).splitlines()[0])
        raise RobotModelError(f"cannot parse URDF {path}: {detail}") from None
    return model


def parse_robot(path: Path) -> pin.Model:
    """The Pinocchio model of a URDF or, when its root element is ``<mujoco>``, an MJCF file
    (:func:`.mjcf.parse_mjcf`, top-level body poses kept)."""
    return parse_mjcf(path) if is_mjcf(path) else parse_urdf(path)


def lock_joints(full: pin.Model, lock: Mapping[str, float | None], urdf_name: str) -> pin.Model:
    """``full`` without the joints of ``lock`` (joint name -> position, rad or m; None: 0, or the
    middle of a range without 0), which are fixed at their positions. A continuous joint (two
    configuration values, cos and sin) is locked at an angle (rad, any value; None: 0).

    Raises:
        RobotModelError: a joint is unknown or has more than one DoF, or its position is not a
            number or outside its range. ``urdf_name`` names the file in the messages.
    """
    if not lock:
        return full
    ids, q_ref = [], pin.neutral(full)
    for jname, value in lock.items():
        if not full.existJointName(jname):
            raise RobotModelError(f"--lock: unknown joint '{jname}' in {urdf_name}")
        jid = full.getJointId(jname)
        joint = full.joints[jid]
        continuous = joint.nq == 2 and joint.nv == 1          # revolute unbounded: (cos, sin)
        if joint.nq != 1 and not continuous:
            raise RobotModelError(f"--lock: joint '{jname}' has {joint.nq} configuration values and {joint.nv} DoF; "
                                  "only 1-DoF joints can be locked")
        lo, hi = (-math.inf, math.inf) if continuous else (float(full.lowerPositionLimit[joint.idx_q]),
                                                           float(full.upperPositionLimit[joint.idx_q]))
        if value is None:  # no position given: 0 if the range allows, else its middle
            value = 0.0 if lo <= 0.0 <= hi else 0.5 * (lo + hi)
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise RobotModelError(f"lock position of '{jname}' must be a number, got {value!r}") from None
        if not (lo <= v <= hi) or not math.isfinite(v):
            raise RobotModelError(f"--lock: position {v} of '{jname}' is outside its range [{lo}, {hi}]")
        if continuous:
            q_ref[joint.idx_q:joint.idx_q + 2] = (math.cos(v), math.sin(v))
        else:
            q_ref[joint.idx_q] = v
        ids.append(jid)
    try:
        return pin.buildReducedModel(full, ids, q_ref)
    except (ValueError, RuntimeError) as exc:   # e.g. a root link named 'universe': "Several frames match"
        detail = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise RobotModelError(f"--lock: Pinocchio cannot lock {', '.join(lock)} in {urdf_name}: {detail}"
                              + (" (a link named 'universe' clashes with Pinocchio's own root frame: rename it)"
                                 if any(f.name == "universe" for f in full.frames[1:]) else "")) from None


def joint_table(m: pin.Model) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """Joint names and kinds (``revolute``, ``prismatic``, ``continuous``) of ``m`` in model order.

    Raises:
        RobotModelError: a joint of another type (it cannot be servoed: lock it).
    """
    names, kinds = [], []
    for jid in range(1, m.njoints):
        short = m.joints[jid].shortname()
        if short in _REVOLUTE:
            kind = "revolute"
        elif short in _PRISMATIC:
            kind = "prismatic"
        elif short in _CONTINUOUS:
            kind = "continuous"
        else:
            raise RobotModelError(f"joint '{m.names[jid]}' of type {short} cannot be servoed; lock it")
        names.append(m.names[jid])
        kinds.append(kind)
    return tuple(names), tuple(kinds)
