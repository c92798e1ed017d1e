"""Perception: the OBB type and angle convention, detectors behind one API.

The detector API: a BGR uint8 H×W×3 image in, an :class:`OBB` or None out.
``load_detector(kind, task=..., weights=..., **params)`` returns a detector with
``detect(image) -> OBB | None``, ``detect_frame(frame) -> OBB | None`` for the simulated loop
(``frame.image``: the image or None, ``frame.truth``: the true OBB or None), ``reset()`` (a new
sequence), ``needs_image`` (whether the loop must render frames for it) and ``settings()`` (its
effective settings as plain values, for run.json):

- ``oracle``: the simulated ground truth plus noise (no image);
- ``classical``: OpenCV segmentation and a sub-pixel box (:mod:`.classical`), with the task's
  outline fitted under perspective where a shape model ships for it (:mod:`.shape`);
- ``cnn``: the two-stage network (:mod:`.cnn`), with the weights shipped for a task
  (``weights/TASK.pt``) or a file from ``ravs-joint train``;
- ``yolo``: an Ultralytics YOLO-OBB model file, ``.pt`` or its ``.onnx`` export (:mod:`.yolo`,
  ``pip install ravs-joint[yolo]``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

from ..config import at_least, mapping
from ..errors import ConfigError
from ..servo.task import TaskSpec
from .classical import ClassicalDetector, ClassicalParams
from .obb import OBB
from .oracle import OracleDetector, OracleParams
from .shape import ShapeModel

DETECTORS = ("oracle", "classical", "cnn", "yolo")
WEIGHTS_DIR = Path(__file__).parent / "weights"
SHAPES_DIR = Path(__file__).parent / "shapes"


def shipped_weights(task: str) -> Path | None:
    """The packaged weights of the task named ``task``, or None."""
    p = WEIGHTS_DIR / f"{task}.pt"
    return p if p.is_file() else None


def _cnn_threads(cfg: Mapping[str, Any], where: str = "detector.cnn") -> tuple[dict[str, Any], int]:
    """The cnn section without ``threads`` (the detector checks the rest) and the threads (default 1)."""
    rest = dict(mapping(cfg, where))
    threads = rest.pop("threads", None)
    return rest, 1 if threads is None else at_least(1)(threads, f"{where}.threads")


def _shape_model(shape: Any, task: TaskSpec | None) -> ShapeModel | None:
    """The classical detector's shape model: ``shape`` a file, False for none, or None for the
    one shipped for ``task`` (by its name; if any)."""
    if shape is False or (isinstance(shape, str) and shape.lower() in ("none", "false")):
        return None
    if shape is None:
        path = SHAPES_DIR / f"{task.name}.npz" if task is not None else None
        return ShapeModel.load(path) if path is not None and path.is_file() else None
    if not isinstance(shape, (str, Path)):
        raise ConfigError(f"detector.classical.shape: expected a shape file, false or null, got {shape!r}")
    return ShapeModel.load(shape)


def _cnn_weights(task: str | TaskSpec | None) -> Path:
    """The weights shipped for ``task``, found by its name.

    Raises:
        ConfigError: no task, or none shipped for it.
    """
    if task is None:
        raise ConfigError("--detector cnn: give a task (shipped weights) or a weights file")
    name = TaskSpec.load(task).name
    weights = shipped_weights(name)
    if weights is None:
        known = ", ".join(sorted(p.stem for p in WEIGHTS_DIR.glob("*.pt"))) or "none"
        raise ConfigError(f"--detector cnn: no shipped weights for task '{name}' (shipped: {known}); "
                          f"train some with `ravs-joint train` and pass --set detector.weights=FILE")
    return weights


def load_detector(kind: str, task: str | TaskSpec | None = None, weights: str | Path | None = None, seed: int = 0,
                  **params: Any):
    """Build a detector by ``kind`` (``oracle``, ``classical``, ``cnn`` or ``yolo``).

    Args:
        task: a :class:`TaskSpec`, or a task name or YAML file (read once into one): its
            ``aspect`` is the classical detector's (unless ``aspect`` is given), its ``name``
            finds the classical detector's shipped shape model and the cnn's shipped weights.
        weights: a weights file for ``cnn`` (overrides the task's shipped weights); the model
            file for ``yolo`` (an Ultralytics OBB ``.pt`` or ``.onnx``, required).
        seed: the oracle's noise seed.
        params: the detector's own settings (``OracleParams``, ``ClassicalParams``, ``CnnParams``
            ``YoloParams`` fields (``refine``: cnn weights or a task name whose refiner polishes
            YOLO's box), ``threads`` for the cnn and yolo, ``shape`` for the classical: a shape file, False
            for none, default the one shipped for the task).

    Raises:
        ConfigError: unknown kind or task, bad settings, no weights for the task, unreadable weights,
            a missing optional package (yolo).
    """
    if kind == "oracle":
        return OracleDetector(OracleParams.from_config(params), seed=seed)
    if kind == "classical":
        p = {k: v for k, v in params.items() if v is not None}
        shape = p.pop("shape", None)
        spec = None if task is None else TaskSpec.load(task)
        if "aspect" not in p and spec is not None:
            p["aspect"] = spec.aspect
        return ClassicalDetector(ClassicalParams.from_config(p), _shape_model(shape, spec))
    if kind == "cnn":
        from .cnn import CnnDetector  # torch is imported only when a network is used
        cfg, threads = _cnn_threads(params)
        return CnnDetector(_cnn_weights(task) if weights is None else weights, threads=threads, overrides=cfg)
    if kind == "yolo":
        from .yolo import YoloDetector, YoloParams
        cfg, threads = _cnn_threads(params, "detector.yolo")
        if weights is None:
            raise ConfigError("--detector yolo: give the model file with --set detector.weights=M.pt (or M.onnx), "
                              "an Ultralytics OBB model")
        return YoloDetector(weights, YoloParams.from_config(cfg), threads=threads)
    raise ConfigError(f"--detector: unknown detector '{kind}' (known: {', '.join(DETECTORS)})")


__all__ = ["OBB", "OracleDetector", "OracleParams", "ClassicalDetector", "ClassicalParams", "load_detector",
           "shipped_weights", "DETECTORS", "SHAPES_DIR", "WEIGHTS_DIR"]
