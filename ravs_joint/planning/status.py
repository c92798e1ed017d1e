"""Status codes: one for every reason the servo slows, stops or changes how it plans.

Modelled on MoveIt Servo's status codes. A planner reports the set of active codes at every
re-plan; :class:`EventLog` turns them into timed events (a code starting or ending), and counts
the per-segment replacements (each fallback to Ruckig is an event of its own).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Iterable


class Status(enum.IntEnum):
    """Why the servo is not following its targets as planned."""

    OK = 0
    #: The quintic of a segment would break a joint limit: replaced by a Ruckig trajectory.
    FALLBACK_RUCKIG = 1
    #: The joint targets exceeded the velocity limits and were scaled down (direction kept).
    VELOCITY_SCALED = 2
    #: A joint would reach its position limit: targets scaled down or the arm brakes.
    JOINT_LIMIT = 3
    #: The camera Jacobian is near a singularity: damped and slowed.
    SINGULARITY = 4
    #: The detector returned nothing for this frame: targets decay through the filter.
    DETECTION_LOST = 5
    #: Within the aligned tolerance in position and orientation: no motion commanded.
    ALIGNED = 6
    #: Ruckig could not plan the segment (invalid state): the previous segment continues.
    PLAN_FAILED = 7
    #: The filtered error is inside its noise band: the servo rests instead of chasing noise.
    AT_REST = 8
    #: The detection failed a test of the gate (core.gate): handled as a missing one, not filtered.
    DETECTION_REJECTED = 9
    #: No accepted detection for longer than the timeout: the arm brakes to rest and waits.
    DETECTION_TIMEOUT = 10
    #: No accepted detection for longer than ``lost_after``: the target is lost for good, the arm at rest.
    TARGET_LOST = 11


#: The order in which codes dominate: the first active one is "why the servo is not moving as
#: planned" (a summary line shows it). Codes that stop the arm come before codes that slow it:
#: first the want of a target (lost for good, then timed out), then the planner's own stops; a
#: rejected detection is the reason of a lost one, so it comes first of the two.
DOMINANCE = (Status.TARGET_LOST, Status.DETECTION_TIMEOUT, Status.PLAN_FAILED, Status.JOINT_LIMIT,
             Status.SINGULARITY, Status.DETECTION_REJECTED, Status.DETECTION_LOST, Status.VELOCITY_SCALED,
             Status.FALLBACK_RUCKIG, Status.AT_REST, Status.ALIGNED)


def dominant(active: Iterable[Status]) -> Status:
    """The code of ``active`` that matters most (:data:`DOMINANCE`), or ``OK`` when none is active."""
    active = set(active)
    return next((s for s in DOMINANCE if s in active), Status.OK)


#: Codes logged once per occurrence rather than as start/end spans.
PER_SEGMENT = {Status.FALLBACK_RUCKIG}


@dataclass
class EventLog:
    """Timed status events.

    Attributes:
        events: dicts ``{"t": s, "status": name, "event": "start"|"end"|"segment", "detail": str}``.
        counts: number of re-plans in which each status was active.
    """

    events: list[dict] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=dict)
    _active: set = field(default_factory=set)

    def update(self, t: float, active: Iterable[Status], details: dict[Status, str] | None = None) -> None:
        """Record the statuses active at the re-plan at time ``t`` (s)."""
        now = set(active) - {Status.OK}
        details = details or {}
        for s in sorted(now):
            self.counts[s.name] = self.counts.get(s.name, 0) + 1
            if s in PER_SEGMENT:
                self.events.append({"t": round(t, 6), "status": s.name, "event": "segment", "detail": details.get(s, "")})
            elif s not in self._active:
                self.events.append({"t": round(t, 6), "status": s.name, "event": "start", "detail": details.get(s, "")})
        for s in sorted(self._active - now):
            if s not in PER_SEGMENT:
                self.events.append({"t": round(t, 6), "status": s.name, "event": "end", "detail": ""})
        self._active = now


def why_not_converged(counts: dict[str, int], events: Iterable[dict], duration: float | None = None,
                      t_bound: float | None = None, *, moved: bool | None = None, stopped_at: float | None = None) -> str:
    """One line on why a run did not converge, from its status events (run.json's ``event_counts``
    and ``events``): a run shorter than its time bound (s) says so; else the dominant code that
    stops or slows the arm (:data:`DOMINANCE`, not the Ruckig fallback, the rest or alignment), how
    often it was raised and the first detail it gave, after ``never moved: `` (``moved`` False:
    no command but zeros) or ``stopped at T s: `` (``stopped_at``: when the arm came to rest for
    good; when not given, the start of the timeout that a run ending without its target began with)."""
    events = list(events)
    if duration is not None and t_bound is not None and duration < t_bound:
        return f"the run ({duration:g} s) is shorter than its time bound ({t_bound:.3f} s): give a longer --duration"
    if moved is None and stopped_at is None:
        stopped_at = _waiting_since(events)
    prefix = "never moved: " if moved is False else (f"stopped at {stopped_at:.2f} s: " if stopped_at is not None else "")
    quiet = (Status.FALLBACK_RUCKIG, Status.AT_REST, Status.ALIGNED)
    seen = [s for s in DOMINANCE if counts.get(s.name, 0) > 0 and s not in quiet]
    if not seen:
        return prefix + "no status stopped or slowed the arm: the error did not settle within 1 px and 1 deg by the end"
    top = seen[0]
    detail = next((e.get("detail", "") for e in events if e.get("status") == top.name and e.get("detail")), "")
    more = f"; also {', '.join(s.name for s in seen[1:])}" if len(seen) > 1 else ""
    return prefix + f"{top.name} x{counts[top.name]}" + (f" ({detail})" if detail else "") + more


def _waiting_since(events: list[dict]) -> float | None:
    """When the arm began to brake for want of a detection (s), if the run ends so: the start of
    the last ``DETECTION_TIMEOUT`` when it, or the ``TARGET_LOST`` that followed it, is still active at the end."""
    waiting = (Status.DETECTION_TIMEOUT.name, Status.TARGET_LOST.name)
    active, since = set(), None
    for e in events:
        if e.get("status") in waiting:
            (active.add if e.get("event") == "start" else active.discard)(e["status"])
            if e["status"] == waiting[0] and e.get("event") == "start":
                since = float(e["t"])
    return since if active else None
