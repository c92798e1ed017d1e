"""The parts of one simulated run, built from its checked specs.

:func:`build` makes the robot model, the scene placed from the robot's home camera pose, the
detector, the renderer when the detector needs images, the planner and the servo core, and the
injected faults (:mod:`.faults`): a ``near-limit`` or ``near-singular`` home (:mod:`.fault_home`),
the detector wrapped for ``nan`` and ``outlier``, and the world's hooks for the frame, scene and
robot faults (:mod:`.fault_world`). It is the only place that turns specs into objects; each part
receives what it needs and reads no file.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pinocchio as pin

from ..core import ImageTarget, LoopTiming, ServoCore
from ..core.gate import DetectionGate, TaskView
from ..core.servo import StateHistory
from ..errors import ConfigError
from ..perception import load_detector
from ..planning import ImageGoal, ServoFrontEnd, ServoParams, make_planner
from ..robot import RobotModel
from ..robot.tilt import refuse_tilted
from ..servo.vicinity import LoopDelay, auto_vicinity_px, auto_vicinity_rad
from .clutter import layout
from .fault_home import near_limit_home, near_singular_home
from .fault_world import FaultHooks, SceneTimeline, faulty_detector
from .faults import Jump, NearLimit, NearSingular
from .loop import World
from .records import check_duration
from .render import Appearance, Renderer, target_sprite
from .scene import Scene
from .spec import RunSpec


@dataclass
class Built:
    """The objects of one run.

    Attributes:
        spec: the checked configuration.
        robot: the robot model.
        world: robot, camera, scene, controller period, tracking, renderer.
        core: the servo core.
        detector: the detector (wrapped by :class:`~.fault_world.FaultyDetector` for ``nan`` and
            ``outlier`` faults).
        timing: duration and latency.
    """

    spec: RunSpec
    robot: RobotModel
    world: World
    core: ServoCore
    detector: Any
    timing: LoopTiming

    def effective_config(self) -> dict[str, Any]:
        """The configuration as run: the resolved one with every default filled in and the
        detector's settings as it applies them (a weights file's recommendations, ``auto``
        choices), under the dotted keys ``--set`` takes."""
        spec = self.spec
        cfg = copy.deepcopy(dict(spec.config))
        cfg["servo"] = self.core.frontend.params.as_config()   # 'auto' vicinities as chosen
        cfg["planner"] = spec.planner.as_config()
        cfg["scene"] = spec.scene.as_config()
        cfg["run"] = spec.run.as_config()
        cfg["sim"] = {"duration": spec.sim.duration, "T_R": spec.sim.T_R, **spec.sim.tracking.as_config()}
        if spec.sim.world != "kinematic":
            cfg["sim"].update(world=spec.sim.world, mujoco=spec.sim.mujoco.as_config())
        cfg["detector"] = {**cfg["detector"], spec.detector.kind: self.detector.settings()}
        return cfg


def build(spec: RunSpec, robot: RobotModel | None = None, render: bool = False) -> Built:
    """Construct every part of the run ``spec`` (``render``: draw images even for a detector that
    needs none, for a video).

    Raises:
        ConfigError: a value that only the built parts can judge (a duration whose records do not
            fit for this robot, the object outside the image).
        RobotModelError: the robot's home camera does not look down (:mod:`ravs_joint.robot.tilt`):
            the table would be placed wherever it looks.
    """
    robot = robot or RobotModel.from_config(spec.robot.config)
    refuse_tilted(robot.home_tilt(), robot.name)
    robot = fault_start(spec, robot)
    check_duration(spec.sim.duration, spec.sim.T_R, robot.nv)
    camera, task, ini = spec.camera, spec.task, spec.initial
    target_px = spec.target_px
    home = robot.camera_pose(robot.home_q)
    scene = Scene.place(home, camera, spec.working_distance, target_px, task.phi_target,
                        (ini.dx_mm / 1000.0, ini.dy_mm / 1000.0, np.deg2rad(ini.dphi_deg)), task.object_size,
                        task.symmetry_period)
    if scene.truth_obb(home, camera) is None:
        raise ConfigError(f"initial error {ini.dx_mm:.1f},{ini.dy_mm:.1f} mm puts the object outside the {camera.name} image")
    det = spec.detector
    settings = dict(det.settings)
    if det.kind == "classical" and settings.get("size_px") is None:      # the target's long side at home (px)
        settings["size_px"] = task.object_size[0] * 0.5 * (camera.fx + camera.fy) / spec.working_distance
    detector = faulty_detector(load_detector(det.kind, task=task, weights=det.weights, seed=spec.seed, **settings),
                               spec.faults, camera, spec.seed)
    images = detector.needs_image or render
    physics = mujoco_world(spec, robot, scene, home, images) if spec.sim.world == "mujoco" else None
    renderer = scene_renderer(spec, scene, home) if images and physics is None else None
    goal = ImageGoal(camera.fx, camera.fy, camera.cx, camera.cy, spec.working_distance, tuple(target_px),
                     task.phi_target, task.symmetry_period)
    planner = make_planner(spec.planner, robot.with_own_data(), spec.robot.cartesian, spec.sim.T_R, camera.T_D, goal)
    history = StateHistory(interpolate=lambda q0, q1, s: robot.integrate(q0, robot.difference(q0, q1) * s))
    core = ServoCore(planner, ServoFrontEnd(resolved_servo(spec)), ImageTarget(tuple(target_px), task.phi_target, task.symmetry_period),
                     history, DetectionGate(det.gate, TaskView.of(camera, task, spec.working_distance, spec.robot.cartesian)))
    hooks = None
    if spec.faults:
        timeline = SceneTimeline.of(scene, renderer, spec.faults.of(Jump), camera, spec.working_distance, spec.sim.T_R)
        hooks = FaultHooks(spec.faults, timeline, spec.seed)
    world = World(robot, camera, scene, spec.sim.T_R, spec.sim.tracking, renderer, hooks, physics)
    return Built(spec, robot, world, core, detector, LoopTiming(spec.sim.duration, det.latency))


def mujoco_world(spec: RunSpec, robot: RobotModel, scene: Scene, home: pin.SE3, images: bool) -> Any:
    """The run's MuJoCo world (:mod:`.mujoco`), textured from the run's look (:func:`scene_renderer`).

    Raises:
        ConfigError: faults are asked for (they are the kinematic world's), or MuJoCo cannot
            build the world (:func:`~.mujoco.world.build_world`).
    """
    if spec.faults:
        raise ConfigError("--fault: faults are injected in the kinematic world only (drop --world mujoco)")
    from .mujoco.world import build_world
    return build_world(robot, scene, scene_renderer(spec, scene, home), spec.camera, spec.working_distance,
                       spec.sim.T_R, spec.sim.mujoco, spec.robot.config.get("lock") or {}, images)


def fault_start(spec: RunSpec, robot: RobotModel) -> RobotModel:
    """``robot`` with the home a ``near-limit`` or ``near-singular`` fault asks for (the run starts
    there and the scene is placed from it; run.json's ``robot_info.home_q`` records it), else itself."""
    if spec.faults.first(NearLimit) is not None:
        home = near_limit_home(robot)
    elif spec.faults.first(NearSingular) is not None:
        home = near_singular_home(robot)
    else:
        return robot
    return RobotModel.from_config({**spec.robot.config, "home_q": [float(a) for a in home]})


def resolved_servo(spec: RunSpec) -> ServoParams:
    """The ``servo`` section with ``auto`` vicinities chosen from the camera's Cartesian limits, the
    camera, the working distance and the loop's delay (:mod:`ravs_joint.servo.vicinity`)."""
    p, c, cam = spec.servo, spec.robot.cartesian, spec.camera
    delay = LoopDelay(spec.detector.latency, cam.T_D, p.N)
    U_r = auto_vicinity_px(c.v_max, c.a_max, c.j_max, 0.5 * (cam.fx + cam.fy), spec.working_distance, delay) \
        if p.U_r == "auto" else p.U_r
    U_phi = auto_vicinity_rad(c.w_max, c.alpha_max, c.zeta_max, delay) if p.U_phi == "auto" else p.U_phi
    return replace(p, U_r=float(U_r), U_phi=float(U_phi))


def scene_renderer(spec: RunSpec, scene: Scene, home) -> Renderer:
    """The run's rendered scene: its look and (clutter) distractors drawn from the run's seed."""
    model = spec.task.name
    target_sprite(model)
    rng = np.random.default_rng([spec.seed, 7])
    look = Appearance.random(rng, exposure=spec.exposure)
    items = []
    if spec.scene.name == "clutter":
        items = layout(scene, spec.camera, home, model, rng, n=spec.scene.distractors)
    return Renderer(scene, model, items, look, seed=int(rng.integers(1 << 30)))
