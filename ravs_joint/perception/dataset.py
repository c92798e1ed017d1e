"""YOLO-OBB datasets on disk, what the detectors are trained and evaluated on:
``DIR/images/NAME.png`` + ``DIR/labels/NAME.txt``.

One ``class x1 y1 x2 y2 x3 y3 x4 y4`` line per object, corners normalised by the image size;
flat (split 75/25 here, reproducibly) or with ``train/`` and ``val/`` below ``images/`` and
``labels/``. Only class 0 (the target) is read as a target; other classes are ignored.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import cv2
import numpy as np

from ..errors import ConfigError
from ..config import file_kind
from .obb import OBB

IMAGE_EXT = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")


def obb_from_corners(pts: np.ndarray) -> OBB:
    """The OBB of four corners (4, 2) px in order around the box (the mean of opposite sides)."""
    p = np.asarray(pts, float).reshape(4, 2)
    c = p.mean(0)
    e1 = 0.5 * ((p[1] - p[0]) + (p[2] - p[3]))
    e2 = 0.5 * ((p[3] - p[0]) + (p[2] - p[1]))
    return OBB.make(c[0], c[1], float(np.hypot(*e1)), float(np.hypot(*e2)), float(np.arctan2(e1[1], e1[0])))


def write_label(path: str | Path, obbs: Sequence[OBB], width: int, height: int, cls: int = 0) -> None:
    """One YOLO-OBB line per box, corners normalised by ``width``, ``height``."""
    lines = []
    for o in obbs:
        c = o.corners() / np.array([width, height])
        lines.append(f"{cls} " + " ".join(f"{v:.7f}" for v in c.ravel()))
    Path(path).write_text("\n".join(lines) + ("\n" if lines else ""))


def read_label(path: str | Path, width: int, height: int) -> list[OBB]:
    """The class-0 boxes of a label file, in px.

    Raises:
        ConfigError: a malformed line (file and line number named).
    """
    out = []
    p = Path(path)
    if file_kind(p, "label file") is None:
        return out
    for n, line in enumerate(p.read_text().splitlines(), 1):
        parts = line.split()
        if not parts:
            continue
        if len(parts) != 9:
            raise ConfigError(f"{p}:{n}: expected 'class x1 y1 x2 y2 x3 y3 x4 y4', got {len(parts)} fields")
        try:
            cls, vals = int(float(parts[0])), np.array([float(v) for v in parts[1:]])
        except ValueError:
            raise ConfigError(f"{p}:{n}: not numbers: {line.strip()[:80]!r}") from None
        if not np.all(np.isfinite(vals)) or np.any(vals < -0.5) or np.any(vals > 1.5):
            raise ConfigError(f"{p}:{n}: corners must be normalised by the image size (0-1)")
        if cls == 0:
            out.append(obb_from_corners(vals.reshape(4, 2) * np.array([width, height])))
    return out


@dataclass
class Dataset:
    """Image paths and their labels, split into ``train`` and ``val`` index lists."""

    images: list[Path]
    labels: list[Path]
    train: list[int]
    val: list[int]

    def load(self, i: int) -> tuple[np.ndarray, list[OBB]]:
        """Image ``i`` (BGR uint8) and its boxes.

        Raises:
            ConfigError: an unreadable image.
        """
        img = cv2.imread(str(self.images[i]), cv2.IMREAD_COLOR)
        if img is None:
            raise ConfigError(f"{self.images[i]}: cannot read the image")
        return img, read_label(self.labels[i], img.shape[1], img.shape[0])


def open_dataset(root: str | Path, val_fraction: float = 0.25, seed: int = 0) -> Dataset:
    """Index a YOLO-OBB folder (flat or train/val).

    Raises:
        ConfigError: no ``images/`` folder, or no images in it.
    """
    r = Path(root)
    if file_kind(r / "images", "--data") != "folder":
        raise ConfigError(f"--data {root}: no images/ folder (expected DIR/images/*.png and DIR/labels/*.txt)")
    images, labels, train, val = [], [], [], []
    subs = [s for s in ("train", "val") if (r / "images" / s).is_dir()]
    for sub in subs or [""]:
        files = sorted(f for f in (r / "images" / sub).iterdir() if f.suffix.lower() in IMAGE_EXT)
        for f in files:
            idx = len(images)
            images.append(f)
            labels.append(r / "labels" / sub / (f.stem + ".txt"))
            (val if sub == "val" else train).append(idx)
    if not images:
        raise ConfigError(f"--data {root}: no images under images/ ({', '.join(IMAGE_EXT)})")
    if not subs:
        order = np.random.default_rng(seed).permutation(len(images))
        n_val = int(round(len(images) * val_fraction))
        val, train = sorted(order[:n_val].tolist()), sorted(order[n_val:].tolist())
    return Dataset(images, labels, train, val)
