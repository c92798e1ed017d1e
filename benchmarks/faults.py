"""Every injected fault (issue 14) on UR5e and LR Mate with the joint and joint-position planners,
oracle detector, the large initial error: converged, final error, the worst joint ratios as
run.json has them (velocity, acceleration, jerk: <= 1 within the limits; positions in range),
whether the last command is exactly zero, and the core's event counts.

Writes results.csv and report.md to --out and prints the table.
Usage: python benchmarks/faults.py [--quick] [--jobs 2] [--duration 6] [--out benchmarks/results/faults]
"""

from __future__ import annotations

import argparse
import csv
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from ravs_joint.sim.run import resolve_config, run_servo

#: The faults and their parameters (a transient fault happens while the arm moves, ``jump`` once it is there).
FAULTS = ("none", "dropout:1:0.5", "nan:0.2", "outlier:0.2", "jump:3:20", "jitter:10", "framedrop:0.3", "lost:2",
          "lag:0.05", "stall:1:0.2", "near-limit", "near-singular")
QUICK = ("none", "dropout:1:0.5", "lost:2")
#: ROBOT:CAMERA pairs (the LR Mate with the camera of its paper system).
ROBOTS = ("ur5e:d435", "lrmate200id7l:aca2040")
PLANNERS = ("joint", "joint-position")
COLUMNS = ("fault", "robot", "planner", "converged", "final_mm", "final_deg", "ratio_velocity", "ratio_acceleration",
           "ratio_jerk", "positions_ok", "last_command_zero", "events", "seconds")


def one(job: tuple[str, str, str, float, int]) -> dict:
    """One run: its row of the table."""
    fault, robot, planner, duration, seed = job
    name, camera = robot.split(":")
    cfg = resolve_config(robot=name, camera=camera, planner=planner, detector="oracle", initial="large", index=7,
                         duration=duration, seed=seed, faults=[] if fault == "none" else [fault])
    t0 = time.perf_counter()
    s, res = run_servo(cfg)
    fe, lr = s["final_error"], s["limit_ratios"]
    return {"fault": fault, "robot": name, "planner": planner, "converged": s["converged"],
            "final_mm": float(np.hypot(fe["dx_mm"], fe["dy_mm"])), "final_deg": abs(fe["dphi_deg"]),
            "ratio_velocity": lr["velocity"], "ratio_acceleration": lr["acceleration"], "ratio_jerk": lr["jerk"],
            "positions_ok": s["position_limit_ok"], "last_command_zero": bool(np.all(res.qd_cmd[-1] == 0.0)),
            "events": " ".join(f"{k}={v}" for k, v in sorted(s["event_counts"].items())),
            "seconds": time.perf_counter() - t0}


def _cell(row: dict, key: str) -> str:
    v = row[key]
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.1f}" if key == "seconds" else f"{v:.3f}" if key.startswith("final") else f"{v:.4f}"
    return str(v)


def table(rows: list[dict]) -> str:
    """The rows as a Markdown table."""
    heads = ("fault", "robot", "planner", "conv", "mm", "deg", "r_v", "r_a", "r_j", "pos", "rest", "events", "s")
    lines = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    lines += ["| " + " | ".join(_cell(r, k) for k in COLUMNS) + " |" for r in rows]
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help=f"only {', '.join(QUICK)}")
    p.add_argument("--faults", default=None, help="comma-separated specs instead (none = no fault)")
    p.add_argument("--duration", type=float, default=6.0, help="simulated seconds per run (default 6)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--out", default=str(Path(__file__).resolve().parent / "results" / "faults"))
    a = p.parse_args()
    faults = a.faults.split(",") if a.faults else QUICK if a.quick else FAULTS
    jobs = [(f, r, pl, a.duration, a.seed) for f in faults for r in ROBOTS for pl in PLANNERS]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(a.jobs) as ex:
        rows = list(ex.map(one, jobs))
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "results.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows)
    worst = {k: max(r[k] for r in rows) for k in ("ratio_velocity", "ratio_acceleration", "ratio_jerk")}
    text = table(rows)
    summary = (f"{len(rows)} runs ({a.duration:g} s each, seed {a.seed}) in {time.perf_counter() - t0:.0f} s; "
               f"converged {sum(r['converged'] for r in rows)}/{len(rows)}; worst ratios "
               + ", ".join(f"{k[6:]} {v:.6f}" for k, v in worst.items())
               + f"; positions in range in {sum(r['positions_ok'] for r in rows)}/{len(rows)}")
    (out / "report.md").write_text(f"# Faults (issue 14)\n\n`python benchmarks/faults.py"
                                   f"{' --quick' if a.quick else ''}`: {summary}\n\n{text}\n")
    print(text)
    print(summary)
    print(f"wrote {out / 'results.csv'} and {out / 'report.md'}")


if __name__ == "__main__":
    main()
