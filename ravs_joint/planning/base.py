"""What every planner shares: its parameters, its input and output, the Planner protocol.

A planner is driven by the servo core on the robot's T_R clock: ``start(q)`` once, then
``replan(ReplanInput)`` at the first tick after each detection lands, and ``command(t, q)`` at
every tick, which returns the joint velocities (nv,) to send (rad/s). The factory that builds a
planner by name is :mod:`.factory`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Protocol

import numpy as np

from ..config import Params, at_least, check_keys, non_negative, param, positive, tuple_of
from ..errors import ConfigError
from ..servo.mapping import CartesianLimits
from .status import Status


def _weights(value: Any, where: str) -> tuple[float, ...]:
    w = tuple_of(6)(value, where)
    if min(w) < 0 or max(w) <= 0:
        raise ConfigError(f"{where}: expected 6 non-negative numbers, not all zero, got {list(value)!r}")
    return w


@dataclass(frozen=True)
class DiffIKParams(Params):
    """Differential kinematics (planning.diffik), section ``planner.diffik``.

    Attributes:
        epsilon: σ_min of the camera Jacobian below which damping and slow-down start.
        lambda_max: damping at σ_min = 0.
        hold_gain_height: gain (1/s) holding the camera's height along the table normal.
        hold_gain_tilt: gain (1/s) holding the optical axis perpendicular to the table.
        null_speed: null-space speed (rad/s) away from joint limits at a limit (redundant arms; joint planner).
        weights: twist-row weights [v_x, v_y, v_z, ω_x, ω_y, ω_z] for the least squares.
    """

    SECTION = "planner.diffik"
    epsilon: float = param(0.02, positive)
    lambda_max: float = param(0.02, non_negative)
    hold_gain_height: float = param(2.0, non_negative)
    hold_gain_tilt: float = param(2.0, non_negative)
    null_speed: float = param(0.05, non_negative)
    weights: tuple[float, ...] = param((1.0, 1.0, 1.0, 1.0, 1.0, 1.0), _weights)


@dataclass(frozen=True)
class GuardParams(Params):
    """Joint planner's limit guard (planning.guard), section ``planner.guard``.

    Attributes:
        position_margin: distance kept from every position limit (rad).
        extra_ticks: ticks past ceil(T_D/T_R) for which a stop must stay possible.
    """

    SECTION = "planner.guard"
    position_margin: float = param(0.02, non_negative)
    extra_ticks: int = param(2, at_least(0))


@dataclass(frozen=True)
class IBVSParams(Params):
    """IBVS planner's adaptive gain (section ``planner.ibvs``), ViSP's ``vpAdaptiveGain``:
    ``λ(x) = (λ0 − λ∞) exp(−λ'0 x / (λ0 − λ∞)) + λ∞`` (1/s) of ``x = ‖L⁺ e‖∞``, the infinity
    norm of the velocity-space error (m for v_x, v_y, rad for ω_z), as vpServo takes it.

    Attributes:
        lambda_0: gain at x = 0 (1/s).
        lambda_inf: gain as x → ∞ (1/s), ``0 < λ∞ ≤ λ0``.
        slope_0: λ'0, minus the slope of λ at x = 0 (1/s per m or rad of x).
    """

    SECTION = "planner.ibvs"
    lambda_0: float = param(4.0, positive)
    lambda_inf: float = param(0.4, positive)
    slope_0: float = param(30.0, non_negative)

    def __post_init__(self) -> None:
        if self.lambda_inf > self.lambda_0:
            raise ConfigError(f"{self.SECTION}.lambda_inf: must not exceed {self.SECTION}.lambda_0 "
                              f"({self.lambda_0:g}), got {self.lambda_inf:g}")


@dataclass(frozen=True)
class PositionParams(Params):
    """Section ``planner.position`` of the position-aware planner.

    Attributes:
        goal_window: the last detections whose goals are averaged (the target is static: the more,
            the less noise; a window bounds how long an old view counts).
        replan_mm: a goal that moved less than this (mm) from the one followed is not re-planned.
        replan_deg: likewise for its turn (deg).
        defer_mm: a goal that moved less than this (mm) while the arm is still moving is re-planned
            only once it has arrived, from rest.
        defer_deg: likewise for its turn (deg).
        ik_iterations: Newton steps of the inverse kinematics at most.
        ik_tolerance: pose error (m, rad) at which the inverse kinematics stops.
        moved_mm: a goal farther than this (mm) and than six spreads from the window's mean does
            not join it: an outlier, or the target moved.
        moved_deg: likewise for its turn (deg).
        moved_after: that many such goals in a row, within ``moved_mm`` / ``moved_deg`` of each
            other, say the target moved: the window starts again from them.
    """

    SECTION = "planner.position"
    goal_window: int = param(300, at_least(1))
    replan_mm: float = param(0.02, non_negative)
    replan_deg: float = param(0.01, non_negative)
    defer_mm: float = param(0.5, non_negative)
    defer_deg: float = param(0.2, non_negative)
    ik_iterations: int = param(10, at_least(1))
    ik_tolerance: float = param(1e-8, positive)
    moved_mm: float = param(2.0, positive)
    moved_deg: float = param(1.0, positive)
    moved_after: int = param(3, at_least(1))



def _planner_name(value: Any, where: str) -> str:
    if not isinstance(value, str) or not value:
        raise ConfigError(f"{where}: expected a planner name, got {value!r}")
    return value


@dataclass(frozen=True)
class PlannerSpec(Params):
    """The ``planner`` section: which planner and the parameters of its parts."""

    SECTION = "planner"
    name: str = param("joint", _planner_name)
    diffik: DiffIKParams = param(DiffIKParams(), DiffIKParams.from_config)
    guard: GuardParams = param(GuardParams(), GuardParams.from_config)
    ibvs: IBVSParams = param(IBVSParams(), IBVSParams.from_config)
    position: PositionParams = param(PositionParams(), PositionParams.from_config)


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


@dataclass(frozen=True)
class ReplanInput:
    """What a planner re-plans from, at the first tick after a detection lands.

    Attributes:
        t: the tick time (s), on the robot's clock.
        q: the configuration now (nq,).
        qd: the measured joint velocities now (nv,), rad/s (a planner that keeps its own exact
            state, like the joint planner, need not use it).
        r_nf: the filtered normalized direction (2,), eq. (4); ``‖r_nf‖ ≤ 1``.
        phi_nf: the filtered normalized orientation, eq. (5); ``|φ_nf| ≤ 1``.
        detection: the raw OBB of this frame (None when lost), for planners that servo on image
            features (ibvs); the others ignore it.
        t_capture: when the frame was captured (s), ``t − t_capture`` its latency.
        q_capture: the configuration (nq,) at ``t_capture``, from the states the core has seen
            (None when it has none that old): where the camera was when it took the frame.
        stop: bring the arm to rest within its limits and keep it there until the next re-plan
            (the core's detection timeout): every joint-velocity target zero, the held height and
            tilt included (``r_nf`` and ``phi_nf`` are zero and ``detection`` None as well).
    """

    t: float
    q: np.ndarray
    qd: np.ndarray
    r_nf: np.ndarray
    phi_nf: float
    detection: Any = None
    t_capture: float | None = None
    q_capture: np.ndarray | None = None
    stop: bool = False


@dataclass
class ReplanResult:
    """What a re-plan did.

    Attributes:
        statuses: the active status codes (empty: as planned).
        details: one line per code, why.
        ruckig_result: Ruckig's result code (``ruckig.Result`` as int) of the last trajectory
            Ruckig computed in this re-plan, or None when Ruckig was not asked.
    """

    statuses: set[Status] = field(default_factory=set)
    details: dict[Status, str] = field(default_factory=dict)
    ruckig_result: int | None = None


class Planner(Protocol):
    """The interface the servo core drives."""

    name: str

    def start(self, q: np.ndarray) -> None:
        """Begin at rest at configuration ``q`` (nq,)."""
        ...

    def replan(self, inp: ReplanInput) -> ReplanResult:
        """A new segment from ``inp`` (see :class:`ReplanInput`)."""
        ...

    def command(self, t: float, q: np.ndarray) -> np.ndarray:
        """Joint velocities (nv,) rad/s to send at tick time ``t`` (s), configuration ``q`` (nq,)."""
        ...
