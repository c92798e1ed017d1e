"""Which detections the servo takes: the tests a box must pass before it reaches the filter.

A detector can return garbage: NaN fields, a box outside the image, a box of the wrong size or
shape, a box far from where the target was a frame ago (a look-alike, a reflection). The
:class:`DetectionGate` checks each box against what the run knows (the image, the task's object
at the working distance, how fast the camera can move the target's image) and against the recent
track; a rejected box is handled as a missing one. The same parameters say how long the servo
waits for an accepted detection before it brakes to rest (``timeout``) and before the target
counts as lost for good (``lost_after``); :class:`~ravs_joint.core.servo.ServoCore` keeps that clock.

Units: pixels, seconds (the capture times of the frames), radians.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Any

from ..camera import Camera
from ..config import Params, at_least, non_negative, number, param, positive
from ..errors import ConfigError
from ..perception.obb import OBB
from ..servo.mapping import CartesianLimits
from ..servo.task import TaskSpec


def factor(value: Any, where: str) -> float:
    """``value`` as a finite ratio of at least 1 (a band ``[1/value, value]`` around an expected value)."""
    v = number(value, where)
    if v < 1.0:
        raise ConfigError(f"{where}: must be a factor of at least 1 (a band from 1/x to x), got {value!r}")
    return v


@dataclass(frozen=True)
class GateParams(Params):
    """Section ``detector.gate``: the tests of every detection, and how long the servo waits for one.

    Attributes:
        timeout: s without an accepted detection after which the arm brakes to rest (and the
            track counts as stale: the next box may be anywhere, see :class:`DetectionGate`).
        lost_after: s without an accepted detection after which the target is lost for good
            (``TARGET_LOST``); at least ``timeout``.
        size_ratio: the box's long side must be within this factor of the long side the task's
            object has in the image at the working distance (px).
        track_size_ratio: ... and within this factor of the median long side of the recent track.
        aspect_ratio: the box's long/short side ratio must be within this factor of the task's.
        jump_margin_px: px allowed beyond the farthest the camera could have moved the target's
            image since the last accepted detection (detection noise, the held DoF).
        track_window: accepted detections whose median long side is the track's size.
    """

    SECTION = "detector.gate"
    timeout: float = param(0.25, positive)
    lost_after: float = param(2.0, positive)
    size_ratio: float = param(2.0, factor)
    track_size_ratio: float = param(1.5, factor)
    aspect_ratio: float = param(1.5, factor)
    jump_margin_px: float = param(20.0, non_negative)
    track_window: int = param(10, at_least(1))

    def __post_init__(self) -> None:
        if self.lost_after < self.timeout:
            raise ConfigError(f"{self.SECTION}.lost_after: must be at least {self.SECTION}.timeout "
                              f"({self.timeout:g} s), got {self.lost_after:g}")


@dataclass(frozen=True)
class TaskView:
    """What a run knows of the target's image.

    Attributes:
        width, height: image size (px).
        long_px: the long side of the object's box in the image at the working distance (px).
        aspect: the object's long side over its short side (≥ 1).
        speed_px: the fastest the camera can move the target's image (px/s): its translation at
            ``v_max`` and its turn at ``w_max`` about the optical axis, for a point as far from
            the principal point as the image's farthest corner.
    """

    width: float
    height: float
    long_px: float
    aspect: float
    speed_px: float

    @classmethod
    def of(cls, camera: Camera, task: TaskSpec, distance: float, cartesian: CartesianLimits) -> "TaskView":
        """The view of ``task``'s object by ``camera`` at ``distance`` (m), the camera within ``cartesian``."""
        f = max(camera.fx, camera.fy)
        corner = max(math.hypot(u - camera.cx, v - camera.cy) for u in (0.0, camera.width) for v in (0.0, camera.height))
        return cls(float(camera.width), float(camera.height), 0.5 * (camera.fx + camera.fy) * task.object_size[0] / distance,
                   task.aspect, f * cartesian.v_max / distance + cartesian.w_max * corner)


def within(value: float, expected: float, ratio: float) -> bool:
    """True if ``value`` is within a factor ``ratio`` (≥ 1) of ``expected`` (both > 0)."""
    return expected / ratio <= value <= expected * ratio


def _finite(obb: OBB) -> str:
    fields = {"cx": obb.cx, "cy": obb.cy, "w": obb.w, "h": obb.h, "angle": obb.angle, "score": obb.score}
    bad = [f"{k}={v!r}" for k, v in fields.items() if not math.isfinite(v)]
    return f"not finite: {', '.join(bad)}" if bad else ""


def stateless_reason(obb: OBB, view: TaskView, p: GateParams) -> str:
    """Why ``obb`` cannot be the target whatever the track ("" when it can): not finite, centre
    outside the image, sides not positive, long side or aspect implausible for the task."""
    why = _finite(obb)
    if why:
        return why
    if not (0.0 <= obb.cx <= view.width and 0.0 <= obb.cy <= view.height):
        return f"centre ({obb.cx:.1f}, {obb.cy:.1f}) px outside the {view.width:g}x{view.height:g} image"
    long_, short = max(obb.w, obb.h), min(obb.w, obb.h)
    if short <= 0.0:
        return f"sides {obb.w:.3g} x {obb.h:.3g} px: not a box"
    if not within(long_, view.long_px, p.size_ratio):
        return f"long side {long_:.1f} px, expected {view.long_px:.1f} px within x{p.size_ratio:g}"
    if not within(long_ / short, view.aspect, p.aspect_ratio):
        return f"aspect {long_ / short:.2f}, the task's {view.aspect:.2f} within x{p.aspect_ratio:g}"
    return ""


class DetectionGate:
    """The tests of every detection of one session (a track of the accepted ones).

    A box is accepted when it passes :func:`stateless_reason` and, while the track is fresh (an
    accepted box less than ``timeout`` ago, capture times), has a long side within
    ``track_size_ratio`` of the track's and a centre at most ``speed_px · Δt + jump_margin_px``
    from the last accepted centre (``Δt`` between their captures). The first box of a session is
    taken on the stateless tests alone; once the track is stale, a box is taken when it agrees
    (the same jump test) with the last box that passed the stateless tests, accepted or not: two
    boxes in a row in one place re-acquire the target, a single outlier does not.

    Args:
        params: the thresholds.
        view: the run's image and the task's object in it.
    """

    def __init__(self, params: GateParams, view: TaskView) -> None:
        self.params = params
        self.view = view
        self._sizes: deque[float] = deque(maxlen=params.track_window)
        self._last: tuple[float, float, float] | None = None      # (t, cx, cy) of the last accepted box
        self._seen: tuple[float, float, float] | None = None      # ... of the last box that passed the stateless tests

    def reset(self) -> None:
        """Forget the track (a new session)."""
        self._sizes.clear()
        self._last = self._seen = None

    def _jump(self, obb: OBB, t: float, ref: tuple[float, float, float]) -> str:
        t0, cx, cy = ref
        dt = max(0.0, t - t0)
        limit = self.view.speed_px * dt + self.params.jump_margin_px
        d = math.hypot(obb.cx - cx, obb.cy - cy)
        return "" if d <= limit else f"centre moved {d:.1f} px in {dt:.3f} s, at most {limit:.1f} px"

    def check(self, obb: OBB, t: float) -> tuple[bool, str]:
        """Test ``obb`` captured at ``t`` (s); an accepted box joins the track.

        Returns:
            ``(accepted, reason)``: the reason names the test that failed and its values ("" when accepted).
        """
        p = self.params
        why = stateless_reason(obb, self.view, p)
        if why:
            return False, why
        seen, self._seen = self._seen, (float(t), obb.cx, obb.cy)
        long_ = max(obb.w, obb.h)
        if self._last is not None and t - self._last[0] <= p.timeout:
            track = sorted(self._sizes)[len(self._sizes) // 2]
            if not within(long_, track, p.track_size_ratio):
                return False, f"long side {long_:.1f} px, the track's {track:.1f} px within x{p.track_size_ratio:g}"
            why = self._jump(obb, t, self._last)
            if why:
                return False, why
        elif self._last is not None:
            why = self._jump(obb, t, seen) if seen is not None else "the track is stale"
            if why:
                return False, f"re-acquiring (no accepted box for {t - self._last[0]:.3f} s): {why} since the last box seen"
        self._last = self._seen
        self._sizes.append(long_)
        return True, ""
