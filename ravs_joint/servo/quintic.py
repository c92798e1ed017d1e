"""The quintic of the paper: linear equation system eq. (10), solution eq. (11).

``v(t) = a0 + a1 t + … + a5 t⁵`` meets six boundary conditions
``v(t_s), v̇(t_s), v̈(t_s), v(t_t), v̇(t_t), v̈(t_t)``. Here ``v`` is whatever is planned: a
velocity of the camera twist (Cartesian planner) or of a joint (joint planner), so its first
and second derivatives are an acceleration and a jerk.

:class:`Quintic` evaluates many such polynomials at once (one per DoF) and finds the exact
maximum of ``|v|``, ``|v̇|`` and ``|v̈|`` over the interval from the roots of the next
derivative (a check at the samples only is not enough: between samples the profile can exceed a
limit, and so can the finite differences a controller measures).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def quintic_matrix(t_s: float, t_t: float) -> np.ndarray:
    """The matrix ``M`` (6, 6) of eq. (10): rows ``v, v̇, v̈`` at ``t_s`` then at ``t_t``."""
    def rows(t: float) -> list[list[float]]:
        return [[1.0, t, t**2, t**3, t**4, t**5],
                [0.0, 1.0, 2 * t, 3 * t**2, 4 * t**3, 5 * t**4],
                [0.0, 0.0, 2.0, 6 * t, 12 * t**2, 20 * t**3]]
    return np.array(rows(t_s) + rows(t_t))


def quintic_coefficients(b: np.ndarray, t_s: float, t_t: float) -> np.ndarray:
    """Coefficients ``q = M⁻¹ b`` of eq. (11).

    Args:
        b: boundary values (6,) ``[v_s, v̇_s, v̈_s, v_t, v̇_t, v̈_t]``, or (6, m) for m DoF.
        t_s, t_t: start and target time (s), ``t_t > t_s``.

    Returns:
        ``[a0 … a5]``, shape (6,) or (6, m).

    Note: with absolute times ``t_s ≫ t_t − t_s`` (seconds into a run, a 17 ms segment) ``M`` is
    badly conditioned; the planners therefore solve in local time, ``t_s = 0``, ``t_t = T``.
    """
    if not t_t > t_s:
        raise ValueError(f"quintic needs t_t > t_s, got t_s={t_s}, t_t={t_t}")
    b = np.asarray(b, dtype=float)
    if b.shape[0] != 6:
        raise ValueError(f"b must have shape (6,) or (6, m), got {b.shape}")
    return np.linalg.solve(quintic_matrix(t_s, t_t), b)


def _derivative(c: np.ndarray) -> np.ndarray:
    """Coefficients (m, d) low→high of the derivative of polynomials c (m, d+1)."""
    k = np.arange(1, c.shape[1])
    return c[:, 1:] * k


def _horner(c: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Row-wise evaluation: polynomial i (coefficients ``c[i]`` low→high) at the points ``x[i]``."""
    out = np.zeros_like(x)
    for k in range(c.shape[1] - 1, -1, -1):
        out = out * x + c[:, k:k + 1]
    return out


def _abs_max(c: np.ndarray, T: float) -> np.ndarray:
    """Exact max over τ∈[0, T] of |p(τ)| for polynomials with coefficients c (m, d+1) low→high.

    The interval is mapped to [0, 1] (coefficients scaled by T^k) so the root finding is well
    conditioned whatever the units; the candidates are the end points and the real roots of p'
    in (0, 1), found for all rows at once as eigenvalues of companion matrices. Rows whose
    derivative has a vanishing leading coefficient go through ``np.roots`` (lower degree).
    """
    m, d1 = c.shape
    cs = c * T ** np.arange(d1)  # p(s T) as a polynomial in s ∈ [0, 1]
    best = np.maximum(np.abs(cs[:, 0]), np.abs(cs.sum(axis=1)))
    dc = _derivative(cs)
    d = dc.shape[1] - 1
    if d < 1:
        return best
    scale = np.max(np.abs(dc), axis=1)
    lead = dc[:, -1]
    full = np.abs(lead) > 1e-9 * np.where(scale > 0, scale, 1.0)
    if np.any(full):
        comp = np.zeros((int(full.sum()), d, d))
        if d > 1:
            comp[:, 1:, :-1] = np.eye(d - 1)
        comp[:, :, -1] = -dc[full, :-1] / lead[full, None]
        roots = np.linalg.eigvals(comp)
        ok = (np.abs(roots.imag) <= 1e-7) & (roots.real > 0.0) & (roots.real < 1.0)
        x = np.where(ok, roots.real, 0.0)
        vals = np.where(ok, np.abs(_horner(cs[full], x)), 0.0)
        best[full] = np.maximum(best[full], vals.max(axis=1))
    for i in np.flatnonzero(~full):
        coeffs = np.trim_zeros(np.where(np.abs(dc[i]) > 1e-12 * scale[i], dc[i], 0.0), "b")
        if coeffs.size > 1:
            r = np.roots(coeffs[::-1])
            r = r.real[(np.abs(r.imag) <= 1e-7) & (r.real > 0.0) & (r.real < 1.0)]
            if r.size:
                best[i] = max(best[i], float(np.max(np.abs(np.polynomial.polynomial.polyval(r, cs[i])))))
    return best


@dataclass(frozen=True)
class Quintic:
    """m quintics over ``[0, T]`` (local time τ = t − t_s).

    Attributes:
        coeffs: (m, 6) coefficients low→high in τ.
        T: duration (s).
    """

    coeffs: np.ndarray
    T: float

    @classmethod
    def from_boundary(cls, start: np.ndarray, target: np.ndarray, T: float) -> "Quintic":
        """Solve eq. (10)–(11) on ``[0, T]``.

        Args:
            start: (3, m) rows ``v_s, v̇_s, v̈_s``.
            target: (3, m) rows ``v_t, v̇_t, v̈_t``.
            T: duration ``t_t − t_s`` (s).
        """
        start = np.atleast_2d(np.asarray(start, dtype=float))
        target = np.atleast_2d(np.asarray(target, dtype=float))
        if start.shape[0] != 3 or start.shape != target.shape:
            raise ValueError(f"start and target must both have shape (3, m), got {start.shape} and {target.shape}")
        b = np.vstack([start, target])
        return cls(quintic_coefficients(b, 0.0, T).T.copy(), float(T))

    def __call__(self, tau: np.ndarray | float, derivative: int = 0) -> np.ndarray:
        """Value (m,) or (len(tau), m) of the ``derivative``-th derivative at local times ``tau`` (s)."""
        c = self.coeffs
        for _ in range(derivative):
            c = _derivative(c)
        tau_arr = np.asarray(tau, dtype=float)
        out = np.polynomial.polynomial.polyval(tau_arr, c.T)  # (m,) or (m, len)
        return out.T if tau_arr.ndim else out

    def integral(self, tau: np.ndarray | float) -> np.ndarray:
        """``∫_0^τ v`` (m,) or (len(tau), m): the displacement (e.g. joint position change, rad)."""
        k = np.arange(1, 7)
        ci = np.hstack([np.zeros((self.coeffs.shape[0], 1)), self.coeffs / k])
        tau_arr = np.asarray(tau, dtype=float)
        out = np.polynomial.polynomial.polyval(tau_arr, ci.T)
        return out.T if tau_arr.ndim else out

    def abs_max(self, derivative: int = 0) -> np.ndarray:
        """Exact ``max_{τ∈[0,T]} |v⁽ᵈ⁾(τ)|`` per DoF (m,), from the roots of ``v⁽ᵈ⁺¹⁾``."""
        c = self.coeffs
        for _ in range(derivative):
            c = _derivative(c)
        return _abs_max(c, self.T)
