"""The paper's 22 initial errors on one system: any task, scene, detector and planners.

Prints per set: convergence, MAE, worst run, t_r, t_phi, limit ratios, and the camera twist
against the Cartesian limits.
Usage: python benchmarks/servo_grid.py --robot ur5e --camera d435 [--task dsub] [--scene clutter]
       [--detector cnn] [--planners joint,cartesian] [--jobs 2] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from ravs_joint.sim.run import resolve_config, run_servo


def one(args):
    robot, camera, task, scene, detector, planner, initial, index, overrides = args
    cfg = resolve_config(robot=robot, camera=camera, task=task, scene=scene, detector=detector, planner=planner,
                         initial=initial, index=index, overrides=overrides)
    s, _ = run_servo(cfg)
    return {"planner": planner, "initial": initial, "index": index, **s["final_error"], "t_r": s["t_r"], "t_phi": s["t_phi"],
            "lost": s["event_counts"].get("DETECTION_LOST", 0), "det_ms": 1e3 * (s["detector_timing"]["measured_median_s"] or 0),
            "converged": s["converged"], **{f"ratio_{k[0]}": v for k, v in s["limit_ratios"].items()},
            "fallbacks": s["event_counts"].get("FALLBACK_RUCKIG", 0), "pos_ok": s["position_limit_ok"],
            **{f"cam_{k}": v for k, v in s["twist_limit_ratios"].items()}}


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--robot", default="ur5e")
    p.add_argument("--camera", default="d435")
    p.add_argument("--task", default="dsub")
    p.add_argument("--scene", default="normal")
    p.add_argument("--detector", default="oracle")
    p.add_argument("--planners", default="joint,cartesian")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--set", dest="overrides", action="append", default=[])
    p.add_argument("--json")
    a = p.parse_args()
    jobs = [(a.robot, a.camera, a.task, a.scene, a.detector, pl, ini, i, a.overrides) for pl in a.planners.split(",") for ini in ("small", "large") for i in range(11)]
    with ProcessPoolExecutor(a.jobs) as ex:
        rows = list(ex.map(one, jobs))
    for pl in a.planners.split(","):
        for ini in ("small", "large"):
            rs = [r for r in rows if r["planner"] == pl and r["initial"] == ini]
            dx, dy, dp = (np.abs([r[k] for r in rs]) for k in ("dx_mm", "dy_mm", "dphi_deg"))
            tr = [r["t_r"] for r in rs if r["t_r"] is not None]
            tp = [r["t_phi"] for r in rs if r["t_phi"] is not None]
            print(f"{a.robot}+{a.camera} {a.task} {a.scene} {a.detector} {pl:9s} {ini:5s}: converged {sum(r['converged'] for r in rs)}/11  "
                  f"MAE dx {dx.mean():.4f} dy {dy.mean():.4f} mm dphi {dp.mean():.4f} deg | max {max(dx.max(), dy.max()):.4f} mm "
                  f"{dp.max():.4f} deg | lost frames/run {np.mean([r['lost'] for r in rs]):.1f} | detector {np.median([r['det_ms'] for r in rs]):.2f} ms | t_r {np.mean(tr):.2f} t_phi {np.mean(tp):.2f} s | ratios v {max(r['ratio_v'] for r in rs):.3f} "
                  f"a {max(r['ratio_a'] for r in rs):.3f} j {max(r['ratio_j'] for r in rs):.3f} | pos ok {all(r['pos_ok'] for r in rs)} "
                  f"| fallbacks/run {np.mean([r['fallbacks'] for r in rs]):.0f} | camera vs Cartesian limits: "
                  f"a {max(r['cam_a'] for r in rs):.2f} j {max(r['cam_j'] for r in rs):.2f} "
                  f"yaw-acc {max(r['cam_alpha'] for r in rs):.2f} yaw-jerk {max(r['cam_zeta'] for r in rs):.2f}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
