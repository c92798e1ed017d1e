"""The MuJoCo world's acceptance grid: ``servo --world mujoco`` on the paper's systems and on a
robot only a URDF describes.

Cells (the large initial-error set, default servo configuration, joint planner):

* ``ur5e``: UR5e + D435, dsub and horse, normal and clutter; ``cnn`` all 11 runs, ``classical``
  runs 0, 5, 10;
* ``lrmate``: LR Mate 200iD/7L + acA2040, dsub and horse in clutter, ``cnn`` runs 0, 5, 10;
* ``arm7``: the 7-DoF test arm (tests/data/arm7_rotcam.urdf, its limits YAML) + D435, the UR5e's
  cells.

Per cell it prints and writes (``--out DIR``: ``rows.json``, ``cells.json``, ``table.md``):
converged runs, MAE of the final translation (mm) and angle (deg) with the worst run, the worst
commanded joint ratio of velocity, acceleration and jerk, the physics' tracking error (joint
velocity minus command after each tick, rad/s: the median of the runs' medians, the worst p95 and
the worst tick) and the render time per frame (ms: median of the runs' medians, worst p95).
Render times are wall time with ``--jobs`` runs sharing the machine.

Usage: python benchmarks/mujoco_world.py --systems ur5e,lrmate,arm7 --out benchmarks/results/mujoco [--jobs 2]
       [--detectors classical --merge]   (rerun some cells, keeping the other cells' runs)
"""

from __future__ import annotations

import argparse
import json
import math
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from ravs_joint.experiments.robots import urdf_robot_args
from ravs_joint.sim.run import resolve_config, run_servo

DATA = Path(__file__).resolve().parents[1] / "tests" / "data"
ALL, FEW = tuple(range(11)), (0, 5, 10)


def cells(systems: list[str]) -> list[dict]:
    """The grid's cells: system, robot arguments, camera, task, scene, detector, indices, duration."""
    out = []
    for system in systems:
        if system in ("ur5e", "arm7"):
            robot = {"robot": "ur5e"} if system == "ur5e" else urdf_robot_args(DATA, "arm7_rotcam", "flange")
            for task in ("dsub", "horse"):
                for scene in ("normal", "clutter"):
                    for det, idx in (("cnn", ALL), ("classical", FEW)):
                        out.append(dict(system=system, robot=robot, camera="d435", task=task, scene=scene, detector=det,
                                        indices=idx, duration=6.0))
        elif system == "lrmate":
            for task in ("dsub", "horse"):
                out.append(dict(system=system, robot={"robot": "lrmate200id7l"}, camera="aca2040", task=task,
                                scene="clutter", detector="cnn", indices=FEW, duration=8.0))
        else:
            raise SystemExit(f"unknown system {system!r} (ur5e, lrmate, arm7)")
    return out


def one(job: tuple[dict, int]) -> dict:
    cell, index = job
    cfg = resolve_config(**cell["robot"], camera=cell["camera"], task=cell["task"], scene=cell["scene"],
                         detector=cell["detector"], initial="large", index=index, duration=cell["duration"],
                         world="mujoco")
    t0 = time.perf_counter()
    s, _ = run_servo(cfg)
    ph = s["physics"]
    f = s["final_error"]
    return {"system": cell["system"], "task": cell["task"], "scene": cell["scene"], "detector": cell["detector"],
            "index": index, "converged": bool(s["converged"]), "mm": math.hypot(f["dx_mm"], f["dy_mm"]),
            "deg": abs(f["dphi_deg"]), "t_settle": s["t_settle"], **{f"ratio_{k}": v for k, v in s["limit_ratios"].items()},
            "qd_err_median": ph["velocity_error_rad_s"]["median"], "qd_err_p95": ph["velocity_error_rad_s"]["p95"],
            "qd_err_max": ph["velocity_error_rad_s"]["max"], "q_err_max_mrad": ph["position_error_mrad"]["max"],
            "torque_ratio_max": ph["torque_ratio_max"],
            "render_ms_median": ph.get("render_ms", {}).get("median"), "render_ms_p95": ph.get("render_ms", {}).get("p95"),
            "frames_rendered": ph.get("frames_rendered", 0), "detector_ms": 1e3 * (s["detector_timing"]["measured_median_s"] or 0),
            "wall_s": time.perf_counter() - t0}


def summary(rows: list[dict]) -> dict:
    """One cell's figures from its runs."""
    mm, deg = np.array([r["mm"] for r in rows]), np.array([r["deg"] for r in rows])
    rend = [r["render_ms_median"] for r in rows if r["render_ms_median"] is not None]
    return {"runs": len(rows), "converged": sum(r["converged"] for r in rows),
            "mae_mm": float(mm.mean()), "worst_mm": float(mm.max()), "mae_deg": float(deg.mean()), "worst_deg": float(deg.max()),
            "ratio_v": max(r["ratio_velocity"] for r in rows), "ratio_a": max(r["ratio_acceleration"] for r in rows),
            "ratio_j": max(r["ratio_jerk"] for r in rows),
            "qd_err_median": float(np.median([r["qd_err_median"] for r in rows])),
            "qd_err_p95": max(r["qd_err_p95"] for r in rows), "qd_err_max": max(r["qd_err_max"] for r in rows),
            "q_err_max_mrad": max(r["q_err_max_mrad"] for r in rows), "torque_ratio_max": max(r["torque_ratio_max"] for r in rows),
            "render_ms_median": float(np.median(rend)) if rend else None,
            "render_ms_p95": max(r["render_ms_p95"] for r in rows if r["render_ms_p95"] is not None) if rend else None,
            "detector_ms": float(np.median([r["detector_ms"] for r in rows])),
            "passes": bool(all(r["converged"] for r in rows) and mm.mean() <= 0.3 and deg.mean() <= 0.2
                           and max(max(r["ratio_velocity"], r["ratio_acceleration"], r["ratio_jerk"]) for r in rows) <= 1 + 1e-6)}


def table(cells_: list[tuple[dict, dict]]) -> str:
    head = ("| system | task | scene | detector | converged | MAE mm (worst) | MAE deg (worst) | worst v / a / j ratio "
            "| q̇ error rad/s median / p95 / max | q lag max mrad | torque ≤ | render ms median / p95 | detector ms | pass |")
    lines = [head, "|" + "---|" * 14]
    for c, s in cells_:
        rend = "–" if s["render_ms_median"] is None else f"{s['render_ms_median']:.1f} / {s['render_ms_p95']:.1f}"
        lines.append(f"| {c['system']} | {c['task']} | {c['scene']} | {c['detector']} | {s['converged']} of {s['runs']} "
                     f"| {s['mae_mm']:.3f} ({s['worst_mm']:.3f}) | {s['mae_deg']:.3f} ({s['worst_deg']:.3f}) "
                     f"| {s['ratio_v']:.3f} / {s['ratio_a']:.3f} / {s['ratio_j']:.9f} "
                     f"| {s['qd_err_median']:.1e} / {s['qd_err_p95']:.1e} / {s['qd_err_max']:.1e} | {s['q_err_max_mrad']:.2f} "
                     f"| {s['torque_ratio_max']:.2f} | {rend} | {s['detector_ms']:.1f} | {'yes' if s['passes'] else 'NO'} |")
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--systems", default="ur5e,lrmate,arm7")
    p.add_argument("--detectors", default="cnn,classical", help="the cells of these detectors only")
    p.add_argument("--merge", action="store_true", help="keep OUT/rows.json's runs of the cells not run now")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--out", type=Path, required=True)
    a = p.parse_args()
    grid = cells(a.systems.split(","))
    wanted = set(a.detectors.split(","))
    jobs = [(c, i) for c in grid if c["detector"] in wanted for i in c["indices"]]
    a.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with ProcessPoolExecutor(a.jobs) as ex:
        rows = list(ex.map(one, jobs))
    if a.merge and (a.out / "rows.json").is_file():
        rerun = {(c["system"], c["task"], c["scene"], c["detector"]) for c, _ in jobs}
        kept = [r for r in json.loads((a.out / "rows.json").read_text())
                if (r["system"], r["task"], r["scene"], r["detector"]) not in rerun]
        rows = kept + rows
    done = []
    order = ("ur5e", "lrmate", "arm7")
    systems = [x for x in order if x in {r["system"] for r in rows} | set(a.systems.split(","))]
    for c in cells(systems):
        rs = [r for r in rows if (r["system"], r["task"], r["scene"], r["detector"]) == (c["system"], c["task"], c["scene"], c["detector"])]
        if rs:
            done.append((c, summary(rs)))
    text = table(done)
    print(text)
    print(f"{len(jobs)} runs in {(time.perf_counter() - t0) / 60:.1f} min with {a.jobs} jobs")
    (a.out / "rows.json").write_text(json.dumps(rows, indent=1))
    (a.out / "cells.json").write_text(json.dumps([{**{k: v for k, v in c.items() if k != "robot"}, **s} for c, s in done], indent=1))
    (a.out / "table.md").write_text(text + "\n")


if __name__ == "__main__":
    main()
