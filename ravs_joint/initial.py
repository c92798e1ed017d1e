"""Initial errors of the paper's experiments (the paper's §IV protocol).

small: 35 mm on a circle, rotations −15°…15° in 3° steps; large: 70 mm, −25°…25° in 5° steps;
11 runs each, run i at angle i·360°/11 on the circle with the i-th rotation.
"""

from __future__ import annotations

import numpy as np

from .errors import ConfigError

SETS = {"small": (35.0, 15.0, 3.0), "large": (70.0, 25.0, 5.0)}
RUNS_PER_SET = 11


def initial_error(name: str, index: int) -> tuple[float, float, float]:
    """``(dx_mm, dy_mm, dphi_deg)`` of run ``index`` (0–10) of set ``name`` (small|large)."""
    if name not in SETS:
        raise ConfigError(f"--initial: unknown set '{name}' (small, large, or DX_MM,DY_MM,DPHI_DEG)")
    if not (0 <= int(index) < RUNS_PER_SET):
        raise ConfigError(f"--index: must be 0..{RUNS_PER_SET - 1}, got {index}")
    radius, rot_max, step = SETS[name]
    i = int(index)
    theta = 2.0 * np.pi * i / RUNS_PER_SET
    return float(radius * np.cos(theta)), float(radius * np.sin(theta)), float(-rot_max + step * i)


def parse_initial(spec: str, index: int = 0) -> tuple[str, tuple[float, float, float]]:
    """``--initial`` value: a set name (with ``index``) or ``DX_MM,DY_MM,DPHI_DEG``.

    Returns ``(label, (dx_mm, dy_mm, dphi_deg))``.

    Raises:
        ConfigError: an unknown set, a malformed error, or an ``index`` other than the default 0
            with an explicit error (only the runs of a set have an index).
    """
    if spec in SETS:
        return spec, initial_error(spec, index)
    parts = spec.split(",")
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        vals = ()
    if len(vals) != 3 or not all(np.isfinite(vals)):
        raise ConfigError(f"--initial: expected small, large or DX_MM,DY_MM,DPHI_DEG, got {spec!r}")
    if int(index) != 0:
        raise ConfigError(f"--index {index}: only the runs of --initial small or large have an index; "
                          f"--initial={spec} gives the error itself, so drop --index")
    return "custom", vals  # type: ignore[return-value]
