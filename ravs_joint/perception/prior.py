"""What the detector knows of its object's shape: the aspect and the sizes of its labelled boxes.

A distractor that the networks score as highly as the target usually gives itself away by its
box: a coin is square, a cable long and thin, a look-alike block larger or smaller than the
object ever was. :class:`ObjectPrior` is learned from the training labels
(:meth:`ObjectPrior.learn`), stored in the weights file (``meta["object"]``) and weighs each
refined candidate (:meth:`ObjectPrior.log_weight`); the candidate choice of :mod:`.cnn` takes
the best of locator score, presence and this weight.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from .obb import OBB

#: The smallest spread (log of the aspect) a prior keeps: labels are never exact.
MIN_SPREAD = 0.1
#: How far (factor) beyond the labels' size range a box is still as likely as inside it.
SIZE_SLACK = 1.5


@dataclass(frozen=True)
class ObjectPrior:
    """Attributes: ``aspect`` the median short/long side ratio of the labels (0-1];
    ``spread`` the spread of its log (a robust standard deviation, at least
    :data:`MIN_SPREAD`); ``long_min``, ``long_max`` px, the range of the labels' long sides;
    ``count`` labels it was learned from."""

    aspect: float
    spread: float
    long_min: float
    long_max: float
    count: int

    @classmethod
    def learn(cls, labels: Sequence[Sequence[OBB]]) -> "ObjectPrior | None":
        """The prior of every box of ``labels`` (None without one)."""
        boxes = [o for lab in labels for o in lab if o.w > 0]
        if not boxes:
            return None
        la = np.log([max(o.h, 1e-3) / o.w for o in boxes])
        med = float(np.median(la))
        mad = float(np.median(np.abs(la - med))) * 1.4826
        sides = [o.w for o in boxes]
        return cls(float(np.exp(med)), max(MIN_SPREAD, mad), float(min(sides)), float(max(sides)), len(boxes))

    @classmethod
    def from_meta(cls, meta: Mapping[str, Any] | None) -> "ObjectPrior | None":
        """The prior stored in a weights file's ``meta["object"]`` (None if it has none)."""
        if not meta or not isinstance(meta.get("object"), Mapping):
            return None
        m = meta["object"]
        try:
            return cls(float(m["aspect"]), float(m["spread"]), float(m["long_min"]), float(m["long_max"]), int(m["count"]))
        except (KeyError, TypeError, ValueError):
            return None

    def as_meta(self) -> dict[str, Any]:
        return asdict(self)

    def log_weight(self, obb: OBB) -> float:
        """The log of how much a box of this object ``obb`` looks like (≤ 0): a Gaussian in the
        log of the aspect, and in the log of the long side outside the labels' range widened by
        :data:`SIZE_SLACK` (a camera nearer or farther than in every labelled image still sees
        the object; the spread there is log 2)."""
        a = np.log(max(obb.h, 1e-3) / max(obb.w, 1e-3)) - np.log(self.aspect)
        lw = 0.0
        lo, hi = self.long_min / SIZE_SLACK, self.long_max * SIZE_SLACK
        if obb.w < lo:
            lw = np.log(lo / max(obb.w, 1e-3))
        elif obb.w > hi:
            lw = np.log(obb.w / hi)
        return float(-0.5 * (a / self.spread) ** 2 - 0.5 * (lw / np.log(2.0)) ** 2)
