"""Progress of a long command (training, exports, evaluations, benches, ``detect``).

On a terminal it is one line redrawn with ``\\r``: a bar with an ETA when the total is known. On
anything else (a log file, a pipe) it is plain lines at a modest rate, with no carriage returns:
a line at every tenth of the total, or after :data:`LINE_SECONDS` without one, and the last.
"""

from __future__ import annotations

import sys
import time
from typing import Callable, TextIO

#: Seconds after which a log gets a progress line even if no tenth of the total has passed.
LINE_SECONDS = 10.0
#: A log gets a progress line at every 1/LINE_STEPS of the total.
LINE_STEPS = 10


def is_terminal(stream: TextIO) -> bool:
    """True if ``stream`` is a terminal (not a file, a pipe or a test's capture)."""
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):   # no isatty, or a closed stream
        return False


class Progress:
    """A progress display: ``show(k, total, stats)`` after item ``k`` of ``total`` (None when
    unknown), ``close()`` at the end.

    Args:
        unit: what is counted (``epoch``, ``image``, ``run``, ``frame``).
        stream: where it is written (default: ``sys.stderr`` when the display is made).
        clock: the time in seconds (for the ETA and the rate of log lines).
    """

    def __init__(self, unit: str = "epoch", stream: TextIO | None = None,
                 clock: Callable[[], float] = time.perf_counter) -> None:
        self.unit, self.clock = unit, clock
        self.stream = sys.stderr if stream is None else stream
        self.terminal = is_terminal(self.stream)
        self._t0 = self._last_line = clock()
        self._step = 0                      # tenths of the total a log line has reported
        self._pending: str | None = None    # a log's last state not yet written
        self._open = False                  # a terminal line not yet ended

    def __call__(self, k: int, total: int | None = None, stats: dict[str, float] | None = None) -> None:
        now = self.clock()
        text = self._text(k, total, stats, now - self._t0)
        if self.terminal:
            bar = f"[{'#' * int(30 * min(k, total) / total):<30}] " if total else ""
            self.stream.write(f"\r{bar}{text} " + ("\n" if k == total else ""))
            self._open = k != total
        elif self._line_due(k, total, now):
            self.stream.write(text + "\n")
            self._pending, self._last_line = None, now
        else:
            self._pending = text
        self.stream.flush()

    def close(self) -> None:
        """End the display: the terminal line is ended; a log gets the last state if it has not."""
        if self._open:
            self.stream.write("\n")
        elif self._pending is not None:
            self.stream.write(self._pending + "\n")
        self._open, self._pending = False, None
        self.stream.flush()

    def _text(self, k: int, total: int | None, stats: dict[str, float] | None, elapsed: float) -> str:
        """``unit k/total stats | elapsed, ETA`` (elapsed and ETA in s; no ETA without a total)."""
        extra = "".join(f" {name} {v:.3g}" for name, v in (stats or {}).items())
        if not total:
            return f"{self.unit} {k}{extra} | {elapsed:.0f}s"
        eta = elapsed / max(k, 1) * max(total - k, 0)
        return f"{self.unit} {k}/{total}{extra} | {elapsed:.0f}s, ETA {eta:.0f}s"

    def _line_due(self, k: int, total: int | None, now: float) -> bool:
        """Whether a log gets a line now: the last item, a new tenth of the total, or
        :data:`LINE_SECONDS` since the last line (past an estimated total, only the time counts)."""
        if total and k == total:
            return True
        if total and k < total and LINE_STEPS * k // total > self._step:
            self._step = LINE_STEPS * k // total
            return True
        return now - self._last_line >= LINE_SECONDS


def progress_bar(unit: str = "epoch", stream: TextIO | None = None,
                 clock: Callable[[], float] = time.perf_counter) -> Progress:
    """A progress display for ``unit`` (see :class:`Progress`): call it after item ``k`` of
    ``total`` (epochs of a training, images of an export or an evaluation, runs of a bench)."""
    return Progress(unit, stream, clock)
