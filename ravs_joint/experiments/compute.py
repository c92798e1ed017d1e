"""``bench compute``: what the servo costs in compute time on this machine.

* **Planning cost per detection** (µs): the wall time of a planner's ``replan(ReplanInput)``,
  planner construction excluded, over a realistic sequence of detections: the ReplanInputs of a
  real closed-loop run of that planner on that robot (D435, dsub, the oracle, the first large
  initial error, 20 s: the approach, then the hold) are recorded, then replayed into a fresh
  planner started where the run started, so the planner
  goes through the states it went through in the run. Each replay is repeated and every
  detection keeps its fastest time (the machine's other work only ever adds to it); the median
  over the detections is reported. The ``command`` calls of one detection period (the ticks until
  the next re-plan) are timed the same way and reported beside it (``detail``). Planners ``joint``
  and ``joint-position`` on a 6-DoF (UR5e), a 7-DoF (Panda) and a 12-DoF chain (the test arm
  ``tests/data/arm12``), ``cartesian`` on the UR5e.
* **Detectors** (ms, torch on one thread): the median time of ``oracle``, ``classical`` and
  ``cnn`` (tracking, as the servo runs it: the previous frame's detection first) on rendered
  clutter frames of the dsub task at 640×480 (D435) and 2048×1536 (acA2040).
* **Renderer** (ms): the median time to render a D435 frame of the dsub clutter scene with the
  camera moving (motion blur on), OpenCV on one thread.
* **Real-time factor** of a whole run: simulated seconds / wall seconds of a servo run (build and
  summary included) for 20 s of UR5e + D435, dsub, joint planner, the oracle
  (``closed_loop_rtf_oracle``) and ``cnn`` in clutter (``closed_loop_rtf``); torch and OpenCV on
  one thread, as ``bench`` runs. The arm rests for most of the run (it converges in about 1.5 s)
  and the renderer draws a still camera's view once (:attr:`.Renderer.keep_last`): ``detail``
  gives the cnn's figure with every frame drawn anew (``closed_loop_rtf_redrawn``) beside it.

``--quick`` measures the same keys with few samples and 2-s runs (a smoke test, not a figure).

    python -m ravs_joint.experiments.compute [--json FILE] [--quick]
"""

from __future__ import annotations

import argparse
import gc
import json
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..core import Frame
from ..planning import ReplanInput, ReplanResult
from ..sim.datasets import load_cameras, load_task, random_scene, random_view
from ..sim.metrics import summarize
from ..sim.run import build_run, resolve_config, simulate_built
from .robots import urdf_robot_args

#: The test robots given only by URDF files (``{stem}.urdf``, ``_limits.yaml``, ``.txt``).
TEST_DATA = Path(__file__).resolve().parents[2] / "tests" / "data"
#: Chains whose planning cost is measured: DoF -> robot arguments of ``resolve_config``.
CHAINS: dict[str, Callable[[], dict[str, Any]]] = {
    "6": lambda: {"robot": "ur5e"},
    "7": lambda: {"robot": "panda"},
    "12": lambda: urdf_robot_args(TEST_DATA, "arm12"),
}
TASK, CAMERAS = "dsub", {"d435": "640x480", "aca2040": "2048x1536"}
DETECTOR_KINDS = ("oracle", "classical", "cnn")
KEYS = ("joint_segment_us", "joint_position_segment_us", "cartesian_segment_us", "detector_ms", "render_ms",
        "closed_loop_rtf", "closed_loop_rtf_oracle")


@dataclass(frozen=True)
class Budget:
    """How much to measure.

    Attributes:
        record_s: simulated seconds of the run whose detections are replayed.
        repeats: replays of the sequence (each detection keeps its fastest).
        frames: frames per detector and camera (and renders).
        rtf_s: simulated seconds of the real-time-factor runs.
    """

    record_s: float = 20.0
    repeats: int = 5
    frames: int = 60
    rtf_s: float = 20.0


FULL, QUICK = Budget(), Budget(record_s=2.0, repeats=1, frames=3, rtf_s=2.0)


# ---------------------------------------------------------------------------- planning cost
@dataclass
class Recording:
    """What the servo core asked of its planner in one run.

    Attributes:
        q0: the configuration it was started at (nq,).
        inputs: every ReplanInput, in order (arrays copied).
        ticks: per re-plan, the ``(t, q)`` of the ``command`` calls until the next one.
    """

    q0: np.ndarray | None = None
    inputs: list[ReplanInput] = field(default_factory=list)
    ticks: list[list[tuple[float, np.ndarray]]] = field(default_factory=list)


class RecordingPlanner:
    """A planner that records what it is asked and passes it on (``name`` is the wrapped one's)."""

    def __init__(self, planner: Any, recording: Recording) -> None:
        self.planner, self.recording, self.name = planner, recording, planner.name

    def start(self, q: np.ndarray) -> None:
        self.recording.q0 = np.array(q, dtype=float)
        self.planner.start(q)

    def replan(self, inp: ReplanInput) -> ReplanResult:
        copy = None if inp.q_capture is None else np.array(inp.q_capture)
        self.recording.inputs.append(replace(inp, q=np.array(inp.q), qd=np.array(inp.qd), r_nf=np.array(inp.r_nf),
                                             q_capture=copy))
        self.recording.ticks.append([])
        return self.planner.replan(inp)

    def command(self, t: float, q: np.ndarray) -> np.ndarray:
        if self.recording.ticks:
            self.recording.ticks[-1].append((t, np.array(q)))
        return self.planner.command(t, q)


def record(cfg: Mapping[str, Any]) -> Recording:
    """Run ``cfg`` in the simulated world and record its planner's inputs."""
    built = build_run(cfg)
    rec = Recording()
    built.core.planner = RecordingPlanner(built.core.planner, rec)
    simulate_built(built)
    return rec


def replay_cost(cfg: Mapping[str, Any], rec: Recording, repeats: int) -> dict[str, float]:
    """Per-detection cost (µs) of replaying ``rec`` into fresh planners of ``cfg``: each detection's
    fastest of ``repeats`` replays; the median, 90th percentile and mean over the detections of
    ``replan`` and of the ``command`` calls of its period."""
    n = len(rec.inputs)
    replan, command = np.full((repeats, n), np.inf), np.full((repeats, n), np.inf)
    clock = time.perf_counter
    for r in range(repeats):
        planner = build_run(cfg).core.planner           # construction is not timed
        planner.start(rec.q0)
        was = gc.isenabled()
        gc.disable()
        try:
            for i, (inp, ticks) in enumerate(zip(rec.inputs, rec.ticks)):
                t0 = clock()
                planner.replan(inp)
                t1 = clock()
                for t, q in ticks:
                    planner.command(t, q)
                replan[r, i], command[r, i] = t1 - t0, clock() - t1
        finally:
            if was:
                gc.enable()
    best_r, best_c = replan.min(axis=0) * 1e6, command.min(axis=0) * 1e6
    return {"median": float(np.median(best_r)), "p90": float(np.percentile(best_r, 90)), "mean": float(best_r.mean()),
            "command_median": float(np.median(best_c)), "detections": n}


def planning_cost(planner: str, robot: Mapping[str, Any], budget: Budget) -> dict[str, float]:
    """:func:`replay_cost` of ``planner`` on ``robot`` over a recorded oracle run."""
    cfg = resolve_config(**robot, camera="d435", task=TASK, planner=planner, detector="oracle", initial="large",
                         index=0, duration=budget.record_s)
    return replay_cost(cfg, record(cfg), budget.repeats)


# ---------------------------------------------------------------------------- detectors, renderer
def detector_frames(camera: str, n: int, seed: int = 99) -> list[tuple[np.ndarray, Any]]:
    """``n`` rendered clutter frames of the task (the large initial set's poses) and their true boxes."""
    tv, cam = load_task(TASK), load_cameras([camera])[0]
    rng = np.random.default_rng(seed)
    out: list[tuple[np.ndarray, Any]] = []
    while len(out) < n:
        r, Z = random_scene(tv, cam, rng, "clutter", "large", 0.1)
        v = random_view(r, cam, Z, rng, move=False)
        if v is not None:
            out.append((r.render(cam, v.pose, v.twist, rng), v.truth))
    return out


def detector_ms(kind: str, frames: Sequence[tuple[np.ndarray, Any]], samples: int) -> float:
    """Median ms of one detection by the detector ``kind`` with the run's default settings (the
    cnn tracking: each timed frame follows a detection of the same frame)."""
    from ..config import load_named
    from ..perception import load_detector
    settings = dict(load_named("planner", "default")["detector"].get(kind) or {})
    det = load_detector(kind, task=TASK, **settings)
    track = kind == "cnn" and settings.get("track", True)
    det.detect_frame(Frame(0.0, *frames[0]))            # warm-up (tracing, allocations)
    ts = []
    for k in range(samples):
        frame = Frame(k * 0.01, *frames[k % len(frames)])
        det.reset()
        if track:
            det.detect_frame(frame)
        t0 = time.perf_counter()
        det.detect_frame(frame)
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts) * 1e3)


def render_ms(camera: str, scene: str, samples: int, seed: int = 7) -> float:
    """Median ms to render one frame of ``scene`` with the camera moving (blur on), as in a servo run."""
    tv, cam = load_task(TASK), load_cameras([camera])[0]
    rng = np.random.default_rng(seed)
    ts: list[float] = []
    while len(ts) < samples:
        r, Z = random_scene(tv, cam, rng, scene, "large", 0.1)
        v = random_view(r, cam, Z, rng, move=False)
        if v is None:
            continue
        r.render(cam, v.pose)                           # the scene's first frame builds its layers
        for k in range(max(1, samples // 4)):
            twist = np.array([0.02, -0.01, 0, 0, 0, 0.05]) * (k % 3)
            t0 = time.perf_counter()
            r.render(cam, v.pose, twist)
            ts.append(time.perf_counter() - t0)
    return float(np.median(ts) * 1e3)


# ---------------------------------------------------------------------------- closed loop
def real_time_factor(duration: float, detector: str, scene: str, redraw: bool = False) -> float:
    """Simulated seconds / wall seconds of a servo run (build and summary included) of UR5e + D435,
    dsub, the joint planner, the first large initial error. ``redraw``: the renderer draws every
    frame anew, also while the arm stands still (:attr:`.Renderer.keep_last` off)."""
    cfg = resolve_config(robot="ur5e", camera="d435", task=TASK, scene=scene, planner="joint", detector=detector,
                         initial="large", index=0, duration=duration)
    t0 = time.perf_counter()
    built = build_run(cfg)
    if redraw and built.world.renderer is not None:
        built.world.renderer.keep_last = False
    summarize(built, simulate_built(built))
    return duration / (time.perf_counter() - t0)


# ---------------------------------------------------------------------------- all of it
def measure(budget: Budget = FULL, log: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Every figure of ``bench compute`` (the module's docstring): the keys of :data:`KEYS` and
    ``detail`` (the spread and the command cost of every planning figure, the renderer per camera
    and scene, the cnn cold start, what was measured)."""
    import cv2
    import torch
    torch.set_num_threads(1)
    cv2.setNumThreads(1)
    say = log or (lambda s: None)
    out: dict[str, Any] = {}
    detail: dict[str, Any] = {"budget": budget.__dict__, "chains": {d: _label(f()) for d, f in CHAINS.items()}}
    for key, planner, chains in (("joint_segment_us", "joint", CHAINS), ("joint_position_segment_us", "joint-position", CHAINS),
                                 ("cartesian_segment_us", "cartesian", {"6": CHAINS["6"]})):
        costs = {dof: planning_cost(planner, robot(), budget) for dof, robot in chains.items()}
        for dof, c in costs.items():
            say(f"{planner:15} {dof:>2} DoF  replan median {c['median']:8.1f} us  p90 {c['p90']:8.1f}  "
                f"command per detection {c['command_median']:7.1f} us  ({c['detections']} detections)")
        out[key] = costs["6"]["median"] if key == "cartesian_segment_us" else {d: c["median"] for d, c in costs.items()}
        detail[key] = costs
    out["detector_ms"], cold = {}, {}
    for camera in CAMERAS:
        frames = detector_frames(camera, min(budget.frames, 20))
        for kind in DETECTOR_KINDS:
            ms = detector_ms(kind, frames, budget.frames)
            out["detector_ms"].setdefault(kind, {})[camera] = ms
            say(f"detector {kind:9} {camera:8} {CAMERAS[camera]:>9}  {ms:8.2f} ms")
        cold[camera] = _cold_cnn_ms(frames, budget.frames)
    detail["cnn_cold_ms"] = cold
    renders = {f"{camera}/{scene}": render_ms(camera, scene, budget.frames) for camera in CAMERAS for scene in ("normal", "clutter")}
    out["render_ms"] = renders["d435/clutter"]
    detail["render_ms"] = renders
    say("render " + "  ".join(f"{k} {v:.2f} ms" for k, v in renders.items()))
    out["closed_loop_rtf_oracle"] = real_time_factor(budget.rtf_s, "oracle", "normal")
    out["closed_loop_rtf"] = real_time_factor(budget.rtf_s, "cnn", "clutter")
    detail["closed_loop_rtf_redrawn"] = real_time_factor(budget.rtf_s, "cnn", "clutter", redraw=True)
    say(f"real-time factor of a {budget.rtf_s:g}-s run: oracle {out['closed_loop_rtf_oracle']:.1f}, "
        f"cnn in clutter {out['closed_loop_rtf']:.2f} ({detail['closed_loop_rtf_redrawn']:.2f} with every frame drawn anew)")
    return {**{k: out[k] for k in KEYS}, "detail": detail}


def _label(robot: Mapping[str, Any]) -> str:
    return robot.get("robot") or Path(robot["urdf"]).stem


def _cold_cnn_ms(frames: Sequence[tuple[np.ndarray, Any]], samples: int) -> float:
    """Median ms of a cnn detection without a previous one (a first frame, a lost target)."""
    from ..perception import load_detector
    det = load_detector("cnn", task=TASK, track=False)
    det.detect_frame(Frame(0.0, *frames[0]))
    ts = []
    for k in range(samples):
        det.reset()
        t0 = time.perf_counter()
        det.detect_frame(Frame(k * 0.01, *frames[k % len(frames)]))
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts) * 1e3)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m ravs_joint.experiments.compute [--json FILE] [--quick]``: print the figures,
    write them to ``FILE`` as JSON. Returns the exit code (0)."""
    p = argparse.ArgumentParser(prog="ravs-joint bench compute", description=__doc__.split("\n\n")[0])
    p.add_argument("--json", type=Path, default=None, metavar="FILE", help="write the figures to FILE (JSON)")
    p.add_argument("--quick", action="store_true", help="few samples and 2-s runs (a smoke test)")
    a = p.parse_args(argv)
    res = measure(QUICK if a.quick else FULL, log=print)
    if a.json is not None:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps(res, indent=2) + "\n")
        print(f"wrote {a.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
