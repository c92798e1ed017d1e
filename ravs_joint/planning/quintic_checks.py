"""What the limit guard's sufficient tests rest on: the exact maxima of three fixed quintic
profiles (a segment's quintic is linear in its boundary values), the round-off margin a bound
must clear to skip the exact check, and a direct LAPACK solve of eq. (10)."""

from __future__ import annotations

import numpy as np

from ..servo.quintic import Quintic

#: Relative round-off allowance of the sufficient tests: a bound must clear its limit by this share
#: to skip the exact check. The bounds and the exact check's values are sums of the power
#: coefficients, which for a quintic bounded by 1 on its interval sum to a few thousand at most
#: (the shifted Chebyshev polynomial's, 3363), so their round-off is below 1e-11 of the bound.
SURE_MARGIN = 1e-6

try:   # numpy.linalg.solve without its Python wrapper: the same LAPACK call (dgesv), the same numbers
    from numpy.linalg import _umath_linalg
    _GESV = _umath_linalg.solve
except (ImportError, AttributeError):  # pragma: no cover - a numpy without the private gufunc
    _GESV = None


def solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    if _GESV is not None:
        try:
            return _GESV(a, b, signature="dd->d")
        except (TypeError, ValueError):   # pragma: no cover - another numpy's gufunc signature
            pass
    return np.linalg.solve(a, b)


def profile_maxima(T: float) -> np.ndarray:
    """(3, 3) ``K[d, b]``: the exact ``max_{τ∈[0, T]} |u_b^(d)(τ)|`` of the quintic profiles with the
    boundary values ``(v, v̇, v̈) = (0, 1, 0), (0, 0, 1), (0, 0, 0)`` at 0 and ``(0, 0, 0), (0, 0, 0),
    (1, 0, 0)`` at T (``b``: a0, j0, Δ; ``d``: velocity, acceleration, jerk)."""
    start = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    end = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    q = Quintic.from_boundary(start, end, T)
    return np.array([q.abs_max(d) for d in range(3)])
