"""The ``yolo`` detector and ``train --backend yolo``: a tiny Ultralytics OBB model trained here,
offline, on rendered images; its checkpoint and its ONNX export give the same boxes through
:class:`YoloDetector`, the ONNX one without Ultralytics; the angle convention against the labels;
one-line errors. Skipped when the ``yolo`` extra is not installed, except under CI (``CI`` set),
which installs it."""

from __future__ import annotations

import os
import socket
import sys

import cv2
import numpy as np
import pytest

if not os.environ.get("CI"):
    pytest.importorskip("ultralytics", reason="pip install ravs-joint[yolo]")
    pytest.importorskip("onnxruntime", reason="pip install ravs-joint[yolo]")

from ravs_joint.cli import main
from ravs_joint.errors import ConfigError
from ravs_joint.perception import load_detector, shipped_weights
from ravs_joint.perception.dataset import open_dataset, read_label
from ravs_joint.perception.obb import OBB
from ravs_joint.perception.yolo import YoloDetector, YoloParams, decode, letterbox, model_kind
from ravs_joint.sim.datasets import export

# yolov8-obb at a sixteenth of the n model's width: about 30k parameters, a second an epoch here
TINY = """nc: 1
scales:
  t: [0.33, 0.0625, 256]
backbone:
  - [-1, 1, Conv, [64, 3, 2]]
  - [-1, 1, Conv, [128, 3, 2]]
  - [-1, 3, C2f, [128, True]]
  - [-1, 1, Conv, [256, 3, 2]]
  - [-1, 6, C2f, [256, True]]
  - [-1, 1, Conv, [512, 3, 2]]
  - [-1, 6, C2f, [512, True]]
  - [-1, 1, Conv, [1024, 3, 2]]
  - [-1, 3, C2f, [1024, True]]
  - [-1, 1, SPPF, [1024, 5]]
head:
  - [-1, 1, nn.Upsample, [None, 2, "nearest"]]
  - [[-1, 6], 1, Concat, [1]]
  - [-1, 3, C2f, [512]]
  - [-1, 1, nn.Upsample, [None, 2, "nearest"]]
  - [[-1, 4], 1, Concat, [1]]
  - [-1, 3, C2f, [256]]
  - [-1, 1, Conv, [256, 3, 2]]
  - [[-1, 12], 1, Concat, [1]]
  - [-1, 3, C2f, [512]]
  - [-1, 1, Conv, [512, 3, 2]]
  - [[-1, 9], 1, Concat, [1]]
  - [-1, 3, C2f, [1024]]
  - [[15, 18, 21], 1, OBB, [nc, 1]]
"""
LOW = YoloParams(conf=0.001)      # a 4-epoch model scores low: compare every candidate it has


def one_line(exc: pytest.ExceptionInfo) -> str:
    msg = str(exc.value)
    assert "\n" not in msg and msg, msg
    return msg


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A tiny model trained 4 epochs by the command line, with every network access recorded and refused."""
    root = tmp_path_factory.mktemp("yolo")
    data = root / "dsub"
    export("dsub", "normal", 40, data, cameras=["d435"], seed=3)
    (root / "tiny-obb.yaml").write_text(TINY)
    attempts: list[str] = []

    def refuse(*args, **kwargs):
        attempts.append(repr(args[:2])[:80])
        raise OSError("network access refused by the test")

    mp = pytest.MonkeyPatch()
    for name in ("getaddrinfo", "create_connection"):
        mp.setattr(socket, name, refuse)
    mp.setattr(socket.socket, "connect", refuse)
    try:
        code = main(["train", "--backend", "yolo", "--data", str(data), "--out", str(root / "m.pt"), "--epochs", "4",
                     "--imgsz", "160", "--batch", "8", "--model-yaml", str(root / "tiny-obb.yaml"), "--onnx",
                     "--threads", "2", "--quiet"])
    finally:
        mp.undo()
    assert code == 0
    return {"root": root, "data": data, "pt": root / "m.pt", "onnx": root / "m.onnx", "attempts": attempts}


def images(data, n=4):
    ds = open_dataset(data)
    return [ds.load(i) for i in ds.val[:n]]


def test_train_writes_both_files_offline(trained):
    assert trained["pt"].is_file() and trained["onnx"].is_file()
    assert trained["attempts"] == []
    assert model_kind(trained["pt"]) == "pt" and model_kind(trained["onnx"]) == "onnx"
    assert model_kind(shipped_weights("dsub")) is None          # the project's own weights are not a YOLO model


def test_pt_and_onnx_give_the_same_boxes(trained):
    pt, ox = YoloDetector(trained["pt"], LOW), YoloDetector(trained["onnx"], LOW)
    assert pt.imgsz == ox.imgsz == 160                          # the training size, from either file
    compared = 0
    for img, _ in images(trained["data"], 10):
        a, b = pt.candidates(img), ox.candidates(img)
        assert len(b) > 0 and abs(len(a) - len(b)) <= max(2, len(b) // 10)
        scores = np.concatenate([a[:, 5], b[:, 5]])
        for row in b[:8]:                                       # the best ones: the same box in both
            if np.sum(np.abs(scores - row[5]) < 1e-5) > 2:
                continue        # a score tied elsewhere (the letterbox border looks the same everywhere): order is arbitrary
            d = np.hypot(a[:, 0] - row[0], a[:, 1] - row[1]) + np.abs(a[:, 2:4] - row[2:4]).sum(axis=1)
            k = int(np.argmin(d))
            assert d[k] < 0.5 and abs(a[k, 5] - row[5]) < 2e-3, (row, a[k])
            compared += 1
        pt.reset(), ox.reset()
        p, o = pt.detect(img), ox.detect(img)
        if np.sum(np.abs(scores - o.score) < 1e-5) > 2:
            continue
        assert np.hypot(p.cx - o.cx, p.cy - o.cy) < 0.5 and abs(p.w - o.w) < 0.5
        assert abs(np.sin(p.angle - o.angle)) < 1e-2
        for det in (p, o):                                      # the convention
            assert det.w >= det.h and -np.pi / 2 <= det.angle < np.pi / 2
    assert compared >= 8


def test_angle_convention_against_the_labels(trained):
    """Ultralytics' xywhr of a label (what its model learns to give), made an OBB here, is the
    label as the project reads it: same centre, long side, angle."""
    from ultralytics.utils.ops import xyxyxyxy2xywhr

    ds = open_dataset(trained["data"])
    checked = 0
    for i in range(len(ds.images)):
        img, ours = ds.load(i)
        h, w = img.shape[:2]
        rows = [line.split() for line in ds.labels[i].read_text().splitlines() if line.split()]
        if not rows:
            continue
        corners = np.array([[float(v) for v in r[1:]] for r in rows]).reshape(-1, 4, 2) * [w, h]
        xywhr = xyxyxyxy2xywhr(corners.reshape(-1, 8).astype(np.float32))
        for box, ref in zip(xywhr, ours):
            o = OBB.make(*box)
            assert np.hypot(o.cx - ref.cx, o.cy - ref.cy) < 0.05 and abs(o.w - ref.w) < 0.05
            assert abs(o.angle - ref.angle) < 1e-4 or abs(abs(o.angle - ref.angle) - np.pi) < 1e-4
            checked += 1
    assert checked >= 30
    assert read_label(ds.labels[0], 640, 480)                   # the folder has the target


def test_decoding_undoes_the_letterbox_and_takes_class_zero():
    """A raw output with a box given short side first, at 0.3 rad, in a letterboxed 320 px input
    of a 640x480 image: back in the image, long side first, turned by pi/2."""
    img = np.zeros((480, 640, 3), np.uint8)
    x, r, (left, top) = letterbox(img, 320)
    assert x.shape == (1, 3, 320, 320) and r == 0.5 and (left, top) == (0, 40)
    out = np.zeros((4 + 2 + 1, 3), np.float32)
    out[:, 0] = [160, 200, 10, 30, 0.9, 0.0, 0.3]               # class 0
    out[:, 1] = [162, 200, 10, 30, 0.8, 0.0, 0.3]               # the same box, lower: dropped by NMS
    out[:, 2] = [60, 60, 20, 10, 0.0, 0.95, 0.0]                # class 1: not the target
    c = decode(out, 0.25, 0.7)
    assert len(c) == 1
    cx, cy, w, h, a, s = c[0]
    o = OBB.make((cx - left) / r, (cy - top) / r, w / r, h / r, a, s)
    assert (o.cx, o.cy, o.w, o.h) == pytest.approx((320, 320, 60, 20))
    assert o.angle == pytest.approx(0.3 + np.pi / 2 - np.pi) and o.score == pytest.approx(0.9)


def test_tracking_prefers_the_consistent_candidate(trained, monkeypatch):
    det = YoloDetector(trained["onnx"])
    cands = np.array([[100, 100, 60, 20, 0.0, 0.9], [400, 300, 60, 20, 0.1, 0.6]])
    monkeypatch.setattr(det, "candidates", lambda img: cands.copy())
    img = cv2.imread(str(open_dataset(trained["data"]).images[0]))
    assert det.detect(img).cx == 100                             # first frame: the best score
    det._prev = OBB.make(395, 305, 60, 20, 0.1)
    assert det.detect(img).cx == 400                             # tracked: the consistent one
    det.reset()
    assert det.detect(img).cx == 100


def test_onnx_runs_without_ultralytics(trained, monkeypatch):
    img = images(trained["data"], 1)[0][0]
    ref = YoloDetector(trained["onnx"], LOW).detect(img)
    monkeypatch.setitem(sys.modules, "ultralytics", None)        # import ultralytics now fails
    det = load_detector("yolo", weights=str(trained["onnx"]), conf=0.001)
    got = det.detect(img)
    assert (got.cx, got.cy, got.angle) == pytest.approx((ref.cx, ref.cy, ref.angle))
    assert det.settings()["imgsz"] == 160
    with pytest.raises(ConfigError) as exc:
        YoloDetector(trained["pt"])
    assert "pip install ravs-joint[yolo]" in one_line(exc)


def test_errors_are_one_line(trained, tmp_path):
    from ravs_joint.experiments.detection import make_detector
    from ravs_joint.perception.cnn import CnnDetector

    bad = tmp_path / "bad.onnx"
    bad.write_text("not a model")
    cases = [(lambda: YoloDetector(tmp_path / "none.pt"), "no such file"),
             (lambda: YoloDetector(shipped_weights("dsub")), "not an Ultralytics checkpoint"),
             (lambda: YoloDetector(bad), "onnxruntime cannot load it"),
             (lambda: YoloDetector(trained["onnx"], YoloParams(imgsz=320)), "takes 160 px inputs"),
             (lambda: load_detector("yolo"), "detector.weights"),
             (lambda: load_detector("yolo", weights=str(trained["onnx"]), conf=1.5), "detector.yolo.conf")]
    for make, words in cases:
        with pytest.raises(ConfigError) as exc:
            make()
        assert words in one_line(exc)
    assert isinstance(make_detector(str(trained["pt"])), YoloDetector)
    assert isinstance(make_detector(str(trained["onnx"])), YoloDetector)
    assert isinstance(make_detector(str(shipped_weights("dsub"))), CnnDetector)
    assert main(["train", "--backend", "yolo", "--data", str(trained["data"]), "--out", str(tmp_path / "x.pt"),
                 "--init", "dsub"]) == 2


def test_tta_averages_the_box_with_its_mirror(trained, monkeypatch):
    det = YoloDetector(trained["onnx"], YoloParams(tta=True))
    img = cv2.imread(str(open_dataset(trained["data"]).images[0]))
    W = img.shape[1]

    def fake(image):
        mirrored = not np.array_equal(image, img)
        return np.array([[W - 1 - 104, 100, 60, 20, -0.14, 0.8]]) if mirrored else np.array([[100, 100, 60, 20, 0.1, 0.9]])

    monkeypatch.setattr(det, "_candidates", fake)
    o = det.detect(img)
    assert (o.cx, o.cy, o.w, o.h, o.angle, o.score) == pytest.approx((102, 100, 60, 20, 0.12, 0.9))
    assert det.settings()["tta"] is True


# --- detector.yolo.refine: the cnn refiner polishes YOLO's chosen box ---------------------------

def _refine_setup(trained, monkeypatch, params=None):
    """A refining detector on a fixed dataset image, YOLO's candidates fixed at the labelled box
    (off by a few px and degrees, as YOLO's are), and the ground truth."""
    det = YoloDetector(trained["onnx"], params or YoloParams(refine="dsub"))
    img, truth = images(trained["data"], 1)[0]
    g = truth[0]
    cands = np.array([[g.cx + 2.5, g.cy - 1.5, g.w * 1.05, g.h * 0.95, g.angle + 0.03, 0.8],
                      [g.cx + 200, g.cy + 100, g.w, g.h, 0.0, 0.3]])
    calls = {"yolo": 0}

    def fake(image):
        calls["yolo"] += 1
        return cands.copy()

    monkeypatch.setattr(det, "candidates", fake)
    return det, img, g, cands, calls


def test_refine_returns_the_refiners_box_from_yolos(trained, monkeypatch):
    from ravs_joint.perception.cnn import CnnDetector
    from ravs_joint.perception.pyramid import Pyramid

    det, img, g, cands, calls = _refine_setup(trained, monkeypatch)
    assert isinstance(det.refiner, CnnDetector) and det.refiner.threads == 1
    assert det.settings()["refine"] == str(shipped_weights("dsub"))
    yolo_box = OBB.make(*cands[0, :5], score=0.8)
    got = det.detect(img)
    ref = CnnDetector(shipped_weights("dsub"))
    want, pres = ref.refine(Pyramid(img, local=True), yolo_box.cx, yolo_box.cy, yolo_box.angle, yolo_box.w, yolo_box.h,
                            tta=False, tolerance=ref.params.tolerance)
    assert pres >= ref.params.presence
    assert (got.cx, got.cy, got.w, got.h, got.angle) == pytest.approx((want.cx, want.cy, want.w, want.h, want.angle))
    assert got.score == pytest.approx(0.8)                               # YOLO's score
    assert (got.cx, got.cy) != pytest.approx((yolo_box.cx, yolo_box.cy), abs=0.5)     # not YOLO's box...
    assert np.hypot(got.cx - g.cx, got.cy - g.cy) < 1.0                  # ...the refiner's, on the object
    plain = YoloDetector(trained["onnx"])
    assert plain.refiner is None and plain.settings()["refine"] is None


def test_refine_falls_back_to_yolos_box_on_low_presence(trained, monkeypatch):
    det, img, g, cands, calls = _refine_setup(trained, monkeypatch)
    real = det.refiner.refine
    monkeypatch.setattr(det.refiner, "refine", lambda *a, **k: (real(*a, **k)[0], 0.1))   # presence 0.1 < 0.5
    got, want = det.detect(img), OBB.make(*cands[0, :5], score=0.8)
    assert (got.cx, got.cy, got.w, got.h, got.angle, got.score) == pytest.approx((want.cx, want.cy, want.w, want.h,
                                                                                   want.angle, want.score))


def test_refine_tracks_from_the_previous_detection_and_runs_yolo_when_lost(trained, monkeypatch):
    det, img, g, cands, calls = _refine_setup(trained, monkeypatch)
    first = det.detect(img)
    assert calls["yolo"] == 1
    seen = []
    real = det.refiner.refine

    def spy(pyr, cx, cy, angle, w, h, **k):
        seen.append((cx, cy))
        return real(pyr, cx, cy, angle, w, h, **k)

    monkeypatch.setattr(det.refiner, "refine", spy)
    for _ in range(3):                                                   # tracked: no YOLO, from the last box
        prev = det._prev
        o = det.detect(img)
        assert calls["yolo"] == 1 and seen[-1] == (prev.cx, prev.cy)
        assert np.hypot(o.cx - first.cx, o.cy - first.cy) < 0.5 and o.score == pytest.approx(0.8)
    lost = {"n": 0}

    def losing(pyr, cx, cy, angle, w, h, **k):                          # the tracked refine loses it once
        lost["n"] += 1
        obb, pres = real(pyr, cx, cy, angle, w, h, **k)
        return obb, (0.1 if lost["n"] == 1 else pres)

    monkeypatch.setattr(det.refiner, "refine", losing)
    o = det.detect(img)
    assert calls["yolo"] == 2 and lost["n"] == 2                         # YOLO ran, then the refiner from its box
    assert np.hypot(o.cx - first.cx, o.cy - first.cy) < 0.5
    untracked, _, _, _, calls2 = _refine_setup(trained, monkeypatch, YoloParams(refine="dsub", track=False))
    for _ in range(3):
        untracked.detect(img)
    assert calls2["yolo"] == 3                                           # track off: YOLO every frame


def test_a_bad_refine_value_is_a_one_line_config_error(trained, tmp_path):
    cases = [({"refine": "nosuchtask"}, "neither a weights file nor a task with shipped weights"),
             ({"refine": str(tmp_path / "none.pt")}, "detector.yolo.refine"),
             ({"refine": str(trained["onnx"])}, "is a YOLO model"),
             ({"refine": 3}, "detector.yolo.refine")]
    for cfg, words in cases:
        with pytest.raises(ConfigError) as exc:
            load_detector("yolo", weights=str(trained["onnx"]), **cfg)
        msg = one_line(exc)
        assert words in msg and "detector.yolo.refine" in msg, msg
    with pytest.raises(ConfigError) as exc:
        load_detector("yolo", weights=str(trained["onnx"]), refine=str(tmp_path))   # a folder
    assert "detector.yolo.refine" in one_line(exc)
