"""Hard negatives: the places of the training images the locator takes for the target.

Between epochs the locator, as trained so far, looks at every training image; each of its peaks
farther than half the target's long side from every labelled target is a *hard negative*: a
distractor or a patch of table that it scores like the object. The refiner then gets crops
centred on them, labelled "no target", so its presence learns to refuse exactly what fools the
locator (:class:`.augment.FolderSource` draws them).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import torch

from .augment import Negative
from .decoding import locator_candidates, to_tensor
from .geometry import letterbox
from .obb import OBB


def mine_negatives(locator: torch.nn.Module, images: Sequence[np.ndarray], labels: Sequence[Sequence[OBB]],
                   threshold: float = 0.1, per_image: int = 6, batch: int = 32) -> dict[int, list[Negative]]:
    """The locator's peaks above ``threshold`` (at most ``per_image`` a picture) that are not a
    target, per image index. The locator is left in the mode it was in."""
    was_training = locator.training
    locator.eval()
    out: dict[int, list[Negative]] = {}
    try:
        with torch.inference_mode():
            for start in range(0, len(images), batch):
                idx = range(start, min(start + batch, len(images)))
                smalls, maps = zip(*(letterbox(images[i]) for i in idx))
                heads = locator(to_tensor(np.stack(smalls))).float().numpy()
                for i, head, A in zip(idx, heads, maps):
                    negs = [(c.cx, c.cy, c.angle, c.w) for c in locator_candidates(head, A, threshold, per_image)
                            if all(np.hypot(c.cx - o.cx, c.cy - o.cy) > 0.5 * o.w for o in labels[i])]
                    if negs:
                        out[i] = negs
    finally:
        locator.train(was_training)
    return out
