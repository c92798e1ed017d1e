"""The rest band (`servo.rest_px`, `servo.rest_rad`): a noise-aware aligned test on the filtered error."""

from __future__ import annotations

import numpy as np

from ravs_joint.planning import ServoFrontEnd, ServoParams, Status
from ravs_joint.servo import ServoError
from ravs_joint.sim.run import resolve_config, run_servo


def test_rest_band_has_hysteresis():
    fe = ServoFrontEnd(ServoParams(U_r=30.0, U_phi=0.2, N=1, rest_px=0.5, rest_rad=0.01))
    near = fe.update(ServoError(np.array([0.4, 0.0]), 0.0))
    assert near.at_rest and not near.r_nf.any() and near.phi_nf == 0.0
    still = fe.update(ServoError(np.array([0.9, 0.0]), 0.0))        # within twice the band: still resting
    assert still.at_rest
    out = fe.update(ServoError(np.array([1.2, 0.0]), 0.0))          # beyond it: servoing again
    assert not out.at_rest and out.r_nf[0] == np.float64(1.2 / 30.0)
    assert not fe.update(ServoError(np.array([0.0, 0.0]), 0.015)).at_rest   # the orientation has its own band


def test_joint_comes_to_rest_despite_noisy_detections():
    cfg = resolve_config(robot="ur5e", planner="joint", initial="large", index=0, duration=8.0,
                         overrides=["servo.rest_px=0.5", "servo.rest_rad=0.0035"])
    s, res = run_servo(cfg)
    assert s["converged"] and s["event_counts"].get(Status.AT_REST.name, 0) > 100
    restarts = [e for e in s["events"] if e["status"] == Status.AT_REST.name and e["event"] == "end"]
    assert len(restarts) <= 3, restarts                           # a correction or two, not chatter
    assert np.max(np.abs(res.qd_cmd[res.t > 6.0])) < 1e-8      # 0.3 px of noise per detection, and no motion but the hold's last nano-corrections
    off = resolve_config(robot="ur5e", planner="joint", initial="large", index=0, duration=8.0)
    _, res_off = run_servo(off)
    assert np.max(np.abs(res_off.qd_cmd[res_off.t > 5.0])) > 1e-3    # without it, it chases the noise
