"""A run's files: ``run.json`` (the effective configuration and the results) and
``trajectory.npz`` (one row per controller tick, plain arrays, loadable with
``allow_pickle=False``)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from .build import Built
from .loop import LoopResult
from .spec import config_digest, json_default


def write_outputs(out: Path, built: Built, res: LoopResult, summary: dict[str, Any]) -> None:
    """``out/run.json`` and ``out/trajectory.npz``.

    run.json: the effective configuration at the top level (by the dotted keys ``--set`` takes),
    ``config_digest`` of the configuration as requested (a rerun with the same request has the
    same digest), then the results.
    """
    out.mkdir(parents=True, exist_ok=True)
    doc = {**built.effective_config(), "config_digest": config_digest(built.spec.config), **summary}
    (out / "run.json").write_text(json.dumps(doc, indent=2, default=json_default) + "\n")
    lim = built.robot.limits
    np.savez_compressed(
        out / "trajectory.npz", t=res.t, q=res.q, qd_cmd=res.qd_cmd, joint_names=np.array(lim.names, dtype=str),
        qd_max=lim.velocity, qdd_max=lim.acceleration, qddd_max=lim.jerk, q_lo=lim.lower, q_hi=lim.upper,
        T_R=np.array(built.spec.sim.T_R), err=res.err, det_t=res.det_t, det_obb=res.det_obb, twist_cmd=res.twist_cmd)
