"""Figures of the ``bench paper`` and ``bench transfer`` reports (matplotlib, PNG, no display).

Inputs are the bench's result rows (one dict per run, the typed rows of ``results.csv``) and the
run folders below the bench output folder ``root`` (each with the ``run.json`` and
``trajectory.npz`` that ``run_servo`` writes). Every figure function writes one PNG into
``out_dir`` and returns the file's :class:`~pathlib.Path`. Figures are drawn on their own Agg
canvas, without pyplot: importing this package chooses no backend and changes no global state.

- :func:`initial_errors`: the 22 initial offsets of the paper's experiments, two sets of 11
  (35 mm and 70 mm from the aligned pose, with rotations) (mm, deg);
- :func:`error_boxplots`: final |Δx|, |Δy| (mm) and |Δφ| (deg) per system and scene;
- :func:`both_systems_profiles`: position and orientation error over time, one run on every system;
- :func:`run_progression`: one run's normalized directions, pixel error and ground-truth errors;
- :func:`joint_limits`: commanded joint velocity, acceleration and jerk over their limits;
- :func:`transfer_summary`: success, MAE, t_r and worst jerk ratio per robot and planner;
- :func:`speed_plots`: ``bench speed``'s median t_settle against v_max per planner and robot;
- :func:`all_plots`: the paper report's figures for whatever the rows hold (a failing figure
  raises :class:`FigureError`).

SI units inside (m, rad, s), mm and degrees on the axes. Limit ratios come from
:func:`limit_ratio_series`: per tick and joint, the commanded joint velocity and its finite
differences (acceleration, jerk) over the joint's limit, the same finite differences as
:func:`ravs_joint.planning.limits.limit_ratios`, so a figure's maxima are the logged ones.

Modules: :mod:`.runs` reads run folders (and the limit-ratio and detection series),
:mod:`.grid` draws the figures over the grid of runs, :mod:`.per_run` those of one run,
:mod:`.report_figures` makes the paper report's set, :mod:`.common` is what they share.
"""

from __future__ import annotations

from .common import DPI
from .grid import both_systems_profiles, error_boxplots, initial_errors, transfer_summary
from .per_run import joint_limits, joint_limits_figure, run_progression
from .report_figures import FigureError, all_plots, pick_run
from .runs import detection_series, limit_ratio_series, load_run, load_trajectory
from .speed import speed_figure, speed_plots

__all__ = ["DPI", "FigureError", "all_plots", "both_systems_profiles", "detection_series", "error_boxplots",
           "initial_errors", "joint_limits", "joint_limits_figure", "limit_ratio_series", "load_run", "load_trajectory",
           "pick_run", "run_progression", "speed_figure", "speed_plots", "transfer_summary"]
