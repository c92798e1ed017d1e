"""A one-line progress bar with an ETA, for every long command (training, exports, benches)."""

from __future__ import annotations

import sys
import time
from typing import Callable


def progress_bar(unit: str = "epoch", stream=sys.stderr) -> Callable[..., None]:
    """A one-line progress bar with ETA: ``show(k, total, stats=None)`` after item ``k`` of ``total``
    (epochs of a training, images of an export or an evaluation, runs of a bench)."""
    t0 = time.perf_counter()

    def show(k: int, total: int, stats: dict[str, float] | None = None) -> None:
        el = time.perf_counter() - t0
        eta = el / max(k, 1) * (total - k)
        bar = "#" * int(30 * k / total)
        extra = " ".join(f"{name} {v:.3g}" for name, v in (stats or {}).items())
        stream.write(f"\r[{bar:<30}] {unit} {k}/{total} {extra} | {el:.0f}s, ETA {eta:.0f}s ")
        if k == total:
            stream.write("\n")
        stream.flush()
    return show
