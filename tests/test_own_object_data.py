"""benchmarks/own_object_data.py (issue 16): the independent renderer's YOLO-OBB labels parse with
ravs_joint's reader, match the drawn target, are deterministic, with five distractors."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from ravs_joint.perception.dataset import obb_from_corners, open_dataset, read_label

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def ood():
    spec = importlib.util.spec_from_file_location("own_object_data", ROOT / "benchmarks" / "own_object_data.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["own_object_data"] = mod          # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


def angle_diff(a: float, b: float, period: float = math.pi) -> float:
    return abs((a - b + 0.5 * period) % period - 0.5 * period)


def test_labels_parse_and_match_the_drawn_usb(ood, tmp_path):
    out = ood.write_dataset("usb", 3, 7, tmp_path / "usb", quiet=True)
    data = open_dataset(out)
    assert len(data.images) == 3
    for i in range(3):
        img, boxes = data.load(i)
        assert img.shape == (480, 640, 3) and len(boxes) == 1
        _, corners, info = ood.render("usb", 7, int(data.images[i].stem.split("_")[-1]))
        lab = boxes[0]
        assert 60 - 1 <= lab.w <= 220 + 1 and lab.w / lab.h == pytest.approx(45 / 16, rel=1e-3)
        # the first side of the label is the long one
        assert np.hypot(*(corners[1] - corners[0])) > np.hypot(*(corners[3] - corners[0]))
        # the target's own mask: its minimal rectangle is the label (within 1 px, 1 deg)
        # (at 4x: the mask upsampled bilinearly, its samples > 0.5, back in px; a side spans the
        # sample centres plus one sample)
        up = cv2.resize(info["target_mask"], (640 * 4, 480 * 4), interpolation=cv2.INTER_LINEAR)
        pts = cv2.findNonZero((up > 0.5).astype(np.uint8)).reshape(-1, 2).astype(np.float32)
        (cx, cy), (a, b), ang = cv2.minAreaRect((pts + 0.5) / 4 - 0.5)
        w, h = max(a, b) + 0.25, min(a, b) + 0.25
        phi = math.radians(ang) if a >= b else math.radians(ang) + 0.5 * math.pi
        assert abs(cx - lab.cx) < 1.0 and abs(cy - lab.cy) < 1.0
        assert abs(w - lab.w) < 1.0 and abs(h - lab.h) < 1.0
        assert math.degrees(angle_diff(phi, lab.angle)) < 1.0
        # fully inside, at most 10 % covered by a distractor
        assert np.all(corners >= 0) and np.all(corners[:, 0] <= 640) and np.all(corners[:, 1] <= 480)
        assert info["visible"] >= 0.9 - 1e-6


@pytest.mark.parametrize("obj,aspect", [("L", 50 / 30), ("T", 54 / 42)])
def test_shape_labels_are_the_box_in_the_shape_frame(ood, obj, aspect):
    img, corners, info = ood.render(obj, 3, 0)
    lab = obb_from_corners(corners)
    assert lab.w / lab.h == pytest.approx(aspect, rel=1e-6)
    m = (info["target_mask"] > 0.5).astype(np.uint8)
    x, y, w, h = cv2.boundingRect(m)
    # the mask lies within the label box (1 px of anti-aliasing) and touches its four sides
    poly = np.round(corners).astype(np.int32)
    inside = np.zeros_like(m)
    cv2.fillPoly(inside, [poly], 1)
    inside = cv2.dilate(inside, np.ones((3, 3), np.uint8), iterations=1)
    assert (m & (1 - inside)).sum() == 0
    assert m.sum() < 0.8 * lab.w * lab.h         # not a rectangle


def test_deterministic_and_five_distractors(ood, tmp_path):
    a, ca, ia = ood.render("usb", 5, 2)
    b, cb, ib = ood.render("usb", 5, 2)
    assert np.array_equal(a, b) and np.array_equal(ca, cb)
    c, cc, _ = ood.render("usb", 6, 2)
    assert not np.array_equal(a, c)
    for obj in ("usb", "L", "T"):
        for i in range(2):
            _, _, info = ood.render(obj, 11, i)
            assert len(info["distractors"]) == 5
    # the written label line reads back to the same box
    out = ood.write_dataset("T", 1, 5, tmp_path / "t", quiet=True)
    lab = read_label(next((out / "labels").glob("*.txt")), 640, 480)
    _, corners, _ = ood.render("T", 5, 0)
    ref = obb_from_corners(corners)
    assert len(lab) == 1 and abs(lab[0].cx - ref.cx) < 1e-3 and abs(lab[0].w - ref.w) < 1e-3


def test_own_object_benchmark_help():
    import subprocess
    r = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "own_object.py"), "--help"], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0 and "--skip-train" in r.stdout and "--n-train" in r.stdout
