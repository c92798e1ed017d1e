"""An Intel RealSense colour stream as a frame source, through pyrealsense2 (extra ``[realsense]``).

:class:`RealSenseSource` reads bgr8 colour frames from anything with ``try_wait_for_frames``:
a started ``rs.pipeline`` (:meth:`RealSenseSource.live`, by serial), the ``rs.syncer`` of a
played-back recording (:meth:`RealSenseSource.playback`) or of a ``rs.software_device`` (the tests).

Intrinsics: the colour stream profile's (``fx, fy, ppx, ppy``, size, fps) become the project's
:class:`~ravs_joint.camera.Camera` (:attr:`RealSenseSource.camera`). Given the camera config the
servo uses (``expected``), they are compared with it: a different image size is refused, focal
lengths more than ``tolerance`` apart (relative) or a principal point more than ``tolerance``
times the focal length apart, and a distortion the pinhole model lacks, are warned about
(``strict=True``: refused). Use the source's own ``camera`` for the servo when they differ.

Time: frames carry the device's hardware timestamp (ms). On the loop's clock (s) a frame is at
``t = start + (ts - ts0) / 1000``, with ``ts0`` the first frame's timestamp and ``start`` the loop
time the first frame is taken to be captured at. Given ``start`` (a playback, a test), the offset
is fixed for the session. Without it (a live camera) the offset is the smallest ``arrival - ts``
seen so far, ``arrival`` the clock (``clock``, ``time.monotonic`` unless another is given) when a
frame is taken: each frame arrives after its capture, so the least delayed one bounds the offset
best; a first frame that waited in the stream's queue (taken late, when the loop starts) no
longer shifts every later frame by its wait, and the offset settles on the transport delay (a
few ms over USB) within the first frames. The device's own spacing of frames is kept (no host
jitter) but where the offset tightens, and a frame is never put before the one taken before it.
The device clock's drift against the host (ppm) is not corrected.
"""

from __future__ import annotations

import time
import warnings
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..camera import Camera
from ..core.protocols import Frame
from ..errors import DeviceError
from .closing import ClosingSource

INSTALL = "pip install ravs-joint[realsense]"
#: Relative tolerance between the device's intrinsics and the servo's camera config.
TOLERANCE = 0.01
#: How long :meth:`RealSenseSource.grab` waits for a frame (ms).
TIMEOUT_MS = 5000
#: The slice of that wait after which a playback's end is checked (ms).
POLL_MS = 100


def import_rs() -> Any:
    """pyrealsense2, or a one-line :class:`DeviceError` naming the extra."""
    try:
        import pyrealsense2 as rs
    except ImportError as exc:
        missing = "" if "pyrealsense2" in str(exc) else f" ({exc})"
        raise DeviceError(f"RealSense source: pyrealsense2 is not installed or cannot load{missing}: {INSTALL}") from None
    return rs


def camera_from_profile(profile: Any, name: str = "realsense") -> tuple[Camera, str | None]:
    """The :class:`Camera` of a colour ``rs.video_stream_profile``, and a note on its distortion
    model when it has one the pinhole model lacks (non-zero coefficients), else None."""
    vp = profile.as_video_stream_profile()
    i = vp.intrinsics
    cam = Camera(int(i.width), int(i.height), float(i.fx), float(i.fy), float(i.ppx), float(i.ppy), float(vp.fps()), name)
    coeffs = [float(c) for c in i.coeffs]
    note = None if not any(abs(c) > 1e-9 for c in coeffs) else f"distortion {i.model} {coeffs} (not modelled)"
    return cam, note


def compare(device: Camera, expected: Camera, tolerance: float = TOLERANCE) -> list[str]:
    """How ``device``'s intrinsics differ from ``expected``'s beyond ``tolerance`` (relative to the
    focal length), one phrase each; empty when they agree."""
    out = []
    for key in ("fx", "fy"):
        a, b = getattr(device, key), getattr(expected, key)
        if abs(a - b) > tolerance * b:
            out.append(f"{key} {a:.3f} px, the config {b:.3f}")
    for key, f in (("cx", expected.fx), ("cy", expected.fy)):
        a, b = getattr(device, key), getattr(expected, key)
        if abs(a - b) > tolerance * f:
            out.append(f"{key} {a:.3f} px, the config {b:.3f}")
    return out


class RealSenseSource(ClosingSource):
    """A :class:`~ravs_joint.core.protocols.FrameSource` over a RealSense colour stream.

    Args:
        frames: a started ``rs.pipeline`` or an ``rs.syncer`` (anything with
            ``try_wait_for_frames(timeout_ms)`` giving framesets with a colour frame).
        profile: the colour stream's ``rs.video_stream_profile`` (its intrinsics).
        expected: the camera config the servo uses, checked against the device's intrinsics.
        strict: refuse (rather than warn about) intrinsics that differ from ``expected``.
        tolerance: relative tolerance of that check.
        start: the loop time (s) of the first frame, a fixed offset; default the clock's least
            delayed arrival (the module's note).
        clock: the loop's clock (s).
        name: the camera model's name (default ``expected``'s, else ``realsense``).
        timeout_ms: how long :meth:`grab` waits for a frame.
        on_close: called by :meth:`close` (a pipeline's ``stop``).
        ended: tells whether the stream has ended (a playback), when a wait times out.

    Raises:
        DeviceError: the stream is not bgr8, or its size is not ``expected``'s, or (``strict``)
            its intrinsics differ.
    """

    def __init__(self, frames: Any, profile: Any, *, expected: Camera | None = None, strict: bool = False,
                 tolerance: float = TOLERANCE, start: float | None = None, clock: Callable[[], float] = time.monotonic,
                 name: str | None = None, timeout_ms: int = TIMEOUT_MS, on_close: Callable[[], Any] | None = None,
                 ended: Callable[[], bool] | None = None) -> None:
        rs = import_rs()
        self._frames, self._on_close, self._ended = frames, on_close, ended
        fmt = profile.format()
        if fmt != rs.format.bgr8:
            self.close()
            raise DeviceError(f"RealSense source: the colour stream is {fmt}, expected bgr8")
        self.camera, self.distortion = camera_from_profile(profile, name or (expected.name if expected else "realsense"))
        self.expected = expected
        if expected is not None:
            self._check(expected, strict, tolerance)
        self.start, self.clock, self.timeout_ms = start, clock, int(timeout_ms)
        self.ts0: float | None = None
        self._fixed, self._last_t = start is not None, None
        self.last_timestamp_ms: float | None = None
        self.last_frame_number: int | None = None

    def _check(self, expected: Camera, strict: bool, tolerance: float) -> None:
        cam = self.camera
        if (cam.width, cam.height) != (expected.width, expected.height):
            self.close()
            raise DeviceError(f"RealSense source: the stream is {cam.width}x{cam.height} px, the camera config "
                              f"'{expected.name}' is {expected.width}x{expected.height}")
        diffs = compare(cam, expected, tolerance) + ([self.distortion] if self.distortion else [])
        if diffs:
            msg = (f"RealSense source: the device's intrinsics differ from the camera config '{expected.name}': "
                   + "; ".join(diffs))
            if strict:
                self.close()
                c = self.camera
                raise DeviceError(f"{msg} (a camera config with the device's: fx {c.fx:.3f}, fy {c.fy:.3f}, "
                                  f"cx {c.cx:.3f}, cy {c.cy:.3f})")
            warnings.warn(msg + " (the servo should use the device's: source.camera)", stacklevel=3)

    # --- factories --------------------------------------------------------------------------

    @classmethod
    def live(cls, serial: str | None = None, width: int = 640, height: int = 480, fps: int = 60,
             **kwargs: Any) -> "RealSenseSource":
        """Start a pipeline on the device with ``serial`` (default: the first one), colour bgr8 at
        ``width`` x ``height`` and ``fps``.

        Raises:
            DeviceError: pyrealsense2 missing, no such device, or the mode is not offered.
        """
        rs = import_rs()
        devices = [d.get_info(rs.camera_info.serial_number) for d in rs.context().query_devices()]
        if not devices:
            raise DeviceError("RealSense source: no RealSense device found (is it plugged into a USB 3 port?)")
        if serial is not None and serial not in devices:
            raise DeviceError(f"RealSense source: no device with serial {serial} (found: {', '.join(devices)})")
        config = rs.config()
        if serial is not None:
            config.enable_device(serial)
        config.enable_stream(rs.stream.color, int(width), int(height), rs.format.bgr8, int(fps))
        return cls._started(rs, config, f"colour {width}x{height} bgr8 at {fps} fps on {serial or devices[0]}", kwargs)

    @classmethod
    def playback(cls, path: str | Path, **kwargs: Any) -> "RealSenseSource":
        """Play back a recording the RealSense recorder wrote (``.db3``; ``.bag`` from older
        versions): every colour frame in order, as fast as the loop takes them (not in real time:
        the player waits for the consumer, so none is dropped).

        Raises:
            DeviceError: pyrealsense2 missing, no such file, or no bgr8 colour stream in it.
        """
        rs = import_rs()
        p = Path(path)
        if not p.is_file():
            raise DeviceError(f"RealSense source: no such recording {p}")
        try:
            device = rs.context().load_device(str(p))
        except RuntimeError as exc:
            raise DeviceError(f"RealSense source: cannot play back {p}: {exc}") from None
        player = device.as_playback()
        player.set_real_time(False)        # before any sensor starts: no frame is dropped at the start
        found = [(s, pr) for s in device.query_sensors() for pr in s.get_stream_profiles()
                 if pr.stream_type() == rs.stream.color and pr.format() == rs.format.bgr8]
        if not found:
            raise DeviceError(f"RealSense source: {p} has no bgr8 colour stream")
        sensor, profile = found[0]
        sync = rs.syncer(1)
        sensor.open(profile)
        sensor.start(sync)

        def close() -> None:
            sensor.stop()
            sensor.close()

        def ended() -> bool:
            return player.current_status() == rs.playback_status.stopped

        return cls(sync, profile, on_close=close, ended=ended, **kwargs)

    @classmethod
    def _started(cls, rs: Any, config: Any, what: str, kwargs: dict) -> "RealSenseSource":
        pipeline = rs.pipeline()
        try:
            profile = pipeline.start(config)
        except RuntimeError as exc:
            raise DeviceError(f"RealSense source: cannot start {what}: {exc}") from None
        return cls(pipeline, profile.get_stream(rs.stream.color), on_close=pipeline.stop, **kwargs)

    # --- the protocol -----------------------------------------------------------------------

    def close(self) -> None:
        """Stop the pipeline (once)."""
        if self._on_close is not None:
            on_close, self._on_close = self._on_close, None
            on_close()

    def next_capture(self) -> None:
        """None: a live stream (:meth:`grab` waits for the next frame)."""
        return None

    def time_of(self, timestamp_ms: float, arrival: float) -> float:
        """The loop time (s) of a frame with the hardware timestamp ``timestamp_ms`` that arrived at
        ``arrival`` (loop clock, s): see the module's note."""
        ts = float(timestamp_ms)
        if self.ts0 is None:
            self.ts0 = ts
            self._fixed = self.start is not None
            if self.start is None:
                self.start = arrival
        elif not self._fixed:        # the least delayed arrival so far bounds the offset best
            self.start = min(float(self.start), arrival - (ts - self.ts0) / 1000.0)
        t = float(self.start) + (ts - self.ts0) / 1000.0
        if self._last_t is not None and not self._fixed:
            t = max(t, self._last_t)
        self._last_t = t
        return t

    def grab(self) -> Frame | None:
        """The next colour frame (BGR uint8, a copy), or None when a playback has ended.

        Raises:
            DeviceError: no frame within the timeout from a live device.
        """
        waited, ok, frameset = 0, False, None
        while not ok:
            # short waits, so the end of a playback is seen at once
            ok, frameset = self._frames.try_wait_for_frames(min(POLL_MS, self.timeout_ms - waited))
            waited += POLL_MS
            if not ok and self._ended is not None and self._ended():
                ok, frameset = self._frames.try_wait_for_frames(0)   # a last frame already queued
                if not ok:
                    return None
            if not ok and waited >= self.timeout_ms:
                raise DeviceError(f"RealSense source: no frame within {self.timeout_ms} ms (is the camera streaming?)")
        arrival = self.clock()
        color = frameset.get_color_frame()
        if not color:
            raise DeviceError("RealSense source: a frameset without a colour frame")
        image = np.asanyarray(color.get_data()).reshape(self.camera.height, self.camera.width, 3).copy()
        ts = color.get_timestamp()
        self.last_timestamp_ms, self.last_frame_number = ts, color.get_frame_number()
        return Frame(self.time_of(ts, arrival), image, None)


class SoftwareCamera:
    """A ``rs.software_device`` with one bgr8 colour stream of ``camera``'s size, rate and
    intrinsics: frames injected with :meth:`inject` come back through :meth:`source`'s
    :class:`RealSenseSource` with their timestamps, exactly as a device's would. For tests and
    dry runs without the camera; ``record_to`` also writes them to a recording
    :meth:`RealSenseSource.playback` reads.
    """

    def __init__(self, camera: Camera, record_to: str | Path | None = None) -> None:
        rs = import_rs()
        self._rs, self.camera = rs, camera
        self.device = rs.software_device()
        self._sensor = self.device.add_sensor("Color")
        intr = rs.intrinsics()
        intr.width, intr.height = camera.width, camera.height
        intr.fx, intr.fy, intr.ppx, intr.ppy = camera.fx, camera.fy, camera.cx, camera.cy
        intr.model, intr.coeffs = rs.distortion.none, [0.0] * 5
        stream = rs.video_stream()
        stream.type, stream.index, stream.uid = rs.stream.color, 0, 0
        stream.width, stream.height, stream.fps, stream.bpp, stream.fmt = camera.width, camera.height, int(round(camera.fps)), 3, rs.format.bgr8
        stream.intrinsics = intr
        self.profile = self._sensor.add_video_stream(stream).as_video_stream_profile()
        self._recorder = None if record_to is None else rs.recorder(str(record_to), self.device)
        started = self._recorder.query_sensors()[0] if self._recorder is not None else self._sensor
        self._started = started
        self.syncer = rs.syncer(1)
        started.open(self.profile)
        started.start(self.syncer)
        self._count = 0
        self._pixels: np.ndarray | None = None

    def inject(self, image: np.ndarray, timestamp_ms: float) -> None:
        """Hand ``image`` (BGR uint8, the camera's size) to the device, stamped ``timestamp_ms``."""
        rs = self._rs
        self._pixels = np.ascontiguousarray(image, dtype=np.uint8)   # kept alive until the next one
        f = rs.software_video_frame()
        f.pixels, f.bpp, f.stride = self._pixels, 3, 3 * self.camera.width
        f.timestamp, f.domain, f.frame_number = float(timestamp_ms), rs.timestamp_domain.hardware_clock, self._count
        f.profile = self.profile
        self._sensor.on_video_frame(f)
        self._count += 1

    def source(self, **kwargs: Any) -> RealSenseSource:
        """The frame source reading this device."""
        return RealSenseSource(self.syncer, self.profile, on_close=self.close, **kwargs)

    def close(self) -> None:
        """Stop the stream (and finish the recording)."""
        if self._started is not None:
            started, self._started = self._started, None
            started.stop()
            started.close()
            self._recorder = None


def realtime_source(arg: str | None, *, built: Any, clock: Any, driver: Any) -> RealSenseSource:
    """``ravs-joint run --camera-source realsense[:SERIAL]`` (the factory of
    :mod:`ravs_joint.realtime.registry`): :meth:`RealSenseSource.live` on the device with
    ``SERIAL`` (none given: the first one found), colour bgr8 at the run's camera config's size and
    frame rate.

    Intrinsics: the device's are checked against the run's camera config, strictly (the servo
    plans with the config's): a different size, focal lengths or principal point more than
    :data:`TOLERANCE` apart, or a distortion the pinhole model lacks, refuse the run in one line
    that gives the device's values for a camera config.

    Time: the frames' hardware timestamps on the run's clock (``clock.now``): the first frame the
    run takes is at its arrival, the others at the device's spacing from it (the module's note).
    The run restarts its clock before the frame thread takes the first frame, so the offset is
    fixed on the clock the loop uses.

    Raises:
        ConfigError: the detector reads the simulator's ground truth (``oracle``), which a camera
            has not.
        DeviceError: pyrealsense2 missing (``pip install ravs-joint[realsense]``), no device (or
            none with SERIAL), the mode not offered, or intrinsics that differ; one line each.
    """
    from ..errors import ConfigError

    if not built.detector.needs_image:
        raise ConfigError(f"--camera-source realsense: the {built.spec.detector.kind} detector reads the simulator's "
                          "ground truth, which a camera has not: give --detector classical or cnn")
    cam = built.world.camera
    return RealSenseSource.live(arg, cam.width, cam.height, int(round(cam.fps)), expected=cam, strict=True,
                                clock=clock.now)
