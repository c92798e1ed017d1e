"""The MuJoCo wrist camera: a :class:`~ravs_joint.core.protocols.FrameSource` of rendered frames.

Frames are captured at ``i · T_D``. At each, MuJoCo's configuration at the capture time (between
the two ends of the controller tick it falls in) places the camera; the ground-truth box is the
scene's object seen from MuJoCo's camera pose, and, when images are asked for, MuJoCo renders
the view offscreen (``MUJOCO_GL``: ``egl`` by default, or ``osmesa``), with the scene's sensor
noise added. MuJoCo draws no motion blur. A camera at rest is rendered once (a new noise draw
each frame). The wall time of each rendering is kept.
"""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np
import pinocchio as pin

from ...camera import Camera
from ...core.protocols import Frame
from ...errors import ConfigError
from ..render import Renderer
from ..scene import Scene
from .scene import CV_TO_MJ


class MujocoFrames:
    """Frames of the MuJoCo world's wrist camera.

    Args:
        camera: the camera model (its ``T_D`` sets the capture times).
        scene: the table and the object (the ground truth).
        driver: the :class:`~.driver.MujocoRobot` whose configuration places the camera.
        look: the scene's renderer, for its sensor noise; None renders no image (the oracle).
        noise: add the look's sensor noise.
    """

    def __init__(self, camera: Camera, scene: Scene, driver: Any, look: Renderer | None, noise: bool = True) -> None:
        import mujoco
        self._mj = mujoco
        self.camera, self.scene, self.driver, self.look, self.noise = camera, scene, driver, look, noise
        self.model = driver.model
        self.data = mujoco.MjData(self.model)
        self.cam_id = int(driver.world.camera_id)
        self._renderer = None
        self._option = mujoco.MjvOption()
        self._option.geomgroup[:] = 0
        self._option.geomgroup[0] = 1           # the scene only: not the robot's own links (.model.ROBOT_GROUP)
        if look is not None:
            self._renderer = offscreen(self.model, camera.height, camera.width)
        self._rng = np.random.default_rng(0 if look is None else look.seed + 3)
        self._index = 0
        self._last: tuple[bytes, np.ndarray] | None = None
        self.render_seconds: list[float] = []

    def next_capture(self) -> float:
        """The next capture time (s): ``i · T_D``."""
        return self._index * self.camera.T_D

    def skip(self) -> None:
        """Let the frame at :meth:`next_capture` go by, never drawn."""
        self._index += 1

    def pose_at(self, qpos: np.ndarray) -> pin.SE3:
        """The camera's OpenCV optical frame in the base frame at MuJoCo configuration ``qpos``."""
        mj, d = self._mj, self.data
        d.qpos[:] = qpos
        mj.mj_kinematics(self.model, d)
        mj.mj_camlight(self.model, d)
        R = d.cam_xmat[self.cam_id].reshape(3, 3) @ CV_TO_MJ
        return pin.SE3(R, d.cam_xpos[self.cam_id].copy())

    def grab(self) -> Frame:
        """The frame captured at :meth:`next_capture` (once the clock has reached it)."""
        t_c = self.next_capture()
        qpos = self.driver.qpos_at(t_c)
        pose = self.pose_at(qpos)
        image = None
        if self._renderer is not None:
            key = qpos.tobytes()
            if self._last is not None and self._last[0] == key:
                clean = self._last[1]
            else:
                t0 = time.perf_counter()
                self._renderer.update_scene(self.data, camera=self.cam_id, scene_option=self._option)
                clean = np.ascontiguousarray(self._renderer.render()[:, :, ::-1])
                self.render_seconds.append(time.perf_counter() - t0)
                self._last = (key, clean)
            image = self.look.add_noise(clean, self._rng) if self.noise else clean.copy()
        self._index += 1
        return Frame(t_c, image, self.scene.truth_obb(pose, self.camera))

    def report(self) -> dict[str, Any]:
        """The rendering's wall time per frame (ms: median, p95, worst) and the frames rendered."""
        a = np.asarray(self.render_seconds) * 1e3
        if not a.size:
            return {"frames_rendered": 0}
        return {"frames_rendered": int(a.size), "render_ms": {"median": float(np.median(a)),
                                                              "p95": float(np.percentile(a, 95)), "max": float(a.max())}}

    def close(self) -> None:
        """Free the offscreen context."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def offscreen(model: Any, height: int, width: int) -> Any:
    """A ``mujoco.Renderer`` of ``width × height`` px.

    Raises:
        ConfigError: no offscreen OpenGL (one line: what ``MUJOCO_GL`` was and what to install).
    """
    import mujoco
    try:
        return mujoco.Renderer(model, height, width)
    except Exception as exc:
        gl = os.environ.get("MUJOCO_GL", "")
        why = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ConfigError(f"MuJoCo cannot render offscreen with MUJOCO_GL={gl or '(unset)'}: {why} (install libegl1 and "
                          "libgl1-mesa-dri for egl, or libosmesa6 for MUJOCO_GL=osmesa; set MUJOCO_GL before anything "
                          "imports mujoco)") from None
