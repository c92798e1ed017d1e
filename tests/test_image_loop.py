"""The closed loop on rendered images: cnn in clutter, classical on the normal scene, bad frames."""

from __future__ import annotations

import numpy as np

from ravs_joint.planning import RATIO_TOLERANCE
from ravs_joint.sim.metrics import summarize
from ravs_joint.sim.run import build_run, resolve_config, simulate_built

from conftest import robot

LIMIT = 1.0 + RATIO_TOLERANCE


def run(detector: str, scene: str, duration: float = 8.0, index: int = 1, task: str = "dsub", patch=None, **kw):
    cfg = resolve_config(robot="ur5e", camera="d435", task=task, scene=scene, initial="small", index=index,
                         detector=detector, duration=duration, **kw)
    built = build_run(cfg, robot("ur5e"))
    if patch is not None:
        patch(built.world)
    res = simulate_built(built)
    return summarize(built, res), res


def test_cnn_servos_in_clutter_within_every_limit():
    s, res = run("cnn", "clutter")
    assert s["converged"], s["final_error"]
    assert np.hypot(s["final_error"]["dx_mm"], s["final_error"]["dy_mm"]) < 0.3
    assert abs(s["final_error"]["dphi_deg"]) < 0.2
    assert max(s["limit_ratios"].values()) <= LIMIT and s["position_limit_ok"]
    assert s["detector_timing"]["detections"] >= s["detector_timing"]["frames"] - 2


def test_classical_servos_on_the_normal_scene():
    s, _ = run("classical", "normal", index=4)
    assert s["converged"], s["final_error"]
    assert max(s["limit_ratios"].values()) <= LIMIT


def test_black_saturated_and_broken_frames_do_not_break_the_loop():
    """Every fifth frame black, every seventh saturated: the detector says None, the servo holds
    (DETECTION_LOST) and still converges within the limits."""
    def patch(world):
        render = world.renderer.render
        count = {"n": 0}

        def faulty(camera, pose, twist=None, **kw):
            count["n"] += 1
            img = render(camera, pose, twist, **kw)
            if count["n"] % 5 == 0:
                return np.zeros_like(img)
            if count["n"] % 7 == 0:
                return np.full_like(img, 255)
            return img
        world.renderer.render = faulty
    s, _ = run("cnn", "clutter", duration=8.0, patch=patch)
    assert s["event_counts"].get("DETECTION_LOST", 0) > 10
    assert s["converged"], s["final_error"]
    assert max(s["limit_ratios"].values()) <= LIMIT
