"""The multi-rate closed loop (DESIGN §4).

Clock: ticks ``t_k = k·T_R``. Frames are captured at ``i·T_D`` (the robot's pose at that instant,
interpolated within the tick; rendered when the detector needs images, blurred by the camera's
twist), detected, and land ``latency`` later; at the first tick at or
after a landing the front end normalizes and filters it and the planner re-plans. Every tick
the planner's command is sent to the simulated robot, which tracks it (ideally, or with a
first-order lag and dead time) and integrates its joint positions.
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

import numpy as np
import pinocchio as pin

from ..camera import Camera
from ..planning.base import Planner
from ..planning.frontend import ServoFrontEnd
from ..planning.status import EventLog, Status
from ..robot import RobotModel
from ..servo import image_errors
from .scene import Scene


@dataclass(frozen=True)
class Tracking:
    """How the simulated robot follows commanded velocities.

    Attributes:
        lag_tau: first-order time constant (s); 0 = ideal tracking.
        dead_ticks: pure delay in ticks before a command takes effect.
    """

    lag_tau: float = 0.0
    dead_ticks: int = 0


class SimulatedRobot:
    """A kinematic robot driven by joint-velocity commands at T_R.

    State: configuration ``q`` (nq,) and one unwrapped value per joint ``angles`` (nv,).
    """

    def __init__(self, robot: RobotModel, T_R: float, tracking: Tracking = Tracking()) -> None:
        self.robot = robot
        self.T_R = T_R
        self.tracking = tracking
        self.q = robot.home_q.copy()
        self.angles = robot.home_angles.copy()
        self.velocity = np.zeros(robot.nv)
        self._delay: deque = deque([np.zeros(robot.nv)] * tracking.dead_ticks)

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
        self.q = self.robot.integrate(self.q, dq)
        self.angles = self.angles + dq


@dataclass
class LoopSpec:
    """Everything one run needs (built by :mod:`ravs_joint.sim.run`)."""

    robot: RobotModel
    camera: Camera
    scene: Scene
    planner: Planner
    frontend: ServoFrontEnd
    detector: Any
    T_R: float
    latency: float
    duration: float
    target_px: np.ndarray
    phi_target: float
    tracking: Tracking = field(default_factory=Tracking)
    renderer: Any = None      # sim.render.Renderer for image detectors; None = no images (oracle)
    frame_sink: Any = None    # optional callable (t, image, obb, truth) per rendered frame (servo --video)


@dataclass
class LoopResult:
    """Per-tick and per-detection records of one run (shapes in DESIGN §7)."""

    t: np.ndarray
    q: np.ndarray
    qd_cmd: np.ndarray
    twist_cmd: np.ndarray   # (K, 6) camera twist J(q_k) q̇_k commanded at each tick, camera frame
    err: np.ndarray
    det_t: np.ndarray
    det_obb: np.ndarray
    events: EventLog
    detector_seconds: np.ndarray
    replans: int


def simulate(spec: LoopSpec) -> LoopResult:
    """Run the closed loop for ``spec.duration`` seconds."""
    robot, cam, planner = spec.robot, spec.camera, spec.planner
    T_R, T_D = spec.T_R, cam.T_D
    n_ticks = int(round(spec.duration / T_R)) + 1
    nv = robot.nv
    sim = SimulatedRobot(robot, T_R, spec.tracking)
    planner.start(sim.q)
    log = EventLog()

    t_hist = np.arange(n_ticks) * T_R
    q_hist = np.zeros((n_ticks, nv))
    qd_hist = np.zeros((n_ticks, nv))
    R_hist = np.zeros((n_ticks, 3, 3))
    p_hist = np.zeros((n_ticks, 3))
    twist_hist = np.zeros((n_ticks, 6))
    det_t, det_obb, det_seconds = [], [], []
    pending: deque = deque()
    frame = 0
    q_prev = sim.q.copy()
    model, data, fid = robot.model, robot.data, robot.camera_frame_id
    replans = 0

    for k in range(n_ticks):
        t = t_hist[k]
        # camera frames captured in (t_{k-1}, t_k]: robot pose interpolated within the tick
        while frame * T_D <= t + 1e-12:
            t_c = frame * T_D
            # the robot's actual motion over the tick (lag and dead time included), interpolated
            q_c = robot.integrate(q_prev, robot.difference(q_prev, sim.q) * ((t_c - (t - T_R)) / T_R)) if k > 0 else sim.q
            pose = robot.camera_pose(q_c)
            image = None
            if spec.renderer is not None:
                # motion blur from the camera's actual twist at capture (the robot's velocity)
                twist = robot.camera_jacobian(q_c) @ sim.velocity
                image = spec.renderer.render(cam, pose, twist)
            view = SimpleNamespace(t=t_c, truth=spec.scene.truth_obb(pose, cam), image=image)
            w0 = time.perf_counter()
            obb = spec.detector.detect_frame(view)
            det_seconds.append(time.perf_counter() - w0)
            if spec.frame_sink is not None and image is not None:
                spec.frame_sink(t_c, image, obb, view.truth)
            pending.append((t_c + spec.latency, t_c, obb))
            frame += 1
        # detections landed by now: filter and re-plan
        while pending and pending[0][0] <= t + 1e-12:
            _, t_c, obb = pending.popleft()
            det_t.append(t_c)
            det_obb.append(obb.as_array() if obb is not None else np.full(6, np.nan))
            err = None if obb is None else image_errors(obb.center, obb.angle, spec.target_px, spec.phi_target,
                                                         spec.scene.period)
            r_nf, phi_nf, aligned = spec.frontend.update(err)
            statuses, details = planner.replan(t, sim.q, r_nf, phi_nf, detection=obb)
            if obb is None:
                statuses.add(Status.DETECTION_LOST)
            if aligned:
                statuses.add(Status.ALIGNED)
            log.update(t, statuses, details)
            replans += 1
        qd = np.asarray(planner.command(t, sim.q), dtype=float)
        pin.computeJointJacobians(model, data, sim.q)
        M = pin.updateFramePlacement(model, data, fid)
        R_hist[k], p_hist[k] = M.rotation, M.translation
        twist_hist[k] = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL) @ qd
        q_hist[k] = sim.angles
        qd_hist[k] = qd
        q_prev = sim.q.copy()
        sim.step(qd)

    err = spec.scene.errors(R_hist, p_hist, cam, spec.target_px, spec.phi_target)
    return LoopResult(t_hist, q_hist, qd_hist, twist_hist, err, np.asarray(det_t), np.asarray(det_obb).reshape(-1, 6), log,
                      np.asarray(det_seconds), replans)
