"""Shared fixtures: packaged robots, the test arm given only by URDF, hand-written worlds for the
servo core (a robot driver, frame sources, a detector) and the limit guard on its clock."""

from __future__ import annotations

import functools
import math
import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

from ravs_joint.camera import Camera
from ravs_joint.config import available
from ravs_joint.core import Frame, RobotState
from ravs_joint.experiments.robots import urdf_robot_args
from ravs_joint.robot import RobotModel

os.environ.setdefault("MUJOCO_GL", "egl")    # before any test imports mujoco: offscreen rendering without a display
# Property tests draw the same cases every run (derandomized), so the suite judges the code and not
# the draw; HYPOTHESIS_PROFILE=explore draws new ones (to look for failures, not for CI).
settings.register_profile("repeatable", derandomize=True, database=None)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "repeatable"))
DATA = Path(__file__).parent / "data"
ROBOTS = available("robots")
#: for the wall-clock runs (``ravs-joint run``): they judge outputs and convergence, never times, so
#: the deadline trigger is set out of reach (the machine is shared and its load is not the test's);
#: frames and the driver's state stay watched. The triggers are tested on a manual clock
#: (test_watchdog.py).
NO_DEADLINE = ["--set", "watchdog.deadline_margin=10", "--set", "watchdog.deadline_misses=1000000",
               "--set", "watchdog.frame_timeout=2"]


@functools.lru_cache(maxsize=None)
def robot(name: str) -> RobotModel:
    """A packaged robot, loaded once per test session."""
    from ravs_joint.sim.resolve import resolve_robot   # here, so a test of the core alone loads no simulator
    return RobotModel.from_config(resolve_robot(robot=name))


def arm7_args() -> dict[str, str]:
    """--urdf style arguments of the 7-DoF test arm (camera rotated 90° about its axis, offset)."""
    return urdf_robot_args(DATA, "arm7_rotcam", ee_frame="flange")


@pytest.fixture(scope="session")
def ur5e() -> RobotModel:
    return robot("ur5e")


# --- hand-written worlds: the servo core's protocols implemented in a few lines, no simulator ----

class IntegratingArm:
    """A robot driver: each command is applied exactly for one period ``T_R`` (s)."""

    def __init__(self, robot: RobotModel, T_R: float) -> None:
        self.robot, self.T_R = robot, T_R
        self.q, self.qd, self.ticks, self.stopped = robot.home_q.copy(), np.zeros(robot.nv), 0, False
        self.angles = robot.home_angles.copy()

    def read_state(self) -> RobotState:
        return RobotState(self.ticks * self.T_R, self.q, self.qd)

    def send_velocity(self, qd: np.ndarray) -> None:
        self.qd = np.asarray(qd, dtype=float).copy()
        self.q = self.robot.integrate(self.q, self.qd * self.T_R)
        self.angles = self.angles + self.qd * self.T_R
        self.ticks += 1

    def stop(self) -> None:
        self.stopped = True


class ScriptedFrames:
    """A frame source that hands out the given boxes (or None) as the frames' truth, at ``i · T_D``."""

    def __init__(self, camera: Camera, boxes: list) -> None:
        self.camera, self.boxes, self.i = camera, boxes, 0

    def next_capture(self) -> float | None:
        return self.i * self.camera.T_D if self.i < len(self.boxes) else None

    def grab(self) -> Frame:
        frame = Frame(self.next_capture(), None, self.boxes[self.i])
        self.i += 1
        return frame


class TruthDetector:
    """A detector that reports the frame's truth as it is (no noise)."""

    needs_image = False

    def detect_frame(self, frame: Frame):
        return frame.truth

    def reset(self) -> None:
        pass


def drive_guard(guard, start: np.ndarray, targets: list, T_R: float, T_D: float, seconds: float | None = None):
    """The limit guard alone on the T_R clock: a new target every T_D, each re-plan from the exact
    state of the segment being left. Returns (commanded velocities (K, n), positions (K, n), statuses seen)."""
    from ravs_joint.planning import Status
    from ravs_joint.planning.segments import RestSegment
    n_ticks = int(math.ceil((seconds if seconds is not None else len(targets) * T_D) / T_R))
    seg, t0, angles = RestSegment(guard.n), 0.0, np.asarray(start, dtype=float).copy()
    qd_hist, q_hist, seen = np.zeros((n_ticks, guard.n)), np.zeros((n_ticks, guard.n)), set()
    frame = 0
    for k in range(n_ticks):
        t = k * T_R
        while frame * T_D <= t + 1e-12 and (seconds is not None or frame < len(targets)):
            res = guard.plan(angles, seg, t - t0, targets[min(frame, len(targets) - 1)])
            seen |= res.statuses
            if Status.PLAN_FAILED not in res.statuses:
                seg, t0 = res.segment, t
            frame += 1
        qd_hist[k], q_hist[k] = seg.velocity(t - t0), angles
        angles = angles + qd_hist[k] * T_R
    return qd_hist, q_hist, seen
