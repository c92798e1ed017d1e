"""Stopping a run on SIGINT or SIGTERM instead of dying in it.

:func:`stop_on_signals` installs, for its block only, a handler of SIGINT and SIGTERM that
records the first signal and does nothing else: the closed loop asks the yielded
:class:`SignalStop` after every tick and ends there, so the run's files can still be written.
The handlers found are restored when the block ends, so that library code leaves a program's
own handlers as they were. Outside the main thread (where Python cannot install handlers) the
block installs none and the stop never fires: a KeyboardInterrupt goes through as usual.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager
from dataclasses import dataclass
from types import FrameType
from typing import Iterator, Sequence

#: The signals a run stops on.
STOP_SIGNALS: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM)


@dataclass
class SignalStop:
    """The loop's ``stop``: true once a signal came; ``signum`` the first one."""

    signum: int | None = None

    def __call__(self) -> bool:
        return self.signum is not None

    @property
    def name(self) -> str | None:
        """The first signal's name (``"SIGTERM"``), None before one came."""
        return None if self.signum is None else signal.Signals(self.signum).name

    @property
    def exit_status(self) -> int:
        """The conventional exit status of a command ended by the signal: 128 + its number."""
        if self.signum is None:
            raise ValueError("no signal came")
        return 128 + int(self.signum)

    def handle(self, signum: int, frame: FrameType | None) -> None:
        """The signal handler: record the first signal."""
        if self.signum is None:
            self.signum = signum


@contextmanager
def stop_on_signals(signals: Sequence[signal.Signals] = STOP_SIGNALS) -> Iterator[SignalStop]:
    """A :class:`SignalStop` that ``signals`` set during the block (handlers restored after it)."""
    stop = SignalStop()
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return
    previous: dict[signal.Signals, object] = {}
    try:
        for s in signals:
            previous[s] = signal.signal(s, stop.handle)
        yield stop
    finally:
        for s, handler in previous.items():
            # None: a handler not installed from Python, which cannot be put back; the default then
            signal.signal(s, signal.SIG_DFL if handler is None else handler)  # type: ignore[arg-type]
