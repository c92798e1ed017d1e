"""Detection figures: OBB IoU, average precision (mAP50, mAP50-95), centre and angle errors.

Every image holds one target (class 0). A detection matches when its IoU with the target is at
least the threshold; AP is the area under the all-point interpolated precision-recall curve of
the detections ranked by score (the VOC/COCO rule), averaged over IoU 0.50:0.05:0.95 for mAP50-95.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import cv2
import numpy as np

from ..transforms import wrap_angle
from .obb import OBB

IOU_THRESHOLDS = np.round(np.arange(0.50, 0.951, 0.05), 2)
#: px: an image whose target is missed or found farther than this from its centre is *off*.
OFF_PX = 3.0


def obb_iou(a: OBB, b: OBB) -> float:
    """Intersection over union of two oriented boxes."""
    pa, pb = a.corners().astype(np.float32), b.corners().astype(np.float32)
    inter, _ = cv2.intersectConvexConvex(pa, pb)
    union = a.w * a.h + b.w * b.h - inter
    return float(inter / union) if union > 0 else 0.0


def average_precision(scores: Sequence[float], ious: Sequence[float], n_targets: int, threshold: float) -> float:
    """AP at one IoU threshold: ``scores`` and ``ious`` (with its image's target) per detection."""
    if n_targets == 0:
        return float("nan")
    if len(scores) == 0:
        return 0.0
    order = np.argsort(-np.asarray(scores), kind="stable")
    tp = (np.asarray(ious)[order] >= threshold).astype(float)
    ctp, cfp = np.cumsum(tp), np.cumsum(1 - tp)
    recall = ctp / n_targets
    precision = ctp / np.maximum(ctp + cfp, 1e-12)
    mrec = np.concatenate([[0.0], recall, [1.0]])
    mpre = np.concatenate([[1.0], precision, [0.0]])
    mpre = np.maximum.accumulate(mpre[::-1])[::-1]
    idx = np.nonzero(mrec[1:] != mrec[:-1])[0]
    return float(np.sum((mrec[idx + 1] - mrec[idx]) * mpre[idx + 1]))


@dataclass
class Evaluation:
    """Per-image records and the figures over them."""

    truths: list[OBB | None] = field(default_factory=list)
    detections: list[OBB | None] = field(default_factory=list)
    seconds: list[float] = field(default_factory=list)
    period: float = np.pi

    def add(self, truth: OBB | None, det: OBB | None, seconds: float) -> None:
        self.truths.append(truth)
        self.detections.append(det)
        self.seconds.append(seconds)

    def errors(self) -> list[tuple[float, float] | None]:
        """Per image with a target: the centre error (px) and angle error (deg, modulo
        ``period``) of its detection, whatever it overlaps (a detection of another object has the
        error of its distance to the target), or None when nothing was detected."""
        out: list[tuple[float, float] | None] = []
        for t, d in zip(self.truths, self.detections):
            if t is None:
                continue
            out.append(None if d is None else (float(np.hypot(d.cx - t.cx, d.cy - t.cy)),
                                               float(abs(np.rad2deg(wrap_angle(d.angle - t.angle, self.period))))))
        return out

    def summary(self) -> dict[str, float | int | None]:
        """mAP50, mAP50-95, detection rate (IoU ≥ 0.5), centre error (px) and angle error (deg)
        median and p95 over the detected targets (``centre_px_*``, ``angle_deg_*``), the same
        over every detection of a target image, wrong objects included (``*_all``: the tail a
        closed loop meets), the images ``off`` (target missed or found more than :data:`OFF_PX`
        from its centre), median latency (ms), counts."""
        n_t = sum(t is not None for t in self.truths)
        scores, ious, cerr, aerr = [], [], [], []
        hits = 0
        for t, d in zip(self.truths, self.detections):
            if d is None:
                continue
            iou = obb_iou(t, d) if t is not None else 0.0
            scores.append(d.score)
            ious.append(iou)
            if t is not None and iou >= 0.5:
                hits += 1
                cerr.append(float(np.hypot(d.cx - t.cx, d.cy - t.cy)))
                aerr.append(float(abs(np.rad2deg(wrap_angle(d.angle - t.angle, self.period)))))
        errs = self.errors()
        found = [e for e in errs if e is not None]
        aps = [average_precision(scores, ious, n_t, th) for th in IOU_THRESHOLDS]
        q = lambda v, p: float(np.percentile(v, p)) if v else None  # noqa: E731
        return {"images": len(self.truths), "targets": n_t, "detections": len(scores),
                "detection_rate": hits / n_t if n_t else None,
                "mAP50": aps[0], "mAP50_95": float(np.mean(aps)),
                "centre_px_median": q(cerr, 50), "centre_px_p95": q(cerr, 95),
                "angle_deg_median": q(aerr, 50), "angle_deg_p95": q(aerr, 95),
                "centre_px_p95_all": q([e[0] for e in found], 95), "centre_px_max_all": max((e[0] for e in found), default=None),
                "angle_deg_p95_all": q([e[1] for e in found], 95),
                "off": sum(e is None or e[0] > OFF_PX for e in errs), "off_px": OFF_PX,
                "latency_ms_median": float(np.median(self.seconds) * 1e3) if self.seconds else None}
