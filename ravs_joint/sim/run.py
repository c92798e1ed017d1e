"""One servo run end to end: resolve, check, build, simulate, judge, write.

``run_servo(resolve_config(...), out=DIR)`` is what ``ravs-joint servo`` does. Each step has its
module: :mod:`.resolve` (arguments to the resolved configuration), :mod:`.spec` (checked once),
:mod:`.build` (the parts), :mod:`.loop` (the closed loop), :mod:`.metrics` (the judgement),
:mod:`.outputs` (the files), :mod:`.video` (the camera view); other files of a run (the ROS 2
bag of :mod:`ravs_joint.bag`) come from a :class:`RunSink` given to :func:`run_servo`.
"""

from __future__ import annotations

from contextlib import nullcontext
from pathlib import Path
from typing import Any, Callable, Mapping, Protocol, Sequence

from ..core.protocols import Frame
from ..errors import RavsError
from ..interrupt import SignalStop, stop_on_signals
from ..outdir import output_folder
from ..robot import RobotModel
from .build import Built, build
from .loop import LoopResult, simulate
from .metrics import summarize
from ..perception.obb import OBB
from .outputs import RUN_FILES, Ending, write_outputs
from .resolve import resolve_config, resolve_robot
from .spec import RunSpec
from .video import ServoVideo

__all__ = ["Built", "RunSink", "build", "build_run", "resolve_config", "resolve_robot", "run_servo", "simulate_built"]


class RunSink(Protocol):
    """Another file of a run, written from its frames and its records (``servo --bag``).

    :meth:`on_frame` sees every camera frame as the loop's frame observer (``needs_images``: the
    run renders images even for a detector that needs none); :meth:`write` is called once the
    run's own files are written, however it ended (with the ticks done), but not when the run is
    refused (a :class:`~ravs_joint.errors.RavsError`). After a run that ended or was stopped by a
    signal, it is called outside the run's signal handlers, so a signal then stops the writing
    (a SIGINT raises KeyboardInterrupt in it) rather than being swallowed.
    """

    needs_images: bool

    def on_frame(self, frame: Frame, obb: OBB | None) -> None: ...

    def write(self, out: Path, built: Built, res: LoopResult) -> None: ...


def build_run(cfg: Mapping[str, Any], robot: RobotModel | None = None, render: bool = False) -> Built:
    """Check a resolved configuration and build its parts (``robot``: a model already built from
    the same robot section, to save the parsing)."""
    return build(RunSpec.from_config(cfg), robot, render)


def simulate_built(built: Built, frame_sink=None, stop: Callable[[], bool] | None = None,
                   on_abort: Callable[[LoopResult, BaseException], None] | None = None) -> LoopResult:
    """Run the built parts in the simulated world (``stop``, ``on_abort``: :func:`.loop.simulate`'s)."""
    return simulate(built.world, built.core, built.detector, built.timing, frame_sink=frame_sink, stop=stop,
                    on_abort=on_abort)


def run_servo(cfg: Mapping[str, Any], out: Path | None = None, robot: RobotModel | None = None,
              video: Path | None = None, interruptible: bool = False,
              sinks: Sequence[RunSink] = ()) -> tuple[dict[str, Any], LoopResult]:
    """Build, simulate and summarize one run; write its files if ``out`` is given, with ``video``
    an MP4 of the camera view (rendered even for the oracle detector), and with ``sinks`` their
    files into ``out`` after the run's own (``sinks`` need ``out``).

    ``out`` is created once the configuration is checked and the parts built, and removed again
    if this call created it and the run is then refused (:mod:`ravs_joint.outdir`); an earlier
    run's files in it (:data:`.outputs.RUN_FILES`) are removed first. The files are written
    however the run ends: run.json's ``ended`` (:class:`.outputs.Ending`) says how. An unexpected
    exception (a bug) is written as ``ended: error`` and then goes on; so does a KeyboardInterrupt
    (``ended: interrupted``). ``interruptible``: SIGINT and SIGTERM during the run end it at the
    next tick instead (:func:`ravs_joint.interrupt.stop_on_signals`, for the run only), and this
    returns; the summary's ``signal`` names the signal.
    """
    if sinks and out is None:
        raise ValueError("run_servo: sinks write into out, which is not given")
    built = build_run(cfg, robot, render=video is not None or any(s.needs_images for s in sinks))
    with nullcontext() if out is None else output_folder(out, replaces=RUN_FILES):   # refused before the run if unwritable
        with stop_on_signals() if interruptible else nullcontext(None) as stop:
            summary, res = _simulate_and_write(built, None if out is None else Path(out), video, stop, tuple(sinks))
        for sink in sinks:     # after the signal handlers: a signal now stops the sink's writing, not the run
            sink.write(Path(out), built, res)
        return summary, res


def _simulate_and_write(built: Built, out: Path | None, video: Path | None,
                        stop: SignalStop | None, sinks: tuple[RunSink, ...] = ()) -> tuple[dict[str, Any], LoopResult]:
    """Simulate the built run (and its video) until its end or ``stop``, summarize it and write its
    files to ``out``; on an exception, write what exists (the sinks' files too) and let the
    exception go on. Once the run ended, the sinks' files are the caller's to write."""
    writer = None
    if video is not None:
        spec = built.spec
        writer = ServoVideo(video, spec.camera.fps, spec.target_px, spec.task.phi_target, spec.task.symmetry_period)
    duration = built.spec.sim.duration

    def aborted(res: LoopResult, exc: BaseException) -> None:
        if writer is not None:
            writer.close()
        if out is not None and not isinstance(exc, RavsError):   # a refusal writes nothing (outdir removes it)
            write_outputs(out, built, res, {**Ending.of(res, duration, exc=exc).as_dict(), **_partial_summary(built, res)})
            for sink in sinks:
                try:
                    sink.write(out, built, res)
                except Exception:        # the run's own exception is the one to report
                    pass

    observers = [o.on_frame for o in (writer, *sinks) if o is not None]
    frame_sink = None if not observers else observers[0] if len(observers) == 1 else _each(observers)
    try:
        res = simulate_built(built, frame_sink=frame_sink, stop=stop, on_abort=aborted)
    finally:
        if writer is not None:
            writer.close()
    summary = {**Ending.of(res, duration, signal=None if stop is None else stop.name).as_dict(), **summarize(built, res)}
    if out is not None:
        write_outputs(out, built, res, summary)
    return summary, res


def _each(observers: list[Callable[[Frame, OBB | None], Any]]) -> Callable[[Frame, OBB | None], None]:
    """One frame observer that calls each of ``observers`` in turn."""
    def observe(frame: Frame, obb: OBB | None) -> None:
        for o in observers:
            o(frame, obb)
    return observe


def _partial_summary(built: Built, res: LoopResult) -> dict[str, Any]:
    """The summary of a run left by an exception, as far as it can be made: none before the first
    tick, nor if summarizing fails too (the run's own exception is the one to report)."""
    if not res.t.size:
        return {}
    try:
        return summarize(built, res)
    except Exception:
        return {}
