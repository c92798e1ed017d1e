"""Every packaged robot config (and the URDF-only test arm): one small and one large run, both planners.

Prints a table of convergence, final errors, times and limit ratios.
Usage: python benchmarks/all_robots.py [--jobs 2]
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from ravs_joint.config import available
from ravs_joint.experiments.robots import urdf_robot_args
from ravs_joint.sim.run import resolve_config, run_servo

#: The URDF-only 7-DoF arm of the tests (its files, read as data: nothing is imported from tests/).
ARM7 = (Path(__file__).resolve().parents[1] / "tests" / "data", "arm7_rotcam")


def one(job):
    name, planner, initial, index = job
    if name == "arm7 (--urdf)":
        cfg = resolve_config(planner=planner, initial=initial, index=index, **urdf_robot_args(*ARM7, ee_frame="flange"))
    else:
        cfg = resolve_config(robot=name, planner=planner, initial=initial, index=index)
    s, _ = run_servo(cfg)
    return job, s


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--jobs", type=int, default=2)
    a = p.parse_args()
    names = available("robots") + ["arm7 (--urdf)"]
    jobs = [(n, pl, ini, idx) for n in names for pl in ("joint", "cartesian") for ini, idx in (("small", 2), ("large", 7))]
    with ProcessPoolExecutor(a.jobs) as ex:
        results = list(ex.map(one, jobs))
    print(f"{'robot':<16}{'planner':<10}{'init':<6}{'conv':<6}{'dx mm':>8}{'dy mm':>8}{'dphi deg':>9}{'t_r':>7}{'t_phi':>7}"
          f"{'r_v':>7}{'r_a':>7}{'r_j':>8}{'pos':>5}{'fallb':>6}")
    for (name, pl, ini, _), s in results:
        fe, lr = s["final_error"], s["limit_ratios"]
        fmt = lambda v: "-" if v is None else f"{v:.2f}"
        print(f"{name:<16}{pl:<10}{ini:<6}{str(s['converged']):<6}{fe['dx_mm']:>8.4f}{fe['dy_mm']:>8.4f}{fe['dphi_deg']:>9.4f}"
              f"{fmt(s['t_r']):>7}{fmt(s['t_phi']):>7}{lr['velocity']:>7.3f}{lr['acceleration']:>7.3f}{lr['jerk']:>8.3f}"
              f"{'ok' if s['position_limit_ok'] else 'OUT':>5}{s['event_counts'].get('FALLBACK_RUCKIG', 0):>6}")


if __name__ == "__main__":
    main()
