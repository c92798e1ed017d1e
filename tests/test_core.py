"""The servo core driven by a world written here: no simulator module is imported.

The robot driver integrates the commanded joint velocities; the frame source projects a box on
a table below the home camera through the pinhole model; the oracle detector adds noise.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ravs_joint.camera import Camera
from ravs_joint.core import Frame, FrameSource, LoopTiming, ImageTarget, RobotDriver, RobotState, ServoCore, run_loop
from ravs_joint.perception import OracleDetector, OracleParams
from ravs_joint.perception.obb import OBB
from ravs_joint.planning import PlannerSpec, ServoFrontEnd, ServoParams, Status, make_planner
from ravs_joint.robot import RobotModel
from ravs_joint.servo.mapping import CartesianLimits

from conftest import IntegratingArm

D435 = Camera(640, 480, 615.0, 615.0, 320.0, 240.0, 60.0, "d435")
CART = CartesianLimits(0.05, 0.5, 10.0, 0.5, 3.0, 30.0)


class BoxOnTable:
    """A frame source: a 41 x 17 mm box on the table 0.25 m below the home camera, seen from the
    arm's camera at each frame time (no pixels, the true box only)."""

    def __init__(self, arm: IntegratingArm, camera: Camera, offset_m: tuple[float, float], yaw: float,
                 lost_after: float = np.inf) -> None:
        self.arm, self.camera, self.lost_after = arm, camera, lost_after
        home = arm.robot.camera_pose(arm.robot.home_q)
        x, y, n = home.rotation[:, 0], home.rotation[:, 1], home.rotation[:, 2]
        self.centre = home.translation + 0.25 * n + offset_m[0] * x + offset_m[1] * y
        c, s = np.cos(yaw), np.sin(yaw)
        self.a, self.b = (c * x + s * y) * 0.0205, (-s * x + c * y) * 0.0085
        self.kin = arm.robot.with_own_data()
        self.i = 0

    def next_capture(self) -> float:
        return self.i * self.camera.T_D

    def grab(self) -> Frame:
        t = self.next_capture()
        self.i += 1
        pose = self.kin.camera_pose(self.arm.q)
        corners = self.centre + np.array([self.a + self.b, -self.a + self.b, -self.a - self.b, self.a - self.b])
        uv = self.camera.project((corners - pose.translation) @ pose.rotation)
        ctr = self.camera.project((self.centre - pose.translation) @ pose.rotation)
        if t >= self.lost_after:
            return Frame(t, None, None)
        long_axis, short_axis = 0.5 * ((uv[0] + uv[3]) - (uv[1] + uv[2])), 0.5 * ((uv[0] + uv[1]) - (uv[2] + uv[3]))
        truth = OBB.make(ctr[0], ctr[1], float(np.hypot(*long_axis)), float(np.hypot(*short_axis)),
                         float(np.arctan2(long_axis[1], long_axis[0])))
        return Frame(t, None, truth)


def _core(robot: RobotModel, T_R: float, planner: str = "joint") -> ServoCore:
    target = ImageTarget((D435.cx, D435.cy))
    return ServoCore(make_planner(PlannerSpec(name=planner), robot.with_own_data(), CART, T_R, D435.T_D),
                     ServoFrontEnd(ServoParams()), target)


def test_the_parts_written_here_meet_the_protocols(ur5e):
    arm = IntegratingArm(ur5e, 0.002)
    assert isinstance(arm, RobotDriver)
    assert isinstance(BoxOnTable(arm, D435, (0.0, 0.0), 0.0), FrameSource)


@pytest.mark.parametrize("offset,yaw", [((0.03, -0.02), 0.2), ((-0.04, 0.03), -0.3)])
def test_core_servoes_a_hand_written_world_to_convergence(ur5e, offset, yaw):
    arm = IntegratingArm(ur5e, 0.002)
    source = BoxOnTable(arm, D435, offset, yaw)
    core = _core(ur5e, arm.T_R)
    seen: list[OBB] = []
    run_loop(core, arm, source, OracleDetector(OracleParams(noise_px=0.2), seed=1), LoopTiming(6.0, 0.01),
             on_frame=lambda frame, obb: seen.append(frame.truth))
    assert arm.stopped
    final = seen[-1]
    assert np.hypot(final.cx - D435.cx, final.cy - D435.cy) < 1.0
    assert abs(final.angle) < np.deg2rad(0.5)
    assert core.replans == len(core.detections) > 300
    assert core.status in (Status.OK, Status.FALLBACK_RUCKIG, Status.ALIGNED)


def test_core_decides_lost_detection_and_comes_to_rest(ur5e):
    arm = IntegratingArm(ur5e, 0.002)
    source = BoxOnTable(arm, D435, (0.03, 0.0), 0.0, lost_after=0.5)
    core = _core(ur5e, arm.T_R)
    out = run_loop(core, arm, source, OracleDetector(OracleParams(noise_px=0.0, noise_angle=0.0)), LoopTiming(2.0, 0.0))
    assert core.status == Status.DETECTION_LOST
    starts = [e for e in core.events.events if e["status"] == "DETECTION_LOST" and e["event"] == "start"]
    assert len(starts) == 1 and 0.5 <= starts[0]["t"] < 0.52
    assert np.max(np.abs(out.qd_cmd[0.3 < out.t][0])) > 1e-3          # it was moving
    assert np.max(np.abs(out.qd_cmd[-1])) < 1e-5    # and the filter brought it to rest (but the height and tilt hold)


def test_core_reports_aligned_within_the_tolerance(ur5e):
    arm = IntegratingArm(ur5e, 0.002)
    core = ServoCore(make_planner(PlannerSpec(), ur5e.with_own_data(), CART, arm.T_R, D435.T_D),
                     ServoFrontEnd(ServoParams(aligned_tol_px=0.5, aligned_tol_rad=0.01)), ImageTarget((320.0, 240.0)))
    core.start(arm.q)
    on = core.on_detection(0.0, 0.01, arm.q, arm.qd, OBB(320.2, 240.1, 60.0, 25.0, 0.001))
    off = core.on_detection(1 / 60, 0.03, arm.q, arm.qd, OBB(330.0, 240.0, 60.0, 25.0, 0.0))
    assert on == Status.ALIGNED and off not in (Status.ALIGNED, Status.DETECTION_LOST)
    assert [(e["status"], e["event"], e["t"]) for e in core.events.events if e["status"] == "ALIGNED"] == \
        [("ALIGNED", "start", 0.01), ("ALIGNED", "end", 0.03)]
    assert core.detections[0][0] == 0.0 and core.detections[1][1].cx == 330.0


def test_the_hand_written_world_needs_no_simulator_module():
    """The same servo in a fresh interpreter: it converges and no ``ravs_joint.sim`` module is loaded."""
    script = """
import sys
import numpy as np
from ravs_joint.config import load_named
from ravs_joint.robot import RobotModel
from ravs_joint.core import LoopTiming, run_loop
from ravs_joint.perception import OracleDetector
from conftest import IntegratingArm
from test_core import D435, BoxOnTable, _core
robot = RobotModel.from_config(load_named("robots", "ur5e"))
arm = IntegratingArm(robot, 0.002)
source = BoxOnTable(arm, D435, (0.02, 0.02), 0.1)
last = []
run_loop(_core(robot, 0.002), arm, source, OracleDetector(), LoopTiming(4.0, 0.01), on_frame=lambda f, o: last.append(f.truth))
assert np.hypot(last[-1].cx - 320.0, last[-1].cy - 240.0) < 1.0, last[-1]
loaded = sorted(m for m in sys.modules if m.startswith("ravs_joint.sim"))
assert not loaded, loaded
print("ok")
"""
    out = subprocess.run([sys.executable, "-c", script], cwd=Path(__file__).parent, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr[-2000:]
