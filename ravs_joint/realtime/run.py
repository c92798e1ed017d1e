"""``ravs-joint run``: one servo run in real time, end to end, writing what ``servo`` writes.

The configuration is resolved and checked as ``servo``'s (:mod:`ravs_joint.sim.resolve`,
:mod:`ravs_joint.sim.spec`) with two more sections, ``realtime`` (the driver and camera source
chosen) and ``watchdog`` (:class:`~ravs_joint.core.watchdog.WatchdogParams`); the parts are built
by :func:`ravs_joint.sim.build.build`, the driver and the source by their factories
(:mod:`.registry`), and the loop is :func:`.loop.run_realtime`. The files are ``servo``'s,
written by the same writer (:func:`ravs_joint.sim.outputs.write_outputs`) from the same records:
run.json with every ``servo`` key, its ``ended`` one of ``completed``, ``interrupted``,
``watchdog`` (then ``watchdog_trip`` says why: status, code, detail, when) or ``error``, and beside
them ``realtime_loop``: the driver, the source, the loop's measured timing
(:func:`.loop.timing_stats`), the final stop, the frames and the scheduling; trajectory.npz one row per tick, the final stop included.

The ground truth (``err`` and the judgement of run.json) is the simulated world's: the scene placed
from the robot's home, seen from the simulated robot (``--driver sim``). With a replayed
recording it is the truth of the scene the recording was made of only if it was made with the
same configuration.
"""

from __future__ import annotations

from contextlib import nullcontext
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Mapping, Sequence

import numpy as np
import pinocchio as pin

from ..config import apply_overrides, check_keys, integer
from ..core.protocols import Frame
from ..core.watchdog import Watchdog, WatchdogParams
from ..errors import ConfigError, RavsError
from ..interrupt import stop_on_signals
from ..outdir import output_folder
from ..robot import RobotModel
from ..sim.build import Built, build
from ..sim.loop import LoopResult, TickRecorder, loop_result
from ..sim.metrics import summarize
from ..sim.outputs import RUN_FILES, Ending, write_outputs
from ..sim.resolve import resolve_config
from ..sim.spec import RunSpec
from .clock import Clock, WallClock, thread_priority
from .frames import FrameThread
from .loop import RealtimeRecord, run_realtime, timing_stats
from .registry import DRIVERS, SOURCES, Choice, factory_of, parse_choice

#: The control thread's ``SCHED_FIFO`` priority by default (``realtime.priority``; 0: normal
#: scheduling). Refused by the system (no privilege), the run goes on under normal scheduling and
#: run.json's ``realtime.scheduling`` says so.
DEFAULT_PRIORITY = 10

#: The sections ``run`` adds to a ``servo`` configuration (``--set watchdog.frame_timeout=0.5``).
SECTIONS = ("realtime", "watchdog")


def resolve_run_config(driver: str = "sim", camera_source: str = "render", overrides: Sequence[str] = (),
                       **kwargs: Any) -> dict[str, Any]:
    """``servo``'s resolved configuration (``kwargs``: :func:`~ravs_joint.sim.resolve.resolve_config`'s)
    with ``realtime: {driver, camera_source, priority}`` (``priority``: 0 normal scheduling, 1-99
    the control thread under ``SCHED_FIFO`` at that priority, :func:`.clock.thread_priority`) and
    ``watchdog`` (its defaults); ``--set`` reaches all of them.

    Raises:
        ConfigError: any bad input, a driver or source unknown or not available in this build.
    """
    ours = [o for o in overrides if o.split("=", 1)[0].strip().split(".")[0] in SECTIONS]
    cfg = resolve_config(overrides=[o for o in overrides if o not in ours], **kwargs)
    cfg["realtime"] = {"driver": str(driver), "camera_source": str(camera_source), "priority": DEFAULT_PRIORITY}
    cfg["watchdog"] = WatchdogParams().as_config()
    cfg = apply_overrides(cfg, ours)
    check_choices(cfg)
    return cfg


def check_choices(cfg: Mapping[str, Any]) -> tuple[Choice, Choice, WatchdogParams]:
    """The driver, the source (their factories importable) and the watchdog of ``cfg``."""
    rt = cfg["realtime"]
    check_keys(rt, {"driver", "camera_source", "priority"}, "realtime")
    d = parse_choice(rt["driver"], DRIVERS, "--driver")
    s = parse_choice(rt["camera_source"], SOURCES, "--camera-source")
    factory_of(d, DRIVERS, "--driver")
    factory_of(s, SOURCES, "--camera-source")
    integer(rt.get("priority", 0), "realtime.priority", minimum=0, maximum=99)
    return d, s, WatchdogParams.from_config(cfg["watchdog"])


def run_command(cfg: Mapping[str, Any], out: Path | None = None, robot: RobotModel | None = None,
                clock: Clock | None = None, feed_type: type = FrameThread,
                interruptible: bool = False) -> tuple[dict[str, Any], LoopResult, RealtimeRecord]:
    """Build the run, drive it in real time, judge it, write ``out/run.json`` and
    ``out/trajectory.npz`` (the folder as ``servo`` treats it: :mod:`ravs_joint.outdir`).

    Args:
        clock: the run's clock (default the wall clock; a test gives a manual one).
        feed_type: :class:`~.frames.FrameThread` (default), or :class:`~.frames.InlineFeed` with a
            manual clock.
        interruptible: SIGINT and SIGTERM bring the arm to rest and end the run (``ended:
            interrupted``).
    """
    d, s, wd = check_choices(cfg)
    built = build(RunSpec.from_config(cfg), robot)
    clock = clock or WallClock()
    warm_up(built)     # before a driver connects or a camera streams: nothing waits on it
    driver = factory_of(d, DRIVERS, "--driver")(d.arg, built=built, clock=clock)
    source = None
    try:     # a refusal before the loop (or any way out of it) stops the driver (a UR's script) and closes the camera
        if abs(driver.T_R - built.spec.sim.T_R) > 1e-12:
            raise ConfigError(f"--driver {d.text}: its period {driver.T_R:g} s is not the run's sim.T_R "
                              f"{built.spec.sim.T_R:g} s (give --set sim.T_R={driver.T_R:g})")
        source = factory_of(s, SOURCES, "--camera-source")(s.arg, built=built, clock=clock, driver=driver)
        with nullcontext() if out is None else output_folder(out, replaces=RUN_FILES):
            with stop_on_signals() if interruptible else nullcontext(None) as stop:
                return _run_and_write(built, driver, source, feed_type(source, built.detector, clock), wd, clock,
                                      None if out is None else Path(out), stop)
    except BaseException:      # the loop stopped them already; both may be stopped twice
        _close(source)
        driver.stop()
        raise


class MeasuredTicks(TickRecorder):
    """The ticks of a driver that is not the simulator (a real arm): the joints it measured at each
    tick stand for the configuration (the simulated one is not there), and for the joint values
    when each joint has one coordinate (a UR's ``getActualQ`` is not wrapped); otherwise the
    values from the home (:func:`pinocchio.difference`)."""

    def __init__(self, robot: RobotModel) -> None:
        super().__init__(SimpleNamespace(robot=robot))
        self.robot = robot

    def tick(self, state: Any, qd: np.ndarray) -> None:
        r = self.robot
        q = np.array(state.q, dtype=float)
        angles = q if r.nq == r.nv else r.home_angles + pin.difference(r.model, r.home_q, q)
        self._seen.append((q, qd, angles))


def _close(source: Any) -> None:
    """A source's ``close`` when it has one (a camera's stream stopped)."""
    close = getattr(source, "close", None)
    if close is not None:
        close()


def warm_up(built: Built, times: int = 3) -> None:
    """Run an image detector on the scene's view from home a few times before the clock starts, then
    reset it: its first calls (the network's first passes, the allocations) are the slowest, and
    on the frame thread they would hold the interpreter lock from the first ticks (a cnn's first
    detection stalled the control loop by 10-15 ms here, enough for the watchdog)."""
    det, world = built.detector, built.world
    if not det.needs_image or world.renderer is None:
        return
    image = world.renderer.render(world.camera, built.robot.camera_pose(built.robot.home_q), np.zeros(6),
                                  rng=np.random.default_rng(0))      # the renderer's own noise draws untouched
    for _ in range(times):
        det.detect_frame(Frame(0.0, image))
    det.reset()


def _run_and_write(built: Built, driver: Any, source: Any, feed: Any, wd: WatchdogParams, clock: Clock,
                   out: Path | None, stop: Any) -> tuple[dict[str, Any], LoopResult, RealtimeRecord]:
    spec = built.spec
    recorder = TickRecorder(driver) if hasattr(driver, "q") and hasattr(driver, "angles") else MeasuredTicks(built.robot)

    def aborted(part: RealtimeRecord, exc: BaseException) -> None:
        if out is not None and not isinstance(exc, RavsError) and part.loop.t.size:
            res = loop_result(built.world, built.core, part.loop, recorder)
            write_outputs(out, built, res, {**Ending.of(res, spec.sim.duration, exc=exc).as_dict(),
                                            **realtime_summary(built, part, res)})

    scheduling = "normal"
    try:
        with thread_priority(int(spec.config["realtime"].get("priority", 0))) as scheduling:
            rec = run_realtime(built.core, driver, feed, Watchdog(wd, spec.sim.T_R), built.robot.limits,
                               spec.sim.duration, spec.detector.latency, clock, synchronized_stop=wd.synchronized,
                               on_tick=recorder.tick, stop=stop, on_abort=aborted)
    finally:
        _close(source)
    res = loop_result(built.world, built.core, rec.loop, recorder)
    if rec.stop_reason == "watchdog":
        ending = {"ended": "watchdog", "t_reached": float(res.t[-1]) if res.t.size else None}
    else:
        ending = Ending.of(res, spec.sim.duration, signal=None if stop is None else stop.name).as_dict()
    summary = {**ending, **summarize(built, res), **realtime_summary(built, rec, res)}
    summary["realtime_loop"]["scheduling"] = scheduling
    if out is not None:
        write_outputs(out, built, res, summary)
    return summary, res, rec


def realtime_summary(built: Built, rec: RealtimeRecord, res: LoopResult) -> dict[str, Any]:
    """run.json's ``watchdog_trip`` (None when it did not trip) and ``realtime_loop`` (the driver,
    the source, the timing, the final stop, the frames; beside the configuration's sections
    ``realtime`` and ``watchdog``, which ``--set`` addresses)."""
    rt = built.spec.config["realtime"]
    trip = None if rec.trip is None else {**rec.trip.as_dict(), "t_at_rest": rec.t_at_rest}
    return {"watchdog_trip": trip,
            "realtime_loop": {"driver": rt["driver"], "camera_source": rt["camera_source"],
                              "timing": timing_stats(rec.loop.t, rec.woke, rec.sent, built.spec.sim.T_R),
                              "final_stop": {"reason": rec.stop_reason, "ticks": rec.stop_ticks,
                                             "t_at_rest": rec.t_at_rest},
                              "frames": rec.frames}}
