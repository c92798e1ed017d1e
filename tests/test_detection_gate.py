"""The detection gate and the detection timeouts (issue 14, point 2): bad boxes never reach the
filter, a camera or detector that falls silent brings the arm to rest within its limits, and a
target lost for good ends the run at rest, the summary saying why.

The closed-loop faults are injected here by small test-only wrappers: a detector that returns
NaN boxes, random boxes or nothing, and a frame source that delivers no frames for a while.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ravs_joint.core import ImageTarget, ServoCore
from ravs_joint.core.gate import DetectionGate, GateParams, TaskView, stateless_reason
from ravs_joint.errors import ConfigError
from ravs_joint.perception.obb import OBB
from ravs_joint.planning import ReplanResult, ServoFrontEnd, ServoParams, Status
from ravs_joint.planning.limits import RATIO_TOLERANCE, limit_ratios
from ravs_joint.planning.status import DOMINANCE, why_not_converged
from ravs_joint.sim import loop as sim_loop
from ravs_joint.sim.frames import SceneFrames
from ravs_joint.sim.metrics import summarize
from ravs_joint.sim.run import build_run, resolve_config
from ravs_joint.sim.spec import RunSpec

#: UR5e + D435 + dsub: the object's long side is about 100 px, the image 640 x 480.
VIEW = TaskView(640.0, 480.0, 100.0, 41 / 17, 300.0)
PARAMS = GateParams()
T_D = 1 / 60
LIMIT = 1.0 + RATIO_TOLERANCE


def box(cx=320.0, cy=240.0, w=100.0, h=100.0 * 17 / 41, angle=0.1) -> OBB:
    return OBB(cx, cy, w, h, angle, 1.0)


# --------------------------------------------------------------------------- the gate alone
def test_the_view_comes_from_the_run():
    """Image size, the object's long side at the working distance, its aspect and the camera's
    fastest image speed come from the run's camera, task and Cartesian limits."""
    spec = RunSpec.from_config(resolve_config(robot="ur5e", initial="large", index=0))
    cam, c = spec.camera, spec.robot.cartesian
    view = TaskView.of(cam, spec.task, spec.working_distance, c)
    assert (view.width, view.height) == (640, 480)
    assert view.long_px == pytest.approx(0.5 * (cam.fx + cam.fy) * 0.041 / 0.25)      # ~100 px
    assert view.aspect == pytest.approx(41 / 17)
    # the farthest corner from the principal point (314, 238) is the bottom right one
    assert view.speed_px == pytest.approx(cam.fx * c.v_max / 0.25 + c.w_max * math.hypot(640 - cam.cx, 480 - cam.cy))
    assert spec.detector.gate == GateParams()      # the packaged defaults are the dataclass's


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_a_normal_track_is_accepted(seed):
    """A box moving as the camera can move it, with detection noise on its centre and size, is
    always accepted; so is one that comes back after a dropout."""
    rng = np.random.default_rng(seed)
    gate = DetectionGate(PARAMS, VIEW)
    c = rng.uniform([100, 100], [540, 380])
    heading = rng.uniform(0, 2 * np.pi)
    for k in range(120):
        t = k * T_D
        if 40 <= k < 40 + rng.integers(0, 60):      # a dropout: nothing seen
            continue
        c = np.clip(c + 0.9 * VIEW.speed_px * T_D * np.array([np.cos(heading), np.sin(heading)]), 60, [580, 420])
        heading += rng.normal(0, 0.3)
        noisy = c + rng.normal(0, 2.0, 2)
        w = 100.0 * (1 + rng.normal(0, 0.03))
        ok, why = gate.check(box(noisy[0], noisy[1], w, w / (41 / 17) * (1 + rng.normal(0, 0.03)), rng.uniform(-1.5, 1.5)), t)
        assert ok, (k, why)


FIELDS = ("cx", "cy", "w", "h", "angle", "score")


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(FIELDS), st.sampled_from([math.nan, math.inf, -math.inf]))
def test_a_box_not_finite_is_rejected(field, value):
    gate = DetectionGate(PARAMS, VIEW)
    values = dict(zip(FIELDS, box().as_array()))
    values[field] = value
    ok, why = gate.check(OBB(**values), 0.0)
    assert not ok and why.startswith("not finite") and field in why
    assert gate.check(box(), T_D)[0], "a rejected box leaves no track behind"


@settings(max_examples=80, deadline=None)
@given(st.floats(-500, 1200), st.floats(-500, 1000))
def test_the_centre_must_be_in_the_image(cx, cy):
    ok, why = DetectionGate(PARAMS, VIEW).check(box(cx, cy), 0.0)
    inside = 0 <= cx <= 640 and 0 <= cy <= 480
    assert ok == inside, why
    assert inside or "outside the 640x480 image" in why


@settings(max_examples=80, deadline=None)
@given(st.floats(0.05, 20.0), st.floats(0.2, 5.0))
def test_size_and_aspect_must_be_the_tasks(scale, stretch):
    """The long side within size_ratio of the object's, long/short within aspect_ratio of its."""
    w = 100.0 * scale
    h = w / (41 / 17) / stretch
    ok, why = DetectionGate(PARAMS, VIEW).check(box(w=w, h=h), 0.0)
    long_, short = max(w, h), min(w, h)
    size_ok = 50.0 <= long_ <= 200.0
    aspect_ok = (41 / 17) / 1.5 <= long_ / short <= (41 / 17) * 1.5
    assert ok == (size_ok and aspect_ok), why
    if not size_ok:
        assert why.startswith("long side") and "expected 100.0 px" in why
    elif not aspect_ok:
        assert why.startswith("aspect")


def test_sides_that_are_not_a_box_are_rejected():
    for w, h in ((100.0, 0.0), (100.0, -3.0), (0.0, 0.0)):
        assert stateless_reason(box(w=w, h=h), VIEW, PARAMS).startswith("sides")


@settings(max_examples=80, deadline=None)
@given(st.floats(0.0, 400.0), st.floats(0, 2 * np.pi), st.integers(1, 10))
def test_a_jump_beyond_the_cameras_reach_is_rejected(distance, direction, frames):
    """After a track of boxes at one place, a box ``distance`` px away ``frames`` frames later is
    accepted exactly when the camera could have moved it so far (plus the margin)."""
    gate = DetectionGate(PARAMS, VIEW)
    for k in range(5):
        assert gate.check(box(), k * T_D)[0]
    t = (4 + frames) * T_D
    reach = VIEW.speed_px * frames * T_D + PARAMS.jump_margin_px
    ok, why = gate.check(box(320 + distance * np.cos(direction), 240 + distance * np.sin(direction)), t)
    if abs(distance - reach) > 1e-6 and 0 <= 320 + distance * np.cos(direction) <= 640 \
            and 0 <= 240 + distance * np.sin(direction) <= 480:
        assert ok == (distance < reach), why
        assert ok or why.startswith("centre moved")


def test_a_box_of_another_size_than_the_tracks_is_rejected():
    gate = DetectionGate(PARAMS, VIEW)
    for k in range(10):
        assert gate.check(box(w=70.0, h=70.0 / (41 / 17)), k * T_D)[0]
    ok, why = gate.check(box(w=140.0, h=140.0 / (41 / 17)), 10 * T_D)     # plausible for the task, not for the track
    assert not ok and "the track's 70.0 px" in why
    assert gate.check(box(w=75.0, h=75.0 / (41 / 17)), 11 * T_D)[0]


def test_a_stale_track_is_re_acquired_by_two_boxes_that_agree():
    """After a jump the track goes stale; then one outlier is not enough, two boxes in a row at
    one place are (the second is accepted)."""
    gate = DetectionGate(PARAMS, VIEW)
    for k in range(5):
        assert gate.check(box(), k * T_D)[0]
    k = 5
    while (k - 4) * T_D <= PARAMS.timeout:       # the object jumped 200 px: rejected while the track is fresh
        ok, why = gate.check(box(cx=520.0), k * T_D)
        assert not ok and why.startswith("centre moved"), why
        k += 1
    ok, why = gate.check(box(cx=100.0, cy=100.0), k * T_D)      # an outlier: does not agree with the last box seen
    assert not ok and why.startswith("re-acquiring"), why
    ok, why = gate.check(box(cx=520.0), (k + 1) * T_D)             # disagrees with the outlier
    assert not ok, why
    assert gate.check(box(cx=521.0), (k + 2) * T_D)[0]             # two in a row at one place
    assert gate.check(box(cx=522.0), (k + 3) * T_D)[0]             # a fresh track again


@pytest.mark.parametrize("cfg, key", [({"lost_after": 0.1, "timeout": 0.25}, "lost_after"), ({"size_ratio": 0.5}, "size_ratio"),
                                      ({"timeout": 0}, "timeout"), ({"track_window": 0}, "track_window"),
                                      ({"nonsense": 1}, "unknown key")])
def test_bad_gate_settings_are_one_line_errors(cfg, key):
    with pytest.raises(ConfigError, match=key):
        GateParams.from_config(cfg)
    with pytest.raises(ConfigError, match="detector.gate"):
        RunSpec.from_config(resolve_config(robot="ur5e", overrides=[f"detector.gate.{k}={v}" for k, v in cfg.items()]
                                           if "nonsense" not in cfg else ["detector.gate=" + repr(cfg)]))


def test_dominance_puts_the_want_of_a_target_first():
    assert DOMINANCE[:2] == (Status.TARGET_LOST, Status.DETECTION_TIMEOUT)
    assert DOMINANCE.index(Status.DETECTION_REJECTED) < DOMINANCE.index(Status.DETECTION_LOST)
    assert set(DOMINANCE) == set(Status) - {Status.OK}


# --------------------------------------------------------------------------- the core's clock
class RecordingPlanner:
    """A planner that records its re-plans and commands a constant 0.1 rad/s until told to stop."""

    name = "recording"

    def __init__(self) -> None:
        self.inputs = []
        self.moving = False

    def start(self, q):
        self.moving = False

    def replan(self, inp):
        self.inputs.append(inp)
        self.moving = not inp.stop
        return ReplanResult()

    def command(self, t, q):
        return np.full(2, 0.1 if self.moving else 0.0)


def core_with(planner, params: GateParams = PARAMS) -> ServoCore:
    front = ServoFrontEnd(ServoParams(U_r=30.0, U_phi=0.17))
    return ServoCore(planner, front, ImageTarget((320.0, 240.0)), gate=DetectionGate(params, VIEW))


def test_the_core_times_out_without_frames_and_resumes():
    """With no call to on_detection at all (the camera stopped), command() brakes once with a stop
    re-plan after the timeout, declares the target lost after lost_after, and the next accepted
    detection resumes; a rejected one does not."""
    planner = RecordingPlanner()
    core = core_with(planner)
    q = qd = np.zeros(2)
    core.start(q)
    core.command(0.0, q, qd)
    core.on_detection(0.0, 0.01, q, qd, box(cx=330.0))
    assert planner.moving and core.waiting is None
    for t in np.arange(0.012, 0.26, 0.002):
        core.command(t, q, qd)
    assert core.waiting is None and len(planner.inputs) == 1
    core.command(0.262, q, qd)
    assert core.waiting is Status.DETECTION_TIMEOUT and planner.inputs[-1].stop and not planner.moving
    assert not np.any(planner.inputs[-1].r_nf) and planner.inputs[-1].phi_nf == 0.0
    # while waiting: a missing or a rejected detection changes nothing, no re-plan
    core.on_detection(0.3, 0.31, q, qd, None)
    core.on_detection(0.32, 0.33, q, qd, box(cx=math.nan))
    assert len(planner.inputs) == 2 and core.status is Status.DETECTION_TIMEOUT
    for t in np.arange(0.264, 2.0, 0.002):
        core.command(t, q, qd)
    assert core.waiting is Status.DETECTION_TIMEOUT
    core.command(2.012, q, qd)
    assert core.waiting is Status.TARGET_LOST and core.status is Status.TARGET_LOST
    assert np.all(core.command(2.014, q, qd) == 0.0)
    core.on_detection(2.1, 2.11, q, qd, box(cx=331.0))
    assert core.waiting is None and planner.moving and not planner.inputs[-1].stop
    names = [(e["status"], e["event"]) for e in core.events.events]
    assert names.index(("DETECTION_TIMEOUT", "start")) < names.index(("TARGET_LOST", "start")) < names.index(("TARGET_LOST", "end"))
    assert ("DETECTION_REJECTED", "start") in names
    assert [d for _, d in core.detections][-2] is None, "a rejected box is recorded as missing"


# --------------------------------------------------------------------------- closed loop
class Faulty:
    """A detector wrapper: NaN boxes with probability ``nan``, random boxes anywhere in the image
    with probability ``outlier``, nothing at capture times in ``[off, on)``."""

    def __init__(self, inner, nan: float = 0.0, outlier: float = 0.0, off: float = np.inf, on: float = np.inf,
                 seed: int = 1) -> None:
        self.inner, self.nan, self.outlier, self.off, self.on = inner, nan, outlier, off, on
        self.needs_image = inner.needs_image
        self.rng = np.random.default_rng(seed)
        self.injected = 0

    def reset(self) -> None:
        self.inner.reset()

    def detect_frame(self, frame):
        obb = self.inner.detect_frame(frame)
        u = self.rng.random()
        if self.off <= frame.t_capture < self.on:
            return None
        if obb is None:
            return None
        if u < self.nan:
            self.injected += 1
            return OBB(math.nan, obb.cy, obb.w, math.nan, obb.angle, obb.score)
        if u < self.nan + self.outlier:
            self.injected += 1
            w = self.rng.uniform(5, 300)
            return OBB.make(self.rng.uniform(0, 640), self.rng.uniform(0, 480), w, w * self.rng.uniform(0.2, 1.0),
                            self.rng.uniform(-np.pi, np.pi))
        return obb


def run(planner: str, duration: float, detector=None, source_gap: tuple[float, float] | None = None, monkeypatch=None):
    built = build_run(resolve_config(robot="ur5e", planner=planner, detector="oracle", initial="large", index=0,
                                     duration=duration))
    if source_gap is not None:
        off, on = source_gap

        class Stutter(SceneFrames):
            """The scene's frames, but none delivered at capture times in [off, on) (grab gives None)."""

            def grab(self):
                if off <= self.next_capture() < on:
                    self._index += 1
                    return None
                return super().grab()

        monkeypatch.setattr(sim_loop, "SceneFrames", Stutter)
    det = built.detector if detector is None else detector(built.detector)
    res = sim_loop.simulate(built.world, built.core, det, built.timing)
    return built, res, summarize(built, res)


def ratios(built, res):
    lim = built.robot.limits
    return limit_ratios(res.qd_cmd, built.spec.sim.T_R, lim.velocity, lim.acceleration, lim.jerk, res.q, lim.lower, lim.upper)


@pytest.mark.parametrize("planner", ["joint", "joint-position"])
def test_nan_and_outlier_boxes_are_rejected_and_the_run_converges(planner):
    """20 % NaN boxes and 20 % random boxes: all NaN ones and nearly all random ones rejected
    (DETECTION_REJECTED), the run converges with the usual final errors, within every limit."""
    faulty = {}

    def wrap(inner):
        faulty["d"] = Faulty(inner, nan=0.2, outlier=0.2)
        return faulty["d"]

    built, res, s = run(planner, 4.0, wrap)
    assert s["converged"], s["why_not_converged"]
    fe = s["final_error"]
    assert math.hypot(fe["dx_mm"], fe["dy_mm"]) < 0.2 and abs(fe["dphi_deg"]) < 0.2, fe
    r = ratios(built, res)
    assert r.velocity <= LIMIT and r.acceleration <= LIMIT and r.jerk <= LIMIT and r.position_ok, r
    rejected = s["event_counts"]["DETECTION_REJECTED"]
    assert 0.9 * faulty["d"].injected <= rejected <= faulty["d"].injected, (rejected, faulty["d"].injected)
    assert "DETECTION_TIMEOUT" not in s["event_counts"]
    used = res.det_obb[np.isfinite(res.det_obb[:, 0])]
    assert np.all(np.isfinite(used)), "no NaN box reached the filter"


def rest_checks(built, res, t_off: float, t_on: float):
    """During the silence: the arm brakes once the timeout has passed and is at rest (every command
    exactly zero) before the detections come back; every ratio within its limit over the run."""
    timeout = built.spec.detector.gate.timeout
    r = ratios(built, res)
    assert r.velocity <= LIMIT and r.acceleration <= LIMIT and r.jerk <= LIMIT and r.position_ok, r
    before = (res.t > t_off) & (res.t < t_off + timeout)
    assert np.any(res.qd_cmd[before] != 0), "the arm was moving when the detections stopped"
    still = np.flatnonzero(~np.any(res.qd_cmd != 0, axis=1) & (res.t > t_off))
    t_rest = float(res.t[still[0]])
    assert t_rest < t_on, "at rest before the detections come back"
    gap = (res.t >= t_rest) & (res.t < t_on)
    assert np.all(res.qd_cmd[gap] == 0.0), "at rest it stays at rest"
    return t_rest


@pytest.mark.parametrize("planner", ["joint", "joint-position"])
def test_a_detector_that_falls_silent_brings_the_arm_to_rest_and_it_resumes(planner):
    t_off, t_on = 0.4, 1.6
    built, res, s = run(planner, 5.0, lambda inner: Faulty(inner, off=t_off, on=t_on))
    t_rest = rest_checks(built, res, t_off, t_on)
    assert t_rest < t_off + 0.6
    starts = [e["t"] for e in s["events"] if e["status"] == "DETECTION_TIMEOUT" and e["event"] == "start"]
    ends = [e["t"] for e in s["events"] if e["status"] == "DETECTION_TIMEOUT" and e["event"] == "end"]
    last_landing = res.det_t[res.det_t < t_off][-1] + built.spec.detector.latency
    assert len(starts) == 1 and last_landing + 0.25 < starts[0] <= last_landing + 0.25 + 2 * built.spec.sim.T_R
    assert t_on < ends[0] < t_on + 0.05
    assert np.any(res.qd_cmd[res.t > t_on] != 0), "resumed"
    assert s["converged"], s["why_not_converged"]


@pytest.mark.parametrize("planner", ["joint", "joint-position"])
def test_a_camera_that_stops_delivering_frames_brings_the_arm_to_rest(planner, monkeypatch):
    """No frame at all (on_detection is not called): the core's clock in command() still brakes."""
    t_off, t_on = 0.4, 1.6
    built, res, s = run(planner, 5.0, source_gap=(t_off, t_on), monkeypatch=monkeypatch)
    gap_frames = res.det_t[(res.det_t >= t_off) & (res.det_t < t_on)]
    assert gap_frames.size == 0, "no detection was handled in the gap"
    rest_checks(built, res, t_off, t_on)
    assert any(e["status"] == "DETECTION_TIMEOUT" for e in s["events"])
    assert s["converged"], s["why_not_converged"]


@pytest.mark.parametrize("planner", ["joint", "joint-position", "cartesian", "ibvs"])
def test_a_target_lost_for_good_ends_at_rest_and_the_summary_says_so(planner):
    t_off = 0.4
    built, res, s = run(planner, t_off + 2.6, lambda inner: Faulty(inner, off=t_off))
    assert np.all(res.qd_cmd[-1] == 0.0), res.qd_cmd[-1]
    if planner in ("joint", "joint-position"):
        r = ratios(built, res)
        assert r.velocity <= LIMIT and r.acceleration <= LIMIT and r.jerk <= LIMIT and r.position_ok, r
    lost = [e for e in s["events"] if e["status"] == "TARGET_LOST"]
    last_landing = res.det_t[res.det_t < t_off][-1] + built.spec.detector.latency
    assert lost and lost[0]["event"] == "start" and last_landing + 2.0 < lost[0]["t"] <= last_landing + 2.0 + 2 * built.spec.sim.T_R
    assert not s["converged"] and s["motion"]["moved"]
    why = s["why_not_converged"]
    assert why.startswith(f"stopped at {s['motion']['t_stopped']:.2f} s: TARGET_LOST"), why
    assert "no accepted detection for 2 s" in why
    # from run.json's events alone (what the CLI passes) the line names it too
    assert "TARGET_LOST" in why_not_converged(s["event_counts"], s["events"], built.spec.sim.duration, s["t_bound"])


def test_a_run_that_never_moved_says_so():
    """No detection at all: the arm never moves; the summary says so and why."""
    built, res, s = run("joint", 2.5, lambda inner: Faulty(inner, off=0.0))
    assert not np.any(res.qd_cmd) and s["motion"] == {"moved": False, "t_stopped": None}
    assert s["why_not_converged"].startswith("never moved: TARGET_LOST"), s["why_not_converged"]
