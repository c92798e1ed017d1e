"""Experiment grids run in parallel processes or on a Ray cluster, resumable: ``bench paper`` and ``bench transfer``.

A grid is a list of :class:`Job` s, one closed-loop run each. Every run keeps its folder
``DIR/runs/<system>/<task>/<scene>/<initial>_<index>/<planner>/`` with ``run.json`` and
``trajectory.npz``. A run whose ``run.json`` is there, asked for with the same configuration
(its ``config_digest``), is not run again, so an interrupted bench continues where it stopped. The runs
are written to a ``.part`` folder first and renamed when complete.

``DIR/results.csv`` has one row per run (:data:`COLUMNS`), in the grid's order, with no wall-clock
figure in it: the same seed gives the same file. New columns are appended at the end (``t_settle``
last), and :func:`read_results` reads a file without them, giving None.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import replace
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

from ..config import available, load_named
from ..errors import ConfigError
from ..initial import RUNS_PER_SET, SETS
from .executors import EXECUTORS, LocalExecutor, RayExecutor, make_executor  # noqa: F401 - the bench's API
from .jobs import Job, finished, row_from_run, run_job  # noqa: F401 - the bench's API

COLUMNS = ("system", "robot", "camera", "task", "scene", "initial", "index", "planner", "detector",
           "dx_mm", "dy_mm", "dphi_deg", "px", "t_r", "t_phi", "converged", "ratio_v", "ratio_a", "ratio_j",
           "position_ok", "t_bound", "t_bound_phi", "dx0_mm", "dy0_mm", "dphi0_deg", "run_dir", "t_settle")
_FLOATS = {"dx_mm", "dy_mm", "dphi_deg", "px", "t_r", "t_phi", "ratio_v", "ratio_a", "ratio_j", "t_bound",
           "t_bound_phi", "dx0_mm", "dy0_mm", "dphi0_deg", "t_settle"}
_BOOLS = {"converged", "position_ok"}


def load_bench_config(name_or_path: str = "paper") -> dict[str, Any]:
    """A bench configuration (``configs/experiments/NAME.yaml`` or a YAML path), checked."""
    cfg = load_named("experiments", name_or_path)
    for key in ("systems", "tasks", "scenes", "initial", "planners", "detector"):
        if key not in cfg:
            raise ConfigError(f"bench config {name_or_path}: missing '{key}'")
    for name, sys_cfg in cfg["systems"].items():
        for key in ("robot", "camera"):
            if key not in (sys_cfg or {}):
                raise ConfigError(f"bench config {name_or_path}: systems.{name}.{key} missing")
    return cfg


def _set_strings(values: Mapping[str, Any] | None) -> tuple[str, ...]:
    return tuple(f"{k}={json.dumps(v)}" for k, v in (values or {}).items())


def with_faults(jobs: Sequence[Job], faults: Sequence[str]) -> list[Job]:
    """``jobs`` with the ``--fault`` specs ``faults`` injected into each (checked first: ConfigError
    on a bad spec)."""
    from ..sim.faults import parse_faults
    parse_faults(list(faults))
    return [replace(j, faults=tuple(faults)) for j in jobs] if faults else list(jobs)


def check_planners(planners: Sequence[str]) -> list[str]:
    """``planners`` checked against the known ones (ConfigError naming the unknown)."""
    from ..planning import PLANNERS
    bad = [p for p in planners if p not in PLANNERS]
    if bad or not planners:
        raise ConfigError(f"--planners: unknown planner {', '.join(bad) or '(none given)'} (known: {', '.join(PLANNERS)})")
    return list(planners)


def paper_jobs(cfg: Mapping[str, Any], planners: Sequence[str] | None = None, quick: bool = False,
               overrides: Sequence[str] = (), seed: int | None = None, indices: Sequence[int] | None = None,
               duration: float | None = None) -> list[Job]:
    """The paper's grid (its §IV): systems × tasks × scenes × initial sets × runs, per planner.

    Args:
        cfg: a bench configuration (:func:`load_bench_config`).
        quick: one run per cell, index 8 of each set (the large set's 15°, the run of the paper's
            profile figure), instead of all 11.
        overrides: ``KEY=VALUE`` applied after the configuration's own per-system values.
        indices: the runs of each set (default all 11, or ``[8]`` when quick).
    """
    planners = check_planners(list(planners or cfg["planners"]))
    idx = list(indices) if indices is not None else ([8] if quick else list(range(int(cfg.get("runs_per_set", RUNS_PER_SET)))))
    seed = int(cfg.get("seed", 0) if seed is None else seed)
    jobs = []
    for system, sc in cfg["systems"].items():
        sets = _set_strings(sc.get("set")) + tuple(overrides)
        for task in cfg["tasks"]:
            for scene in cfg["scenes"]:
                for ini in cfg["initial"]:
                    if ini not in SETS:
                        raise ConfigError(f"bench config: unknown initial set '{ini}' (known: {', '.join(SETS)})")
                    for i in idx:
                        for planner in planners:
                            jobs.append(Job(system, sc["robot"], sc["camera"], task, scene, ini, int(i), planner,
                                            str(cfg["detector"]), sets, seed, duration))
    return jobs


def transfer_jobs(robots: Sequence[str] | None = None, planners: Sequence[str] = ("joint", "cartesian"),
                  camera: str = "d435", task: str = "dsub", scene: str = "normal", detector: str = "cnn",
                  indices: Sequence[int] | None = None, overrides: Sequence[str] = (), seed: int = 0,
                  duration: float | None = None) -> list[Job]:
    """The same task and weights on every robot config (default: all packaged ones), both sets."""
    robots = list(robots or available("robots"))
    planners = check_planners(list(planners))
    idx = list(indices) if indices is not None else list(range(RUNS_PER_SET))
    return [Job(robot, robot, camera, task, scene, ini, int(i), planner, detector, tuple(overrides), seed, duration)
            for robot in robots for ini in SETS for i in idx for planner in planners]


# ----------------------------------------------------------------------------- running
def run_jobs(jobs: Sequence[Job], root: str | Path, n_jobs: int | None = 2,
             progress: Callable[[int, int, dict[str, float]], None] | None = None,
             executor: str = "local", address: str | None = None) -> list[dict[str, Any]]:
    """Run ``jobs`` and return their results.csv rows in the jobs' order.

    Finished runs are reused (see :func:`finished`). Every configuration is resolved before any
    run starts, so bad input fails at once. ``executor``: ``local`` runs them in ``n_jobs``
    processes (1: in this process); ``ray`` runs each as a Ray task (:class:`RayExecutor`, with
    ``address`` and ``n_jobs``). The executor only runs jobs: which are done, their order, the rows
    and the progress are decided here, the same for both.
    """
    root = Path(root)
    cfgs = [job.config() for job in jobs]
    rows: list[dict[str, Any] | None] = [None] * len(jobs)
    todo = []
    for k, (job, cfg) in enumerate(zip(jobs, cfgs)):
        doc = finished(job, root, cfg)
        if doc is not None:
            rows[k] = row_from_run(job, doc)
        else:
            todo.append(k)
    done = len(jobs) - len(todo)
    stats = {"reused": float(done)}
    if progress:
        progress(done, len(jobs), stats)
    # the slowest runs (large images at 30 fps) first, so the last minutes are not one long run
    todo.sort(key=lambda k: jobs[k].camera != "aca2040")
    with make_executor(executor, n_jobs, address) as ex:
        for k, row in ex.run([(k, jobs[k]) for k in todo], root):
            rows[k] = row
            done += 1
            if progress:
                progress(done, len(jobs), stats)
    return [r for r in rows if r is not None]


# ----------------------------------------------------------------------------- results.csv
def _fmt(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else str(v)
    return str(v)


def write_results(rows: Iterable[Mapping[str, Any]], path: str | Path) -> Path:
    """Write results.csv (:data:`COLUMNS`; empty cell = not reached / None)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with p.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for r in rows:
            w.writerow([_fmt(r.get(c)) for c in COLUMNS])
    return p


def read_results(path: str | Path) -> list[dict[str, Any]]:
    """results.csv back as typed rows (floats, ints, bools, None); a column of :data:`COLUMNS` the
    file lacks (an older file: no ``t_settle``) is None in every row."""
    out = []
    with Path(path).open(newline="") as f:
        for r in csv.DictReader(f):
            row: dict[str, Any] = {}
            for k, v in r.items():
                if k in _FLOATS:
                    row[k] = float(v) if v != "" else None
                elif k in _BOOLS:
                    row[k] = v == "true"
                elif k == "index":
                    row[k] = int(v)
                else:
                    row[k] = v
            for k in COLUMNS:
                row.setdefault(k, None)
            out.append(row)
    return out


# ----------------------------------------------------------------------------- the two benches
def _finish(rows: list[dict[str, Any]], out: Path, header: dict[str, Any], kind: str) -> dict[str, Path]:
    """results.csv, the plots and report.md of a finished grid; returns their paths."""
    from . import plots
    from .report import paper_report, transfer_report
    paths = {"results": write_results(rows, out / "results.csv")}
    if kind == "paper":
        figs = plots.all_plots(rows, out, out / "plots")
        text = paper_report(rows, header, figs, out)
    else:
        figs = {"transfer": plots.transfer_summary(rows, out / "plots")}
        text = transfer_report(rows, header, figs, out)
    (out / "report.md").write_text(text)
    paths["report"] = out / "report.md"
    return paths


def bench_paper(out: str | Path, *, config: str = "paper", planners: Sequence[str] | None = None, quick: bool = False,
                n_jobs: int | None = 2, overrides: Sequence[str] = (), seed: int | None = None,
                indices: Sequence[int] | None = None, duration: float | None = None, faults: Sequence[str] = (),
                progress: Callable[[int, int, dict[str, float]], None] | None = None,
                executor: str = "local", address: str | None = None) -> dict[str, Path]:
    """The paper's grid for each planner with the reproduction configuration; writes
    ``out/results.csv``, ``out/report.md``, ``out/plots/*.png`` and every run's folder."""
    cfg = load_bench_config(config)
    jobs = with_faults(paper_jobs(cfg, planners, quick, overrides, seed, indices, duration), faults)
    out = Path(out)
    rows = run_jobs(jobs, out, n_jobs, progress, executor, address)
    header = {"command": f"bench paper{' --quick' if quick else ''}", "configuration": config,
              "planners": ", ".join(dict.fromkeys(j.planner for j in jobs)), "detector": cfg["detector"],
              "seed": jobs[0].seed if jobs else None,
              "systems": "; ".join(f"{s['label'] if 'label' in s else k}: {', '.join(_set_strings(s.get('set')))}"
                                   for k, s in cfg["systems"].items()),
              "extra overrides": ", ".join(overrides) or "none", "faults": ", ".join(faults) or "none"}
    return _finish(rows, out, header, "paper")


def bench_transfer(out: str | Path, *, robots: Sequence[str] | None = None, planners: Sequence[str] = ("joint", "cartesian"),
                   camera: str = "d435", task: str = "dsub", scene: str = "normal", detector: str = "cnn",
                   indices: Sequence[int] | None = None, n_jobs: int | None = 2, overrides: Sequence[str] = (), seed: int = 0,
                   duration: float | None = None, faults: Sequence[str] = (),
                   progress: Callable[[int, int, dict[str, float]], None] | None = None,
                executor: str = "local", address: str | None = None) -> dict[str, Path]:
    """``task`` with the same detector weights on every robot, both initial sets, each planner."""
    jobs = with_faults(transfer_jobs(robots, planners, camera, task, scene, detector, indices, overrides, seed, duration), faults)
    out = Path(out)
    rows = run_jobs(jobs, out, n_jobs, progress, executor, address)
    header = {"command": "bench transfer", "task": task, "camera": camera, "scene": scene, "detector": detector,
              "robots": ", ".join(dict.fromkeys(j.robot for j in jobs)), "planners": ", ".join(planners),
              "runs per set": len(indices) if indices is not None else RUNS_PER_SET, "seed": seed,
              "overrides": ", ".join(overrides) or "none (each robot's own limits)", "faults": ", ".join(faults) or "none"}
    return _finish(rows, out, header, "transfer")
