"""The figures of the ``bench paper`` report, for whatever the result rows hold.

Every figure is required: one that fails raises :class:`FigureError` naming it, so a report is
never written without one of its figures (the command then exits non-zero with the traceback).
Only data that is not there is left out: a group with no rows, a run whose folder has no
``run.json`` or ``trajectory.npz`` (logged).
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from .common import index_str, select, unique
from .grid import both_systems_profiles, error_boxplots, initial_errors
from .per_run import joint_limits, run_progression

log = logging.getLogger(__name__)


class FigureError(RuntimeError):
    """A figure of the report could not be made; the message names it, the cause is chained."""


def _make(out: dict[str, Path], key: str, fn: Callable[..., Path], *args: Any, **kwargs: Any) -> None:
    """``out[key] = fn(*args, **kwargs)``; any error becomes a :class:`FigureError` naming ``key``."""
    try:
        out[key] = fn(*args, **kwargs)
    except Exception as exc:
        name = getattr(fn, "__name__", repr(fn))
        raise FigureError(f"figure '{key}' ({name}) failed: {type(exc).__name__}: {exc}") from exc


def pick_run(rows: Sequence[Mapping[str, Any]]) -> Mapping[str, Any] | None:
    """The run shown in the progression and joint-limit figures: the first system, dsub, large,
    index 8, normal scene, joint planner, each preference dropped when no row meets it."""
    cand = [r for r in rows if r.get("run_dir")]
    if not cand:
        return None
    prefs = (("system", cand[0].get("system")), ("task", "dsub"), ("initial", "large"), ("index", 8),
             ("scene", "normal"), ("planner", "joint"))
    for key, value in prefs:
        sub = select(cand, **{key: value})
        if sub:
            cand = sub
    return cand[0]


def _with_run_files(rows: Sequence[Mapping[str, Any]], root: str | Path) -> list[Mapping[str, Any]]:
    """The rows whose run folder below ``root`` has ``run.json`` and ``trajectory.npz`` (the others logged)."""
    files = [r for r in rows if r.get("run_dir") and (Path(root) / str(r["run_dir"]) / "trajectory.npz").is_file()
             and (Path(root) / str(r["run_dir"]) / "run.json").is_file()]
    if len(files) < len(rows):
        log.warning("%d of %d runs have no run.json/trajectory.npz below %s: left out of the run figures",
                    len(rows) - len(files), len(rows), root)
    return files


def _same_run_dirs(files: Sequence[Mapping[str, Any]], chosen: Mapping[str, Any],
                   spec: Mapping[str, Any]) -> dict[Any, Any]:
    """{planner: run folder} of the chosen run on its system, every planner that ran it, cartesian first."""
    dirs: dict[Any, Any] = {}
    for r in select(files, system=chosen.get("system"), **spec):
        if r.get("run_dir") and r.get("planner") not in dirs:
            dirs[r.get("planner")] = r["run_dir"]
    order = {"cartesian": 0, "joint": 1}
    return dict(sorted(dirs.items(), key=lambda kv: order.get(str(kv[0]), 2)))


def _run_figures(out: dict[str, Path], files: Sequence[Mapping[str, Any]], chosen: Mapping[str, Any],
                 root: str | Path, out_dir: str | Path) -> None:
    """The figures that read run folders: profiles per planner, progression and joint limits of ``chosen``."""
    spec = {k: chosen.get(k) for k in ("task", "initial", "index", "scene")}
    for planner in unique(r.get("planner") for r in select(files, **spec)):
        _make(out, f"profiles_{planner}", both_systems_profiles, files, root, out_dir, task=spec["task"],
              initial=spec["initial"], index=spec["index"], planner=planner, scene=spec["scene"])
    stem = f"{chosen.get('system')}_{spec['task']}_{spec['scene']}_{spec['initial']}_{index_str(spec['index'])}"
    _make(out, "progression", run_progression, root, chosen["run_dir"], out_dir, name=f"{stem}_{chosen.get('planner')}")
    dirs = _same_run_dirs(files, chosen, spec)
    if dirs:
        _make(out, "joint_limits", joint_limits, root, dirs, out_dir, name=stem)


def all_plots(rows: Sequence[Mapping[str, Any]], root: str | Path, out_dir: str | Path) -> dict[str, Path]:
    """The paper report's figures 1–5 for whatever the rows hold; name → PNG path.

    - ``initial_errors``;
    - ``errors_{task}_{planner}`` for every task and planner present;
    - ``profiles_{planner}``: the chosen run (see below) on every system, for every planner;
    - ``progression`` and ``joint_limits`` of the chosen run (:func:`pick_run`), the latter with
      every planner that ran that same run.

    A group with no rows is skipped, and so are runs whose folder below ``root`` lacks
    ``run.json`` or ``trajectory.npz`` (with a warning in the log).

    Raises:
        FigureError: a figure failed (the message names it; the original error is its cause).
    """
    out: dict[str, Path] = {}
    rows = list(rows or [])
    _make(out, "initial_errors", initial_errors, out_dir)
    for task in unique(r.get("task") for r in rows):
        for planner in unique(r.get("planner") for r in select(rows, task=task)):
            _make(out, f"errors_{task}_{planner}", error_boxplots, rows, out_dir, task=task, planner=planner)
    files = _with_run_files(rows, root)
    chosen = pick_run(files)
    if chosen is not None:
        _run_figures(out, files, chosen, root, out_dir)
    return out
