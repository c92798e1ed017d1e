"""MuJoCo's physics on the wall clock: ``ravs-joint run --driver mujoco``.

:class:`RealtimeMujocoRobot` is a :class:`~ravs_joint.core.protocols.RobotDriver` on the run's
clock: whenever it is read or commanded, the physics first steps up to now with the command it
holds (a late tick runs the arm on the held command for longer, as a real controller would), so
the states are MuJoCo's at the clock's time (to within one physics step). The frame thread reads
the camera's pose and twist through ``camera_now``, so ``--camera-source render`` draws the scene
from MuJoCo's arm; both threads go through one lock.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...realtime.sim_driver import RealtimeSimRobot


class RealtimeMujocoRobot(RealtimeSimRobot):
    """The MuJoCo world's robot stepped to the clock's time (the locking, reading and commanding
    of :class:`~ravs_joint.realtime.sim_driver.RealtimeSimRobot`, MuJoCo's physics in between).

    Args:
        world: the compiled :class:`~.world.MujocoWorld`.
        clock: the run's clock (``now()`` in s).

    Attributes:
        q, angles, velocity: MuJoCo's configuration (nq,), joint values (nv,) and velocities (nv,)
            at :attr:`t`, the physics' time on the clock (None before the first read).
        stopped: :meth:`stop` was called (the actuators then brake the joints to rest).
    """

    def __init__(self, world: Any, clock: Any) -> None:
        import mujoco
        super().__init__(world.robot, world.T_R, clock)
        self._step = mujoco.mj_step
        self.world = world
        self.model, self.data = world.model, world.new_data()
        self._dt = float(self.model.opt.timestep)
        self.steps = 0

    def _advance(self) -> None:
        """Step the physics with the held command up to the clock's time (whole steps)."""
        now = self.clock.now()
        if self.t is None:
            self.t = now
            return
        n = int((now - self.t) / self._dt)
        if n <= 0:
            return
        for _ in range(n):
            self._step(self.model, self.data)
        self.t += n * self._dt
        self.steps += n
        self.angles = self.data.qpos[self.world.qpos_adr].copy()
        self.q = self.robot.q_from_angles(self.angles)
        self.velocity = self.data.qvel[self.world.dof_adr].copy()

    def _command(self, qd: np.ndarray) -> None:
        self.data.ctrl[self.world.actuators] = qd


def realtime_driver(arg: str | None, *, built: Any, clock: Any) -> RealtimeMujocoRobot:
    """``--driver mujoco``: the run's robot in MuJoCo (its scene placed as the run's), at home,
    on ``clock``; settings from ``sim.mujoco``. Its images come from ``--camera-source``."""
    from ..build import scene_renderer
    from .world import build_world
    spec, robot, scene = built.spec, built.robot, built.world.scene
    look = built.world.renderer or scene_renderer(spec, scene, robot.camera_pose(robot.home_q))
    world = build_world(robot, scene, look, spec.camera, spec.working_distance, spec.sim.T_R, spec.sim.mujoco,
                        spec.robot.config.get("lock") or {}, render=False)
    return RealtimeMujocoRobot(world, clock)
