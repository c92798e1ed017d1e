"""A Basler camera as a frame source, through pypylon (extra ``[basler]``).

:class:`BaslerSource` opens a pylon ``InstantCamera`` (by serial number, or the first camera
pylon finds), sets ``PixelFormat = BGR8Packed``, the image size of the camera config, the
exposure (µs) and the frame rate, and grabs with ``GrabStrategy_LatestImageOnly``: every
:meth:`~BaslerSource.grab` returns the newest frame, never a stale queued one.

Intrinsics: Basler cameras do not carry them; they come from a camera YAML (the project's camera
config format, e.g. ``configs/cameras/aca2040.yaml``: size, fx, fy, cx, cy, fps, exposure), for
the region of interest the camera has (its offsets are left as they are: the YAML's principal
point is in that ROI).

Time: a frame's capture time is the host clock (``clock``, ``time.monotonic`` unless another is
given, the loop's clock) when the grab result is retrieved, less ``delay`` (s: the exposure-to-host
latency, measured by the user; default 0). Camera timestamps are not used: they run on the
camera's own tick counter (and pylon's emulator leaves them at 0).

Emulation: with ``PYLON_CAMEMU=1`` in the environment pylon offers emulated cameras;
``image_folder=DIR`` makes one serve the images of ``DIR`` pixel for pixel (``ImageFileMode``),
cycling through them in name order. The emulator reads the folder when grabbing starts, so
:meth:`BaslerSource.restart` after rewriting the folder serves the new images.
"""

from __future__ import annotations

import time
import warnings
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from ..camera import Camera
from ..config import load_yaml
from ..core.protocols import Frame
from ..errors import DeviceError
from .closing import ClosingSource

INSTALL = "pip install ravs-joint[basler]"
#: How long :meth:`BaslerSource.grab` waits for a frame (ms).
TIMEOUT_MS = 5000


def import_pylon() -> Any:
    """pypylon's ``pylon``, or a one-line :class:`DeviceError` naming the extra."""
    try:
        from pypylon import pylon
    except ImportError:
        raise DeviceError(f"Basler source: pypylon is not installed: {INSTALL}") from None
    return pylon


def camera_config(camera: Camera | Mapping[str, Any] | str | Path) -> tuple[Camera, float | None]:
    """The camera model and its exposure (s, or None) from a :class:`Camera`, a camera config
    mapping or the path of a camera YAML."""
    if isinstance(camera, Camera):
        return camera, None
    cfg = load_yaml(Path(camera)) if isinstance(camera, (str, Path)) else camera
    where = str(camera) if isinstance(camera, (str, Path)) else "camera"
    exposure = cfg.get("exposure") if isinstance(cfg, Mapping) else None
    return Camera.from_config(cfg, where), (None if exposure is None else float(exposure))


def _node(cam: Any, *names: str) -> Any:
    """The first of the GenICam parameters ``names`` the camera has and offers now (the SFNC 2
    name first, then the older GigE one), or None."""
    from pypylon import genicam

    nodemap = cam.GetNodeMap()
    for name in names:
        try:
            node = nodemap.GetNode(name)
        except Exception:   # noqa: BLE001 - GenICam raises its own types for unknown nodes
            node = None
        if node is not None and genicam.IsAvailable(node):
            return getattr(cam, name)
    return None


class BaslerSource(ClosingSource):
    """A :class:`~ravs_joint.core.protocols.FrameSource` over a Basler camera.

    Args:
        camera: the intrinsics: a :class:`Camera`, a camera config mapping or a camera YAML path.
        serial: the camera's serial number (default: the first camera found).
        exposure_us: exposure time (µs); default the YAML's ``exposure`` (s), else left as it is.
        fps: frame rate (Hz); default the camera config's.
        instant_camera: an already-made ``pylon.InstantCamera`` (then ``serial`` is not used).
        image_folder: an emulated camera serves this folder's images (pylon's camera emulation).
        clock: the loop's clock (s), which stamps every frame.
        delay: seconds subtracted from the host time of a frame's arrival (exposure and transfer).
        timeout_ms: how long :meth:`grab` waits for a frame.

    Raises:
        DeviceError: pypylon missing, no camera (or none with ``serial``), or a setting the camera
            refuses (pixel format, size, ``image_folder`` on a real camera); one line each.
    """

    def __init__(self, camera: Camera | Mapping[str, Any] | str | Path, *, serial: str | None = None,
                 exposure_us: float | None = None, fps: float | None = None, instant_camera: Any = None,
                 image_folder: str | Path | None = None, clock: Callable[[], float] = time.monotonic,
                 delay: float = 0.0, timeout_ms: int = TIMEOUT_MS) -> None:
        pylon = import_pylon()
        self._pylon = pylon
        self.camera, exposure_s = camera_config(camera)
        if exposure_us is None and exposure_s is not None:
            exposure_us = exposure_s * 1e6
        self.clock, self.delay, self.timeout_ms = clock, float(delay), int(timeout_ms)
        self._cam = instant_camera if instant_camera is not None else self._open(pylon, serial)
        try:
            if not self._cam.IsOpen():
                self._cam.Open()
            self.serial = str(self._cam.GetDeviceInfo().GetSerialNumber())
            self._configure(exposure_us, float(fps) if fps is not None else self.camera.fps, image_folder)
            self.start()
        except BaseException:
            self.close()
            raise

    @staticmethod
    def _open(pylon: Any, serial: str | None) -> Any:
        factory = pylon.TlFactory.GetInstance()
        devices = list(factory.EnumerateDevices())
        if not devices:
            raise DeviceError("Basler source: no camera found (pylon sees none; is it connected and powered? "
                              "PYLON_CAMEMU=1 offers an emulated one)")
        if serial is not None:
            match = [d for d in devices if d.GetSerialNumber() == str(serial)]
            if not match:
                raise DeviceError(f"Basler source: no camera with serial {serial} "
                                  f"(found: {', '.join(d.GetSerialNumber() for d in devices)})")
            devices = match
        try:
            return pylon.InstantCamera(factory.CreateDevice(devices[0]))
        except Exception as exc:   # noqa: BLE001 - pylon's RuntimeException and friends
            raise DeviceError(f"Basler source: cannot open camera {devices[0].GetSerialNumber()}: "
                              f"{str(exc).splitlines()[0]}") from None

    def _set(self, what: str, node: Any, value: Any) -> None:
        try:
            node.Value = value
        except Exception as exc:   # noqa: BLE001 - GenICam's OutOfRange / AccessException
            raise DeviceError(f"Basler source: camera {self.serial} refuses {what} = {value}: "
                              f"{str(exc).splitlines()[0]}") from None

    def _configure(self, exposure_us: float | None, fps: float, image_folder: str | Path | None) -> None:
        cam, want = self._cam, self.camera
        if _node(cam, "PixelFormat") is None or "BGR8Packed" not in cam.PixelFormat.Symbolics:
            raise DeviceError(f"Basler source: camera {self.serial} has no BGR8Packed pixel format "
                              "(a monochrome model?)")
        self._set("PixelFormat", cam.PixelFormat, "BGR8Packed")
        for side, node, value in (("Width", cam.Width, want.width), ("Height", cam.Height, want.height)):
            if value > node.Max:
                raise DeviceError(f"Basler source: the camera config '{want.name}' is {want.width}x{want.height} px, "
                                  f"camera {self.serial}'s {side} is at most {node.Max}")
            self._set(side, node, value)
        if exposure_us is not None:
            auto = _node(cam, "ExposureAuto")
            if auto is not None and "Off" in auto.Symbolics:
                self._set("ExposureAuto", auto, "Off")
            node = _node(cam, "ExposureTime", "ExposureTimeAbs")
            if node is None:
                raise DeviceError(f"Basler source: camera {self.serial} has no exposure time setting")
            self._set("the exposure time (us)", node, float(exposure_us))
        enable = _node(cam, "AcquisitionFrameRateEnable")
        if enable is not None:
            self._set("AcquisitionFrameRateEnable", enable, True)
        rate = _node(cam, "AcquisitionFrameRate", "AcquisitionFrameRateAbs")
        if rate is None:
            raise DeviceError(f"Basler source: camera {self.serial} has no frame rate setting")
        self._set("the frame rate (Hz)", rate, fps)
        resulting = _node(cam, "ResultingFrameRate", "ResultingFrameRateAbs")
        if resulting is not None and resulting.Value < 0.99 * fps:
            warnings.warn(f"Basler source: camera {self.serial} runs at {resulting.Value:.3g} fps, not the {fps:g} "
                          "asked (exposure or bandwidth limits it)", stacklevel=3)
        if image_folder is not None:
            folder = Path(image_folder)
            if _node(cam, "ImageFileMode") is None:
                raise DeviceError(f"Basler source: camera {self.serial} is not an emulated camera: it cannot serve "
                                  f"{folder} (set PYLON_CAMEMU=1 for pylon's emulation)")
            if not folder.is_dir():
                raise DeviceError(f"Basler source: no such image folder {folder}")
            selector = _node(cam, "TestImageSelector")
            if selector is not None:
                self._set("TestImageSelector", selector, "Off")
            self._set("ImageFileMode", cam.ImageFileMode, "On")
            self._set("ImageFilename", cam.ImageFilename, str(folder))

    @property
    def instant_camera(self) -> Any:
        """The pylon ``InstantCamera`` (opened, grabbing)."""
        return self._cam

    def start(self) -> None:
        """Start grabbing, newest image only (does nothing when grabbing)."""
        if not self._cam.IsGrabbing():
            self._cam.StartGrabbing(self._pylon.GrabStrategy_LatestImageOnly)

    def restart(self) -> None:
        """Stop and start grabbing (an emulated camera re-reads its image folder)."""
        self._cam.StopGrabbing()
        self.start()

    def close(self) -> None:
        """Stop grabbing and close the camera (the object can be closed more than once)."""
        cam = getattr(self, "_cam", None)
        if cam is None:
            return
        self._cam = None
        try:
            cam.StopGrabbing()
        finally:
            cam.Close()

    def next_capture(self) -> None:
        """None: a live camera (:meth:`grab` waits for the next frame)."""
        return None

    def grab(self) -> Frame:
        """The newest frame (BGR uint8, a copy), stamped with the host clock at its arrival.

        Raises:
            DeviceError: no complete frame within the timeout.
        """
        pylon, cam = self._pylon, self._cam
        if cam is None:
            raise DeviceError("Basler source: grab() after close()")
        deadline = time.monotonic() + self.timeout_ms / 1000.0
        why = "none arrived"
        while (left := deadline - time.monotonic()) > 0:
            result = cam.RetrieveResult(max(1, int(left * 1000)), pylon.TimeoutHandling_Return)
            if result is None or not result.IsValid():
                break
            try:
                t = self.clock() - self.delay
                if result.GrabSucceeded():
                    image = np.array(result.GetArray(), dtype=np.uint8, copy=True)
                    if image.shape != (self.camera.height, self.camera.width, 3):
                        raise DeviceError(f"Basler source: camera {self.serial} gave a {image.shape} frame, expected "
                                          f"{self.camera.height}x{self.camera.width}x3 (BGR8Packed)")
                    return Frame(t, image, None)
                why = f"the last failed: {result.GetErrorDescription()}"   # an incomplete frame: try the next
            finally:
                result.Release()
        raise DeviceError(f"Basler source: camera {self.serial} gave no complete frame within {self.timeout_ms} ms ({why})")


def realtime_source(arg: str | None, *, built: Any, clock: Any, driver: Any) -> BaslerSource:
    """``ravs-joint run --camera-source basler[:SERIAL]`` (the factory of
    :mod:`ravs_joint.realtime.registry`): a :class:`BaslerSource` on the camera with ``SERIAL``
    (none given: the first one pylon finds), BGR8Packed at the run's camera config's size, frame
    rate and exposure (the config's ``exposure``, s; none or 0: the camera's own is left).

    Intrinsics: a Basler camera carries none; the run's camera config is the camera's (write the
    calibrated ones into a camera YAML, as ``configs/cameras/aca2040.yaml``). What the camera can
    be checked against is: the config's size must fit the sensor (refused otherwise, one line) and
    every frame must come at that size (refused at the frame otherwise).

    Time: each frame at the run's clock (``clock.now``) when the grab result is retrieved (host
    timestamps; the camera's own tick counter is not used).

    Raises:
        ConfigError: the detector reads the simulator's ground truth (``oracle``), which a camera
            has not.
        DeviceError: pypylon missing (``pip install ravs-joint[basler]``), no camera (or none with
            SERIAL), or a setting the camera refuses; one line each.
    """
    from ..errors import ConfigError

    if not built.detector.needs_image:
        raise ConfigError(f"--camera-source basler: the {built.spec.detector.kind} detector reads the simulator's "
                          "ground truth, which a camera has not: give --detector classical or cnn")
    exposure = built.spec.config.get("camera", {}).get("exposure")
    return BaslerSource(built.world.camera, serial=arg, exposure_us=float(exposure) * 1e6 if exposure else None,
                        clock=clock.now)
