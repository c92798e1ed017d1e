"""Shape models and the perspective fit of the classical detector."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ravs_joint.errors import ConfigError
from ravs_joint.perception import SHAPES_DIR, load_detector
from ravs_joint.perception.shape import ShapeModel, box_of, fit_shape, project
from ravs_joint.perception.obb import OBB


def star(n: int = 1500) -> ShapeModel:
    """A lopsided star (no symmetry), in half long sides, with outward normals."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = 0.45 + 0.08 * np.cos(5 * t) + 0.05 * np.sin(2 * t + 0.3)
    dr = -0.4 * np.sin(5 * t) + 0.1 * np.cos(2 * t + 0.3)
    p = np.column_stack([r * np.cos(t) * 2.0, r * np.sin(t)])
    tang = np.column_stack([(dr * np.cos(t) - r * np.sin(t)) * 2.0, dr * np.sin(t) + r * np.cos(t)])
    nrm = np.column_stack([tang[:, 1], -tang[:, 0]])
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    lo, hi = p.min(0), p.max(0)
    # the box: centred, its long side spanning [-1, 1]
    p = (p - (lo + hi) / 2) / ((hi - lo)[0] / 2)
    return ShapeModel(p, nrm, float((hi - lo)[1] / (hi - lo)[0]))


@settings(max_examples=25, deadline=None, derandomize=True)
@given(cx=st.floats(200, 400), cy=st.floats(150, 300), angle=st.floats(-np.pi, np.pi), half=st.floats(40, 200),
       gx=st.floats(-0.015, 0.015), gy=st.floats(-0.015, 0.015), mirror=st.booleans(), seed=st.integers(0, 1000))
def test_the_fit_finds_the_projected_centre_under_perspective(cx, cy, angle, half, gx, gy, mirror, seed):
    model = star()
    c, s = np.cos(angle), np.sin(angle)
    m = -1.0 if mirror else 1.0
    # a similarity and a projective row: the image of a tilted plane (0.015 per half long side is
    # twice what a 3 degree tilt gives the horse at its working distance)
    H = np.array([[half * c, -half * s * m, cx], [half * s, half * c * m, cy], [gx, gy, 1.0]])
    rng = np.random.default_rng(seed)
    edges = project(H, model.points)[0] + rng.normal(0, 0.15, (len(model.points), 2))
    truth = project(H, np.zeros((1, 2)))[0][0]
    # a first box off by 1.5 px and 1.5 degrees
    first = OBB.make(truth[0] + 1.0, truth[1] - 1.1, 2 * half * 1.01, 2 * half * model.aspect, angle + np.deg2rad(1.5))
    fit = fit_shape(model, edges, first, iters=6)
    got = box_of(fit.H, model.aspect)
    assert np.hypot(got.cx - truth[0], got.cy - truth[1]) < 0.1
    assert fit.rms < 0.3 and fit.matched > 0.95


def test_shape_model_errors(tmp_path):
    with pytest.raises(ValueError, match=r"points \(10, 3\)"):
        ShapeModel(np.zeros((10, 3)), np.zeros((10, 3)), 0.5)
    with pytest.raises(ValueError, match="aspect"):
        ShapeModel(np.zeros((20, 2)), np.zeros((20, 2)), 2.0)
    with pytest.raises(ConfigError, match="no such file"):
        ShapeModel.load(tmp_path / "none.npz")
    (tmp_path / "bad.npz").write_bytes(b"not a shape")
    with pytest.raises(ConfigError, match="not a ravs-joint shape file"):
        ShapeModel.load(tmp_path / "bad.npz")
    with pytest.raises(ConfigError, match="detector.classical.shape"):
        load_detector("classical", task="horse", shape=3)
    m = star()
    m.save(tmp_path / "star.npz")
    back = ShapeModel.load(tmp_path / "star.npz")
    assert np.allclose(back.points, m.points, atol=1e-6) and back.aspect == pytest.approx(m.aspect)


@pytest.mark.parametrize("task", ["dsub", "horse"])
def test_shipped_shapes_are_the_drawn_models(task):
    from ravs_joint.experiments.shapes import sprite_shape
    shipped, drawn = ShapeModel.load(SHAPES_DIR / f"{task}.npz"), sprite_shape(task)
    assert np.allclose(shipped.points, drawn.points, atol=1e-5) and np.allclose(shipped.normals, drawn.normals, atol=1e-4)
