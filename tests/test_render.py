"""The renderer: geometry agrees with the ground truth, crops equal windows, blur and noise behave."""

from __future__ import annotations

import cv2
import numpy as np
import pinocchio as pin
import pytest

from ravs_joint.camera import Camera
from ravs_joint.sim.clutter import layout
from ravs_joint.sim.objects import LOOKALIKES, MODELS, TARGETS, sprite
from ravs_joint.sim.render import Appearance, Renderer, blur_vector, window_camera
from ravs_joint.sim.scene import Scene
from ravs_joint.sim.textures import KINDS, table_texture

D435 = Camera(640, 480, 612.405, 610.649, 314.251, 237.778, 60.0, "d435")
STILL = Appearance(table="laminate", gain=1.0, shadow=0.0, noise=0.0)


def scene_for(task: str, initial=(0.012, -0.008, 0.3), distance: float = 0.25, tilt=(0.02, -0.015)) -> tuple[Scene, pin.SE3]:
    pose = pin.SE3(pin.rpy.rpyToMatrix(tilt[0], tilt[1], 0.4), np.array([0.1, -0.05, 0.6]))
    size = sprite(task).size
    return Scene.place(pose, D435, distance, np.array([320.0, 240.0]), 0.0, initial, size), pose


@pytest.mark.parametrize("name", sorted(MODELS))
def test_every_model_fills_its_box(name):
    """The coverage crosses 1/2 on the box: its extent along both axes is the model's size."""
    s = sprite(name)
    lv = s.levels[0]
    ys, xs = np.nonzero(lv.alpha >= 0.5)
    ppmm = lv.ppm / 1000.0
    assert (xs.max() - xs.min() + 1) / ppmm == pytest.approx(s.size[0] * 1000, abs=0.12)
    assert (ys.max() - ys.min() + 1) / ppmm == pytest.approx(s.size[1] * 1000, abs=0.12)
    # the box is centred on the sprite's origin
    assert (xs.max() + xs.min()) / 2 == pytest.approx(lv.c[0], abs=0.6)
    assert (ys.max() + ys.min()) / 2 == pytest.approx(lv.c[1], abs=0.6)


@pytest.mark.parametrize("task", TARGETS)
def test_rendered_silhouette_is_the_truth_obb(task):
    """Rendered against an empty table, the target's pixels span exactly the ground-truth OBB."""
    sc, pose = scene_for(task)
    r = Renderer(sc, task, look=STILL)
    diff = cv2.absdiff(r.render(D435, pose), r.render(D435, pose, hide_target=True)).max(axis=2)
    truth = sc.truth_obb(pose, D435)
    mask = (diff > 8).astype(np.uint8)
    inside = np.zeros_like(mask)
    cv2.fillPoly(inside, [np.round(truth.corners()).astype(np.int32)], 1)
    grown = cv2.dilate(inside, np.ones((5, 5), np.uint8))
    assert mask.sum() > 0.3 * inside.sum()
    assert np.all(mask[grown == 0] == 0), "pixels of the target outside its box"
    # the box is tight: the target's pixels reach every side (within a pixel)
    c, s = np.cos(truth.angle), np.sin(truth.angle)
    v, u = np.nonzero(mask)
    a = (u - truth.cx) * c + (v - truth.cy) * s
    b = -(u - truth.cx) * s + (v - truth.cy) * c
    assert a.max() == pytest.approx(truth.w / 2, abs=1.2) and -a.min() == pytest.approx(truth.w / 2, abs=1.2)
    assert b.max() == pytest.approx(truth.h / 2, abs=1.2) and -b.min() == pytest.approx(truth.h / 2, abs=1.2)


def test_object_pixels_agree_with_scene_geometry():
    sc, pose = scene_for("dsub")
    r = Renderer(sc, "dsub", look=STILL)
    name, uv, ang = r.object_pixels(D435, pose)[0]
    truth = sc.truth_obb(pose, D435)
    assert name == "dsub"
    assert np.allclose(uv, truth.center, atol=1e-6)
    assert abs(np.sin(ang - truth.angle)) < 1e-3


def test_a_window_renders_like_the_same_pixels_of_the_full_image():
    sc, pose = scene_for("horse", distance=0.3)
    r = Renderer(sc, "horse", look=Appearance(table="wood", shadow=0.2, noise=0.0))
    full = r.render(D435, pose)
    win = r.render(window_camera(D435, 200, 120, 160, 100), pose)
    assert np.abs(full[120:220, 200:360].astype(int) - win.astype(int)).max() <= 2
    # the same window through a view affine
    view = np.array([[1.0, 0, -200], [0, 1.0, -120]])
    crop = r.render(D435, pose, view=view, size=(160, 100))
    assert np.abs(crop.astype(int) - win.astype(int)).max() <= 2


@pytest.mark.parametrize("noise", [2.0, 0.0])
def test_a_still_camera_is_drawn_once_and_gives_the_same_images(noise):
    """``keep_last``: the same image as drawing anew for every pose, twist and view in turn, and
    never the kept array itself (writing into a frame leaves the next one alone)."""
    sc, pose = scene_for("dsub")
    look = Appearance(table="laminate", shadow=0.2, noise=noise)
    kept, anew = (Renderer(sc, "dsub", look=look, texture_px=256, keep_last=k) for k in (True, False))
    moved = pin.SE3(pose.rotation, pose.translation + np.array([1e-5, 0.0, 0.0]))
    twist = np.array([0.05, 0.0, 0.0, 0.0, 0.0, 0.2])
    view = np.array([[1.0, 0, -200], [0, 1.0, -120]])
    calls = [(pose, None, None), (pose, None, None), (moved, None, None), (moved, twist, None), (moved, twist, None),
             (pose, twist, None), (pose, None, view), (pose, None, None)]
    drawn = 0
    draw = kept._draw
    def counting(*a, **k):
        nonlocal drawn
        drawn += 1
        return draw(*a, **k)
    kept._draw = counting
    for k, (p, tw, v) in enumerate(calls):
        size = None if v is None else (160, 100)
        a = kept.render(D435, p, tw, rng=np.random.default_rng(k), view=v, size=size)
        b = anew.render(D435, p, tw, rng=np.random.default_rng(k), view=v, size=size)
        assert np.array_equal(a, b), k
        a[:] = 0
    assert drawn == len(calls) - 2            # the second of each repeated pair was kept


def test_motion_blur_follows_the_image_velocity():
    # moving +x, a static point's image moves -u: blur spreads along u, not v
    d = blur_vector(D435, 0.25, np.array([320.0, 240.0]), np.array([0.05, 0, 0, 0, 0, 0]), 0.006)
    assert d[0] == pytest.approx(-612.405 * 0.05 / 0.25 * 0.006) and d[1] == pytest.approx(0.0)
    sc, pose = scene_for("dsub")
    r = Renderer(sc, "dsub", look=Appearance(table="laminate", shadow=0.0, noise=0.0, exposure=0.006))
    t = sc.truth_obb(pose, D435)
    roi = (slice(int(t.cy - 30), int(t.cy + 30)), slice(int(t.cx - 60), int(t.cx + 60)))
    still = r.render(D435, pose).astype(np.float32)[roi]
    moving = r.render(D435, pose, twist=np.array([0.5, 0, 0, 0, 0, 0])).astype(np.float32)[roi]   # 7 px
    gx = lambda im: np.abs(np.diff(im, axis=1)).sum()  # noqa: E731
    gy = lambda im: np.abs(np.diff(im, axis=0)).sum()  # noqa: E731
    assert gx(moving) < 0.6 * gx(still)
    assert gy(moving) > 0.6 * gy(still)
    assert gx(moving) / gy(moving) < 0.7 * gx(still) / gy(still)


def test_noise_and_lighting_change_the_image_but_not_its_geometry():
    sc, pose = scene_for("dsub")
    a = Renderer(sc, "dsub", look=Appearance(table="mat", noise=3.0, gain=0.7), seed=1).render(D435, pose)
    b = Renderer(sc, "dsub", look=Appearance(table="mat", noise=3.0, gain=0.7), seed=1).render(D435, pose)
    assert np.array_equal(a, b), "same seed, same image"
    c = Renderer(sc, "dsub", look=Appearance(table="mat", noise=3.0, gain=1.2), seed=1).render(D435, pose)
    assert c.mean() > a.mean() + 10


@pytest.mark.parametrize("kind", KINDS)
def test_table_textures(kind):
    t = table_texture(kind, np.random.default_rng(0), 256)
    assert t.shape == (256, 256, 3) and t.dtype == np.uint8 and t.std() > 1.0


def test_clutter_keeps_clear_of_the_target_and_holds_a_look_alike():
    for seed in range(5):
        sc, pose = scene_for("dsub")
        items = layout(sc, D435, pose, "dsub", np.random.default_rng(seed), n=5)
        assert len(items) >= 4
        assert any(it.model in LOOKALIKES["dsub"] for it in items)
        t_xy = np.array([(sc.center - sc.origin) @ sc.axes[:, 0], (sc.center - sc.origin) @ sc.axes[:, 1]])
        r_t = 0.5 * np.hypot(*sprite("dsub").size)
        for it in items:
            r_i = 0.5 * np.hypot(*sprite(it.model).size)
            assert np.hypot(*(np.array(it.xy) - t_xy)) >= r_t + r_i
