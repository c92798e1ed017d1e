"""The ROS 2 messages of a run, standard types only, built with a ``rosbags`` typestore.

Each function takes plain values (NumPy arrays, SE3 poses, the camera model) and returns the
message object and its type name; serialization (CDR) and the bag are :mod:`.write`'s. Times are
nanoseconds of the bag's clock (:func:`stamp_ns`): the simulated clock's ``t = 0`` is
:data:`EPOCH_NS`.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
import pinocchio as pin

from ..camera import Camera

#: The bag time of the simulated clock's t = 0: 2023-11-14 22:13:20 UTC (1.7e9 s after the Unix
#: epoch; a fixed time, so that two bags of the same run are the same, and not 0, which ROS tools
#: take for "no time").
EPOCH_NS = 1_700_000_000 * 10**9

#: The ROS distribution whose message definitions the bag carries (the types used here are the
#: same in Humble, Jazzy and later).
DISTRO = "ROS2_JAZZY"

#: DiagnosticStatus levels per status (others are OK: AT_REST, ALIGNED).
_WARN = {"FALLBACK_RUCKIG", "VELOCITY_SCALED", "JOINT_LIMIT", "SINGULARITY", "DETECTION_LOST", "DETECTION_REJECTED"}
_ERROR = {"PLAN_FAILED", "DETECTION_TIMEOUT", "TARGET_LOST"}


def stamp_ns(t: float) -> int:
    """The bag time (ns) of the simulated time ``t`` (s), rounded to the nanosecond."""
    return EPOCH_NS + int(round(t * 1e9))


class Messages:
    """Builds the run's messages from a typestore (``rosbags.typesys.get_typestore``)."""

    def __init__(self, typestore: Any) -> None:
        self.ts = typestore
        T = typestore.types
        self.T = T
        self._Time, self._Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
        self._Vec, self._Quat = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]

    # ------------------------------------------------------------------ pieces
    def header(self, ns: int, frame_id: str = "") -> Any:
        return self._Header(self._Time(ns // 10**9, ns % 10**9), frame_id)

    def _transform(self, M: pin.SE3) -> Any:
        x, y, z, w = pin.Quaternion(M.rotation).coeffs()        # Eigen's order: x, y, z, w
        p = M.translation
        return self.T["geometry_msgs/msg/Transform"](self._Vec(float(p[0]), float(p[1]), float(p[2])),
                                                     self._Quat(float(x), float(y), float(z), float(w)))

    def _array(self, values: np.ndarray, label: str) -> Any:
        dim = self.T["std_msgs/msg/MultiArrayDimension"](label, int(values.size), int(values.size))
        return self.T["std_msgs/msg/Float64MultiArray"](self.T["std_msgs/msg/MultiArrayLayout"]([dim], 0),
                                                        np.ascontiguousarray(values, dtype=np.float64))

    # ------------------------------------------------------------------ messages
    def joint_state(self, ns: int, names: Sequence[str], position: np.ndarray, velocity: np.ndarray) -> Any:
        """sensor_msgs/JointState: positions (rad or m) and velocities (rad/s or m/s); no effort."""
        return self.T["sensor_msgs/msg/JointState"](self.header(ns), list(names), np.asarray(position, np.float64),
                                                    np.asarray(velocity, np.float64), np.zeros(0))

    def float_array(self, values: np.ndarray, label: str) -> Any:
        """std_msgs/Float64MultiArray with one dimension named ``label``."""
        return self._array(np.asarray(values, np.float64), label)

    def float64(self, value: float) -> Any:
        return self.T["std_msgs/msg/Float64"](float(value))

    def string(self, text: str) -> Any:
        return self.T["std_msgs/msg/String"](text)

    def tf(self, ns: int, edges: Sequence[tuple[str, str, pin.SE3]]) -> Any:
        """tf2_msgs/TFMessage of ``(parent, child, pose of child in parent)``."""
        TS = self.T["geometry_msgs/msg/TransformStamped"]
        return self.T["tf2_msgs/msg/TFMessage"]([TS(self.header(ns, p), c, self._transform(M)) for p, c, M in edges])

    def tf_rows(self, ns: int, names: Sequence[tuple[str, str]], rows: np.ndarray) -> Any:
        """tf2_msgs/TFMessage of ``(parent, child)`` with poses ``rows`` (E, 7): ``x, y, z, qx, qy, qz, qw``."""
        TS, Tr = self.T["geometry_msgs/msg/TransformStamped"], self.T["geometry_msgs/msg/Transform"]
        V, Q = self._Vec, self._Quat
        return self.T["tf2_msgs/msg/TFMessage"]([TS(self.header(ns, p), c, Tr(V(x, y, z), Q(qx, qy, qz, qw)))
                                                 for (p, c), (x, y, z, qx, qy, qz, qw) in zip(names, rows.tolist())])

    def twist(self, ns: int, frame_id: str, twist: np.ndarray) -> Any:
        """geometry_msgs/TwistStamped of ``[v; ω]`` (6,) in ``frame_id``."""
        v = [float(x) for x in twist]
        return self.T["geometry_msgs/msg/TwistStamped"](
            self.header(ns, frame_id), self.T["geometry_msgs/msg/Twist"](self._Vec(*v[:3]), self._Vec(*v[3:])))

    def camera_info(self, ns: int, frame_id: str, cam: Camera) -> Any:
        """sensor_msgs/CameraInfo of the pinhole model: K, P (no baseline), R = I, plumb_bob with
        zero distortion (the simulated camera has none)."""
        k = np.array([cam.fx, 0.0, cam.cx, 0.0, cam.fy, cam.cy, 0.0, 0.0, 1.0])
        p = np.array([cam.fx, 0.0, cam.cx, 0.0, 0.0, cam.fy, cam.cy, 0.0, 0.0, 0.0, 1.0, 0.0])
        roi = self.T["sensor_msgs/msg/RegionOfInterest"](0, 0, 0, 0, False)
        return self.T["sensor_msgs/msg/CameraInfo"](self.header(ns, frame_id), int(cam.height), int(cam.width), "plumb_bob",
                                                    np.zeros(5), k, np.eye(3).ravel(), p, 0, 0, roi)

    def compressed_image(self, ns: int, frame_id: str, jpeg: bytes) -> Any:
        """sensor_msgs/CompressedImage, format ``jpeg``."""
        return self.T["sensor_msgs/msg/CompressedImage"](self.header(ns, frame_id), "jpeg", np.frombuffer(jpeg, np.uint8))

    def polygon(self, ns: int, frame_id: str, corners_px: np.ndarray) -> Any:
        """geometry_msgs/PolygonStamped of the OBB's corners (4, 2) in pixels (x = u, y = v, z = 0)."""
        P = self.T["geometry_msgs/msg/Point32"]
        pts = [P(float(u), float(v), 0.0) for u, v in corners_px]
        return self.T["geometry_msgs/msg/PolygonStamped"](self.header(ns, frame_id), self.T["geometry_msgs/msg/Polygon"](pts))

    def image_marker(self, ns: int, frame_id: str, corners_px: np.ndarray | None) -> Any:
        """visualization_msgs/ImageMarker: the OBB as a closed green polygon, drawn on the image by
        Foxglove's Image panel; ``None`` (no detection): an ADD with no points, which clears it."""
        IM = self.T["visualization_msgs/msg/ImageMarker"]
        P, C = self.T["geometry_msgs/msg/Point"], self.T["std_msgs/msg/ColorRGBA"]
        pts = [] if corners_px is None else [P(float(u), float(v), 0.0) for u, v in corners_px]
        green = C(0.0, 1.0, 0.0, 1.0)
        return IM(self.header(ns, frame_id), "detection", 0, IM.POLYGON, IM.ADD, P(0.0, 0.0, 0.0), 2.0, green, False,
                  C(0.0, 0.0, 0.0, 0.0), self.T["builtin_interfaces/msg/Duration"](0, 0), pts, [])

    def status(self, event: dict[str, Any], hardware_id: str) -> Any:
        """diagnostic_msgs/DiagnosticStatus of one status event of run.json (``t``, ``status``,
        ``event`` start | end | segment, ``detail``): WARN for the planner's and the gate's codes,
        ERROR for a failed plan and a lost target, OK for the others and every ``end``."""
        DS, KV = self.T["diagnostic_msgs/msg/DiagnosticStatus"], self.T["diagnostic_msgs/msg/KeyValue"]
        name, kind, detail = str(event["status"]), str(event["event"]), str(event.get("detail", ""))
        level = DS.OK if kind == "end" else DS.ERROR if name in _ERROR else DS.WARN if name in _WARN else DS.OK
        message = f"{name} {kind}" + (f": {detail}" if detail else "")
        values = [KV("status", name), KV("event", kind), KV("detail", detail), KV("t", repr(float(event["t"])))]
        return DS(level, "ravs_joint/servo", message, hardware_id, values)
