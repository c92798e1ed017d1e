"""The shipped shape models of the classical detector (``perception/shapes/TASK.npz``), from the
drawn models of the renderer (their coverage at the finest level).

    python -m ravs_joint.experiments.shapes [--out DIR]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..perception import SHAPES_DIR
from ..perception.shape import ShapeModel
from ..sim.objects import TARGETS, sprite


def sprite_shape(name: str) -> ShapeModel:
    """The outline of the drawn model ``name`` (its finest coverage level)."""
    sp = sprite(name)
    lv = sp.levels[0]
    return ShapeModel.from_coverage(lv.alpha, lv.c, sp.size[0] / 2 * lv.ppm, sp.size[1] / sp.size[0], name=name)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default=str(SHAPES_DIR))
    a = p.parse_args()
    Path(a.out).mkdir(parents=True, exist_ok=True)
    for name in TARGETS:
        sprite_shape(name).save(Path(a.out) / f"{name}.npz")
        print(f"{a.out}/{name}.npz")


if __name__ == "__main__":
    main()
