"""The figure of ``bench speed``: median t_settle against v_max per planner, beside the bound.

Rows are the sweep's results (``v_max``, the sweep's speed in m/s, and the bench's ``t_settle``,
``t_bound`` in s). One figure per robot, ``speed_ROBOT.png``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from .common import cycle_colors, num, pretty, save, select, subplots, unique


def _median(values: Sequence[float]) -> float:
    vals = [v for v in values if np.isfinite(v)]
    return float(np.median(vals)) if vals else float("nan")


def speed_curve(rows: Sequence[Mapping[str, Any]], key: str, speeds: Sequence[float]) -> tuple[list[float], list[int]]:
    """Per speed, the median of ``key`` over ``rows`` (NaN when none has it) and how many have it."""
    med, counts = [], []
    for v in speeds:
        vals = [num(r.get(key)) for r in rows if num(r.get("v_max")) == v]
        med.append(_median(vals))
        counts.append(int(np.sum(np.isfinite(vals))))
    return med, counts


def speed_figure(rows: Sequence[Mapping[str, Any]], robot: str, out_dir: str | Path) -> Path:
    """Median t_settle (s, over the runs that settled) against v_max (m/s), one line per planner,
    with the median t_bound of all the robot's runs (dashed); a point marked ``k/N`` when only k
    of its N runs settled. ``speed_ROBOT.png``."""
    rs = select(rows, robot=robot)
    speeds = sorted({num(r.get("v_max")) for r in rs})
    fig, ax = subplots((7.0, 4.5))
    for planner, color in zip(unique(r.get("planner") for r in rs), cycle_colors() * 4):
        pr = select(rs, planner=planner)
        med, counts = speed_curve(pr, "t_settle", speeds)
        ax.plot(speeds, med, "o-", color=color, label=planner)
        for v, m, k in zip(speeds, med, counts):
            n = sum(1 for r in pr if num(r.get("v_max")) == v)
            if k < n and np.isfinite(m):
                ax.annotate(f"{k}/{n}", (v, m), textcoords="offset points", xytext=(4, 4), fontsize=7, color=color)
    bound, _ = speed_curve(rs, "t_bound", speeds)
    ax.plot(speeds, bound, "k--", lw=1.5, label="t_bound (median)")
    ax.set_xlabel("v_max [m/s] (a_max, j_max, ω_max, α_max, ζ_max scaled with it)")
    ax.set_ylabel("median t_settle [s]")
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{pretty(robot)}: time to settle within 1 px and 1° against the speed limit", fontsize=10)
    fig.tight_layout()
    return save(fig, out_dir, f"speed_{robot}")


def speed_plots(rows: Sequence[Mapping[str, Any]], out_dir: str | Path) -> dict[str, Path]:
    """:func:`speed_figure` for every robot of ``rows``: name -> PNG path."""
    return {f"speed_{robot}": speed_figure(rows, robot, out_dir) for robot in unique(r.get("robot") for r in rows)}
