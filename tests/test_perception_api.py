"""The detector API around the detectors: the loop protocol, effective settings, tasks as TaskSpec,
checked settings sections, torch threads, media release."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

from ravs_joint.config import CONFIG_DIR
from ravs_joint.errors import ConfigError
from ravs_joint.perception import load_detector
from ravs_joint.perception.classical import ClassicalParams
from ravs_joint.perception.obb import OBB
from ravs_joint.perception.oracle import OracleParams
from ravs_joint.servo.task import TaskSpec


def task_file(tmp_path, base: str, **changes) -> str:
    """A copy of the packaged task ``base`` at a path of its own, with ``changes``."""
    cfg = yaml.safe_load((CONFIG_DIR / "tasks" / f"{base}.yaml").read_text())
    cfg.update(changes)
    path = tmp_path / "my_task.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return str(path)


# ----------------------------------------------------------------------------- the loop protocol
@pytest.mark.parametrize("kind, needs", [("oracle", False), ("classical", True), ("cnn", True)])
def test_every_detector_speaks_the_loop_protocol(kind, needs):
    det = load_detector(kind, task="dsub")
    assert det.needs_image is needs and type(det).needs_image is needs
    truth = OBB.make(320.0, 240.0, 80.0, 30.0, 0.2)
    out = det.detect_frame(SimpleNamespace(image=None, truth=truth))
    if needs:
        assert out is None, "an image detector given a frame without an image sees nothing"
    else:
        assert out is not None and abs(out.cx - truth.cx) < 3.0
    det.reset()
    settings = det.settings()
    assert json.loads(json.dumps(settings)) == settings, "plain JSON-able values"
    again = load_detector(kind, task="dsub", **settings)
    assert again.settings() == settings, "the recorded settings build the same detector"


def test_the_oracles_reset_keeps_its_noise_stream():
    frame = SimpleNamespace(image=None, truth=OBB.make(320.0, 240.0, 80.0, 30.0, 0.2))
    a, b = load_detector("oracle", seed=4), load_detector("oracle", seed=4)
    plain = [a.detect_frame(frame).cx for _ in range(4)]
    with_resets = []
    for _ in range(4):
        b.reset()
        with_resets.append(b.detect_frame(frame).cx)
    assert plain == with_resets


def test_the_oracle_still_refuses_images():
    with pytest.raises(TypeError, match="sees no image"):
        load_detector("oracle").detect(np.zeros((480, 640, 3), np.uint8))


# ----------------------------------------------------------------------------- effective settings
def test_cnn_settings_are_the_effective_ones():
    s = load_detector("cnn", task="horse").settings()
    assert s["tta"] is True, "the horse weights recommend tta"
    assert s["coarse"] in ("bfloat16", "float32") and s["threads"] == 1
    assert load_detector("cnn", task="horse", tta=None, coarse=None).settings()["tta"] is True
    assert load_detector("cnn", task="horse", tta=False).settings()["tta"] is False
    assert load_detector("cnn", task="dsub", coarse="float32", passes=3).settings() | {"threads": 1} == {
        "threshold": 0.2, "presence": 0.5, "track": True, "gate": 1.0, "passes": 3, "tta": False,
        "coarse": "float32", "tolerance": 0.75, "track_tolerance": 0.05, "candidates": 3, "rival": 0.3, "low_threshold": 0.05, "threads": 1}


def test_classical_settings_name_the_shape_model():
    assert load_detector("classical", task="horse").settings()["shape"].endswith("horse.npz")
    s = load_detector("classical", task="horse", shape=False).settings()
    assert s["shape"] is False and s["aspect"] == pytest.approx(0.080 / 0.050)


# ----------------------------------------------------------------------------- tasks
def test_a_task_spec_gives_the_classical_detector_its_aspect():
    """Failed before: the classical detector reread the packaged file by name (a TaskSpec was
    not accepted, and a task known only by its spec was an 'unknown task')."""
    spec = TaskSpec("dsub", (0.050, 0.010))
    det = load_detector("classical", task=spec)
    assert det.params.aspect == pytest.approx(5.0)
    assert load_detector("classical", task="dsub").params.aspect == pytest.approx(0.041 / 0.017)
    assert load_detector("classical", task=spec, aspect=2.0).params.aspect == 2.0, "an explicit aspect wins"


def test_a_task_file_anywhere_serves_every_detector(tmp_path):
    """Failed before: a task file read by the caller reached the detector by name only ('unknown
    task'), and a file's shipped shape model and weights were looked up by its file name, not by
    the task's name."""
    path = task_file(tmp_path, "horse", object_size=[0.090, 0.045])
    spec = TaskSpec.from_config(yaml.safe_load(open(path)))
    for task in (path, spec):
        det = load_detector("classical", task=task)
        assert det.params.aspect == pytest.approx(2.0)
        assert det.shape is not None and det.shape.name == "horse"
        assert load_detector("cnn", task=task).settings()["tta"] is True, "the horse weights, found by name"
    assert TaskSpec.load(path) == spec
    with pytest.raises(ConfigError, match="unknown task 'nosuch'"):
        load_detector("classical", task="nosuch")


# ----------------------------------------------------------------------------- checked sections
@pytest.mark.parametrize("kind, cfg, needle", [
    ("oracle", {"dropout": 1.0}, "detector.oracle.dropout: must be below 1"),
    ("oracle", {"noise_px": -0.1}, "detector.oracle.noise_px"),
    ("oracle", {"noise": 0.1}, "detector.oracle: unknown key"),
    ("classical", {"aspect": 0}, "detector.classical.aspect"),
    ("classical", {"fit_rms": "x"}, "detector.classical.fit_rms"),
    ("cnn", {"passes": 0}, "detector.cnn.passes"),
    ("cnn", {"passes": 1.5}, "detector.cnn.passes"),
    ("cnn", {"tta": "yes"}, "detector.cnn.tta"),
    ("cnn", {"threshold": None}, "detector.cnn.threshold"),
    ("cnn", {"tolerance": -1}, "detector.cnn.tolerance"),
    ("cnn", {"coarse": "float8"}, "detector.cnn.coarse"),
    ("cnn", {"threads": 0}, "detector.cnn.threads"),
    ("cnn", {"speed": 1}, "detector.cnn: unknown key"),
])
def test_bad_settings_are_named_by_their_key(kind, cfg, needle):
    with pytest.raises(ConfigError, match=needle):
        load_detector(kind, task="dsub", **cfg)


def test_settings_sections_keep_their_accepted_values():
    assert OracleParams.from_config({"noise_px": 0, "dropout": 0.5}) == OracleParams(0.0, OracleParams().noise_angle, 0.5)
    assert ClassicalParams.from_config({"fit_iters": 6, "band": 2}).fit_iters == 6.0
    det = load_detector("cnn", task="dsub", tolerance=0, track=None, threads=None, passes=1)
    assert (det.params.tolerance, det.params.track, det.params.passes, det.threads) == (0.0, True, 1, 1)


# ----------------------------------------------------------------------------- torch threads
def test_cnn_sets_torch_threads_once_not_every_frame():
    import torch
    from test_perception import views
    before = torch.get_num_threads()
    try:
        det = load_detector("cnn", task="dsub", threads=1)
        assert torch.get_num_threads() == 1, "set at construction"
        torch.set_num_threads(2)
        det.detect(views("dsub", "d435", 1, "normal")[0][0])
        assert torch.get_num_threads() == 2, "not set again by every frame"
    finally:
        torch.set_num_threads(before)


# ----------------------------------------------------------------------------- media
class _Recorder:
    """Stands in for cv2.VideoCapture / cv2.VideoWriter and records whether it was released."""

    made: list["_Recorder"] = []

    def __init__(self, *args, frames: int = 0) -> None:
        self.frames, self.released = frames, False
        _Recorder.made.append(self)

    def isOpened(self) -> bool:
        return True

    def get(self, prop) -> float:
        return 30.0

    def read(self):
        if self.frames <= 0:
            return False, None
        self.frames -= 1
        return True, np.full((48, 64, 3), 90, np.uint8)

    def write(self, frame) -> None:
        pass

    def release(self) -> None:
        self.released = True


class _FailingDetector:
    """Detects twice, then fails (a bug mid-video)."""

    def __init__(self) -> None:
        self.n = 0

    def detect(self, image):
        self.n += 1
        if self.n > 2:
            raise RuntimeError("detector broke")
        return OBB.make(30.0, 20.0, 20.0, 8.0, 0.0)


def test_detect_media_releases_capture_and_writer_when_the_detector_fails(tmp_path, monkeypatch):
    """Failed before: neither the capture nor the writer was released on an error (nor the
    capture at all)."""
    import ravs_joint.experiments.detection as detection
    _Recorder.made = []
    video = tmp_path / "clip.mp4"
    video.write_bytes(b"not read: the capture is a stand-in")
    monkeypatch.setattr(detection.cv2, "VideoCapture", lambda *a: _Recorder(frames=5))
    monkeypatch.setattr(detection.cv2, "VideoWriter", lambda *a: _Recorder())
    monkeypatch.setattr(detection, "make_detector", lambda *a, **k: _FailingDetector())
    with pytest.raises(RuntimeError, match="detector broke"):
        detection.detect_media("dsub", str(tmp_path / "out"), video=str(video), quiet=True)
    capture, writer = _Recorder.made
    assert capture.released and writer.released
    _Recorder.made = []
    monkeypatch.setattr(detection, "make_detector", lambda *a, **k: SimpleNamespace(detect=lambda img: None))
    summary = detection.detect_media("dsub", str(tmp_path / "out2"), video=str(video), quiet=True)
    assert summary["frames"] == 5 and all(r.released for r in _Recorder.made)
