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

    def qpos_now(self) -> tuple[float, np.ndarray]:
        """Time (s) and MuJoCo's whole ``qpos`` now (the physics stepped up to the clock first)."""
        with self._lock:
            self._advance()
            return self.t, self.data.qpos.copy()


class LiveMujocoFrames:
    """``--camera-source mujoco``: MuJoCo's rendering of the wrist camera of ``--driver mujoco``,
    a frame every ``camera.T_D`` on the run's clock, captured at the physics' time when the
    configuration was read; the ground truth from MuJoCo's camera pose (:class:`~.frames.MujocoFrames`).

    An offscreen OpenGL context is current on the thread that made it and can be freed only
    there, so every OpenGL call (making it, rendering, freeing it) runs on one thread of this
    source's own; :meth:`grab` (on the frame thread) waits for it.
    """

    def __init__(self, driver: RealtimeMujocoRobot, images: bool) -> None:
        from concurrent.futures import ThreadPoolExecutor
        w = driver.world
        self.camera = w.camera
        self.model, self.world = driver.model, w       # what MujocoFrames reads of a driver
        self._driver = driver
        self._gl = ThreadPoolExecutor(1, thread_name_prefix="mujoco-gl")
        self._frames: Any = None
        self._images = images
        self._qpos: np.ndarray | None = driver.world.home_qpos.copy()
        self._index = 0
        self._gl.submit(self._render).result()   # the context made and the textures uploaded before the clock starts

    def next_capture(self) -> float:
        return self._index * self.camera.T_D

    def skip(self) -> None:
        self._index += 1

    def qpos_at(self, t: float) -> np.ndarray | None:
        """The configuration read for the frame being grabbed (whatever ``t``)."""
        return self._qpos

    def _render(self) -> Any:
        from .frames import MujocoFrames
        if self._frames is None:
            w = self.world
            self._frames = MujocoFrames(w.camera, w.scene, self, w.look if self._images else None, w.physics.noise)
        return self._frames.grab()

    def grab(self) -> Any:
        from dataclasses import replace
        t_read, self._qpos = self._driver.qpos_now()
        frame = self._gl.submit(self._render).result()
        self._index += 1
        return replace(frame, t_capture=t_read)

    def report(self) -> dict[str, Any]:
        """The render times (:meth:`.frames.MujocoFrames.report`)."""
        return {} if self._frames is None else self._frames.report()

    def close(self) -> None:
        """Free the OpenGL context on its own thread and end that thread."""
        if self._frames is not None:
            self._gl.submit(self._frames.close).result()
        self._gl.shutdown()


def realtime_driver(arg: str | None, *, built: Any, clock: Any) -> RealtimeMujocoRobot:
    """``--driver mujoco``: the run's robot in MuJoCo (its scene placed as the run's), at home,
    on ``clock``; settings from ``sim.mujoco``. Its images come from ``--camera-source``
    (``mujoco``: MuJoCo's rendering, :func:`realtime_source`)."""
    from ..build import scene_renderer
    from .world import build_world
    spec, robot, scene = built.spec, built.robot, built.world.scene
    look = built.world.renderer or scene_renderer(spec, scene, robot.camera_pose(robot.home_q))
    world = build_world(robot, scene, look, spec.camera, spec.working_distance, spec.sim.T_R, spec.sim.mujoco,
                        spec.robot.config.get("lock") or {}, render=True)
    return RealtimeMujocoRobot(world, clock)


def realtime_source(arg: str | None, *, built: Any, clock: Any, driver: Any) -> LiveMujocoFrames:
    """``--camera-source mujoco``: MuJoCo renders the wrist camera of ``--driver mujoco`` (its
    world's scene and look; sensor noise as ``sim.mujoco.noise``; no image for the oracle).

    Raises:
        ConfigError: the driver is not ``mujoco``.
    """
    from ...errors import ConfigError
    if not isinstance(driver, RealtimeMujocoRobot):
        raise ConfigError("--camera-source mujoco renders MuJoCo's arm: it needs --driver mujoco")
    return LiveMujocoFrames(driver, images=built.detector.needs_image)
