"""Recorded footage drives the servo core against the simulated robot (the replay frame source)."""

from __future__ import annotations

import numpy as np
import pytest

from ravs_joint.errors import ConfigError
from ravs_joint.sim.loop import simulate
from ravs_joint.sim.run import build_run, resolve_config
from ravs_joint.sources import FrameRecorder, ReplayFrames, timestamps_path


def _built(duration: float = 2.0):
    cfg = resolve_config(robot="ur5e", detector="cnn", initial="large", index=2, duration=duration)
    return build_run(cfg)


def _record(path, fps=60.0):
    built = _built()
    rec = FrameRecorder(path, fps=fps)
    res = simulate(built.world, built.core, built.detector, built.timing, frame_sink=rec.on_frame)
    rec.close()
    return built, res


def _replay(path):
    built = _built()
    with ReplayFrames(path, built.spec.camera) as source:
        res = simulate(built.world, built.core, built.detector, built.timing, source=source)
    return res


def test_a_lossless_recording_replayed_gives_the_same_commands(tmp_path):
    _, live = _record(tmp_path / "frames")
    assert timestamps_path(tmp_path / "frames").is_file()
    replayed = _replay(tmp_path / "frames")
    # the same images, captured at the same times, detected by a fresh detector: the same run
    np.testing.assert_array_equal(replayed.det_t, live.det_t)
    np.testing.assert_array_equal(replayed.det_obb, live.det_obb)
    np.testing.assert_array_equal(replayed.qd_cmd, live.qd_cmd)
    assert live.err[-1, 3] < live.err[0, 3] / 3             # the recorded run was servoing toward the target


def test_a_compressed_video_replayed_gives_nearly_the_same_detections(tmp_path):
    _, live = _record(tmp_path / "clip.mp4")
    replayed = _replay(tmp_path / "clip.mp4")
    assert replayed.det_t.shape == live.det_t.shape
    np.testing.assert_allclose(replayed.det_t, live.det_t, atol=1e-12)
    d = np.hypot(*(replayed.det_obb[:, :2] - live.det_obb[:, :2]).T)
    assert np.all(np.isfinite(d)) and np.median(d) < 0.5 and np.max(d) < 2.0


def test_replay_without_timestamps_uses_the_frame_rate(tmp_path):
    built = _built(0.2)
    rec = FrameRecorder(tmp_path / "f", fps=60.0)
    simulate(built.world, built.core, built.detector, built.timing, frame_sink=rec.on_frame)
    rec.close()
    timestamps_path(tmp_path / "f").unlink()
    src = ReplayFrames(tmp_path / "f", built.spec.camera, fps=30.0, start=1.0)
    times = []
    while (frame := src.grab()) is not None:
        times.append(frame.t_capture)
    assert len(times) == 13 and times[:3] == pytest.approx([1.0, 1 + 1 / 30, 1 + 2 / 30])
    assert src.next_capture() is None


def test_replay_refuses_bad_recordings(tmp_path):
    cam = _built(0.1).spec.camera
    with pytest.raises(ConfigError, match="no such file"):
        ReplayFrames(tmp_path / "missing.mp4", cam)
    (tmp_path / "empty").mkdir()
    with pytest.raises(ConfigError, match="no images"):
        ReplayFrames(tmp_path / "empty", cam)
    (tmp_path / "junk.mp4").write_bytes(b"not a video")
    with pytest.raises(ConfigError, match="cannot open"):
        ReplayFrames(tmp_path / "junk.mp4", cam)
    (tmp_path / "d").mkdir()
    import cv2
    cv2.imwrite(str(tmp_path / "d" / "0.png"), np.zeros((10, 20, 3), np.uint8))
    (tmp_path / "d" / "timestamps.csv").write_text("frame,t_capture\n0,0.5\n")
    with pytest.raises(ConfigError, match="20x10 px"):
        ReplayFrames(tmp_path / "d", cam).grab()
    (tmp_path / "d" / "timestamps.csv").write_text("frame,t_capture\n0,0.5\n1,0.4\n")
    with pytest.raises(ConfigError, match="strictly increasing"):
        ReplayFrames(tmp_path / "d", cam)


def test_the_packaged_parts_implement_the_protocols(tmp_path):
    from ravs_joint.core import Detector, FrameSource, RobotDriver
    from ravs_joint.perception import load_detector
    from ravs_joint.sim.frames import SceneFrames
    from ravs_joint.sim.robot import CameraOnRobot, SimulatedRobot

    built = _built(0.1)
    sim = SimulatedRobot(built.robot, 0.002)
    assert isinstance(sim, RobotDriver)
    assert isinstance(SceneFrames(built.spec.camera, built.world.scene, CameraOnRobot(sim)), FrameSource)
    rec = FrameRecorder(tmp_path / "one")
    rec.on_frame(SceneFrames(built.spec.camera, built.world.scene, CameraOnRobot(sim), built.world.renderer).grab())
    rec.close()
    assert isinstance(ReplayFrames(tmp_path / "one", built.spec.camera), FrameSource)
    for kind in ("oracle", "classical", "cnn"):
        det = load_detector(kind, task="dsub")
        assert isinstance(det, Detector) and det.needs_image == (kind != "oracle")
