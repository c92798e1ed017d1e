"""The servo front end shared by every planner: Algorithm 1's normalize, Algorithm 2's filter.

Per detection: ``r = ξ − c`` and ``e_φ`` (computed by the caller from the OBB) are normalized
(eq. 2–3) and pushed through the moving average (eq. 4–5). A lost detection pushes zeros, so
the targets decay to rest over N frames instead of jumping.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from ..config import Params, between, non_negative, param, positive
from ..servo import MovingAverage, ServoError, normalize_direction, normalize_orientation


def positive_or_auto(value: Any, where: str) -> float | str:
    """A positive number, or the word ``auto``."""
    return "auto" if value == "auto" else positive(value, where)


#: The largest moving-average size N (frames). The average starts from zeros, so N frames pass
#: before a detection counts in full (1000: 17 s at 60 fps, 1 s at the fastest camera, 1000 Hz);
#: a larger N leaves the arm all but still for a whole run and costs memory and time per frame.
MAX_N = 1000


@dataclass(frozen=True)
class ServoParams(Params):
    """Parameters of the paper's pipeline, section ``servo`` (the paper gives no values; ours are
    in configs/planner).

    Attributes:
        U_r: vicinity of the direction (px), eq. (2); ``"auto"``: chosen from the limits and the
            loop's delay (:mod:`ravs_joint.servo.vicinity`) when the run is built.
        U_phi: vicinity of the orientation (rad), eq. (3); ``"auto"`` likewise.
        aligned_tol_px: ``‖r‖`` at or below which the direction counts as aligned (px).
        aligned_tol_rad: ``|e_φ|`` at or below which the orientation counts as aligned (rad).
        N: moving-average size, eq. (4)–(5): 1 to :data:`MAX_N` frames.
        rest_px: the rest band (px) of the direction: once the *filtered* direction and
            orientation are within their bands the servo rests (zero direction); it leaves the
            rest when the mean of the raw errors seen while resting (the last :data:`REST_WINDOW`
            N detections) is outside a band by more than two of its standard errors. At rest
            the error is static, so that mean is the error itself, to its standard error: the
            arm stops within the band, not within the band plus the detections' noise. 0 turns
            the rest off.
        rest_rad: the orientation's band (rad).
    """

    SECTION = "servo"
    U_r: float | str = param(30.0, positive_or_auto)
    U_phi: float | str = param(0.1745, positive_or_auto)
    aligned_tol_px: float = param(0.0, non_negative)
    aligned_tol_rad: float = param(0.0, non_negative)
    N: int = param(5, between(1, MAX_N, "frames (the average starts from zeros: a larger N holds the arm still)"))
    rest_px: float = param(0.0, non_negative)
    rest_rad: float = param(0.0, non_negative)


#: The rest's window of raw errors, in filter lengths N.
REST_WINDOW = 24


class FrontEndOutput(NamedTuple):
    """One detection through the front end: the filtered normalized direction ``r_nf`` (2,) and
    orientation ``phi_nf``, whether the detection itself was ``aligned``, and whether the servo
    rests (``at_rest``: the filtered error inside the noise band; then ``r_nf`` and ``phi_nf`` are 0)."""

    r_nf: np.ndarray
    phi_nf: float
    aligned: bool
    at_rest: bool = False


class ServoFrontEnd:
    """Normalization and MAVG filter of Algorithms 1–2, and the rest band; one instance per run."""

    def __init__(self, params: ServoParams) -> None:
        if "auto" in (params.U_r, params.U_phi):
            raise ValueError("ServoFrontEnd needs numeric U_r and U_phi: resolve 'auto' first (servo.vicinity)")
        self.params = params
        self._mavg = MovingAverage(params.N, 3)
        self._resting = False
        self._seen: deque = deque(maxlen=REST_WINDOW * params.N)    # raw (r_x px, r_y px, e_φ rad) at rest

    def reset(self) -> None:
        """Start afresh, as at the session's start: the average from zeros, no rest (after a
        detection timeout, the errors seen before it are stale)."""
        self._mavg = MovingAverage(self.params.N, 3)
        self._resting = False
        self._seen.clear()

    def update(self, error: ServoError | None) -> FrontEndOutput:
        """Push one detection's error (None when the target was not seen)."""
        p = self.params
        if error is None:
            f = self._mavg.push(np.zeros(3))
            return FrontEndOutput(f[:2].copy(), float(f[2]), False, False)
        r_n = normalize_direction(error.r, p.U_r, p.aligned_tol_px)
        phi_n = normalize_orientation(error.e_phi, p.U_phi, p.aligned_tol_rad)
        f = self._mavg.push(np.array([r_n[0], r_n[1], phi_n]))
        aligned = bool(not r_n.any() and phi_n == 0.0)
        if p.rest_px > 0 or p.rest_rad > 0:
            if self._resting:
                self._seen.append((float(error.r[0]), float(error.r[1]), float(error.e_phi)))
                self._resting = not self._left_band()
            else:
                # inside the vicinities the filtered normalized values are the filtered errors over U
                self._resting = (float(np.hypot(f[0], f[1])) * p.U_r <= p.rest_px
                                 and abs(float(f[2])) * p.U_phi <= p.rest_rad)
                self._seen.clear()
            if self._resting:
                return FrontEndOutput(np.zeros(2), 0.0, aligned, True)
        return FrontEndOutput(f[:2].copy(), float(f[2]), aligned, False)

    def _left_band(self) -> bool:
        """True when the raw errors seen at rest put the error outside its band by more than two
        standard errors of their mean (after N of them: a spread needs a few)."""
        p, n = self.params, len(self._seen)
        if n < p.N:
            return False
        seen = np.array(self._seen)
        mean, spread = seen.mean(axis=0), seen.std(axis=0)
        margin = 2.0 / np.sqrt(n)
        off_px = float(np.hypot(mean[0], mean[1])) - margin * float(np.hypot(spread[0], spread[1]))
        off_rad = abs(float(mean[2])) - margin * float(spread[2])
        return (p.rest_px > 0 and off_px > p.rest_px) or (p.rest_rad > 0 and off_rad > p.rest_rad)
