"""The factories of the choices this build has (:mod:`.registry`): the real-time simulated robot,
the rendered camera and the replayed recording."""

from __future__ import annotations

from typing import Any

from ..core.protocols import FrameSource, RobotDriver
from ..errors import ConfigError
from ..sources.replay import ReplayFrames
from .clock import Clock
from .frames import LiveScene
from .sim_driver import RealtimeSimRobot


def sim_driver(arg: str | None, *, built: Any, clock: Clock) -> RobotDriver:
    """``--driver sim``: the run's robot model at its home, at the run's ``T_R``."""
    return RealtimeSimRobot(built.robot, built.spec.sim.T_R, clock)


def render_source(arg: str | None, *, built: Any, clock: Clock, driver: RobotDriver) -> FrameSource:
    """``--camera-source render``: the run's scene (and renderer, when the detector needs images)
    from the camera of ``--driver sim``."""
    if not hasattr(driver, "camera_now"):
        raise ConfigError("--camera-source render draws the simulated robot's view: it needs --driver sim")
    world = built.world
    return LiveScene(world.camera, world.scene, driver, world.renderer)


def replay_source(arg: str | None, *, built: Any, clock: Clock, driver: RobotDriver) -> FrameSource:
    """``--camera-source replay:PATH``: the recording's frames on their timestamps, the first at
    the run's start. Its frames carry no ground truth: an image detector is needed."""
    if not built.detector.needs_image:
        raise ConfigError(f"--camera-source replay: the {built.spec.detector.kind} detector reads the simulator's "
                          "ground truth, which a recording has not: give --detector classical or cnn")
    return ReplayFrames(arg, built.world.camera, start=0.0)
