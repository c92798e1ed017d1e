"""A run's ROS 2 bag: the topics of :data:`TOPICS` from the run's records, written with
``rosbags`` in MCAP storage to one file.

The records (:class:`BagRun`: the ticks of ``trajectory.npz``, the status events of run.json, the
images) become messages (:mod:`.messages`) stamped with the simulated clock (:func:`.messages.stamp_ns`),
which are written in time order into ``rosbags``' rosbag2 folder beside the target under a
temporary name; its one ``.mcap`` file, which carries the schemas, the channels and the rosbag2
metadata itself, is then moved onto the target (``os.replace``): a bag under its name is always
complete. Chunks are zstd-compressed.
"""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from ..camera import Camera
from ..errors import ConfigError
from ..perception.obb import OBB
from ..robot import RobotModel
from ..sim.loop import Trajectory
from ..sim.scene import Scene
from .messages import DISTRO, Messages, stamp_ns
from .tree import CAMERA, WORLD, RobotTree, scene_frames

#: Topic -> message type of every topic a run's bag has.
TOPICS: dict[str, str] = {
    "/robot_description": "std_msgs/msg/String",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/joint_command": "std_msgs/msg/Float64MultiArray",
    "/servo/twist": "geometry_msgs/msg/TwistStamped",
    "/servo/error": "std_msgs/msg/Float64MultiArray",
    "/servo/error_mm": "std_msgs/msg/Float64",
    "/servo/error_deg": "std_msgs/msg/Float64",
    "/servo/status": "diagnostic_msgs/msg/DiagnosticStatus",
    "/camera/image/compressed": "sensor_msgs/msg/CompressedImage",
    "/camera/camera_info": "sensor_msgs/msg/CameraInfo",
    "/detection": "geometry_msgs/msg/PolygonStamped",
    "/detection/marker": "visualization_msgs/msg/ImageMarker",
}
#: Topics offered latched (transient local): players hand their last message to late subscribers.
LATCHED = ("/robot_description", "/tf_static")
#: The label of ``/servo/error``'s four values.
ERROR_LABEL = "dx_mm,dy_mm,dphi_deg,px"

INSTALL_HINT = "pip install ravs-joint[bag]"


def require_rosbags() -> None:
    """Refuse, in one line, when the ``bag`` extra is not installed.

    Raises:
        ConfigError: ``rosbags`` cannot be imported.
    """
    try:
        import rosbags.rosbag2  # noqa: F401
        import rosbags.typesys  # noqa: F401
    except ImportError:
        raise ConfigError(f"writing a ROS 2 bag needs the rosbags package: {INSTALL_HINT}") from None


@dataclass
class BagRun:
    """What a run's bag is made of.

    Attributes:
        robot: the robot model (joint names, forward kinematics).
        camera: the camera model (CameraInfo).
        scene: the table and the object (``/tf_static``).
        latency: the detector's capture-to-landing time (s): a detection is logged when it landed.
        trajectory: the run's records (``trajectory.npz``'s arrays: a live run's
            :class:`~ravs_joint.sim.loop.LoopResult` is one).
        events: run.json's status events.
        images: ``(t_capture, jpeg bytes)`` in capture order.
        urdf: the robot description's text (None: no ``/robot_description``, e.g. an MJCF robot).
    """

    robot: RobotModel
    camera: Camera
    scene: Scene
    latency: float
    trajectory: Trajectory
    events: Sequence[dict[str, Any]]
    images: Iterable[tuple[float, bytes]]
    urdf: str | None


def _messages(run: BagRun, msgs: Messages) -> list[tuple[int, str, memoryview]]:
    """Every message of the bag as ``(bag time ns, topic, CDR bytes)``, in time order (at one time,
    in the order of :data:`TOPICS`)."""
    out: list[tuple[int, int, str, memoryview]] = []
    order = {topic: i for i, topic in enumerate(TOPICS)}
    serialize = msgs.ts.serialize_cdr

    def add(ns: int, topic: str, msg: Any) -> None:
        out.append((ns, order[topic], topic, serialize(msg, TOPICS[topic])))

    t0 = stamp_ns(0.0)
    if run.urdf is not None:
        add(t0, "/robot_description", msgs.string(run.urdf))
    tree = RobotTree(run.robot)
    robot, tr = run.robot, run.trajectory
    q0 = robot.q_from_angles(tr.q[0]) if tr.q.shape[0] else robot.home_q
    fixed = [(e.parent, e.child, M) for e, M in zip(tree.fixed, tree.transforms(q0, tree.fixed)) if e.child != WORLD]
    add(t0, "/tf_static", msgs.tf(t0, fixed + scene_frames(run.scene)))
    names = list(robot.limits.names)
    moving = (*tree.moving, tree.camera)
    pairs = [(e.parent, e.child) for e in moving]
    poses = tree.poses(np.array([robot.q_from_angles(a) for a in tr.q]).reshape(-1, robot.nq), moving)
    for k in range(tr.t.shape[0]):
        ns = stamp_ns(float(tr.t[k]))
        add(ns, "/tf", msgs.tf_rows(ns, pairs, poses[k]))
        add(ns, "/joint_states", msgs.joint_state(ns, names, tr.q[k], tr.qd_cmd[k]))
        add(ns, "/joint_command", msgs.float_array(tr.qd_cmd[k], "velocity:" + ",".join(names)))
        add(ns, "/servo/twist", msgs.twist(ns, CAMERA, tr.twist_cmd[k]))
        dx, dy, dphi, px = (float(x) for x in tr.err[k])
        add(ns, "/servo/error", msgs.float_array(np.array([dx * 1e3, dy * 1e3, np.degrees(dphi), px]), ERROR_LABEL))
        add(ns, "/servo/error_mm", msgs.float64(np.hypot(dx, dy) * 1e3))
        add(ns, "/servo/error_deg", msgs.float64(np.degrees(dphi)))
    for ev in run.events:
        add(stamp_ns(float(ev["t"])), "/servo/status", msgs.status(ev, robot.name))
    t_end = float(tr.t[-1]) if tr.t.shape[0] else -1.0
    for t_c, data in run.images:
        if t_c > t_end + 1e-9:          # grabbed at a tick that an exception or a signal left unrecorded
            continue
        ns = stamp_ns(t_c)
        add(ns, "/camera/image/compressed", msgs.compressed_image(ns, CAMERA, data))
        add(ns, "/camera/camera_info", msgs.camera_info(ns, CAMERA, run.camera))
    for t_c, row in zip(tr.det_t, tr.det_obb):
        stamp, landed = stamp_ns(float(t_c)), stamp_ns(float(t_c) + run.latency)
        corners = None if not np.all(np.isfinite(row[:5])) else OBB.make(*row[:5]).corners()
        if corners is not None:
            add(landed, "/detection", msgs.polygon(stamp, CAMERA, corners))
        add(landed, "/detection/marker", msgs.image_marker(stamp, CAMERA, corners))
    out.sort(key=lambda e: (e[0], e[1]))
    return [(ns, topic, data) for ns, _, topic, data in out]


def _qos_latched() -> list[Any]:
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
    zero = QosTime(0, 0)
    return [Qos(QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL, zero, zero,
                QosLiveliness.AUTOMATIC, zero, False)]


def write_bag(path: Path, run: BagRun) -> dict[str, int]:
    """Write ``run`` as the ROS 2 bag (MCAP) ``path``; returns the message count per topic.

    A folder ``.NAME.partial`` beside ``path`` (``NAME`` its file name) holds the bag while it is
    written; whatever happens, it is removed, and only a complete bag is moved onto ``path``.

    Raises:
        ConfigError: the ``bag`` extra is not installed.
    """
    require_rosbags()
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    path = Path(path)
    ts = get_typestore(getattr(Stores, DISTRO))
    entries = _messages(run, Messages(ts))
    work = path.with_name(f".{path.name}.partial")
    tmp = work / path.stem          # rosbags writes tmp/STEM.mcap: its metadata names the file STEM.mcap
    shutil.rmtree(work, ignore_errors=True)
    counts = {topic: 0 for topic in TOPICS}
    try:
        writer = Writer(tmp, version=9, storage_plugin=StoragePlugin.MCAP)
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        with writer:
            present = {topic for _, topic, _ in entries}
            conns = {topic: writer.add_connection(topic, typ, typestore=ts,
                                                  offered_qos_profiles=_qos_latched() if topic in LATCHED else ())
                     for topic, typ in TOPICS.items() if topic in present or topic != "/robot_description"}
            for ns, topic, data in entries:
                writer.write(conns[topic], ns, data)
                counts[topic] += 1
        os.replace(tmp / f"{tmp.name}.mcap", path)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return {k: v for k, v in counts.items() if k in conns}
