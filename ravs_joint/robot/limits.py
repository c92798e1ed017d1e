"""Per-joint limits of the servoed model: the URDF's merged with the limits YAML.

The URDF gives the position range and the velocity limit; the YAML may override the velocity,
narrow the position range (software limits, never wider than the URDF's) and must give the
acceleration and jerk limits, which URDFs do not carry, unless the documented defaults are asked
for (``default_limits: true``). These are the limits as the controller sees them: the commanded
joint velocities and their finite differences are checked against them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np
import pinocchio as pin

from ..errors import RobotModelError

#: Documented defaults used only when a user opts in (``default_limits: true``):
#: acceleration = DEFAULT_ACCEL_PER_VEL * velocity (1/s), jerk = DEFAULT_JERK_PER_ACCEL * acceleration (1/s).
DEFAULT_ACCEL_PER_VEL = 2.0
DEFAULT_JERK_PER_ACCEL = 10.0
#: rad/s: a URDF velocity limit above this on a revolute joint is implausible for an arm (pybullet's
#: iiwa gives 10 rad/s on every joint) and is warned about unless the robot config documents it.
PLAUSIBLE_ARM_VELOCITY = 2.0 * np.pi

_KEYS = ("velocity", "acceleration", "jerk", "lower", "upper")


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits of the servoed model, all arrays of shape ``(nv,)``.

    Attributes:
        names: joint names in model order.
        velocity: rad/s (m/s for prismatic joints).
        acceleration: rad/s².
        jerk: rad/s³.
        lower, upper: position range, rad (``-inf``/``+inf`` for continuous joints).
        continuous: True where the joint is continuous (no position limit).
        defaulted: the values the documented defaults gave (``default_limits``), each
            ``"JOINT.KIND = VALUE UNIT"``, in model order.
        fast_urdf_velocity: the revolute joints whose velocity limit came from the URDF and is
            above :data:`PLAUSIBLE_ARM_VELOCITY`, each ``"JOINT = VALUE rad/s"``.
    """

    names: tuple[str, ...]
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    continuous: np.ndarray
    defaulted: tuple[str, ...] = ()
    fast_urdf_velocity: tuple[str, ...] = ()

    @property
    def n(self) -> int:
        return len(self.names)


def merge_limits(m: pin.Model, names: Sequence[str], kinds: Sequence[str],
                 overrides: Mapping[str, Mapping[str, Any]], default_limits: bool) -> JointLimits:
    """The limits of the joints ``names`` (of kinds ``kinds``, see :func:`.urdf.joint_table`) of ``m``.

    Args:
        overrides: joint name -> ``{velocity, acceleration, jerk, lower, upper}`` from the YAML.
        default_limits: use the documented defaults for a missing acceleration or jerk limit.

    Raises:
        RobotModelError: an unknown joint or key, a missing or non-positive limit, a position
            range that is invalid or widened, position limits on a continuous joint.
    """
    unknown = sorted(set(overrides) - set(names))
    if unknown:
        raise RobotModelError(f"limits for unknown joint(s) {', '.join(unknown)} (joints: {', '.join(names)})")
    n = m.nv
    vel, acc, jerk = np.zeros(n), np.zeros(n), np.zeros(n)
    lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
    cont = np.zeros(n, dtype=bool)
    defaulted: list[str] = []
    fast: list[str] = []
    for i, (jname, kind) in enumerate(zip(names, kinds)):
        joint = m.joints[m.getJointId(jname)]
        entry = dict(overrides.get(jname, {}) or {})
        bad = sorted(set(entry) - set(_KEYS))
        if bad:
            raise RobotModelError(f"limits of joint '{jname}': unknown key(s) {', '.join(bad)} ({', '.join(_KEYS)})")
        vel[i] = _velocity_limit(entry, jname, kind, float(m.velocityLimit[joint.idx_v]))
        if kind != "prismatic" and "velocity" not in entry and vel[i] > PLAUSIBLE_ARM_VELOCITY:
            fast.append(f"{jname} = {vel[i]:.4g} rad/s")
        unit = "m/s" if kind == "prismatic" else "rad/s"
        acc[i] = _derivative_limit(entry, jname, "acceleration", "rad/s^2", default_limits, DEFAULT_ACCEL_PER_VEL * vel[i])
        jerk[i] = _derivative_limit(entry, jname, "jerk", "rad/s^3", default_limits, DEFAULT_JERK_PER_ACCEL * acc[i])
        defaulted += [f"{jname}.{what} = {value:.4g} {unit}^{power}" for what, value, power in
                      (("acceleration", acc[i], 2), ("jerk", jerk[i], 3)) if what not in entry]
        if kind == "continuous":
            cont[i] = True
            if "lower" in entry or "upper" in entry:
                raise RobotModelError(f"joint '{jname}' is continuous: it has no position limits to set")
        else:
            lo[i], hi[i] = _position_range(m, joint, jname, entry)
    return JointLimits(tuple(names), vel, acc, jerk, lo, hi, cont, tuple(defaulted), tuple(fast))


def velocity_warning(limits: JointLimits, robot_name: str) -> str | None:
    """One line warning of the URDF velocity limits above :data:`PLAUSIBLE_ARM_VELOCITY`, or None."""
    if not limits.fast_urdf_velocity:
        return None
    return (f"robot {robot_name}: URDF velocity limit(s) above 2 pi rad/s, implausible for an arm joint: "
            f"{', '.join(limits.fast_urdf_velocity)}; give the real ones as joints.NAME.velocity in the limits YAML "
            "(--limits), or document them in the robot config's limits_source")


def _position_range(m: pin.Model, joint: Any, jname: str, entry: Mapping[str, Any]) -> tuple[float, float]:
    """The URDF position range of a bounded joint, narrowed by the YAML (:func:`_software_range`)."""
    lo = float(m.lowerPositionLimit[joint.idx_q])
    hi = float(m.upperPositionLimit[joint.idx_q])
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise RobotModelError(f"joint '{jname}': invalid position range [{lo}, {hi}] in the URDF")
    return _software_range(jname, entry, lo, hi)


def _velocity_limit(entry: Mapping[str, Any], jname: str, kind: str, urdf_value: float) -> float:
    """The velocity limit (rad/s; m/s for a prismatic joint): the YAML's, else the URDF's
    ``urdf_value``, else refused saying where to give it (a continuous joint may have no ``<limit>``)."""
    unit = "m/s" if kind == "prismatic" else "rad/s"
    if "velocity" in entry:
        return _positive_limit(entry["velocity"], jname, "velocity", unit)
    if np.isfinite(urdf_value) and urdf_value > 0.0:
        return urdf_value
    gives = (f"a velocity limit of {urdf_value:g} {unit}" if np.isfinite(urdf_value) else
             "no velocity limit" + (" (a continuous joint without <limit>)" if kind == "continuous" else ""))
    raise RobotModelError(
        f"joint '{jname}': the URDF gives {gives}: give joints.{jname}.velocity ({unit}) in a limits YAML "
        "(--limits FILE), with its acceleration and jerk unless default_limits is true (which derives those two "
        "from the velocity)")


def _derivative_limit(entry: Mapping[str, Any], jname: str, what: str, unit: str, default_limits: bool,
                      default: float) -> float:
    """An acceleration or jerk limit: from the YAML, else the documented default if opted in, else refused."""
    if what in entry:
        return _positive_limit(entry[what], jname, what, unit)
    if default_limits:
        return default
    raise RobotModelError(
        f"joint '{jname}' has no {what} limit: give joints.{jname}.{what} in the limits YAML "
        "(URDFs carry none), or opt into documented defaults with default_limits: true")


def _software_range(jname: str, entry: Mapping[str, Any], lo: float, hi: float) -> tuple[float, float]:
    """A position range narrowed by the limits YAML (``lower``/``upper``, rad or m): never widened."""
    new = []
    for key, urdf_value in (("lower", lo), ("upper", hi)):
        if key not in entry:
            new.append(urdf_value)
            continue
        try:
            v = float(entry[key])
        except (TypeError, ValueError):
            raise RobotModelError(f"joint '{jname}': {key} limit must be a number, got {entry[key]!r}") from None
        if not (lo <= v <= hi):
            raise RobotModelError(f"joint '{jname}': {key} limit {v} is outside the URDF range [{lo}, {hi}] (it may only narrow it)")
        new.append(v)
    if not new[0] < new[1]:
        raise RobotModelError(f"joint '{jname}': lower limit {new[0]} must be below upper limit {new[1]}")
    return new[0], new[1]


def _positive_limit(value: Any, jname: str, what: str, unit: str) -> float:
    """``value`` as a positive finite float, or a refusal naming the joint, the limit and its unit."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise RobotModelError(f"joint '{jname}': {what} limit must be a number ({unit}), got {value!r}") from None
    if not np.isfinite(v) or v <= 0.0:
        raise RobotModelError(f"joint '{jname}': {what} limit must be positive and finite ({unit}), got {value!r}")
    return v
