"""``report.md`` of ``bench speed``: per robot, planner and v_max, convergence, settling and ratios.

A cell is one robot, planner and speed v (all its initial errors). converged n/N counts the runs
within 0.5 mm and 0.5° over their last second; t_settle (s) is the first time after which the
error stays within 1 px and 1° to the end, its median over the runs that settled (``(k/N)``
when only k did); t_settle / t_bound is each settled run's t_settle over its own time bound (the
first detection's landing plus the longest jerk-limited rest-to-rest time of the translation,
the rotation and each joint), median and worst. Joint ratios: the commanded joint velocity,
acceleration and jerk (finite differences at T_R) over each joint's limit; camera ratios: the
commanded camera twist's linear speed, acceleration, jerk and angular speed, acceleration and
jerk over the run's Cartesian limits (run.json's ``twist_limit_ratios``). Worst is the maximum over
the cell's runs; above 1 + 1e-6 (in bold) a limit was broken.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from .report import _num, _order, _plots_section, _ratio, select

PLANNER_ORDER = ["joint-position", "joint", "cartesian", "ibvs"]
_JOINT = ("ratio_v", "ratio_a", "ratio_j")
_CAMERA_LIN = ("twist_v", "twist_a", "twist_j")
_CAMERA_ROT = ("twist_w", "twist_alpha", "twist_zeta")
_LIMIT_LABELS = {"v_max": "v_max [m/s]", "a_max": "a_max [m/s²]", "j_max": "j_max [m/s³]", "w_max": "ω_max [rad/s]",
                 "alpha_max": "α_max [rad/s²]", "zeta_max": "ζ_max [rad/s³]"}


def speed_stats(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """A cell's figures: runs, converged, settled, median t_settle, median and worst t_settle /
    t_bound (settled runs), the worst joint and camera ratios."""
    if not rows:
        return {"n": 0}
    settled = [r for r in rows if r.get("t_settle") is not None]
    sb = [r["t_settle"] / r["t_bound"] for r in settled if r.get("t_bound")]
    out: dict[str, Any] = {"n": len(rows), "converged": sum(bool(r["converged"]) for r in rows), "settled": len(settled),
                           "t_settle": float(np.median([r["t_settle"] for r in settled])) if settled else None,
                           "median_sb": float(np.median(sb)) if sb else None, "worst_sb": max(sb) if sb else None}
    for k in _JOINT + _CAMERA_LIN + _CAMERA_ROT:
        vals = [r[k] for r in rows if r.get(k) is not None]
        out[k] = max(vals) if vals else None
    return out


def _of(st: Mapping[str, Any], value: str, digits: int = 2) -> str:
    """A settled-runs figure, with ``(k/N)`` when not every run settled."""
    txt = _num(st[value], digits)
    return txt + (f" ({st['settled']}/{st['n']})" if st["settled"] < st["n"] and st[value] is not None else "")


def _ratios(st: Mapping[str, Any], keys: Sequence[str]) -> str:
    return " / ".join("–" if st[k] is None else _ratio(st[k]) for k in keys)


def _stats_line(lead: Sequence[str], st: Mapping[str, Any]) -> str:
    cells = list(lead) + [f"{st['converged']}/{st['n']}", _of(st, "t_settle"), _of(st, "median_sb"), _of(st, "worst_sb"),
                          _ratios(st, _JOINT), _ratios(st, _CAMERA_LIN), _ratios(st, _CAMERA_ROT)]
    return "| " + " | ".join(cells) + " |"


_STATS_HEAD = ("converged | median t_settle [s] | median t_settle / t_bound | worst t_settle / t_bound | "
               "worst joint v / a / j | worst camera v / a / j | worst camera ω / α / ζ |")


def cell_table(rows: Sequence[Mapping[str, Any]], planners: Sequence[str], speeds: Sequence[float]) -> str:
    """Per planner and v (rows of one robot, or of all robots pooled): :func:`speed_stats` as a table."""
    lines = ["| planner | v [m/s] | " + _STATS_HEAD, "|" + "---|" * 9]
    for pl in planners:
        for v in speeds:
            st = speed_stats(select(rows, planner=pl, v_max=v))
            if st["n"]:
                lines.append(_stats_line([f"`{pl}`", f"{v:g}"], st))
    return "\n".join(lines)


def limits_tables(tables: Mapping[str, Any]) -> list[str]:
    """The caps per robot and the Cartesian limits used per robot and v (``*``: capped)."""
    out = ["### The joint limits' caps (at home, through the damped pseudo-inverse)", "",
           "| robot | v along x / y [m/s] | a along x / y [m/s²] | j along x / y [m/s³] | ω [rad/s] | α [rad/s²] | ζ [rad/s³] |",
           "|" + "---|" * 7]
    for robot, c in tables["caps"].items():
        lin = [" / ".join(f"{x:.4g}" for x in c[k]) for k in ("v", "a", "j")]
        out.append(f"| {robot} | " + " | ".join(lin + [f"{c[k]:.4g}" for k in ("w", "alpha", "zeta")]) + " |")
    out += ["", "### The Cartesian limits used (`*`: capped by a joint limit)", "",
            "| robot | v | " + " | ".join(_LIMIT_LABELS.values()) + " |", "|" + "---|" * (2 + len(_LIMIT_LABELS))]
    for robot, per_v in tables["limits"].items():
        for v, lim in per_v.items():
            nominal = tables["nominal"][v]
            cells = [f"{lim[k]:.4g}" + ("*" if lim[k] < nominal[k] else "") for k in _LIMIT_LABELS]
            out.append(f"| {robot} | {v:g} | " + " | ".join(cells) + " |")
    return out + [""]


def _run_key(r: Mapping[str, Any]) -> tuple[Any, ...]:
    return r["robot"], r["initial"], r["index"]


def comparison_table(rows: Sequence[Mapping[str, Any]], planners: Sequence[str], speeds: Sequence[float]) -> str:
    """Per v: the runs (robot, initial error) that every planner settled, each planner's median
    t_settle over them, and the fastest."""
    lines = ["| v [m/s] | runs settled by every planner | " + " | ".join(f"`{p}`" for p in planners) + " | fastest |",
             "|" + "---|" * (3 + len(planners))]
    for v in speeds:
        per = {p: {_run_key(r): r["t_settle"] for r in select(rows, planner=p, v_max=v) if r.get("t_settle") is not None}
               for p in planners}
        common = set.intersection(*(set(d) for d in per.values())) if per else set()
        total = len({_run_key(r) for r in select(rows, v_max=v)})
        if not common:
            lines.append(f"| {v:g} | 0/{total} | " + " | ".join("–" for _ in planners) + " | – |")
            continue
        med = {p: float(np.median([per[p][k] for k in common])) for p in planners}
        lines.append(f"| {v:g} | {len(common)}/{total} | " + " | ".join(f"{med[p]:.3f}" for p in planners)
                     + f" | `{min(med, key=med.get)}` |")
    return "\n".join(lines)


def speed_report(rows: Sequence[Mapping[str, Any]], header: Mapping[str, Any], tables: Mapping[str, Any],
                 plots: Mapping[str, Path] | None = None, root: Path | None = None) -> str:
    """The whole report.md of ``bench speed``; ``tables``: the caps and limits (``caps``,
    ``limits``, ``nominal``) as :func:`ravs_joint.experiments.speed.bench_speed` gives them."""
    robots, speeds = _order((r["robot"] for r in rows), list(tables["caps"])), sorted({r["v_max"] for r in rows})
    planners = _order((r["planner"] for r in rows), PLANNER_ORDER)
    out = ["# ravs-joint: the speed sweep", "", *(f"- {k}: {v}" for k, v in header.items()),
           f"- runs: {len(rows)}; converged: {sum(bool(r['converged']) for r in rows)}", "",
           "From the linear speed v (m/s): v_max = v, a_max = 10 v, j_max = 200 v, ω_max = min(3, 10 v), "
           "α_max = min(30, 100 v), ζ_max = min(600, 2000 v), each capped where the robot's joint limits allow less "
           "(below); `joint` and `cartesian` run with servo.U_r = auto and servo.U_φ = auto. "
           + __doc__.split("\n\n", 1)[1].replace("\n", " ").replace("``", "`").strip(), "", "## Limits", ""]
    out += limits_tables(tables) + ["## All robots pooled", "", cell_table(rows, planners, speeds), "",
                                    "### Median t_settle on the same runs", "",
                                    "Over the runs (robot, initial error) that every planner settled at that v.", "",
                                    comparison_table(rows, planners, speeds), ""]
    for robot in robots:
        rs = select(rows, robot=robot)
        out += [f"## {robot}", "", cell_table(rs, planners, speeds), "",
                "Median t_settle on the same runs:", "", comparison_table(rs, planners, speeds), ""]
    out += _plots_section(plots, root)
    return "\n".join(out) + "\n"
