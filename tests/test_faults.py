"""Fault injection (issue 14, point 1): ``--fault SPEC`` parsed, refused with one line when bad, and
each fault doing what it says in short oracle runs or on its wrapper."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ravs_joint.cli import main
from ravs_joint.errors import ConfigError
from ravs_joint.sim.fault_home import sigma_min
from ravs_joint.sim.fault_world import FaultyFrames, SceneTimeline, StalledDriver
from ravs_joint.sim.faults import (FORMS, Dropout, FrameDrop, Jitter, Jump, Lag, Lost, NanDetections, NearLimit,
                                   NearSingular, Outliers, Stall, parse_fault, parse_faults)
from ravs_joint.sim.robot import SimulatedRobot
from ravs_joint.sim.run import build_run, resolve_config, simulate_built

from conftest import robot

# --- the grammar ---------------------------------------------------------------------------

GOOD = {
    "dropout:0.5:0.5": Dropout(0.5, 0.5), "nan:0.2": NanDetections(0.2), "outlier:0": Outliers(0.0),
    "jump:2:-20": Jump(2.0, -20.0), "jitter:10": Jitter(10.0), "framedrop:1": FrameDrop(1.0), "lost:2": Lost(2.0),
    "lag:0.05": Lag(0.05), "stall:0.5:0.2": Stall(0.5, 0.2), "near-limit": NearLimit(), "near-singular": NearSingular(),
    " nan : 1e-1 ": NanDetections(0.1),
}

BAD = {   # spec -> a word the one line must hold
    "bogus": "unknown fault", "": "unknown fault", "NAN:0.2": "unknown fault", "nan": "takes 1 value",
    "nan:0.1:0.2": "takes 1 value", "dropout:1": "takes 2 values", "near-limit:3": "takes 0 values",
    "nan:abc": "must be a number", "nan:nan": "must be finite", "lag:inf": "must be finite", "jump:1:-inf": "finite",
    "nan:1.5": "[0, 1]", "outlier:-0.1": "[0, 1]", "framedrop:2": "[0, 1]", "dropout:-1:1": "at least 0",
    "dropout:1:-0.5": "at least 0", "stall:0:-1": "at least 0", "jitter:-3": "at least 0", "lag:-0.1": "at least 0",
    "lost:-2": "at least 0", "nan:": "must be a number",
}


@pytest.mark.parametrize("spec, fault", GOOD.items())
def test_each_documented_form_parses(spec: str, fault) -> None:
    assert parse_fault(spec) == fault


def test_every_form_in_the_help_is_a_kind() -> None:
    for form in FORMS:
        kind, *names = form.split(":")
        parse_fault(":".join([kind, *("0.5" for _ in names)]))


@pytest.mark.parametrize("spec, word", BAD.items())
def test_bad_spec_is_one_line_naming_it(spec: str, word: str) -> None:
    with pytest.raises(ConfigError) as exc:
        parse_fault(spec)
    msg = str(exc.value)
    assert "\n" not in msg and word in msg and repr(spec) in msg


@settings(max_examples=400, deadline=None)
@given(st.one_of(st.text(max_size=30),
                 st.lists(st.sampled_from(["nan", "jump", "dropout", "near-limit", "lag", "0.2", "-1", "1e9", "inf",
                                           "nan", "x", "", "3", "0"]), max_size=4).map(":".join)))
def test_any_string_is_a_fault_or_a_one_line_refusal(spec: str) -> None:
    try:
        fault = parse_fault(spec)
    except ConfigError as exc:
        assert "\n" not in str(exc) and str(exc).startswith("--fault")
    else:
        values = [getattr(fault, f) for f in fault.__dataclass_fields__]
        assert all(math.isfinite(v) for v in values)


def test_a_list_of_faults() -> None:
    assert parse_faults(None).items == ()
    assert len(parse_faults(["dropout:1:0.5", "dropout:2:0.5", "nan:0.1"]).items) == 3   # windows may repeat
    for specs, word in ((["nan:0.1", "nan:0.2"], "given 2 times"), (["near-limit", "near-singular"], "give one"),
                        ("nan:0.2", "a list"), ([3], "expected a spec")):
        with pytest.raises(ConfigError, match=word):
            parse_faults(specs)


# --- the configuration and run.json ---------------------------------------------------------

def test_faults_are_in_the_config_and_run_json(tmp_path) -> None:
    assert "faults" not in resolve_config(robot="ur5e")     # fault-free runs keep their digests
    code = main(["servo", "--robot", "ur5e", "--duration", "0.3", "--fault", "nan:0.2", "--fault", "lag:0.05",
                 "--out", str(tmp_path), "--quiet"])
    assert code == 0
    doc = json.loads((tmp_path / "run.json").read_text())
    assert doc["faults"] == ["nan:0.2", "lag:0.05"]
    assert doc["sim"]["lag_tau"] == 0.05


def test_cli_refuses_a_bad_fault_with_one_line(capsys, tmp_path) -> None:
    for spec in ("bogus", "nan:2", "dropout:1"):
        code = main(["servo", "--robot", "ur5e", "--duration", "0.05", "--fault", spec, "--out", str(tmp_path / "o")])
        err = capsys.readouterr().err
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert code == 2 and len(lines) == 1 and spec in lines[0] and "Traceback" not in err
        assert not (tmp_path / "o").exists()


# --- each fault, measured -------------------------------------------------------------------

class Frames:
    """A frame sink: every frame delivered and the detection the core was given."""

    def __init__(self) -> None:
        self.frames: list = []
        self.obbs: list = []

    def __call__(self, frame, obb) -> None:
        self.frames.append(frame)
        self.obbs.append(obb)

    @property
    def t(self) -> np.ndarray:
        return np.array([f.t_capture for f in self.frames])


def run(faults: list[str], duration: float = 3.0, robot_name: str = "ur5e", render: bool = False, **kw):
    built = build_run(resolve_config(robot=robot_name, duration=duration, faults=faults, **kw), render=render)
    sink = Frames()
    return built, simulate_built(built, frame_sink=sink), sink


def frame_count(duration: float = 3.0) -> int:
    """Frames of a fault-free 3-s UR5e + D435 run."""
    return len(run([], duration)[2].frames)


def test_nan_gives_that_fraction_of_nan_detections() -> None:
    _, _, sink = run(["nan:0.2"])
    geo = np.array([o.as_array()[:5] for o in sink.obbs])
    nan_rows = np.isnan(geo).any(axis=1)
    assert len(geo) == frame_count() and 0.14 <= nan_rows.mean() <= 0.26
    assert not np.isnan(geo[~nan_rows]).any()


def test_outliers_are_boxes_anywhere() -> None:
    built, _, sink = run(["outlier:0.2"])
    far = np.array([math.hypot(o.cx - f.truth.cx, o.cy - f.truth.cy) > 10 for f, o in zip(sink.frames, sink.obbs)])
    assert 0.14 <= far.mean() <= 0.26
    cam = built.spec.camera
    boxes = [o for o, f in zip(sink.obbs, far) if f]
    assert all(0 <= o.cx <= cam.width and 0 <= o.cy <= cam.height for o in boxes)
    assert np.std([o.cx for o in boxes]) > 0.15 * cam.width            # spread over the image, not near the target


def test_fault_draws_reproduce_from_the_seed() -> None:
    a, b, c = (run(["outlier:0.3", "framedrop:0.3"], seed=s)[1].det_obb for s in (1, 1, 2))
    assert np.array_equal(a, b, equal_nan=True)
    assert a.shape != c.shape or not np.array_equal(a, c, equal_nan=True)


def test_dropout_delivers_no_frame_in_its_window() -> None:
    _, _, sink = run(["dropout:0.5:0.5"], duration=1.5)
    t = sink.t
    assert not np.any((t >= 0.5 - 1e-9) & (t < 1.0 - 1e-9))
    assert np.any((t > 0.4) & (t < 0.5)) and np.any((t >= 1.0 - 1e-9) & (t < 1.1))


def test_framedrop_loses_that_fraction() -> None:
    _, _, sink = run(["framedrop:0.3"])
    assert 0.63 <= len(sink.frames) / frame_count() <= 0.77


def test_jitter_delays_each_frame_by_a_nonnegative_amount() -> None:
    _, res, sink = run(["jitter:10"])
    d = np.array([f.delay for f in sink.frames])
    assert np.all(d >= 0) and 0.007 <= d.std() <= 0.013
    assert np.all(np.diff(res.det_t) > 0)                              # landed in capture order


def test_jitter_keeps_the_landings_in_capture_order() -> None:
    """A frame with a long delay holds back the next ones: none lands before it."""
    from conftest import IntegratingArm, TruthDetector
    from ravs_joint.core import Frame, LoopTiming, run_loop

    built = build_run(resolve_config(robot="ur5e", duration=0.5))
    landings: list[tuple[float, float]] = []
    core = built.core
    on_detection = core.on_detection

    def spy(t_capture, t, q, qd, obb):
        landings.append((t_capture, t))
        on_detection(t_capture, t, q, qd, obb)

    core.on_detection = spy
    truth = built.world.scene.truth_obb(built.robot.camera_pose(built.robot.home_q), built.spec.camera)
    T_D = built.spec.camera.T_D

    class Delayed:
        camera = built.spec.camera

        def __init__(self) -> None:
            self.i = 0

        def next_capture(self):
            return self.i * T_D

        def grab(self):
            f = Frame(self.i * T_D, None, truth, delay=0.2 if self.i == 2 else 0.0)
            self.i += 1
            return f

    run_loop(core, IntegratingArm(built.robot, built.spec.sim.T_R), Delayed(), TruthDetector(), LoopTiming(0.5, 0.01))
    caps, lands = np.array(landings).T
    assert np.all(np.diff(caps) > 0) and np.all(np.diff(lands) >= 0)
    assert lands[list(np.round(caps / T_D)).index(3)] >= 2 * T_D + 0.21 - 1e-9


def test_lost_hides_the_target_for_good() -> None:
    built, _, sink = run(["lost:1"], duration=1.5, render=True, initial="small")
    t = sink.t
    after = [f for f in sink.frames if f.t_capture >= 1.0 - 1e-9]
    assert after and all(f.truth is None for f in after)
    assert all(f.truth is not None for f in sink.frames if f.t_capture < 1.0)
    i = int(np.flatnonzero(t >= 1.0 - 1e-9)[0])
    box = sink.frames[i - 1].truth
    x0, x1 = int(box.cx - box.h / 2), int(box.cx + box.h / 2)
    y0, y1 = int(box.cy - box.h / 2), int(box.cy + box.h / 2)
    patch = lambda k: sink.frames[k].image[y0:y1, x0:x1].astype(float)
    still = np.abs(patch(i - 1) - patch(i - 2)).mean()
    gone = np.abs(patch(i) - patch(i - 1)).mean()
    assert gone > 5 * still + 1.0, (still, gone)


def test_jump_moves_the_truth_and_the_judged_error() -> None:
    built, res, sink = run(["jump:2.5:20"], duration=4.0, initial="small")   # the arm at rest at 2.5 s
    t = sink.t
    i = int(np.flatnonzero(t >= 2.5 - 1e-9)[0])
    before, after = sink.frames[i - 1].truth, sink.frames[i].truth
    # along the home image's x: the camera has turned since (the small set's initial yaw error)
    assert math.hypot(after.cx - before.cx, after.cy - before.cy) == pytest.approx(20.0, abs=0.3)
    k = int(np.flatnonzero(res.t >= 2.5 - 1e-9)[0])
    assert res.err[k - 1, 3] < 1.0 and res.err[k, 3] == pytest.approx(20.0, abs=1.0)
    spec = built.spec
    moved = built.world.faults.timeline.scenes[1].center - built.world.scene.center
    assert np.linalg.norm(moved) == pytest.approx(20.0 * spec.working_distance / spec.camera.fx)
    assert res.err[-1, 3] < 1.0                                       # judged against the new pose, and followed


def test_timeline_index() -> None:
    built = build_run(resolve_config(robot="ur5e", duration=1.0))
    tl = SceneTimeline.of(built.world.scene, None, [Jump(1.0, 5.0), Jump(0.5, 5.0)], built.spec.camera, 0.3, 0.002)
    assert [tl.index(t) for t in (0.0, 0.4999, 0.5, 0.99, 1.0, 9.0)] == [0, 0, 1, 1, 2, 2]


def test_stall_freezes_the_reported_state() -> None:
    arm = robot("ur5e")
    sim = SimulatedRobot(arm, 0.01)
    driver = StalledDriver(sim, [Stall(0.05, 0.03)])
    seen = []
    for _ in range(12):
        seen.append(driver.read_state())
        driver.send_velocity(np.full(arm.nv, 0.1))
    t = np.array([s.t for s in seen])
    q = np.array([s.q for s in seen])
    assert np.allclose(t, np.arange(12) * 0.01)                       # the clock runs on
    assert np.array_equal(q[5], q[4]) and np.array_equal(q[7], q[4])  # t = 0.05, 0.07: stale
    assert not np.array_equal(q[8], q[4]) and np.allclose(q[8], sim.robot.integrate(arm.home_q, np.full(arm.nv, 0.008)))


def test_stall_in_a_run_keeps_the_recorded_truth() -> None:
    _, res, _ = run(["stall:0.5:0.2"], duration=1.5)
    assert np.all(np.abs(np.diff(res.q, axis=0)).max(axis=1)[240:360] > 0)   # the arm moved under the stall


def test_lag_sets_the_tracking() -> None:
    built = build_run(resolve_config(robot="ur5e", duration=1.0, faults=["lag:0.05"]))
    assert built.spec.sim.tracking.lag_tau == 0.05 and built.world.tracking.lag_tau == 0.05


@pytest.mark.parametrize("name", ["ur5e", "lrmate200id7l"])
def test_near_limit_home(name: str) -> None:
    built = build_run(resolve_config(robot=name, duration=0.5, faults=["near-limit"]))
    a, lim = built.robot.home_angles, built.robot.limits
    gap = np.minimum(a - lim.lower, lim.upper - a)
    assert np.rad2deg(gap.min()) == pytest.approx(3.0, abs=1e-6)
    base = robot(name)
    z0, z1 = (base.camera_pose(q).rotation[:, 2] for q in (base.home_q, built.robot.home_q))
    assert np.degrees(np.arccos(min(1.0, z0 @ z1))) < 0.5            # the camera still looks at the table
    assert sigma_min(base, a) >= 0.5 * sigma_min(base, base.home_angles)


@pytest.mark.parametrize("name", ["ur5e", "lrmate200id7l"])
def test_near_singular_home(name: str) -> None:
    built = build_run(resolve_config(robot=name, duration=0.5, faults=["near-singular"]))
    base = robot(name)
    assert sigma_min(base, built.robot.home_angles) < 0.15 * sigma_min(base, base.home_angles)
    assert np.count_nonzero(built.robot.home_angles != base.home_angles) == 1


def test_frame_faults_need_the_simulated_camera() -> None:
    built = build_run(resolve_config(robot="ur5e", duration=0.5, faults=["framedrop:0.1"]))
    sim = SimulatedRobot(built.robot, built.spec.sim.T_R)
    with pytest.raises(ConfigError, match="simulated camera"):
        built.world.faults.attach(sim, object())
    assert isinstance(built.world.faults.attach(sim, _scene_frames(built, sim))[1], FaultyFrames)


def _scene_frames(built, sim):
    from ravs_joint.sim.frames import SceneFrames
    from ravs_joint.sim.robot import CameraOnRobot
    return SceneFrames(built.spec.camera, built.world.scene, CameraOnRobot(sim))


def test_the_benches_inject_faults_into_every_run() -> None:
    from ravs_joint.experiments.bench import load_bench_config, paper_jobs, with_faults
    jobs = with_faults(paper_jobs(load_bench_config("paper"), ["joint"], quick=True), ["nan:0.2", "lag:0.05"])
    assert jobs and all(j.faults == ("nan:0.2", "lag:0.05") for j in jobs)
    cfg = jobs[0].config()
    assert cfg["faults"] == ["nan:0.2", "lag:0.05"]
    assert "faults" not in paper_jobs(load_bench_config("paper"), ["joint"], quick=True)[0].config()   # digests kept
    with pytest.raises(ConfigError, match="--fault 'nan:2'"):
        with_faults(jobs, ["nan:2"])
