"""One servo run end to end: resolve the configuration, build, simulate, measure, write.

The resolved configuration is one nested dict with the sections ``robot``, ``camera``,
``task``, ``scene``, ``initial``, ``servo``, ``planner``, ``detector``, ``sim``, ``run``; it is
printed whole at the top level of ``run.json`` so ``--set KEY=VALUE`` addresses it by the same
dotted keys. Results sit beside it (DESIGN §7).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
from ruckig import InputParameter, Result, Ruckig, Trajectory

from .. import __version__
from ..camera import Camera
from ..config import apply_overrides, check_keys, deep_merge, integer, load_named, load_yaml, mapping, number, numbers, positive
from ..errors import ConfigError
from ..experiments.initial import parse_initial
from ..perception import DETECTORS as DETECTOR_KINDS
from ..perception import load_detector
from ..planning import ServoFrontEnd, ServoParams, cartesian_limits_from_config, limit_ratios, make_planner
from ..planning.limits import LimitRatios, twist_limit_ratios
from ..robot import RobotModel
from ..servo.mapping import CartesianLimits
from .clutter import layout
from .loop import LoopResult, LoopSpec, Tracking, simulate
from .objects import TARGETS, sprite
from .render import Appearance, Renderer
from .scene import Scene
from .video import ServoVideo

SCENES = ("normal", "clutter")
_ROBOT_KEYS = {"name", "description", "urdf", "ee_frame", "lock", "camera_mount", "home_q", "T_R", "joints",
               "limits_source", "cartesian", "servo", "default_limits"}
_TASK_KEYS = {"name", "object_size", "symmetry_period", "phi_target", "target_px", "working_distance"}


def _floats(text: str, n: int | None, what: str) -> list[float]:
    try:
        vals = [float(x) for x in text.split(",") if x.strip() != ""]
    except ValueError:
        raise ConfigError(f"{what}: expected comma-separated numbers, got {text!r}") from None
    if n is not None and len(vals) != n:
        raise ConfigError(f"{what}: expected {n} numbers, got {len(vals)}")
    if not all(math.isfinite(v) for v in vals):
        raise ConfigError(f"{what}: values must be finite")
    return vals


def _parse_lock(text: str) -> dict[str, float | None]:
    lock: dict[str, float | None] = {}
    for item in filter(None, (s.strip() for s in text.split(","))):
        name, _, value = item.partition("=")
        try:
            lock[name] = float(value) if value else None
        except ValueError:
            raise ConfigError(f"--lock: bad position in {item!r} (NAME or NAME=VALUE)") from None
    return lock


def resolve_robot(robot: str | None = None, urdf: str | None = None, ee_frame: str | None = None,
                  home_q: str | None = None, camera_mount: str | None = None, limits: str | None = None,
                  lock: str | None = None, defaults: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The ``robot`` section from ``--robot NAME`` or ``--urdf PATH --ee-frame FRAME ...``."""
    defaults = defaults or {}
    if (robot is None) == (urdf is None):
        raise ConfigError("give either --robot NAME or --urdf PATH (with --ee-frame)")
    if robot is not None:
        cfg = load_named("robots", robot)
        cfg.setdefault("name", Path(robot).stem)
    else:
        if not ee_frame:
            raise ConfigError("--urdf needs --ee-frame FRAME")
        cfg = {"name": Path(urdf).stem, "urdf": str(Path(urdf).expanduser().resolve()) if Path(urdf).exists() else urdf,
               "lock": {}, "joints": {}}
        cfg.update(deep_merge({}, defaults.get("robot_defaults", {})))
    check_keys(cfg, _ROBOT_KEYS, f"robot config '{cfg.get('name')}'")
    if ee_frame:
        cfg["ee_frame"] = ee_frame
    if home_q:
        cfg["home_q"] = _floats(home_q, None, "--home-q")
    if camera_mount:
        cfg["camera_mount"] = _floats(camera_mount, 6, "--camera-mount")
    if lock:
        cfg["lock"] = {**(cfg.get("lock") or {}), **_parse_lock(lock)}
    if limits:
        extra = load_yaml(limits, what="limits file").get("joints")
        if not isinstance(extra, dict) or not all(isinstance(v, dict) for v in extra.values()):
            raise ConfigError(f"limits file {limits}: expected 'joints: {{NAME: {{velocity, acceleration, jerk}}}}'")
        joints = dict(cfg.get("joints") or {})
        for name, entry in extra.items():
            joints[name] = {**(joints.get(name) or {}), **entry}
        cfg["joints"] = joints
    cfg.setdefault("camera_mount", [0.0] * 6)
    cfg.setdefault("home_q", None)
    cfg.setdefault("default_limits", False)
    return cfg


def resolve_config(*, robot: str | None = None, urdf: str | None = None, ee_frame: str | None = None,
                   home_q: str | None = None, camera_mount: str | None = None, limits: str | None = None,
                   lock: str | None = None, camera: str = "d435", task: str = "dsub", scene: str = "normal",
                   initial: str = "large", index: int = 0, planner: str | None = None, detector: str | None = None,
                   duration: float | None = None, seed: int | None = None, overrides: Sequence[str] = ()) -> dict[str, Any]:
    """The full configuration of one run, from command-line style arguments.

    Raises:
        ConfigError: any input problem, named.
    """
    base = load_named("planner", "default")
    cfg: dict[str, Any] = {"robot": resolve_robot(robot, urdf, ee_frame, home_q, camera_mount, limits, lock, base)}
    cfg["camera"] = load_named("cameras", camera)
    cfg["camera"].setdefault("name", Path(camera).stem)
    cfg["task"] = load_named("tasks", task)
    check_keys(cfg["task"], _TASK_KEYS, f"task '{task}'")
    if scene not in SCENES:
        raise ConfigError(f"--scene: unknown scene '{scene}' (known: {', '.join(SCENES)})")
    cfg["scene"] = deep_merge(base["scene"], {"name": scene})
    label, (dx, dy, dphi) = parse_initial(initial, index)
    cfg["initial"] = {"set": label, "index": int(index), "dx_mm": dx, "dy_mm": dy, "dphi_deg": dphi}
    cfg["servo"] = deep_merge(deep_merge(base["servo"], cfg["camera"].get("servo") or {}), cfg["robot"].get("servo") or {})
    cfg["planner"] = deep_merge(base["planner"], {})
    cfg["detector"] = deep_merge(base["detector"], {})
    cfg["sim"] = deep_merge(base["sim"], {})
    cfg["run"] = deep_merge(base["run"], {})
    if planner is not None:
        cfg["planner"]["name"] = planner
    if detector is not None:
        cfg["detector"]["kind"] = detector
    if duration is not None:
        cfg["sim"]["duration"] = float(duration)
    if seed is not None:
        cfg["run"]["seed"] = int(seed)
    cfg = apply_overrides(cfg, overrides)
    if cfg["sim"]["T_R"] is None:  # after the overrides, so --set robot.T_R=... is followed
        cfg["sim"]["T_R"] = cfg["robot"].get("T_R", base["robot_defaults"]["T_R"])
    return cfg


@dataclass
class Built:
    """The objects of one run."""

    robot: RobotModel
    spec: LoopSpec
    cfg: dict[str, Any]
    criteria: "RunCriteria"
    cartesian: CartesianLimits


def run_seed(cfg: Mapping[str, Any]) -> int:
    """The noise seed of a run: from ``run.seed`` and the run's place in the grid (set, index), so
    the runs of a set are independent draws and the same seed reproduces the same run."""
    ini = cfg["initial"]
    set_id = {"small": 1, "large": 2}.get(ini.get("set"), 0)
    seed = integer(cfg["run"].get("seed", 0), "run.seed", minimum=0)
    return int(np.random.SeedSequence([seed, set_id, integer(ini.get("index", 0), "initial.index", minimum=0)]).generate_state(1)[0])


def working_distance(task: Mapping[str, Any], camera_name: str) -> float:
    wd = task.get("working_distance", 0.3)
    if isinstance(wd, Mapping):
        wd = wd.get(camera_name, wd.get("default"))
    return positive(wd, "task.working_distance")


SECTIONS = ("robot", "camera", "task", "scene", "initial", "servo", "planner", "detector", "sim", "run")


@dataclass(frozen=True)
class RunCriteria:
    """How a run is judged (section ``run``): converged = within ``converged_mm`` (mm) and
    ``converged_deg`` (deg) over the last ``settle_window`` seconds."""

    seed: int
    converged_mm: float
    converged_deg: float
    settle_window: float

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any]) -> "RunCriteria":
        check_keys(cfg, {"seed", "converged_mm", "converged_deg", "settle_window"}, "run")
        return cls(integer(cfg.get("seed", 0), "run.seed"), positive(cfg.get("converged_mm", 0.5), "run.converged_mm"),
                   positive(cfg.get("converged_deg", 0.5), "run.converged_deg"),
                   positive(cfg.get("settle_window", 1.0), "run.settle_window"))


def build(cfg: dict[str, Any], robot: RobotModel | None = None, render: bool = False) -> Built:
    """Construct robot, camera, scene, detector, planner and loop from a resolved configuration.

    Every value is checked here, before anything runs: a bad one is a :class:`ConfigError`
    naming its dotted key.
    """
    for section in SECTIONS:
        mapping(cfg.get(section), section)
    criteria = RunCriteria.from_config(cfg["run"])
    robot = robot or RobotModel.from_config(cfg["robot"])
    camera = Camera.from_config(cfg["camera"], "camera")
    task = cfg["task"]
    size = numbers(task.get("object_size"), "task.object_size", 2)
    size = (positive(size[0], "task.object_size[0]"), positive(size[1], "task.object_size[1]"))
    target_px = np.array(numbers(task["target_px"], "task.target_px", 2) if task.get("target_px") is not None
                         else [camera.width / 2, camera.height / 2])
    phi_target = number(task.get("phi_target", 0.0), "task.phi_target")
    period = positive(task.get("symmetry_period", np.pi), "task.symmetry_period")
    ini = cfg["initial"]
    check_keys(ini, {"set", "index", "dx_mm", "dy_mm", "dphi_deg"}, "initial")
    dx, dy, dphi = (number(ini.get(k), f"initial.{k}") for k in ("dx_mm", "dy_mm", "dphi_deg"))
    home = robot.camera_pose(robot.home_q)
    scene = Scene.place(home, camera, working_distance(task, camera.name), target_px, phi_target,
                        (dx / 1000.0, dy / 1000.0, np.deg2rad(dphi)), size, period)
    if scene.truth_obb(home, camera) is None:
        raise ConfigError(f"initial error {dx:.1f},{dy:.1f} mm puts the object outside the {camera.name} image")
    sim = cfg["sim"]
    check_keys(sim, {"duration", "T_R", "lag_tau", "dead_ticks"}, "sim")
    T_R = positive(sim["T_R"], "sim.T_R")
    if T_R >= camera.T_D:
        raise ConfigError(f"sim.T_R {T_R} s must be shorter than the camera's frame period {camera.T_D:.4f} s (T_R << T_D)")
    tracking = Tracking(positive(sim.get("lag_tau", 0.0), "sim.lag_tau", allow_zero=True),
                        integer(sim.get("dead_ticks", 0), "sim.dead_ticks", minimum=0))
    det = cfg["detector"]
    check_keys(det, {"kind", "latency", "weights", *DETECTOR_KINDS}, "detector")
    kind = str(det["kind"])
    if kind not in DETECTOR_KINDS:
        raise ConfigError(f"--detector: unknown detector '{kind}' (known: {', '.join(DETECTOR_KINDS)})")
    detector = load_detector(kind, task=task.get("name"), weights=det.get("weights"), seed=run_seed(cfg),
                             **mapping(det.get(kind) or {}, f"detector.{kind}"))
    renderer = scene_renderer(cfg, scene, camera, home) if (kind != "oracle" or render) else None
    cart = cartesian_limits_from_config(cfg["robot"].get("cartesian"))
    planner = make_planner(str(cfg["planner"].get("name", "joint")), robot, cart, T_R, camera.T_D, cfg["planner"],
                           camera=camera, depth=working_distance(task, camera.name), target_px=target_px,
                           phi_target=phi_target, period=period)
    spec = LoopSpec(robot, camera, scene, planner, ServoFrontEnd(ServoParams.from_config(cfg["servo"])), detector, T_R,
                    positive(det.get("latency", 0.0), "detector.latency", allow_zero=True),
                    positive(sim["duration"], "sim.duration"), target_px, phi_target, tracking, renderer)
    return Built(robot, spec, cfg, criteria, cart)


def scene_renderer(cfg: Mapping[str, Any], scene: Scene, camera: Camera, home) -> Renderer:
    """The run's rendered scene: its look and (clutter) distractors drawn from the run's seed."""
    sc = cfg["scene"]
    check_keys(sc, {"name", "distractors", "exposure"}, "scene")
    if sc.get("name") not in SCENES:
        raise ConfigError(f"scene.name: unknown scene '{sc.get('name')}' (known: {', '.join(SCENES)})")
    model = str(cfg["task"].get("name"))
    try:
        sprite(model)
    except KeyError:
        raise ConfigError(f"task '{model}': no drawn model of that name to render (known: {', '.join(TARGETS)})") from None
    rng = np.random.default_rng([run_seed(cfg), 7])
    exposure = cfg["camera"].get("exposure", sc.get("exposure", 0.004))
    look = Appearance.random(rng, exposure=positive(exposure, "camera.exposure", allow_zero=True))
    items = []
    if sc["name"] == "clutter":
        items = layout(scene, camera, home, model, rng, n=integer(sc.get("distractors", 5), "scene.distractors", minimum=1))
    return Renderer(scene, model, items, look, seed=int(rng.integers(1 << 30)))


def min_time_rest_to_rest(distance: float, v_max: float, a_max: float, j_max: float) -> float:
    """Jerk-limited minimum time (s) to move ``distance`` from rest to rest (Ruckig, position interface)."""
    if distance <= 0:
        return 0.0
    inp = InputParameter(1)
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [0.0], [0.0]
    inp.target_position, inp.target_velocity, inp.target_acceleration = [distance], [0.0], [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v_max], [a_max], [j_max]
    traj = Trajectory(1)
    if Ruckig(1).calculate(inp, traj) not in (Result.Working, Result.Finished):  # pragma: no cover
        return float("nan")
    return float(traj.duration)


def first_time(t: np.ndarray, mask: np.ndarray) -> float | None:
    idx = np.flatnonzero(mask)
    return float(t[idx[0]]) if idx.size else None


def summarize(built: Built, res: LoopResult) -> dict[str, Any]:
    """The results part of run.json (DESIGN §7)."""
    cfg, robot, spec = built.cfg, built.robot, built.spec
    lim = robot.limits
    cart = built.cartesian
    ratios: LimitRatios = limit_ratios(res.qd_cmd, spec.T_R, lim.velocity, lim.acceleration, lim.jerk, res.q, lim.lower, lim.upper)
    err = res.err
    final = err[-1]
    crit = built.criteria
    window = res.t >= res.t[-1] - crit.settle_window
    pos_mm = np.hypot(err[window, 0], err[window, 1]) * 1e3
    converged = bool(np.all(pos_mm <= crit.converged_mm) and np.all(np.abs(np.rad2deg(err[window, 2])) <= crit.converged_deg))
    ini = cfg["initial"]
    dist = math.hypot(ini["dx_mm"], ini["dy_mm"]) / 1000.0
    lead = spec.camera.T_D + spec.latency
    secs = res.detector_seconds
    return {
        "final_error": {"dx_mm": float(final[0] * 1e3), "dy_mm": float(final[1] * 1e3),
                        "dphi_deg": float(np.rad2deg(final[2])), "px": float(final[3])},
        "t_r": first_time(res.t, err[:, 3] <= 1.0),
        "t_phi": first_time(res.t, np.abs(err[:, 2]) <= np.deg2rad(1.0)),
        "t_bound": lead + min_time_rest_to_rest(dist, cart.v_max, cart.a_max, cart.j_max),
        "t_bound_phi": lead + min_time_rest_to_rest(abs(math.radians(ini["dphi_deg"])), cart.w_max, cart.alpha_max, cart.zeta_max),
        "converged": converged,
        "limit_ratios": ratios.as_dict(),
        "limit_ratios_per_joint": {"velocity": ratios.velocity_per_joint.tolist(),
                                   "acceleration": ratios.acceleration_per_joint.tolist(),
                                   "jerk": ratios.jerk_per_joint.tolist()},
        "position_limit_ok": ratios.position_ok,
        "twist_limit_ratios": twist_limit_ratios(res.twist_cmd, spec.T_R, cart),
        "events": res.events.events,
        "event_counts": res.events.counts,
        "replans": res.replans,
        "detector_timing": {"latency_s": spec.latency, "measured_median_s": float(np.median(secs)) if secs.size else None,
                            "frames": int(secs.size),
                            "detections": int(np.sum(np.isfinite(res.det_obb[:, 0]))) if res.det_obb.size else 0},
        "robot_info": robot.describe(),
        "ravs_joint_version": __version__,
    }


def write_outputs(out: Path, built: Built, res: LoopResult, summary: dict[str, Any]) -> None:
    """``out/run.json`` and ``out/trajectory.npz`` (DESIGN §7)."""
    out.mkdir(parents=True, exist_ok=True)
    doc = {**built.cfg, **summary}
    (out / "run.json").write_text(json.dumps(doc, indent=2, default=_json_default) + "\n")
    lim = built.robot.limits
    np.savez_compressed(
        out / "trajectory.npz", t=res.t, q=res.q, qd_cmd=res.qd_cmd, joint_names=np.array(lim.names, dtype=str),
        qd_max=lim.velocity, qdd_max=lim.acceleration, qddd_max=lim.jerk, q_lo=lim.lower, q_hi=lim.upper,
        T_R=np.array(built.spec.T_R), err=res.err, det_t=res.det_t, det_obb=res.det_obb, twist_cmd=res.twist_cmd)


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    raise TypeError(f"not JSON serializable: {type(obj).__name__}")


def run_servo(cfg: dict[str, Any], out: Path | None = None, robot: RobotModel | None = None,
              video: Path | None = None) -> tuple[dict[str, Any], LoopResult]:
    """Build, simulate and summarize one run; write its files if ``out`` is given, and with
    ``video`` an MP4 of the camera view (rendered even for the oracle detector)."""
    built = build(cfg, robot, render=video is not None)
    if out is not None:  # a folder that cannot be written is bad input, found before the run
        try:
            Path(out).mkdir(parents=True, exist_ok=True)
            (Path(out) / ".write-test").touch()
            (Path(out) / ".write-test").unlink()
        except OSError as exc:
            raise ConfigError(f"--out {out}: cannot write there ({exc.strerror or exc})") from None
    writer = None
    if video is not None:
        spec = built.spec
        writer = ServoVideo(video, 1.0 / spec.camera.T_D, spec.target_px, spec.phi_target, spec.scene.period)
        built.spec = replace(spec, frame_sink=writer.frame)
    try:
        res = simulate(built.spec)
    finally:
        if writer is not None:
            writer.close()
    summary = summarize(built, res)
    if out is not None:
        write_outputs(Path(out), built, res, summary)
    return summary, res
