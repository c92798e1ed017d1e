"""``ravs-joint add-robot``: a robot config written from a URDF alone.

:func:`add_robot` chooses the ee frame and the joints to lock (:mod:`ravs_joint.robot.chain`),
the tool axis and a wrist-camera mount along it, finds a camera-down home by inverse kinematics
(:mod:`ravs_joint.robot.home`), and returns the robot config (the packaged robots' keys) with
the facts behind each choice; :func:`robot_yaml` renders it in the packaged files' layout and
:func:`report_lines` says what was chosen and what the user must still confirm.

Limits go through the same path as ``servo --urdf --limits``: the limits YAML is merged by
:func:`ravs_joint.sim.resolve.resolve_robot`, ``default_limits: true`` is read by
:meth:`RobotModel.from_config`. URDFs carry no acceleration or jerk limits: without ``--limits``
or ``--default-limits`` the command is refused.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import yaml

from ..config import file_kind, load_named
from ..errors import ConfigError
from ..robot import RobotModel
from ..robot.chain import MOUNT_OUT, MOUNT_SIDE, ChainChoice, ToolAxis, propose_chain, tool_axis, wrist_mount
from ..robot.home import HomeResult, HomeSearch, search_home
from ..robot.limits import DEFAULT_ACCEL_PER_VEL, DEFAULT_JERK_PER_ACCEL
from ..robot.urdf import lock_joints, parse_robot, resolve_urdf
from ..servo.task import TaskSpec
from ..sim.resolve import parse_lock, resolve_robot


@dataclass(frozen=True)
class AddRobotRequest:
    """The arguments of ``add-robot``.

    Attributes:
        urdf: URDF source (a file, ``erd:<path>`` or an example-robot-data name), or the MJCF
            file when ``mjcf``.
        mjcf: ``urdf`` is an MJCF file (``--mjcf``), written under the key ``mjcf:``.
        ee_frame: the frame to mount the camera on, or None to propose one.
        lock: ``J1,J2`` or ``J1=POS,..`` (rad or m), or None.
        limits: limits YAML path (``joints: {NAME: {velocity, acceleration, jerk}}``), or None.
        default_limits: write ``default_limits: true`` (documented defaults for what is missing).
        camera: camera name or YAML (its name picks the task's working distance).
        task: task name or YAML.
        name: the robot's name in the config (default: the output file's stem).
    """

    urdf: str
    ee_frame: str | None = None
    lock: str | None = None
    limits: str | None = None
    default_limits: bool = False
    camera: str = "d435"
    task: str = "dsub"
    name: str = "robot"
    mjcf: bool = False


def _source_key(cfg: Mapping[str, Any]) -> str:
    """``urdf`` or ``mjcf``: the key of the robot description in ``cfg``."""
    return "mjcf" if cfg.get("mjcf") else "urdf"


@dataclass(frozen=True)
class AddRobotResult:
    """What :func:`add_robot` found: the config and the facts behind it."""

    config: dict[str, Any]
    chain: ChainChoice
    axis: ToolAxis
    home: HomeResult
    working_distance: float
    dof: int
    seconds: float


def _urdf_text(source: str, key: str = "urdf") -> str:
    """The ``urdf:`` / ``mjcf:`` value to write: an absolute path for a file, the source as given otherwise."""
    return str(Path(source).expanduser().resolve()) if file_kind(source, f"--{key}") == "file" else source


def add_robot(req: AddRobotRequest) -> AddRobotResult:
    """The robot config of ``req`` (see the module).

    Raises:
        ConfigError, RobotModelError: bad input, or no camera-down home found (one line).
    """
    t0 = time.perf_counter()
    if req.limits is None and not req.default_limits:
        raise ConfigError("URDF and MJCF files carry no acceleration or jerk limits: give --limits YAML "
                          "(joints: {NAME: {acceleration, jerk}}) or --default-limits")
    base = load_named("planner", "default")
    camera = load_named("cameras", req.camera)
    cam_name = str(camera.get("name") or Path(req.camera).stem)
    task = TaskSpec.from_config(load_named("tasks", req.task))
    wd = task.distance(cam_name)
    path = resolve_urdf(req.urdf)
    full = parse_robot(path)
    chain = propose_chain(full, req.ee_frame, parse_lock(req.lock) if req.lock else {})
    axis = tool_axis(lock_joints(full, chain.lock, path.name), chain.ee_frame)
    key = "mjcf" if req.mjcf else "urdf"
    cfg = resolve_robot(**{key: _urdf_text(req.urdf, key)}, ee_frame=chain.ee_frame, limits=req.limits, defaults=base)
    cfg.update(name=req.name, lock=chain.lock, camera_mount=wrist_mount(axis.axis), default_limits=bool(req.default_limits))
    robot = RobotModel.from_config(cfg)
    home = search_home(robot, HomeSearch(working_distance=wd))
    cfg["home_q"] = [float(v) for v in home.angles]
    RobotModel.from_config(cfg)                      # the written config loads as it is
    return AddRobotResult(cfg, chain, axis, home, wd, robot.nv, time.perf_counter() - t0)


def _flow(value: Any) -> str:
    """``value`` as one line of flow-style YAML."""
    text = yaml.safe_dump(value, default_flow_style=True, width=10**6, sort_keys=False).strip()
    return text[:-3].strip() if text.endswith("...") else text


def _limits_source(res: AddRobotResult, limits: str | None) -> str:
    key = _source_key(res.config)
    parts = [f"Positions and velocities come from the {key.upper()} ({resolve_urdf(str(res.config[key])).name})."]
    if limits:
        parts.append(f"Accelerations and jerks (and any velocity override) come from {limits}.")
    if res.config.get("default_limits"):
        parts.append(f"Joints without them get the documented defaults (default_limits: true): acceleration "
                     f"{DEFAULT_ACCEL_PER_VEL:g} x velocity (rad/s^2), jerk {DEFAULT_JERK_PER_ACCEL:g} x acceleration "
                     "(rad/s^3): confirm against the maker's data before running a real arm.")
    parts.append("T_R and the Cartesian camera-twist limits are the packaged robot_defaults.")
    return " ".join(parts)


def robot_yaml(res: AddRobotResult, limits: str | None) -> str:
    """The config of ``res`` as the text of a robot YAML in the packaged robots' layout."""
    c, h, ax = res.config, res.home, res.axis
    p = h.camera.translation
    lines = [
        f"name: {_flow(c['name'])}",
        f"description: {_flow('Written by ravs-joint add-robot from ' + str(c[_source_key(c)]))}",
        f"{_source_key(c)}: {_flow(str(c[_source_key(c)]))}",
        f"ee_frame: {_flow(c['ee_frame'])}",
        f"lock: {_flow(dict(c['lock']))}",
        f"# Camera optical frame (OpenCV: z along the optical axis) in {c['ee_frame']}: the optical axis is",
        f"# the tool axis {np.round(ax.axis, 4).tolist()} (axis of {ax.joint}, signed by {ax.how});",
        f"# {MOUNT_SIDE * 100:g} cm beside the flange axis, {MOUNT_OUT * 100:g} cm out along it: a guess, measure yours.",
        f"camera_mount: {_flow([round(v, 10) for v in c['camera_mount']])}   # x y z (m), roll pitch yaw (rad), "
        "R = Rz(yaw) Ry(pitch) Rx(roll)",
        f"# Found by IK: camera {res.working_distance} m above the table point "
        f"({h.table_point[0]:.3f}, {h.table_point[1]:.3f}, {h.table_point[2]:.3f}) m, at ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m,",
        f"# tilt {h.tilt_deg:.4f} deg from straight down, 6x{res.dof} LOCAL camera Jacobian condition number "
        f"{h.condition:.1f}, every joint >= {h.clearance:.2f} from a limit, the +-70 mm / +-25 deg region reached.",
        f"home_q: {_flow([round(v, 10) for v in c['home_q']])}",
        f"T_R: {_flow(c['T_R'])}",
    ]
    joints = c.get("joints") or {}
    lines.append("joints: {}" if not joints else "joints:")
    lines += [f"  {_flow(n)}: {_flow(dict(e))}" for n, e in joints.items()]
    if c.get("default_limits"):
        lines.append("default_limits: true")
    lines.append("limits_source: >")
    lines += [f"  {ln}" for ln in _wrap(_limits_source(res, limits), 100)]
    lines.append("cartesian:")
    lines += [f"  {k}: {_flow(v)}" for k, v in c["cartesian"].items()]
    return "\n".join(lines) + "\n"


def _wrap(text: str, width: int) -> list[str]:
    out, line = [], ""
    for word in text.split():
        if line and len(line) + 1 + len(word) > width:
            out.append(line)
            line = word
        else:
            line = f"{line} {word}".strip()
    return out + ([line] if line else [])


def report_lines(res: AddRobotResult, out: str) -> list[str]:
    """What ``add-robot`` prints: each choice and why, and what the user must still confirm."""
    c, ch, h, ax = res.config, res.chain, res.home, res.axis
    ee_why = "proposed: the deepest link on the last arm joint of the longest chain" if ch.ee_proposed else "given"
    lines = [f"ravs-joint add-robot: {c['name']} from {c[_source_key(c)]} ({res.dof} DoF servoed)",
             f"  ee frame   {ch.ee_frame} ({ee_why}; --ee-frame to choose another)"]
    if ch.lock:
        auto = f"; locked automatically (they do not move the ee frame): {', '.join(ch.auto_locked)}" if ch.auto_locked else ""
        grip = f"; gripper joints: {', '.join(ch.grippers)}" if ch.grippers else ""
        lines.append(f"  lock       {_flow(dict(ch.lock))}{auto}{grip}")
    else:
        lines.append("  lock       none (every movable joint moves the ee frame)")
    m = c["camera_mount"]
    lines += [f"  tool axis  {np.round(ax.axis, 4).tolist()} in {ch.ee_frame}: axis of {ax.joint}, signed by {ax.how}",
              f"  mount      [{', '.join(f'{v:.4f}' for v in m)}] (m, rad): optical axis along the tool axis, "
              f"{MOUNT_SIDE * 100:g} cm beside it, {MOUNT_OUT * 100:g} cm out",
              f"  home q     [{', '.join(f'{v:.4f}' for v in c['home_q'])}]",
              f"  home       camera at ({', '.join(f'{v:.3f}' for v in h.camera.translation)}) m, "
              f"{res.working_distance} m above the table point ({', '.join(f'{v:.3f}' for v in h.table_point)}) m; "
              f"tilt {h.tilt_deg:.5f} deg from straight down",
              f"  score      camera Jacobian condition number {h.condition:.2f} (sigma_min {h.sigma_min:.4f}), the best of "
              f"{h.tried} camera-down solutions; least joint clearance {h.clearance:.3f}",
              f"  region     +-70 mm, +-25 deg: all {h.corners} corners reached by IK with the margin",
              f"  time       {res.seconds:.1f} s (home search {h.seconds:.1f} s)",
              f"  wrote      {out}",
              "  confirm:   the mount's offset is a guess (measure your camera's pose in the ee frame)"]
    if c.get("default_limits"):
        lines.append(f"  confirm:   acceleration and jerk limits defaulted (default_limits: true) on "
                     f"{_defaulted(c, res)}: give measured ones with --limits")
    lines.append(f"  next:      ravs-joint check-robot --robot {out}; ravs-joint servo --robot {out} --out DIR")
    return lines


def _defaulted(c: dict[str, Any], res: AddRobotResult) -> str:
    joints = c.get("joints") or {}
    names = RobotModel.from_config(c).joint_names
    missing = [n for n in names if not {"acceleration", "jerk"} <= set(joints.get(n) or {})]
    return ", ".join(missing) if missing else "no joint"


def write_robot(req: AddRobotRequest, out: str | Path) -> tuple[AddRobotResult, list[str]]:
    """Run :func:`add_robot`, write its YAML to ``out`` (whole, or not at all) and return the report lines."""
    from ..outdir import replacing
    out = Path(out)
    if out.suffix not in (".yaml", ".yml"):
        raise ConfigError(f"--out: a robot YAML file name ending in .yaml, got {out}")
    if file_kind(out.parent if str(out.parent) else ".", "--out folder") != "folder":
        raise ConfigError(f"--out: folder {out.parent} does not exist")
    res = add_robot(req)
    with replacing(out) as tmp:
        tmp.write_text(robot_yaml(res, req.limits), encoding="utf-8")
    return res, report_lines(res, str(out))


def request_from_args(urdf: str | None, ee_frame: str | None, lock: str | None, limits: str | None,
                      default_limits: bool, camera: str, task: str, out: str,
                      mjcf: str | None = None) -> AddRobotRequest:
    """The request of the command line's options (one of ``--urdf`` and ``--mjcf`` is required)."""
    if bool(urdf) == bool(mjcf):
        raise ConfigError("add-robot needs one of --urdf PATH and --mjcf PATH")
    return AddRobotRequest(str(urdf or mjcf), ee_frame, lock, limits, default_limits, camera, task, Path(out).stem,
                           mjcf=bool(mjcf))


__all__: Sequence[str] = ("AddRobotRequest", "AddRobotResult", "add_robot", "report_lines", "request_from_args",
                          "robot_yaml", "write_robot")
