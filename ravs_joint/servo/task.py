"""A servo task: the target object and where it must end up in the image.

A task YAML (``configs/tasks/NAME.yaml`` or any file given to ``--task``) holds ``name``,
``object_size`` (m, the long and short side of the object's oriented box), ``symmetry_period``
(rad: π for a box, which looks the same turned by π), ``phi_target`` (rad, the box angle φ* to
reach), ``target_px`` (the pixel ξ to bring the box centre to; null for the image centre) and
``working_distance`` (m from the camera to the table at home: one number, or a mapping of
camera names to numbers with an optional ``default``).

:class:`TaskSpec` is that file, checked once; every consumer (scene, detectors, datasets,
planners) receives it instead of reading the file again.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..config import check_keys, load_named, mapping, number, numbers, positive
from ..errors import ConfigError

TASK_KEYS = ("name", "object_size", "symmetry_period", "phi_target", "target_px", "working_distance")


@dataclass(frozen=True)
class TaskSpec:
    """The target object and the goal in the image.

    Attributes:
        name: the task's name; also the name of its drawn model and shipped weights, if any.
        object_size: ``(long, short)`` sides of the object's oriented box (m), long ≥ short.
        symmetry_period: the angle (rad) by which a turned object looks the same (π for a box).
        phi_target: the box angle φ* to reach (rad, the OBB angle convention).
        target_px: the pixel ξ ``(u, v)`` to reach, or None for the image centre.
        working_distance: camera name → distance (m) from the camera to the table at home;
            the key ``default`` serves every other camera.
    """

    name: str
    object_size: tuple[float, float]
    symmetry_period: float = float(np.pi)
    phi_target: float = 0.0
    target_px: tuple[float, float] | None = None
    working_distance: tuple[tuple[str, float], ...] = (("default", 0.3),)

    @property
    def aspect(self) -> float:
        """Long side over short side of the object's box (≥ 1)."""
        return self.object_size[0] / self.object_size[1]

    def distance(self, camera: str) -> float:
        """Working distance (m) for the camera named ``camera``.

        Raises:
            ConfigError: no distance for that camera and no ``default``.
        """
        table = dict(self.working_distance)
        if camera in table:
            return table[camera]
        if "default" in table:
            return table["default"]
        raise ConfigError(f"task.working_distance: no distance for camera '{camera}' and no 'default' "
                          f"(given for: {', '.join(table)})")

    def target(self, width: int, height: int) -> np.ndarray:
        """The target pixel ξ (2,) px for an image of ``width`` × ``height`` px."""
        return np.array(self.target_px if self.target_px is not None else (width / 2.0, height / 2.0), dtype=float)

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], where: str = "task") -> "TaskSpec":
        """Build from a task mapping (the module docstring lists the keys).

        Raises:
            ConfigError: an unknown key, a missing size, a value of the wrong kind, named by its key.
        """
        mapping(cfg, where)
        check_keys(cfg, TASK_KEYS, where)
        if cfg.get("object_size") is None:
            raise ConfigError(f"{where}.object_size: missing (the object's box, [long, short] in m)")
        size = numbers(cfg["object_size"], f"{where}.object_size", 2)
        long_, short = (positive(v, f"{where}.object_size[{i}]") for i, v in enumerate(size))
        if short > long_:
            raise ConfigError(f"{where}.object_size: give the long side first, got {size}")
        target = cfg.get("target_px")
        target_px = None if target is None else tuple(numbers(target, f"{where}.target_px", 2))
        wd = cfg.get("working_distance", 0.3)
        if isinstance(wd, Mapping):
            if not wd:
                raise ConfigError(f"{where}.working_distance: an empty mapping (give camera: metres, or one number)")
            table = tuple((str(k), positive(v, f"{where}.working_distance.{k}")) for k, v in wd.items())
        else:
            table = (("default", positive(wd, f"{where}.working_distance")),)
        return cls(str(cfg.get("name", where)), (long_, short),
                   positive(cfg.get("symmetry_period", np.pi), f"{where}.symmetry_period"),
                   number(cfg.get("phi_target", 0.0), f"{where}.phi_target"), target_px, table)  # type: ignore[arg-type]

    @classmethod
    def load(cls, task: "str | Path | TaskSpec") -> "TaskSpec":
        """``task`` itself, or a packaged task name or task YAML file read once (a file without a
        ``name`` is named by its stem).

        Raises:
            ConfigError: an unknown task, or a task file out of shape.
        """
        if isinstance(task, TaskSpec):
            return task
        return cls.from_config({"name": Path(task).stem, **load_named("tasks", str(task))})
