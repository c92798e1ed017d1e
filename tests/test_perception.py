"""Detectors, datasets and metrics: the angle convention, bad images, the YOLO-OBB format, AP."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from ravs_joint.errors import ConfigError, ImageError
from ravs_joint.perception import load_detector
from ravs_joint.perception.classical import aspect_box
from ravs_joint.perception.geometry import crop_affine, letterbox
from ravs_joint.perception.pyramid import Pyramid
from ravs_joint.perception.dataset import obb_from_corners, open_dataset, read_label, write_label
from ravs_joint.perception.metrics import Evaluation, average_precision, obb_iou
from ravs_joint.perception.obb import OBB
from ravs_joint.sim.datasets import load_cameras, load_task, random_scene, random_view

BAD_IMAGES = [
    ("not an array", [[1, 2, 3]], "numpy array"),
    ("float image", np.zeros((480, 640, 3), np.float32), "dtype uint8"),
    ("four channels", np.zeros((480, 640, 4), np.uint8), "shape (H, W, 3)"),
    ("empty", np.zeros((0, 0, 3), np.uint8), "too small"),
    ("one pixel", np.zeros((1, 1, 3), np.uint8), "too small"),
]
UNIFORM = [np.zeros((480, 640, 3), np.uint8), np.full((480, 640, 3), 255, np.uint8),
           np.full((1536, 2048, 3), 128, np.uint8)]


def views(task: str, camera: str, n: int, scene: str = "clutter", seed: int = 3):
    tv, cam = load_task(task), load_cameras([camera])[0]
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        r, Z = random_scene(tv, cam, rng, scene, "large", 0.1)
        v = random_view(r, cam, Z, rng, move=False)
        if v is not None:
            out.append((r.render(cam, v.pose, v.twist, rng), v.truth))
    return out


@pytest.mark.parametrize("kind", ["classical", "cnn"])
@pytest.mark.parametrize("what, image, needle", BAD_IMAGES, ids=[b[0] for b in BAD_IMAGES])
def test_bad_images_raise_one_clear_error(kind, what, image, needle):
    det = load_detector(kind, task="dsub")
    with pytest.raises(ImageError, match=needle.replace("(", r"\(").replace(")", r"\)")):
        det.detect(image)


@pytest.mark.parametrize("kind", ["classical", "cnn"])
def test_uniform_and_saturated_images_give_none(kind):
    det = load_detector(kind, task="dsub")
    for img in UNIFORM:
        assert det.detect(img) is None
    # a grey image of noise is accepted (expanded to BGR): whatever it answers is a box in the image
    out = det.detect(np.random.default_rng(0).integers(0, 255, (240, 320), dtype=np.uint8))
    if out is not None:
        assert np.all(np.isfinite(out.as_array())) and 0 <= out.cx <= 320 and 0 <= out.cy <= 240 and out.w >= out.h > 0
    img, truth = views("dsub", "d435", 1, "normal")[0]
    det.reset()
    grey = det.detect(np.ascontiguousarray(img[..., 1]))
    assert grey is not None and np.hypot(grey.cx - truth.cx, grey.cy - truth.cy) < 3.0


def test_obb_convention_and_corners_round_trip():
    for ang in np.linspace(-3, 3, 13):
        o = OBB.make(100.0, 50.0, 20.0, 40.0, ang)
        assert o.w >= o.h and -np.pi / 2 <= o.angle < np.pi / 2
        back = obb_from_corners(o.corners())
        assert np.allclose(back.as_array()[:5], o.as_array()[:5], atol=1e-9)


def test_aspect_box_finds_the_objects_own_box_not_the_minimum_area_one():
    # an L-ish hull whose minimum-area box is turned, but which lies flat on its long side
    pts = np.array([[0, 0], [80, 0], [80, 10], [40, 50], [0, 50]], float)
    o = aspect_box(pts, 80 / 50)
    assert o.w == pytest.approx(80) and o.h == pytest.approx(50) and abs(o.angle) < 1e-9
    assert (o.cx, o.cy) == pytest.approx((40, 25))


def test_iou_and_average_precision():
    a = OBB.make(50, 50, 40, 20, 0.3)
    assert obb_iou(a, a) == pytest.approx(1.0, abs=1e-6)
    b = OBB.make(50 + 20 * np.cos(0.3), 50 + 20 * np.sin(0.3), 40, 20, 0.3)   # shifted by half its length
    assert obb_iou(a, b) == pytest.approx(1 / 3, abs=1e-4)
    assert average_precision([0.9, 0.8], [0.9, 0.9], 2, 0.5) == pytest.approx(1.0)
    assert average_precision([0.9, 0.8], [0.1, 0.9], 2, 0.5) == pytest.approx(0.25)
    assert average_precision([], [], 3, 0.5) == 0.0
    ev = Evaluation()
    ev.add(a, a, 0.001)
    ev.add(a, None, 0.001)
    s = ev.summary()
    assert s["detection_rate"] == 0.5 and s["mAP50"] == pytest.approx(0.5) and s["centre_px_median"] == 0.0


def test_yolo_obb_labels_round_trip_and_malformed_lines(tmp_path):
    o = OBB.make(321.5, 100.25, 90.0, 30.0, -0.7)
    write_label(tmp_path / "a.txt", [o], 640, 480)
    back = read_label(tmp_path / "a.txt", 640, 480)[0]
    assert np.allclose(back.as_array()[:5], o.as_array()[:5], atol=1e-4)
    (tmp_path / "b.txt").write_text("0 0.1 0.2 0.3\n")
    with pytest.raises(ConfigError, match="b.txt:1"):
        read_label(tmp_path / "b.txt", 640, 480)
    (tmp_path / "c.txt").write_text("0 10 20 30 40 50 60 70 80\n")
    with pytest.raises(ConfigError, match="normalised"):
        read_label(tmp_path / "c.txt", 640, 480)
    with pytest.raises(ConfigError, match="no images/ folder"):
        open_dataset(tmp_path)


def test_flat_folder_is_split_75_25(tmp_path):
    (tmp_path / "images").mkdir()
    for k in range(20):
        (tmp_path / "images" / f"{k:02d}.png").write_bytes(b"")
    ds = open_dataset(tmp_path)
    assert len(ds.train) == 15 and len(ds.val) == 5 and not set(ds.train) & set(ds.val)
    assert open_dataset(tmp_path).val == ds.val, "the split is reproducible"


@pytest.mark.parametrize("cx, cy, angle, long_side", [(1005.0, 705.0, 0.4, 400.0), (30.0, 1500.0, -1.2, 700.0),
                                                    (2040.0, 10.0, 2.0, 250.0), (900.0, 800.0, 0.1, 2500.0)])
def test_a_local_pyramid_crop_reads_the_pixels_of_the_whole_level(cx, cy, angle, long_side):
    img = np.random.default_rng(3).integers(0, 256, (1536, 2048, 3), dtype=np.uint8)
    img = cv2.GaussianBlur(img, (0, 0), 2.0)
    A = crop_affine(cx, cy, angle, long_side)
    whole, local = Pyramid(img).crop(A).astype(int), Pyramid(img, local=True).crop(A).astype(int)
    assert np.abs(whole - local).max() <= 1, "the same pixels (up to rounding), at the image borders too"


def test_crops_map_the_guess_to_the_crop_centre_at_any_scale():
    img = np.zeros((1536, 2048, 3), np.uint8)
    img[700:711, 1000:1011] = 255                       # a square whose centre is (1005, 705)
    A = crop_affine(1005.0, 705.0, 0.4, 40.0)
    crop = Pyramid(img).crop(A).astype(float).sum(2)
    ys, xs = np.mgrid[0:crop.shape[0], 0:crop.shape[1]]
    c = np.array([(xs * crop).sum(), (ys * crop).sum()]) / crop.sum()
    assert np.allclose(c, [(96 - 1) / 2] * 2, atol=0.05)
    A = crop_affine(1005.0, 705.0, 0.0, 1200.0)          # a downscale of 20: read from the pyramid
    crop = Pyramid(img).crop(A).astype(float).sum(2)
    c = np.array([(xs * crop).sum(), (ys * crop).sum()]) / crop.sum()
    assert np.allclose(c, [(96 - 1) / 2] * 2, atol=0.1)
    small, A = letterbox(img)
    assert small.shape == (96, 128, 3)
    s = small.astype(float).sum(2)
    ys, xs = np.mgrid[0:96, 0:128]
    c = np.array([(xs * s).sum(), (ys * s).sum()]) / s.sum()
    assert np.allclose(c, A @ [1005, 705, 1], atol=0.1)


def test_classical_is_sub_pixel_on_normal_scenes():
    det = load_detector("classical", task="dsub")
    errs = []
    for img, truth in views("dsub", "d435", 12, "normal"):
        det.reset()
        o = det.detect(img)
        if o is not None:
            errs.append(np.hypot(o.cx - truth.cx, o.cy - truth.cy))
    assert len(errs) >= 6
    assert np.median(errs) < 0.4


def test_classical_fits_the_outline_under_perspective():
    """The views are tilted up to 3 degrees: the fitted outline finds the image of the horse's
    centre, the box of its silhouette is off by the perspective."""
    fitted, plain = load_detector("classical", task="horse"), load_detector("classical", task="horse", shape=False)
    errs: dict[str, list[float]] = {"fitted": [], "plain": []}
    for img, truth in views("horse", "d435", 12, "normal", seed=5):
        for name, det in (("fitted", fitted), ("plain", plain)):
            det.reset()
            o = det.detect(img)
            if o is not None and np.hypot(o.cx - truth.cx, o.cy - truth.cy) < 0.25 * truth.w:
                errs[name].append(np.hypot(o.cx - truth.cx, o.cy - truth.cy))
    assert len(errs["fitted"]) >= 6
    assert np.median(errs["fitted"]) < 0.3 and np.median(errs["fitted"]) < np.median(errs["plain"])


@pytest.mark.parametrize("task, camera", [("dsub", "d435"), ("horse", "aca2040")])
def test_cnn_finds_the_target_among_look_alikes(task, camera):
    det = load_detector("cnn", task=task)
    errs, angs, missed = [], [], 0
    for img, truth in views(task, camera, 10, "clutter"):
        det.reset()
        o = det.detect(img)
        if o is None or obb_iou(o, truth) < 0.5:
            missed += 1
            continue
        errs.append(np.hypot(o.cx - truth.cx, o.cy - truth.cy) / truth.w)
        angs.append(abs(np.rad2deg(np.arctan2(np.sin(2 * (o.angle - truth.angle)), np.cos(2 * (o.angle - truth.angle))) / 2)))
    assert missed <= 1
    assert np.median(errs) < 0.02            # of the object's length
    assert np.median(angs) < 1.5


def test_the_deployed_refiner_is_the_trained_one():
    """The traced graph (uint8 image in, read-out out) computes what training computes."""
    import torch
    from ravs_joint.perception.decoding import soft_readout, to_tensor
    from ravs_joint.perception.deploy import freeze
    det = load_detector("cnn", task="dsub")
    crops = np.random.default_rng(0).integers(0, 256, (2, 96, 96, 3), dtype=np.uint8)
    with torch.inference_mode():
        r = soft_readout(det.refiner(to_tensor(crops)))
        got = freeze(det.refiner, (96, 96), readout=True)(torch.from_numpy(crops)).numpy()
    want = np.column_stack([r["x"], r["y"], r["code"][:, 0], r["code"][:, 1], r["w"], r["h"], r["presence"]])
    assert np.allclose(got, want, atol=1e-3)


@pytest.mark.parametrize("task, camera", [("dsub", "d435"), ("horse", "aca2040")])
def test_fast_settings_give_the_same_boxes(task, camera):
    """bfloat16 coarse stages and the pixel tolerances (cold and tracked) against float32 with every pass."""
    exact = load_detector("cnn", task=task, coarse="float32", tolerance=0.0, track_tolerance=0.0)
    fast = load_detector("cnn", task=task, coarse="bfloat16", tolerance=0.5)
    for img, truth in views(task, camera, 4, "clutter"):
        for det in (exact, fast):
            det.reset()
        a, b = exact.detect(img), fast.detect(img)          # cold
        assert a is not None and b is not None
        assert np.hypot(a.cx - b.cx, a.cy - b.cy) < 0.01 * truth.w
        a, b = exact.detect(img), fast.detect(img)          # tracking
        assert np.hypot(a.cx - b.cx, a.cy - b.cy) < 0.004 * truth.w
        assert abs(np.rad2deg(np.arctan2(np.sin(2 * (a.angle - b.angle)), np.cos(2 * (a.angle - b.angle))) / 2)) < 0.3
    with pytest.raises(ConfigError, match="detector.cnn.coarse"):
        load_detector("cnn", task=task, coarse="float8")


def test_a_tracked_target_at_rest_takes_one_refiner_pass_and_a_moved_one_more():
    det = load_detector("cnn", task="dsub")
    (img, truth), = views("dsub", "d435", 1, "clutter")
    assert det.detect(img) is not None                       # cold: the locator, then the refiner
    loc, coarse, final = det._nets()
    passes = []
    def counted(net):
        def run(x):
            passes.append(1)
            return net(x)
        return run
    det._nets_cache = (loc, counted(coarse), counted(final))
    still = det.detect(img)
    assert len(passes) == 1 and np.hypot(still.cx - truth.cx, still.cy - truth.cy) < 0.02 * truth.w
    passes.clear()
    shifted = det.detect(np.roll(img, 6, axis=1))            # the target 6 px to the right
    assert len(passes) == 2 and shifted.cx - still.cx == pytest.approx(6.0, abs=0.3)
    det = load_detector("cnn", task="dsub", track_tolerance=0.0)     # every pass, always
    det.detect(img)
    loc, coarse, final = det._nets()
    det._nets_cache = (loc, counted(coarse), counted(final))
    passes.clear()
    det.detect(img)
    assert len(passes) == 2


def test_load_detector_errors():
    with pytest.raises(ConfigError, match="unknown detector"):
        load_detector("yolov9", task="dsub")
    with pytest.raises(ConfigError, match="no shipped weights for task 'usb'"):
        load_detector("cnn", task="usb")
    with pytest.raises(ConfigError, match="no such file"):
        load_detector("cnn", weights="/nonexistent.pt")
    with pytest.raises(ConfigError, match="detector.cnn"):
        load_detector("cnn", task="dsub", passes=0)


def test_classical_subpixel_pieces():
    from ravs_joint.perception.edges import iso_crossings, object_distance, robust_extreme
    # a ramp d = 10 x crosses 25 at x = 2.5 on every row, exactly
    d = np.tile(np.arange(8, dtype=np.float32) * 10, (5, 1))
    pts = iso_crossings(d, 25.0, np.ones_like(d, bool))
    assert len(pts) == 5 and np.allclose(pts[:, 0], 2.5) and np.allclose(sorted(pts[:, 1]), range(5))
    assert len(iso_crossings(d, 25.0, np.zeros_like(d, bool))) == 0
    # a rounded tip: the vertex of the arc, not a sampled point next to it
    # a noisy rounded tip (radius 4 px, noise 0.05 px): the arc's vertex, not the noisiest sample
    rng = np.random.default_rng(1)
    th = np.linspace(-0.6, 0.6, 61)
    r = 4.0 + rng.normal(0, 0.05, th.size)
    proj, tang = r * np.cos(th), r * np.sin(th)
    assert proj.max() > 4.08
    assert robust_extreme(proj, tang, 1.0) == pytest.approx(4.0, abs=0.03)
    # a flat noisy side: its mean line, not the largest noise sample (the max over 200 points is ~2.6 sigma out)
    rng = np.random.default_rng(0)
    side = 10.0 + rng.normal(0, 0.1, 200)
    assert abs(robust_extreme(side, np.linspace(-50, 50, 200), 1.0) - 10.0) < 0.1 < side.max() - 10.0
    # a shadow (the table dimmed alike in every channel) does not count as object; a dark object does
    bg = np.full((4, 4, 3), (120, 140, 160), np.uint8)
    roi = bg.copy()
    roi[0] = (bg[0] * 0.7).astype(np.uint8)          # shadow
    roi[1] = (30, 30, 30)                            # dark object part
    dist = object_distance(roi, bg, 0.08)
    assert dist[0].max() < 5 and dist[1].min() > 80 and dist[2:].max() == 0


def test_datasets_and_the_torch_free_perception_modules_import_without_torch():
    """Exporting a dataset needs no network: the rendered sources, the geometry of the inputs, the
    pyramid and the augmentation import without torch."""
    import subprocess
    import sys
    code = ("import sys, ravs_joint.sim.datasets, ravs_joint.perception.geometry, ravs_joint.perception.pyramid, "
            "ravs_joint.perception.augment, ravs_joint.perception.edges; assert 'torch' not in sys.modules, 'torch imported'")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr


def test_classical_tells_the_target_from_look_alikes_of_its_aspect_in_clutter():
    """Clutter where a blue eraser (42 x 18 mm) outshines the DA-15 (41 x 17 mm) on a salmon table,
    and one with two erasers 7 % shorter: the cold choice refines the rivals and weighs their
    refined size against the task's at the working distance; each frame after stays on it."""
    from ravs_joint.sim.frames import SceneFrames
    from ravs_joint.sim.robot import CameraOnRobot, SimulatedRobot
    from ravs_joint.sim.run import build_run, resolve_config
    for index in (5, 10):
        b = build_run(resolve_config(robot="ur5e", task="dsub", scene="clutter", detector="classical", index=index))
        w = b.world
        src = SceneFrames(w.camera, w.scene, CameraOnRobot(SimulatedRobot(w.robot, w.T_R)), w.renderer)
        assert b.detector.params.size_px == pytest.approx(0.041 * 0.5 * (w.camera.fx + w.camera.fy) / 0.25, rel=1e-6)
        for _ in range(3):
            frame = src.grab()
            obb = b.detector.detect_frame(frame)
            assert obb is not None and np.hypot(obb.cx - frame.truth.cx, obb.cy - frame.truth.cy) < 1.5, (index, obb)
            assert abs(obb.w - frame.truth.w) < 1.0
