"""Progress of a long command (training, exports, evaluations, benches, ``detect``), shown by tqdm.

:func:`progress_bar` gives a tqdm bar that is also the callback the long functions take
(:func:`~ravs_joint.perception.training.train`, :func:`~ravs_joint.experiments.bench.run_jobs`,
:func:`~ravs_joint.sim.datasets.export`): ``bar(k, total, stats)`` after item ``k`` of ``total``
(None when unknown), ``stats`` shown as tqdm's postfix (``loss=0.123``); it shows from the first
call on (a command refused before its work shows none) and closes itself at ``total``. tqdm gives the count, the rate and the ETA.

On a terminal tqdm redraws one line (at most every 0.1 s). Anywhere else (a log file, a pipe) tqdm
redraws at most every :data:`LOG_SECONDS`, and each redraw is a line of its own: no carriage
returns in the log.
"""

from __future__ import annotations

import sys
from typing import TextIO

from tqdm import tqdm

#: tqdm's delay (s): nothing is drawn when a bar is made, only from its first call on.
_DELAY = 1e-3
#: Off a terminal, the least time between two progress lines (the first and the last always come).
LOG_SECONDS = 10.0


def is_terminal(stream: TextIO) -> bool:
    """True if ``stream`` is a terminal (not a file, a pipe or a test's capture)."""
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):   # no isatty, or a closed stream
        return False


class _Lines:
    """A stream for tqdm off a terminal: every redraw (which tqdm starts with ``\\r`` and pads with
    spaces to the previous one's length) becomes a line of its own."""

    def __init__(self, stream: TextIO) -> None:
        self.stream, self._open = stream, False
        self.encoding = getattr(stream, "encoding", None) or "utf-8"

    def write(self, text: str) -> None:
        for i, part in enumerate(text.split("\r")):
            if i and self._open:
                self.stream.write("\n")
                self._open = False
            part = part.rstrip(" ")
            if part:
                self.stream.write(part)
                self._open = not part.endswith("\n")

    def flush(self) -> None:
        self.stream.flush()


class ProgressBar(tqdm):
    """A tqdm bar that is also called as ``bar(k, total, stats)`` (see the module)."""

    def __bool__(self) -> bool:
        """A bar is a callback, always there (tqdm's own truth is its length, undefined without a total)."""
        return True

    def __call__(self, k: int, total: int | None = None, stats: dict[str, float] | None = None) -> None:
        if self.disable:
            return
        if total is not None and total != self.total:
            self.total = total
        if stats:
            self.set_postfix(stats, refresh=False)
        shown = self.update(k - self.n)
        if not getattr(self, "_begun", False):     # made with a delay: nothing is shown before the first call
            self._begun = True
            if not shown:
                self.refresh()
                # shown: close() then shows the last state too (it skips a bar not shown before its delay)
                self.last_print_t = max(self._time(), self.start_t + self.delay)
        if total and k >= total:
            self.close()


def progress_bar(unit: str = "epoch", stream: TextIO | None = None, disable: bool = False) -> ProgressBar:
    """A progress bar counting ``unit`` (epochs of a training, images of an export or an
    evaluation, runs of a bench, frames of ``detect``) on ``stream`` (default ``sys.stderr``);
    ``disable``: shows nothing (a quiet command)."""
    stream = sys.stderr if stream is None else stream
    # shown from the first call on, not when made: a command refused before its work shows no bar
    common = dict(desc=unit, unit=unit, disable=disable, delay=_DELAY)
    if is_terminal(stream):
        return ProgressBar(file=stream, dynamic_ncols=True, **common)
    return ProgressBar(file=_Lines(stream), mininterval=LOG_SECONDS, ascii=True, **common)
