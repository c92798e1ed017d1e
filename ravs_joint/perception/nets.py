"""The two networks of the learned OBB detector: a coarse locator and a crop refiner (same U-Net).

Both are small U-Nets whose heads sit at stride 4 (:data:`.geometry.STRIDE`); the locator reads
the letterboxed image, the refiner the canonical crop (:mod:`.geometry`).
"""

from __future__ import annotations

import torch
import torch.nn as nn
import torch.nn.functional as F


def _cbr(i: int, o: int, s: int = 1, d: int = 1) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(i, o, 3, s, d, dilation=d, bias=False), nn.BatchNorm2d(o), nn.ReLU(inplace=True))


class _UNet(nn.Module):
    """Four stride-2 stages (dilated at the two coarsest), two upsampling stages, heads at stride 4."""

    def __init__(self, widths: tuple[int, int, int, int], out: int) -> None:
        super().__init__()
        c = widths
        self.e1 = _cbr(3, c[0], 2)
        self.e2 = nn.Sequential(_cbr(c[0], c[1], 2), _cbr(c[1], c[1]))
        self.e3 = nn.Sequential(_cbr(c[1], c[2], 2), _cbr(c[2], c[2], 1, 2))
        self.e4 = nn.Sequential(_cbr(c[2], c[3], 2), _cbr(c[3], c[3], 1, 2))
        self.u3 = _cbr(c[3] + c[2], c[2])
        self.u2 = _cbr(c[2] + c[1], c[1])
        self.head = nn.Conv2d(c[1], out, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x2 = self.e2(self.e1(x))
        x3 = self.e3(x2)
        x4 = self.e4(x3)
        y = self.u3(torch.cat([F.interpolate(x4, size=x3.shape[-2:], mode="bilinear", align_corners=False), x3], 1))
        y = self.u2(torch.cat([F.interpolate(y, size=x2.shape[-2:], mode="bilinear", align_corners=False), x2], 1))
        return self.head(y)


class LocatorNet(_UNet):
    """(N, 3, 96, 128) -> (N, 5, 24, 32): heatmap logit, cos 2φ, sin 2φ, log(w/128), log(h/128)."""

    def __init__(self, widths: tuple[int, int, int, int] = (12, 24, 32, 48)) -> None:
        super().__init__(widths, 5)


class RefinerNet(_UNet):
    """(N, 3, 96, 96) -> (N, 6, 24, 24): heatmap logit, cos 2δ, sin 2δ, log(w/96), log(h/96), presence logit."""

    def __init__(self, widths: tuple[int, int, int, int] = (16, 32, 48, 64)) -> None:
        super().__init__(widths, 6)
