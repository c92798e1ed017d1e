"""The simulated camera: frames of the scene from the camera the simulated robot carries.

:class:`SceneFrames` is a :class:`~ravs_joint.core.protocols.FrameSource`. Frames are captured
at ``i · T_D``; at each, the camera pose comes from a :class:`CameraMotion` (for the simulated
robot, :class:`~ravs_joint.sim.robot.CameraOnRobot`), the ground-truth box from the scene, and,
when a renderer is given, the image, blurred by the camera's twist during the exposure. A frame
source that changes the world between frames (:mod:`.fault_world`) may set :attr:`SceneFrames.scene`,
:attr:`~SceneFrames.renderer` and :attr:`~SceneFrames.hide_target` and :meth:`~SceneFrames.skip` frames.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
import pinocchio as pin

from ..camera import Camera
from ..core.protocols import Frame
from .render import Renderer
from .scene import Scene


class CameraMotion(Protocol):
    """Where the camera is at a time within the last controller tick."""

    def pose(self, t: float) -> pin.SE3:
        """Camera pose in the base frame at ``t`` (s)."""
        ...

    def twist(self, t: float) -> np.ndarray:
        """Camera twist (6,) in its own frame at ``t`` (m/s, rad/s)."""
        ...


class SceneFrames:
    """Frames of ``scene`` at the camera's frame rate.

    Args:
        camera: the camera model (its ``T_D`` sets the capture times).
        scene: the table and the object (the ground truth).
        motion: the camera's pose and twist over time.
        renderer: draws the image; None gives frames with the truth only (for the oracle).

    Attributes:
        hide_target: the target has left the scene: images are drawn without it and frames have
            no truth.
    """

    def __init__(self, camera: Camera, scene: Scene, motion: CameraMotion, renderer: Renderer | None = None) -> None:
        self.camera = camera
        self.scene = scene
        self.motion = motion
        self.renderer = renderer
        self.hide_target = False
        self._index = 0

    def next_capture(self) -> float:
        """The next capture time (s): ``i · T_D``."""
        return self._index * self.camera.T_D

    def skip(self) -> None:
        """Let the frame at :meth:`next_capture` go by, never drawn (a frame lost on its way)."""
        self._index += 1

    def grab(self) -> Frame:
        """The frame captured at :meth:`next_capture` (call it once the clock has reached it)."""
        t_c = self.next_capture()
        pose = self.motion.pose(t_c)
        hide = self.hide_target
        image = None if self.renderer is None else self.renderer.render(self.camera, pose, self.motion.twist(t_c),
                                                                        hide_target=hide)
        self._index += 1
        return Frame(t_c, image, None if hide else self.scene.truth_obb(pose, self.camera))
