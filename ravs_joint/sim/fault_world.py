"""The faults of :mod:`.faults` applied in the simulated world.

* :class:`FaultyDetector` wraps the detector: ``nan`` and ``outlier``.
* :class:`FaultyFrames` wraps the scene's frames: ``dropout``, ``framedrop`` (frames never
  delivered), ``jitter`` (:attr:`~ravs_joint.core.protocols.Frame.delay`), ``lost`` (drawn without
  the target, no truth) and ``jump`` (the scene of :class:`SceneTimeline` at the capture time).
* :class:`SceneTimeline`: the object's pose over time, for the frames and the ground-truth errors.
* :class:`StalledDriver` wraps the simulated robot: ``stall``.
* :class:`FaultHooks` is what the world holds: it attaches the wrappers to the simulated robot and
  its frames (:func:`~ravs_joint.sim.loop.simulate`) and computes the errors against the timeline.

Every random draw comes from generators seeded by the run's seed, one per wrapper.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..camera import Camera
from ..core.protocols import Frame, FrameSource, RobotDriver, RobotState
from ..errors import ConfigError
from ..perception.obb import OBB
from .faults import Dropout, FrameDrop, Faults, Jitter, Jump, Lost, NanDetections, Outliers, Stall
from .frames import SceneFrames
from .render import Renderer
from .robot import SimulatedRobot
from .scene import Scene

#: Float round-off allowed when a time is compared with a fault's start or end (s).
TIME_EPS = 1e-9
#: Standard deviation of |N(0, 1)|: a jitter of std s draws s / HALF_NORMAL_STD · |N(0, 1)|.
HALF_NORMAL_STD = float(np.sqrt(1.0 - 2.0 / np.pi))
_FIELDS = ("cx", "cy", "w", "h", "angle")


def fault_rng(seed: int, stream: int) -> np.random.Generator:
    """The generator of one fault wrapper: the run's ``seed`` and the wrapper's ``stream``."""
    return np.random.default_rng([int(seed), 14, int(stream)])


def _within(t: float, t0: float, duration: float) -> bool:
    return t0 - TIME_EPS <= t < t0 + duration - TIME_EPS


class FaultyDetector:
    """A detector whose detections are sometimes NaN (``nan_p``) or random boxes (``outlier_p``).

    Args:
        inner: the detector.
        camera: the image the random boxes are drawn in.
        nan_p, outlier_p: the fractions (0-1) of the detections (not of the frames) changed.
        rng: its generator (two draws per detection, whatever happens, so runs stay comparable).

    Attributes:
        nan_count, outlier_count: detections changed so far.
    """

    def __init__(self, inner: Any, camera: Camera, nan_p: float, outlier_p: float, rng: np.random.Generator) -> None:
        self.inner, self.camera, self.nan_p, self.outlier_p, self._rng = inner, camera, nan_p, outlier_p, rng
        self.kind = inner.kind
        self.needs_image = inner.needs_image
        self.nan_count = self.outlier_count = 0

    def reset(self) -> None:
        self.inner.reset()

    def settings(self) -> dict[str, Any]:
        """The wrapped detector's settings (run.json)."""
        return self.inner.settings()

    def detect_frame(self, frame: Frame) -> OBB | None:
        obb = self.inner.detect_frame(frame)
        u_nan, u_out = self._rng.random(2)
        if obb is None:
            return None
        if u_nan < self.nan_p:
            self.nan_count += 1
            return self._with_nans(obb)
        if u_out < self.outlier_p:
            self.outlier_count += 1
            return self._random_box()
        return obb

    def _with_nans(self, obb: OBB) -> OBB:
        """``obb`` with NaN in a random non-empty subset of its geometric fields."""
        mask = self._rng.random(len(_FIELDS)) < 0.5
        mask[self._rng.integers(len(_FIELDS))] = True
        return replace(obb, **{f: float("nan") for f, m in zip(_FIELDS, mask) if m})

    def _random_box(self) -> OBB:
        """A box anywhere in the image: centre uniform, sides 4 px to half the shorter image side, any angle."""
        W, H = self.camera.width, self.camera.height
        cx, cy = self._rng.uniform(0, W), self._rng.uniform(0, H)
        w, h = self._rng.uniform(4.0, 0.5 * min(W, H), 2)
        return OBB.make(cx, cy, w, h, self._rng.uniform(-0.5 * np.pi, 0.5 * np.pi), 1.0)


@dataclass(frozen=True)
class SceneTimeline:
    """The object's pose over time: ``scenes[i]`` holds from ``starts[i]`` (s) on, ``starts[0] = 0``;
    each scene has its ``renderers[i]`` (None without images).

    Attributes:
        T_R: the controller period (s): row k of the recorded poses is tick k, at ``k · T_R``.
    """

    starts: tuple[float, ...]
    scenes: tuple[Scene, ...]
    renderers: tuple[Renderer | None, ...]
    T_R: float

    @classmethod
    def of(cls, scene: Scene, renderer: Renderer | None, jumps: list[Jump], camera: Camera, working_distance: float,
           T_R: float) -> "SceneTimeline":
        """The timeline of ``scene`` under ``jumps``: each moves the object by ``px · Z / fx`` (m)
        along the table's x axis (the home image's x), ``Z`` the working distance (m)."""
        starts, scenes, renderers = [0.0], [scene], [renderer]
        for jump in sorted(jumps, key=lambda j: j.t0):
            moved = replace(scenes[-1], center=scenes[-1].center + jump.px * working_distance / camera.fx * scene.axes[:, 0])
            starts.append(jump.t0)
            scenes.append(moved)
            renderers.append(None if renderer is None else replace(renderer, scene=moved))
        return cls(tuple(starts), tuple(scenes), tuple(renderers), float(T_R))

    def index(self, t: float) -> int:
        """Which scene holds at ``t`` (s)."""
        return int(np.searchsorted(np.asarray(self.starts) - TIME_EPS, t, side="right")) - 1

    def errors(self, poses_R: np.ndarray, poses_p: np.ndarray, camera: Camera, target_px: np.ndarray,
               phi_target: float) -> np.ndarray:
        """:meth:`Scene.errors` of each tick's pose against the scene that holds at its time."""
        k = np.arange(len(poses_p))
        which = np.array([self.index(t) for t in k * self.T_R], dtype=int)
        out = np.zeros((len(poses_p), 4))
        for i, scene in enumerate(self.scenes):
            rows = which == i
            if rows.any():
                out[rows] = scene.errors(poses_R[rows], poses_p[rows], camera, target_px, phi_target)
        return out


class FaultyFrames:
    """The scene's frames with ``dropout``, ``framedrop``, ``jitter``, ``lost`` and ``jump``.

    A dropped or lost frame is never delivered: :meth:`next_capture` skips it. Frames captured
    from a ``jump`` on see the timeline's scene; from ``lost`` on, no target and no truth.

    Attributes:
        delivered, dropped: frame counts so far.
    """

    def __init__(self, inner: SceneFrames, timeline: SceneTimeline, faults: Faults, rng: np.random.Generator) -> None:
        self.inner, self.timeline, self._rng = inner, timeline, rng
        self.camera = inner.camera
        self.dropouts: list[Dropout] = faults.of(Dropout)
        drop = faults.first(FrameDrop)
        self.drop_p = 0.0 if drop is None else drop.p
        jitter = faults.first(Jitter)
        self.jitter_scale = 0.0 if jitter is None else jitter.std_ms * 1e-3 / HALF_NORMAL_STD
        lost = faults.first(Lost)
        self.lost_at = np.inf if lost is None else lost.t0
        self.delivered = self.dropped = 0
        self._kept: float | None = None       # the next capture time, judged delivered

    def _dropped(self, t: float) -> bool:
        if any(_within(t, d.t0, d.duration) for d in self.dropouts):
            return True
        return self.drop_p > 0.0 and self._rng.random() < self.drop_p

    def next_capture(self) -> float | None:
        """The next capture time (s) of a frame that will be delivered."""
        while True:
            t = self.inner.next_capture()
            if t is None or t == self._kept:
                return t
            if not self._dropped(t):
                self._kept = t
                return t
            self.inner.skip()
            self.dropped += 1

    def grab(self) -> Frame | None:
        t = self.next_capture()
        if t is None:
            return None
        i = self.timeline.index(t)
        self.inner.scene, self.inner.renderer = self.timeline.scenes[i], self.timeline.renderers[i]
        self.inner.hide_target = t >= self.lost_at - TIME_EPS
        frame = self.inner.grab()
        self._kept = None
        self.delivered += 1
        if self.jitter_scale > 0.0:
            frame = replace(frame, delay=self.jitter_scale * abs(float(self._rng.normal())))
        return frame


class StalledDriver:
    """The simulated robot whose reported ``q`` and ``q̇`` stay those read just before each stall's
    start while ``t`` is in ``[t0, t0 + duration)``; commands are executed and the clock runs on."""

    def __init__(self, sim: SimulatedRobot, stalls: list[Stall]) -> None:
        self.sim, self.stalls = sim, stalls
        self.T_R = sim.T_R
        self._last: RobotState | None = None

    def read_state(self) -> RobotState:
        state = self.sim.read_state()
        if self._last is not None and any(_within(state.t, s.t0, s.duration) for s in self.stalls):
            return RobotState(state.t, self._last.q, self._last.qd)
        self._last = state
        return state

    def send_velocity(self, qd: np.ndarray) -> None:
        self.sim.send_velocity(qd)

    def stop(self) -> None:
        self.sim.stop()


@dataclass
class FaultHooks:
    """The faults a simulated world applies around the loop (the detector is wrapped at build).

    Attributes:
        faults: the run's faults.
        timeline: the object's pose over time.
        seed: the run's seed.
        frames: the frame wrapper of the last :meth:`attach` (its counts), None before.
    """

    faults: Faults
    timeline: SceneTimeline
    seed: int
    frames: FaultyFrames | None = field(default=None, init=False)

    def attach(self, sim: SimulatedRobot, source: FrameSource) -> tuple[RobotDriver, FrameSource]:
        """The driver and the frame source of a run: ``sim`` and ``source`` wrapped as the faults ask.

        Raises:
            ConfigError: frame faults with a source that is not the simulated scene (a replay).
        """
        driver: RobotDriver = StalledDriver(sim, self.faults.of(Stall)) if self.faults.of(Stall) else sim
        if not any(self.faults.of(c) for c in (Dropout, FrameDrop, Jitter, Lost, Jump)):
            return driver, source
        if not isinstance(source, SceneFrames):
            raise ConfigError("--fault dropout, framedrop, jitter, lost and jump need the simulated camera, not a replay")
        self.frames = FaultyFrames(source, self.timeline, self.faults, fault_rng(self.seed, 2))
        return driver, self.frames

    def errors(self, poses_R: np.ndarray, poses_p: np.ndarray, camera: Camera, target_px: np.ndarray,
               phi_target: float) -> np.ndarray:
        """The ground-truth errors (K, 4) of the recorded ticks against the object's pose then."""
        return self.timeline.errors(poses_R, poses_p, camera, target_px, phi_target)


def faulty_detector(detector: Any, faults: Faults, camera: Camera, seed: int) -> Any:
    """``detector`` wrapped for ``nan`` and ``outlier``, or itself when neither is given."""
    nan, out = faults.first(NanDetections), faults.first(Outliers)
    if nan is None and out is None:
        return detector
    return FaultyDetector(detector, camera, 0.0 if nan is None else nan.p, 0.0 if out is None else out.p,
                          fault_rng(seed, 1))
