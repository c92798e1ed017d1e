"""How a run is judged: final errors, times to the target, the time bound, limit ratios.

Errors are the ground truth in the table plane: Δx, Δy (mm) between the object's centre and the
point imaged at ξ, Δφ (deg) the object's yaw error about the optical axis, and the pixel
distance. ``t_r`` is the first time the pixel error is ≤ 1 px, ``t_φ`` the first time |Δφ| ≤ 1°.
Limit ratios are measured as a robot controller sees the commands: the finite differences of
the joint velocities sent every T_R over each joint's limit (≤ 1 within the limit).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from ruckig import InputParameter, Result, Ruckig, Trajectory

from .. import __version__
from ..planning.limits import LimitRatios, limit_ratios, twist_limit_ratios
from .build import Built
from .loop import LoopResult


def min_time_rest_to_rest(distance: float, v_max: float, a_max: float, j_max: float) -> float:
    """Jerk-limited minimum time (s) to move ``distance`` from rest to rest (Ruckig, position interface)."""
    if distance <= 0:
        return 0.0
    inp = InputParameter(1)
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [0.0], [0.0]
    inp.target_position, inp.target_velocity, inp.target_acceleration = [distance], [0.0], [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v_max], [a_max], [j_max]
    traj = Trajectory(1)
    if Ruckig(1).calculate(inp, traj) not in (Result.Working, Result.Finished):  # pragma: no cover
        return float("nan")
    return float(traj.duration)


def first_time(t: np.ndarray, mask: np.ndarray) -> float | None:
    """The first time (s) of ``t`` (K,) where ``mask`` (K,) holds, or None."""
    idx = np.flatnonzero(mask)
    return float(t[idx[0]]) if idx.size else None


def converged(res: LoopResult, settle_window: float, converged_mm: float, converged_deg: float) -> bool:
    """Within ``converged_mm`` (mm) and ``converged_deg`` (deg) over the last ``settle_window`` seconds."""
    err = res.err
    window = res.t >= res.t[-1] - settle_window
    pos_mm = np.hypot(err[window, 0], err[window, 1]) * 1e3
    return bool(np.all(pos_mm <= converged_mm) and np.all(np.abs(np.rad2deg(err[window, 2])) <= converged_deg))


def summarize(built: Built, res: LoopResult) -> dict[str, Any]:
    """The results part of run.json."""
    spec, robot = built.spec, built.robot
    lim = robot.limits
    cart = spec.robot.cartesian
    ratios: LimitRatios = limit_ratios(res.qd_cmd, spec.sim.T_R, lim.velocity, lim.acceleration, lim.jerk, res.q,
                                       lim.lower, lim.upper)
    err = res.err
    final = err[-1]
    crit = spec.run
    ini = spec.initial
    dist = math.hypot(ini.dx_mm, ini.dy_mm) / 1000.0
    lead = spec.camera.T_D + spec.detector.latency
    secs = res.detector_seconds
    return {
        "final_error": {"dx_mm": float(final[0] * 1e3), "dy_mm": float(final[1] * 1e3),
                        "dphi_deg": float(np.rad2deg(final[2])), "px": float(final[3])},
        "t_r": first_time(res.t, err[:, 3] <= 1.0),
        "t_phi": first_time(res.t, np.abs(err[:, 2]) <= np.deg2rad(1.0)),
        "t_bound": lead + min_time_rest_to_rest(dist, cart.v_max, cart.a_max, cart.j_max),
        "t_bound_phi": lead + min_time_rest_to_rest(abs(math.radians(ini.dphi_deg)), cart.w_max, cart.alpha_max, cart.zeta_max),
        "converged": converged(res, crit.settle_window, crit.converged_mm, crit.converged_deg),
        "limit_ratios": ratios.as_dict(),
        "limit_ratios_per_joint": {"velocity": ratios.velocity_per_joint.tolist(),
                                   "acceleration": ratios.acceleration_per_joint.tolist(),
                                   "jerk": ratios.jerk_per_joint.tolist()},
        "position_limit_ok": ratios.position_ok,
        "twist_limit_ratios": twist_limit_ratios(res.twist_cmd, spec.sim.T_R, cart),
        "events": res.events.events,
        "event_counts": res.events.counts,
        "replans": res.replans,
        "detector_timing": {"latency_s": spec.detector.latency,
                            "measured_median_s": float(np.median(secs)) if secs.size else None,
                            "frames": int(secs.size),
                            "detections": int(np.sum(np.isfinite(res.det_obb[:, 0]))) if res.det_obb.size else 0},
        "robot_info": robot.describe(),
        "ravs_joint_version": __version__,
    }
