"""Issue 12's acceptance grid: arms that are not packaged, set up by ``add-robot`` alone, then servoed.

For each example-robot-data arm: ``add-robot --urdf NAME --default-limits`` (plus a limits YAML
where the URDF lacks a velocity) writes ROBOT.yaml with no hand-chosen home or mount, then the 11
runs of the large initial-error set (oracle detector) servo it. Writes ``results.csv`` (one row
per run) and ``report.md`` (one row per arm: DoF, ee frame, mount, home condition number and tilt,
add-robot seconds, converged count, worst final errors, worst joint ratios) to ``--out``.

Usage: python benchmarks/add_robot_arms.py [--robots a,b] [--duration 8] [--jobs 2] [--out DIR]
"""

from __future__ import annotations

import argparse
import csv
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from ravs_joint.experiments.add_robot import AddRobotRequest, write_robot
from ravs_joint.sim.run import resolve_config, run_servo

HERE = Path(__file__).resolve().parent
#: Arms of example-robot-data that are not among the packaged robots.
ARMS = ("baxter", "tiago_no_hand", "tiago_pro", "bravo7_gripper", "g1", "centauro", "alex_nub_hands", "pr2",
        "bravo7_no_ee")
#: Limits YAMLs for URDFs without a velocity on some joint (the Bravo 7's continuous joints).
LIMITS = {"bravo7_gripper": HERE / "data" / "bravo7_velocity.yaml", "bravo7_no_ee": HERE / "data" / "bravo7_velocity.yaml"}
#: The acceptance's bounds: final position (mm) and orientation (deg) errors.
BOUND_MM, BOUND_DEG = 0.2, 0.1


def set_up(name: str, out: Path) -> dict:
    """``add-robot`` for ``name`` into ``out/NAME.yaml``: what it chose and how long it took (s)."""
    limits = LIMITS.get(name)
    t0 = time.perf_counter()
    res, _ = write_robot(AddRobotRequest(urdf=name, limits=None if limits is None else str(limits),
                                         default_limits=True, name=name), out / f"{name}.yaml")
    return {"robot": name, "dof": res.dof, "ee_frame": res.config["ee_frame"],
            "mount": [round(float(x), 3) for x in res.config["camera_mount"]], "condition": res.home.condition,
            "tilt_deg": res.home.tilt_deg, "seconds": time.perf_counter() - t0}


def servo(job: tuple[str, Path, int, float]) -> dict:
    """One oracle run of the large set's ``index`` on the written config."""
    name, path, index, duration = job
    s, _ = run_servo(resolve_config(robot=str(path), initial="large", index=index, detector="oracle", duration=duration))
    fe, lr = s["final_error"], s["limit_ratios"]
    return {"robot": name, "index": index, "converged": bool(s["converged"]), "mm": float(np.hypot(fe["dx_mm"], fe["dy_mm"])),
            "deg": abs(float(fe["dphi_deg"])), "ratio_v": lr["velocity"], "ratio_a": lr["acceleration"],
            "ratio_j": lr["jerk"], "position_ok": bool(s["position_limit_ok"])}


def report(arms: list[dict], runs: list[dict], duration: float) -> str:
    """The per-arm table of the grid."""
    lines = ["# add-robot on arms that are not packaged (issue 12)", "",
             f"`python benchmarks/add_robot_arms.py`: `add-robot --urdf NAME --default-limits`, then the 11 runs of the "
             f"large set ({duration:g} s, oracle). Bound: {BOUND_MM} mm and {BOUND_DEG} deg in every run.", "",
             "| arm | DoF | ee frame | mount [x y z r p y] | home cond | tilt deg | add-robot s | converged | worst mm | "
             "worst deg | worst v / a / j | positions | within the bound |", "|" + "---|" * 13]
    for a in arms:
        rs = [r for r in runs if r["robot"] == a["robot"]]
        ok = all(r["converged"] and r["mm"] <= BOUND_MM and r["deg"] <= BOUND_DEG for r in rs)
        lines.append(f"| {a['robot']} | {a['dof']} | {a['ee_frame']} | {a['mount']} | {a['condition']:.2f} | "
                     f"{a['tilt_deg']:.5f} | {a['seconds']:.1f} | {sum(r['converged'] for r in rs)}/{len(rs)} | "
                     f"{max(r['mm'] for r in rs):.3f} | {max(r['deg'] for r in rs):.3f} | "
                     f"{max(r['ratio_v'] for r in rs):.3f} / {max(r['ratio_a'] for r in rs):.3f} / "
                     f"{max(r['ratio_j'] for r in rs):.9f} | {'yes' if all(r['position_ok'] for r in rs) else 'NO'} | "
                     f"{'yes' if ok else 'no'} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--robots", default=",".join(ARMS), help="comma-separated example-robot-data names")
    p.add_argument("--duration", type=float, default=8.0, help="simulated seconds per run (default 8)")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--out", type=Path, default=HERE / "results" / "arms")
    a = p.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    arms = [set_up(name, a.out) for name in a.robots.split(",") if name]
    jobs = [(arm["robot"], a.out / f"{arm['robot']}.yaml", k, a.duration) for arm in arms for k in range(11)]
    with ProcessPoolExecutor(a.jobs) as ex:
        runs = list(ex.map(servo, jobs))
    with open(a.out / "results.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(runs[0]))
        w.writeheader()
        w.writerows(runs)
    text = report(arms, runs, a.duration)
    (a.out / "report.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
