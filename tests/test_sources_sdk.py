"""The vendors' SDK camera sources in the loop: RealSense (a pyrealsense2 software device) and
Basler (pypylon's emulated camera), fed with rendered images of the kinematic world.

The kinematic world renders its own frames (:class:`~ravs_joint.sim.frames.SceneFrames`). Here a
frame source on the simulated clock, :class:`RenderedFeed`, renders the scene at the simulated
robot's camera pose at each capture time, hands the image to the SDK (injected into the
software device; for the emulated Basler, written as the one image of the folder it serves, then
grabbing restarted so the emulator reads it again), and passes on the frame the SDK source gives
back: its pixels and its time. So both are closed loops through the SDKs.
"""

from __future__ import annotations

import os
import subprocess
import sys
import warnings

os.environ.setdefault("PYLON_CAMEMU", "1")   # before pypylon starts: pylon's emulated camera

import cv2
import numpy as np
import pytest

from conftest import NO_DEADLINE
from ravs_joint.camera import Camera
from ravs_joint.core import Frame, FrameSource, run_loop
from ravs_joint.errors import DeviceError
from ravs_joint.sim.robot import CameraOnRobot, SimulatedRobot
from ravs_joint.sim.loop import simulate
from ravs_joint.sim.run import build_run, resolve_config

#: the project's acceptance: converged within 0.3 mm and 0.2 deg
MAX_MM, MAX_DEG = 0.3, 0.2


def _built(robot: str, camera: str, duration: float):
    return build_run(resolve_config(robot=robot, camera=camera, detector="cnn", initial="large", index=2,
                                    duration=duration))


class RenderedFeed:
    """A frame source on the simulated clock whose pixels go through an SDK camera.

    At capture ``i · T_D`` it renders the scene from the simulated robot's camera, gives the image
    to ``deliver(image, t)``, and returns ``sdk.grab()``'s frame (with the scene's truth), after
    checking that its pixels are the rendered ones.
    """

    def __init__(self, built, sim: SimulatedRobot, sdk: FrameSource, deliver) -> None:
        self.camera = built.spec.camera
        self.scene, self.renderer = built.world.scene, built.world.renderer
        self.motion, self.sdk, self.deliver = CameraOnRobot(sim), sdk, deliver
        self.i, self.times = 0, []

    def next_capture(self) -> float:
        return self.i * self.camera.T_D

    def grab(self) -> Frame:
        t = self.next_capture()
        pose = self.motion.pose(t)
        image = self.renderer.render(self.camera, pose, self.motion.twist(t))
        self.deliver(image, t)
        frame = self.sdk.grab()
        assert frame is not None and np.array_equal(frame.image, image), f"frame {self.i}: not the rendered pixels"
        self.i += 1
        self.times.append((t, frame.t_capture))
        return Frame(frame.t_capture, frame.image, self.scene.truth_obb(pose, self.camera))


def _servo(built, make_feed):
    """Run the built core against the simulated robot with the feed ``make_feed(sim)``; the
    final ground-truth error (dx m, dy m, dphi rad, px), the loop's record and the feed."""
    sim = SimulatedRobot(built.robot, built.world.T_R, built.world.tracking)
    feed = make_feed(sim)
    out = run_loop(built.core, sim, feed, built.detector, built.timing)
    pose = built.robot.camera_pose(sim.q)
    err = built.world.scene.errors(pose.rotation[None], pose.translation[None], built.spec.camera,
                                   np.asarray(built.core.target.target_px, float), built.core.target.phi_target)[0]
    return err, out, feed


def _converged(err) -> bool:
    return abs(err[0]) * 1e3 < MAX_MM and abs(err[1]) * 1e3 < MAX_MM and abs(np.degrees(err[2])) < MAX_DEG


# --- RealSense -------------------------------------------------------------------------------

try:
    import pyrealsense2  # noqa: F401
except ImportError as exc:   # not installed, or its shared libraries (libusb-1.0) missing
    RS_MISSING = f"the [realsense] extra (pyrealsense2) cannot be imported: {exc}"
else:
    RS_MISSING = ""
from ravs_joint.sources.realsense import RealSenseSource, SoftwareCamera, compare  # noqa: E402

needs_rs = pytest.mark.skipif(bool(RS_MISSING), reason=RS_MISSING)


@needs_rs
def test_servo_through_a_realsense_software_device_converges_as_the_kinematic_world(tmp_path):
    duration = 2.5
    built = _built("ur5e", "d435", duration)
    device = SoftwareCamera(built.spec.camera, record_to=tmp_path / "run.db3")
    source = device.source(expected=built.spec.camera, start=0.0)
    assert isinstance(source, FrameSource) and source.next_capture() is None

    # each tick's frame is rendered at the robot's current pose and injected with its capture time
    # as the hardware timestamp (ms); the source maps it back to the loop's clock (s)
    err, out, feed = _servo(built, lambda sim: RenderedFeed(built, sim, source,
                                                            lambda image, t: device.inject(image, t * 1e3)))
    source.close()
    assert _converged(err), err
    scheduled, stamped = np.array(feed.times).T
    np.testing.assert_allclose(stamped, scheduled, rtol=0, atol=1e-12)
    assert len(scheduled) == int(duration * 60) + 1

    # the kinematic world's own run (its renderer's frames, no SDK): the same commands
    ref_built = _built("ur5e", "d435", duration)
    ref = simulate(ref_built.world, ref_built.core, ref_built.detector, ref_built.timing)
    np.testing.assert_allclose(out.qd_cmd, ref.qd_cmd, rtol=0, atol=1e-9)

    # the recording the device wrote plays back pixel for pixel, at the same times
    with RealSenseSource.playback(tmp_path / "run.db3", expected=built.spec.camera, start=0.0) as replay:
        first = replay.grab()
        n = 1
        while (frame := replay.grab()) is not None:
            n += 1
            last = frame
    assert n == len(scheduled) and first.t_capture == 0.0
    assert last.t_capture == pytest.approx(scheduled[-1], abs=1e-9)   # the file keeps timestamps to 1 ns


@needs_rs
def test_realsense_intrinsics_against_the_camera_config():
    cfg = _built("ur5e", "d435", 0.1).spec.camera
    device = SoftwareCamera(cfg)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        src = device.source(expected=cfg)      # the same (to float32): no warning
    assert src.camera.name == "d435" and src.camera.fps == 60.0
    assert compare(src.camera, cfg) == [] and abs(src.camera.fx - cfg.fx) < 1e-4
    src.close()
    other = Camera(640, 480, 600.0, cfg.fy, cfg.cx, cfg.cy + 20.0, 60.0, "other")
    with pytest.warns(UserWarning, match=r"fx 612.405 px, the config 600.000; cy 237.778 px, the config 257.778"):
        RealSenseSource(device.syncer, device.profile, expected=other)
    with pytest.raises(DeviceError, match="differ from the camera config 'other'"):
        RealSenseSource(device.syncer, device.profile, expected=other, strict=True)
    with pytest.raises(DeviceError, match="the stream is 640x480 px, the camera config 'aca2040' is 2048x1536"):
        RealSenseSource(device.syncer, device.profile, expected=_built("lrmate200id7l", "aca2040", 0.1).spec.camera)
    device.close()


@needs_rs
def test_realsense_time_starts_at_the_clock_of_the_first_arrival():
    cfg = _built("ur5e", "d435", 0.1).spec.camera
    device = SoftwareCamera(cfg)
    now = iter([100.0, 100.5, 101.0])
    src = device.source(clock=lambda: next(now))
    image = np.zeros((480, 640, 3), np.uint8)
    times = []
    for ts in (5000.0, 5016.0, 5050.0):   # device ms; host arrivals 100, 100.5, 101 s
        device.inject(image, ts)
        times.append(src.grab().t_capture)
    assert times == pytest.approx([100.0, 100.016, 100.05])   # the device's spacing, the first arrival's offset
    src.close()


@needs_rs
def test_realsense_time_takes_the_least_delayed_arrival():
    # a live stream's first frame waited in the queue (captured ~0.1 s before it was taken): the
    # offset tightens on the next frames, which arrive 5 ms after their capture, and stays on the
    # least delayed one (a late arrival does not move it)
    cfg = _built("ur5e", "d435", 0.1).spec.camera
    device = SoftwareCamera(cfg)
    arrivals = iter([100.0, 100.005, 100.021, 100.040])
    src = device.source(clock=lambda: next(arrivals))
    image = np.zeros((480, 640, 3), np.uint8)
    times = []
    for ts in (5000.0, 5100.0, 5116.0, 5133.0):
        device.inject(image, ts)
        times.append(src.grab().t_capture)
    assert times == pytest.approx([100.0, 100.005, 100.021, 100.038])
    assert src.start == pytest.approx(99.905)
    src.close()


@needs_rs
def test_realsense_errors_are_one_line(tmp_path, monkeypatch):
    with pytest.raises(DeviceError, match="no such recording"):
        RealSenseSource.playback(tmp_path / "none.db3")
    (tmp_path / "junk.db3").write_bytes(b"not a recording")
    with pytest.raises(DeviceError, match="cannot play back"):
        RealSenseSource.playback(tmp_path / "junk.db3")
    import pyrealsense2 as rs
    if len(rs.context().query_devices()) == 0:       # no camera plugged in (as here)
        with pytest.raises(DeviceError, match=r"^RealSense source: no RealSense device found \(is it plugged"):
            RealSenseSource.live()
    monkeypatch.setitem(sys.modules, "pyrealsense2", None)
    with pytest.raises(DeviceError, match=r"pip install ravs-joint\[realsense\]"):
        RealSenseSource.live()


# --- Basler ----------------------------------------------------------------------------------

try:
    from pypylon import pylon
except ImportError:
    pylon = None
from ravs_joint.sources.basler import BaslerSource  # noqa: E402


def _emulated() -> bool:
    return pylon is not None and any(d.GetDeviceClass() == "BaslerCamEmu"
                                     for d in pylon.TlFactory.GetInstance().EnumerateDevices())


needs_pylon = pytest.mark.skipif(pylon is None, reason="the [basler] extra (pypylon) is not installed")
needs_emulator = pytest.mark.skipif(not _emulated(), reason="pypylon missing or pylon's camera emulation off (PYLON_CAMEMU)")


@needs_emulator
def test_the_emulated_basler_serves_rendered_frames_pixel_for_pixel(tmp_path):
    # rendered views of the LR Mate's scene from its camera at home and two other configurations
    built = _built("lrmate200id7l", "aca2040", 0.1)
    robot, cam_model, scene = built.robot, built.spec.camera, built.world.scene
    images, truths = [], []
    for dq in ([0.0] * 6, [-0.02, 0.0, 0.0, 0.0, 0.0, 0.1], [-0.04, 0.02, 0.0, 0.0, 0.0, -0.15]):
        pose = robot.camera_pose(robot.integrate(robot.home_q, np.asarray(dq)))
        images.append(built.world.renderer.render(cam_model, pose, np.zeros(6)))
        truths.append(scene.truth_obb(pose, cam_model))
    assert all(t is not None for t in truths)           # the target is in every view
    folder = tmp_path / "frames"
    folder.mkdir()
    for k, image in enumerate(images):
        cv2.imwrite(str(folder / f"{k:03d}.png"), image)
    detector = built.detector
    with BaslerSource(built.spec.camera, image_folder=folder, exposure_us=4000, fps=30) as cam:
        assert isinstance(cam, FrameSource) and cam.next_capture() is None
        node = cam.instant_camera
        assert (node.PixelFormat.Value, node.Width.Value, node.Height.Value) == ("BGR8Packed", 2048, 1536)
        assert node.ExposureTime.Value == 4000 and node.AcquisitionFrameRate.Value == 30
        seen = set()
        for _ in range(6):
            frame = cam.grab()
            match = [k for k, image in enumerate(images) if np.array_equal(frame.image, image)]
            assert len(match) == 1, "a grabbed frame is none of the folder's images"
            seen.add(match[0])
            box, truth = detector.detect_frame(frame), truths[match[0]]
            assert box is not None and np.hypot(box.cx - truth.cx, box.cy - truth.cy) < 2.0
            detector.reset()
    assert len(seen) >= 2     # newest image only: the emulator cycles, some are skipped


@needs_emulator
def test_servo_through_the_emulated_basler_converges(tmp_path):
    # closed loop: each frame is rendered at the robot's pose and written as the only image of the
    # folder the emulator serves; restarting grabbing makes the emulator read it
    built = _built("lrmate200id7l", "aca2040", 2.5)
    folder = tmp_path / "served"
    folder.mkdir()
    cv2.imwrite(str(folder / "frame.bmp"), np.zeros((1536, 2048, 3), np.uint8))
    holder = {}

    def deliver(image, t):
        cv2.imwrite(str(folder / "next.bmp"), image)
        os.replace(folder / "next.bmp", folder / "frame.bmp")
        holder["cam"].restart()

    def make_feed(sim):
        # host timestamps on the loop's clock: here the simulated one
        holder["cam"] = BaslerSource(built.spec.camera, image_folder=folder, clock=lambda: sim.t)
        return RenderedFeed(built, sim, holder["cam"], deliver)

    try:
        err, out, feed = _servo(built, make_feed)
    finally:
        holder["cam"].close()
    assert _converged(err), err
    scheduled, stamped = np.array(feed.times).T
    # stamped at arrival: the first controller tick at or after the capture
    assert np.all(stamped >= scheduled - 1e-12) and np.all(stamped - scheduled < built.world.T_R + 1e-12)
    # the kinematic world's own run: the same commands (each detection lands at the same tick)
    ref_built = _built("lrmate200id7l", "aca2040", 2.5)
    ref = simulate(ref_built.world, ref_built.core, ref_built.detector, ref_built.timing)
    np.testing.assert_allclose(out.qd_cmd, ref.qd_cmd, rtol=0, atol=1e-9)


@needs_pylon
def test_basler_errors_are_one_line(tmp_path, monkeypatch):
    cfg = _built("lrmate200id7l", "aca2040", 0.1).spec.camera
    if _emulated():
        with pytest.raises(DeviceError, match="no camera with serial 123 "):
            BaslerSource(cfg, serial="123")
        with pytest.raises(DeviceError, match="no such image folder"):
            BaslerSource(cfg, image_folder=tmp_path / "none")
        big = Camera(8192, 6000, 9000.0, 9000.0, 4096.0, 3000.0, 5.0, "huge")
        with pytest.raises(DeviceError, match="Width is at most 4096"):
            BaslerSource(big)
    # no camera at all: pylon without its emulation
    env = {k: v for k, v in os.environ.items() if k != "PYLON_CAMEMU"}
    code = ("from ravs_joint.sources.basler import BaslerSource\nfrom ravs_joint.errors import DeviceError\n"
            "try:\n    BaslerSource({'width': 2048, 'height': 1536, 'fx': 1, 'fy': 1, 'cx': 1, 'cy': 1, 'fps': 30})\n"
            "except DeviceError as e:\n    print(e)\n")
    res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert res.stdout.startswith("Basler source: no camera found") and res.stdout.count("\n") == 1, res
    monkeypatch.setitem(sys.modules, "pypylon", None)
    with pytest.raises(DeviceError, match=r"pypylon is not installed: pip install ravs-joint\[basler\]"):
        BaslerSource(cfg)


# --- through ravs-joint run ------------------------------------------------------------------



def _run_json(out):
    import json
    return json.loads((out / "run.json").read_text())


def _keep_the_sim_driver(monkeypatch) -> dict:
    """``--driver sim``'s factory, wrapped so a test's camera can read the simulated arm's pose."""
    from ravs_joint.realtime import factories
    held, make = {}, factories.sim_driver

    def sim_driver(arg, *, built, clock):
        held["driver"], held["built"] = make(arg, built=built, clock=clock), built
        return held["driver"]

    monkeypatch.setattr(factories, "sim_driver", sim_driver)
    return held


@needs_rs
def test_run_on_a_realsense_software_device_servoes_on_the_wall_clock(tmp_path, monkeypatch):
    # the device discovery of --camera-source realsense (RealSenseSource.live) gives a software device
    # whose frames a thread renders from the simulated arm's camera as it moves, stamped on a device
    # clock of its own (ms, stamped when the pose is read, as an exposure): a closed loop through
    # pyrealsense2 in real time, to convergence (the capture times mapped onto the run's clock by the
    # least delayed arrival; the first frame waited in the queue through the detector's warm-up)
    import copy
    import threading
    import time

    from ravs_joint.cli import main
    from ravs_joint.sources import realsense

    held, asked = _keep_the_sim_driver(monkeypatch), []

    def live(serial=None, width=640, height=480, fps=60, **kwargs):
        asked.append((serial, width, height, fps, kwargs.get("strict"), kwargs.get("expected")))
        built = held["built"]
        device, renderer, stop = SoftwareCamera(built.world.camera), copy.deepcopy(built.world.renderer), threading.Event()

        def inject():
            while not stop.is_set():
                stamp = time.perf_counter() * 1e3          # the exposure: the pose of now
                _, pose, twist = held["driver"].camera_now()
                device.inject(renderer.render(built.world.camera, pose, twist), stamp)
                stop.wait(1 / 60)

        thread = threading.Thread(target=inject, daemon=True)
        thread.start()

        def close():
            stop.set()
            thread.join()
            device.close()

        return RealSenseSource(device.syncer, device.profile, on_close=close, **kwargs)

    monkeypatch.setattr(realsense.RealSenseSource, "live", staticmethod(live))
    out = tmp_path / "rs"
    assert main(["run", "--robot", "ur5e", "--driver", "sim", "--camera-source", "realsense", "--detector", "cnn",
                 "--initial", "small", "--index", "2", "--duration", "4", *NO_DEADLINE, "--out", str(out), "--quiet"]) == 0
    (serial, w, h, fps, strict, expected) = asked[0]
    assert (serial, w, h, fps, strict) == (None, 640, 480, 60, True) and expected.name == "d435"   # the run's camera
    run = _run_json(out)
    rt = run["realtime_loop"]
    assert run["ended"] == "completed" and run["watchdog_trip"] is None and rt["camera_source"] == "realsense"
    fe = run["final_error"]
    assert run["converged"] and abs(fe["dx_mm"]) < MAX_MM and abs(fe["dy_mm"]) < MAX_MM and abs(fe["dphi_deg"]) < MAX_DEG, fe
    assert rt["frames"]["error"] is None and rt["frames"]["grabbed"] >= 20
    assert run["detector_timing"]["detections"] >= 10
    assert set(rt["timing"]["period_error_ms"]) == {"p50", "p99", "max"}
    assert max(run["limit_ratios"][k] for k in ("velocity", "acceleration", "jerk")) <= 1 + 1e-6
    with np.load(out / "trajectory.npz") as z:
        assert np.any(z["qd_cmd"] != 0.0)                   # the device's frames moved the arm
        assert np.all(np.diff(z["det_t"]) > 0)              # capture times mapped onto the run's clock, in order
        # the first frame may be from before the first tick (it waited in the queue), not long before
        assert -1.0 < z["det_t"][0] < 1.0 and z["det_t"][-1] <= z["t"][-1]


@needs_rs
def test_run_refuses_a_realsense_whose_intrinsics_are_not_the_camera_configs(tmp_path, monkeypatch, capsys):
    from ravs_joint.cli import main
    from ravs_joint.sources import realsense

    other = Camera(640, 480, 600.0, 610.649, 314.251, 237.778, 60.0, "other")
    devices = []

    def live(serial=None, width=640, height=480, fps=60, **kwargs):
        devices.append(SoftwareCamera(other))
        return RealSenseSource(devices[-1].syncer, devices[-1].profile, on_close=devices[-1].close, **kwargs)

    monkeypatch.setattr(realsense.RealSenseSource, "live", staticmethod(live))
    assert main(["run", "--robot", "ur5e", "--camera-source", "realsense:123", "--detector", "cnn",
                 "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "differ from the camera config 'd435': fx 600.000 px, the config 612.405" in err[0], err
    assert "a camera config with the device's: fx 600.000" in err[0]
    assert devices[0]._started is None and not (tmp_path / "x").exists()    # the stream was stopped


def test_run_names_the_realsense_extra_in_one_line(tmp_path, monkeypatch, capsys):
    from ravs_joint.cli import main

    monkeypatch.setitem(sys.modules, "pyrealsense2", None)
    assert main(["run", "--robot", "ur5e", "--camera-source", "realsense", "--detector", "cnn", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].endswith("pip install ravs-joint[realsense]"), err


def test_run_with_a_camera_refuses_the_oracle_in_one_line(tmp_path, capsys):
    from ravs_joint.cli import main

    for source in ("realsense", "basler"):
        assert main(["run", "--robot", "ur5e", "--camera-source", source, "--out", str(tmp_path / "x")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "give --detector classical or cnn" in err[0], err


@needs_emulator
def test_run_on_the_emulated_basler_feeds_its_frames_to_the_loop(tmp_path, monkeypatch):
    # the emulated camera serves one rendered view of the scene (from the arm's home) through the
    # run's Basler factory; a closed loop would need the emulator to re-read its folder for every
    # frame (a restart of grabbing under the frame thread), so the frames here are the home view:
    # they flow, are detected and command the arm, and run.json is written
    from ravs_joint.cli import main
    from ravs_joint.sources import basler

    built = _built("ur5e", "d435", 0.1)
    robot, cam = built.robot, built.spec.camera
    folder = tmp_path / "served"
    folder.mkdir()
    cv2.imwrite(str(folder / "home.png"), built.world.renderer.render(cam, robot.camera_pose(robot.home_q), np.zeros(6)))
    made = []

    class Served(basler.BaslerSource):
        def __init__(self, *args, **kwargs):
            made.append(kwargs)
            super().__init__(*args, image_folder=folder, **kwargs)

    monkeypatch.setattr(basler, "BaslerSource", Served)
    out = tmp_path / "basler"
    assert main(["run", "--robot", "ur5e", "--driver", "sim", "--camera-source", "basler", "--detector", "cnn",
                 "--initial", "large", "--index", "2", "--duration", "2", *NO_DEADLINE, "--out", str(out), "--quiet"]) == 0
    assert made[0]["serial"] is None and made[0]["exposure_us"] == pytest.approx(6000.0)   # d435's exposure, 6 ms
    run = _run_json(out)
    rt = run["realtime_loop"]
    assert run["ended"] == "completed" and run["watchdog_trip"] is None and rt["camera_source"] == "basler"
    assert rt["frames"]["error"] is None and rt["frames"]["grabbed"] >= 10
    assert run["detector_timing"]["detections"] >= 5
    assert set(rt["timing"]["lateness_ms"]) == {"p50", "p99", "max"}
    with np.load(out / "trajectory.npz") as z:
        assert np.any(z["qd_cmd"] != 0.0) and np.all(np.diff(z["det_t"]) > 0)
