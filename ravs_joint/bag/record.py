"""The bag of a run: from the live run (``servo --bag``: :class:`BagSink`, a
:class:`~ravs_joint.sim.run.RunSink`) or from a finished run's folder (:func:`export_bag`:
run.json and trajectory.npz, the images drawn again by :func:`.images.replay_images`)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from ..config import shown_path
from ..errors import ConfigError
from ..sim.build import Built
from ..sim.loop import TRAJECTORY_ARRAYS, LoopResult, Trajectory
from ..sim.outputs import BAG, RUN_JSON, TRAJECTORY
from ..sim.spec import SECTIONS
from .images import JpegFrames, replay_images
from .description import robot_description
from .write import BagRun, require_rosbags, write_bag

def bag_run(built: Built, trajectory: Trajectory, events: Sequence[dict[str, Any]],
            images: Iterable[tuple[float, bytes]]) -> BagRun:
    """The :class:`~.write.BagRun` of the run ``built`` with its records ``trajectory``."""
    w = built.world
    return BagRun(built.robot, w.camera, w.scene, built.spec.detector.latency, trajectory, events=list(events),
                  images=images, urdf=robot_description(built.robot.urdf_path))


class BagSink:
    """``servo --bag``: keeps every camera image as JPEG while the run goes, then writes
    ``OUT/run.mcap`` (:data:`~ravs_joint.sim.outputs.BAG`) from the run's records."""

    needs_images = True

    def __init__(self) -> None:
        require_rosbags()           # refused before the run
        self._frames = JpegFrames()
        self.on_frame = self._frames.on_frame
        self.counts: dict[str, int] = {}

    def write(self, out: Path, built: Built, res: LoopResult) -> None:
        self.counts = write_bag(Path(out) / BAG, bag_run(built, res, res.events.events, self._frames.images()))


def export_bag(run_dir: str | Path, out: str | Path | None = None) -> tuple[Path, dict[str, int]]:
    """Write the bag of the finished run in ``run_dir`` to ``out`` (default ``RUN_DIR/run.mcap``);
    returns the path and the message count per topic.

    The run is built again from run.json's configuration and its camera images drawn again
    (the detector is not run: the detections are trajectory.npz's).

    Raises:
        ConfigError: ``run_dir`` holds no run (run.json and trajectory.npz), one this version cannot
            read, a run of the MuJoCo world (its joints are the physics', not the commands'
            integral), or the ``bag`` extra is missing.
    """
    from ..sim.run import build_run

    require_rosbags()
    d = Path(run_dir)
    if not d.is_dir():
        raise ConfigError(f"{shown_path(d)}: no such folder")
    missing = [n for n in (RUN_JSON, TRAJECTORY) if not (d / n).is_file()]
    if missing:
        raise ConfigError(f"{shown_path(d)}: not a run folder (no {' and no '.join(missing)}; "
                          "ravs-joint servo --out writes them)")
    try:
        doc = json.loads((d / RUN_JSON).read_text())
        cfg = {k: doc[k] for k in SECTIONS}
    except (ValueError, KeyError, TypeError) as exc:
        raise ConfigError(f"{shown_path(d / RUN_JSON)}: not a run's run.json ({type(exc).__name__}: {exc})") from None
    world = (cfg.get("sim") or {}).get("world") or "kinematic"
    if world != "kinematic":
        raise ConfigError(f"{shown_path(d)}: a run in the {world} world cannot be replayed kinematically; write its bag "
                          "while it runs (servo --world mujoco --bag)")
    try:
        with np.load(d / TRAJECTORY, allow_pickle=False) as z:
            trajectory = Trajectory(**{k: np.asarray(z[k]) for k in TRAJECTORY_ARRAYS})
    except (OSError, ValueError, KeyError) as exc:
        raise ConfigError(f"{shown_path(d / TRAJECTORY)}: cannot read the run's arrays ({exc})") from None
    built = build_run(cfg, render=True)
    images = replay_images(built, trajectory.t, trajectory.q, trajectory.qd_cmd)
    path = Path(out) if out is not None else d / BAG
    path.parent.mkdir(parents=True, exist_ok=True)
    counts = write_bag(path, bag_run(built, trajectory, doc.get("events", []), images))
    return path, counts
