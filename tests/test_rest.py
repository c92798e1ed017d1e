"""The rest band (`servo.rest_px`, `servo.rest_rad`): a noise-aware aligned test on the filtered error."""

from __future__ import annotations

import numpy as np

from ravs_joint.planning import ServoFrontEnd, ServoParams, Status
from ravs_joint.servo import ServoError
from ravs_joint.sim.run import resolve_config, run_servo


def test_the_rest_is_left_only_when_the_mean_error_at_rest_is_outside_its_band():
    fe = ServoFrontEnd(ServoParams(U_r=30.0, U_phi=0.2, N=1, rest_px=0.5, rest_rad=0.01))
    near = fe.update(ServoError(np.array([0.4, 0.0]), 0.0))
    assert near.at_rest and not near.r_nf.any() and near.phi_nf == 0.0
    rng = np.random.default_rng(0)
    # noisy detections (0.3 px) of an error inside the band: single ones leave it, their mean does not
    for _ in range(200):
        assert fe.update(ServoError(np.array([0.3, 0.0]) + rng.normal(0, 0.3, 2), 0.0)).at_rest
    # the error moved out of the band: it is servoed again once the window's mean says so
    outs = [fe.update(ServoError(np.array([1.5, 0.0]) + rng.normal(0, 0.3, 2), 0.0)) for _ in range(60)]
    assert not outs[-1].at_rest and outs[-1].r_nf[0] > 0
    assert sum(o.at_rest for o in outs) < 30                 # within a fraction of the window
    # the orientation has its own band
    fe = ServoFrontEnd(ServoParams(U_r=30.0, U_phi=0.2, N=1, rest_px=0.5, rest_rad=0.01))
    assert not fe.update(ServoError(np.array([0.0, 0.0]), 0.015)).at_rest


def test_joint_comes_to_rest_despite_noisy_detections():
    cfg = resolve_config(robot="ur5e", planner="joint", initial="large", index=0, duration=8.0,
                         overrides=["servo.rest_px=0.5", "servo.rest_rad=0.0035"])
    s, res = run_servo(cfg)
    assert s["converged"] and s["event_counts"].get(Status.AT_REST.name, 0) > 100
    restarts = [e for e in s["events"] if e["status"] == Status.AT_REST.name and e["event"] == "end"]
    assert len(restarts) <= 3, restarts                           # a correction or two, not chatter
    assert not res.qd_cmd[res.t > 6.0].any()      # 0.3 px of noise per detection, and the arm stopped: exactly zero
    off = resolve_config(robot="ur5e", planner="joint", initial="large", index=0, duration=8.0,
                         overrides=["servo.rest_px=0", "servo.rest_rad=0"])
    _, res_off = run_servo(off)
    assert np.max(np.abs(res_off.qd_cmd[res_off.t > 5.0])) > 1e-3    # without it, it chases the noise


def test_the_rest_is_the_default_and_costs_no_precision():
    """The default band (0.3 px, 0.001 rad): the arm stops within it, not within it plus the noise."""
    cfg = resolve_config(robot="lrmate200id7l", camera="aca2040", planner="joint", initial="large", index=8, duration=12.0)
    assert cfg["servo"]["rest_px"] > 0 and cfg["servo"]["rest_rad"] > 0
    s, res = run_servo(cfg)
    fe = s["final_error"]
    assert s["converged"] and abs(fe["dphi_deg"]) <= 0.1 and np.hypot(fe["dx_mm"], fe["dy_mm"]) <= 0.1, fe
    assert s["event_counts"].get(Status.AT_REST.name, 0) > 0
