"""Figures over the bench's grid of runs: the initial errors, the final-error box plots, the
same run on every system, and the transfer summary (one bar per robot and planner).

The result rows are the typed rows of ``results.csv`` (one dict per run). Every function writes
one PNG into ``out_dir`` and returns its path.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ...initial import RUNS_PER_SET, SETS, initial_error
from .common import cycle_colors, index_str, num, pretty, save, select, subplots, system_label, unique
from .runs import load_trajectory

_SCENES = ("normal", "clutter")
_ERROR_TICKS = ["|Δx| (mm)", "|Δy| (mm)", "|Δφ| (deg)"]


# ----------------------------------------------------------------------------------------------
# initial errors


def initial_errors(out_dir: str | Path) -> Path:
    """The 22 initial offsets of the paper's experiments, ``initial_errors.png``: two sets of 11
    runs, small (35 mm, rotations −15°…15° in 3° steps) and large (70 mm, −25°…25° in 5° steps),
    run i at angle i·360°/11 on its circle with the i-th rotation (:mod:`ravs_joint.initial`).

    Each run is a point at its offset ``(Δx, Δy)`` (mm, table plane along the camera's home x and
    y) on the 35 mm (small) or 70 mm (large) circle, with a tick along the object's rotated long
    axis and its rotation ``Δφ`` (deg) written beside it. The y axis points down as in the
    image, so a positive Δφ (from +x toward +y) turns clockwise on the page, as it does in the
    camera image.
    """
    fig, ax = subplots((7.2, 7.0))
    colors = {"small": "tab:blue", "large": "tab:orange"}
    tick = 9.0  # mm, half length of the orientation tick
    for name, (radius, rot_max, step) in SETS.items():
        c = colors.get(name, "k")
        th = np.linspace(0, 2 * np.pi, 361)
        ax.plot(radius * np.cos(th), radius * np.sin(th), ls=":", lw=0.9, color=c)
        pts = [initial_error(name, i) for i in range(RUNS_PER_SET)]
        xs, ys = [p[0] for p in pts], [p[1] for p in pts]
        ax.scatter(xs, ys, s=26, color=c, zorder=3,
                   label=f"{name}: {radius:.0f} mm, {-rot_max:+.0f}°…{rot_max:+.0f}° in {step:.0f}° steps")
        for i, (x, y, dphi) in enumerate(pts):
            a = math.radians(dphi)
            ax.plot([x - tick * math.cos(a), x + tick * math.cos(a)], [y - tick * math.sin(a), y + tick * math.sin(a)],
                    color=c, lw=2.0, solid_capstyle="round", zorder=2)
            ax.annotate("", xy=(x + tick * math.cos(a), y + tick * math.sin(a)), xytext=(x, y),
                        arrowprops=dict(arrowstyle="->", color=c, lw=1.2), zorder=2)
            theta = 2 * math.pi * i / RUNS_PER_SET
            off = 20.0 if name == "large" else 18.0
            ax.text(x + off * math.cos(theta), y + off * math.sin(theta), f"{i}: {dphi:+.0f}°", fontsize=7.5,
                    ha="center", va="center", color=c)
    ax.plot([-tick, tick], [0, 0], color="k", lw=2.0)
    ax.scatter([0], [0], marker="+", s=80, color="k", zorder=3, label="aligned pose (Δφ = 0: tick along +x)")
    ax.set_aspect("equal")
    lim = max(r for r, _, _ in SETS.values()) + 30
    ax.set_xlim(-lim, lim)
    ax.set_ylim(lim, -lim)  # y down, as in the image
    ax.set_xlabel("Δx (mm), camera x")
    ax.set_ylabel("Δy (mm), camera y (down)")
    ax.set_title("Initial errors: run i at i·360°/11 on the circle; tick and label = rotation Δφ (deg)", fontsize=9.5)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, -0.26), fontsize=8, ncol=1, frameon=False)
    fig.tight_layout()
    return save(fig, out_dir, "initial_errors")


# ----------------------------------------------------------------------------------------------
# final-error box plots


def _error_panel(ax, group: Sequence[Mapping[str, Any]], title: str, rng: np.random.Generator) -> None:
    """One panel of :func:`error_boxplots`: |Δx|, |Δy| on ``ax`` (mm), |Δφ| on a twin axis (deg)."""
    data = [np.abs([num(r.get(k)) for r in group]) for k in ("dx_mm", "dy_mm", "dphi_deg")]
    data = [d[np.isfinite(d)] for d in data]
    ax.set_title(f"{title} (n = {len(group)})", fontsize=9.5)
    ax.set_xticks([1, 2, 3], _ERROR_TICKS)
    ax.set_xlim(0.4, 3.6)
    ax.set_ylabel("final position error (mm)")
    ax.grid(axis="y", alpha=0.3)
    ax2 = ax.twinx()
    ax2.set_ylabel("final orientation error (deg)", color="tab:red")
    ax2.tick_params(axis="y", colors="tab:red")
    if not any(d.size for d in data):
        ax.text(0.5, 0.5, "no runs", transform=ax.transAxes, ha="center", va="center", color="0.4")
        return
    for pos, d, target, color in ((1, data[0], ax, "tab:blue"), (2, data[1], ax, "tab:blue"),
                                  (3, data[2], ax2, "tab:red")):
        if not d.size:
            continue
        bp = target.boxplot([d], positions=[pos], widths=0.5, patch_artist=True, showfliers=False)
        for patch in bp["boxes"]:
            patch.set(facecolor=color, alpha=0.25, edgecolor=color)
        for med in bp["medians"]:
            med.set(color=color, lw=1.8)
        target.scatter(pos + rng.uniform(-0.12, 0.12, d.size), d, s=10, color=color, alpha=0.7, zorder=3)
    ax.set_xticks([1, 2, 3], _ERROR_TICKS)  # boxplot() resets them
    ax.set_xlim(0.4, 3.6)
    ax.set_ylim(bottom=0)
    ax2.set_ylim(bottom=0)


def error_boxplots(rows: Sequence[Mapping[str, Any]], out_dir: str | Path, task: str = "dsub",
                   planner: str = "joint") -> Path:
    """Boxplots of the final |Δx|, |Δy| (mm, left axis) and |Δφ| (deg, right axis), ``errors_{task}_{planner}.png``.

    One panel per system (rows of panels, in order of appearance) and scene (normal, clutter),
    as the paper's figure: (a) UR5e normal, (b) UR5e clutter, (c) Fanuc normal, (d) Fanuc
    clutter; both initial sets pooled, each run also drawn as a dot. A scene no system ran is
    left out; an empty panel says "no runs".

    Raises:
        ValueError: no row of this task and planner.
    """
    sel = select(rows, task=task, planner=planner)
    if not sel:
        raise ValueError(f"no runs of task '{task}' with planner '{planner}'")
    systems = unique(r.get("system") for r in sel)
    scenes = [s for s in _SCENES if select(sel, scene=s)] + [s for s in unique(r.get("scene") for r in sel)
                                                            if s not in _SCENES]
    fig, axes = subplots((4.6 * len(scenes), 3.6 * len(systems)), len(systems), len(scenes), squeeze=False)
    rng = np.random.default_rng(0)
    letter = iter("abcdefghijklmnopqrstuvwxyz")
    for i, system in enumerate(systems):
        for j, scene in enumerate(scenes):
            _error_panel(axes[i, j], select(sel, system=system, scene=scene),
                         f"({next(letter)}) {system_label(rows, system)}, {scene}", rng)
    fig.suptitle(f"Final errors, task {task}, planner {planner} (small and large initial sets pooled)", fontsize=11)
    fig.tight_layout()
    return save(fig, out_dir, f"errors_{task}_{planner}")


# ----------------------------------------------------------------------------------------------
# the same run on every system


def both_systems_profiles(rows: Sequence[Mapping[str, Any]], root: str | Path, out_dir: str | Path, task: str = "dsub",
                          initial: str = "large", index: int = 8, planner: str = "joint",
                          scene: str = "normal") -> Path:
    """Ground-truth position error ‖(Δx, Δy)‖ (mm) and orientation error Δφ (deg) over time (s)
    of the same run on every system present (solid: the first system, dashed: the others),
    ``profiles_{task}_{initial}_{index}_{planner}_{scene}.png``.

    Raises:
        ValueError: no system has that run.
    """
    sel = select(rows, task=task, initial=initial, index=index, planner=planner, scene=scene)
    systems = unique(r.get("system") for r in sel)
    if not systems:
        raise ValueError(f"no run {task}/{scene}/{initial} #{index}/{planner} on any system")
    fig, (ax_p, ax_o) = subplots((8.0, 6.4), 2, 1, sharex=True)
    colors = cycle_colors()
    for k, system in enumerate(systems):
        row = select(sel, system=system)[0]
        traj = load_trajectory(root, row["run_dir"])
        t, err = traj["t"], traj["err"]
        ls = "-" if k == 0 else "--"
        label = f"{system_label(rows, system)} (T_R {1e3 * float(traj['T_R']):.0f} ms)"
        c = colors[k % len(colors)]
        ax_p.plot(t, 1e3 * np.hypot(err[:, 0], err[:, 1]), ls=ls, color=c, lw=1.5, label=label)
        ax_o.plot(t, np.rad2deg(err[:, 2]), ls=ls, color=c, lw=1.5, label=label)
    ax_p.set_ylabel("position error ‖(Δx, Δy)‖ (mm)")
    ax_o.set_ylabel("orientation error Δφ (deg)")
    ax_o.axhline(0.0, color="0.5", lw=0.8)
    ax_o.set_xlabel("time (s)")
    ax_p.set_title(f"(a) position error, {task}, {scene}, {initial} #{index}, planner {planner}", fontsize=10)
    ax_o.set_title("(b) orientation error", fontsize=10)
    for ax in (ax_p, ax_o):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8.5)
    ax_p.set_ylim(bottom=0)
    fig.tight_layout()
    return save(fig, out_dir, f"profiles_{task}_{initial}_{index_str(index)}_{planner}_{scene}")


# ----------------------------------------------------------------------------------------------
# bench transfer

#: The panels of :func:`transfer_summary`: (statistic, title, y label, value format).
_TRANSFER_PANELS = (("success", "(a) success rate", "converged runs (%)", "{:.0f}"),
                    ("mae", "(b) MAE position", "mean final ‖(Δx, Δy)‖ (mm)", "{:.3g}"),
                    ("t_r", "(c) mean t_r (runs reaching 1 px)", "t_r (s)", "{:.2f}"),
                    ("jerk", "(d) worst jerk ratio", r"max $\dddot{q}/\dddot{q}_{\max}$ over runs (unitless, log)",
                     "{:.3g}"))


def _finite_stat(fn, values: np.ndarray) -> float:
    return fn(values) if np.isfinite(values).any() else np.nan


def _transfer_stats(rows: Sequence[Mapping[str, Any]], robots: list[Any], planners: list[Any]) -> dict[Any, dict]:
    """Per planner, per robot (NaN where it has no run): runs ``n``, ``success`` (%), ``mae`` (mm),
    ``t_r`` (s, mean over ``n_tr`` runs that reached 1 px) and ``jerk`` (worst ratio)."""
    stats: dict[Any, dict[str, np.ndarray]] = {}
    for p in planners:
        st = {k: np.full(len(robots), np.nan) for k in ("success", "mae", "t_r", "jerk", "n", "n_tr")}
        for i, rb in enumerate(robots):
            g = select(rows, robot=rb, planner=p)
            if not g:
                continue
            st["n"][i] = len(g)
            st["success"][i] = 100.0 * np.mean([bool(r.get("converged")) for r in g])
            st["mae"][i] = _finite_stat(np.nanmean, np.array([math.hypot(num(r.get("dx_mm")), num(r.get("dy_mm")))
                                                              for r in g]))
            tr = np.array([num(r.get("t_r")) for r in g])
            st["n_tr"][i] = np.isfinite(tr).sum()
            st["t_r"][i] = _finite_stat(np.nanmean, tr)
            st["jerk"][i] = _finite_stat(np.nanmax, np.array([num(r.get("ratio_j")) for r in g]))
        stats[p] = st
    return stats


def _bar_labels(st: Mapping[str, np.ndarray], key: str, fmt: str) -> list[str]:
    """The labels over one planner's bars: the value, ``n/a`` for a robot without it, and for
    t_r how many runs reached 1 px when not all did."""
    labels = []
    for i, v in enumerate(st[key]):
        if not np.isfinite(v):
            labels.append("n/a" if np.isfinite(st["n"][i]) or key != "success" else "")
        elif key == "t_r" and st["n_tr"][i] < st["n"][i]:
            labels.append(f"{fmt.format(v)}\n({st['n_tr'][i]:.0f}/{st['n'][i]:.0f})")
        else:
            labels.append(fmt.format(v))
    return labels


def _transfer_panel(ax, panel: tuple[str, str, str, str], stats: Mapping[Any, Mapping[str, np.ndarray]],
                    robots: list[Any]) -> None:
    """One panel of :func:`transfer_summary`: a group of bars per robot, one bar per planner."""
    key, title, ylabel, fmt = panel
    x = np.arange(len(robots))
    width = 0.8 / max(1, len(stats))
    for k, (p, st) in enumerate(stats.items()):
        bars = ax.bar(x - 0.4 + width * (k + 0.5), np.nan_to_num(st[key], nan=0.0), width=width * 0.92, label=p)
        ax.bar_label(bars, labels=_bar_labels(st, key, fmt), fontsize=7, padding=1)
    if key == "jerk":
        ax.set_yscale("log")
        finite = [v for st in stats.values() for v in st["jerk"] if np.isfinite(v) and v > 0]
        if finite:
            ax.set_ylim(min(0.5, 0.5 * min(finite)), max(2.0, 3.0 * max(finite)))
        ax.axhline(1.0, color="tab:red", ls="--", lw=1.1, label="limit")
    elif key == "success":
        ax.set_ylim(0, 112)
    else:
        top = np.nanmax([np.nanmax(st[key]) if np.isfinite(st[key]).any() else 0.0 for st in stats.values()])
        ax.set_ylim(0, 1.25 * top if top > 0 else 1.0)
    ax.set_xticks(x, [pretty(r) for r in robots], rotation=25, ha="right", fontsize=8.5)
    ax.set_xlabel("robot")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(axis="y", alpha=0.3)


def transfer_summary(rows: Sequence[Mapping[str, Any]], out_dir: str | Path) -> Path:
    """Per robot (x) and planner (bars): success rate (% of runs converged), MAE position (mm,
    mean over runs of the final ‖(Δx, Δy)‖), mean t_r (s, over the runs that reached 1 px; the
    bar says how many did) and worst jerk ratio (max over runs of ``ratio_j``, log scale, the
    limit 1 drawn), ``transfer_summary.png``. Initial sets pooled. With no rows at all the
    figure says so (the bench calls this unguarded).
    """
    if not rows:
        fig, ax = subplots((6.0, 3.0))
        ax.text(0.5, 0.5, "bench transfer: no runs", ha="center", va="center", fontsize=12, color="0.3")
        ax.set_axis_off()
        return save(fig, out_dir, "transfer_summary")
    robots = unique(r.get("robot") for r in rows)
    planners = unique(r.get("planner") for r in rows)
    stats = _transfer_stats(rows, robots, planners)
    width_in = min(15.0, max(9.0, 0.8 * len(robots) * max(1, len(planners)) + 4.0))
    fig, axes = subplots((width_in, 8.0), 2, 2)
    for ax, panel in zip(axes.flat, _TRANSFER_PANELS):
        _transfer_panel(ax, panel, stats, robots)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    h_lim, l_lim = axes[1, 1].get_legend_handles_labels()
    handles += [h for h, lab in zip(h_lim, l_lim) if lab == "limit"]
    labels += [lab for lab in l_lim if lab == "limit"]
    fig.legend(handles, [f"planner {lab}" if lab != "limit" else "jerk limit (ratio 1)" for lab in labels],
               loc="upper center", bbox_to_anchor=(0.5, 0.955), ncol=len(labels), fontsize=9, frameon=False)
    fig.suptitle(f"Transfer to other robots: {len(rows)} runs, {len(robots)} robots, initial sets pooled; "
                 "t_r bars say (reached/runs) when not every run reached 1 px", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    return save(fig, out_dir, "transfer_summary")
