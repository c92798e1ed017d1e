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
ZIP_MAGIC = b"PK\x03\x04"   # how a file torch.save writes (a zip archive) begins


def _not_weights(path: str | Path, why: str) -> ConfigError:
    """The refusal of a file that is not ravs-joint weights: ``why``, then what is expected."""
    return ConfigError(f"detector weights {path} is not a ravs-joint weights file: {why}; give a .pt file written by "
                       "'ravs-joint train'")


def save_weights(path: str | Path, locator: LocatorNet, refiner: RefinerNet, meta: dict[str, Any]) -> None:
    """Write both nets (float16) and ``meta`` (task, training figures) to one ``.pt`` file."""
    half = lambda m: {k: (v.half() if v.is_floating_point() else v) for k, v in m.state_dict().items()}  # noqa: E731
    torch.save({"format": FORMAT, "locator": half(locator), "refiner": half(refiner), "meta": meta}, str(path))


def load_weights(path: str | Path) -> tuple[LocatorNet, RefinerNet, dict[str, Any]]:
    """Read a weights file written by :func:`save_weights`.

    Raises:
        ConfigError: missing, unreadable or not a ravs-joint detector file (one line saying what
            was expected, without PyTorch's own text).
    """
    p = Path(path)
    refuse_folder(p, "detector weights", (".pt",))
    if not p.is_file():
        raise ConfigError(f"detector weights {path}: no such file")
    try:
        with p.open("rb") as fh:
            head = fh.read(len(ZIP_MAGIC))
    except OSError as exc:
        raise ConfigError(f"detector weights {path} cannot be read: {exc.strerror or exc}") from None
    if head != ZIP_MAGIC:
        raise _not_weights(path, "it is not a PyTorch archive (a .pt file is a zip archive)")
    try:
        blob = torch.load(str(p), map_location="cpu", weights_only=True)
    except Exception:  # noqa: BLE001 - any unloadable archive is the user's input problem
        raise _not_weights(path, "it is a zip archive but not one of tensors PyTorch can load") from None
    if not isinstance(blob, dict) or blob.get("format") != FORMAT:
        raise _not_weights(path, f"it is a PyTorch file without the format tag {FORMAT}")
    loc, ref = LocatorNet(), RefinerNet()
    try:
        loc.load_state_dict({k: v.float() for k, v in blob["locator"].items()})
        ref.load_state_dict({k: v.float() for k, v in blob["refiner"].items()})
    except (RuntimeError, KeyError) as exc:
        raise ConfigError(f"detector weights {path}: the networks do not match this version ({str(exc).splitlines()[0][:120]})") from None
    return loc.eval(), ref.eval(), dict(blob.get("meta") or {})
