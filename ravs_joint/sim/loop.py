"""The simulated world's closed loop: the servo core, the simulated robot and the scene's camera.

:func:`simulate` wires the parts and lets :func:`ravs_joint.core.run_loop` drive them: the
simulated robot (a robot driver), the scene's frames (a frame source whose pose comes from the
robot through :class:`~ravs_joint.sim.robot.CameraOnRobot`), any detector. Beside the loop it
records, per tick, the unwrapped joint values, the camera pose and the commanded camera twist,
from which the ground-truth errors are computed at the end.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, Callable

import numpy as np
import pinocchio as pin

from ..camera import Camera
from ..core import Detector, Frame, FrameSource, LoopRecord, LoopTiming, ServoCore, run_loop
from ..core.protocols import RobotState
from ..perception.obb import OBB
from ..planning.status import EventLog
from ..robot import RobotModel
from .fault_world import FaultHooks
from .frames import SceneFrames
from .render import Renderer
from .robot import CameraOnRobot, SimulatedRobot, Tracking
from .scene import Scene


@dataclass
class World:
    """The simulated world of one run.

    Attributes:
        robot: the robot model.
        camera: the camera model.
        scene: the table and the object.
        T_R: controller period (s).
        tracking: how the simulated robot follows its commands.
        renderer: draws the camera's images; None when the detector needs none.
        faults: the injected faults (:mod:`.fault_world`): they wrap the robot and the frames and
            judge the errors against the object's pose over time; None without faults.
        physics: the :class:`~ravs_joint.sim.mujoco.world.MujocoWorld` when the run is in MuJoCo
            (its robot and camera replace the kinematic ones), else None.
    """

    robot: RobotModel
    camera: Camera
    scene: Scene
    T_R: float
    tracking: Tracking = Tracking()
    renderer: Renderer | None = None
    faults: FaultHooks | None = None
    physics: Any = None


@dataclass
class Trajectory:
    """A run's per-tick and per-detection records, the arrays trajectory.npz holds (besides the limits).

    Attributes:
        t: tick times (K,), s.
        q: unwrapped joint values at each tick (K, nv), rad or m.
        qd_cmd: commanded joint velocities (K, nv), rad/s.
        twist_cmd: camera twist ``J(q_k) q̇_k`` commanded at each tick (K, 6), camera frame.
        err: ground-truth error per tick (K, 4): dx (m), dy (m), dφ (rad), pixel distance.
        det_t: capture times of the detections used (D,), s.
        det_obb: their boxes (D, 6) ``cx, cy, w, h, angle, score``, NaN when lost.
    """

    t: np.ndarray
    q: np.ndarray
    qd_cmd: np.ndarray
    twist_cmd: np.ndarray
    err: np.ndarray
    det_t: np.ndarray
    det_obb: np.ndarray


#: The names of :class:`Trajectory`'s arrays, as trajectory.npz names them.
TRAJECTORY_ARRAYS = tuple(f.name for f in fields(Trajectory))


@dataclass
class LoopResult(Trajectory):
    """The records of one run (:class:`Trajectory`) and what else the loop saw.

    Attributes:
        events: the core's status events.
        detector_seconds: wall time of each detection (F,), s.
        replans: number of re-plans.
        physics: the MuJoCo world's report (tracking errors, render times), None in the kinematic one.
    """

    events: EventLog
    detector_seconds: np.ndarray
    replans: int
    physics: dict[str, Any] | None = None


class TickRecorder:
    """Per tick: the simulated robot's unwrapped joint values, the camera pose, the commanded twist.

    ``sim`` is any simulated robot with ``robot`` (the model), ``q`` (nq,) and ``angles`` (nv,)
    as they are at the tick: :class:`SimulatedRobot`, or the real-time one of
    :mod:`ravs_joint.realtime.sim_driver`.

    A tick keeps the configuration, the command and the joint values it saw (the arrays
    themselves: none is changed after the tick, each step makes new ones); :meth:`finish` then
    computes the poses and twists with the same kinematics calls, out of the loop.
    """

    def __init__(self, sim: Any) -> None:
        self.sim = sim
        self._seen: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []

    def tick(self, state: RobotState, qd: np.ndarray) -> None:
        self._seen.append((self.sim.q, qd, self.sim.angles))   # the true q (a stalled driver reports a stale one)

    def finish(self, K: int) -> None:
        """The arrays ``angles`` (K, nv), ``R`` (K, 3, 3), ``p`` (K, 3), ``twist`` (K, 6) of the first
        ``K`` ticks seen (the loop's record: a tick left by an exception is seen but not recorded)."""
        robot = self.sim.robot
        model, data, fid = robot.model, robot.model.createData(), robot.camera_frame_id
        self.angles, self.R, self.p, self.twist = np.zeros((K, robot.nv)), np.zeros((K, 3, 3)), np.zeros((K, 3)), np.zeros((K, 6))
        local = pin.ReferenceFrame.LOCAL
        for k, (q, qd, angles) in enumerate(self._seen[:K]):
            pin.computeJointJacobians(model, data, q)
            M = pin.updateFramePlacement(model, data, fid)
            self.R[k], self.p[k] = M.rotation, M.translation
            self.twist[k] = pin.getFrameJacobian(model, data, fid, local) @ qd
            self.angles[k] = angles
        self._seen = []


def simulate(world: World, core: ServoCore, detector: Detector, timing: LoopTiming, *,
             source: FrameSource | None = None,
             frame_sink: Callable[[Frame, OBB | None], Any] | None = None,
             stop: Callable[[], bool] | None = None,
             on_abort: Callable[[LoopResult, BaseException], None] | None = None) -> LoopResult:
    """Run the closed loop for ``timing.duration`` seconds of simulated time, or until ``stop``.

    Args:
        world: robot, camera, scene, controller period, tracking, renderer.
        core: the servo core (a fresh one: its planner is started here).
        detector: any detector.
        timing: duration and capture-to-landing latency.
        source: the frames; default the scene seen from the simulated robot's camera (a replay
            source drives the core against the simulated robot instead).
        frame_sink: called with every frame and its detection (a video writer).
        stop: asked after every tick (:func:`~ravs_joint.core.run_loop`); True ends the run
            there, and the result holds the ticks done.
        on_abort: called with the result of the ticks done and the exception when one leaves
            the loop, before it goes on (to write what exists).
    """
    frames = None
    if world.physics is not None:
        sim, frames = world.physics.start()
    else:
        sim = SimulatedRobot(world.robot, world.T_R, world.tracking)
    if source is None:
        source = frames if frames is not None else SceneFrames(world.camera, world.scene, CameraOnRobot(sim), world.renderer)
    driver, source = (sim, source) if world.faults is None else world.faults.attach(sim, source)
    rec = TickRecorder(sim)

    def aborted(out: LoopRecord, exc: BaseException) -> None:
        if on_abort is not None:
            on_abort(loop_result(world, core, out, rec), exc)

    try:
        out = run_loop(core, driver, source, detector, timing, on_frame=frame_sink, on_tick=rec.tick, stop=stop,
                       on_abort=aborted)
    finally:
        if frames is not None:
            frames.close()
    res = loop_result(world, core, out, rec)
    if world.physics is not None:
        res.physics = {**world.physics.describe(), **sim.report(), **(frames.report() if source is frames else {})}
    return res


def loop_result(world: World, core: ServoCore, out: LoopRecord, rec: TickRecorder) -> LoopResult:
    """The run's result from the loop's record of ``K`` ticks and the first ``K`` ticks the recorder saw."""
    rec.finish(out.t.shape[0])
    target = np.asarray(core.target.target_px, dtype=float)
    err = (world.scene if world.faults is None else world.faults).errors(rec.R, rec.p, world.camera, target, core.target.phi_target)
    det_t = np.asarray([t for t, _ in core.detections])
    det_obb = np.asarray([o.as_array() if o is not None else np.full(6, np.nan) for _, o in core.detections]).reshape(-1, 6)
    return LoopResult(out.t, rec.angles, out.qd_cmd, rec.twist, err, det_t, det_obb, core.events,
                      out.detector_seconds, core.replans)
