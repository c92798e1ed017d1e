"""A run's files: ``run.json`` (the effective configuration and the results) and
``trajectory.npz`` (one row per controller tick, plain arrays, loadable with
``allow_pickle=False``), each written atomically (:func:`ravs_joint.outdir.replacing`).

A run that ends early still writes both, and run.json says how it ended (:class:`Ending`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..outdir import replacing
from .build import Built
from .loop import TRAJECTORY_ARRAYS, LoopResult
from .spec import config_digest, json_default

#: The file names a run writes into its folder (``servo --video`` writes ``VIDEO``, ``servo --bag``
#: ``BAG``): an earlier run's are removed before a run writes there.
RUN_JSON, TRAJECTORY, VIDEO, BAG = "run.json", "trajectory.npz", "video.mp4", "run.mcap"
RUN_FILES = (RUN_JSON, TRAJECTORY, VIDEO, BAG)

#: The longest error text run.json keeps.
ERROR_CHARS = 500


@dataclass(frozen=True)
class Ending:
    """How a run ended, as run.json says it.

    Attributes:
        ended: ``"completed"`` (the whole duration), ``"interrupted"`` (a signal) or ``"error"``
            (an unexpected exception: a bug).
        t_reached: the last tick's simulated time, s (None when not one tick was done).
        duration: the simulated time asked for, s.
        signal: the signal's name (``"SIGTERM"``) of an interrupted run.
        error: the exception's one-line repr of a run ended by an error.
    """

    ended: str
    t_reached: float | None
    duration: float
    signal: str | None = None
    error: str | None = None

    @classmethod
    def of(cls, res: LoopResult, duration: float, signal: str | None = None,
           exc: BaseException | None = None) -> Ending:
        """The ending of ``res``: by ``exc`` if given (a KeyboardInterrupt is SIGINT's), else by
        ``signal`` if one came, else completed."""
        t = float(res.t[-1]) if res.t.size else None
        if isinstance(exc, KeyboardInterrupt):
            return cls("interrupted", t, duration, signal="SIGINT")
        if exc is not None:
            return cls("error", t, duration, error=" ".join(repr(exc).split())[:ERROR_CHARS])
        return cls("interrupted" if signal else "completed", t, duration, signal=signal)

    def as_dict(self) -> dict[str, Any]:
        """run.json's fields: ``ended``, ``t_reached``, and ``signal`` or ``error`` (the duration
        asked for is the configuration's ``sim.duration``)."""
        doc: dict[str, Any] = {"ended": self.ended, "t_reached": self.t_reached}
        if self.signal is not None:
            doc["signal"] = self.signal
        if self.error is not None:
            doc["error"] = self.error
        return doc


def write_outputs(out: Path, built: Built, res: LoopResult, summary: dict[str, Any]) -> None:
    """``out/run.json`` and ``out/trajectory.npz``.

    run.json: the effective configuration at the top level (by the dotted keys ``--set`` takes),
    ``config_digest`` of the configuration as requested (a rerun with the same request has the
    same digest), then the results.
    """
    out.mkdir(parents=True, exist_ok=True)
    doc = {**built.effective_config(), "config_digest": config_digest(built.spec.config), **summary}
    with replacing(out / RUN_JSON) as tmp:
        tmp.write_text(json.dumps(doc, indent=2, default=json_default) + "\n")
    lim = built.robot.limits
    with replacing(out / TRAJECTORY) as tmp:
        np.savez_compressed(
            tmp, **{k: getattr(res, k) for k in TRAJECTORY_ARRAYS}, joint_names=np.array(lim.names, dtype=str),
            qd_max=lim.velocity, qdd_max=lim.acceleration, qddd_max=lim.jerk, q_lo=lim.lower, q_hi=lim.upper,
            T_R=np.array(built.spec.sim.T_R))
