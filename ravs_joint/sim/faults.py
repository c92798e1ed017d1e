"""Faults injected into a simulated run: what each one is, and ``--fault SPEC`` parsed into it.

A spec is ``KIND`` or ``KIND:V1[:V2]``, numbers as Python reads them:

====================  =====================================================================
``dropout:T0:DUR``    no frames from ``T0`` (s) for ``DUR`` (s): the camera stutters
``nan:P``             a fraction ``P`` (0-1) of the detections have NaN fields
``outlier:P``         a fraction ``P`` (0-1) of the detections are random boxes anywhere in the image
``jump:T0:PX``        at ``T0`` (s) the object moves by ``PX`` pixels along the image's x axis
``jitter:MS``         each frame's detection lands a further non-negative delay later, std ``MS`` (ms)
``framedrop:P``       a fraction ``P`` (0-1) of the frames is lost
``lost:T0``           the object leaves the scene for good at ``T0`` (s)
``lag:TAU``           the robot tracks its commands with a first-order lag, time constant ``TAU`` (s)
``stall:T0:DUR``      the robot's reported state stops updating from ``T0`` (s) for ``DUR`` (s)
``near-limit``        the run starts with one joint a few degrees from its position limit
``near-singular``     the run starts next to a singularity of the camera Jacobian
====================  =====================================================================

:func:`parse_fault` turns one spec into its dataclass and :func:`parse_faults` a run's list into
:class:`Faults`; both raise :class:`~ravs_joint.errors.ConfigError` with one line on bad input.
Where each fault is applied: :mod:`.fault_world` (the detector, the frames, the scene, the robot
driver) and :mod:`.fault_home` (the start pose); ``lag`` sets ``sim.lag_tau`` (:mod:`.spec`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence, Union

from ..errors import ConfigError


@dataclass(frozen=True)
class _Window:
    """A time window: ``t0`` (s) its start, ``duration`` (s) its length."""

    t0: float
    duration: float


@dataclass(frozen=True)
class _Fraction:
    """A fraction ``p`` (0-1)."""

    p: float


@dataclass(frozen=True)
class Dropout(_Window):
    """No frames are delivered with a capture time in ``[t0, t0 + duration)`` (s)."""


@dataclass(frozen=True)
class NanDetections(_Fraction):
    """A fraction ``p`` (0-1) of the detections have NaN in a random non-empty subset of
    ``cx, cy, w, h, angle``."""


@dataclass(frozen=True)
class Outliers(_Fraction):
    """A fraction ``p`` (0-1) of the detections are replaced by a random box anywhere in the image."""


@dataclass(frozen=True)
class FrameDrop(_Fraction):
    """Each frame is lost (never delivered) with probability ``p`` (0-1)."""


@dataclass(frozen=True)
class Stall(_Window):
    """The robot's reported state (``q``, ``q̇``) stays what it was at ``t0`` (s) for ``duration`` (s);
    the robot keeps executing the commands and the clock runs on."""


@dataclass(frozen=True)
class Jump:
    """At ``t0`` (s) the object moves by ``px`` pixels along the home image's x axis (at the working
    distance, converted to metres in the table plane): frames, the oracle's truth and the
    ground-truth errors see the new pose from then on.

    Attributes:
        t0: when (s); px: how far (px, negative: toward −x).
    """

    t0: float
    px: float


@dataclass(frozen=True)
class Jitter:
    """Each frame's detection lands a further delay ``|N(0, s²)|`` later, ``s`` such that the delay's
    standard deviation is ``std_ms`` (ms); landings keep the capture order."""

    std_ms: float


@dataclass(frozen=True)
class Lost:
    """From ``t0`` (s) on the object is gone: the image is drawn without it and the oracle sees nothing."""

    t0: float


@dataclass(frozen=True)
class Lag:
    """The robot tracks its commanded velocities with a first-order lag of time constant ``tau`` (s)."""

    tau: float


@dataclass(frozen=True)
class NearLimit:
    """The run starts with the joint nearest its position limit moved to within a few degrees of
    it, the camera's orientation kept (:func:`~ravs_joint.sim.fault_home.near_limit_home`)."""


@dataclass(frozen=True)
class NearSingular:
    """The run starts a few degrees from a configuration where the camera Jacobian's smallest
    singular value is (near) zero (:func:`~ravs_joint.sim.fault_home.near_singular_home`)."""


Fault = Union[Dropout, NanDetections, Outliers, Jump, Jitter, FrameDrop, Lost, Lag, Stall, NearLimit, NearSingular]

#: kind -> (class, its values as (name, check)); checks: "time" and "duration" (finite, ≥ 0),
#: "fraction" (in [0, 1]), "number" (finite).
_KINDS: dict[str, tuple[type, tuple[tuple[str, str], ...]]] = {
    "dropout": (Dropout, (("T0", "time"), ("DUR", "duration"))),
    "nan": (NanDetections, (("P", "fraction"),)),
    "outlier": (Outliers, (("P", "fraction"),)),
    "jump": (Jump, (("T0", "time"), ("PX", "number"))),
    "jitter": (Jitter, (("MS", "duration"),)),
    "framedrop": (FrameDrop, (("P", "fraction"),)),
    "lost": (Lost, (("T0", "time"),)),
    "lag": (Lag, (("TAU", "duration"),)),
    "stall": (Stall, (("T0", "time"), ("DUR", "duration"))),
    "near-limit": (NearLimit, ()),
    "near-singular": (NearSingular, ()),
}
#: Kinds that may be given more than once (at different times).
REPEATABLE = ("dropout", "jump", "stall")


def form(kind: str) -> str:
    """The documented form of ``kind``: ``dropout:T0:DUR``, ``near-limit``..."""
    return ":".join([kind, *(name for name, _ in _KINDS[kind][1])])


#: Every documented form, for messages and ``--help``.
FORMS = tuple(form(k) for k in _KINDS)


def _value(text: str, name: str, check: str, spec: str) -> float:
    where = f"--fault {spec!r}: {name}"
    try:
        v = float(text)
    except ValueError:
        raise ConfigError(f"{where} must be a number, got {text!r}") from None
    if not math.isfinite(v):
        raise ConfigError(f"{where} must be finite, got {text!r}")
    if check == "fraction" and not 0.0 <= v <= 1.0:
        raise ConfigError(f"{where} is a fraction: give a value in [0, 1], got {text!r}")
    if check in ("time", "duration") and v < 0.0:
        raise ConfigError(f"{where} must be at least 0 ({'s' if name != 'MS' else 'ms'}), got {text!r}")
    return v


def parse_fault(spec: str) -> Fault:
    """One fault from ``KIND[:V1[:V2]]``.

    Raises:
        ConfigError: an unknown kind, the wrong number of values, a value that is not a finite
            number, a fraction outside [0, 1], a negative time or duration; one line naming the
            spec and the form it takes.
    """
    if not isinstance(spec, str):
        raise ConfigError(f"--fault: expected a spec such as nan:0.2, got {spec!r}")
    kind, *values = (part.strip() for part in spec.split(":"))
    if kind not in _KINDS:
        raise ConfigError(f"--fault {spec!r}: unknown fault {kind!r} (known: {', '.join(FORMS)})")
    cls, names = _KINDS[kind]
    if len(values) != len(names):
        n = len(names)
        raise ConfigError(f"--fault {spec!r}: {kind} takes {n} value{'s' if n != 1 else ''} ({form(kind)}), got {len(values)}")
    return cls(*(_value(v, name, check, spec) for v, (name, check) in zip(values, names)))


def kind_of(fault: Fault) -> str:
    """The kind name of ``fault`` (``"dropout"``...)."""
    return next(k for k, (cls, _) in _KINDS.items() if isinstance(fault, cls))


@dataclass(frozen=True)
class Faults:
    """The faults of one run (none by default).

    Attributes:
        items: the parsed faults, in the order given.
    """

    items: tuple[Fault, ...] = ()

    def of(self, cls: type) -> list[Any]:
        """The faults of class ``cls``, in order."""
        return [f for f in self.items if isinstance(f, cls)]

    def first(self, cls: type) -> Any:
        """The fault of class ``cls``, or None."""
        found = self.of(cls)
        return found[0] if found else None

    def __bool__(self) -> bool:
        return bool(self.items)


def parse_faults(specs: Any, where: str = "faults") -> Faults:
    """A run's faults from its list of spec strings (the config's ``faults``; None: none).

    Raises:
        ConfigError: not a list of strings, a bad spec (:func:`parse_fault`), a kind that may be
            given once given twice, or both start poses (near-limit and near-singular).
    """
    if specs is None:
        return Faults()
    if isinstance(specs, str) or not isinstance(specs, Sequence):
        raise ConfigError(f"{where}: expected a list of fault specs such as [nan:0.2, dropout:1:0.5], got {specs!r}")
    items = tuple(parse_fault(s) for s in specs)
    kinds = [kind_of(f) for f in items]
    for kind in dict.fromkeys(kinds):
        if kinds.count(kind) > 1 and kind not in REPEATABLE:
            raise ConfigError(f"--fault {kind} given {kinds.count(kind)} times: give it once "
                              f"(only {', '.join(REPEATABLE)} may be repeated)")
    if "near-limit" in kinds and "near-singular" in kinds:
        raise ConfigError("--fault near-limit and near-singular both choose the start pose: give one of them")
    return Faults(items)
