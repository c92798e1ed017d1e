"""Ruckig as the position-aware planner uses it: one call with its result code, the joint caps
that keep the camera within its Cartesian limits along a direction, and position-interface
trajectories as segments."""

from __future__ import annotations

import numpy as np
from ruckig import InputParameter, Result, Ruckig, RuckigError, Synchronization, Trajectory

from .segments import RuckigSegment, Segment, SumSegment

OK = (int(Result.Working), int(Result.Finished))


def calculate(otg: Ruckig, inp: InputParameter, syncs=(None,)) -> tuple[Trajectory | None, int]:
    """Ruckig's trajectory for ``inp`` and its result code, trying each synchronization of ``syncs``
    in turn (None: as ``inp`` says); ``(None, code)`` when none works. A code the Python binding's
    enum lacks (e.g. -101, a trajectory duration error) is kept as its number."""
    code = int(Result.Error)
    for sync in syncs:
        if sync is not None:
            inp.synchronization = sync
        traj = Trajectory(inp.degrees_of_freedom)
        try:
            code = int(otg.calculate(inp, traj))
        except RuckigError:
            code = int(Result.Error)
            continue
        except ValueError as exc:   # "-101 is not a valid Result"
            head = str(exc).split()[0] if str(exc) else ""
            code = int(head) if head.lstrip("-").isdigit() else int(Result.Error)
            continue
        if code in OK:
            return traj, code
    return None, code


#: Synchronizations tried for a multi-joint position trajectory, most coordinated first.
POSITION_SYNCS = (Synchronization.Phase, Synchronization.Time, Synchronization.No)


class AbsoluteSegment(RuckigSegment):
    """A position-interface Ruckig trajectory as a segment: displacements from its start ``origin``."""

    def __init__(self, trajectory: Trajectory, origin: np.ndarray) -> None:
        super().__init__(trajectory)
        self.origin = origin

    def state(self, tau: float):
        p, v, a, j = super().state(tau)
        if tau >= self.trajectory.duration:   # arrived: exactly at rest
            v, a = np.zeros_like(v), np.zeros_like(a)
        return p - self.origin, v, a, j

    def velocity(self, tau: float) -> np.ndarray:
        return self.state(tau)[1]


def cartesian_caps(J: np.ndarray, u: np.ndarray, linear: float, angular: float) -> np.ndarray:
    """Per-joint caps (nv,) so that moving along ``u`` (nv,) with ``|x_i| ≤ cap_i`` keeps the camera's
    linear and angular rate (``J`` (6, nv) times the joint rate) within ``linear`` and ``angular``."""
    norm_u = float(np.max(np.abs(u)))
    if norm_u == 0.0:
        return np.full(u.shape, np.inf)
    u = u / norm_u
    gains = (float(np.linalg.norm(J[:3] @ u)), float(np.linalg.norm(J[3:] @ u)))
    s_max = min(lim / g if g > 0 else np.inf for lim, g in zip((linear, angular), gains))
    return s_max * np.abs(u)




def duration(seg: Segment) -> float:
    """How long a segment moves (s)."""
    if isinstance(seg, SumSegment):
        return max(duration(seg.first), duration(seg.second))
    traj = getattr(seg, "trajectory", None)
    return float(traj.duration) if traj is not None else 0.0


def ruckig_1d(otg: Ruckig, start: tuple[float, float, float], target: float,
              limits: list[float]) -> tuple[Trajectory | None, int]:
    """A 1-D Ruckig position trajectory from ``start`` (s, ṡ, s̈) to ``target`` at rest within
    ``limits`` (velocity, acceleration, jerk)."""
    inp = InputParameter(1)
    inp.current_position, inp.current_velocity, inp.current_acceleration = [start[0]], [start[1]], [start[2]]
    inp.target_position, inp.target_velocity, inp.target_acceleration = [target], [0.0], [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [limits[0]], [limits[1]], [limits[2]]
    return calculate(otg, inp)


def sampled_displacement(traj: Trajectory, T_R: float) -> np.ndarray:
    """What the robot moves (per DoF) following ``traj``: its velocity sampled every ``T_R`` (s) from
    the start and held for the period, summed, until the trajectory's end (not the continuous
    integral: at a coarse T_R and a high jerk the two differ)."""
    ticks = np.arange(int(np.ceil(traj.duration / T_R)) + 1) * T_R
    return T_R * np.sum([np.asarray(traj.at_time(float(t))[1], dtype=float) for t in ticks], axis=0)
