"""Training on a user's own labelled images: re-composited images, hard negatives, the object's
shape prior, the presence threshold learned on validation, and the candidate choice using them."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from hypothesis import given, settings, strategies as st

from ravs_joint.perception.calibrate import learn_presence
from ravs_joint.perception.composite import PasteParams, composite
from ravs_joint.perception.mining import mine_negatives
from ravs_joint.perception.obb import OBB
from ravs_joint.perception.prior import MIN_SPREAD, ObjectPrior
from ravs_joint.perception.weights_io import load_weights
from test_training import cli, folder  # noqa: F401 - the 12 exported USB images, shared

RED = (0, 0, 255)


def _scene(seed: int, box: OBB) -> np.ndarray:
    """A noisy grey table with a red box at ``box``."""
    import cv2
    rng = np.random.default_rng(seed)
    img = rng.integers(90, 110, (240, 320, 3), dtype=np.uint8)
    cv2.fillConvexPoly(img, np.round(box.corners()).astype(np.int32), RED)
    return img


def test_a_pasted_target_is_the_labelled_region_turned_and_moved():
    boxes = [OBB.make(100, 80, 60, 20, 0.3), OBB.make(200, 150, 50, 17, -1.0)]
    images = [_scene(0, boxes[0]), _scene(1, boxes[1])]
    P = PasteParams(targets=(1, 1), decoys=(0, 0), feather=0.0)
    for seed in range(20):
        out, got = composite(images, [[boxes[0]], [boxes[1]]], 0, np.random.default_rng(seed), P)
        assert got[0] == boxes[0] and len(got) in (1, 2)
        for o in got[1:]:
            # red inside the pasted box (its inner half), grey just outside its long ends
            c, s = np.cos(o.angle), np.sin(o.angle)
            for t in np.linspace(-0.3, 0.3, 5):
                u, v = o.cx + t * o.w * c, o.cy + t * o.w * s
                assert tuple(out[int(round(v)), int(round(u))]) == RED
            u, v = o.cx + 0.5 * o.w * c * 1.3, o.cy + 0.5 * o.w * s * 1.3
            if 0 <= u < 320 and 0 <= v < 240:
                assert out[int(round(v)), int(round(u)), 2] < 150
    assert images[0][0, 0, 2] < 150    # the originals are left as they were
    np.testing.assert_array_equal(images[0], _scene(0, boxes[0]))


@settings(max_examples=40, deadline=None, derandomize=True)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 4))
def test_composites_keep_every_box_inside_and_apart(seed, n):
    rng = np.random.default_rng(seed)
    boxes = [OBB.make(rng.uniform(60, 260), rng.uniform(60, 180), rng.uniform(30, 70), rng.uniform(10, 25),
                      rng.uniform(-1.5, 1.5)) for _ in range(n)]
    images = [_scene(i, b) for i, b in enumerate(boxes)]
    out, got = composite(images, [[b] for b in boxes], 0, rng, PasteParams(targets=(2, 3), decoys=(1, 2)))
    assert out.shape == images[0].shape and out.dtype == np.uint8 and 1 <= len(got) <= 4
    lo, hi = min(b.w for b in boxes) / 1.25 - 1e-6, max(b.w for b in boxes) * 1.25 + 1e-6
    for i, a in enumerate(got[1:], 1):
        c = a.corners()
        assert c.min() >= 0 and c[:, 0].max() <= 319 and c[:, 1].max() <= 239
        assert lo <= a.w <= hi
        for b in got[:i]:
            assert np.hypot(a.cx - b.cx, a.cy - b.cy) > 0.5 * (a.w + b.w)


def test_the_prior_weighs_shape_and_size():
    labels = [[OBB.make(0, 0, w, 0.35 * w, 0)] for w in np.linspace(60, 200, 30)]
    prior = ObjectPrior.learn(labels)
    assert prior.aspect == pytest.approx(0.35) and prior.spread == MIN_SPREAD
    assert (prior.long_min, prior.long_max, prior.count) == (60, 200, 30)
    assert prior.log_weight(OBB.make(0, 0, 100, 35, 1.0)) == pytest.approx(0.0)
    assert prior.log_weight(OBB.make(0, 0, 250, 87.5, 0)) == pytest.approx(0.0)         # within the size slack
    assert prior.log_weight(OBB.make(0, 0, 100, 100, 0)) < -50                        # a square: a coin, a nut
    assert -1.0 < prior.log_weight(OBB.make(0, 0, 100, 38, 0)) < 0                    # 8 % off the aspect
    assert prior.log_weight(OBB.make(0, 0, 600, 210, 0)) == pytest.approx(-0.5)       # 2x the largest + slack: log 2
    assert prior.log_weight(OBB.make(0, 0, 1200, 420, 0)) == pytest.approx(-2.0)
    assert ObjectPrior.from_meta({"object": prior.as_meta()}) == prior
    assert ObjectPrior.from_meta({}) is None and ObjectPrior.learn([[]]) is None


class _Refiner:
    """A stand-in detector: each image's refined candidates are given as (obb, presence)."""

    def __init__(self, per_image):
        self.per_image = iter(per_image)

    def reset(self):
        pass

    def candidates(self, img):
        return []

    def refined(self, pyr, img, cands, presence=0.0):
        return [(None, 1.0, obb, p) for obb, p in next(self.per_image)]


def test_the_presence_threshold_keeps_the_hits_and_refuses_the_misses():
    truth = OBB.make(100, 100, 60, 20, 0.0)
    hit, miss = OBB.make(101, 100, 60, 20, 0.01), OBB.make(180, 40, 60, 20, 0.0)
    rng = np.random.default_rng(0)
    hits = rng.uniform(0.7, 1.0, 200)
    misses = rng.uniform(0.0, 0.6, 200)
    per = [[(hit, h), (miss, m)] for h, m in zip(hits, misses)]
    cut = learn_presence(_Refiner(per), [np.zeros((8, 8, 3), np.uint8)] * 200, [truth] * 200)
    assert 0.6 <= cut.threshold <= 0.7 and cut.kept == 1.0 and cut.refused == 1.0 and (cut.hits, cut.misses) == (200, 200)
    # overlapping scores: at least 99 % of the hits are kept, whatever it refuses
    per = [[(hit, h), (miss, m)] for h, m in zip(rng.uniform(0.3, 1.0, 200), rng.uniform(0.0, 0.9, 200))]
    cut = learn_presence(_Refiner(per), [np.zeros((8, 8, 3), np.uint8)] * 200, [truth] * 200)
    assert cut.kept >= 0.99 and 0 < cut.refused < 1


class _PeakLocator(torch.nn.Module):
    """A locator whose heatmap has a peak at each of ``cells`` (row, col of the 24 x 32 map)."""

    def __init__(self, cells):
        super().__init__()
        self.cells = cells

    def forward(self, x):
        out = torch.full((x.shape[0], 5, 24, 32), -8.0)
        out[:, 1] = 1.0
        out[:, 3:] = -1.5
        for i, j in self.cells:
            out[:, 0, i, j] = 4.0
        return out


def test_hard_negatives_are_the_locator_peaks_off_the_target():
    img = np.zeros((480, 640, 3), np.uint8)
    # cell (i, j) of the 24 x 32 map is at input px 4j + 1.5, i.e. 20 j + 9.5 image px (pixel centres kept)
    target = OBB.make(20 * 10 + 9.5, 20 * 5 + 9.5, 80, 30, 0.0)
    loc = _PeakLocator([(5, 10), (15, 25)])
    loc.train()
    negs = mine_negatives(loc, [img, img], [[target], []])
    assert loc.training
    assert len(negs[0]) == 1 and negs[0][0][:2] == pytest.approx((20 * 25 + 9.5, 20 * 15 + 9.5), abs=1e-4)
    assert len(negs[1]) == 2


def test_the_candidate_choice_takes_the_one_of_the_objects_shape():
    from ravs_joint.perception import load_detector
    from ravs_joint.perception.decoding import Candidate
    det = load_detector("cnn", task="dsub", track=False)
    coin = OBB.make(100, 100, 60, 58, 0.0)           # the locator's best, but square
    stick = OBB.make(300, 200, 60, 21, 0.5)          # second, of the object's aspect
    cands = [Candidate(100, 100, 0, 60, 58, 0.9), Candidate(300, 200, 0.5, 60, 21, 0.6)]
    det.refine = lambda pyr, cx, cy, *a, **k: ((coin, 0.95) if cx == 100 else (stick, 0.9))
    img = np.zeros((480, 640, 3), np.uint8)
    det.prior = None
    assert det.choose(None, img, cands, 0.5)[0].cx == 100
    det.prior = ObjectPrior(0.35, 0.1, 40, 120, 100)
    assert det.choose(None, img, cands, 0.5)[0].cx == 300
    # the locator's third is not refined when it scores below rival x the best one taken
    cands.append(Candidate(500, 300, 0, 60, 21, 0.1))
    assert len(det.refined(None, img, cands, 0.5)) == 2


def test_train_starts_from_the_shipped_weights_and_stores_what_the_choice_uses(folder, tmp_path):
    out = tmp_path / "m.pt"
    p = cli("train", "--data", str(folder), "--out", str(out), "--epochs", "2", "--batch", "4", "--threads", "2", "--quiet")
    assert p.returncode == 0, p.stderr
    assert "trained from dsub" in p.stdout and "presence threshold" in p.stdout and "off by > 3 px" in p.stdout
    _, _, meta = load_weights(out)
    assert meta["init"] == "dsub" and meta["paste"] and meta["mine"]
    prior = ObjectPrior.from_meta(meta)
    assert prior is not None and prior.count == 9 and 0.2 < prior.aspect < 0.6
    v = meta["validation"]
    assert 0.05 <= meta["inference"]["presence"] <= 0.9 and v["presence"]["threshold"] == meta["inference"]["presence"]
    assert {"off", "centre_px_p95_all", "angle_deg_p95_all", "warnings"} <= set(v)
    # two epochs are not enough: the warning says which figures are poor, in one line
    warn = [ln for ln in p.stderr.splitlines() if ln.startswith("warning:")]
    assert len(warn) == (1 if v["warnings"] else 0)
    from ravs_joint.perception import load_detector
    det = load_detector("cnn", weights=out)
    assert det.prior == prior and det.params.presence == meta["inference"]["presence"]
    assert load_detector("cnn", weights=out, presence=0.3).params.presence == 0.3


def test_from_scratch_and_init_together_are_refused(folder, tmp_path):
    p = cli("train", "--data", str(folder), "--out", str(tmp_path / "m.pt"), "--from-scratch", "--init", "dsub")
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert [ln for ln in p.stderr.splitlines() if ln.strip()] == ["error: train: give --init or --from-scratch, not both"] \
        or "not both" in p.stderr.strip().splitlines()[-1]
