"""Figures of the ``bench paper`` and ``bench transfer`` reports (matplotlib, PNG, no display).

Inputs are the bench's result rows (one dict per run, the typed rows of ``results.csv``) and the
run folders below the bench output folder ``root`` (``run.json`` and ``trajectory.npz``,
DESIGN §7). Every figure function writes one PNG into ``out_dir``, closes its figure and returns
the file's :class:`~pathlib.Path`.

- :func:`initial_errors`: the 22 initial offsets of DESIGN §6 (mm, deg);
- :func:`error_boxplots`: final |Δx|, |Δy| (mm) and |Δφ| (deg) per system and scene;
- :func:`both_systems_profiles`: position and orientation error over time, one run on every system;
- :func:`run_progression`: one run's normalized directions, pixel error and ground-truth errors;
- :func:`joint_limits`: commanded joint velocity, acceleration and jerk over their limits (DESIGN §5);
- :func:`transfer_summary`: success, MAE, t_r and worst jerk ratio per robot and planner;
- :func:`all_plots`: the paper report's figures for whatever the rows hold.

SI inside, mm and degrees on the axes (DESIGN §3). Limit ratios come from
:func:`limit_ratio_series`, which uses the same finite differences as
:func:`ravs_joint.planning.limits.limit_ratios`, so a figure's maxima are the logged ones.
"""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..planning.frontend import ServoFrontEnd, ServoParams  # noqa: E402
from ..planning.limits import finite_differences  # noqa: E402
from ..servo import image_errors, normalize_direction, normalize_orientation  # noqa: E402
from .initial import RUNS_PER_SET, SETS, initial_error  # noqa: E402

log = logging.getLogger(__name__)

#: Resolution of every saved figure (dots per inch).
DPI = 110

_NAMES = {"ur5e": "UR5e", "ur5": "UR5", "ur3": "UR3", "ur10": "UR10", "lrmate200id7l": "LR Mate 200iD/7L",
          "lrmate": "LR Mate 200iD/7L", "panda": "Panda", "kinova": "Kinova JACO", "xarm7": "xArm 7", "z1": "Z1",
          "so101": "SO-101", "d435": "D435", "aca2040": "acA2040-35gc"}
_RATIO_KEYS = (("velocity", r"$\dot{q}/\dot{q}_{\max}$"), ("acceleration", r"$\ddot{q}/\ddot{q}_{\max}$"),
               ("jerk", r"$\dddot{q}/\dddot{q}_{\max}$"))
_SCENES = ("normal", "clutter")


# ----------------------------------------------------------------------------------------------
# loading and small helpers


def load_run(root: str | Path, run_dir: str | Path) -> dict[str, Any]:
    """``run.json`` of the run folder ``run_dir`` (relative to ``root``, or absolute)."""
    return json.loads((Path(root) / run_dir / "run.json").read_text())


def load_trajectory(root: str | Path, run_dir: str | Path) -> dict[str, np.ndarray]:
    """The arrays of ``trajectory.npz`` of a run folder (plain arrays, ``allow_pickle=False``)."""
    with np.load(Path(root) / run_dir / "trajectory.npz", allow_pickle=False) as npz:
        return {k: npz[k] for k in npz.files}


def limit_ratio_series(npz: Mapping[str, Any] | str | Path) -> dict[str, Any]:
    """Signed limit ratios per tick and joint of a run's commanded velocities (DESIGN §5).

    ``a_k = (q̇_k − q̇_{k−1}) / T_R`` and ``j_k = (a_k − a_{k−1}) / T_R`` with the robot at rest
    before the first tick (:func:`ravs_joint.planning.limits.finite_differences`), each divided by
    its joint's limit.

    Args:
        npz: the arrays of ``trajectory.npz`` (a mapping with ``t``, ``qd_cmd``, ``T_R``,
            ``qd_max``, ``qdd_max``, ``qddd_max``, optionally ``joint_names``) or its path.

    Returns:
        ``t`` (K,) s; ``joint_names`` (list of n str); ``velocity``, ``acceleration``, ``jerk``
        (K, n) signed ratios (1 = the limit); ``max`` {velocity, acceleration, jerk}: the worst
        ``|ratio|`` over ticks and joints (what ``limit_ratios`` reports); ``max_per_joint``
        the same per joint, (n,) each.
    """
    if isinstance(npz, (str, Path)):
        with np.load(npz, allow_pickle=False) as f:
            npz = {k: f[k] for k in f.files}
    qd = np.asarray(npz["qd_cmd"], dtype=float)
    T_R = float(np.asarray(npz["T_R"]))
    n = qd.shape[1]
    acc, jerk = finite_differences(qd, T_R)
    series = {"velocity": qd / np.asarray(npz["qd_max"], dtype=float),
              "acceleration": acc / np.asarray(npz["qdd_max"], dtype=float),
              "jerk": jerk / np.asarray(npz["qddd_max"], dtype=float)}
    names = [str(s) for s in npz["joint_names"]] if "joint_names" in npz else [f"joint {i + 1}" for i in range(n)]
    t = np.asarray(npz["t"], dtype=float) if "t" in npz else T_R * np.arange(qd.shape[0])
    per_joint = {k: (np.max(np.abs(v), axis=0) if v.shape[0] else np.zeros(n)) for k, v in series.items()}
    return {"t": t, "joint_names": names, **series, "max_per_joint": per_joint,
            "max": {k: float(np.max(v)) if v.size else 0.0 for k, v in per_joint.items()}}


def _save(fig, out_dir: str | Path, stem: str) -> Path:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{stem}.png"
    try:
        fig.savefig(path, dpi=DPI)
    finally:
        plt.close(fig)
    return path


def _num(v: Any) -> float:
    """A row value as float (None, '' and non-numbers → NaN)."""
    try:
        return float(v) if v is not None and v != "" else math.nan
    except (TypeError, ValueError):
        return math.nan


def _pretty(name: Any) -> str:
    return _NAMES.get(str(name), str(name))


def _system_label(rows: Sequence[Mapping[str, Any]], system: str) -> str:
    """``UR5e + D435`` for system ``ur5e_d435`` (from the rows' robot and camera)."""
    for r in rows:
        if r.get("system") == system and r.get("robot") and r.get("camera"):
            return f"{_pretty(r['robot'])} + {_pretty(r['camera'])}"
    return str(system)


def _unique(values: Iterable[Any]) -> list[Any]:
    """Distinct values in order of first appearance (None dropped)."""
    seen: list[Any] = []
    for v in values:
        if v is not None and v not in seen:
            seen.append(v)
    return seen


def _select(rows: Iterable[Mapping[str, Any]], **match: Any) -> list[Mapping[str, Any]]:
    """Rows whose keys equal ``match`` (an ``index`` compares as int, None matches a missing value)."""
    def same(r: Mapping[str, Any], k: str, v: Any) -> bool:
        if v is None:
            return r.get(k) is None
        if k == "index":
            try:
                return int(r.get(k)) == int(v)
            except (TypeError, ValueError):
                return False
        return r.get(k) == v
    return [r for r in rows if all(same(r, k, v) for k, v in match.items())]


def _stem(run_dir: str | Path) -> str:
    parts = [p for p in Path(run_dir).parts if p not in ("runs", "/", "..", ".")]
    return "_".join(parts) or "run"


def _index_str(v: Any) -> str:
    """A run index for file names: ``08``; ``na`` when missing."""
    try:
        return f"{int(v):02d}"
    except (TypeError, ValueError):
        return "na"


def _fmt_ratio(m: float) -> str:
    return f"{m:.3f}" if m < 100 else f"{m:.0f}"


# ----------------------------------------------------------------------------------------------
# 1. initial errors


def initial_errors(out_dir: str | Path) -> Path:
    """The 22 initial offsets of the paper's experiments (DESIGN §6), ``initial_errors.png``.

    Each run is a point at its offset ``(Δx, Δy)`` (mm, table plane along the camera's home x and
    y) on the 35 mm (small) or 70 mm (large) circle, with a tick along the object's rotated long
    axis and its rotation ``Δφ`` (deg) written beside it. The y axis points down as in the
    image, so a positive Δφ (from +x toward +y) turns clockwise on the page, as it does in the
    camera image.
    """
    fig, ax = plt.subplots(figsize=(7.2, 7.0))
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
    return _save(fig, out_dir, "initial_errors")


# ----------------------------------------------------------------------------------------------
# 2. final-error boxplots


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
    sel = _select(rows, task=task, planner=planner)
    if not sel:
        raise ValueError(f"no runs of task '{task}' with planner '{planner}'")
    systems = _unique(r.get("system") for r in sel)
    scenes = [s for s in _SCENES if _select(sel, scene=s)] + [s for s in _unique(r.get("scene") for r in sel)
                                                             if s not in _SCENES]
    fig, axes = plt.subplots(len(systems), len(scenes), figsize=(4.6 * len(scenes), 3.6 * len(systems)), squeeze=False)
    rng = np.random.default_rng(0)
    letter = iter("abcdefghijklmnopqrstuvwxyz")
    for i, system in enumerate(systems):
        for j, scene in enumerate(scenes):
            ax = axes[i, j]
            group = _select(sel, system=system, scene=scene)
            title = f"({next(letter)}) {_system_label(rows, system)}, {scene}"
            data = [np.abs([_num(r.get(k)) for r in group]) for k in ("dx_mm", "dy_mm", "dphi_deg")]
            data = [d[np.isfinite(d)] for d in data]
            ax.set_title(f"{title} (n = {len(group)})", fontsize=9.5)
            ax.set_xticks([1, 2, 3], ["|Δx| (mm)", "|Δy| (mm)", "|Δφ| (deg)"])
            ax.set_xlim(0.4, 3.6)
            ax.set_ylabel("final position error (mm)")
            ax.grid(axis="y", alpha=0.3)
            ax2 = ax.twinx()
            ax2.set_ylabel("final orientation error (deg)", color="tab:red")
            ax2.tick_params(axis="y", colors="tab:red")
            if not any(d.size for d in data):
                ax.text(0.5, 0.5, "no runs", transform=ax.transAxes, ha="center", va="center", color="0.4")
                continue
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
            ax.set_xticks([1, 2, 3], ["|Δx| (mm)", "|Δy| (mm)", "|Δφ| (deg)"])  # boxplot() resets them
            ax.set_xlim(0.4, 3.6)
            ax.set_ylim(bottom=0)
            ax2.set_ylim(bottom=0)
    fig.suptitle(f"Final errors, task {task}, planner {planner} (small and large initial sets pooled)", fontsize=11)
    fig.tight_layout()
    return _save(fig, out_dir, f"errors_{task}_{planner}")


# ----------------------------------------------------------------------------------------------
# 3. the same run on every system


def both_systems_profiles(rows: Sequence[Mapping[str, Any]], root: str | Path, out_dir: str | Path, task: str = "dsub",
                          initial: str = "large", index: int = 8, planner: str = "joint",
                          scene: str = "normal") -> Path:
    """Ground-truth position error ‖(Δx, Δy)‖ (mm) and orientation error Δφ (deg) over time (s)
    of the same run on every system present (solid: the first system, dashed: the others),
    ``profiles_{task}_{initial}_{index}_{planner}_{scene}.png``.

    Raises:
        ValueError: no system has that run.
    """
    sel = _select(rows, task=task, initial=initial, index=index, planner=planner, scene=scene)
    systems = _unique(r.get("system") for r in sel)
    if not systems:
        raise ValueError(f"no run {task}/{scene}/{initial} #{index}/{planner} on any system")
    fig, (ax_p, ax_o) = plt.subplots(2, 1, figsize=(8.0, 6.4), sharex=True)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, system in enumerate(systems):
        row = _select(sel, system=system)[0]
        traj = load_trajectory(root, row["run_dir"])
        t, err = traj["t"], traj["err"]
        ls = "-" if k == 0 else "--"
        label = f"{_system_label(rows, system)} (T_R {1e3 * float(traj['T_R']):.0f} ms)"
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
    return _save(fig, out_dir, f"profiles_{task}_{initial}_{_index_str(index)}_{planner}_{scene}")


# ----------------------------------------------------------------------------------------------
# 4. one run's progression


def detection_series(run: Mapping[str, Any], traj: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """What the servo front end saw at each detection of a run.

    The target ξ is ``task.target_px`` (null: the image centre ``(width/2, height/2)``), the
    target orientation ``task.phi_target`` (rad) over ``task.symmetry_period``; ``U_r`` (px) and
    ``U_phi`` (rad) from ``servo``. Lost detections (NaN rows of ``det_obb``) are NaN.

    Returns:
        ``t`` (M,) s; ``r_n`` (M, 2) and ``phi_n`` (M,) the normalized direction and orientation
        (eq. 2, 3); ``r_nf`` (M, 2) and ``phi_nf`` (M,) the same after the moving average the
        planner used (a lost detection pushes zeros); ``px`` (M,) ‖ξ − c‖ in px.
    """
    cam, task, servo = run["camera"], run["task"], run["servo"]
    target = (np.asarray(task["target_px"], dtype=float) if task.get("target_px") is not None
              else np.array([cam["width"] / 2.0, cam["height"] / 2.0]))
    phi_t = float(task.get("phi_target") or 0.0)
    period = float(task.get("symmetry_period") or np.pi)
    params = ServoParams.from_config(servo)
    front = ServoFrontEnd(params)
    det_t = np.asarray(traj["det_t"], dtype=float).reshape(-1)
    obb = np.asarray(traj["det_obb"], dtype=float).reshape(-1, 6)
    m = det_t.size
    out = {"t": det_t, "r_n": np.full((m, 2), np.nan), "phi_n": np.full(m, np.nan), "r_nf": np.zeros((m, 2)),
           "phi_nf": np.zeros(m), "px": np.full(m, np.nan)}
    for k in range(m):
        cx, cy, _, _, angle, _ = obb[k]
        if not (np.isfinite(cx) and np.isfinite(cy) and np.isfinite(angle)):
            out["r_nf"][k], out["phi_nf"][k], _ = front.update(None)
            continue
        e = image_errors(np.array([cx, cy]), angle, target, phi_t, period)
        out["r_n"][k] = normalize_direction(e.r, params.U_r, params.aligned_tol_px)
        out["phi_n"][k] = normalize_orientation(e.e_phi, params.U_phi, params.aligned_tol_rad)
        out["px"][k] = float(np.hypot(*e.r))
        out["r_nf"][k], out["phi_nf"][k], _ = front.update(e)
    return out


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
    t, err = traj["t"], traj["err"]
    lost = ~np.isfinite(det["px"])
    fig, axes = plt.subplots(3, 2, figsize=(11.0, 9.0), sharex=True)
    (ax_a, ax_b), (ax_c, ax_d), (ax_e, ax_f) = axes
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
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    robot = run.get("robot", {}).get("name", "?")
    ini = run.get("initial", {})
    fig.suptitle(f"{_pretty(robot)} + {_pretty(run['camera'].get('name', '?'))}, {run['task'].get('name')}, "
                 f"{run.get('scene', {}).get('name')}, {ini.get('set')} #{ini.get('index')} "
                 f"({ini.get('dx_mm', math.nan):.1f} mm, {ini.get('dy_mm', math.nan):.1f} mm, "
                 f"{ini.get('dphi_deg', math.nan):+.0f}°), planner {run.get('planner', {}).get('name')}", fontsize=10.5)
    fig.tight_layout()
    return _save(fig, out_dir, f"progression_{name or _stem(run_dir)}")


# ----------------------------------------------------------------------------------------------
# 5. joint limits


def joint_limits_figure(root: str | Path, run_dirs: Mapping[str, str | Path]):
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
    fig, axes = plt.subplots(3, len(planners), figsize=(5.2 * len(planners), 8.6), squeeze=False, sharex="col")
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, (key, sym) in enumerate(_RATIO_KEYS):
        worst = max(s["max"][key] for s in series.values())
        symlog = worst > 2.0
        for j, p in enumerate(planners):
            s = series[p]
            ax = axes[i, j]
            ax.axhspan(-1.0, 1.0, color="tab:green", alpha=0.07, lw=0)
            for k, jn in enumerate(s["joint_names"]):
                ax.plot(s["t"], s[key][:, k], lw=0.9, color=colors[k % len(colors)], label=jn)
            ax.axhline(1.0, color="tab:red", ls="--", lw=1.1, label="limit ±1")
            ax.axhline(-1.0, color="tab:red", ls="--", lw=1.1)
            m = s["max"][key]
            flag = "  (EXCEEDED)" if m > 1.0 + 1e-6 else ""
            ax.set_title(f"{p}: max |{sym}| = {_fmt_ratio(m)}{flag}", fontsize=10,
                         color="tab:red" if flag else "black")
            if symlog:
                ax.set_yscale("symlog", linthresh=1.0, linscale=1.0)
                ax.set_ylim(-1.6 * worst, 1.6 * worst)
                ax.set_ylabel(f"{key} ratio {sym} (unitless)\nsymlog: linear in ±1, log beyond", fontsize=9)
            else:
                lim = 1.15 * max(1.0, worst)
                ax.set_ylim(-lim, lim)
                ax.set_ylabel(f"{key} ratio {sym} (unitless)", fontsize=9)
            ax.grid(alpha=0.3)
            if i == 2:
                ax.set_xlabel("time (s)")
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
    stem = name or "_".join(_stem(d) for d in list(run_dirs.values())[:1]) or "run"
    return _save(fig, out_dir, f"joint_limits_{stem}")


# ----------------------------------------------------------------------------------------------
# 6. bench transfer


def transfer_summary(rows: Sequence[Mapping[str, Any]], out_dir: str | Path) -> Path:
    """Per robot (x) and planner (bars): success rate (% of runs converged), MAE position (mm,
    mean over runs of the final ‖(Δx, Δy)‖), mean t_r (s, over the runs that reached 1 px; the
    bar says how many did) and worst jerk ratio (max over runs of ``ratio_j``, log scale, the
    limit 1 drawn), ``transfer_summary.png``. Initial sets pooled. With no rows at all the
    figure says so (the bench calls this unguarded).
    """
    if not rows:
        fig, ax = plt.subplots(figsize=(6.0, 3.0))
        ax.text(0.5, 0.5, "bench transfer: no runs", ha="center", va="center", fontsize=12, color="0.3")
        ax.set_axis_off()
        return _save(fig, out_dir, "transfer_summary")
    robots = _unique(r.get("robot") for r in rows)
    planners = _unique(r.get("planner") for r in rows)
    stats: dict[str, dict[str, np.ndarray]] = {}
    for p in planners:
        st = {k: np.full(len(robots), np.nan) for k in ("success", "mae", "t_r", "jerk", "n", "n_tr")}
        for i, rb in enumerate(robots):
            g = _select(rows, robot=rb, planner=p)
            if not g:
                continue
            st["n"][i] = len(g)
            st["success"][i] = 100.0 * np.mean([bool(r.get("converged")) for r in g])
            pos = np.array([math.hypot(_num(r.get("dx_mm")), _num(r.get("dy_mm"))) for r in g])
            st["mae"][i] = np.nanmean(pos) if np.isfinite(pos).any() else np.nan
            tr = np.array([_num(r.get("t_r")) for r in g])
            st["n_tr"][i] = np.isfinite(tr).sum()
            st["t_r"][i] = np.nanmean(tr) if np.isfinite(tr).any() else np.nan
            rj = np.array([_num(r.get("ratio_j")) for r in g])
            st["jerk"][i] = np.nanmax(rj) if np.isfinite(rj).any() else np.nan
        stats[p] = st
    width_in = min(15.0, max(9.0, 0.8 * len(robots) * max(1, len(planners)) + 4.0))
    fig, axes = plt.subplots(2, 2, figsize=(width_in, 8.0))
    x = np.arange(len(robots))
    width = 0.8 / max(1, len(planners))
    panels = (("success", "(a) success rate", "converged runs (%)", "{:.0f}"),
              ("mae", "(b) MAE position", "mean final ‖(Δx, Δy)‖ (mm)", "{:.3g}"),
              ("t_r", "(c) mean t_r (runs reaching 1 px)", "t_r (s)", "{:.2f}"),
              ("jerk", "(d) worst jerk ratio", r"max $\dddot{q}/\dddot{q}_{\max}$ over runs (unitless, log)", "{:.3g}"))
    for ax, (key, title, ylabel, fmt) in zip(axes.flat, panels):
        for k, p in enumerate(planners):
            vals = stats[p][key]
            xs = x - 0.4 + width * (k + 0.5)
            bars = ax.bar(xs, np.nan_to_num(vals, nan=0.0), width=width * 0.92, label=p)
            labels = []
            for i, v in enumerate(vals):
                if not np.isfinite(v):
                    labels.append("n/a" if np.isfinite(stats[p]["n"][i]) or key != "success" else "")
                elif key == "t_r" and stats[p]["n_tr"][i] < stats[p]["n"][i]:
                    labels.append(f"{fmt.format(v)}\n({stats[p]['n_tr'][i]:.0f}/{stats[p]['n'][i]:.0f})")
                else:
                    labels.append(fmt.format(v))
            ax.bar_label(bars, labels=labels, fontsize=7, padding=1)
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
        ax.set_xticks(x, [_pretty(r) for r in robots], rotation=25, ha="right", fontsize=8.5)
        ax.set_xlabel("robot")
        ax.set_ylabel(ylabel)
        ax.set_title(title, fontsize=10)
        ax.grid(axis="y", alpha=0.3)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    h_lim, l_lim = axes[1, 1].get_legend_handles_labels()
    handles += [h for h, lab in zip(h_lim, l_lim) if lab == "limit"]
    labels += [lab for lab in l_lim if lab == "limit"]
    fig.legend(handles, [f"planner {lab}" if lab != "limit" else "jerk limit (ratio 1)" for lab in labels],
               loc="upper center", bbox_to_anchor=(0.5, 0.955), ncol=len(labels), fontsize=9, frameon=False)
    fig.suptitle(f"Transfer to other robots: {len(rows)} runs, {len(robots)} robots, initial sets pooled; "
                 "t_r bars say (reached/runs) when not every run reached 1 px", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    return _save(fig, out_dir, "transfer_summary")


# ----------------------------------------------------------------------------------------------
# 7. the paper report


def pick_run(rows: Sequence[Mapping[str, Any]]) -> Mapping[str, Any] | None:
    """The run shown in the progression and joint-limit figures: the first system, dsub, large,
    index 8, normal scene, joint planner, each preference dropped when no row meets it."""
    cand = [r for r in rows if r.get("run_dir")]
    if not cand:
        return None
    prefs = (("system", cand[0].get("system")), ("task", "dsub"), ("initial", "large"), ("index", 8),
             ("scene", "normal"), ("planner", "joint"))
    for key, value in prefs:
        sub = _select(cand, **{key: value})
        if sub:
            cand = sub
    return cand[0]


def all_plots(rows: Sequence[Mapping[str, Any]], root: str | Path, out_dir: str | Path) -> dict[str, Path]:
    """The paper report's figures 1–5 for whatever the rows hold; name → PNG path.

    - ``initial_errors``;
    - ``errors_{task}_{planner}`` for every task and planner present;
    - ``profiles_{planner}``: the chosen run (see below) on every system, for every planner;
    - ``progression`` and ``joint_limits`` of the chosen run (:func:`pick_run`), the latter with
      every planner that ran that same run.

    A group with no rows is skipped; a figure whose run files are missing or unreadable is
    skipped with a warning in the log. Never raises for missing data.
    """
    out: dict[str, Path] = {}

    def attempt(key: str, fn, *args, **kwargs) -> None:
        try:
            out[key] = fn(*args, **kwargs)
        except (OSError, ValueError, KeyError, TypeError, IndexError) as exc:
            plt.close("all")
            log.warning("plot %s skipped: %s: %s", key, type(exc).__name__, exc)

    rows = list(rows or [])
    attempt("initial_errors", initial_errors, out_dir)
    for task in _unique(r.get("task") for r in rows):
        for planner in _unique(r.get("planner") for r in _select(rows, task=task)):
            attempt(f"errors_{task}_{planner}", error_boxplots, rows, out_dir, task=task, planner=planner)
    # the figures below read run folders: only rows whose files are there
    files = [r for r in rows if r.get("run_dir") and (Path(root) / str(r["run_dir"]) / "trajectory.npz").is_file()
             and (Path(root) / str(r["run_dir"]) / "run.json").is_file()]
    if len(files) < len(rows):
        log.warning("%d of %d runs have no run.json/trajectory.npz below %s: left out of the run figures",
                    len(rows) - len(files), len(rows), root)
    chosen = pick_run(files)
    if chosen is None:
        return out
    spec = {k: chosen.get(k) for k in ("task", "initial", "index", "scene")}
    for planner in _unique(r.get("planner") for r in _select(files, **spec)):
        attempt(f"profiles_{planner}", both_systems_profiles, files, root, out_dir, task=spec["task"],
                initial=spec["initial"], index=spec["index"], planner=planner, scene=spec["scene"])
    stem = f"{chosen.get('system')}_{spec['task']}_{spec['scene']}_{spec['initial']}_{_index_str(spec['index'])}"
    attempt("progression", run_progression, root, chosen["run_dir"], out_dir, name=f"{stem}_{chosen.get('planner')}")
    same = _select(files, system=chosen.get("system"), **spec)
    dirs = {}
    for r in same:
        if r.get("run_dir") and r.get("planner") not in dirs:
            dirs[r.get("planner")] = r["run_dir"]
    order = {"cartesian": 0, "joint": 1}
    dirs = dict(sorted(dirs.items(), key=lambda kv: order.get(str(kv[0]), 2)))
    if dirs:
        attempt("joint_limits", joint_limits, root, dirs, out_dir, name=stem)
    return out
