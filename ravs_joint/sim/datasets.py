"""Rendered training and test data: random views of a task's scene, for any camera.

A view is the table seen from above at the task's working distance (±12 %), the camera tilted by
up to 3°, the target anywhere in the image at any yaw (or, for test sets, within the paper's
large initial error), clutter with look-alikes, random tables, lighting, shadows, noise and
motion blur. No robot is needed: the camera pose is drawn directly.

:class:`RenderedSource` feeds :func:`ravs_joint.perception.training.train` (locator inputs
rendered at twice their size and area-resampled; refiner crops rendered directly through a
view affine, or cut from a full image by the detector's own crop function for a share of them);
:func:`export` writes a YOLO-OBB folder (:mod:`ravs_joint.perception.dataset`).

Torch-free: the geometry and the augmentation come from :mod:`ravs_joint.perception.geometry` and
:mod:`ravs_joint.perception.augment`, so exporting a dataset needs no network.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping, Sequence

import cv2
import numpy as np
import pinocchio as pin

from ..camera import Camera
from ..config import load_named
from ..errors import ConfigError
from ..perception.augment import FolderSource, crop_target, locator_example, perturbed_guess, photometric
from ..perception.dataset import write_label
from ..perception.geometry import CROP, LOC_SIZE, crop_affine
from ..perception.obb import OBB
from ..servo.task import TaskSpec
from .clutter import layout
from .render import Appearance, Renderer, scaled_camera, target_sprite
from .scene import Scene


def load_task(task: str | TaskSpec) -> TaskSpec:
    """The task to render: a :class:`TaskSpec`, or a task name or YAML file read into one; its
    ``name`` must be a drawn model.

    Raises:
        ConfigError: an unknown task, a task file out of shape, or no drawn model of its name.
    """
    spec = TaskSpec.load(task)
    target_sprite(spec.name)
    return spec


@dataclass
class View:
    """One random view: the renderer, the camera and its pose, the twist during exposure, the truth."""

    renderer: Renderer
    camera: Camera
    pose: pin.SE3
    twist: np.ndarray | None
    truth: OBB


def random_scene(task: TaskSpec, camera: Camera, rng: np.random.Generator, scene: str = "clutter",
                 initial: str = "any", distance_spread: float = 0.12,
                 table_weights: Mapping[str, float] | None = None) -> tuple[Renderer, float]:
    """A random table scene for ``task`` seen by ``camera`` at a working distance drawn within
    ±``distance_spread``; returns its renderer and that distance (m).

    Args:
        scene: ``normal`` or ``clutter`` (3-6 distractors, look-alikes first).
        initial: ``any`` (the target anywhere in view, any yaw) or ``large`` (within 70 mm and ±25°
            of the aligned pose: the paper's large initial errors).
        table_weights: relative weights of the table kinds (:meth:`Appearance.random`).
    """
    Z = task.distance(camera.name) * float(rng.uniform(1 - distance_spread, 1 + distance_spread))
    home = pin.SE3(np.eye(3), np.array([0.0, 0.0, -Z]))
    ctr = np.array([camera.width / 2, camera.height / 2])
    if initial == "large":
        r, a = 0.070 * np.sqrt(rng.uniform()), rng.uniform(0, 2 * np.pi)
        offset = (r * np.cos(a), r * np.sin(a), np.deg2rad(rng.uniform(-25, 25)))
    else:
        half = np.array([camera.width, camera.height]) / 2 / camera.fx * Z
        offset = (*(rng.uniform(-0.8, 0.8, 2) * half), rng.uniform(-np.pi / 2, np.pi / 2))
    sc = Scene.place(home, camera, Z, ctr, 0.0, offset, task.object_size, task.symmetry_period)
    items = layout(sc, camera, home, task.name, rng, n=int(rng.integers(3, 7))) if scene == "clutter" else []
    return Renderer(sc, task.name, items, Appearance.random(rng, table_weights=table_weights), seed=int(rng.integers(1 << 30))), Z


def random_view(renderer: Renderer, camera: Camera, Z: float, rng: np.random.Generator, move: bool = True,
                tries: int = 20) -> View | None:
    """A camera pose over ``renderer``'s scene (tilted up to 3°; with ``move``, also shifted and
    turned about its axis at random) and the truth; None when no pose shows the whole target."""
    for _ in range(tries):
        tilt = pin.rpy.rpyToMatrix(*np.deg2rad(rng.uniform(-3, 3, 2)), rng.uniform(-np.pi, np.pi) if move else 0.0)
        shift = np.zeros(3)
        if move:
            half = np.array([camera.width, camera.height]) / 2 / camera.fx * Z
            shift[:2] = (renderer.scene.center[:2] + rng.uniform(-0.9, 0.9, 2) * half * 0.8) * (rng.random() < 0.8)
        pose = pin.SE3(tilt, np.array([shift[0], shift[1], -Z]))
        truth = renderer.scene.truth_obb(pose, camera)
        if truth is not None:
            twist = None
            if rng.random() < 0.5:
                v = rng.normal(size=3) * np.array([1, 1, 0.1])
                twist = np.concatenate([v / max(np.linalg.norm(v), 1e-9) * rng.uniform(0, 0.06), [0, 0, rng.uniform(-0.4, 0.4)]])
            return View(renderer, camera, pose, twist, truth)
        if not move:
            return None
    return None


def load_cameras(names: Sequence[str]) -> list[Camera]:
    out = []
    for n in names:
        cfg = load_named("cameras", n)
        cfg.setdefault("name", n)
        out.append(Camera.from_config(cfg, f"camera {n}"))
    return out


@dataclass
class RenderedSource:
    """Training examples drawn from random rendered views of ``task`` (both cameras by default).

    Attributes:
        full_image_share: share of refiner crops cut from a full rendered image (cameras up to
            ``full_image_max_px`` pixels) by the detector's own crop function; the others are
            rendered straight into the crop.
        table_weights: relative weights of the table kinds (default: all alike).
    """

    task: TaskSpec
    cameras: list[Camera] = field(default_factory=lambda: load_cameras(["d435", "aca2040"]))
    clutter_share: float = 0.75
    full_image_share: float = 0.3
    full_image_max_px: int = 640 * 480
    views_per_scene: int = 12
    pool: int = 8
    table_weights: dict[str, float] | None = None
    _scenes: list = field(default_factory=list)

    def _view(self, rng: np.random.Generator) -> View:
        """A view of one of ``pool`` live scenes; each is replaced after ``views_per_scene`` views."""
        while True:
            if len(self._scenes) < self.pool:
                cam = self.cameras[int(rng.integers(len(self.cameras)))]
                kind = "clutter" if rng.random() < self.clutter_share else "normal"
                self._scenes.append([*random_scene(self.task, cam, rng, kind, table_weights=self.table_weights), cam, self.views_per_scene])
            k = int(rng.integers(len(self._scenes)))
            renderer, Z, cam, left = self._scenes[k]
            if left <= 1:
                self._scenes.pop(k)
            else:
                self._scenes[k][3] = left - 1
            v = random_view(renderer, cam, Z, rng)
            if v is not None:
                return v

    def locator_examples(self, rng: np.random.Generator, n: int) -> list:
        out = []
        for _ in range(n):
            v = self._view(rng)
            s = 2.0 * min(LOC_SIZE[1] / v.camera.width, LOC_SIZE[0] / v.camera.height)
            cam2 = scaled_camera(v.camera, s, round(v.camera.width * s), round(v.camera.height * s))
            absent = rng.random() < 0.04      # now and then an image without the target
            img = v.renderer.render(cam2, v.pose, v.twist, rng, hide_target=absent)
            labels = [] if absent else [v.renderer.scene.truth_obb(v.pose, cam2)]
            out.append(locator_example(img, [o for o in labels if o is not None], rng, augment=True))
        return out

    def refiner_examples(self, rng: np.random.Generator, n: int) -> list:
        out: list = []
        while len(out) < n:
            v = self._view(rng)
            cam, truth = v.camera, v.truth
            if cam.width * cam.height <= self.full_image_max_px and rng.random() < self.full_image_share:
                img = v.renderer.render(cam, v.pose, v.twist, rng)
                src = FolderSource([img], [[truth]])
                out.extend(src.refiner_examples(rng, 4))
                continue
            for _ in range(4):
                if rng.random() < 0.18:
                    # a crop on a look-alike or a distractor (or the table): the target absent
                    objs = v.renderer.object_pixels(cam, v.pose)[1:]
                    if objs and rng.random() < 0.8:
                        _, uv, ang = objs[int(rng.integers(len(objs)))]
                        cx, cy = uv + rng.normal(0, 0.05, 2) * truth.w
                    else:
                        cx, cy, ang = rng.uniform(0, cam.width), rng.uniform(0, cam.height), rng.uniform(-np.pi, np.pi)
                    if np.hypot(cx - truth.cx, cy - truth.cy) < 0.7 * truth.w:
                        continue
                    A = crop_affine(cx, cy, ang, truth.w * float(np.exp(rng.normal(0, 0.15))))
                    out.append((photometric(v.renderer.render(cam, v.pose, v.twist, rng, view=A, size=(CROP, CROP)), rng, 0.5), None))
                    continue
                g = perturbed_guess(truth, rng, fine=rng.random() < 0.4)
                A = crop_affine(*g)
                crop = v.renderer.render(cam, v.pose, v.twist, rng, view=A, size=(CROP, CROP))
                out.append((photometric(crop, rng, 0.5), crop_target(A, truth, g[2])))
        return out[:n]


def export(task: str | TaskSpec, scene: str, n: int, out: str | Path, cameras: Sequence[str] = ("d435", "aca2040"), seed: int = 0,
           initial: str = "any", split: bool = False, progress=None) -> int:
    """Write ``n`` rendered images of ``task`` (a :class:`TaskSpec`, a task name or a YAML file)
    and their YOLO-OBB labels (:func:`ravs_joint.perception.dataset.write_label`) under ``out``.

    Images alternate between ``cameras``; with ``split``, 75 % go to ``train/`` and 25 % to ``val/``.
    Returns the number written.

    Raises:
        ConfigError: an unknown task or camera, a task file out of shape.
    """
    tv = load_task(task)
    cams = load_cameras(cameras)
    root = Path(out)
    rng = np.random.default_rng(seed)
    k = 0
    while k < n:
        cam = cams[k % len(cams)]
        renderer, Z = random_scene(tv, cam, rng, scene, initial, distance_spread=0.10)
        v = random_view(renderer, cam, Z, rng, move=initial == "any")
        if v is None:
            continue
        img = v.renderer.render(cam, v.pose, v.twist, rng)
        sub = ("train" if k % 4 != 3 else "val") if split else ""
        name = f"{tv.name}_{scene}_{cam.name}_{k:05d}"
        (root / "images" / sub).mkdir(parents=True, exist_ok=True)
        (root / "labels" / sub).mkdir(parents=True, exist_ok=True)
        cv2.imwrite(str(root / "images" / sub / f"{name}.png"), img)
        write_label(root / "labels" / sub / f"{name}.txt", [v.truth], cam.width, cam.height)
        k += 1
        if progress is not None:
            progress(k, n)
    return k
