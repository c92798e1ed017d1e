"""One servo run end to end: resolve, check, build, simulate, judge, write.

``run_servo(resolve_config(...), out=DIR)`` is what ``ravs-joint servo`` does. Each step has its
module: :mod:`.resolve` (arguments to the resolved configuration), :mod:`.spec` (checked once),
:mod:`.build` (the parts), :mod:`.loop` (the closed loop), :mod:`.metrics` (the judgement),
:mod:`.outputs` (the files), :mod:`.video` (the camera view).
"""

from __future__ import annotations

from contextlib import nullcontext
from pathlib import Path
from typing import Any, Mapping

from ..outdir import output_folder

from ..robot import RobotModel
from .build import Built, build
from .loop import LoopResult, simulate
from .metrics import summarize
from .outputs import write_outputs
from .resolve import resolve_config, resolve_robot
from .spec import RunSpec
from .video import ServoVideo

__all__ = ["Built", "build", "build_run", "resolve_config", "resolve_robot", "run_servo", "simulate_built"]


def build_run(cfg: Mapping[str, Any], robot: RobotModel | None = None, render: bool = False) -> Built:
    """Check a resolved configuration and build its parts (``robot``: a model already built from
    the same robot section, to save the parsing)."""
    return build(RunSpec.from_config(cfg), robot, render)


def simulate_built(built: Built, frame_sink=None) -> LoopResult:
    """Run the built parts in the simulated world."""
    return simulate(built.world, built.core, built.detector, built.timing, frame_sink=frame_sink)


def run_servo(cfg: Mapping[str, Any], out: Path | None = None, robot: RobotModel | None = None,
              video: Path | None = None) -> tuple[dict[str, Any], LoopResult]:
    """Build, simulate and summarize one run; write its files if ``out`` is given, and with
    ``video`` an MP4 of the camera view (rendered even for the oracle detector).

    ``out`` is created once the configuration is checked and the parts built, and removed again
    if this call created it and the run is then refused (:mod:`ravs_joint.outdir`)."""
    built = build_run(cfg, robot, render=video is not None)
    with nullcontext() if out is None else output_folder(out):   # an unwritable folder is refused before the run
        return _simulate_and_write(built, None if out is None else Path(out), video)


def _simulate_and_write(built: Built, out: Path | None, video: Path | None) -> tuple[dict[str, Any], LoopResult]:
    """Simulate the built run (and its video), summarize it and write its files to ``out``."""
    writer = None
    if video is not None:
        spec = built.spec
        writer = ServoVideo(video, spec.camera.fps, spec.target_px, spec.task.phi_target, spec.task.symmetry_period)
    try:
        res = simulate_built(built, frame_sink=None if writer is None else writer.on_frame)
    finally:
        if writer is not None:
            writer.close()
    summary = summarize(built, res)
    if out is not None:
        write_outputs(out, built, res, summary)
    return summary, res
