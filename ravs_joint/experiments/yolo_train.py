"""``ravs-joint train --backend yolo``: an Ultralytics OBB model trained from its YAML on a YOLO-OBB
folder (the layout of :func:`ravs_joint.perception.dataset.open_dataset`), nothing downloaded.

The folder is indexed (and a flat one split 75/25) exactly as the cnn's training does, linked
into a temporary folder in the ``images/{train,val}``, ``labels/{train,val}`` layout with the data
YAML Ultralytics reads, trained on the CPU with no pretrained weights, no plots, no AMP check and
no font download (:func:`_offline`), and the best checkpoint copied to ``out``; ``onnx`` also
exports it beside it (``out`` with the suffix ``.onnx``).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

from ..config import Params, at_least, boolean, non_negative, optional, param, positive
from ..errors import ConfigError
from ..perception import yolo_deps
from ..perception.dataset import open_dataset


def _model_yaml(value: Any, where: str) -> str:
    """A model YAML: a file, or a name Ultralytics ships (``yolov8n-obb.yaml``, ``yolo11n-obb.yaml``)."""
    if not isinstance(value, (str, Path)) or not str(value).endswith((".yaml", ".yml")):
        raise ConfigError(f"{where}: expected a model YAML such as yolov8n-obb.yaml, got {value!r}")
    return str(value)


@dataclass(frozen=True)
class YoloTrainParams(Params):
    """Attributes: ``epochs``; ``imgsz`` (px) the square network input; ``batch`` images a step;
    ``model_yaml`` the architecture (a file or a name Ultralytics ships, with the scale letter:
    ``yolov8n-obb.yaml``); ``threads`` torch threads; ``seed``; ``patience`` epochs without
    improvement before stopping early; ``hours`` a training time budget (h) that replaces
    ``epochs`` (Ultralytics fits its schedule to it; None: ``epochs``); ``lr0`` the initial learning rate; ``degrees`` (deg) the
    random rotation of the augmentation; ``onnx`` also export ``OUT.onnx``."""

    SECTION = "train.yolo"

    epochs: int = param(100, at_least(1))
    imgsz: int = param(640, at_least(32))
    batch: int = param(16, at_least(1))
    model_yaml: str = param("yolov8n-obb.yaml", _model_yaml)
    threads: int = param(2, at_least(1))
    seed: int = param(0, at_least(0))
    patience: int = param(100, at_least(1))
    lr0: float = param(0.01, positive)
    degrees: float = param(10.0, non_negative)
    onnx: bool = param(False, boolean)
    hours: float | None = param(None, optional(positive))


def write_data_yaml(data: str | Path, work: Path, val_fraction: float = 0.25, seed: int = 0) -> tuple[Path, int, int]:
    """Lay the folder ``data`` out under ``work`` as Ultralytics reads it (images linked, labels
    copied) and write ``work/data.yaml``; returns its path and the train and val counts.

    Raises:
        ConfigError: no images/ folder or no images (as :func:`open_dataset`), or a missing label.
    """
    ds = open_dataset(data, val_fraction=val_fraction, seed=seed)
    if not ds.val:
        raise ConfigError(f"--data {data}: no validation images (give at least 2 images, or images/val/)")
    n_cls = 1
    for split, idx in (("train", ds.train), ("val", ds.val)):
        (work / "images" / split).mkdir(parents=True, exist_ok=True)
        (work / "labels" / split).mkdir(parents=True, exist_ok=True)
        for k, i in enumerate(idx):
            img, lab = ds.images[i], ds.labels[i]
            name = f"{k:06d}_{img.stem}"
            (work / "images" / split / f"{name}{img.suffix.lower()}").symlink_to(img.resolve())
            text = lab.read_text() if lab.is_file() else ""      # no label file: an image without the target
            for line in text.splitlines():
                if line.split():
                    try:
                        n_cls = max(n_cls, int(float(line.split()[0])) + 1)
                    except ValueError:
                        raise ConfigError(f"{lab}: not a YOLO-OBB label line: {line.strip()[:80]!r}") from None
            (work / "labels" / split / f"{name}.txt").write_text(text)
    names = "\n".join(f"  {c}: {'target' if c == 0 else f'class{c}'}" for c in range(n_cls))
    yaml_path = work / "data.yaml"
    yaml_path.write_text(f"path: {work}\ntrain: images/train\nval: images/val\nnames:\n{names}\n")
    return yaml_path, len(ds.train), len(ds.val)


@contextlib.contextmanager
def _offline(ultra: Any) -> Iterator[None]:
    """No font download while training (Ultralytics checks for Arial.ttf on every dataset check,
    online when it is not on disk): the check answers None (no font; plots are off)."""
    import ultralytics.data.utils as du

    saved = du.check_font
    du.check_font = lambda *a, **k: None
    try:
        yield
    finally:
        du.check_font = saved


def train_yolo(data: str | Path, out: str | Path, params: YoloTrainParams, log: Any = print) -> dict[str, Any]:
    """Train an Ultralytics OBB model on the YOLO-OBB folder ``data`` and write its best checkpoint
    to ``out`` (and ``out.onnx`` when ``params.onnx``); returns the figures (counts, time s,
    Ultralytics' validation metrics, files written).

    Raises:
        ConfigError: a missing dependency (``pip install ravs-joint[yolo]``), a bad folder or YAML.
    """
    ultra = yolo_deps.ultralytics()
    import torch

    out = Path(out)
    if out.suffix.lower() != ".pt":
        raise ConfigError(f"--out {out}: a YOLO model is written as a .pt file")
    out.parent.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(params.threads)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="ravs_yolo_") as tmp:
        work = Path(tmp)
        yaml_path, n_train, n_val = write_data_yaml(data, work / "data")
        log(f"yolo: {n_train} training and {n_val} validation images, {params.model_yaml}, imgsz {params.imgsz}, "
            f"{params.epochs} epochs")
        try:
            model = ultra.YOLO(params.model_yaml, task="obb")
        except (FileNotFoundError, KeyError, ValueError) as exc:
            raise ConfigError(f"--model-yaml {params.model_yaml}: {str(exc).splitlines()[0][:120]}") from None
        with _offline(ultra):
            model.train(data=str(yaml_path), epochs=params.epochs, imgsz=params.imgsz, batch=params.batch,
                        device="cpu", workers=0, pretrained=False, plots=False, amp=False, seed=params.seed,
                        deterministic=True, patience=params.patience,
                        **({} if params.hours is None else {"time": params.hours}), lr0=params.lr0, degrees=params.degrees,
                        project=str(work / "runs"), name="train", exist_ok=True, verbose=False, val=True)
        weights = work / "runs" / "train" / "weights"
        best = weights / "best.pt" if (weights / "best.pt").is_file() else weights / "last.pt"
        if not best.is_file():
            raise RuntimeError(f"ultralytics wrote no checkpoint under {weights}")
        shutil.copyfile(best, out)
        metrics = {k: float(v) for k, v in (getattr(model.trainer, "metrics", None) or {}).items()
                   if isinstance(v, (int, float))}
    files = [str(out)]
    if params.onnx:
        files.append(str(export_onnx(out, params.imgsz)))
    return {"backend": "yolo", "n_train": n_train, "n_val": n_val, "epochs": params.epochs, "imgsz": params.imgsz,
            "model_yaml": params.model_yaml, "train_s": time.perf_counter() - t0, "val": metrics, "files": files}


def export_onnx(model_pt: str | Path, imgsz: int) -> Path:
    """Export an Ultralytics OBB ``.pt`` to ONNX beside it (same stem, ``.onnx``), at a fixed
    square input ``imgsz`` px, without the graph simplifier (it is not installed by the extra)."""
    ultra = yolo_deps.ultralytics()
    pt = Path(model_pt)
    made = Path(ultra.YOLO(str(pt), task="obb").export(format="onnx", imgsz=imgsz, simplify=False, dynamic=False,
                                                       device="cpu", verbose=False))
    target = pt.with_suffix(".onnx")
    if made.resolve() != target.resolve():
        os.replace(made, target)
    return target
