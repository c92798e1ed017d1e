"""How a run is judged: final errors, times to the target, the time bound, limit ratios.

Errors are the ground truth in the table plane: Δx, Δy (mm) between the object's centre and the
point imaged at ξ, Δφ (deg) the object's yaw error about the optical axis, and the pixel
distance. ``t_r`` is the first time the pixel error is ≤ 1 px, ``t_φ`` the first time |Δφ| ≤ 1°:
first entries, which a run that flies through the target reaches before it is there.
``t_settle`` is the first time after which both hold to the end of the run (:func:`settle_time`).
``t_bound`` (:func:`time_bound`) is the first detection's landing plus the longest jerk-limited
rest-to-rest time of the move: the translation and the rotation under the Cartesian limits, and
each joint from its home value to its final one under its own limits.
Limit ratios are measured as a robot controller sees the commands: the finite differences of
the joint velocities sent every T_R over each joint's limit (≤ 1 within the limit).
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np
from ruckig import InputParameter, Result, Ruckig, Trajectory

from .. import __version__
from ..core.loop import TICK_EPS
from ..planning.limits import LimitRatios, limit_ratios, twist_limit_ratios
from ..planning.status import why_not_converged
from ..servo.mapping import CartesianLimits
from .build import Built
from .loop import LoopResult

#: The tolerances of ``t_r`` (px), ``t_φ`` (rad) and ``t_settle`` (both).
PX_TOL = 1.0
PHI_TOL = math.radians(1.0)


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


def first_landing(latency: float, T_R: float) -> float:
    """When the first detection lands (s), the earliest a command can move the robot.

    The first frame is captured at t = 0; its detection lands ``latency`` (s) later and the core
    re-plans at the first controller tick ``k · T_R`` at or after it (``run_loop``, within
    ``TICK_EPS``). The command sent at that tick is the first that can differ from rest: no
    planner moves the robot before this time (``T_R`` in s).
    """
    k = max(0, math.ceil(latency / T_R - 1e-9))
    while k * T_R < latency - TICK_EPS:
        k += 1
    while k > 0 and (k - 1) * T_R >= latency - TICK_EPS:
        k -= 1
    return k * T_R


def time_bound(landing: float, distance: float, rotation: float, cart: CartesianLimits, dq: Sequence[float],
               qd_max: Sequence[float], qdd_max: Sequence[float], qddd_max: Sequence[float],
               names: Sequence[str]) -> tuple[float, dict[str, Any]]:
    """The time bound ``t_bound`` (s) of a run and its parts.

    ``t_bound = landing + max(translation, rotation, joints…)``, each part a jerk-limited
    rest-to-rest time (:func:`min_time_rest_to_rest`): the translation ``distance`` (m) under
    ``v_max, a_max, j_max``, the rotation ``rotation`` (rad, sign ignored) under ``w_max,
    alpha_max, zeta_max``, and joint i's displacement ``dq[i]`` (rad or m, home to final) under
    its limits ``qd_max[i]`` (rad/s), ``qdd_max[i]`` (rad/s²), ``qddd_max[i]`` (rad/s³).

    A planner that keeps both the Cartesian and the joint limits cannot bring the error to zero,
    at rest, before ``t_bound``. It is not a strict bound on ``t_settle``: the time-optimal move
    enters the 1 px / 1° tolerance before its end (UR5e + D435: about 0.06 s before the end of a
    translation at 10 m/s³, 0.04 s at 40 m/s³, 0.15 s before the end of a rotation at 30 rad/s³),
    and limits measured on commands sampled every T_R allow a tick or two more.

    Args:
        landing: when the first detection lands (:func:`first_landing`), s.
        names: the joints' names, for ``limiting``.

    Returns:
        ``(t_bound, parts)``, parts ``{"latency", "translation", "rotation", "joints": [per
        joint], "limiting"}`` in s; ``limiting`` names the longest part (``"translation"``,
        ``"rotation"`` or ``"joint NAME"``; the first on a tie; ``"latency"`` when nothing moves).
    """
    parts: dict[str, Any] = {
        "latency": float(landing),
        "translation": min_time_rest_to_rest(abs(distance), cart.v_max, cart.a_max, cart.j_max),
        "rotation": min_time_rest_to_rest(abs(rotation), cart.w_max, cart.alpha_max, cart.zeta_max),
        "joints": [min_time_rest_to_rest(abs(float(d)), float(v), float(a), float(j))
                   for d, v, a, j in zip(dq, qd_max, qdd_max, qddd_max)]}
    candidates = [("translation", parts["translation"]), ("rotation", parts["rotation"])]
    candidates += [(f"joint {n}", t) for n, t in zip(names, parts["joints"])]
    name, longest = max(candidates, key=lambda c: c[1])
    parts["limiting"] = name if longest > 0 else "latency"
    return float(landing) + longest, parts


def settle_time(t: np.ndarray, px: np.ndarray, dphi: np.ndarray, px_tol: float = PX_TOL,
                dphi_tol: float = PHI_TOL) -> float | None:
    """The first time (s) after which the error stays within tolerance to the end of the run.

    Args:
        t: sample times (K,), s, increasing.
        px: pixel error (K,), px; NaN counts as outside.
        dphi: orientation error (K,), rad.
        px_tol: pixel tolerance, px; dphi_tol: orientation tolerance, rad.

    Returns:
        ``t[k]`` for the smallest k with ``px ≤ px_tol`` and ``|dphi| ≤ dphi_tol`` at every sample
        from k on; None when the last sample is outside (never settled, or left again) or K = 0.
    """
    inside = (np.asarray(px) <= px_tol) & (np.abs(np.asarray(dphi)) <= dphi_tol)
    if not inside.size or not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    return float(t[outside[-1] + 1]) if outside.size else float(t[0])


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


def motion(t: np.ndarray, qd_cmd: np.ndarray) -> dict[str, Any]:
    """Whether the arm was ever commanded to move, and when it came to rest for good.

    Args:
        t: tick times (K,), s.
        qd_cmd: the commands (K, nv), rad/s.

    Returns:
        ``{"moved": bool, "t_stopped": s or None}``: ``moved`` when any command is not exactly zero;
        ``t_stopped`` the first tick from which every command to the end is exactly zero, None
        when the arm never moved or still moves at the end.
    """
    still = ~np.any(np.asarray(qd_cmd) != 0.0, axis=1)
    moving = np.flatnonzero(~still)
    if not moving.size:
        return {"moved": False, "t_stopped": None}
    last = int(moving[-1])
    return {"moved": True, "t_stopped": float(t[last + 1]) if last + 1 < len(t) else None}


def summarize(built: Built, res: LoopResult) -> dict[str, Any]:
    """The results part of run.json.

    ``t_bound_parts`` holds the parts of ``t_bound`` (:func:`time_bound`); ``t_bound_phi`` is the
    landing plus the rotation part alone, kept for continuity with older run files. ``motion``
    says whether the arm moved and when it stopped (:func:`motion`); a run that did not converge
    says why in ``why_not_converged`` (:func:`~ravs_joint.planning.status.why_not_converged`: the
    dominant status, after "never moved" or "stopped at T s"), None for one that did.
    """
    spec, robot = built.spec, built.robot
    lim = robot.limits
    cart = spec.robot.cartesian
    ratios: LimitRatios = limit_ratios(res.qd_cmd, spec.sim.T_R, lim.velocity, lim.acceleration, lim.jerk, res.q,
                                       lim.lower, lim.upper)
    err = res.err
    final = err[-1]
    crit = spec.run
    # the move: the ground-truth error at t = 0, and each joint from its home value to its last one
    t_bound, parts = time_bound(first_landing(spec.detector.latency, spec.sim.T_R), math.hypot(err[0, 0], err[0, 1]),
                                err[0, 2], cart, res.q[-1] - res.q[0], lim.velocity, lim.acceleration, lim.jerk,
                                lim.names)
    secs = res.detector_seconds
    done = converged(res, crit.settle_window, crit.converged_mm, crit.converged_deg)
    moves = motion(res.t, res.qd_cmd)
    why = None if done else why_not_converged(res.events.counts, res.events.events, spec.sim.duration, t_bound,
                                              moved=moves["moved"], stopped_at=moves["t_stopped"])
    return {
        "final_error": {"dx_mm": float(final[0] * 1e3), "dy_mm": float(final[1] * 1e3),
                        "dphi_deg": float(np.rad2deg(final[2])), "px": float(final[3])},
        "t_r": first_time(res.t, err[:, 3] <= PX_TOL),
        "t_phi": first_time(res.t, np.abs(err[:, 2]) <= PHI_TOL),
        "t_settle": settle_time(res.t, err[:, 3], err[:, 2]),
        "t_bound": t_bound,
        "t_bound_phi": parts["latency"] + parts["rotation"],
        "t_bound_parts": parts,
        "converged": done,
        "why_not_converged": why,
        "motion": moves,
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
        **({"world": spec.sim.world, "physics": res.physics} if res.physics is not None else {}),
    }
