"""Figures of one run: its progression (what the detector saw, the pixel and ground-truth
errors) and its joint limits (commanded joint velocity, acceleration and jerk over each joint's
limit, one column per planner that ran it).

Every function reads the run folders below the bench output folder ``root``, writes one PNG into
``out_dir`` and returns its path.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from matplotlib.figure import Figure

from .common import cycle_colors, fmt_ratio, pretty, run_stem, save, subplots
from .runs import detection_series, limit_ratio_series, load_run, load_trajectory

_RATIO_KEYS = (("velocity", r"$\dot{q}/\dot{q}_{\max}$"), ("acceleration", r"$\ddot{q}/\ddot{q}_{\max}$"),
               ("jerk", r"$\dddot{q}/\dddot{q}_{\max}$"))


# ----------------------------------------------------------------------------------------------
# one run's progression


def _direction_panels(axes, det: Mapping[str, np.ndarray], run: Mapping[str, Any]) -> None:
    """Panels (a)–(c): the normalized x, y direction and orientation, each detection and the moving average."""
    ax_a, ax_b, ax_c = axes
    lost = ~np.isfinite(det["px"])
    n = int(run["servo"].get("N", 5))
    for ax, raw, filt, lab in ((ax_a, det["r_n"][:, 0], det["r_nf"][:, 0], "r_n,x"),
                               (ax_b, det["r_n"][:, 1], det["r_nf"][:, 1], "r_n,y"),
                               (ax_c, det["phi_n"], det["phi_nf"], "φ_n")):
        ax.plot(det["t"], raw, ".", ms=2.5, color="tab:blue", label=f"{lab}, each detection")
        ax.plot(det["t"], filt, "-", lw=1.3, color="tab:orange", label=f"moving average (N = {n})")
        if lost.any():
            ax.plot(det["t"][lost], np.zeros(lost.sum()), "x", ms=4, color="tab:red", label="detection lost")
        ax.set_ylim(-1.1, 1.1)
        ax.set_ylabel(f"{lab} (unitless)")
        ax.legend(fontsize=7.5, loc="upper right")
    U_r, U_phi = float(run["servo"]["U_r"]), float(run["servo"]["U_phi"])
    ax_a.set_title(f"(a) normalized x direction (U_r = {U_r:g} px)", fontsize=10)
    ax_b.set_title("(b) normalized y direction", fontsize=10)
    ax_c.set_title(f"(c) normalized orientation (U_φ = {math.degrees(U_phi):.1f}°)", fontsize=10)


def _error_panels(axes, det: Mapping[str, np.ndarray], traj: Mapping[str, np.ndarray],
                  run: Mapping[str, Any]) -> None:
    """Panels (d)–(f): the pixel error (px, log), the ground-truth position (mm) and orientation (deg) errors."""
    ax_d, ax_e, ax_f = axes
    t, err = traj["t"], traj["err"]
    U_r = float(run["servo"]["U_r"])
    px = np.where(det["px"] > 0, det["px"], np.nan)
    ax_d.semilogy(det["t"], px, "-", lw=1.2, color="tab:purple", label="‖ξ − c‖, detections")
    ax_d.axhline(1.0, color="0.4", ls="--", lw=0.9, label="1 px")
    ax_d.axhline(U_r, color="tab:green", ls=":", lw=0.9, label=f"U_r = {U_r:g} px")
    ax_d.set_ylabel("pixel error (px, log)")
    ax_d.set_title("(d) pixel error, OBB centre to target", fontsize=10)
    ax_e.plot(t, 1e3 * err[:, 0], lw=1.3, label="Δx")
    ax_e.plot(t, 1e3 * err[:, 1], lw=1.3, label="Δy")
    ax_e.axhline(0.0, color="0.5", lw=0.8)
    ax_e.set_ylabel("position error (mm)")
    ax_e.set_title("(e) position error, ground truth", fontsize=10)
    ax_f.plot(t, np.rad2deg(err[:, 2]), lw=1.3, color="tab:red", label="Δφ")
    ax_f.axhline(0.0, color="0.5", lw=0.8)
    ax_f.set_ylabel("orientation error (deg)")
    ax_f.set_title("(f) orientation error, ground truth", fontsize=10)
    t_r, t_phi = run.get("t_r"), run.get("t_phi")
    if t_r is not None:
        for ax in (ax_d, ax_e):
            ax.axvline(float(t_r), color="k", ls="-.", lw=0.9, label=f"t_r = {float(t_r):.2f} s")
    if t_phi is not None:
        ax_f.axvline(float(t_phi), color="k", ls="-.", lw=0.9, label=f"t_φ = {float(t_phi):.2f} s")
    for ax in (ax_d, ax_e, ax_f):
        ax.legend(fontsize=7.5, loc="best")


def _progression_title(run: Mapping[str, Any]) -> str:
    """System, task, scene, initial error and planner of a run, from its ``run.json``."""
    robot = run.get("robot", {}).get("name", "?")
    ini = run.get("initial", {})
    return (f"{pretty(robot)} + {pretty(run['camera'].get('name', '?'))}, {run['task'].get('name')}, "
            f"{run.get('scene', {}).get('name')}, {ini.get('set')} #{ini.get('index')} "
            f"({ini.get('dx_mm', math.nan):.1f} mm, {ini.get('dy_mm', math.nan):.1f} mm, "
            f"{ini.get('dphi_deg', math.nan):+.0f}°), planner {run.get('planner', {}).get('name')}")


def run_progression(root: str | Path, run_dir: str | Path, out_dir: str | Path, name: str | None = None) -> Path:
    """One run's progression, as the paper's figure, ``progression_{name or run_dir}.png``.

    (a) normalized x direction r_n,x, (b) normalized y direction r_n,y, (c) normalized
    orientation φ_n (all unitless, from the detections: each detection's value and the moving
    average the planner used), (d) pixel error ‖ξ − c‖ between the OBB centre and the target (px,
    log scale, from the detections), (e) ground-truth position error Δx, Δy (mm), (f)
    ground-truth orientation error Δφ (deg); t_r and t_φ from run.json marked when reached.
    Time in s.
    """
    run = load_run(root, run_dir)
    traj = load_trajectory(root, run_dir)
    det = detection_series(run, traj)
    fig, axes = subplots((11.0, 9.0), 3, 2, sharex=True)
    (ax_a, ax_b), (ax_c, ax_d), (ax_e, ax_f) = axes
    _direction_panels((ax_a, ax_b, ax_c), det, run)
    _error_panels((ax_d, ax_e, ax_f), det, traj, run)
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    fig.suptitle(_progression_title(run), fontsize=10.5)
    fig.tight_layout()
    return save(fig, out_dir, f"progression_{name or run_stem(run_dir)}")


# ----------------------------------------------------------------------------------------------
# joint limits


def _limit_panel(ax, s: Mapping[str, Any], planner: str, key: str, sym: str, worst: float, colors: list[str]) -> None:
    """One panel of :func:`joint_limits_figure`: one ratio of one planner's run, a line per joint.

    ``worst`` is the row's worst ratio over every planner: above 2 the y axis is symlog."""
    ax.axhspan(-1.0, 1.0, color="tab:green", alpha=0.07, lw=0)
    for k, jn in enumerate(s["joint_names"]):
        ax.plot(s["t"], s[key][:, k], lw=0.9, color=colors[k % len(colors)], label=jn)
    ax.axhline(1.0, color="tab:red", ls="--", lw=1.1, label="limit ±1")
    ax.axhline(-1.0, color="tab:red", ls="--", lw=1.1)
    m = s["max"][key]
    flag = "  (EXCEEDED)" if m > 1.0 + 1e-6 else ""
    ax.set_title(f"{planner}: max |{sym}| = {fmt_ratio(m)}{flag}", fontsize=10, color="tab:red" if flag else "black")
    if worst > 2.0:
        ax.set_yscale("symlog", linthresh=1.0, linscale=1.0)
        ax.set_ylim(-1.6 * worst, 1.6 * worst)
        ax.set_ylabel(f"{key} ratio {sym} (unitless)\nsymlog: linear in ±1, log beyond", fontsize=9)
    else:
        lim = 1.15 * max(1.0, worst)
        ax.set_ylim(-lim, lim)
        ax.set_ylabel(f"{key} ratio {sym} (unitless)", fontsize=9)
    ax.grid(alpha=0.3)


def joint_limits_figure(root: str | Path, run_dirs: Mapping[str, str | Path]) -> tuple[Figure, dict[str, dict]]:
    """The figure of :func:`joint_limits` (not saved) and the maxima in its titles.

    Returns:
        ``(fig, maxima)``: ``maxima[planner]`` = ``limit_ratio_series(...)["max"]``
        ({velocity, acceleration, jerk}, unitless ratios, 1 = the limit).

    Raises:
        ValueError: ``run_dirs`` is empty.
    """
    if not run_dirs:
        raise ValueError("joint_limits: no runs given")
    series = {p: limit_ratio_series(load_trajectory(root, d)) for p, d in run_dirs.items()}
    planners = list(series)
    fig, axes = subplots((5.2 * len(planners), 8.6), 3, len(planners), squeeze=False, sharex="col")
    colors = cycle_colors()
    for i, (key, sym) in enumerate(_RATIO_KEYS):
        worst = max(s["max"][key] for s in series.values())
        for j, p in enumerate(planners):
            _limit_panel(axes[i, j], series[p], p, key, sym, worst, colors)
            if i == 2:
                axes[i, j].set_xlabel("time (s)")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 8), fontsize=8.5, frameon=False)
    fig.suptitle("Commanded joint velocity, acceleration and jerk over each joint's limit "
                 "\n(a_k = (q̇_k − q̇_k−1) / T_R, j_k = (a_k − a_k−1) / T_R, at rest before the first tick)", fontsize=10.5)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return fig, {p: dict(s["max"]) for p, s in series.items()}


def joint_limits(root: str | Path, run_dirs: Mapping[str, str | Path], out_dir: str | Path,
                 name: str | None = None) -> Path:
    """Joint velocity, acceleration and jerk ratios (unitless, 1 = the limit) over time (s), one
    line per joint, ``joint_limits_{name}.png``.

    A grid of 3 rows (velocity, acceleration, jerk) × one column per planner of ``run_dirs``
    ({planner: run folder}, normally the same run planned each way), the limit ±1 dashed and
    shaded, the worst ratio (:func:`limit_ratio_series`, as ``limit_ratios`` logs it) in each
    title. A row whose worst ratio exceeds 2 (the Cartesian planner's jerk reaches 20–500×) has a
    symlog y axis, linear within ±1, so the limit band stays readable; the axis label says so.
    """
    fig, _ = joint_limits_figure(root, run_dirs)
    stem = name or "_".join(run_stem(d) for d in list(run_dirs.values())[:1]) or "run"
    return save(fig, out_dir, f"joint_limits_{stem}")
