"""What the machine gives a periodic loop before any servo runs in it (``ravs-joint bench clock``).

A real-time run's late commands have two sources: the loop's own work (the planner, the frame
thread holding the interpreter lock) and the machine (the kernel's wake-ups, and on a virtual
machine the host taking the virtual CPU away). :func:`probe_clock` measures the second alone: one
thread that does nothing but sleep to the next period on :class:`~.clock.WallClock`, as the
control loop does, under the scheduling a run would ask for (:func:`~.clock.thread_priority`) and
the interpreter set as for a run (:func:`~.loop.quiet_interpreter`). Its wake-up lateness
``woke − due`` is the floor under a run's ``realtime_loop.timing.wake_latency_ms``: a stall the
probe sees, the servo will see too, whatever it runs.

``spin`` > 0 sleeps to ``spin`` s before each due time and busy-waits the rest (the loop does not:
it would hold the interpreter lock from the frame thread). Lateness that spinning does not remove
is the CPU being taken from the thread, not its wake-up.

:func:`lateness_stats` is pure and :func:`probe_clock` takes any :class:`~.clock.Clock`, so both
are tested on a clock a test moves (with ``spin``, one whose ``now()`` moves by itself).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from ..core.watchdog import WatchdogParams
from ..errors import ConfigError
from .clock import WallClock, thread_priority
from .loop import percentiles_ms, quiet_interpreter

#: The watchdog's default ``deadline_margin`` (s): a command later than this stops a run with
#: ``DEADLINE_MISSED``.
MARGIN = WatchdogParams().deadline_margin
#: Lateness bounds (s) counted by :func:`lateness_stats`: 5 ms and :data:`MARGIN`.
BOUNDS = (0.005, MARGIN)


@dataclass(frozen=True)
class ProbeParams:
    """One probe.

    Attributes:
        period: s between due times (the controller period T_R; the UR5e's 0.002).
        duration: s probed.
        priority: ``SCHED_FIFO`` priority of the probing thread (0: normal scheduling).
        spin: s before each due time from which the thread busy-waits (0: it sleeps all the way).
    """

    period: float = 0.002
    duration: float = 60.0
    priority: int = 10
    spin: float = 0.0

    def __post_init__(self) -> None:
        if not (self.period > 0):
            raise ConfigError(f"bench clock: --period must be positive (s), got {self.period}")
        if not (self.duration >= self.period):
            raise ConfigError(f"bench clock: --duration must be at least one period ({self.period} s), got {self.duration}")
        if not 0 <= self.priority <= 99:
            raise ConfigError(f"bench clock: a priority is 0 (normal) to 99 (SCHED_FIFO), got {self.priority}")
        if not 0 <= self.spin < self.period:
            raise ConfigError(f"bench clock: --spin must be in [0, period), got {self.spin}")


def probe_clock(params: ProbeParams, clock: Any) -> np.ndarray:
    """Sleep to each of ``round(duration / period)`` due times ``k · period`` of ``clock`` and
    return the wake-up lateness ``woke − due`` of each (s, shape ``(n,)``; negative only on a clock
    that wakes early). ``clock`` is a :class:`~.clock.Clock` with ``restart(lead)`` (both of
    :mod:`.clock`'s have it): restarted so that the first due time is 0, one period on."""
    n = max(1, round(params.duration / params.period))
    late = np.empty(n)
    clock.restart(params.period)
    for k in range(n):
        due = k * params.period
        if params.spin > 0:
            clock.sleep_until(due - params.spin)
            while clock.now() < due:
                pass
        else:
            clock.sleep_until(due)
        late[k] = clock.now() - due
    return late


def over_key(bound: float) -> str:
    """The key of :func:`lateness_stats` counting wake-ups later than ``bound`` s (``over_10ms``)."""
    return f"over_{bound * 1e3:g}ms"


def lateness_stats(late: np.ndarray, bounds: Sequence[float] = BOUNDS) -> dict[str, Any]:
    """``late`` (s, shape ``(n,)``): ``lateness_ms`` {p50, p99, p99.9, max} (as the run's
    ``realtime_loop.timing``, :func:`~.loop.percentiles_ms`), and how many wake-ups were later
    than each bound (:func:`over_key`: ``over_5ms``, ``over_10ms``, …)."""
    late = np.asarray(late, dtype=float)
    if late.ndim != 1 or late.size == 0:
        raise ValueError(f"lateness: expected a non-empty array of shape (n,), got shape {late.shape}")
    return {"wakeups": int(late.size), "lateness_ms": percentiles_ms(late, (50, 99, 99.9)),
            **{over_key(b): int(np.sum(late > b)) for b in bounds}}


def probe(params: ProbeParams, clock_factory: Callable[[], Any] = WallClock) -> dict[str, Any]:
    """One probe on the calling thread: :func:`probe_clock` under ``params.priority`` and the
    run's interpreter settings. Returns the settings, the scheduling in force and
    :func:`lateness_stats`."""
    with thread_priority(params.priority) as scheduling, quiet_interpreter():
        late = probe_clock(params, clock_factory())
    return {"period_s": params.period, "duration_s": params.duration, "priority": params.priority,
            "scheduling": scheduling, "spin_s": params.spin, **lateness_stats(late)}


def format_table(rows: Sequence[dict[str, Any]]) -> str:
    """The probes as a Markdown table."""
    over = [k for k in rows[0] if k.startswith("over_")] if rows else []
    head = ["scheduling", "spin (ms)", "wake-ups", "lateness p50 / p99 / p99.9 / max (ms)",
            *[f"later than {k[5:-2]} ms" for k in over]]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        ms = r["lateness_ms"]
        lines.append(f"| {r['scheduling']} | {r['spin_s'] * 1e3:g} | {r['wakeups']} | {ms['p50']:.3f} / {ms['p99']:.3f} / "
                     f"{ms['p99.9']:.3f} / {ms['max']:.2f} | " + " | ".join(str(r[k]) for k in over) + " |")
    return "\n".join(lines)


def bench_clock(priorities: Sequence[int], period: float, duration: float, spin: float = 0.0,
                log: Callable[[str], Any] = print) -> list[dict[str, Any]]:
    """``ravs-joint bench clock``: one probe per priority (then the same with ``spin`` if > 0),
    the table printed with one line per probe on the watchdog's margin. Returns the rows."""
    if not priorities:
        raise ConfigError("bench clock: --priorities names no priority")
    params = [ProbeParams(period, duration, p, 0.0) for p in priorities]
    params += [ProbeParams(period, duration, p, spin) for p in priorities] if spin > 0 else []
    rows = []
    for q in params:
        log(f"probing {q.duration:g} s at {q.period * 1e3:g} ms, priority {q.priority}"
            + (f", spinning the last {q.spin * 1e3:g} ms" if q.spin else "") + " ...")
        rows.append(probe(q))
    log(format_table(rows))
    for r in rows:
        n = r[over_key(MARGIN)]
        log(f"{r['scheduling']}{', spinning' if r['spin_s'] else ''}: {n} of {r['wakeups']} wake-ups later than the "
            f"watchdog's default deadline_margin ({MARGIN * 1e3:g} ms)"
            + (": a run here would be stopped by the machine alone" if n else ""))
    return rows
