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
import os
import shutil
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

from ..config import available, load_named
from ..sim.spec import config_digest
from ..errors import ConfigError
from ..initial import RUNS_PER_SET, SETS

COLUMNS = ("system", "robot", "camera", "task", "scene", "initial", "index", "planner", "detector",
           "dx_mm", "dy_mm", "dphi_deg", "px", "t_r", "t_phi", "converged", "ratio_v", "ratio_a", "ratio_j",
           "position_ok", "t_bound", "t_bound_phi", "dx0_mm", "dy0_mm", "dphi0_deg", "run_dir", "t_settle")
_FLOATS = {"dx_mm", "dy_mm", "dphi_deg", "px", "t_r", "t_phi", "ratio_v", "ratio_a", "ratio_j", "t_bound",
           "t_bound_phi", "dx0_mm", "dy0_mm", "dphi0_deg", "t_settle"}
_BOOLS = {"converged", "position_ok"}


@dataclass(frozen=True)
class Job:
    """One run of a grid: where it sits (``system`` … ``detector``) and how it is configured
    (``overrides`` as ``KEY=VALUE`` strings, applied in order; ``seed``; ``duration`` s or None
    for the configured 20 s; ``faults``: ``--fault`` specs injected, :mod:`ravs_joint.sim.faults`)."""

    system: str
    robot: str
    camera: str
    task: str
    scene: str
    initial: str
    index: int
    planner: str
    detector: str
    overrides: tuple[str, ...] = ()
    seed: int = 0
    duration: float | None = None
    faults: tuple[str, ...] = ()

    @property
    def rel_dir(self) -> str:
        """The run's folder relative to the bench folder."""
        return f"runs/{self.system}/{self.task}/{self.scene}/{self.initial}_{self.index:02d}/{self.planner}"

    def config(self) -> dict[str, Any]:
        """The run's resolved configuration (raises ConfigError on bad input)."""
        from ..sim.run import resolve_config
        return resolve_config(robot=self.robot, camera=self.camera, task=self.task, scene=self.scene,
                              initial=self.initial, index=self.index, planner=self.planner, detector=self.detector,
                              duration=self.duration, seed=self.seed, overrides=self.overrides, faults=list(self.faults) or None)


# ----------------------------------------------------------------------------- grids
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
def row_from_run(job: Job, doc: Mapping[str, Any]) -> dict[str, Any]:
    """The results.csv row of a run from its ``run.json`` document."""
    fe, lr, ini = doc["final_error"], doc["limit_ratios"], doc["initial"]
    return {"system": job.system, "robot": job.robot, "camera": job.camera, "task": job.task, "scene": job.scene,
            "initial": job.initial, "index": job.index, "planner": job.planner, "detector": job.detector,
            "dx_mm": fe["dx_mm"], "dy_mm": fe["dy_mm"], "dphi_deg": fe["dphi_deg"], "px": fe["px"],
            "t_r": doc["t_r"], "t_phi": doc["t_phi"], "converged": bool(doc["converged"]),
            "ratio_v": lr["velocity"], "ratio_a": lr["acceleration"], "ratio_j": lr["jerk"],
            "position_ok": bool(doc["position_limit_ok"]), "t_bound": doc["t_bound"], "t_bound_phi": doc["t_bound_phi"],
            "dx0_mm": ini["dx_mm"], "dy0_mm": ini["dy_mm"], "dphi0_deg": ini["dphi_deg"], "run_dir": job.rel_dir,
            "t_settle": doc["t_settle"]}


def finished(job: Job, root: Path, cfg: Mapping[str, Any] | None = None) -> dict[str, Any] | None:
    """The run's ``run.json`` document if the run is complete with the same configuration and judged
    by the current metrics (it has ``t_settle`` and ``t_bound_parts``), else None."""
    p = root / job.rel_dir / "run.json"
    if not (p.is_file() and (p.parent / "trajectory.npz").is_file()):
        return None
    try:
        doc = json.loads(p.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    if doc.get("config_digest") != config_digest(cfg if cfg is not None else job.config()):
        return None
    if "t_settle" not in doc or "t_bound_parts" not in doc:  # judged by an older t_bound: run it again
        return None
    return doc


def run_job(job: Job, root: str | Path) -> dict[str, Any]:
    """Run one job (its folder is replaced when complete) and return its results.csv row;
    :func:`run_jobs` decides which jobs are finished already."""
    import cv2
    import torch
    from ..sim.run import run_servo
    cv2.setNumThreads(1)
    torch.set_num_threads(1)
    root = Path(root)
    final = root / job.rel_dir
    part = final.with_name(final.name + ".part")
    shutil.rmtree(part, ignore_errors=True)
    run_servo(job.config(), out=part)
    shutil.rmtree(final, ignore_errors=True)
    os.replace(part, final)
    # the row from the file written, so a fresh run and a reused one give the same row
    return row_from_run(job, json.loads((final / "run.json").read_text()))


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


# ----------------------------------------------------------------------------- executors
EXECUTORS = ("local", "ray")


class LocalExecutor:
    """Jobs in ``n_jobs`` processes on this host (1 or None: in this process), each writing its
    own folder under the bench folder."""

    def __init__(self, n_jobs: int | None = 2) -> None:
        self.n_jobs = 2 if n_jobs is None else n_jobs

    def __enter__(self) -> "LocalExecutor":
        return self

    def __exit__(self, *exc: Any) -> None:
        pass

    def run(self, items: Sequence[tuple[int, Job]], root: Path) -> Iterable[tuple[int, dict[str, Any]]]:
        """``(k, row)`` of every ``(k, job)`` as each finishes."""
        if self.n_jobs <= 1:
            for k, job in items:
                yield k, run_job(job, root)
            return
        with ProcessPoolExecutor(self.n_jobs) as ex:
            futures = {ex.submit(run_job, job, root): k for k, job in items}
            for fut in as_completed(futures):
                yield futures[fut], fut.result()


def run_job_files(job: Job) -> dict[str, bytes]:
    """Run one job in a temporary folder and return its files (name to content): what a Ray task
    sends back to the driver, so the workers need no shared folder."""
    import tempfile
    with tempfile.TemporaryDirectory(prefix="ravs-job-") as tmp:
        final = Path(tmp) / job.rel_dir
        run_job(job, tmp)
        return {p.name: p.read_bytes() for p in sorted(final.iterdir()) if p.is_file()}


def place_files(job: Job, root: Path, files: Mapping[str, bytes]) -> dict[str, Any]:
    """Write a run's ``files`` into its folder under ``root`` (a ``.part`` folder renamed when
    complete, as :func:`run_job` does) and return its results.csv row, read from the file written."""
    final = root / job.rel_dir
    part = final.with_name(final.name + ".part")
    shutil.rmtree(part, ignore_errors=True)
    part.mkdir(parents=True)
    for name, data in files.items():
        (part / name).write_bytes(data)
    shutil.rmtree(final, ignore_errors=True)
    os.replace(part, final)
    return row_from_run(job, json.loads((final / "run.json").read_text()))


class RayExecutor:
    """Jobs as Ray tasks (one CPU each), their files sent back to the driver, which writes them
    into the bench folder: the workers need ravs-joint installed, not the bench folder.

    ``address``: a running cluster (``auto``: the one ``ray start`` made on this host, or
    ``RAY_ADDRESS``); None starts a local Ray with ``n_jobs`` CPUs (None: all of this host's) and
    shuts it down at the end (its workers at nice 0, not Ray's 15). With an address, ``n_jobs`` (if given) caps the tasks in flight. If
    Ray is already initialised in this process, that instance is used and left running.
    """

    def __init__(self, n_jobs: int | None = None, address: str | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise ConfigError("--executor ray: Ray is not installed: pip install ravs-joint[cluster]") from None
        self.ray, self.n_jobs, self.address, self.started = ray, n_jobs, address, False

    def __enter__(self) -> "RayExecutor":
        ray = self.ray
        if not ray.is_initialized():
            import logging
            kw: dict[str, Any] = dict(include_dashboard=False, logging_level=logging.WARNING, log_to_driver=True)
            try:
                if self.address is None:
                    # workers at the driver's priority, as the local executor's processes are (Ray's
                    # default, nice 15, leaves them any other load's leftovers on a shared host)
                    ray.init(num_cpus=self.n_jobs or os.cpu_count(), _system_config={"worker_niceness": 0}, **kw)
                else:
                    ray.init(address=self.address, **kw)
            except ConnectionError as exc:
                raise ConfigError(f"--address {self.address}: cannot join a Ray cluster: {str(exc).splitlines()[0]}") from None
            self.started = True
        return self

    def __exit__(self, *exc: Any) -> None:
        if self.started:
            self.ray.shutdown()
            self.started = False

    def run(self, items: Sequence[tuple[int, Job]], root: Path) -> Iterable[tuple[int, dict[str, Any]]]:
        """``(k, row)`` of every ``(k, job)`` as each finishes; on an interrupt the pending tasks
        are cancelled after the results already back are written."""
        ray = self.ray
        task = ray.remote(num_cpus=1, max_retries=0)(run_job_files)
        cap = self.n_jobs if (self.address is not None and self.n_jobs) else len(items)
        queue, pending = list(items), {}
        try:
            while queue or pending:
                while queue and len(pending) < max(cap, 1):
                    k, job = queue.pop(0)
                    pending[task.remote(job)] = (k, job)
                ready, _ = ray.wait(list(pending), num_returns=1)
                for ref in ready:
                    k, job = pending.pop(ref)
                    yield k, place_files(job, root, ray.get(ref))
        except BaseException:               # an interrupt, a failed run, or the caller stopped reading
            ready, _ = ray.wait(list(pending), num_returns=len(pending), timeout=0) if pending else ([], [])
            for ref in ready:               # finished meanwhile: their files are kept, as the local executor's are
                k, job = pending.pop(ref)
                try:
                    place_files(job, root, ray.get(ref, timeout=0))
                except Exception:           # noqa: BLE001 - that task failed or was interrupted itself
                    pass
            for ref in pending:
                ray.cancel(ref, force=True)
            raise


def make_executor(name: str = "local", n_jobs: int | None = 2, address: str | None = None) -> LocalExecutor | RayExecutor:
    """The executor ``name`` (:data:`EXECUTORS`); ConfigError on another, or on ``address``
    without ``ray``."""
    if name == "local":
        if address is not None:
            raise ConfigError("--address: only with --executor ray")
        return LocalExecutor(n_jobs)
    if name == "ray":
        return RayExecutor(n_jobs, address)
    raise ConfigError(f"--executor: unknown executor '{name}' (known: {', '.join(EXECUTORS)})")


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
