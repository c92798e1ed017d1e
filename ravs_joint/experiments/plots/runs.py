"""What the figures read from a run folder: ``run.json``, ``trajectory.npz``, and the series
derived from them (limit ratios per tick, what the servo front end saw at each detection).

A run folder is what ``run_servo(cfg, out=...)`` writes: ``run.json`` (the resolved
configuration and the run's summary) and ``trajectory.npz`` (plain arrays per tick and per
detection). Limit ratios: per tick and joint, the commanded joint velocity and its finite
differences (acceleration, jerk) divided by that joint's limit; the maximum over ticks of their
magnitude is what ``run.json``'s ``limit_ratios`` logs (> 1 + 1e-6 means a limit was broken).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ...planning.frontend import ServoFrontEnd, ServoParams
from ...planning.limits import finite_differences
from ...servo import image_errors, normalize_direction, normalize_orientation


def load_run(root: str | Path, run_dir: str | Path) -> dict[str, Any]:
    """``run.json`` of the run folder ``run_dir`` (relative to ``root``, or absolute)."""
    return json.loads((Path(root) / run_dir / "run.json").read_text())


def load_trajectory(root: str | Path, run_dir: str | Path) -> dict[str, np.ndarray]:
    """The arrays of ``trajectory.npz`` of a run folder (plain arrays, ``allow_pickle=False``)."""
    with np.load(Path(root) / run_dir / "trajectory.npz", allow_pickle=False) as npz:
        return {k: npz[k] for k in npz.files}


def limit_ratio_series(npz: Mapping[str, Any] | str | Path) -> dict[str, Any]:
    """Signed limit ratios per tick and joint of a run's commanded velocities: each of the
    commanded joint velocity, its acceleration and its jerk divided by the joint's limit.

    ``a_k = (q̇_k − q̇_{k−1}) / T_R`` and ``j_k = (a_k − a_{k−1}) / T_R`` with the robot at rest
    before the first tick (:func:`ravs_joint.planning.limits.finite_differences`, the same
    differences as :func:`ravs_joint.planning.limits.limit_ratios`, so a figure's maxima are the
    logged ones), each divided by its joint's limit.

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
            out["r_nf"][k], out["phi_nf"][k] = front.update(None)[:2]
            continue
        e = image_errors(np.array([cx, cy]), angle, target, phi_t, period)
        out["r_n"][k] = normalize_direction(e.r, params.U_r, params.aligned_tol_px)
        out["phi_n"][k] = normalize_orientation(e.e_phi, params.U_phi, params.aligned_tol_rad)
        out["px"][k] = float(np.hypot(*e.r))
        out["r_nf"][k], out["phi_nf"][k] = front.update(e)[:2]
    return out
