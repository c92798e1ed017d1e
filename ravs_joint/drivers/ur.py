"""A Universal Robots arm as a :class:`~ravs_joint.core.protocols.RobotDriver`, through ur_rtde.

Commands: each :meth:`URDriver.send_velocity` is one ``speedJ(qd, acceleration, T_R)`` on the
RTDE control interface, streamed at the controller period (500 Hz, ``T_R`` = 2 ms, on e-Series;
125 Hz, 8 ms, on CB3). The driver does not pace itself: the caller's loop ticks at ``T_R``.

Joint order and signs: the project's UR5e model (``urdf/ur5e.urdf``, from Universal Robots' ROS 2
description) has the controller's joints in the controller's order (base = ``shoulder_pan``,
shoulder, elbow, wrist 1-3) with the same zero and sign: its ``base -> tool0`` forward kinematics
equals UR's published DH parameters to 1e-15 at any configuration (``tests/test_ur_driver.py``).
So a command goes out as it is, and ``getActualQ`` comes back as Pinocchio's ``q``. The model's
``base_link`` (the servo's base frame) is UR's ``base`` frame turned by pi about z, which only
matters to Cartesian poses, not to joint values.

Accelerations: ``speedJ``'s ``acceleration`` is the leading axis' ramp toward the new speed. It
is the largest of the joints' acceleration limits, so the controller never lags the servo's
profile (each joint's commanded acceleration, the finite difference at ``T_R``, is already within
its own limit). ``speedStop`` brakes with the smallest, so no joint decelerates beyond its own.

Time: :meth:`URDriver.read_state` stamps its reading with the host clock (``time.monotonic`` unless
another is given), the clock the camera sources map their frames onto
(:mod:`ravs_joint.sources.realsense`, :mod:`ravs_joint.sources.basler`).

Stopping: :meth:`URDriver.stop` calls ``speedStop(a)`` then ``stopScript()`` exactly once, then
disconnects both interfaces (later calls do nothing), on every way out of the ``with`` block
(normal exit, an exception, Ctrl-C) and before a refused command raises
:class:`~ravs_joint.errors.CommandRefused`.

Nothing here has run against a controller or URSim (none is available where it was written);
``tests/test_ur_driver.py`` checks the command mapping and the stop paths with substitute
interface objects.
"""

from __future__ import annotations

import time
from typing import Any, Callable

import numpy as np

from ..core.protocols import RobotState
from ..errors import CommandRefused, DeviceError
from ..robot import RobotModel
from ..sources.capture import native_stderr_silenced

#: Controller periods (s): e-Series 500 Hz, CB3 125 Hz.
E_SERIES_T_R = 0.002
CB3_T_R = 0.008
#: RTDE's port, named in the connection error.
RTDE_PORT = 30004
#: Relative tolerance on the velocity limit before a command is refused (the planner's ratios are
#: at most 1 + 1e-6).
LIMIT_TOLERANCE = 1e-6
#: The install line named when ur_rtde is missing.
INSTALL = "pip install ravs-joint[ur]"


class URDriver:
    """A UR arm driven by ``speedJ`` streaming.

    Args:
        control: an ``rtde_control.RTDEControlInterface`` (or anything with ``speedJ``,
            ``speedStop``, ``stopScript`` and ``disconnect``).
        receive: an ``rtde_receive.RTDEReceiveInterface`` (``getActualQ``, ``getActualQd``,
            ``disconnect``).
        robot: the robot model: six revolute joints in the controller's order; its velocity
            limits are checked on every command, its acceleration limits give ``speedJ``'s
            ramp and ``speedStop``'s deceleration.
        T_R: controller period (s): :data:`E_SERIES_T_R` (default) or :data:`CB3_T_R`.
        clock: the host clock (s) that stamps every reading.

    Raises:
        DeviceError: the model is not a six-joint arm with one value per joint.
    """

    def __init__(self, control: Any, receive: Any, robot: RobotModel, *, T_R: float = E_SERIES_T_R,
                 clock: Callable[[], float] = time.monotonic) -> None:
        if robot.nv != 6 or robot.nq != 6:
            raise DeviceError(f"UR driver: robot '{robot.name}' has nq={robot.nq}, nv={robot.nv}; a UR arm has six "
                              "revolute joints (base, shoulder, elbow, wrist 1-3)")
        if not T_R > 0:
            raise DeviceError(f"UR driver: T_R must be positive, got {T_R}")
        self.control, self.receive, self.robot = control, receive, robot
        self.T_R = float(T_R)
        self.clock = clock
        self.qd_max = np.asarray(robot.limits.velocity, dtype=float).copy()
        self.acceleration = float(np.max(robot.limits.acceleration))
        self.stop_acceleration = float(np.min(robot.limits.acceleration))
        self.stopped = False

    @classmethod
    def from_host(cls, host: str, robot: RobotModel, *, T_R: float | None = None, **kwargs: Any) -> "URDriver":
        """Connect to the controller at ``host`` (RTDE, port 30004) and upload ur_rtde's script.
        ``T_R`` defaults to the controller's own step time (``getStepTime``: 2 ms on e-Series,
        8 ms on CB3).

        Raises:
            DeviceError: ur_rtde is not installed, or no controller answers (one line; ur_rtde's
                own complaint on standard error is silenced).
        """
        try:
            import rtde_control
            import rtde_receive
        except ImportError:
            raise DeviceError(f"UR driver: ur_rtde is not installed: {INSTALL}") from None
        unreachable = f"Could not connect to {host}:{RTDE_PORT}: is the robot on and is RTDE enabled?"
        try:
            with native_stderr_silenced():
                receive = rtde_receive.RTDEReceiveInterface(host)
        except RuntimeError:
            raise DeviceError(unreachable) from None
        try:
            with native_stderr_silenced():
                control = rtde_control.RTDEControlInterface(host)
        except RuntimeError:
            receive.disconnect()
            raise DeviceError(unreachable) from None
        if T_R is None:
            step = float(control.getStepTime())
            T_R = step if step > 0 else E_SERIES_T_R
        return cls(control, receive, robot, T_R=T_R, **kwargs)

    def __enter__(self) -> "URDriver":
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def read_state(self) -> RobotState:
        """The actual joint positions (rad) and velocities (rad/s), stamped with the host clock."""
        q = np.asarray(self.receive.getActualQ(), dtype=float)
        qd = np.asarray(self.receive.getActualQd(), dtype=float)
        t = self.clock()
        if q.shape != (6,) or qd.shape != (6,):
            self.stop()
            raise DeviceError(f"UR driver: the controller reported {q.size} joint positions and {qd.size} "
                              "velocities, expected 6 each")
        return RobotState(t, q, qd)

    def send_velocity(self, qd: np.ndarray) -> None:
        """``speedJ(qd, acceleration, T_R)``; a command that is not six finite values within the
        velocity limits is refused: the arm is stopped first, then :class:`CommandRefused` raised."""
        if self.stopped:
            raise CommandRefused("UR driver: a command after stop()")
        v = np.asarray(qd, dtype=float)
        if v.shape != (6,) or not np.all(np.isfinite(v)):
            self.stop()
            raise CommandRefused(f"UR driver: refused command {np.array2string(v, precision=4)}: "
                                 "expected six finite joint velocities (rad/s); the arm was stopped")
        ratio = np.abs(v) / self.qd_max
        if np.any(ratio > 1.0 + LIMIT_TOLERANCE):
            j = int(np.argmax(ratio))
            self.stop()
            raise CommandRefused(f"UR driver: refused command: joint {self.robot.joint_names[j]} at {v[j]:.6g} rad/s "
                                 f"exceeds its velocity limit {self.qd_max[j]:.6g} rad/s; the arm was stopped")
        if self.control.speedJ(v.tolist(), self.acceleration, self.T_R) is False:
            self.stop()
            raise DeviceError("UR driver: the controller refused speedJ (is the robot in remote control, "
                              "not protective-stopped?); the arm was stopped")

    def stop(self) -> None:
        """``speedStop(a)`` (a = the smallest joint acceleration limit), then ``stopScript()``, then
        both interfaces disconnected, once; each step runs even when the one before raises."""
        if self.stopped:
            return
        self.stopped = True
        try:
            self.control.speedStop(self.stop_acceleration)
        finally:
            try:
                self.control.stopScript()
            finally:
                try:
                    self.control.disconnect()
                finally:
                    self.receive.disconnect()


#: The controller's joints, in its order (the project's UR models name them so).
UR_JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
             "wrist_3_joint")


def check_ur_model(robot: RobotModel) -> None:
    """Refuse, in one line, a robot model that is not a UR arm as the controller orders it: six
    revolute joints named (a prefix allowed, ``ur5e_shoulder_pan_joint``) as :data:`UR_JOINTS`,
    in that order.

    Raises:
        DeviceError: the joint count or names or order differ.
    """
    names = tuple(robot.joint_names)
    if robot.nq != 6 or robot.nv != 6 or len(names) != 6 or not all(n.endswith(u) for n, u in zip(names, UR_JOINTS)):
        raise DeviceError(f"--driver ur: the robot '{robot.name}' is not a UR arm as the controller orders it "
                          f"(joints {', '.join(names)}; a UR has {', '.join(UR_JOINTS)}): give --robot ur5e "
                          "or a UR model")


def realtime_driver(arg: str | None, *, built: Any, clock: Any) -> URDriver:
    """``ravs-joint run --driver ur:HOST`` (the factory of :mod:`ravs_joint.realtime.registry`):
    the run's robot model checked to be a UR (:func:`check_ur_model`) before anything connects,
    then :meth:`URDriver.from_host` at ``HOST`` with the model's limits, its period the
    controller's own (``getStepTime``; the run refuses it when it is not ``sim.T_R``), its states
    stamped on the run's clock (``clock.now``).

    Raises:
        DeviceError: not a UR model, ur_rtde missing (``pip install ravs-joint[ur]``) or no
            controller at HOST; one line each.
    """
    if not arg:
        raise DeviceError("--driver ur needs the controller's address: write ur:HOST")
    check_ur_model(built.robot)
    return URDriver.from_host(arg, built.robot, clock=clock.now)
