"""Frames in a real-time run: grabbed and detected on their own thread, handed over in a slot.

The control loop must never wait for a camera. :class:`FrameThread` grabs each frame when it is
due (a source that knows its capture times: the renderer, a replay) or as the source hands it
out (a live camera, whose ``grab`` blocks), runs the detector on it, and puts the detection into
a :class:`LatestSlot`; the control thread takes what is there at each tick without blocking.

The detector runs on the frame thread, not the control thread: a detection takes 10-50 ms (the
``cnn`` and the ``classical`` on this machine) where the controller period is 2 ms (UR) to 8 ms
(Fanuc), so on the control thread one detection would miss several deadlines in a row; on the
frame thread it delays only the next frame. The price is the interpreter lock: compiled code that
holds it while it runs (scipy's ``cKDTree`` in the classical detector's shape fit) holds up the
control thread as long; torch lets go of it. A frame thread that falls behind takes the newest
frame due and lets the older ones go by (``skip``, counted), as a live camera keeps only its
latest; the slot likewise keeps only the newest detection (one overwritten before the control
thread took it is counted: at 500 Hz ticks and 60 Hz frames, that takes a stalled control loop,
which the watchdog catches anyway).

:class:`InlineFeed` is the same contract on the caller's thread, for a test on a
:class:`~.clock.ManualClock` (deterministic: no thread).

:class:`LiveScene` is the ``--camera-source render`` source: the project's renderer drawing the
scene from the camera pose of the real-time simulated robot at the moment of capture.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, replace
from typing import Any, Callable, NamedTuple

from ..camera import Camera
from ..core.protocols import Detector, Frame, FrameSource
from ..perception.obb import OBB
from ..sim.frames import SceneFrames
from ..sim.render import Renderer
from ..sim.scene import Scene
from .clock import Clock

#: Longest single wait (s) of the frame thread, so that it notices the end of the run.
POLL = 0.05


class Detection(NamedTuple):
    """A frame's detection as the control thread receives it: capture time and when the detection
    was done (s, the run's clock), the box (None: not seen), the detector's wall time (s)."""

    t_capture: float
    t_done: float
    obb: OBB | None
    seconds: float


class LatestSlot:
    """One detection, the newest; :meth:`put` overwrites, :meth:`take` empties (never blocks
    longer than a dict assignment under a lock).

    Attributes:
        overwritten: detections replaced before anyone took them.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._item: Detection | None = None
        self.overwritten = 0

    def put(self, item: Detection) -> None:
        with self._lock:
            if self._item is not None:
                self.overwritten += 1
            self._item = item

    def take(self) -> Detection | None:
        with self._lock:
            item, self._item = self._item, None
            return item


@dataclass
class FeedStats:
    """What a feed did: frames grabbed and skipped, the newest capture time (s; None before the
    first), whether it ended (for any reason) and whether the stream itself ended (``exhausted``:
    a replay's last frame), the detector's wall times (s), and the exception that ended it."""

    grabbed: int = 0
    skipped: int = 0
    newest: float | None = None
    ended: bool = False
    exhausted: bool = False
    error: BaseException | None = None
    seconds: list[float] | None = None

    def __post_init__(self) -> None:
        self.seconds = [] if self.seconds is None else self.seconds


def _catch_up(source: FrameSource, now: float, stats: FeedStats) -> None:
    """Skip the frames due before the newest one due at ``now`` (a source with ``skip``)."""
    skip = getattr(source, "skip", None)
    if skip is None:
        return
    period = source.camera.T_D
    while (t := source.next_capture()) is not None and t + period <= now:
        skip()
        stats.skipped += 1


def _grab_detect(source: FrameSource, detector: Detector, clock: Clock, stats: FeedStats) -> Detection | None:
    """Grab the frame due (after catching up) and detect it; None at the end of the stream."""
    if source.next_capture() is not None:
        _catch_up(source, clock.now(), stats)
    frame = source.grab()
    if frame is None:
        stats.ended = stats.exhausted = True
        return None
    stats.grabbed += 1
    stats.newest = frame.t_capture
    w0 = time.perf_counter()
    obb = detector.detect_frame(frame)
    secs = time.perf_counter() - w0
    stats.seconds.append(secs)
    return Detection(frame.t_capture, clock.now(), obb, secs)


class _Feed:
    """What both feeds hold: the source, the detector, the clock, the observer and the counts.

    Args:
        source: any frame source; its capture times on ``clock``.
        detector: any detector (used on the feed's thread only).
        clock: the run's clock.
        on_frame: called on the feed's thread with each frame's detection (observers).
    """

    def __init__(self, source: FrameSource, detector: Detector, clock: Clock,
                 on_frame: Callable[[Detection], Any] | None = None) -> None:
        self.source, self.detector, self.clock = source, detector, clock
        self.slot = LatestSlot()
        self.stats = FeedStats()
        self.on_frame = on_frame

    def _next(self) -> Detection | None:
        """The due frame grabbed and detected, its observer told; None at the end of the stream."""
        item = _grab_detect(self.source, self.detector, self.clock, self.stats)
        if item is not None and self.on_frame is not None:
            self.on_frame(item)
        return item


class FrameThread(_Feed):
    """Grabs and detects frames on a daemon thread into :attr:`slot` (the module docstring);
    the arguments are :class:`_Feed`'s."""

    def __init__(self, source: FrameSource, detector: Detector, clock: Clock,
                 on_frame: Callable[[Detection], Any] | None = None) -> None:
        super().__init__(source, detector, clock, on_frame)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="ravs-frames", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def poll(self, now: float) -> list[Detection]:
        """The detection the thread left since the last poll (at most one), without waiting."""
        item = self.slot.take()
        return [] if item is None else [item]

    def close(self, timeout: float = 2.0) -> None:
        """Ask the thread to end and wait for it (a live ``grab`` that never returns is left to
        the daemon thread after ``timeout`` s)."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout)

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                t_next = self.source.next_capture()
                if t_next is not None:
                    while (wait := t_next - self.clock.now()) > 0:
                        if self._stop.wait(min(wait, POLL)):
                            return
                item = self._next()
                if item is None:
                    return
                self.slot.put(item)
        except BaseException as exc:     # reported to the control thread: its watchdog stops the robot
            self.stats.error = exc
        finally:
            self.stats.ended = True


class InlineFeed(_Feed):
    """:class:`FrameThread`'s contract on the caller's thread: :meth:`poll` grabs and detects
    every frame due by ``now`` (for a test on a manual clock; a source that blocks in ``grab``
    would block the caller: not for live cameras)."""

    def start(self) -> None:
        pass

    def poll(self, now: float) -> list[Detection]:
        out: list[Detection] = []
        while not self.stats.ended and (t := self.source.next_capture()) is not None and t <= now:
            item = self._next()
            if item is None:
                break
            out.append(item)
        if self.source.next_capture() is None:
            self.stats.ended = self.stats.exhausted = True
        return out

    def close(self) -> None:
        pass


class _LiveCamera:
    """The camera motion of :class:`~ravs_joint.sim.frames.SceneFrames` read from the real-time
    simulated robot at the time of the grab (``t`` is ignored: the pose is the one now)."""

    def __init__(self, driver: Any) -> None:
        self.driver = driver
        self.t_read = 0.0
        self._twist = None

    def pose(self, t: float):
        self.t_read, pose, self._twist = self.driver.camera_now()
        return pose

    def twist(self, t: float):
        return self._twist


class LiveScene:
    """``--camera-source render``: frames of the run's scene from the simulated robot's camera,
    captured every ``camera.T_D`` on the run's clock, drawn by ``renderer`` (None: the truth only,
    for the oracle). A frame's capture time is when the pose was read.

    Args:
        driver: a :class:`~.sim_driver.RealtimeSimRobot` (``camera_now``).
    """

    def __init__(self, camera: Camera, scene: Scene, driver: Any, renderer: Renderer | None) -> None:
        self.camera = camera
        self._motion = _LiveCamera(driver)
        self._frames = SceneFrames(camera, scene, self._motion, renderer)

    def next_capture(self) -> float:
        return self._frames.next_capture()

    def skip(self) -> None:
        self._frames.skip()

    def grab(self) -> Frame:
        frame = self._frames.grab()
        return replace(frame, t_capture=self._motion.t_read)
