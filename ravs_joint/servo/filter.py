"""Moving-average (MAVG) filter of size N: eq. (4) and (5), Algorithm 2's buffer ``B[3, N]``."""

from __future__ import annotations

import numpy as np


def moving_average(buffer: np.ndarray) -> np.ndarray:
    """``Σ_i N⁻¹ · x_i`` over the ``N`` rows of ``buffer`` (N, d): eq. (4)–(5)."""
    b = np.asarray(buffer, dtype=float)
    if b.ndim != 2 or b.shape[0] == 0:
        raise ValueError(f"buffer must have shape (N, d) with N >= 1, got {b.shape}")
    return b.sum(axis=0) / b.shape[0]


class MovingAverage:
    """Algorithm 2's buffer: starts as zeros (``B[3, N] ← 0``), ``push`` then average.

    Args:
        size: filter size N (≥ 1).
        dim: values per sample (3: ``r_n,x``, ``r_n,y``, ``φ_n``).
    """

    def __init__(self, size: int, dim: int = 3) -> None:
        if int(size) < 1:
            raise ValueError(f"filter size N must be >= 1, got {size}")
        self.size = int(size)
        self._buf = np.zeros((self.size, dim))
        self._next = 0

    def push(self, sample: np.ndarray) -> np.ndarray:
        """Replace the oldest sample by ``sample`` (dim,) and return the average (dim,)."""
        s = np.asarray(sample, dtype=float)
        if s.shape != self._buf.shape[1:]:
            raise ValueError(f"sample must have shape {self._buf.shape[1:]}, got {s.shape}")
        self._buf[self._next] = s
        self._next = (self._next + 1) % self.size
        return moving_average(self._buf)
