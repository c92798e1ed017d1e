"""Velocity segments: the continuous joint-velocity profiles the limit guard builds.

A segment is followed in local time τ ≥ 0 (s) from the re-plan that started it; it gives the
state (displacement, velocity, acceleration, jerk) at any τ, so that the next re-plan starts from
its exact continuous state. Units: rad (m for prismatic joints) and s.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from ruckig import Trajectory

from ..servo.quintic import Quintic


class Segment(Protocol):
    """A joint-velocity profile in local time τ (s) from the start of the segment."""

    def state(self, tau: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(displacement rad, velocity rad/s, acceleration rad/s², jerk rad/s³), each (n,)."""
        ...

    def velocity(self, tau: float) -> np.ndarray:
        """Velocity (n,) rad/s at τ."""
        ...

    def states(self, taus: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(displacement, velocity, acceleration), each (len(taus), n), at the times ``taus``."""
        ...


def _states_by_loop(segment, taus: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rows = [segment.state(float(t))[:3] for t in taus]
    return tuple(np.array([r[i] for r in rows]) for i in range(3))  # type: ignore[return-value]


@dataclass(frozen=True)
class RestSegment:
    """The arm at rest."""

    n: int

    def state(self, tau: float):
        z = np.zeros(self.n)
        return z, z.copy(), z.copy(), z.copy()

    def velocity(self, tau: float) -> np.ndarray:
        return np.zeros(self.n)

    def states(self, taus: np.ndarray):
        z = np.zeros((len(taus), self.n))
        return z, z.copy(), z.copy()


def _horner(rows: tuple[np.ndarray, ...], x: float) -> np.ndarray:
    """``numpy.polynomial.polynomial.polyval(x, c)`` at a scalar ``x``, bit for bit, for the
    coefficient rows ``rows`` (low→high, each (n,)): the same operations in the same order."""
    out = rows[-1] + x * 0.0
    for r in rows[-2::-1]:
        out *= x
        out += r
    return out


@dataclass(frozen=True)
class QuinticSegment:
    """A quintic per joint over [0, T], then constant velocity (its end has zero a and j).

    The coefficients are read once: the velocity's per joint as plain floats (a tick's sample is
    Horner's scheme in the order ``polyval`` takes, the same numbers without its array calls), and,
    when first asked for, the rows of the acceleration, jerk and displacement polynomials, derived
    exactly as :class:`~ravs_joint.servo.quintic.Quintic` derives them at every call.
    """

    quintic: Quintic
    v_end: np.ndarray
    _rows: list = field(init=False, repr=False, compare=False)
    _joints: list = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_rows", [])
        object.__setattr__(self, "_joints", self.quintic.coeffs.tolist())

    def _derived(self) -> list:
        """[velocity, acceleration, jerk, displacement] coefficient rows (each a tuple of (n,) arrays)."""
        rows = self._rows
        if not rows:
            c = self.quintic.coeffs
            d1 = c[:, 1:] * np.arange(1, c.shape[1])                          # as servo.quintic._derivative
            d2 = d1[:, 1:] * np.arange(1, d1.shape[1])
            ci = np.hstack([np.zeros((c.shape[0], 1)), c / np.arange(1, 7)])    # as Quintic.integral
            rows.extend(tuple(m.T) for m in (c, d1, d2, ci))
        return rows

    def state(self, tau: float):
        T = self.quintic.T
        v, a, j, ci = self._derived()
        if tau <= T:
            return _horner(ci, tau), _horner(v, tau), _horner(a, tau), _horner(j, tau)
        z = np.zeros_like(self.v_end)
        return _horner(ci, T) + self.v_end * (tau - T), self.v_end.copy(), z, z.copy()

    def velocity(self, tau: float) -> np.ndarray:
        if tau > self.quintic.T:
            return self.v_end.copy()
        x = float(tau)
        z = x * 0.0
        return np.array([(((((c5 + z) * x + c4) * x + c3) * x + c2) * x + c1) * x + c0
                         for c0, c1, c2, c3, c4, c5 in self._joints])

    def motion(self, tau: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``state(tau)`` without the displacement: (velocity, acceleration, jerk)."""
        if tau <= self.quintic.T:
            return tuple(_horner(r, tau) for r in self._derived()[:3])   # type: ignore[return-value]
        n = self.v_end.shape[0]
        return self.v_end.copy(), np.zeros(n), np.zeros(n)

    def states(self, taus: np.ndarray):
        q, T = self.quintic, self.quintic.T
        taus = np.asarray(taus, dtype=float)
        inside = taus <= T
        tc = np.minimum(taus, T)
        disp, vel, acc = q.integral(tc), q(tc), q(tc, 1)
        after = ~inside
        if np.any(after):
            disp[after] = q.integral(T) + np.outer(taus[after] - T, self.v_end)
            vel[after] = self.v_end
            acc[after] = 0.0
        return disp, vel, acc


@dataclass
class RuckigSegment:
    """A Ruckig trajectory (velocity interface); after its duration, constant velocity.

    Its jerk is reported as 0: Ruckig's binding gives position, velocity and acceleration, and a
    following quintic may start from any jerk (the limits bound |jerk|, not its rate of change).
    ``to_rest``: a stop, whose velocity and acceleration after its duration are exactly zero (not
    Ruckig's round-off, 1e-17 rad/s, which an arm told to stop would follow).
    """

    trajectory: Trajectory
    to_rest: bool = False

    def state(self, tau: float):
        p, v, a = self.trajectory.at_time(float(tau))
        v = np.asarray(v)
        if self.to_rest and tau >= self.trajectory.duration:
            v = np.zeros_like(v)
            a = v
        return np.asarray(p), v, np.asarray(a), np.zeros_like(v)

    def velocity(self, tau: float) -> np.ndarray:
        if self.to_rest and tau >= self.trajectory.duration:
            return np.zeros(self.trajectory.degrees_of_freedom)
        return np.asarray(self.trajectory.at_time(float(tau))[1])

    def states(self, taus: np.ndarray):
        return _states_by_loop(self, taus)


@dataclass
class LineSegment:
    """Motion along one joint-space direction: ``u · s(τ)``, with ``s`` a 1-D Ruckig trajectory.

    Attributes:
        trajectory: the 1-D profile of ``s`` (rad along the unit direction ``u``).
        u: the unit direction (n,).
    """

    trajectory: Trajectory
    u: np.ndarray

    def state(self, tau: float):
        p, v, a = (float(x[0]) for x in self.trajectory.at_time(float(tau)))
        if tau >= self.trajectory.duration:   # arrived: exactly at rest, not Ruckig's round-off
            v = a = 0.0
        return self.u * p, self.u * v, self.u * a, np.zeros_like(self.u)

    def velocity(self, tau: float) -> np.ndarray:
        if tau >= self.trajectory.duration:
            return np.zeros_like(self.u)
        return self.u * float(self.trajectory.at_time(float(tau))[1][0])

    def states(self, taus: np.ndarray):
        return _states_by_loop(self, taus)


@dataclass
class SumSegment:
    """Two segments followed at once (their displacements, velocities and accelerations add)."""

    first: Segment
    second: Segment

    def state(self, tau: float):
        a, b = self.first.state(tau), self.second.state(tau)
        return tuple(x + y for x, y in zip(a, b))

    def velocity(self, tau: float) -> np.ndarray:
        return self.first.velocity(tau) + self.second.velocity(tau)

    def states(self, taus: np.ndarray):
        return _states_by_loop(self, taus)
