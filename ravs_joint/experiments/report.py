"""``report.md`` of a bench: the paper's tables with its values beside ours, limits, plots.

Definitions: a cell is one system, task, planner, initial set (small or large, 11 runs) and scene.
MAE is the mean over a cell's runs of |final error|; t_r and t_φ are the means over the runs
that reached 1 px and 1° (first entries; the count is shown when some did not), t_settle the mean
over the runs that settled (within 1 px and 1° from then to the end of the run). A run's limit
ratio is the maximum over ticks and joints of |commanded joint velocity| (or of its first or
second finite difference over T_R: acceleration, jerk) divided by that joint's limit, so
> 1 + 1e-6 means a joint limit was broken; a cell shows the worst over its runs. t_settle /
t_bound is the mean over the settled runs of t_settle divided by the run's time bound t_bound:
the first detection's landing plus the longest jerk-limited rest-to-rest time of the move (the
translation and the rotation under the Cartesian limits, each joint home to final under its own;
see :func:`ravs_joint.sim.metrics.time_bound`). A planner that keeps both limit sets cannot reach
the exact target at rest before t_bound; within the 1 px / 1° tolerance it may settle a little
earlier (the time-optimal move is inside the tolerance for the last ~0.15 s of a rotation on the
UR5e), so a ratio slightly below 1 is at the bound. One that breaks them (``cartesian``,
``ibvs``) may go lower. t_φ / t_bound_φ (the landing plus the rotation part alone) is a first
entry over a rest-to-rest time, not a bound.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from .paper import SYSTEM_NAMES, TABLE_IV, TABLES

CELLS = [("small", "normal"), ("small", "clutter"), ("large", "normal"), ("large", "clutter")]
TASK_TITLES = {"dsub": "Table II — task dsub", "horse": "Table III — task toy horse"}
METRIC_LABELS = {"dx_mm": "Δx [mm]", "dy_mm": "Δy [mm]", "dphi_deg": "Δφ [°]", "t_r": "t_r [s]", "t_phi": "t_φ [s]"}
REPRO_TOL = 0.25   # ±25 %: the reproduction configuration's target on UR5e + dsub (cartesian)


def select(rows: Iterable[Mapping[str, Any]], **where: Any) -> list[Mapping[str, Any]]:
    """The rows whose fields equal ``where``."""
    return [r for r in rows if all(r.get(k) == v for k, v in where.items())]


def cell_stats(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """MAE, mean times (and how many runs reached them), worst ratios, t_settle / t_bound of the
    settled runs (rows without ``t_settle``, from an older results.csv, count as not settled)."""
    if not rows:
        return {"n": 0}
    out: dict[str, Any] = {"n": len(rows), "converged": sum(bool(r["converged"]) for r in rows)}
    for m in ("dx_mm", "dy_mm", "dphi_deg"):
        out[m] = float(np.mean([abs(r[m]) for r in rows]))
        out[f"max_{m}"] = float(np.max([abs(r[m]) for r in rows]))
    for m in ("t_r", "t_phi", "t_settle"):
        vals = [r[m] for r in rows if r.get(m) is not None]
        out[m] = float(np.mean(vals)) if vals else None
        out[f"n_{m}"] = len(vals)
    for m in ("ratio_v", "ratio_a", "ratio_j"):
        out[m] = float(np.max([r[m] for r in rows]))
    out["position_ok"] = all(bool(r["position_ok"]) for r in rows)
    sb = [r["t_settle"] / r["t_bound"] for r in rows if r.get("t_settle") is not None and r["t_bound"]]
    out["t_settle_over_bound"] = float(np.mean(sb)) if sb else None
    pb = [r["t_phi"] / r["t_bound_phi"] for r in rows if r["t_phi"] is not None and r["t_bound_phi"] and r["t_bound_phi"] > 0.05]
    out["t_phi_over_bound"] = float(np.mean(pb)) if pb else None
    return out


def _ratio(v: float) -> str:
    """A limit ratio, in bold when it breaks the limit (above 1 + 1e-6: a commanded joint velocity,
    acceleration or jerk went over its limit)."""
    return f"**{v:.3g}**" if v > 1 + 1e-6 else f"{v:.3g}"


def _plots_section(plots: Mapping[str, Path] | None, root: Path | None) -> list[str]:
    """Markdown image links to ``plots`` (name -> PNG), relative to the report's folder ``root``."""
    out = ["## Plots", ""] if plots else []
    for name, p in (plots or {}).items():
        rel = Path(p).relative_to(root) if root is not None else Path(p)
        out += [f"### {name}", "", f"![{name}]({rel.as_posix()})", ""]
    return out


def _num(v: float | None, digits: int = 2) -> str:
    return "–" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.{digits}f}"


def _cell(stats: Mapping[str, Any], metric: str, paper: Mapping[str, float] | None) -> str:
    if not stats.get("n"):
        return "–"
    digits = 3 if metric in ("dx_mm", "dy_mm", "dphi_deg") else 2
    txt = _num(stats[metric], digits)
    if metric in ("t_r", "t_phi", "t_settle") and stats[f"n_{metric}"] < stats["n"]:
        txt += f" ({stats[f'n_{metric}']}/{stats['n']})"
    if paper is not None:
        txt += f" ({paper[metric]:.2f})"
    return txt


def paper_table(rows: Sequence[Mapping[str, Any]], task: str, planner: str, systems: Sequence[str]) -> str:
    """One of Tables II/III in the paper's layout for one planner: ours (paper's) per cell."""
    table = TABLES.get(task, {})
    head = ["metric"]
    stats = []
    for system in systems:
        for ini, scene in CELLS:
            head.append(f"{SYSTEM_NAMES.get(system, system)} {ini} {scene[0]}")
            stats.append((system, ini, scene, cell_stats(select(rows, system=system, task=task, planner=planner,
                                                                initial=ini, scene=scene))))
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for m, label in METRIC_LABELS.items():
        cells = [_cell(st, m, table.get((sy, ini, sc))) for sy, ini, sc, st in stats]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines.append("| t_settle [s] | " + " | ".join(_cell(st, "t_settle", None) for *_, st in stats) + " |")
    lines.append("| converged | " + " | ".join(f"{st['converged']}/{st['n']}" if st.get("n") else "–" for *_, st in stats) + " |")
    lines.append("| worst ratio v / a / j | " + " | ".join(
        f"{st['ratio_v']:.2f} / {st['ratio_a']:.2f} / {st['ratio_j']:.3g}" if st.get("n") else "–" for *_, st in stats) + " |")
    lines.append("| t_settle / t_bound | " + " | ".join(_num(st.get("t_settle_over_bound")) for *_, st in stats) + " |")
    return "\n".join(lines)


def reproduction_check(rows: Sequence[Mapping[str, Any]], system: str = "ur5e_d435", task: str = "dsub",
                       planner: str = "cartesian") -> tuple[str, bool | None]:
    """``cartesian``'s t_r, t_φ on UR5e + dsub against the paper's, cell by cell (±25 %)."""
    table = TABLES[task]
    lines = ["| cell | t_r ours | t_r paper | dev. | t_φ ours | t_φ paper | dev. |", "|---|---|---|---|---|---|---|"]
    ok_all: bool | None = None
    for ini, scene in CELLS:
        st = cell_stats(select(rows, system=system, task=task, planner=planner, initial=ini, scene=scene))
        if not st.get("n"):
            continue
        paper = table[(system, ini, scene)]
        row = [f"{ini} {scene}"]
        for m in ("t_r", "t_phi"):
            ours = st[m]
            dev = None if ours is None else ours / paper[m] - 1.0
            ok = dev is not None and abs(dev) <= REPRO_TOL
            ok_all = ok if ok_all is None else (ok_all and ok)
            row += [_num(ours), f"{paper[m]:.2f}", "–" if dev is None else f"{100 * dev:+.0f} % {'✓' if ok else '✗'}"]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines), ok_all


def table_iv(rows: Sequence[Mapping[str, Any]], planners: Sequence[str], system: str = "ur5e_d435",
             task: str = "dsub", initial: str = "small", scene: str = "clutter") -> str:
    """Table IV: the baselines' published numbers beside ours (absolute, relative).

    Relative: MAE as % of the mean |initial error| of that coordinate; for t_r and t_φ the mean
    speed (mean initial distance / t_r in mm/s, mean |initial rotation| / t_φ in rad/s)."""
    cols = list(TABLE_IV)
    ours = {}
    for pl in planners:
        rs = select(rows, system=system, task=task, initial=initial, scene=scene, planner=pl)
        if not rs:
            continue
        st = cell_stats(rs)
        d0 = {"dx_mm": np.mean([abs(r["dx0_mm"]) for r in rs]), "dy_mm": np.mean([abs(r["dy0_mm"]) for r in rs]),
              "dphi_deg": np.mean([abs(r["dphi0_deg"]) for r in rs])}
        dist = float(np.mean([math.hypot(r["dx0_mm"], r["dy0_mm"]) for r in rs]))
        rot = float(np.mean([math.radians(abs(r["dphi0_deg"])) for r in rs]))
        vals = {m: (st[m], 100 * st[m] / d0[m] if d0[m] > 0 else None) for m in ("dx_mm", "dy_mm", "dphi_deg")}
        vals["t_r"] = (st["t_r"], dist / st["t_r"] if st["t_r"] else None)
        vals["t_phi"] = (st["t_phi"], rot / st["t_phi"] if st["t_phi"] else None)
        ours[f"ours: {pl}"] = vals
    head = ["metric"] + [f"{c} abs, rel" for c in cols] + [f"{c} abs, rel" for c in ours]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    rel_units = {"dx_mm": "%", "dy_mm": "%", "dphi_deg": "%", "t_r": "mm/s", "t_phi": "rad/s"}
    for m, label in METRIC_LABELS.items():
        cells = []
        for src in [TABLE_IV[c] for c in cols] + list(ours.values()):
            a, r = src[m]
            cells.append("–" if a is None else f"{a:.{3 if m in ('dx_mm', 'dy_mm', 'dphi_deg') else 2}f}, "
                         + ("–" if r is None else f"{r:.2f} {rel_units[m]}"))
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def limits_table(rows: Sequence[Mapping[str, Any]], systems: Sequence[str], planners: Sequence[str],
                 tasks: Sequence[str]) -> str:
    """Worst velocity / acceleration / jerk ratio and mean t_settle / t_bound, t_φ / t_bound_φ per cell and planner."""
    lines = ["| system | task | initial | scene | planner | runs | worst v | worst a | worst j | positions ok | "
             "t_settle / t_bound | t_φ / t_bound_φ |", "|" + "---|" * 12]
    for system in systems:
        for task in tasks:
            for ini, scene in CELLS:
                for pl in planners:
                    st = cell_stats(select(rows, system=system, task=task, initial=ini, scene=scene, planner=pl))
                    if not st.get("n"):
                        continue
                    lines.append(f"| {SYSTEM_NAMES.get(system, system)} | {task} | {ini} | {scene} | {pl} | {st['n']} | "
                                 f"{_ratio(st['ratio_v'])} | {_ratio(st['ratio_a'])} | {_ratio(st['ratio_j'])} | "
                                 f"{'yes' if st['position_ok'] else '**no**'} | {_num(st['t_settle_over_bound'])} | "
                                 f"{_num(st['t_phi_over_bound'])} |")
    return "\n".join(lines)


def _order(values: Iterable[str], preferred: Sequence[str]) -> list[str]:
    vals = list(dict.fromkeys(values))
    return [v for v in preferred if v in vals] + [v for v in vals if v not in preferred]


def paper_report(rows: Sequence[Mapping[str, Any]], header: Mapping[str, Any], plots: Mapping[str, Path] | None = None,
                 root: Path | None = None) -> str:
    """The whole report.md of ``bench paper``."""
    systems = _order((r["system"] for r in rows), list(SYSTEM_NAMES))
    planners = _order((r["planner"] for r in rows), ["joint", "cartesian", "ibvs"])
    tasks = _order((r["task"] for r in rows), ["dsub", "horse"])
    out = ["# ravs-joint: the paper's experiments", ""]
    out += [f"- {k}: {v}" for k, v in header.items()]
    out += [f"- runs: {len(rows)}; converged: {sum(bool(r['converged']) for r in rows)}", "",
            "Cells give **ours (paper's)**. MAE over the cell's runs of |final error|; t_r, t_φ mean times to 1 px and "
            "1° (runs that reached it, when not all did); ratios are the worst over the cell's runs of the commanded "
            "joint velocity, acceleration and jerk over their limits (acceleration and jerk as finite differences of the "
            "commanded velocity over T_R; > 1 breaks a limit); t_settle: the time from which the error stays within "
            "1 px and 1° to the end (runs that settled); t_settle / t_bound against the time bound: the first "
            "detection's landing plus the longest jerk-limited rest-to-rest time of the translation and rotation "
            "(Cartesian limits) and of each joint (its own limits).", ""]
    for task in tasks:
        for pl in planners:
            out += [f"## {TASK_TITLES.get(task, task)}, planner `{pl}`", "", paper_table(rows, task, pl, systems), ""]
    if "dsub" in tasks and "cartesian" in planners and "ur5e_d435" in systems:
        txt, ok = reproduction_check(rows)
        verdict = "every cell within ±25 %" if ok else ("not every cell within ±25 %" if ok is not None else "no runs")
        out += ["## Reproduction check: `cartesian` on UR5e + D435, dsub, against the paper's times", "", txt, "",
                f"Result: {verdict}.", ""]
    if "dsub" in tasks and "ur5e_d435" in systems:
        out += ["## Table IV — against the paper's baselines (UR5e, dsub, small initial error, clutter)", "",
                "The baselines' numbers are as published (different robots, objects and set-ups); ours from this run.", "",
                table_iv(rows, planners), ""]
    out += ["## Limits and time-optimality per cell", "", limits_table(rows, systems, planners, tasks), ""]
    out += _plots_section(plots, root)
    return "\n".join(out) + "\n"


def transfer_report(rows: Sequence[Mapping[str, Any]], header: Mapping[str, Any], plots: Mapping[str, Path] | None = None,
                    root: Path | None = None) -> str:
    """report.md of ``bench transfer``: per robot and planner, success rate, MAE, t_r and ratios."""
    robots = _order((r["robot"] for r in rows), [])
    planners = _order((r["planner"] for r in rows), ["joint", "cartesian", "ibvs"])
    out = ["# ravs-joint: the same task and weights on every robot", ""]
    out += [f"- {k}: {v}" for k, v in header.items()]
    out += ["", "| robot | planner | runs | converged | MAE Δx / Δy [mm] | MAE Δφ [°] | t_r small / large [s] | "
            "worst v | worst a | worst j | positions ok |", "|" + "---|" * 11]
    for robot in robots:
        for pl in planners:
            rs = select(rows, robot=robot, planner=pl)
            if not rs:
                continue
            st = cell_stats(rs)
            ts = {ini: cell_stats(select(rs, initial=ini)).get("t_r") for ini in ("small", "large")}
            out.append(f"| {robot} | {pl} | {st['n']} | {st['converged']}/{st['n']} ({100 * st['converged'] / st['n']:.0f} %) | "
                       f"{st['dx_mm']:.3f} / {st['dy_mm']:.3f} | {st['dphi_deg']:.3f} | {_num(ts['small'])} / {_num(ts['large'])} | "
                       f"{_ratio(st['ratio_v'])} | {_ratio(st['ratio_a'])} | {_ratio(st['ratio_j'])} | "
                       f"{'yes' if st['position_ok'] else '**no**'} |")
    out += [""] + _plots_section(plots, root)
    return "\n".join(out) + "\n"
