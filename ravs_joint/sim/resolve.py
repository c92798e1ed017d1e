"""From command-line style arguments to the resolved configuration of one run.

The resolved configuration is one nested mapping with the sections ``robot``, ``camera``,
``task``, ``scene``, ``initial``, ``servo``, ``planner``, ``detector``, ``sim``, ``run`` (and ``faults``,
the list of ``--fault`` specs, when any is given: fault-free runs keep their digests): the packaged
defaults (``configs/planner/default.yaml``), the named robot, camera and task files, the
arguments, then the ``--set KEY=VALUE`` overrides by dotted key. It is printed whole at the top of
run.json; :class:`~ravs_joint.sim.spec.RunSpec` checks it.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping, Sequence

from ..config import apply_overrides, boolean, check_keys, deep_merge, file_kind, load_named, load_yaml
from ..errors import ConfigError
from ..initial import parse_initial
from ..servo.task import TASK_KEYS
from .faults import parse_faults
from .mujoco.model import Physics
from .spec import SCENES

_ROBOT_KEYS = {"name", "description", "urdf", "mjcf", "ee_frame", "lock", "camera_mount", "home_q", "T_R", "joints",
               "limits_source", "cartesian", "servo", "default_limits", "gravity"}
_LIMITS_KEYS = ("joints", "default_limits")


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


def parse_lock(text: str) -> dict[str, float | None]:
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
                  lock: str | None = None, defaults: Mapping[str, Any] | None = None,
                  default_limits: bool = False, mjcf: str | None = None) -> dict[str, Any]:
    """The ``robot`` section from ``--robot NAME`` or ``--urdf PATH`` / ``--mjcf PATH`` with
    ``--ee-frame FRAME ...`` (an MJCF is written under the key ``mjcf:``).

    ``defaults``' ``robot_defaults`` (controller period, Cartesian limits) fill in what the robot
    config does not say, a ``--robot`` YAML as a ``--urdf``. ``default_limits`` is
    ``--default-limits``: it opts into the documented acceleration and jerk defaults, as
    ``default_limits: true`` in the robot config or in the ``--limits`` file does (the limits
    file's value, when it gives one, wins over the robot config's; the flag over both).
    """
    defaults = defaults or {}
    if sum(v is not None for v in (robot, urdf, mjcf)) != 1:
        raise ConfigError("give one of --robot NAME, --urdf PATH or --mjcf PATH (with --ee-frame)")
    if robot is not None:
        cfg = load_named("robots", robot)
        cfg.setdefault("name", Path(robot).stem)
    else:
        key, source = ("urdf", urdf) if urdf is not None else ("mjcf", str(mjcf))
        if not ee_frame:
            raise ConfigError(f"--{key} needs --ee-frame FRAME")
        cfg = {"name": Path(source).stem,
               key: str(Path(source).expanduser().resolve()) if file_kind(source, f"--{key}") else source,
               "lock": {}, "joints": {}}
    check_keys(cfg, _ROBOT_KEYS, f"robot config '{cfg.get('name')}'")
    cfg = deep_merge(defaults.get("robot_defaults", {}), cfg)
    if ee_frame:
        cfg["ee_frame"] = ee_frame
    if home_q:
        cfg["home_q"] = _floats(home_q, None, "--home-q")
    if camera_mount:
        cfg["camera_mount"] = _floats(camera_mount, 6, "--camera-mount")
    if lock:
        cfg["lock"] = {**(cfg.get("lock") or {}), **parse_lock(lock)}
    if limits:
        _merge_limits_file(cfg, limits)
    cfg.setdefault("camera_mount", [0.0] * 6)
    cfg.setdefault("home_q", None)
    cfg.setdefault("default_limits", False)
    if default_limits:
        cfg["default_limits"] = True
    return cfg


def _merge_limits_file(cfg: dict[str, Any], limits: str) -> None:
    """Merge the ``--limits`` file (``joints``, ``default_limits``) into the robot section ``cfg``."""
    doc = load_yaml(limits, what="limits file")
    check_keys(doc, _LIMITS_KEYS, f"limits file {limits}")
    extra = doc.get("joints", {} if "default_limits" in doc else None)
    if not isinstance(extra, dict) or not all(isinstance(v, dict) for v in extra.values()):
        raise ConfigError(f"limits file {limits}: expected 'joints: {{NAME: {{velocity, acceleration, jerk}}}}'")
    joints = dict(cfg.get("joints") or {})
    for name, entry in extra.items():
        joints[name] = {**(joints.get(name) or {}), **entry}
    cfg["joints"] = joints
    if "default_limits" in doc:
        cfg["default_limits"] = boolean(doc["default_limits"], f"limits file {limits}: default_limits")


def resolve_config(*, robot: str | None = None, urdf: str | None = None, ee_frame: str | None = None,
                   home_q: str | None = None, camera_mount: str | None = None, limits: str | None = None,
                   lock: str | None = None, camera: str = "d435", task: str = "dsub", scene: str = "normal",
                   initial: str = "large", index: int = 0, planner: str | None = None, detector: str | None = None,
                   duration: float | None = None, seed: int | None = None, overrides: Sequence[str] = (),
                   faults: Sequence[str] | None = None, default_limits: bool = False,
                   mjcf: str | None = None, world: str | None = None) -> dict[str, Any]:
    """The full configuration of one run, from command-line style arguments (``faults``: the
    ``--fault`` specs, :mod:`.faults`).

    Raises:
        ConfigError: any input problem, named.
    """
    base = load_named("planner", "default")
    cfg: dict[str, Any] = {"robot": resolve_robot(robot, urdf, ee_frame, home_q, camera_mount, limits, lock, base,
                                                         default_limits, mjcf)}
    cfg["camera"] = load_named("cameras", camera)
    cfg["camera"].setdefault("name", Path(camera).stem)
    cfg["task"] = load_named("tasks", task)
    cfg["task"].setdefault("name", Path(task).stem)
    check_keys(cfg["task"], TASK_KEYS, f"task '{task}'")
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
    if world not in (None, "kinematic") or any(str(o).startswith(("sim.world=", "sim.mujoco.")) for o in overrides):
        # the world's keys appear only when a world is chosen: the default runs keep their digests
        cfg["sim"]["world"] = world or "kinematic"
        cfg["sim"]["mujoco"] = Physics().as_config()
    if seed is not None:
        cfg["run"]["seed"] = int(seed)
    if faults:
        cfg["faults"] = [str(f) for f in faults]
        parse_faults(cfg["faults"])          # a bad spec is refused with the other arguments
    cfg = apply_overrides(cfg, overrides)
    if cfg["sim"]["T_R"] is None:  # after the overrides, so --set robot.T_R=... is followed
        cfg["sim"]["T_R"] = cfg["robot"].get("T_R", base["robot_defaults"]["T_R"])
    return cfg
