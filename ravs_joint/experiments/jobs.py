"""One run of a bench grid: where it sits, how it is configured, its results.csv row, whether it
is finished already, and running it into its folder (replaced only when complete)."""

from __future__ import annotations

import json
import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from ..sim.spec import config_digest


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
