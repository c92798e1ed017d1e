"""What a simulated run records per controller tick, against the memory budget of a run.

A run keeps one row per controller tick (``round(duration / T_R) + 1`` ticks, :mod:`.loop`): the
time, the commanded joint velocities and the joint values (``nv`` each), the camera's rotation (9),
position (3) and twist (6), and the ground-truth error (4), all float64; until the run ends the
recorder also holds each tick's three joint vectors as NumPy objects. A duration whose records
would take more than :data:`RECORD_BUDGET` is refused before anything is built or written,
instead of failing to allocate once the run has begun.
"""

from __future__ import annotations

from ..errors import ConfigError

#: Bytes a run's per-tick records may take: 2 GiB.
RECORD_BUDGET = 2 * 1024 ** 3
_FLOATS = 1 + 9 + 3 + 6 + 4     # t, camera rotation, position, twist, error (beside the 2·nv joint columns)
_VECTOR = 112                   # bytes of a NumPy array object besides its data (64-bit CPython)
_TUPLE = 72                     # bytes of the recorder's per-tick 3-tuple and its list slot


def bytes_per_tick(nv: int) -> int:
    """Bytes the records of one controller tick take for a robot of ``nv`` joints: the float64
    rows and the recorder's three joint vectors of the tick (about 0.85 kB for 6 joints)."""
    return 8 * (_FLOATS + 2 * nv) + 3 * (_VECTOR + 8 * nv) + _TUPLE


def max_duration(T_R: float, nv: int) -> float:
    """The longest duration (s) whose records fit in :data:`RECORD_BUDGET`, with a controller
    period ``T_R`` (s) and ``nv`` joints."""
    return (RECORD_BUDGET // bytes_per_tick(nv) - 1) * T_R


def size_text(n_bytes: float) -> str:
    """``n_bytes`` in binary units, e.g. ``388 TiB``."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if n_bytes < 1024 or unit == "PiB":
            return f"{n_bytes:.3g} {unit}"
        n_bytes /= 1024
    raise AssertionError("unreachable")


def check_duration(duration: float, T_R: float, nv: int) -> None:
    """Refuse a duration (s) whose per-tick records would exceed :data:`RECORD_BUDGET`.

    Raises:
        ConfigError: the duration, its ticks, what they would take and the longest that fits.
    """
    need = (duration / T_R + 1) * bytes_per_tick(nv)
    if need <= RECORD_BUDGET:
        return
    raise ConfigError(f"--duration {duration:g} s (sim.duration) is {duration / T_R + 1:.3g} ticks of the {T_R:g} s "
                      f"controller; their records ({bytes_per_tick(nv)} bytes a tick for {nv} joints) would take "
                      f"{size_text(need)}, more than the {size_text(RECORD_BUDGET)} a run may record: give --duration "
                      f"at most {max_duration(T_R, nv):.0f} s")
