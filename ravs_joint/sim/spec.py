"""The configuration of one run, checked once into frozen, typed specs.

:func:`~ravs_joint.sim.resolve.resolve_config` turns command-line style arguments into the nested
mapping that ``--set`` addresses and run.json prints; :meth:`RunSpec.from_config` checks every
value of it once, naming the dotted key of a bad one, and every part of the run is built from the
specs, never from the files again.
"""

from __future__ import annotations

import copy
import hashlib
import json
from dataclasses import dataclass, replace
from typing import Any, Mapping

import numpy as np

from ..camera import Camera
from ..config import Params, at_least, check_keys, integer, mapping, non_negative, number, param, positive
from ..core.gate import GateParams
from ..errors import ConfigError
from ..perception import DETECTORS
from ..planning import PlannerSpec, ServoParams, cartesian_limits_from_config
from ..servo.mapping import CartesianLimits
from ..servo.task import TaskSpec
from .faults import Faults, Lag, parse_faults
from .mujoco.model import Physics
from .robot import Tracking

SCENES = ("normal", "clutter")
#: The worlds a run can servo in: the kinematic simulator, or MuJoCo's physics and rendering.
WORLDS = ("kinematic", "mujoco")
SECTIONS = ("robot", "camera", "task", "scene", "initial", "servo", "planner", "detector", "sim", "run")


def _scene_name(value: Any, where: str) -> str:
    if value not in SCENES:
        raise ConfigError(f"{where}: unknown scene '{value}' (known: {', '.join(SCENES)})")
    return str(value)


@dataclass(frozen=True)
class SceneSpec(Params):
    """Section ``scene``: ``name`` (normal | clutter), ``distractors`` (objects beside the target in
    clutter), ``exposure`` (s, for motion blur when the camera config gives none)."""

    SECTION = "scene"
    name: str = param("normal", _scene_name)
    distractors: int = param(5, at_least(1))
    exposure: float = param(0.004, non_negative)


@dataclass(frozen=True)
class InitialSpec:
    """Section ``initial``: the object's offset from the aligned pose, along the camera's home x
    and y (mm) and about its optical axis (deg); ``set`` and ``index`` name it in a grid."""

    set: str | None
    index: int
    dx_mm: float
    dy_mm: float
    dphi_deg: float

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], where: str = "initial") -> "InitialSpec":
        check_keys(mapping(cfg, where), {"set", "index", "dx_mm", "dy_mm", "dphi_deg"}, where)
        return cls(None if cfg.get("set") is None else str(cfg["set"]), integer(cfg.get("index", 0), f"{where}.index", minimum=0),
                   *(number(cfg.get(k), f"{where}.{k}") for k in ("dx_mm", "dy_mm", "dphi_deg")))


@dataclass(frozen=True)
class DetectorSpec:
    """Section ``detector``: ``kind``, ``latency`` (s, capture to landing), ``weights`` (cnn file or
    None for the task's shipped ones), the kind's own settings (checked by the detector) and the
    ``gate`` every detection passes before the servo takes it (:mod:`ravs_joint.core.gate`)."""

    kind: str
    latency: float
    weights: str | None
    settings: Mapping[str, Any]
    gate: GateParams = GateParams()

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], where: str = "detector") -> "DetectorSpec":
        check_keys(mapping(cfg, where), {"kind", "latency", "weights", "gate", *DETECTORS}, where)
        kind = cfg.get("kind")
        if kind not in DETECTORS:
            raise ConfigError(f"--detector: unknown detector '{kind}' (known: {', '.join(DETECTORS)})")
        weights = cfg.get("weights")
        if weights is not None and not isinstance(weights, str):
            raise ConfigError(f"{where}.weights: expected a file name or null, got {weights!r}")
        settings = dict(mapping(cfg.get(kind) or {}, f"{where}.{kind}"))
        return cls(str(kind), non_negative(cfg.get("latency", 0.0), f"{where}.latency"), weights, settings,
                   GateParams.from_config(cfg.get("gate"), f"{where}.gate"))


@dataclass(frozen=True)
class SimSpec:
    """Section ``sim``: ``duration`` (s), controller period ``T_R`` (s, the robot's when null) and
    how the simulated robot tracks its commands."""

    duration: float
    T_R: float
    tracking: Tracking
    world: str = "kinematic"
    mujoco: Physics = Physics()

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], fps: float, where: str = "sim") -> "SimSpec":
        """Check the section against the camera's frame rate ``fps`` (Hz): a controller period
        ``T_R`` of at least one frame period cannot follow the plans. ``world``: :data:`WORLDS`
        (``kinematic``, the default, or ``mujoco``: :mod:`ravs_joint.sim.mujoco`, its settings
        under ``mujoco``); the tracking lag and dead time are the kinematic world's."""
        check_keys(mapping(cfg, where), {"duration", "T_R", "lag_tau", "dead_ticks", "world", "mujoco"}, where)
        world = cfg.get("world") or "kinematic"
        if world not in WORLDS:
            raise ConfigError(f"{where}.world: unknown world {world!r} (known: {', '.join(WORLDS)})")
        if world != "kinematic" and (cfg.get("lag_tau") or cfg.get("dead_ticks")):
            raise ConfigError(f"{where}.lag_tau and {where}.dead_ticks are the kinematic world's: in the {world} world "
                              "the physics sets how the robot follows its commands")
        T_R = positive(cfg.get("T_R"), f"{where}.T_R")
        if T_R * fps >= 1.0:
            raise ConfigError(f"{where}.T_R {T_R:g} s (a {1.0 / T_R:g} Hz controller) must be shorter than the camera's "
                              f"frame period (T_R << T_D): camera.fps {fps:g} Hz is a frame every {1.0 / fps:.3g} s; "
                              f"give a camera.fps well below {1.0 / T_R:g} Hz")
        tracking = Tracking.from_config({k: cfg[k] for k in ("lag_tau", "dead_ticks") if k in cfg}, where)
        return cls(positive(cfg.get("duration"), f"{where}.duration"), T_R, tracking, world,
                   Physics.from_config(cfg.get("mujoco"), f"{where}.mujoco"))


@dataclass(frozen=True)
class RunCriteria(Params):
    """Section ``run``: the noise ``seed``, and how a run is judged: converged = within
    ``converged_mm`` (mm) and ``converged_deg`` (deg) over the last ``settle_window`` seconds."""

    SECTION = "run"
    seed: int = param(0, at_least(0))
    converged_mm: float = param(0.5, positive)
    converged_deg: float = param(0.5, positive)
    settle_window: float = param(1.0, positive)


@dataclass(frozen=True)
class RobotSpec:
    """Section ``robot``: its ``name``, the mapping the robot model is built from, and the camera's
    twist limits (``cartesian``)."""

    name: str
    config: Mapping[str, Any]
    cartesian: CartesianLimits


@dataclass(frozen=True)
class RunSpec:
    """Every section of one run, checked.

    Attributes:
        config: the resolved configuration as given (the mapping run.json starts from).
        seed: the run's noise seed (:func:`run_seed`).
        exposure: the camera's exposure for motion blur (s): the camera config's, else the scene's.
        faults: the injected faults (the optional top-level ``faults``, a list of ``--fault`` specs,
            :mod:`.faults`); a ``lag`` fault sets ``sim.lag_tau``.
    """

    config: Mapping[str, Any]
    robot: RobotSpec
    camera: Camera
    task: TaskSpec
    scene: SceneSpec
    initial: InitialSpec
    servo: ServoParams
    planner: PlannerSpec
    detector: DetectorSpec
    sim: SimSpec
    run: RunCriteria
    seed: int
    exposure: float
    faults: Faults = Faults()

    @property
    def target_px(self) -> np.ndarray:
        """The target pixel ξ (2,) px."""
        return self.task.target(self.camera.width, self.camera.height)

    @property
    def working_distance(self) -> float:
        """Camera to table at home (m), for this run's camera."""
        return self.task.distance(self.camera.name)

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any]) -> "RunSpec":
        """Check every section of a resolved configuration.

        Raises:
            ConfigError: the first bad value, named by its dotted key.
        """
        for section in SECTIONS:
            mapping(cfg.get(section), section)
        camera = Camera.from_config(cfg["camera"], "camera")
        faults = parse_faults(cfg.get("faults"))
        sim = SimSpec.from_config(cfg["sim"], camera.fps)
        lag = faults.first(Lag)
        if lag is not None:
            sim = replace(sim, tracking=replace(sim.tracking, lag_tau=lag.tau))
        robot = cfg["robot"]
        spec = cls(copy.deepcopy(dict(cfg)), RobotSpec(str(robot.get("name")), copy.deepcopy(dict(robot)),
                                                       cartesian_limits_from_config(robot.get("cartesian"))),
                   camera, TaskSpec.from_config(cfg["task"]), SceneSpec.from_config(cfg["scene"]),
                   InitialSpec.from_config(cfg["initial"]), ServoParams.from_config(cfg["servo"]),
                   PlannerSpec.from_config(cfg["planner"]), DetectorSpec.from_config(cfg["detector"]),
                   sim, RunCriteria.from_config(cfg["run"]), run_seed(cfg),
                   non_negative(cfg["camera"].get("exposure", cfg["scene"].get("exposure", 0.004)), "camera.exposure"), faults)
        spec.task.distance(camera.name)   # a distance for this camera, or a clear error now
        return spec


def run_seed(cfg: Mapping[str, Any]) -> int:
    """The noise seed of a run: from ``run.seed`` and the run's place in the grid (set, index), so
    the runs of a set are independent draws and the same seed reproduces the same run."""
    ini = cfg["initial"]
    set_id = {"small": 1, "large": 2}.get(ini.get("set"), 0)
    seed = integer(cfg["run"].get("seed", 0), "run.seed", minimum=0)
    return int(np.random.SeedSequence([seed, set_id, integer(ini.get("index", 0), "initial.index", minimum=0)]).generate_state(1)[0])


def json_default(obj: Any) -> Any:
    """JSON for numpy values (arrays as lists)."""
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    raise TypeError(f"not JSON serializable: {type(obj).__name__}")


def config_digest(cfg: Mapping[str, Any]) -> str:
    """A digest of a resolved configuration as requested (before any effective value is filled
    in): two runs with the same digest were asked for the same thing."""
    text = json.dumps(cfg, sort_keys=True, default=json_default)
    return hashlib.sha256(text.encode()).hexdigest()[:16]
