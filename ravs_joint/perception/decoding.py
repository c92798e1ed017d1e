"""From images to network input, and from network output to estimates.

:func:`to_tensor` / :func:`normalise` make the input (the same normalisation in training and in
the deployed graph); :func:`soft_readout` reads the refiner's heatmap by soft-argmax (sub-pixel
by construction) and pools the angle code, sizes and presence by it; :func:`locator_candidates`
takes the locator's heatmap peaks back to the original image.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import torch

from .geometry import CROP, LOC_SIZE, STRIDE, cell_centres

MEAN, STD = 0.45, 0.25


def to_tensor(images: np.ndarray) -> torch.Tensor:
    """(N, H, W, 3) or (H, W, 3) uint8 BGR -> (N, 3, H, W) float32, normalised, in channels-last
    memory format (the image's own layout, so no copy is made to reorder it)."""
    a = images[None] if images.ndim == 3 else images
    return normalise(torch.from_numpy(np.ascontiguousarray(a)).permute(0, 3, 1, 2))


def normalise(t: torch.Tensor) -> torch.Tensor:
    """(N, 3, H, W) grey levels 0-255 (any dtype) -> float32 network input, (t / 255 - MEAN) / STD."""
    return (t.float() * (1.0 / 255.0) - MEAN) / STD


def cell_grid(h: int, w: int, dtype: torch.dtype) -> tuple[torch.Tensor, torch.Tensor]:
    """:func:`.geometry.cell_centres` as tensors of ``dtype``: ``xs`` (w,), ``ys`` (h,) input px."""
    return (torch.arange(w, dtype=dtype) * STRIDE + (STRIDE - 1) / 2.0,
            torch.arange(h, dtype=dtype) * STRIDE + (STRIDE - 1) / 2.0)


def soft_readout(out: torch.Tensor) -> dict[str, torch.Tensor]:
    """Refiner outputs (N, 6, h, w) -> pooled estimates, in crop px and radians:
    ``x, y`` (N,), ``delta`` (N,) residual angle, ``w, h`` (N,), ``presence`` logit (N,), ``p`` (N, h, w)."""
    n, _, h, w = out.shape
    p = torch.softmax(out[:, 0].reshape(n, -1), dim=1).reshape(n, h, w)
    xs, ys = cell_grid(h, w, out.dtype)
    x = (p.sum(1) * xs).sum(1)
    y = (p.sum(2) * ys).sum(1)
    pooled = (out[:, 1:] * p[:, None]).sum((2, 3))
    delta = 0.5 * torch.atan2(pooled[:, 1], pooled[:, 0])
    return {"x": x, "y": y, "delta": delta, "w": CROP * torch.exp(pooled[:, 2]), "h": CROP * torch.exp(pooled[:, 3]),
            "presence": pooled[:, 4], "p": p, "code": pooled[:, :2]}


@dataclass(frozen=True)
class Candidate:
    """A locator peak in original pixels: centre, angle (rad), sizes (px), score (0-1)."""

    cx: float
    cy: float
    angle: float
    w: float
    h: float
    score: float


def locator_candidates(out: np.ndarray, A: np.ndarray, threshold: float = 0.2, k: int = 5) -> list[Candidate]:
    """Peaks of the locator heatmap (5, h, w) mapped back to the original image through ``A`` (2, 3)."""
    heat = 1.0 / (1.0 + np.exp(-out[0]))
    mx = cv2.dilate(heat, np.ones((3, 3), np.uint8))
    ys, xs = np.nonzero((heat >= mx) & (heat > threshold))
    order = np.argsort(-heat[ys, xs])[:k]
    Ainv = cv2.invertAffineTransform(A)
    h, w = heat.shape
    cx_cells, cy_cells = cell_centres(h, w)
    out_c = []
    for i in order:
        y, x = ys[i], xs[i]
        y0, y1, x0, x1 = max(y - 1, 0), min(y + 2, h), max(x - 1, 0), min(x + 2, w)
        win = heat[y0:y1, x0:x1]
        u = float((win.sum(0) * cx_cells[x0:x1]).sum() / win.sum())
        v = float((win.sum(1) * cy_cells[y0:y1]).sum() / win.sum())
        p = Ainv @ np.array([u, v, 1.0])
        angle = 0.5 * float(np.arctan2(out[2, y, x], out[1, y, x]))
        s = 1.0 / A[0, 0]
        out_c.append(Candidate(float(p[0]), float(p[1]), angle, float(LOC_SIZE[1] * np.exp(out[3, y, x]) * s),
                               float(LOC_SIZE[1] * np.exp(out[4, y, x]) * s), float(heat[y, x])))
    return out_c
