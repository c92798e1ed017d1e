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


#: The order in which codes dominate: the first active one is "why the servo is not moving as
#: planned" (a summary line shows it). Codes that stop the arm come before codes that slow it.
DOMINANCE = (Status.PLAN_FAILED, Status.JOINT_LIMIT, Status.SINGULARITY, Status.DETECTION_LOST,
             Status.VELOCITY_SCALED, Status.FALLBACK_RUCKIG, Status.AT_REST, Status.ALIGNED)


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
                      t_bound: float | None = None) -> str:
    """One line on why a run did not converge, from its status events (run.json's ``event_counts``
    and ``events``): a run shorter than its time bound (s) says so; else the dominant code that
    stops or slows the arm (:data:`DOMINANCE`, not the Ruckig fallback, the rest or alignment), how
    often it was raised and the first detail it gave."""
    if duration is not None and t_bound is not None and duration < t_bound:
        return f"the run ({duration:g} s) is shorter than its time bound ({t_bound:.3f} s): give a longer --duration"
    quiet = (Status.FALLBACK_RUCKIG, Status.AT_REST, Status.ALIGNED)
    seen = [s for s in DOMINANCE if counts.get(s.name, 0) > 0 and s not in quiet]
    if not seen:
        return "no status stopped or slowed the arm: the error did not settle within 1 px and 1 deg by the end"
    top = seen[0]
    detail = next((e.get("detail", "") for e in events if e.get("status") == top.name and e.get("detail")), "")
    more = f"; also {', '.join(s.name for s in seen[1:])}" if len(seen) > 1 else ""
    return f"{top.name} x{counts[top.name]}" + (f" ({detail})" if detail else "") + more
