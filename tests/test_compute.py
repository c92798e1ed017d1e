"""`bench compute` (ravs_joint.experiments.compute): its quick mode gives every figure, and the
12-DoF test arm it measures loads, looks straight down at a well-conditioned home and servoes
within its limits. No wall-clock assertion: the figures depend on the machine."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from ravs_joint.experiments.compute import CAMERAS, CHAINS, DETECTOR_KINDS, KEYS, Recording, RecordingPlanner, record
from ravs_joint.experiments.robots import urdf_robot_args
from ravs_joint.planning import RATIO_TOLERANCE, limit_ratios
from ravs_joint.robot import RobotModel
from ravs_joint.sim.run import build_run, resolve_config, run_servo

from conftest import DATA


def arm12_args() -> dict[str, str]:
    return urdf_robot_args(DATA, "arm12", ee_frame="flange")


def _positive(x) -> bool:
    return isinstance(x, float) and np.isfinite(x) and x > 0


def test_quick_mode_writes_every_key_with_positive_numbers(tmp_path):
    out = tmp_path / "compute.json"
    run = subprocess.run([sys.executable, "-m", "ravs_joint.experiments.compute", "--quick", "--json", str(out)],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    doc = json.loads(out.read_text())
    assert set(KEYS) <= set(doc) and set(doc) - set(KEYS) == {"detail"}
    for key in ("joint_segment_us", "joint_position_segment_us"):
        assert set(doc[key]) == {"6", "7", "12"} == set(CHAINS)
        assert all(_positive(v) for v in doc[key].values()), doc[key]
    assert set(doc["detector_ms"]) == set(DETECTOR_KINDS)
    for kind, per_camera in doc["detector_ms"].items():
        assert set(per_camera) == set(CAMERAS) and all(_positive(v) for v in per_camera.values()), (kind, per_camera)
    for key in ("cartesian_segment_us", "render_ms", "closed_loop_rtf", "closed_loop_rtf_oracle"):
        assert _positive(doc[key]), (key, doc[key])
    assert doc["detail"]["chains"] == {"6": "ur5e", "7": "panda", "12": "arm12"}
    assert "joint" in run.stdout and "real-time factor" in run.stdout


def test_recording_replays_the_inputs_the_core_gave():
    cfg = resolve_config(robot="ur5e", planner="joint", initial="small", index=0, duration=0.5)
    rec = record(cfg)
    assert rec.q0 is not None and len(rec.inputs) == len(rec.ticks) > 20
    assert all(len(t) > 0 for t in rec.ticks[:-1])                    # every period has its commands
    assert [i.t for i in rec.inputs] == sorted(i.t for i in rec.inputs)
    # the recorder passes every call on unchanged
    plain = build_run(cfg).core.planner
    wrapped = RecordingPlanner(build_run(cfg).core.planner, Recording())
    for p in (plain, wrapped):
        p.start(rec.q0)
    for inp, ticks in zip(rec.inputs[:10], rec.ticks):
        assert plain.replan(inp).statuses == wrapped.replan(inp).statuses
        for t, q in ticks:
            np.testing.assert_array_equal(plain.command(t, q), wrapped.command(t, q))


def test_arm12_home_looks_straight_down_well_conditioned():
    cfg = resolve_config(**arm12_args(), duration=2.0)
    robot = RobotModel.from_config(cfg["robot"])
    assert robot.nv == 12 and robot.name == "arm12"
    facts = robot.describe()
    np.testing.assert_allclose(facts["camera_z_axis"], [0.0, 0.0, -1.0], atol=1e-12)
    assert facts["jacobian_condition"] < 10.0 and facts["jacobian_sigma_min"] > 0.2
    lim = robot.limits
    assert np.min(np.minimum(robot.home_angles - lim.lower, lim.upper - robot.home_angles)) > 0.5


@pytest.mark.parametrize("planner", ["joint", "joint-position"])
def test_arm12_servoes_two_seconds_within_its_limits(tmp_path, planner):
    cfg = resolve_config(**arm12_args(), planner=planner, initial="large", index=0, duration=2.0)
    summary, res = run_servo(cfg, out=tmp_path / planner)
    z = np.load(tmp_path / planner / "trajectory.npz", allow_pickle=False)
    r = limit_ratios(z["qd_cmd"], float(z["T_R"]), z["qd_max"], z["qdd_max"], z["qddd_max"], z["q"], z["q_lo"], z["q_hi"])
    limit = 1.0 + RATIO_TOLERANCE
    assert r.velocity <= limit and r.acceleration <= limit and r.jerk <= limit and r.position_ok, r
    assert res.err[-1, 3] < 0.2 * res.err[0, 3]                   # the pixel error fell most of the way in 2 s
