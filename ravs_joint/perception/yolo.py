"""An Ultralytics YOLO-OBB model (YOLOv8/11-OBB) as a detector (``pip install ravs-joint[yolo]``).

Two ways to run a model file:

- ``.pt`` (an Ultralytics checkpoint, e.g. ``best.pt``): Ultralytics' own predictor (its
  letterbox, rotated NMS and box scaling);
- ``.onnx`` (its export, ``yolo export format=onnx``): onnxruntime alone, no Ultralytics: the
  letterbox, the decoding of the output ``(1, 4 + nc + 1, N)`` (``cx, cy, w, h`` in input px, the
  class scores, the angle in rad) and the rotated NMS (probabilistic IoU, the fast NMS
  Ultralytics uses) are done here in numpy, the same steps as Ultralytics', so both files of one
  model give the same boxes.

Class 0 is the target. The candidates of class 0 are chosen as the cnn chooses its own: the best
score, or, with a previous detection (``track``), the best score times a Gaussian consistency
weight on the distance to the previous centre, its scale ``gate`` times the previous long side.

With ``refine`` (a ravs-joint weights file, or a task name with shipped weights such as ``dsub``),
YOLO detects and chooses the candidate, and the cnn's refiner (:meth:`.cnn.CnnDetector.refine`,
run on the canonical crop at that box with the cnn's own tolerance settings) gives the box that
is returned, with YOLO's score: the precision is then the refiner's, not YOLO's. If the refiner's
presence is below the cnn's presence threshold, YOLO's own box is returned. While tracking
(``track`` and a previous detection), a frame is refined from the previous detection directly, as
the cnn tracks, and YOLO runs again only when the refiner's presence drops below that threshold
(or its box leaves the image): the refiner's crop is centred on the previous box, which moves a
few px between frames, so it sees the same object YOLO chose, and its presence is the test that
it still does; YOLO (a 320 px YOLOv8n-OBB: 20-140 ms a frame on one CPU thread here, by the
host's load, against about 2 ms for a tracked refine) then runs on a cold frame only.

Angle convention: the long axis (``w ≥ h``), from +u toward +v, wrapped to [−π/2, π/2)
(:meth:`.obb.OBB.make` normalizes Ultralytics' ``xywhr``).
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from ..config import Params, at_least, boolean, optional, param, positive, refuse_folder
from ..errors import ConfigError
from . import yolo_deps
from .image import ImageDetector
from .obb import OBB

PAD = 114          # grey level of the letterbox border (Ultralytics')
MAX_WH = 7680.0    # px: the class offset that keeps NMS per class (Ultralytics')
MAX_NMS = 30000    # candidates into NMS at most (Ultralytics')


def _fraction(value: Any, where: str) -> float:
    v = positive(value, where)
    if v >= 1.0:
        raise ConfigError(f"{where}: expected a value in (0, 1), got {value!r}")
    return v


def _refine_value(value: Any, where: str) -> str:
    """A ``refine`` value: a non-empty string (a weights file or a task name, resolved by the detector)."""
    if isinstance(value, Path):
        value = str(value)
    if not isinstance(value, str) or not value.strip():
        raise ConfigError(f"{where}: expected a ravs-joint weights file or a task name with shipped weights "
                          f"(e.g. dsub), got {value!r}")
    return value


def refiner_weights(value: str, where: str = "detector.yolo.refine") -> Path:
    """The weights file a ``refine`` value names: an existing file, or the weights shipped for a task
    name (:func:`..perception.shipped_weights`).

    Raises:
        ConfigError: neither (one line, naming the shipped ones).
    """
    from . import WEIGHTS_DIR, shipped_weights

    p = Path(value).expanduser()
    if p.is_file():
        if model_kind(p) is not None:
            raise ConfigError(f"{where}: {value} is a YOLO model; give ravs-joint cnn weights or a task name (e.g. dsub)")
        return p
    refuse_folder(p, where, (".pt",))
    shipped = shipped_weights(value) if "/" not in value and "\\" not in value and not value.endswith(".pt") else None
    if shipped is None:
        known = ", ".join(sorted(q.stem for q in WEIGHTS_DIR.glob("*.pt"))) or "none"
        raise ConfigError(f"{where}: {value!r} is neither a weights file nor a task with shipped weights (shipped: {known})")
    return shipped


@dataclass(frozen=True)
class YoloParams(Params):
    """Attributes: ``conf`` the lowest class-0 score of a candidate (0-1); ``iou`` the
    probabilistic-IoU above which NMS drops the lower-scored of two boxes (0-1); ``imgsz`` (px) the
    square network input, None for the model's own (a fixed ONNX input, the checkpoint's
    training size, else 640); ``track`` choose among the candidates by consistency with the previous
    detection; ``gate`` the scale of that consistency weight, in units of the previous long
    side; ``tta`` also run the model on the image mirrored left-right and average the chosen box
    with its mirror's (centre, sides, doubled angle), twice the time; ``refine`` None, or a
    ravs-joint weights file or a task name with shipped weights (``dsub``): the cnn refiner of
    those weights polishes the chosen box (module docstring: the precision is then the
    refiner's, YOLO gives the detection and the candidate choice; while tracking, frames are
    refined from the previous detection and YOLO runs only when the refiner's presence drops)."""

    SECTION = "detector.yolo"

    conf: float = param(0.25, _fraction)
    iou: float = param(0.7, _fraction)
    imgsz: int | None = param(None, optional(at_least(32)))
    track: bool = param(True, boolean)
    gate: float = param(1.0, positive)
    tta: bool = param(False, boolean)
    refine: str | None = param(None, optional(_refine_value))


def model_kind(path: str | Path) -> str | None:
    """``"onnx"`` for a ``.onnx`` file, ``"pt"`` for an Ultralytics checkpoint (a PyTorch archive
    whose pickle names ``ultralytics``), None for anything else (e.g. ravs-joint's own weights)."""
    p = Path(path)
    if p.suffix.lower() == ".onnx":
        return "onnx"
    if not p.is_file():
        return None
    try:
        with zipfile.ZipFile(p) as z:
            pkl = [n for n in z.namelist() if n.endswith("data.pkl")]
            return "pt" if pkl and b"ultralytics" in z.read(pkl[0]) else None
    except (zipfile.BadZipFile, OSError, KeyError):
        return None


def letterbox(image: np.ndarray, size: int) -> tuple[np.ndarray, float, tuple[int, int]]:
    """Ultralytics' letterbox of a BGR image to ``size``×``size`` px: the network input (1, 3,
    size, size) float32 RGB in [0, 1], the scale (input px per image px) and the left and top pad (px)."""
    h, w = image.shape[:2]
    r = min(size / h, size / w)
    nw, nh = int(round(w * r)), int(round(h * r))
    dw, dh = (size - nw) / 2, (size - nh) / 2
    resized = cv2.resize(image, (nw, nh), interpolation=cv2.INTER_LINEAR) if (nw, nh) != (w, h) else image
    top, bottom = int(round(dh - 0.1)), int(round(dh + 0.1))
    left, right = int(round(dw - 0.1)), int(round(dw + 0.1))
    boxed = cv2.copyMakeBorder(resized, top, bottom, left, right, cv2.BORDER_CONSTANT, value=(PAD, PAD, PAD))
    x = boxed[..., ::-1].transpose(2, 0, 1)[None].astype(np.float32) / 255.0
    return np.ascontiguousarray(x), r, (left, top)


def _covariance(b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The Gaussian covariance terms (a, b, c) of boxes ``b`` (n, 5: cx, cy, w, h, angle rad)."""
    a, bb = b[:, 2] ** 2 / 12.0, b[:, 3] ** 2 / 12.0
    c, s = np.cos(b[:, 4]), np.sin(b[:, 4])
    return a * c ** 2 + bb * s ** 2, a * s ** 2 + bb * c ** 2, (a - bb) * c * s


def probiou(b1: np.ndarray, b2: np.ndarray, eps: float = 1e-7) -> np.ndarray:
    """The probabilistic IoU (1 − Hellinger distance of the boxes' Gaussians) of every pair of
    ``b1`` (n, 5) and ``b2`` (m, 5) (cx, cy, w, h px, angle rad): (n, m)."""
    x1, y1 = b1[:, None, 0], b1[:, None, 1]
    x2, y2 = b2[None, :, 0], b2[None, :, 1]
    a1, bb1, c1 = (t[:, None] for t in _covariance(b1))
    a2, bb2, c2 = (t[None, :] for t in _covariance(b2))
    den = (a1 + a2) * (bb1 + bb2) - (c1 + c2) ** 2
    t1 = ((a1 + a2) * (y1 - y2) ** 2 + (bb1 + bb2) * (x1 - x2) ** 2) / (den + eps) * 0.25
    t2 = ((c1 + c2) * (x2 - x1) * (y1 - y2)) / (den + eps) * 0.5
    det = np.sqrt(np.clip(a1 * bb1 - c1 ** 2, 0, None) * np.clip(a2 * bb2 - c2 ** 2, 0, None))
    t3 = np.log(den / (4 * det + eps) + eps) * 0.5
    bd = np.clip(t1 + t2 + t3, eps, 100.0)
    return 1.0 - np.sqrt(1.0 - np.exp(-bd) + eps)


def rotated_nms(boxes: np.ndarray, scores: np.ndarray, iou: float) -> np.ndarray:
    """Indices of the boxes (n, 5) kept, best score first: Ultralytics' fast NMS (a box is dropped
    when any higher-scored box overlaps it by more than ``iou`` in probabilistic IoU)."""
    if len(boxes) == 0:
        return np.zeros(0, dtype=int)
    order = np.argsort(-scores, kind="stable")
    b = boxes[order]
    m = np.triu(probiou(b, b), k=1)
    return order[m.max(axis=0) < iou]


def decode(out: np.ndarray, conf: float, iou: float) -> np.ndarray:
    """The candidates of class 0 in an OBB model's raw output ``out`` (4 + nc + 1, N) after NMS:
    (k, 6) ``cx, cy, w, h`` (input px), angle (rad), score, best first."""
    nc = out.shape[0] - 5
    x = out.T.astype(np.float64)
    cls_scores = x[:, 4:4 + nc]
    j = cls_scores.argmax(axis=1)
    score = cls_scores[np.arange(len(x)), j]
    keep = score > conf
    x, j, score = x[keep], j[keep], score[keep]
    if len(x) > MAX_NMS:
        top = np.argsort(-score, kind="stable")[:MAX_NMS]
        x, j, score = x[top], j[top], score[top]
    boxes = np.concatenate([x[:, :2] + j[:, None] * MAX_WH, x[:, 2:4], x[:, -1:]], axis=1)
    k = rotated_nms(boxes, score, iou)
    k = k[j[k] == 0]
    return np.concatenate([x[k, :4], x[k, -1:], score[k, None]], axis=1)


def _session(path: Path, threads: int | None):
    """An onnxruntime session on the CPU (``threads`` intra-op threads; None: onnxruntime's choice)."""
    ort = yolo_deps.onnxruntime()
    opts = ort.SessionOptions()
    if threads is not None:
        opts.intra_op_num_threads = threads
        opts.inter_op_num_threads = 1
    opts.log_severity_level = 3
    try:
        return ort.InferenceSession(str(path), sess_options=opts, providers=["CPUExecutionProvider"])
    except Exception as exc:  # noqa: BLE001 - onnxruntime raises its own types for a bad file
        raise ConfigError(f"yolo model {path}: onnxruntime cannot load it ({str(exc).splitlines()[0][:100]})") from None


class YoloDetector(ImageDetector):
    """``detect(image) -> OBB | None`` with an Ultralytics OBB model (module docstring)."""

    kind = "yolo"

    def __init__(self, model: str | Path, params: YoloParams | None = None, threads: int | None = 1) -> None:
        """Args:
            model: an Ultralytics OBB checkpoint (``.pt``) or its ONNX export (``.onnx``).
            params: the settings (default :class:`YoloParams`).
            threads: torch or onnxruntime threads while detecting (None: the library's choice).

        Raises:
            ConfigError: no such file, not a YOLO OBB model, or its package missing
                (``pip install ravs-joint[yolo]``).
        """
        super().__init__()
        p = Path(model)
        refuse_folder(p, "yolo model", (".pt", ".onnx"))
        if not p.is_file():
            raise ConfigError(f"yolo model {model}: no such file")
        kind = model_kind(p)
        if kind is None:
            raise ConfigError(f"yolo model {model}: not an Ultralytics checkpoint (.pt) or an ONNX export (.onnx)")
        self.params = params or YoloParams()
        self.model, self.backend, self.threads = str(model), kind, threads
        if kind == "onnx":
            self._sess = _session(p, threads)
            inp = self._sess.get_inputs()[0]
            meta = self._sess.get_modelmeta().custom_metadata_map
            if meta.get("task", "obb") != "obb" or len(inp.shape) != 4:
                raise ConfigError(f"yolo model {model}: not an OBB model (task {meta.get('task')!r}, input {inp.shape})")
            fixed = inp.shape[2] if isinstance(inp.shape[2], int) else None
            if fixed is not None and self.params.imgsz not in (None, fixed):
                raise ConfigError(f"detector.yolo.imgsz: {self.params.imgsz} px, but {model} takes {fixed} px inputs "
                                  f"(export it again at that size, or leave imgsz unset)")
            self.imgsz = int(self.params.imgsz or fixed or 640)
            self._input = inp.name
        else:
            ultra = yolo_deps.ultralytics()
            import torch

            if threads is not None:
                torch.set_num_threads(threads)
            try:
                self._yolo = ultra.YOLO(str(p), task="obb")
            except Exception as exc:  # noqa: BLE001 - a checkpoint Ultralytics cannot read is the user's input
                raise ConfigError(f"yolo model {model}: ultralytics cannot load it ({str(exc).splitlines()[0][:100]})") from None
            if getattr(self._yolo, "task", "obb") != "obb":
                raise ConfigError(f"yolo model {model}: a '{self._yolo.task}' model, not an OBB one")
            trained = (getattr(self._yolo, "overrides", None) or {}).get("imgsz")
            trained = trained if isinstance(trained, int) else None
            self.imgsz = int(self.params.imgsz or trained or 640)
        self.refiner = None
        if self.params.refine is not None:
            from .cnn import CnnDetector

            self.refiner = CnnDetector(refiner_weights(self.params.refine), threads=1)
        self._score = 1.0          # YOLO's score of the last box it chose (a tracked frame keeps it)

    def settings(self) -> dict[str, Any]:
        """The effective ``detector.yolo`` settings (``imgsz`` resolved, ``refine`` the refiner's
        weights file, a task name resolved to its shipped file) and ``threads``, for run.json; given
        back as the section, they build the same detector."""
        out = {**self.params.as_config(), "imgsz": self.imgsz, "threads": self.threads}
        if self.refiner is not None:
            out["refine"] = self.refiner.weights       # the weights file a task name resolved to
        return out

    def candidates(self, image: np.ndarray) -> np.ndarray:
        """Class-0 candidates in a checked BGR image, (k, 6) ``cx, cy, w, h`` (px), angle (rad), score, best first."""
        return self._candidates(image)

    def _mirrored(self, image: np.ndarray) -> np.ndarray:
        """The candidates of the image mirrored left-right, mapped back into the image."""
        c = self._candidates(np.ascontiguousarray(image[:, ::-1]))
        c[:, 0] = image.shape[1] - 1 - c[:, 0]
        c[:, 4] = -c[:, 4]
        return c

    def _candidates(self, image: np.ndarray) -> np.ndarray:
        P = self.params
        if self.backend == "onnx":
            x, r, (left, top) = letterbox(image, self.imgsz)
            out = self._sess.run(None, {self._input: x})[0][0]
            c = decode(out, P.conf, P.iou)
            c[:, 0] = (c[:, 0] - left) / r
            c[:, 1] = (c[:, 1] - top) / r
            c[:, 2:4] /= r
            return c
        res = self._yolo.predict(image, imgsz=self.imgsz, conf=P.conf, iou=P.iou, device="cpu",
                                   rect=False, verbose=False)[0]   # square input, as the ONNX export
        if res.obb is None or len(res.obb) == 0:
            return np.zeros((0, 6))
        xywhr = res.obb.xywhr.cpu().numpy().astype(np.float64)
        conf = res.obb.conf.cpu().numpy().astype(np.float64)
        cls = res.obb.cls.cpu().numpy()
        keep = cls == 0
        return np.concatenate([xywhr[keep], conf[keep, None]], axis=1)

    def _detect(self, img: np.ndarray) -> OBB | None:
        if self.refiner is None:
            return self._yolo_box(img)
        from .pyramid import Pyramid

        cnn, prev = self.refiner, self._prev
        C = cnn.params
        pyr = Pyramid(img, local=True)
        if self.params.track and prev is not None:
            # tracked: refine from the previous detection, as the cnn does; YOLO only when it is lost
            obb = cnn.follow(pyr, img, prev)
            if obb is not None:
                return OBB.make(obb.cx, obb.cy, obb.w, obb.h, obb.angle, self._score)
        box = self._yolo_box(img)
        if box is None:
            return None
        self._score = box.score
        # a cold frame: the cnn's own cold settings (no tta, its tolerance)
        obb, pres = cnn.polish(pyr, box.cx, box.cy, box.angle, box.w, box.h)
        if pres < C.presence or not cnn._inside(obb, img):
            return box
        return OBB.make(obb.cx, obb.cy, obb.w, obb.h, obb.angle, box.score)

    def _yolo_box(self, img: np.ndarray) -> OBB | None:
        """YOLO's own choice: the best candidate (by score and consistency), with ``tta`` its mirror's average."""
        c = self.candidates(img)
        if len(c) == 0:
            return None
        weight = c[:, 5].copy()
        prev = self._prev
        if self.params.track and prev is not None:
            gate = self.params.gate * max(prev.w, 1.0)
            weight *= np.exp(-0.5 * ((c[:, 0] - prev.cx) ** 2 + (c[:, 1] - prev.cy) ** 2) / gate ** 2)
        best = c[int(np.argmax(weight))]
        obb = OBB.make(*best[:5], score=float(best[5]))
        if self.params.tta:
            m = self._mirrored(img)
            if len(m):
                d = np.hypot(m[:, 0] - obb.cx, m[:, 1] - obb.cy)
                k = int(np.argmin(d))
                if d[k] < 0.5 * obb.h:
                    o = OBB.make(*m[k, :5], score=float(m[k, 5]))
                    a = 0.5 * np.arctan2(np.sin(2 * obb.angle) + np.sin(2 * o.angle), np.cos(2 * obb.angle) + np.cos(2 * o.angle))
                    obb = OBB.make(0.5 * (obb.cx + o.cx), 0.5 * (obb.cy + o.cy), 0.5 * (obb.w + o.w), 0.5 * (obb.h + o.h),
                                   a, obb.score)
        return obb
