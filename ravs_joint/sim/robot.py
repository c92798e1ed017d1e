"""The simulated robot: a kinematic arm that takes joint-velocity commands at T_R.

It is a :class:`~ravs_joint.core.protocols.RobotDriver`: each :meth:`SimulatedRobot.send_velocity`
is one controller period, after which its clock has advanced by ``T_R``. It tracks the command
ideally, or with a first-order lag and a dead time, and integrates its joint positions.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..config import Params, at_least, non_negative, param
from ..core.protocols import RobotState
from ..robot import RobotModel


@dataclass(frozen=True)
class Tracking(Params):
    """How the simulated robot follows commanded velocities (part of section ``sim``).

    Attributes:
        lag_tau: first-order time constant (s); 0 = ideal tracking.
        dead_ticks: pure delay in ticks before a command takes effect.
    """

    SECTION = "sim"
    lag_tau: float = param(0.0, non_negative)
    dead_ticks: int = param(0, at_least(0))


class TickedRobot:
    """What a simulated driver stepped one controller period per command shares: its clock
    (``ticks · T_R``), its state (``q``, ``velocity``) and a stop with nothing to release."""

    T_R: float
    ticks: int
    q: np.ndarray
    velocity: np.ndarray

    @property
    def t(self) -> float:
        """Time now (s): ``ticks · T_R``."""
        return self.ticks * self.T_R

    def read_state(self) -> RobotState:
        return RobotState(self.t, self.q, self.velocity)

    def stop(self) -> None:
        """Nothing to release: a simulated arm."""


class SimulatedRobot(TickedRobot):
    """A kinematic robot driven by joint-velocity commands at ``T_R`` (s).

    Attributes:
        q: configuration now (nq,).
        angles: one unwrapped value per joint (nv,), rad or m (continuous joints keep turning).
        velocity: the joint velocities it moves with now (nv,), rad/s.
        q_before: the configuration one tick ago (nq,): the motion over the last tick is the
            interpolation from it to ``q`` (a camera frame captured within the tick sees that).
    """

    def __init__(self, robot: RobotModel, T_R: float, tracking: Tracking = Tracking()) -> None:
        self.robot = robot
        self.T_R = float(T_R)
        self.tracking = tracking
        self.q = robot.home_q.copy()
        self.q_before = self.q.copy()
        self.angles = robot.home_angles.copy()
        self.velocity = np.zeros(robot.nv)
        self.ticks = 0
        self._delay: deque = deque([np.zeros(robot.nv)] * tracking.dead_ticks)
        self._model, self._v_shape = robot.model, (robot.nv,)

    def send_velocity(self, qd: np.ndarray) -> None:
        """Apply the command ``qd`` (nv,) rad/s for one tick and integrate."""
        self.step(qd)

    def step(self, qd_cmd: np.ndarray) -> None:
        """Apply the command for one tick and integrate."""
        cmd = qd_cmd
        if self.tracking.dead_ticks:
            self._delay.append(qd_cmd)
            cmd = self._delay.popleft()
        if self.tracking.lag_tau > 0:
            alpha = 1.0 - np.exp(-self.T_R / self.tracking.lag_tau)
            self.velocity = self.velocity + alpha * (cmd - self.velocity)
        else:
            self.velocity = np.asarray(cmd, dtype=float)
        dq = self.velocity * self.T_R
        self.q_before = self.q.copy()
        if dq.shape != self._v_shape:
            self.robot.integrate(self.q, dq)             # raises its ValueError
        self.q = pin.integrate(self._model, self.q, dq)  # RobotModel.integrate without its checks
        self.angles = self.angles + dq
        self.ticks += 1

    def q_at(self, t: float) -> np.ndarray:
        """The configuration (nq,) at time ``t`` (s) within the last tick, ``t − T_R < t ≤ now``
        (linear in the tangent space: the motion it made over that tick)."""
        if self.ticks == 0:
            return self.q
        now = self.t
        return self.robot.integrate(self.q_before, self.robot.difference(self.q_before, self.q) * ((t - (now - self.T_R)) / self.T_R))


class CameraOnRobot:
    """The camera's pose and twist as the simulated robot carries it (the frame source's adapter).

    Args:
        sim: the simulated robot.
    """

    def __init__(self, sim: SimulatedRobot) -> None:
        self.sim = sim
        self.robot = sim.robot.with_own_data()

    def pose(self, t: float) -> pin.SE3:
        """Camera pose in the base frame at time ``t`` (s) within the last tick."""
        return self.robot.camera_pose(self.sim.q_at(t))

    def twist(self, t: float) -> np.ndarray:
        """Camera twist (6,) ``[v; ω]`` in its own frame at time ``t`` (m/s, rad/s), from the
        robot's actual joint velocities (lag and dead time included)."""
        return self.robot.camera_jacobian(self.sim.q_at(t)) @ self.sim.velocity
