"""What runs at detection time: the nets traced and frozen with their input normalisation and the
refiner's read-out in one graph, in the precision asked for, on the threads asked for."""

from __future__ import annotations

import copy

import numpy as np
import torch
import torch.nn as nn

from .decoding import normalise, soft_readout


def native_bfloat16() -> bool:
    """Whether this CPU runs bfloat16 convolutions natively (oneDNN with AVX512-BF16 or AMX)."""
    try:
        return bool(torch.backends.mkldnn.is_available() and torch.ops.mkldnn._is_mkldnn_bf16_supported())
    except (AttributeError, RuntimeError):
        return False


def use_threads(threads: int | None) -> None:
    """Set torch's threads (process-wide) to ``threads`` unless it already is; None leaves them."""
    if threads and torch.get_num_threads() != threads:
        torch.set_num_threads(threads)


class Deployed(nn.Module):
    """What runs at detection time: the raw image batch (N, H, W, 3) uint8 -> ``net`` in ``dtype``
    on the normalised input -> float32 output, with the refiner's read-out (:func:`soft_readout`)
    in the same graph as (N, 7): x, y (crop px), cos 2δ, sin 2δ codes, w, h (crop px), presence
    logit. One traced graph instead of a dozen eager operations before and after the net."""

    def __init__(self, net: nn.Module, dtype: torch.dtype, readout: bool) -> None:
        super().__init__()
        self.net, self.dtype, self.readout = net.to(dtype), dtype, readout

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = self.net(normalise(x.permute(0, 3, 1, 2)).to(self.dtype)).float()
        if not self.readout:
            return y
        r = soft_readout(y)
        return torch.stack([r["x"], r["y"], r["code"][:, 0], r["code"][:, 1], r["w"], r["h"], r["presence"]], 1)


def freeze(net: nn.Module, size: tuple[int, int], dtype: torch.dtype = torch.float32,
           readout: bool = False) -> torch.jit.ScriptModule:
    """``net`` wrapped by :class:`Deployed`, traced and frozen (batch norm folded into the
    convolutions) in channels-last memory format, which the images already have (H, W, 3)."""
    m = Deployed(copy.deepcopy(net).to(memory_format=torch.channels_last), dtype, readout).eval()
    with torch.inference_mode():
        return torch.jit.freeze(torch.jit.trace(m, torch.zeros(1, *size, 3, dtype=torch.uint8),
                                                check_trace=False))   # the check costs a second a run


def image_batch(images: list[np.ndarray]) -> torch.Tensor:
    """(N, H, W, 3) uint8 tensor of equal-sized images, sharing memory when N is 1."""
    return torch.from_numpy(np.ascontiguousarray(images[0])[None] if len(images) == 1 else np.stack(images))
