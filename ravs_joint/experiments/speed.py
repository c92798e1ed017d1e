"""``bench speed``: the servo's speed sweep, v_max × robots × planners × initial errors.

Every Cartesian limit of the camera follows the linear speed ``v`` (m/s), :func:`scaled_limits`:
``v_max = v``, ``a_max = 10 v``, ``j_max = 200 v``, ``w_max = min(3, 10 v)``,
``alpha_max = min(30, 100 v)``, ``zeta_max = min(600, 2000 v)``, each capped where the robot's
joint limits make more impossible (:func:`joint_caps`): at the home configuration, for a unit
camera twist along the camera's x, along its y and about its optical axis, the joint velocities
``J⁺ V`` through the damped pseudo-inverse of the camera Jacobian (the planners' own, with the
run's ``planner.diffik`` values) give the largest speed ``s`` with ``max_i |s (J⁺ V)_i| / q̇_max,i = 1``;
likewise the largest acceleration and jerk with the joint acceleration and jerk limits. The
linear caps are the smaller of x and y, rounded down to 4 significant digits.

The planners ``joint`` and ``cartesian`` also run with ``servo.U_r = auto`` and
``servo.U_φ = auto`` (the vicinities the loop rate allows: the paper's fixed 30 px oscillate at
these speeds). Detector: the oracle. The grid runs through :func:`~.bench.run_jobs` (parallel,
resumable); a run's folder encodes ``v`` in its system, ``runs/ur5e_v0.30/dsub/normal/large_07/joint``.

``results.csv`` has :data:`COLUMNS`: the bench's own columns, then ``v_max`` (the sweep's v, m/s),
``v_max_used`` (the run's effective v_max after the cap and any ``--set``) and the camera's own
limit ratios ``twist_v … twist_zeta`` (run.json's ``twist_limit_ratios``). The same seed gives
the same file.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from ..errors import ConfigError
from ..initial import SETS
from . import bench
from .bench import Job, check_planners, read_results, run_jobs, with_faults

#: The sweep's linear speeds (m/s), robots (config -> camera), planners, runs of each set, run length (s).
DEFAULT_V = (0.05, 0.1, 0.2, 0.3, 0.5)
DEFAULT_ROBOTS = {"ur5e": "d435", "lrmate200id7l": "aca2040", "panda": "d435", "xarm7": "d435"}
DEFAULT_PLANNERS = ("joint", "cartesian", "ibvs", "joint-position")
DEFAULT_INDICES = (2, 7)
DEFAULT_DURATION = 8.0
#: Planners that follow the paper's vicinities, set to ``auto`` for the sweep.
AUTO_VICINITY = ("joint", "cartesian")
TASK, SCENE, DETECTOR = "dsub", "normal", "oracle"

LIMIT_KEYS = ("v_max", "a_max", "j_max", "w_max", "alpha_max", "zeta_max")
TWIST_KEYS = ("v", "a", "j", "w", "alpha", "zeta")
COLUMNS = bench.COLUMNS + ("v_max", "v_max_used") + tuple(f"twist_{k}" for k in TWIST_KEYS)
_EXTRA_FLOATS = set(COLUMNS) - set(bench.COLUMNS)


@dataclass(frozen=True)
class Caps:
    """The largest camera speeds and rates a robot's joint limits allow at home.

    ``v, a, j``: linear speed (m/s), acceleration (m/s²), jerk (m/s³) along the camera's
    ``(x, y)``; ``w, alpha, zeta``: yaw rate (rad/s), its acceleration (rad/s²) and jerk (rad/s³)
    about the optical axis.
    """

    v: tuple[float, float]
    a: tuple[float, float]
    j: tuple[float, float]
    w: float
    alpha: float
    zeta: float

    def limits(self) -> dict[str, float]:
        """The cap of each Cartesian limit (:data:`LIMIT_KEYS`): the linear ones the smaller of x and y."""
        return {"v_max": min(self.v), "a_max": min(self.a), "j_max": min(self.j),
                "w_max": self.w, "alpha_max": self.alpha, "zeta_max": self.zeta}

    def as_dict(self) -> dict[str, Any]:
        return {"v": list(self.v), "a": list(self.a), "j": list(self.j), "w": self.w, "alpha": self.alpha,
                "zeta": self.zeta}


def _clean(x: float) -> float:
    """``x`` at 12 significant digits (``10 * 0.3`` is 3.0, not 3.0000000000000004)."""
    return float(f"{x:.12g}")


def _floor_sig(x: float, digits: int = 4) -> float:
    """``x`` > 0 rounded down to ``digits`` significant digits (a cap never rounds up)."""
    if not math.isfinite(x):
        return x
    step = 10.0 ** (math.floor(math.log10(x)) - digits + 1)
    return _clean(math.floor(x / step * (1 + 1e-12)) * step)


def scaled_limits(v: float, caps: Mapping[str, float] | None = None) -> dict[str, float]:
    """The camera's Cartesian limits (:data:`LIMIT_KEYS`) for the linear speed ``v`` (m/s), each
    at most its cap in ``caps`` (:meth:`Caps.limits`) when given."""
    if not v > 0:
        raise ConfigError(f"--v: speeds must be positive, got {v}")
    out = {"v_max": v, "a_max": 10 * v, "j_max": 200 * v, "w_max": min(3.0, 10 * v),
           "alpha_max": min(30.0, 100 * v), "zeta_max": min(600.0, 2000 * v)}
    return {k: _clean(min(x, caps[k]) if caps else x) for k, x in out.items()}


def joint_caps(robot: Any, epsilon: float, lambda_max: float, weights: Sequence[float] | None = None) -> Caps:
    """:class:`Caps` of a :class:`~ravs_joint.robot.RobotModel` at its home configuration, through
    the damped pseudo-inverse (``epsilon``, ``lambda_max``, row ``weights``) of its camera Jacobian."""
    from ..planning.diffik import damped_pinv
    J = robot.camera_jacobian(robot.home_q)
    pinv = damped_pinv(J, epsilon, lambda_max, None if weights is None else np.asarray(weights, dtype=float)).pinv
    lim = robot.limits

    def largest(row: int, limit: np.ndarray) -> float:
        use = np.abs(pinv[:, row]) / np.asarray(limit, dtype=float)   # per joint, per unit of the twist
        worst = float(np.max(use))
        return _floor_sig(1.0 / worst) if worst > 0 else math.inf

    per_axis = {name: tuple(largest(row, limit) for row in (0, 1))
                for name, limit in (("v", lim.velocity), ("a", lim.acceleration), ("j", lim.jerk))}
    return Caps(per_axis["v"], per_axis["a"], per_axis["j"], largest(5, lim.velocity), largest(5, lim.acceleration),
                largest(5, lim.jerk))


def robot_caps(robot: str, camera: str, overrides: Sequence[str] = ()) -> Caps:
    """:class:`Caps` of a robot config as the sweep's runs resolve it (``overrides`` included: a
    ``--set`` of a joint limit or of ``planner.diffik`` changes the caps)."""
    from ..robot import RobotModel
    from ..sim.resolve import resolve_config
    cfg = resolve_config(robot=robot, camera=camera, task=TASK, detector=DETECTOR, overrides=overrides)
    diffik = cfg["planner"]["diffik"]
    return joint_caps(RobotModel.from_config(cfg["robot"]), float(diffik["epsilon"]), float(diffik["lambda_max"]),
                      diffik.get("weights"))


def v_tag(v: float) -> str:
    """``v`` (m/s) in a folder name: ``0.30``, or every digit it needs (``0.025``)."""
    two = f"{v:.2f}"
    return two if float(two) == v else f"{v:g}"


def speed_overrides(v: float, planner: str, caps: Mapping[str, float] | None) -> tuple[str, ...]:
    """The ``KEY=VALUE`` strings of a sweep's run: the scaled, capped Cartesian limits, and the
    ``auto`` vicinities for :data:`AUTO_VICINITY`."""
    sets = tuple(f"robot.cartesian.{k}={x!r}" for k, x in scaled_limits(v, caps).items())
    return sets + (("servo.U_r=auto", "servo.U_phi=auto") if planner in AUTO_VICINITY else ())


def check_speeds(speeds: Iterable[float]) -> list[float]:
    """The sweep's speeds, positive and distinct (ConfigError otherwise)."""
    out = [float(v) for v in speeds]
    if not out or any(not (math.isfinite(v) and v > 0) for v in out):
        raise ConfigError(f"--v: expected positive speeds in m/s, got {', '.join(map(str, out)) or '(none)'}")
    if len({v_tag(v) for v in out}) < len(out):
        raise ConfigError(f"--v: a speed is given twice: {', '.join(map(str, out))}")
    return out


def speed_jobs(speeds: Sequence[float], robots: Mapping[str, str], planners: Sequence[str],
               caps: Mapping[str, Caps], indices: Sequence[int] = DEFAULT_INDICES, duration: float | None = DEFAULT_DURATION,
               overrides: Sequence[str] = (), seed: int = 0) -> list[tuple[float, Job]]:
    """``(v, job)`` of the sweep in its order: robot, v, initial set, run, planner. ``robots``:
    config name -> camera; ``caps``: :func:`robot_caps` per robot; ``overrides`` come after the sweep's own."""
    planners = check_planners(list(planners))
    out = []
    for robot, camera in robots.items():
        for v in check_speeds(speeds):
            for ini in SETS:
                for i in indices:
                    for planner in planners:
                        sets = speed_overrides(v, planner, caps[robot].limits()) + tuple(overrides)
                        out.append((v, Job(f"{robot}_v{v_tag(v)}", robot, camera, TASK, SCENE, ini, int(i), planner,
                                           DETECTOR, sets, seed, duration)))
    return out


def robot_cameras(names: Sequence[str] | None) -> dict[str, str]:
    """``ROBOT`` or ``ROBOT:CAMERA`` names to config -> camera (a robot's default camera:
    :data:`DEFAULT_ROBOTS`, else d435); None gives the default robots."""
    if not names:
        return dict(DEFAULT_ROBOTS)
    out = {}
    for name in names:
        robot, _, camera = name.partition(":")
        if not robot:
            raise ConfigError(f"--robots: empty robot name in {','.join(names)!r}")
        out[robot] = camera or DEFAULT_ROBOTS.get(robot, "d435")
    return out


# ----------------------------------------------------------------------------- results.csv
def speed_row(row: Mapping[str, Any], v: float, doc: Mapping[str, Any]) -> dict[str, Any]:
    """A results.csv row of the sweep: the bench's ``row``, ``v`` and the run's camera ratios."""
    tw = doc["twist_limit_ratios"]
    return {**row, "v_max": v, "v_max_used": float(doc["robot"]["cartesian"]["v_max"]),
            **{f"twist_{k}": float(tw[k]) for k in TWIST_KEYS}}


def write_speed_results(rows: Iterable[Mapping[str, Any]], path: str | Path) -> Path:
    """Write the sweep's results.csv (:data:`COLUMNS`; an empty cell is None)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with p.open("w", newline="") as f:
        csv.writer(f).writerows([COLUMNS, *([bench._fmt(r.get(c)) for c in COLUMNS] for r in rows)])
    return p


def read_speed_results(path: str | Path) -> list[dict[str, Any]]:
    """The sweep's results.csv back as typed rows (:func:`~.bench.read_results` plus its own columns)."""
    rows = read_results(path)
    for r in rows:
        for k in _EXTRA_FLOATS:
            v = r.get(k)
            r[k] = float(v) if v not in (None, "") else None
    return rows


# ----------------------------------------------------------------------------- the bench
def _tables(speeds: Sequence[float], robots: Mapping[str, str], caps: Mapping[str, Caps]) -> dict[str, Any]:
    """What the report says of the limits: the caps per robot and the limits used per robot and v."""
    return {"caps": {r: caps[r].as_dict() for r in robots},
            "limits": {r: {v: scaled_limits(v, caps[r].limits()) for v in speeds} for r in robots},
            "nominal": {v: scaled_limits(v) for v in speeds}}


def bench_speed(out: str | Path, *, speeds: Sequence[float] = DEFAULT_V, robots: Sequence[str] | None = None,
                planners: Sequence[str] = DEFAULT_PLANNERS, indices: Sequence[int] | None = None, n_jobs: int | None = 2,
                overrides: Sequence[str] = (), seed: int = 0, duration: float | None = DEFAULT_DURATION,
                faults: Sequence[str] = (),
                progress: Callable[[int, int, dict[str, float]], None] | None = None,
                executor: str = "local", address: str | None = None) -> dict[str, Path]:
    """The speed sweep (module docstring); writes ``out/results.csv``, ``out/report.md``,
    ``out/plots/speed_ROBOT.png`` and every run's folder under ``out/runs``. ``robots``:
    ``ROBOT`` or ``ROBOT:CAMERA`` (:func:`robot_cameras`)."""
    from . import plots
    from .speed_report import speed_report
    speeds = check_speeds(speeds)
    cams = robot_cameras(robots)
    idx = list(DEFAULT_INDICES if indices is None else indices)
    caps = {r: robot_caps(r, c, overrides) for r, c in cams.items()}
    pairs = speed_jobs(speeds, cams, planners, caps, idx, duration, overrides, seed)
    pairs = list(zip((v for v, _ in pairs), with_faults([job for _, job in pairs], faults)))
    out = Path(out)
    base_rows = run_jobs([job for _, job in pairs], out, n_jobs, progress, executor, address)
    rows = [speed_row(row, v, json.loads((out / job.rel_dir / "run.json").read_text()))
            for (v, job), row in zip(pairs, base_rows)]
    paths = {"results": write_speed_results(rows, out / "results.csv")}
    figs = plots.speed_plots(rows, out / "plots")
    header = {"command": "bench speed", "robots": ", ".join(f"{r} ({c})" for r, c in cams.items()),
              "planners": ", ".join(dict.fromkeys(job.planner for _, job in pairs)),
              "v [m/s]": ", ".join(v_tag(v) for v in speeds), "initial": f"{', '.join(SETS)}; runs {', '.join(map(str, idx))}",
              "duration [s]": duration, "task / scene / detector": f"{TASK} / {SCENE} / {DETECTOR}", "seed": seed,
              "extra overrides": ", ".join(overrides) or "none", "faults": ", ".join(faults) or "none"}
    (out / "report.md").write_text(speed_report(rows, header, _tables(speeds, cams, caps), figs, out))
    paths["report"] = out / "report.md"
    return paths
