"""The three parts a world plugs into the servo core: a robot driver, a frame source, a detector.

A *world* is whatever supplies them: the project's kinematic simulator and renderer, a recorded
video against the simulated robot, or real hardware. The servo core (:mod:`.servo`) never sees
which one; :mod:`.loop` drives the core with any of them on a simulated clock.

Units: seconds on the driver's clock, radians (metres for prismatic joints), rad/s, pixels.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

from ..camera import Camera
from ..perception.obb import OBB


class RobotState(NamedTuple):
    """One reading of the robot: ``t`` (s, the driver's clock), ``q`` (nq,) configuration as
    Pinocchio orders it, ``qd`` (nv,) measured joint velocities (rad/s or m/s)."""

    t: float
    q: np.ndarray
    qd: np.ndarray


@runtime_checkable
class RobotDriver(Protocol):
    """A robot that takes joint-velocity commands at its controller period.

    Attributes:
        T_R: controller period (s); one :meth:`send_velocity` per period.
    """

    T_R: float

    def read_state(self) -> RobotState:
        """The robot's state now: time (s), configuration (nq,), joint velocities (nv,)."""
        ...

    def send_velocity(self, qd: np.ndarray) -> None:
        """Command joint velocities ``qd`` (nv,) for the next controller period. A simulated
        driver advances its clock by ``T_R``; a real one returns once the command is sent."""
        ...

    def stop(self) -> None:
        """End the session: the robot is at rest (or brought there by its own controller)."""
        ...


@dataclass(frozen=True)
class Frame:
    """One camera frame.

    Attributes:
        t_capture: when it was captured (s), on the driver's clock.
        image: BGR uint8 (H, W, 3) pixels, or None when the source gives none (a simulated
            world feeding a detector that needs no pixels).
        truth: the target's true oriented box (px) when the world knows it (simulation), else None.
        delay: extra seconds from capture to landing beyond the loop's latency (≥ 0; a simulated
            latency jitter); landings keep the capture order.
    """

    t_capture: float
    image: np.ndarray | None = None
    truth: OBB | None = None
    delay: float = 0.0


@runtime_checkable
class FrameSource(Protocol):
    """A camera.

    Attributes:
        camera: its pinhole model (intrinsics, frame rate).
    """

    camera: Camera

    def next_capture(self) -> float | None:
        """When the next frame will be captured (s), if the source knows it ahead (a simulated
        or recorded camera), None for a live camera (then :meth:`grab` waits for it) or when
        the stream has ended."""
        ...

    def grab(self) -> Frame | None:
        """The next frame, or None when the stream has ended."""
        ...


@runtime_checkable
class Detector(Protocol):
    """Finds the target's oriented box in a frame.

    Attributes:
        needs_image: False for a detector that reads only the frame's ground truth (the
            oracle): a simulated world then need not render.
    """

    needs_image: bool

    def detect_frame(self, frame: Frame) -> OBB | None:
        """The target's box (px, rad) in ``frame``, or None when it is not seen."""
        ...

    def reset(self) -> None:
        """Forget what was tracked: the next frame starts a new sequence."""
        ...
