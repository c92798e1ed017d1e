"""The goal of a static target, averaged over the last detections.

Each detection gives a goal: a camera position ``p`` (3,) m in the base frame and a turn ``ψ``
(rad) about the table normal (:mod:`.position`). The target does not move, so the goals of the
last ``window`` detections are one quantity seen with noise: their mean is the estimate and their
spread says how far the mean itself may still wander (its standard error, spread / √n).

The window keeps running sums of the goals' deviations from an anchor (a goal of the window), so
the mean and the spread cost O(1) per detection instead of O(window); the sums are recomputed
from the stored goals whenever the window has turned over once, so rounding cannot accumulate.
"""

from __future__ import annotations

import math

import numpy as np


class GoalWindow:
    """The last ``window`` goals ``(p (3,) m, ψ rad)``, their mean and their spread.

    Args:
        window: how many goals are kept (≥ 1).

    Raises:
        ValueError: ``window`` < 1.
    """

    def __init__(self, window: int) -> None:
        if int(window) < 1:
            raise ValueError(f"goal window must be >= 1 goal, got {window}")
        self.window = int(window)
        self._goals: list[tuple[float, float, float, float]] = []   # ring buffer: x, y, z, ψ
        self._next = 0                                               # where the next goal is written
        self._appends = 0
        self._anchor = (0.0, 0.0, 0.0, 0.0)
        self._sum = [0.0] * 4
        self._squares = [0.0] * 4

    def __len__(self) -> int:
        return len(self._goals)

    def append(self, position: np.ndarray, turn: float) -> None:
        """Add the goal at ``position`` (3,) m with ``turn`` (rad); the oldest leaves a full window."""
        x, y, z = (float(c) for c in position)
        goal = (x, y, z, float(turn))
        if not self._goals:
            self._anchor = goal
        if len(self._goals) < self.window:
            self._goals.append(goal)
        else:
            self._add(self._goals[self._next], -1.0)
            self._goals[self._next] = goal
        self._add(goal, 1.0)
        self._next = (self._next + 1) % self.window
        self._appends += 1
        if self._appends % self.window == 0:
            self._recompute()

    @property
    def last_turn(self) -> float:
        """The newest goal's turn (rad). Raises IndexError on an empty window."""
        if not self._goals:
            raise IndexError("the goal window is empty")
        return self._goals[self._next - 1][3]

    def mean(self) -> tuple[np.ndarray, float]:
        """The mean goal: position (3,) m and turn (rad). Raises IndexError on an empty window."""
        n = len(self._goals)
        if n == 0:
            raise IndexError("the goal window is empty")
        a, s = self._anchor, self._sum
        return np.array([a[0] + s[0] / n, a[1] + s[1] / n, a[2] + s[2] / n]), a[3] + s[3] / n

    def offset(self, position: np.ndarray, turn: float) -> tuple[float, float]:
        """How far the goal ``position`` (3,) m with ``turn`` (rad) is from the mean goal: the
        distance (m) and the turn's difference (rad, absolute). Raises IndexError on an empty window."""
        n = len(self._goals)
        if n == 0:
            raise IndexError("the goal window is empty")
        a, s = self._anchor, self._sum
        x, y, z = position.tolist()
        dx, dy, dz = x - (a[0] + s[0] / n), y - (a[1] + s[1] / n), z - (a[2] + s[2] / n)
        return math.sqrt(dx * dx + dy * dy + dz * dz), abs(turn - (a[3] + s[3] / n))

    def spread(self) -> tuple[float, float]:
        """The goals' standard deviations (population): of the position, the norm of the three
        coordinates' (m); of the turn (rad). Raises IndexError on an empty window."""
        n = len(self._goals)
        if n == 0:
            raise IndexError("the goal window is empty")
        var = [max(0.0, q / n - (s / n) ** 2) for s, q in zip(self._sum, self._squares)]
        return math.sqrt(var[0] + var[1] + var[2]), math.sqrt(var[3])

    def _add(self, goal: tuple[float, float, float, float], sign: float) -> None:
        for k, (g, a) in enumerate(zip(goal, self._anchor)):
            d = g - a
            self._sum[k] += sign * d
            self._squares[k] += sign * d * d

    def _recompute(self) -> None:
        """The sums afresh from the stored goals, anchored at the oldest of them."""
        self._anchor = self._goals[self._next]   # the window is full here: the oldest goal
        self._sum, self._squares = [0.0] * 4, [0.0] * 4
        for goal in self._goals:
            self._add(goal, 1.0)
