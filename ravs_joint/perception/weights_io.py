"""The detector's weights file: both nets in float16 and a free ``meta`` mapping in one ``.pt``.

``meta`` holds the task, the training figures and, under ``inference``, the settings the weights
recommend (e.g. ``tta`` for the horse), which the detector applies unless told otherwise.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from ..config import refuse_folder
from ..errors import ConfigError
from .nets import LocatorNet, RefinerNet

FORMAT = "ravs-joint-obb/1"


def save_weights(path: str | Path, locator: LocatorNet, refiner: RefinerNet, meta: dict[str, Any]) -> None:
    """Write both nets (float16) and ``meta`` (task, training figures) to one ``.pt`` file."""
    half = lambda m: {k: (v.half() if v.is_floating_point() else v) for k, v in m.state_dict().items()}  # noqa: E731
    torch.save({"format": FORMAT, "locator": half(locator), "refiner": half(refiner), "meta": meta}, str(path))


def load_weights(path: str | Path) -> tuple[LocatorNet, RefinerNet, dict[str, Any]]:
    """Read a weights file written by :func:`save_weights`.

    Raises:
        ConfigError: missing, unreadable or not a ravs-joint detector file.
    """
    p = Path(path)
    refuse_folder(p, "detector weights", (".pt",))
    if not p.is_file():
        raise ConfigError(f"detector weights {path}: no such file")
    try:
        blob = torch.load(str(p), map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - any unreadable file is the user's input problem
        raise ConfigError(f"detector weights {path}: cannot read ({type(exc).__name__}: {str(exc).splitlines()[0][:120]})") from None
    if not isinstance(blob, dict) or blob.get("format") != FORMAT:
        raise ConfigError(f"detector weights {path}: not a ravs-joint OBB detector file (format {FORMAT})")
    loc, ref = LocatorNet(), RefinerNet()
    try:
        loc.load_state_dict({k: v.float() for k, v in blob["locator"].items()})
        ref.load_state_dict({k: v.float() for k, v in blob["refiner"].items()})
    except (RuntimeError, KeyError) as exc:
        raise ConfigError(f"detector weights {path}: the networks do not match this version ({str(exc).splitlines()[0][:120]})") from None
    return loc.eval(), ref.eval(), dict(blob.get("meta") or {})
