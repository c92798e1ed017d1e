"""The MuJoCo robot: a :class:`~ravs_joint.core.protocols.RobotDriver` whose joints MuJoCo moves.

Each :meth:`MujocoRobot.send_velocity` sets the velocity actuators' commands and steps the
physics through one controller period ``T_R`` (``substeps`` steps); :meth:`~MujocoRobot.read_state`
gives MuJoCo's joint positions and velocities. Beside, it keeps what the issue of physics is:
how far the joints' velocities are from their commands after each tick, how far their positions
are from the commands' exact integral (what the kinematic world would have done), and how much
of each joint's torque limit the actuators used.

Units: s, rad (m), rad/s, N m.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..robot import TickedRobot


class MujocoRobot(TickedRobot):
    """The robot of a built :class:`~.world.MujocoWorld`, at its home configuration.

    Attributes:
        T_R: controller period (s).
        robot: the robot model (Pinocchio order of the joints).
        q: the configuration now (nq,), from MuJoCo's joint positions.
        angles: the joint values now (nv,) rad or m, unwrapped (MuJoCo's hinge angles).
        velocity: MuJoCo's joint velocities now (nv,) rad/s.
        qpos, qpos_before: MuJoCo's whole ``qpos`` now and one tick ago.
    """

    def __init__(self, world: Any) -> None:
        import mujoco
        self._mj = mujoco
        self.world = world
        self.robot = world.robot
        self.T_R = float(world.T_R)
        self.model, self.data = world.model, world.new_data()
        self._qadr, self._vadr, self._act = world.qpos_adr, world.dof_adr, world.actuators
        self.ticks = 0
        self.qpos = self.data.qpos.copy()
        self.qpos_before = self.qpos.copy()
        self.angles = self.robot.home_angles.copy()
        self.q = self.robot.home_q.copy()
        self.velocity = np.zeros(self.robot.nv)
        self._ideal = self.angles.copy()
        self._shape = (self.robot.nv,)
        self.velocity_error: list[float] = []    # per tick: max over joints |q̇ − q̇_cmd| (rad/s)
        self.position_error: list[float] = []    # per tick: max over joints |q − ∫ q̇_cmd| (rad)
        self.torque_ratio: list[float] = []      # per tick: max over joints |τ| / effort

    def send_velocity(self, qd: np.ndarray) -> None:
        """Command ``qd`` (nv,) rad/s to the velocity actuators and step one controller period.

        Raises:
            ValueError: ``qd`` is not of shape (nv,).
        """
        qd = np.asarray(qd, dtype=float)
        if qd.shape != self._shape:
            raise ValueError(f"joint velocity command has shape {qd.shape}, expected ({self.robot.nv},)")
        mj, m, d = self._mj, self.model, self.data
        d.ctrl[self._act] = qd
        self.qpos_before = self.qpos
        for _ in range(self.world.substeps):
            mj.mj_step(m, d)
        self.qpos = d.qpos.copy()
        self.angles = self.qpos[self._qadr]
        self.q = self.robot.q_from_angles(self.angles)
        self.velocity = d.qvel[self._vadr].copy()
        self.ticks += 1
        self._ideal = self._ideal + qd * self.T_R
        self.velocity_error.append(float(np.max(np.abs(self.velocity - qd))))
        self.position_error.append(float(np.max(np.abs(self.angles - self._ideal))))
        self.torque_ratio.append(float(np.max(np.abs(d.qfrc_actuator[self._vadr]) / self.world.effort)))

    def qpos_at(self, t: float) -> np.ndarray:
        """MuJoCo's ``qpos`` at time ``t`` (s) within the last tick (linear between its two ends:
        hinge and slide joints only, as a fixed-base arm has)."""
        if self.ticks == 0:
            return self.qpos
        s = (t - (self.t - self.T_R)) / self.T_R
        return self.qpos_before + (self.qpos - self.qpos_before) * float(np.clip(s, 0.0, 1.0))

    def report(self) -> dict[str, Any]:
        """The physics' tracking over the run: the velocity and position errors (median, p95,
        worst) and the largest share of a torque limit used."""
        def stats(x: list[float], scale: float = 1.0) -> dict[str, float]:
            a = np.asarray(x, dtype=float) * scale
            if not a.size:
                return {"median": 0.0, "p95": 0.0, "max": 0.0}
            return {"median": float(np.median(a)), "p95": float(np.percentile(a, 95)), "max": float(a.max())}
        return {"velocity_error_rad_s": stats(self.velocity_error),
                "position_error_mrad": stats(self.position_error, 1e3),
                "final_position_error_mrad": float(self.position_error[-1] * 1e3) if self.position_error else 0.0,
                "torque_ratio_max": float(max(self.torque_ratio, default=0.0))}
