"""The robot in MuJoCo: its own URDF or MJCF, velocity actuators, gravity compensation, torque limits.

:func:`robot_spec` loads the file the :class:`~ravs_joint.robot.RobotModel` was built from into
an ``mujoco.MjSpec``:

* **URDF.** ``package://PKG/...`` mesh paths are resolved against the URDF's own folders (a
  parent folder named ``PKG``) and ``ROS_PACKAGE_PATH``; meshes MuJoCo cannot read (anything
  but .stl, .obj and .msh, e.g. Collada .dae) and meshes not found are dropped, each named in
  :attr:`MujocoRobotSpec.dropped`. Visual geometry is kept (``discardvisual`` off), static links
  are not fused (``fusestatic`` off), so every link keeps its body and its frame.
* **Inertials.** A link without an ``<inertial>`` (or with a smaller one) gets
  :attr:`Physics.min_mass` (kg) and :attr:`Physics.min_inertia` (kg m²): MuJoCo's ``boundmass``
  and ``boundinertia``. These are the documented defaults; the figures of a robot that needs
  them say nothing about its real dynamics.
* **Actuators.** One velocity actuator per servoed joint, ``τ = kv (q̇_cmd − q̇)``, with
  ``kv_i = M_ii(q_home) / tau`` (N m s/rad): each joint's own inertia at home (the diagonal of
  the joint-space mass matrix, its armature included), so a light wrist joint gets a small gain
  and every joint the same bandwidth ``1 / tau``. One gain for all joints chatters on the light
  ones. Integrated implicitly (``implicitfast``), so the gains are stable at any time step.
* **Gravity compensation.** Every robot body has ``gravcomp = 1`` and every servoed joint
  ``actuatorgravcomp``: the compensation goes through the actuators and counts toward their
  torque limit.
* **Torque limits.** A joint's ``effort`` (the model's ``effortLimit``, N m or N) bounds its
  total actuator force (``actfrcrange``, the compensation included); a joint without one
  (0 or unbounded) is unlimited.
* **Locked joints** (``lock`` of the robot config) are held at their positions by a joint
  equality constraint.

Contacts are off (the arm hovers over the table; nothing is grasped). The robot's geoms are put
in group :data:`ROBOT_GROUP`, which the wrist camera does not render. Units: SI, radians.
"""

from __future__ import annotations

import math
import os
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ...config import Params, boolean, param, positive
from ...errors import ConfigError
from ...robot import RobotModel
from ...robot.mjcf import is_mjcf

#: Mesh files MuJoCo reads.
MESH_SUFFIXES = (".stl", ".obj", ".msh")
#: The geom group of the robot's links; the scene's geoms are group 0, the only one the wrist
#: camera renders (the camera frame may lie inside a link's mesh, and the kinematic world's
#: camera sees no link either).
ROBOT_GROUP = 3


@dataclass(frozen=True)
class Physics(Params):
    """How the MuJoCo world simulates the robot (section ``sim.mujoco``).

    Attributes:
        tau: the velocity loop's time constant (s): each joint's gain is its inertia over ``tau``.
        max_dt: the longest physics step (s): the controller period ``T_R`` is split into
            ``ceil(T_R / max_dt)`` steps.
        min_mass: the least mass of a link (kg), MuJoCo's ``boundmass`` (links without an inertial).
        min_inertia: the least principal inertia of a link (kg m²), MuJoCo's ``boundinertia``.
        noise: add the scene's sensor noise to the rendered images (its ``Appearance.noise``).
    """

    SECTION = "sim.mujoco"
    tau: float = param(0.0025, positive)
    max_dt: float = param(0.001, positive)
    min_mass: float = param(0.01, positive)
    min_inertia: float = param(1e-5, positive)
    noise: bool = param(True, boolean)


@dataclass
class MujocoRobotSpec:
    """The robot's ``MjSpec`` and what loading it changed.

    Attributes:
        spec: the MuJoCo model specification (the scene is added to it after).
        joints: the servoed joints' names in the :class:`RobotModel`'s order.
        locked: locked joint name -> position (rad or m).
        dropped: the mesh files left out (unreadable format or not found).
    """

    spec: Any
    joints: tuple[str, ...]
    locked: dict[str, float] = field(default_factory=dict)
    dropped: tuple[str, ...] = ()


def robot_spec(robot: RobotModel, lock: Mapping[str, float | None] | None = None) -> MujocoRobotSpec:
    """The robot of ``robot.urdf_path`` (URDF or MJCF) as an ``MjSpec`` (no actuators yet:
    :func:`add_actuators`), with ``lock`` (the robot config's) held by equality constraints.

    Raises:
        ConfigError: MuJoCo cannot parse the file (its message's first line), or a servoed joint
            is not in the MuJoCo model.
    """
    import mujoco
    path = Path(robot.urdf_path)
    dropped: tuple[str, ...] = ()
    try:
        if is_mjcf(path):
            spec = mujoco.MjSpec.from_file(str(path))
        else:
            text, dropped = prepared_urdf(path)
            with tempfile.TemporaryDirectory() as tmp:
                tmp_path = Path(tmp) / path.name
                tmp_path.write_text(text)
                spec = mujoco.MjSpec.from_file(str(tmp_path))
    except Exception as exc:    # mujoco raises ValueError with the parser's message
        raise ConfigError(f"MuJoCo cannot load {path.name}: {str(exc).strip().splitlines()[0]}") from None
    spec.compiler.discardvisual = False
    missing = [n for n in robot.joint_names if spec.joint(n) is None]
    if missing:
        raise ConfigError(f"MuJoCo's model of {path.name} has no joint {', '.join(missing)} (the servoed joints must "
                          "keep their names)")
    locked = locked_positions(spec, robot.joint_names, dict(lock or {}))
    for name, value in locked.items():
        eq = spec.add_equality(type=mujoco.mjtEq.mjEQ_JOINT, name1=name)
        data = np.zeros(len(eq.data))       # joint equality: q = data[0] + data[1] q2 + ... (no second joint)
        data[0] = value
        eq.data = data
    return MujocoRobotSpec(spec, tuple(robot.joint_names), locked, dropped)


def locked_positions(spec: Any, servoed: tuple[str, ...], lock: Mapping[str, float | None]) -> dict[str, float]:
    """Every MuJoCo joint that is not servoed and its held position: ``lock``'s value, else 0 or
    the middle of a range without 0 (the rule of :func:`ravs_joint.robot.urdf.lock_joints`)."""
    out = {}
    for j in spec.joints:
        if j.name in servoed or not j.name:
            continue
        v = lock.get(j.name)
        if v is None:
            lo, hi = (float(j.range[0]), float(j.range[1])) if j.limited == 1 else (-math.inf, math.inf)
            v = 0.0 if lo <= 0.0 <= hi else 0.5 * (lo + hi)
        out[j.name] = float(v)
    return out


def prepared_urdf(path: Path) -> tuple[str, tuple[str, ...]]:
    """The URDF text MuJoCo is given: absolute mesh paths, unreadable or missing meshes dropped
    (their ``<visual>`` or ``<collision>`` removed), and MuJoCo's compiler options (keep visuals,
    keep static links, keep paths). Returns the text and the dropped mesh files."""
    try:
        tree = ET.parse(path)
    except ET.ParseError as exc:
        raise ConfigError(f"{path.name}: not XML ({exc})") from None
    root = tree.getroot()
    dropped = []
    for link in root.iter("link"):
        for kind in ("visual", "collision"):
            for elem in list(link.findall(kind)):
                mesh = elem.find("geometry/mesh")
                if mesh is None:
                    continue
                resolved = resolve_mesh(mesh.get("filename", ""), path)
                if resolved is None or resolved.suffix.lower() not in MESH_SUFFIXES:
                    dropped.append(mesh.get("filename", ""))
                    link.remove(elem)
                else:
                    mesh.set("filename", str(resolved))
    for old in root.findall("mujoco"):
        root.remove(old)
    extra = ET.SubElement(root, "mujoco")
    ET.SubElement(extra, "compiler", {"discardvisual": "false", "fusestatic": "false", "strippath": "false"})
    return ET.tostring(root, encoding="unicode"), tuple(sorted(set(dropped)))


def resolve_mesh(filename: str, urdf: Path) -> Path | None:
    """The file a URDF mesh ``filename`` names (``package://PKG/rest``, ``file://``, relative to
    the URDF or absolute), or None when it is not found."""
    if filename.startswith("package://"):
        pkg, _, rest = filename[len("package://"):].partition("/")
        roots = [p for p in urdf.resolve().parents if p.name == pkg]
        for entry in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
            if entry:
                roots += [Path(entry)] if Path(entry).name == pkg else [Path(entry) / pkg]
        for r in roots:
            if (r / rest).is_file():
                return (r / rest).resolve()
        return None
    if filename.startswith("file://"):
        filename = filename[len("file://"):]
    p = Path(filename)
    p = p if p.is_absolute() else urdf.parent / p
    return p.resolve() if p.is_file() else None


def joint_effort(robot: RobotModel) -> np.ndarray:
    """Each servoed joint's effort limit (nv,) N m or N, ``inf`` where the model has none."""
    m = robot.model
    out = np.full(robot.nv, np.inf)
    for i, name in enumerate(robot.joint_names):
        j = m.joints[m.getJointId(name)]
        e = float(m.effortLimit[j.idx_v])
        out[i] = e if np.isfinite(e) and e > 0 else np.inf
    return out


def configure(spec: Any, robot: RobotModel, physics: Physics, T_R: float) -> int:
    """Set the physics options on ``spec``: time step, integrator, gravity along the robot's,
    contacts off, mass bounds, gravity compensation. Returns the physics steps per ``T_R``."""
    import mujoco
    substeps = max(1, int(math.ceil(T_R / physics.max_dt - 1e-9)))
    spec.option.timestep = T_R / substeps
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.gravity = 9.81 * np.asarray(robot.gravity, dtype=float)
    spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    spec.compiler.boundmass = physics.min_mass
    spec.compiler.boundinertia = physics.min_inertia
    for body in spec.bodies:
        if body.name != "world":
            body.gravcomp = 1.0
    for geom in spec.geoms:          # the robot's own geometry: out of the wrist camera's view (:data:`ROBOT_GROUP`)
        geom.group = ROBOT_GROUP
    return substeps


def add_actuators(spec: Any, robot: RobotModel, physics: Physics, m: Any, home_qpos: np.ndarray,
                  dof_adr: np.ndarray) -> np.ndarray:
    """One velocity actuator per servoed joint with the gain ``M_ii(home) / tau`` and the
    joint's effort limit, in :class:`RobotModel` order; ``m`` is ``spec`` compiled without them
    (the mass matrix is the same with them). Returns the gains (nv,) N m s/rad."""
    import mujoco
    d = mujoco.MjData(m)
    d.qpos[:] = home_qpos
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)      # MuJoCo 4: (model, data, dst)
    kv = np.array([M[a, a] for a in dof_adr]) / physics.tau
    effort = joint_effort(robot)
    for name, gain, e in zip(robot.joint_names, kv, effort):
        joint = spec.joint(name)
        joint.actgravcomp = True
        if np.isfinite(e):
            joint.actfrclimited = True
            joint.actfrcrange = [-e, e]
        act = spec.add_actuator(name=f"velocity:{name}", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_velocity(kv=float(gain))
    return kv
