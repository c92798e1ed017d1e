"""Where the other objects lie: the clutter scene's distractors, at least one a look-alike.

Distractors are placed at random over the part of the table the camera sees from home (and a
margin around it, which the servo may bring into view), never touching the target or each other:
their bounding circles keep ``clearance`` apart.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..camera import Camera
from .objects import CLUTTER, LOOKALIKES, sprite
from .render import Item
from .scene import Scene


def footprint(scene: Scene, camera: Camera, pose: pin.SE3) -> tuple[np.ndarray, np.ndarray]:
    """The table-frame box ``(lo, hi)`` (2,), (2,) in m seen by ``camera`` from ``pose``."""
    uv = np.array([[0, 0], [camera.width - 1, 0], [camera.width - 1, camera.height - 1], [0, camera.height - 1]], float)
    n = scene.axes[:, 2]
    pts = []
    for p in uv:
        ray = pose.rotation @ camera.ray(p)
        hit = pose.translation + ray * ((scene.origin - pose.translation) @ n) / (ray @ n)
        pts.append([(hit - scene.origin) @ scene.axes[:, 0], (hit - scene.origin) @ scene.axes[:, 1]])
    pts = np.array(pts)
    return pts.min(0), pts.max(0)


def _radius(model: str) -> float:
    L, S = sprite(model).size
    return 0.5 * float(np.hypot(L, S))


def layout(scene: Scene, camera: Camera, home: pin.SE3, target: str, rng: np.random.Generator, n: int = 5,
           clearance: float = 0.004, margin: float = 0.2) -> list[Item]:
    """``n`` distractors for the clutter scene (the first ones look-alikes of ``target``).

    Args:
        home: the camera's home pose; the region is its footprint grown by ``margin`` (fraction).
        clearance: m kept between bounding circles (and from the target).
    """
    lo, hi = footprint(scene, camera, home)
    mid, half = (lo + hi) / 2, (hi - lo) / 2 * (1 + margin)
    t_xy = np.array([(scene.center - scene.origin) @ scene.axes[:, 0], (scene.center - scene.origin) @ scene.axes[:, 1]])
    placed: list[tuple[np.ndarray, float]] = [(t_xy, _radius(target))]
    looks = LOOKALIKES.get(target, ())
    wanted = list(rng.permutation(looks)[: max(1, min(len(looks), n // 2))]) if looks else []
    wanted += list(rng.choice(CLUTTER, size=max(0, n - len(wanted))))
    items: list[Item] = []
    for k, model in enumerate(wanted):
        r = _radius(model)
        # look-alikes inside the home view itself, the rest anywhere in the region
        box = (hi - lo) / 2 - r if k < len(looks) and model in looks else half - r
        for _ in range(200):
            xy = mid + rng.uniform(-1, 1, 2) * np.maximum(box, 0.0)
            if all(np.hypot(*(xy - c)) >= r + rc + clearance for c, rc in placed):
                placed.append((xy, r))
                items.append(Item(str(model), (float(xy[0]), float(xy[1])), float(rng.uniform(-np.pi, np.pi))))
                break
    return items
