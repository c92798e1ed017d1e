"""The clocks of a real-time run: the wall clock, and a clock a test moves by hand.

A clock gives ``now()`` in seconds from its origin and ``sleep_until(t)``; the run's times (the
driver's state, the frames' captures, the ticks) are all on it. :class:`WallClock` is
``time.perf_counter`` (monotonic) from an origin :meth:`WallClock.restart` sets, and sleeps with
``time.sleep`` (no busy wait: it would hold the interpreter lock from the frame thread and burn a
core that others share). :class:`ManualClock` only moves when told, so a test that drives a run
with it is deterministic.
"""

from __future__ import annotations

import os
import threading
import time
from contextlib import contextmanager
from typing import Iterator, Protocol


class Clock(Protocol):
    """Seconds from an origin; sleeping until a time on it."""

    def now(self) -> float:
        ...

    def sleep_until(self, t: float) -> None:
        ...


class WallClock:
    """``time.perf_counter`` from an origin: ``lead`` seconds after construction or :meth:`restart`."""

    def __init__(self, lead: float = 0.0) -> None:
        self.restart(lead)

    def restart(self, lead: float = 0.0) -> None:
        """Put the origin ``lead`` s from now (``now()`` is then ``-lead``)."""
        self._origin = time.perf_counter() + lead

    def now(self) -> float:
        return time.perf_counter() - self._origin

    def sleep_until(self, t: float) -> None:
        delay = t - self.now()
        if delay > 0:
            time.sleep(delay)


class ManualClock:
    """A clock that stands still but for :meth:`sleep_until` (which jumps to the time asked for)
    and :meth:`advance` (a test's stall). Thread-safe, but meant for one thread."""

    def __init__(self, t: float = 0.0) -> None:
        self._t = float(t)
        self._lock = threading.Lock()

    def restart(self, lead: float = 0.0) -> None:
        with self._lock:
            self._t = -float(lead)

    def now(self) -> float:
        return self._t

    def sleep_until(self, t: float) -> None:
        with self._lock:
            self._t = max(self._t, float(t))

    def advance(self, dt: float) -> None:
        """Let ``dt`` s pass (work that took that long)."""
        with self._lock:
            self._t += float(dt)


@contextmanager
def thread_priority(priority: int) -> Iterator[str]:
    """Run the calling thread under ``SCHED_FIFO`` at ``priority`` (1-99) for the block, if the
    system allows it; 0 leaves the scheduling alone. Yields what was in force, for run.json
    (``"SCHED_FIFO 10"``, ``"normal"``, or ``"normal (SCHED_FIFO 10 refused: ...)"``). The thread's
    policy is restored after the block. A real-time loop sleeps most of each period, so it takes
    a core only for its ticks' work; the kernel's real-time throttling bounds a runaway one."""
    if priority <= 0 or not hasattr(os, "sched_setscheduler"):
        yield "normal"
        return
    try:
        before = os.sched_getscheduler(0), os.sched_getparam(0)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(int(priority)))
    except (OSError, ValueError) as exc:
        yield f"normal (SCHED_FIFO {priority} refused: {exc})"
        return
    try:
        yield f"SCHED_FIFO {priority}"
    finally:
        try:
            os.sched_setscheduler(0, before[0], before[1])
        except OSError:   # pragma: no cover - restoring a lower policy is always allowed
            pass
