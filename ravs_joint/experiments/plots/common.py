"""What the figure modules share: a figure drawn without pyplot, saving it, and reading result rows.

Figures are :class:`matplotlib.figure.Figure` objects with their own Agg canvas: no backend is
chosen, pyplot is never imported and nothing global changes for whoever imports this package
(an interactive session keeps its backend). Such a figure is not registered anywhere, so there
is nothing to close: it goes with its last reference.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import matplotlib
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

#: Resolution of every saved figure (dots per inch).
DPI = 110

_NAMES = {"ur5e": "UR5e", "ur5": "UR5", "ur3": "UR3", "ur10": "UR10", "lrmate200id7l": "LR Mate 200iD/7L",
          "lrmate": "LR Mate 200iD/7L", "panda": "Panda", "kinova": "Kinova JACO", "xarm7": "xArm 7", "z1": "Z1",
          "so101": "SO-101", "d435": "D435", "aca2040": "acA2040-35gc"}


# ----------------------------------------------------------------------------------------------
# figures


def subplots(figsize: tuple[float, float], nrows: int = 1, ncols: int = 1, **kwargs: Any) -> tuple[Figure, Any]:
    """``(figure, axes)`` as ``pyplot.subplots`` gives them, on an Agg canvas of its own."""
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig, fig.subplots(nrows, ncols, **kwargs)


def cycle_colors() -> list[str]:
    """The colours of the current property cycle (``axes.prop_cycle``), in order."""
    return matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]


def save(fig: Figure, out_dir: str | Path, stem: str) -> Path:
    """Write ``fig`` as ``out_dir/stem.png`` at :data:`DPI` (creating the folder); its path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{stem}.png"
    fig.savefig(path, dpi=DPI)
    return path


def fmt_ratio(m: float) -> str:
    """A limit ratio as a figure title writes it: 3 decimals, none from 100 on."""
    return f"{m:.3f}" if m < 100 else f"{m:.0f}"


# ----------------------------------------------------------------------------------------------
# result rows


def num(v: Any) -> float:
    """A row value as float (None, '' and non-numbers → NaN)."""
    try:
        return float(v) if v is not None and v != "" else math.nan
    except (TypeError, ValueError):
        return math.nan


def pretty(name: Any) -> str:
    """The display name of a robot or camera (``ur5e`` → ``UR5e``); unknown names unchanged."""
    return _NAMES.get(str(name), str(name))


def system_label(rows: Sequence[Mapping[str, Any]], system: str) -> str:
    """``UR5e + D435`` for system ``ur5e_d435`` (from the rows' robot and camera)."""
    for r in rows:
        if r.get("system") == system and r.get("robot") and r.get("camera"):
            return f"{pretty(r['robot'])} + {pretty(r['camera'])}"
    return str(system)


def unique(values: Iterable[Any]) -> list[Any]:
    """Distinct values in order of first appearance (None dropped)."""
    seen: list[Any] = []
    for v in values:
        if v is not None and v not in seen:
            seen.append(v)
    return seen


def _same(r: Mapping[str, Any], k: str, v: Any) -> bool:
    if v is None:
        return r.get(k) is None
    if k == "index":
        try:
            return int(r.get(k)) == int(v)
        except (TypeError, ValueError):
            return False
    return r.get(k) == v


def select(rows: Iterable[Mapping[str, Any]], **match: Any) -> list[Mapping[str, Any]]:
    """Rows whose keys equal ``match`` (an ``index`` compares as int, None matches a missing value)."""
    return [r for r in rows if all(_same(r, k, v) for k, v in match.items())]


def run_stem(run_dir: str | Path) -> str:
    """A file-name stem from a run folder: its parts below ``runs`` joined by ``_``."""
    parts = [p for p in Path(run_dir).parts if p not in ("runs", "/", "..", ".")]
    return "_".join(parts) or "run"


def index_str(v: Any) -> str:
    """A run index for file names: ``08``; ``na`` when missing."""
    try:
        return f"{int(v):02d}"
    except (TypeError, ValueError):
        return "na"
