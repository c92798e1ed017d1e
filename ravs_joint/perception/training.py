"""Training the two-stage OBB network (:mod:`.cnn`) from examples, whatever their origin.

A *source* yields examples for both stages:

- locator examples: a 96×128 uint8 input and the targets in it, ``(u, v, φ, w, h)`` in input px;
- refiner examples: a 96×96 canonical crop and its target ``(x, y, δ, w, h)`` in crop px, or
  None for a crop without the target (a look-alike, the table).

:class:`FolderSource` makes them from labelled images (a YOLO-OBB folder: a user's own photos or
an export), with the augmentation the prototypes found to matter: exact rotations of the whole
image for the locator, and crops from perturbed guesses (what the refiner meets at run time)
through the very crop function the detector uses. The rendered source of :mod:`ravs_joint.sim.datasets`
draws them from the renderer instead.

Losses: CenterNet focal loss on the locator heatmap with L1 on angle code and log size at the
centre; for the refiner, L1 on the soft-argmax position (px), cross-entropy of the heatmap against
a Gaussian, L1 on the pooled angle code and log sizes, and a presence BCE.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Protocol, Sequence

import cv2
import numpy as np
import torch
import torch.nn.functional as F

from ..transforms import wrap_angle
from .cnn import CROP, LOC_SIZE, STRIDE, LocatorNet, Pyramid, RefinerNet, cell_centres, crop_affine, letterbox, \
    letterbox_affine, save_weights, soft_readout, to_tensor
from ..progress import progress_bar
from .obb import OBB

LocExample = tuple[np.ndarray, list[tuple[float, float, float, float, float]]]
RefExample = tuple[np.ndarray, "tuple[float, float, float, float, float] | None"]


class Source(Protocol):
    """Anything that yields training examples."""

    def locator_examples(self, rng: np.random.Generator, n: int) -> list[LocExample]: ...

    def refiner_examples(self, rng: np.random.Generator, n: int) -> list[RefExample]: ...


# ----------------------------------------------------------------------------- augmentation
def photometric(img: np.ndarray, rng: np.random.Generator, strength: float = 1.0) -> np.ndarray:
    """Brightness, contrast, per-channel gain, blur and noise jitter (uint8 in, uint8 out)."""
    f = img.astype(np.float32)
    gain = rng.uniform(1 - 0.3 * strength, 1 + 0.3 * strength) * rng.uniform(1 - 0.08 * strength, 1 + 0.08 * strength, 3)
    mean = f.mean((0, 1))
    f = (f - mean) * rng.uniform(1 - 0.25 * strength, 1 + 0.2 * strength) + mean
    f = f * gain.astype(np.float32) + rng.uniform(-12, 12) * strength
    if rng.random() < 0.25 * strength:
        f = cv2.GaussianBlur(f, (0, 0), rng.uniform(0.3, 1.0))
    if rng.random() < 0.5:
        f += rng.normal(0, rng.uniform(0.5, 4.0) * strength, f.shape).astype(np.float32)
    return np.clip(f, 0, 255).astype(np.uint8)


def perturbed_guess(obb: OBB, rng: np.random.Generator, fine: bool) -> tuple[float, float, float, float]:
    """A guess ``(cx, cy, angle, w)`` around ``obb``: a locator's error (coarse) or a first pass's (fine)."""
    if fine:
        d, a, s = 0.015, np.deg2rad(0.8), 0.03
    else:
        d, a, s = 0.10, np.deg2rad(6.0), 0.12
    cx = obb.cx + rng.normal(0, d) * obb.w
    cy = obb.cy + rng.normal(0, d) * obb.w
    ang = obb.angle + rng.normal(0, a) + (np.pi if rng.random() < 0.5 else 0.0)
    return cx, cy, ang, obb.w * float(np.exp(rng.normal(0, s)))


def crop_target(A: np.ndarray, obb: OBB, guess_angle: float) -> tuple[float, float, float, float, float]:
    """The refiner target ``(x, y, δ, w, h)`` (crop px, rad) of ``obb`` in the crop ``A`` (2, 3)."""
    x, y = A @ np.array([obb.cx, obb.cy, 1.0])
    s = float(np.sqrt(abs(np.linalg.det(A[:, :2]))))
    return float(x), float(y), float(wrap_angle(obb.angle - guess_angle, np.pi)), obb.w * s, obb.h * s


# ----------------------------------------------------------------------------- folder source
@dataclass
class FolderSource:
    """Examples from labelled images (every OBB a target); ``images`` (H, W, 3) uint8 with ``labels``."""

    images: Sequence[np.ndarray]
    labels: Sequence[Sequence[OBB]]
    augment: bool = True
    _pyr: dict[int, Pyramid] = field(default_factory=dict)

    def _pyramid(self, i: int) -> Pyramid:
        if i not in self._pyr:
            self._pyr[i] = Pyramid(self.images[i])
        return self._pyr[i]

    def locator_examples(self, rng: np.random.Generator, n: int) -> list[LocExample]:
        out = []
        for _ in range(n):
            i = int(rng.integers(len(self.images)))
            out.append(locator_example(self.images[i], self.labels[i], rng, self.augment))
        return out

    def refiner_examples(self, rng: np.random.Generator, n: int) -> list[RefExample]:
        out: list[RefExample] = []
        for _ in range(n):
            i = int(rng.integers(len(self.images)))
            img, labels = self.images[i], self.labels[i]
            if not labels:
                continue
            pyr = self._pyramid(i)
            obb = labels[int(rng.integers(len(labels)))]
            if rng.random() < 0.15:     # a crop beside the target: teaches presence
                h, w = img.shape[:2]
                for _ in range(10):
                    cx, cy = rng.uniform(0, w), rng.uniform(0, h)
                    if all(np.hypot(cx - o.cx, cy - o.cy) > 0.7 * o.w for o in labels):
                        break
                A = crop_affine(cx, cy, rng.uniform(-np.pi, np.pi), obb.w * float(np.exp(rng.normal(0, 0.2))))
                out.append((photometric(pyr.crop(A), rng, 0.7 if self.augment else 0.0), None))
                continue
            g = perturbed_guess(obb, rng, fine=rng.random() < 0.4)
            A = crop_affine(*g)
            crop = pyr.crop(A)
            out.append((photometric(crop, rng, 0.7) if self.augment else crop, crop_target(A, obb, g[2])))
        return out


def locator_example(img: np.ndarray, labels: Sequence[OBB], rng: np.random.Generator, augment: bool = True) -> LocExample:
    """The locator input of ``img`` (letterboxed; turned by any angle, rescaled and shifted when
    ``augment``) and its targets in input px."""
    h, w = img.shape[:2]
    A = letterbox_affine(w, h)
    if augment:
        s0 = A[0, 0] * rng.uniform(0.8, 1.25)
        # area-resample to the final scale first, then an exact rotation at unit scale
        nw, nh = max(8, int(round(w * s0))), max(8, int(round(h * s0)))
        small = cv2.resize(img, (nw, nh), interpolation=cv2.INTER_AREA)
        sx, sy = nw / w, nh / h
        S = np.array([[sx, 0, 0.5 * sx - 0.5], [0, sy, 0.5 * sy - 0.5], [0, 0, 1.0]])
        th = rng.uniform(-np.pi, np.pi)
        c, s = np.cos(th), np.sin(th)
        centre = np.array([(nw - 1) / 2, (nh - 1) / 2])
        t = np.array([(LOC_SIZE[1] - 1) / 2, (LOC_SIZE[0] - 1) / 2]) + rng.uniform(-0.15, 0.15, 2) * np.array(LOC_SIZE[::-1])
        R = np.array([[c, -s], [s, c]])
        M = np.vstack([np.column_stack([R, t - R @ centre]), [0, 0, 1]])
        full = M @ S
        inp = cv2.warpAffine(small, M[:2], (LOC_SIZE[1], LOC_SIZE[0]), flags=cv2.INTER_LINEAR,
                             borderMode=int(rng.choice([cv2.BORDER_REFLECT, cv2.BORDER_CONSTANT])))
        inp = photometric(inp, rng)
        A, dth = full[:2], th
    else:
        inp, A = letterbox(img)
        dth = 0.0
    k = float(np.sqrt(abs(np.linalg.det(A[:, :2]))))
    targets = []
    for o in labels:
        u, v = A @ np.array([o.cx, o.cy, 1.0])
        targets.append((float(u), float(v), float(wrap_angle(o.angle + dth, np.pi)), o.w * k, o.h * k))
    return inp, targets


# ----------------------------------------------------------------------------- tensors and losses
def _locator_targets(examples: Sequence[LocExample]) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    h, w = LOC_SIZE[0] // STRIDE, LOC_SIZE[1] // STRIDE
    xs, ys = cell_centres(h, w)
    heat = np.zeros((len(examples), h, w), np.float32)
    reg = np.zeros((len(examples), 4, h, w), np.float32)
    mask = np.zeros((len(examples), h, w), np.float32)
    for n, (_, targets) in enumerate(examples):
        for (u, v, phi, ow, oh) in targets:
            sigma = max(1.0, 0.08 * ow / STRIDE) * STRIDE
            g = np.exp(-((xs[None, :] - u) ** 2 + (ys[:, None] - v) ** 2) / (2 * sigma ** 2))
            heat[n] = np.maximum(heat[n], g)
            j, i = int(np.clip(np.floor(u / STRIDE), 0, w - 1)), int(np.clip(np.floor(v / STRIDE), 0, h - 1))
            if 0 <= u < LOC_SIZE[1] and 0 <= v < LOC_SIZE[0]:
                heat[n, i, j] = 1.0
                sl = (slice(max(i - 1, 0), i + 2), slice(max(j - 1, 0), j + 2))
                reg[n, :, sl[0], sl[1]] = np.array([np.cos(2 * phi), np.sin(2 * phi), np.log(ow / LOC_SIZE[1]),
                                                    np.log(max(oh, 1e-3) / LOC_SIZE[1])], np.float32)[:, None, None]
                mask[n][sl] = 1.0
    x = to_tensor(np.stack([e[0] for e in examples]))
    return x, torch.from_numpy(heat), torch.from_numpy(reg), torch.from_numpy(mask)


def locator_loss(out: torch.Tensor, heat: torch.Tensor, reg: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Focal heatmap loss (CenterNet, α 2, β 4) plus L1 on angle code and log sizes at the centre."""
    p = torch.sigmoid(out[:, 0]).clamp(1e-4, 1 - 1e-4)
    pos = heat.eq(1.0).float()
    pos_l = -((1 - p) ** 2) * torch.log(p) * pos
    neg_l = -((1 - heat) ** 4) * (p ** 2) * torch.log(1 - p) * (1 - pos)
    npos = pos.sum().clamp(min=1.0)
    focal = (pos_l.sum() + neg_l.sum()) / npos
    m = mask[:, None]
    l1 = (torch.abs(out[:, 1:5] - reg) * m).sum() / (m.sum() * 4).clamp(min=1.0)
    return focal + 2.0 * l1


def _refiner_targets(examples: Sequence[RefExample]) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    t = np.zeros((len(examples), 6), np.float32)
    for n, (_, tgt) in enumerate(examples):
        if tgt is not None:
            x, y, d, w, h = tgt
            t[n] = (x, y, d, np.log(w / CROP), np.log(max(h, 1e-3) / CROP), 1.0)
    x = to_tensor(np.stack([e[0] for e in examples]))
    tt = torch.from_numpy(t)
    return x, tt, tt[:, 5]


def refiner_loss(out: torch.Tensor, t: torch.Tensor, present: torch.Tensor) -> tuple[torch.Tensor, dict[str, float]]:
    """Soft-argmax L1 (crop px), heatmap cross-entropy to a Gaussian (σ 1 cell), pooled angle
    code and log-size L1, presence BCE."""
    r = soft_readout(out)
    m = present
    npos = m.sum().clamp(min=1.0)
    pos_err = (torch.abs(r["x"] - t[:, 0]) + torch.abs(r["y"] - t[:, 1])) * m
    n, _, h, w = out.shape
    xs = torch.arange(w, dtype=out.dtype) * STRIDE + (STRIDE - 1) / 2.0
    ys = torch.arange(h, dtype=out.dtype) * STRIDE + (STRIDE - 1) / 2.0
    g = torch.exp(-((xs[None, None, :] - t[:, 0, None, None]) ** 2 + (ys[None, :, None] - t[:, 1, None, None]) ** 2)
                  / (2 * STRIDE ** 2))
    g = g / g.sum((1, 2), keepdim=True).clamp(min=1e-9)
    logp = torch.log_softmax(out[:, 0].reshape(n, -1), 1).reshape(n, h, w)
    ce = -(g * logp).sum((1, 2)) * m
    code_t = torch.stack([torch.cos(2 * t[:, 2]), torch.sin(2 * t[:, 2])], 1)
    ang = torch.abs(r["code"] - code_t).sum(1) * m
    size = (torch.abs(torch.log(r["w"] / CROP) - t[:, 3]) + torch.abs(torch.log(r["h"] / CROP) - t[:, 4])) * m
    bce = F.binary_cross_entropy_with_logits(r["presence"], present)
    loss = (pos_err.sum() + 0.05 * ce.sum() + 20.0 * ang.sum() + 20.0 * size.sum()) / npos + bce
    with torch.no_grad():
        stats = {"px": float(pos_err.sum() / npos / 2), "deg": float(np.rad2deg(float(ang.sum() / npos) / 2.0))}
    return loss, stats


# ----------------------------------------------------------------------------- the loop
@dataclass(frozen=True)
class TrainParams:
    """Attributes: ``epochs``, ``batch``, ``lr`` (SGD with Nesterov momentum 0.9, cosine decay after a
    warm-up), ``steps_per_epoch`` (batches), ``refiner_ratio`` refiner examples per locator example,
    ``weight_decay``, ``seed``, ``threads`` (torch threads; None = all)."""

    epochs: int = 100
    batch: int = 16
    lr: float = 0.01
    steps_per_epoch: int = 10
    refiner_ratio: int = 2
    weight_decay: float = 1e-4
    seed: int = 0
    threads: int | None = None


def train(source: Source, params: TrainParams, *, init: tuple[LocatorNet, RefinerNet] | None = None,
          progress: Callable[[int, int, dict[str, float]], None] | None = None) -> tuple[LocatorNet, RefinerNet, list[float]]:
    """Train both nets on ``source``; returns them (eval mode) and the mean loss of every epoch."""
    if params.threads:
        torch.set_num_threads(params.threads)
    torch.manual_seed(params.seed)
    rng = np.random.default_rng(params.seed)
    loc, ref = init if init is not None else (LocatorNet(), RefinerNet())
    loc.train()
    ref.train()
    opt = torch.optim.SGD(list(loc.parameters()) + list(ref.parameters()), lr=params.lr, momentum=0.9, nesterov=True,
                          weight_decay=params.weight_decay)
    total = params.epochs * params.steps_per_epoch
    warm = min(100, total // 10)
    sched = torch.optim.lr_scheduler.LambdaLR(opt, lambda k: min(1.0, (k + 1) / max(warm, 1)) * 0.5 * (1 + math.cos(math.pi * min(k, total) / total)))
    history: list[float] = []
    step = 0
    for epoch in range(params.epochs):
        losses, px, deg = [], [], []
        for _ in range(params.steps_per_epoch):
            lx = source.locator_examples(rng, params.batch)
            rx = source.refiner_examples(rng, params.batch * params.refiner_ratio)
            x, heat, reg, mask = _locator_targets(lx)
            l_loc = locator_loss(loc(x), heat, reg, mask)
            loss = l_loc
            if rx:
                xr, tr, pr = _refiner_targets(rx)
                l_ref, st = refiner_loss(ref(xr), tr, pr)
                loss = loss + l_ref
                px.append(st["px"])
                deg.append(st["deg"])
            opt.zero_grad(set_to_none=True)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(list(loc.parameters()) + list(ref.parameters()), 10.0)
            opt.step()
            sched.step()
            step += 1
            losses.append(float(loss.detach()))
        history.append(float(np.mean(losses)))
        if progress is not None:
            progress(epoch + 1, params.epochs, {"loss": history[-1], "crop_px": float(np.mean(px)) if px else float("nan"),
                                                 "crop_deg": float(np.mean(deg)) if deg else float("nan")})
    return loc.eval(), ref.eval(), history


def save(path: str | Path, loc: LocatorNet, ref: RefinerNet, meta: dict[str, Any]) -> None:
    """Write a weights file (see :func:`.cnn.save_weights`)."""
    save_weights(path, loc, ref, meta)


__all__ = ["FolderSource", "Source", "TrainParams", "train", "locator_example", "photometric", "perturbed_guess",
           "crop_target", "progress_bar", "save"]
