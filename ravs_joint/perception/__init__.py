"""Perception: the OBB type and angle convention, detectors behind one API (DESIGN §7).

``load_detector(kind, task=..., weights=..., **params)`` returns an object with
``detect(image) -> OBB | None`` (BGR uint8 H×W×3), ``reset()`` (a new sequence) and
``detect_frame(frame)`` for the simulated loop:

- ``oracle``: the simulated ground truth plus noise (no image);
- ``classical``: OpenCV segmentation and a sub-pixel box (:mod:`.classical`), with the task's
  outline fitted under perspective where a shape model ships for it (:mod:`.shape`);
- ``cnn``: the two-stage network (:mod:`.cnn`), with the weights shipped for a task
  (``weights/TASK.pt``) or a file from ``ravs-joint train``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

from ..config import check_keys, integer, load_named, mapping, positive
from ..errors import ConfigError
from .classical import ClassicalDetector, ClassicalParams
from .obb import OBB
from .oracle import OracleDetector, OracleParams
from .shape import ShapeModel

DETECTORS = ("oracle", "classical", "cnn")
WEIGHTS_DIR = Path(__file__).parent / "weights"
SHAPES_DIR = Path(__file__).parent / "shapes"


def shipped_weights(task: str) -> Path | None:
    """The packaged weights of ``task``, or None."""
    p = WEIGHTS_DIR / f"{task}.pt"
    return p if p.is_file() else None


def _cnn_params(cfg: Mapping[str, Any], where: str = "detector.cnn") -> tuple[dict[str, Any], int]:
    """The cnn settings given (checked), over which the weights' recommended ones apply, and the threads."""
    from .cnn import CnnParams
    check_keys(mapping(cfg, where), set(CnnParams.__dataclass_fields__) | {"threads"}, where)
    vals: dict[str, Any] = {}
    for k in ("threshold", "presence", "gate"):
        if k in cfg:
            vals[k] = positive(cfg[k], f"{where}.{k}")
    if "tolerance" in cfg:
        vals["tolerance"] = positive(cfg["tolerance"], f"{where}.tolerance", allow_zero=True)
    for k in ("track", "tta"):
        if cfg.get(k) is not None:     # None: the weights file's recommendation
            if not isinstance(cfg[k], bool):
                raise ConfigError(f"{where}.{k}: expected true or false, got {cfg[k]!r}")
            vals[k] = cfg[k]
    if "passes" in cfg:
        vals["passes"] = integer(cfg["passes"], f"{where}.passes", minimum=1)
    if cfg.get("coarse") is not None:
        vals["coarse"] = cfg["coarse"]          # checked by CnnParams
    threads = integer(cfg["threads"], f"{where}.threads", minimum=1) if cfg.get("threads") is not None else 1
    return vals, threads


def _shape_model(shape: Any, task: str | None) -> ShapeModel | None:
    """The classical detector's shape model: ``shape`` a file, False for none, or None for the
    one shipped for ``task`` (if any)."""
    if shape is False or (isinstance(shape, str) and shape.lower() in ("none", "false")):
        return None
    if shape is None:
        name = Path(task).stem if task else None
        path = SHAPES_DIR / f"{name}.npz" if name else None
        return ShapeModel.load(path) if path is not None and path.is_file() else None
    if not isinstance(shape, (str, Path)):
        raise ConfigError(f"detector.classical.shape: expected a shape file, false or null, got {shape!r}")
    return ShapeModel.load(shape)


def load_detector(kind: str, task: str | None = None, weights: str | None = None, seed: int = 0, **params: Any):
    """Build a detector by ``kind`` (``oracle``, ``classical`` or ``cnn``).

    Args:
        task: a task name (its config gives the classical detector's aspect and the cnn's
            shipped weights).
        weights: a weights file for ``cnn`` (overrides the task's shipped weights).
        seed: the oracle's noise seed.
        params: the detector's own settings (``OracleParams``, ``ClassicalParams``, ``CnnParams``
            fields, ``threads`` for the cnn, ``shape`` for the classical: a shape file, False
            for none, default the one shipped for the task).

    Raises:
        ConfigError: unknown kind, bad settings, no weights for the task, unreadable weights.
    """
    if kind == "oracle":
        return OracleDetector(OracleParams.from_config(params), seed=seed)
    if kind == "classical":
        p = {k: v for k, v in params.items() if v is not None}
        shape = p.pop("shape", None)
        if "aspect" not in p and task is not None:
            size = load_named("tasks", task).get("object_size") or [2.4, 1.0]
            p["aspect"] = float(size[0]) / float(size[1])
        return ClassicalDetector(ClassicalParams.from_config(p), _shape_model(shape, task))
    if kind == "cnn":
        from .cnn import CnnDetector  # torch is imported only when a network is used
        if weights is None:
            if task is None:
                raise ConfigError("--detector cnn: give a task (shipped weights) or a weights file")
            name = Path(task).stem if task.endswith((".yaml", ".yml")) else task
            weights = shipped_weights(name)
            if weights is None:
                known = ", ".join(sorted(p.stem for p in WEIGHTS_DIR.glob("*.pt"))) or "none"
                raise ConfigError(f"--detector cnn: no shipped weights for task '{name}' (shipped: {known}); "
                                  f"train some with `ravs-joint train` and pass --set detector.weights=FILE")
        overrides, threads = _cnn_params(params)
        return CnnDetector(weights, threads=threads, overrides=overrides)
    raise ConfigError(f"--detector: unknown detector '{kind}' (known: {', '.join(DETECTORS)})")


__all__ = ["OBB", "OracleDetector", "OracleParams", "ClassicalDetector", "ClassicalParams", "load_detector",
           "shipped_weights", "DETECTORS", "SHAPES_DIR", "WEIGHTS_DIR"]
