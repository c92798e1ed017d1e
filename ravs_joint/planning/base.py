"""What every planner shares: its configuration, the Planner protocol, the factory.

A planner is driven by the closed loop on the robot's T_R clock: ``start(q)`` once, then
``replan(t, q, r_nf, φ_nf, detection=obb)`` at the first tick after each detection lands, and
``command(t, q)`` at every tick, which returns the joint velocities (nv,) to send (rad/s).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Protocol

import numpy as np

from ..config import check_keys, integer, mapping, numbers, positive
from ..errors import ConfigError
from ..servo.mapping import CartesianLimits
from .status import Status


@dataclass(frozen=True)
class DiffIKParams:
    """Differential kinematics (planning.diffik).

    Attributes:
        epsilon: σ_min of the camera Jacobian below which damping and slow-down start.
        lambda_max: damping at σ_min = 0.
        hold_gain_height: gain (1/s) holding the camera's height along the table normal.
        hold_gain_tilt: gain (1/s) holding the optical axis perpendicular to the table.
        null_speed: null-space speed (rad/s) away from joint limits at a limit (redundant arms; joint planner).
        weights: twist-row weights [v_x, v_y, v_z, ω_x, ω_y, ω_z] for the least squares.
    """

    epsilon: float = 0.02
    lambda_max: float = 0.02
    hold_gain_height: float = 2.0
    hold_gain_tilt: float = 2.0
    null_speed: float = 0.05
    weights: tuple[float, ...] = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0)

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], where: str = "planner.diffik") -> "DiffIKParams":
        check_keys(mapping(cfg, where), cls.__dataclass_fields__.keys(), where)
        w = tuple(numbers(cfg.get("weights", list(cls.weights)), f"{where}.weights", 6))
        if min(w) < 0 or max(w) <= 0:
            raise ConfigError(f"{where}.weights: expected 6 non-negative numbers, not all zero, got {cfg.get('weights')!r}")
        return cls(positive(cfg.get("epsilon", cls.epsilon), f"{where}.epsilon"),
                   positive(cfg.get("lambda_max", cls.lambda_max), f"{where}.lambda_max", allow_zero=True),
                   positive(cfg.get("hold_gain_height", cls.hold_gain_height), f"{where}.hold_gain_height", allow_zero=True),
                   positive(cfg.get("hold_gain_tilt", cls.hold_gain_tilt), f"{where}.hold_gain_tilt", allow_zero=True),
                   positive(cfg.get("null_speed", cls.null_speed), f"{where}.null_speed", allow_zero=True), w)


@dataclass(frozen=True)
class GuardParams:
    """Joint planner's limit guard (planning.guard).

    Attributes:
        position_margin: distance kept from every position limit (rad).
        extra_ticks: ticks past ceil(T_D/T_R) for which a stop must stay possible.
    """

    position_margin: float = 0.02
    extra_ticks: int = 2

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], where: str = "planner.guard") -> "GuardParams":
        check_keys(mapping(cfg, where), cls.__dataclass_fields__.keys(), where)
        extra = integer(cfg.get("extra_ticks", cls.extra_ticks), f"{where}.extra_ticks", minimum=0)
        return cls(positive(cfg.get("position_margin", cls.position_margin), f"{where}.position_margin", allow_zero=True), extra)


@dataclass(frozen=True)
class IBVSParams:
    """IBVS planner's adaptive gain (planner.ibvs), ViSP's ``vpAdaptiveGain``:
    ``λ(‖e‖) = (λ0 − λ∞) exp(−λ'0 ‖e‖ / (λ0 − λ∞)) + λ∞`` (1/s; ‖e‖ in normalized image units).

    Attributes:
        lambda_0: gain at ‖e‖ = 0 (1/s).
        lambda_inf: gain as ‖e‖ → ∞ (1/s), ``0 < λ∞ ≤ λ0``.
        slope_0: λ'0, minus the slope of λ at ‖e‖ = 0 (1/s per unit of ‖e‖).
    """

    lambda_0: float = 4.0
    lambda_inf: float = 0.4
    slope_0: float = 30.0

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], where: str = "planner.ibvs") -> "IBVSParams":
        check_keys(mapping(cfg, where), cls.__dataclass_fields__.keys(), where)
        lam0 = positive(cfg.get("lambda_0", cls.lambda_0), f"{where}.lambda_0")
        lam_inf = positive(cfg.get("lambda_inf", cls.lambda_inf), f"{where}.lambda_inf")
        if lam_inf > lam0:
            raise ConfigError(f"{where}.lambda_inf: must not exceed {where}.lambda_0 ({lam0:g}), got {lam_inf:g}")
        return cls(lam0, lam_inf, positive(cfg.get("slope_0", cls.slope_0), f"{where}.slope_0", allow_zero=True))


def cartesian_limits_from_config(cfg: Mapping[str, Any], where: str = "robot.cartesian") -> CartesianLimits:
    """Cartesian twist limits (m/s, m/s², m/s³, rad/s, rad/s², rad/s³) from the robot's config."""
    keys = ("v_max", "a_max", "j_max", "w_max", "alpha_max", "zeta_max")
    if not isinstance(cfg, Mapping):
        raise ConfigError(f"{where}: missing (needs {', '.join(keys)})")
    check_keys(cfg, keys, where)
    missing = [k for k in keys if k not in cfg]
    if missing:
        raise ConfigError(f"{where}: missing {', '.join(missing)}")
    return CartesianLimits(*(positive(cfg[k], f"{where}.{k}") for k in keys))


class Planner(Protocol):
    """The interface the closed loop drives."""

    name: str

    def start(self, q: np.ndarray) -> None: ...

    def replan(self, t: float, q: np.ndarray, r_nf: np.ndarray, phi_nf: float,
               detection: Any = None) -> tuple[set[Status], dict[Status, str]]:
        """Re-plan at ``t`` (s) from ``q`` (nq,) with the filtered normalized direction ``r_nf``
        (2,) and orientation ``phi_nf``; ``detection`` is the raw OBB of this frame (None when
        lost), for planners that servo on image features (ibvs); the others ignore it."""
        ...

    def command(self, t: float, q: np.ndarray) -> np.ndarray: ...


PLANNERS = ("joint", "cartesian", "ibvs")


def make_planner(name: str, robot, cartesian: CartesianLimits, T_R: float, T_D: float, cfg: Mapping[str, Any], *,
                 camera=None, depth: float | None = None, target_px=None, phi_target: float = 0.0,
                 period: float = np.pi) -> Planner:
    """Build the planner ``name`` (one of :data:`PLANNERS`) from the ``planner`` config section.

    Keyword arguments (needed by ``ibvs`` only, ignored by the others): ``camera`` (intrinsics
    ``fx, fy, cx, cy`` px), ``depth`` (the feature depth Z, m: the working distance),
    ``target_px`` (2,) px, ``phi_target`` (rad) and the task's symmetry ``period`` (rad).
    """
    from .cartesian import CartesianPlanner
    from .ibvs import IBVSPlanner
    from .joint import JointPlanner

    check_keys(mapping(cfg, "planner"), {"name", "diffik", "guard", "ibvs"}, "planner")
    diffik = DiffIKParams.from_config(cfg.get("diffik") or {})
    ibvs = IBVSParams.from_config(cfg.get("ibvs") or {})
    if name == "joint":
        return JointPlanner(robot, cartesian, T_R, T_D, diffik, GuardParams.from_config(cfg.get("guard") or {}))
    if name == "cartesian":
        return CartesianPlanner(robot, cartesian, T_R, T_D, diffik)
    if name == "ibvs":
        if camera is None or depth is None or target_px is None:
            raise TypeError("make_planner('ibvs', ...) needs camera=, depth= and target_px=")
        return IBVSPlanner(robot, cartesian, T_R, T_D, diffik, ibvs, camera.fx, camera.fy, camera.cx, camera.cy,
                           positive(depth, "task.working_distance"), target_px, phi_target, period)
    raise ConfigError(f"--planner: unknown planner '{name}' (known: {', '.join(PLANNERS)})")
