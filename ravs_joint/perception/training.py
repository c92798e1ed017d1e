"""Training the two-stage OBB network (:mod:`.cnn`) from examples, whatever their origin.

The examples come from a *source* (:class:`.augment.Source`): :class:`.augment.FolderSource` for
labelled images, :class:`ravs_joint.sim.datasets.RenderedSource` for rendered ones. This module
turns them into tensors and trains both nets together.

Losses: CenterNet focal loss on the locator heatmap with L1 on angle code and log size at the
centre; for the refiner, L1 on the soft-argmax position (px), cross-entropy of the heatmap against
a Gaussian, L1 on the pooled angle code and log sizes, and a presence BCE.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
import torch
import torch.nn.functional as F

from .augment import LocExample, RefExample, Source
from .decoding import cell_grid, soft_readout, to_tensor
from .deploy import use_threads
from .geometry import CROP, LOC_SIZE, STRIDE, cell_centres
from .nets import LocatorNet, RefinerNet
from .weights_io import save_weights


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
    xs, ys = cell_grid(h, w, out.dtype)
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
          progress: Callable[[int, int, dict[str, float]], None] | None = None,
          after_epoch: Callable[[int, LocatorNet, RefinerNet], None] | None = None,
          ) -> tuple[LocatorNet, RefinerNet, list[float]]:
    """Train both nets on ``source``; returns them (eval mode) and the mean loss of every epoch.

    ``after_epoch(epoch, locator, refiner)`` runs after every epoch (1-based), e.g. to mine
    hard negatives into the source; the nets are in training mode and must be left so."""
    use_threads(params.threads)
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
        if after_epoch is not None:
            after_epoch(epoch + 1, loc, ref)
        if progress is not None:
            progress(epoch + 1, params.epochs, {"loss": history[-1], "crop_px": float(np.mean(px)) if px else float("nan"),
                                                 "crop_deg": float(np.mean(deg)) if deg else float("nan")})
    return loc.eval(), ref.eval(), history


def save(path: str | Path, loc: LocatorNet, ref: RefinerNet, meta: dict[str, Any]) -> None:
    """Write a weights file (see :func:`.weights_io.save_weights`)."""
    save_weights(path, loc, ref, meta)


__all__ = ["TrainParams", "train", "save", "locator_loss", "refiner_loss"]
