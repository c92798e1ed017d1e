"""The kinematic simulated robot driven in real time: ``ravs-joint run --driver sim``.

:class:`RealtimeSimRobot` is a :class:`~ravs_joint.core.protocols.RobotDriver` on a
:mod:`clock <.clock>`: a command is applied from the moment it is sent until the next one, and the
joint positions integrate it over the measured time between them (a late tick moves the arm with
the held command for longer, as a controller holding its last command would). Its state is read
at the time it is asked for. The frame thread reads the camera's pose from it while the control
thread commands it: both go through one lock.
"""

from __future__ import annotations

import threading

import numpy as np
import pinocchio as pin

from ..core.protocols import RobotState
from ..robot import RobotModel
from .clock import Clock


class RealtimeSimRobot:
    """A kinematic robot whose joints integrate the commanded velocity over wall-clock time.

    Args:
        robot: the robot model (it starts at its home).
        T_R: the controller period (s) the loop runs at.
        clock: the run's clock; the state's times are on it.

    Attributes:
        q: configuration (nq,) at the last read or command.
        angles: unwrapped joint values (nv,) then.
        velocity: the command being applied (nv,), rad/s.
        t: time (s) of ``q`` on the clock; None before the first read or command.
        stopped: :meth:`stop` was called.
    """

    def __init__(self, robot: RobotModel, T_R: float, clock: Clock) -> None:
        self.robot = robot
        self.T_R = float(T_R)
        self.clock = clock
        self.q = robot.home_q.copy()
        self.angles = robot.home_angles.copy()
        self.velocity = np.zeros(robot.nv)
        self.t: float | None = None
        self.stopped = False
        self._lock = threading.Lock()
        self._kin = robot.with_own_data()       # the frame thread's kinematics

    def _advance(self) -> None:
        now = self.clock.now()
        if self.t is not None and now > self.t and np.any(self.velocity):
            dq = self.velocity * (now - self.t)
            self.q = pin.integrate(self.robot.model, self.q, dq)
            self.angles = self.angles + dq
        if self.t is None or now > self.t:
            self.t = now

    def read_state(self) -> RobotState:
        with self._lock:
            self._advance()
            return RobotState(self.t, self.q, self.velocity)

    def send_velocity(self, qd: np.ndarray) -> None:
        """Apply ``qd`` (nv,) rad/s from now on (after integrating the previous command up to now)."""
        qd = np.array(qd, dtype=float)
        if qd.shape != (self.robot.nv,):
            raise ValueError(f"send_velocity: expected {self.robot.nv} joint velocities, got shape {qd.shape}")
        with self._lock:
            self._advance()
            self._command(qd)

    def stop(self) -> None:
        """Zero velocity from now on."""
        with self._lock:
            self._advance()
            self._command(np.zeros(self.robot.nv))
            self.stopped = True

    def _command(self, qd: np.ndarray) -> None:
        """Hold ``qd`` (nv,) from now on (a subclass's robot takes it its own way)."""
        self.velocity = qd

    def camera_now(self) -> tuple[float, pin.SE3, np.ndarray]:
        """Time (s), camera pose and camera twist (6,) now: what a camera on the arm sees."""
        with self._lock:
            self._advance()
            t, q, v = self.t, self.q, self.velocity
        pose, J = self._kin.camera_pose_and_jacobian(q)
        return t, pose, J @ v
