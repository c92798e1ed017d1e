"""The camera image of the table scene: planar objects on a textured table, through the pinhole model.

Everything in the scene lies on the table plane, so every layer is a homography warp: the table
texture (lighting fixed in the world, baked into it) and each object's sprite (premultiplied
colour and coverage), with a soft shadow, motion blur from the camera's twist during the
exposure, and sensor noise. A window or a rescaled view of the image is just another camera
(shifted or scaled intrinsics), so crops render as cheaply as their size.

Pixel convention: OpenCV's, pixel centres at integer coordinates, the same as
:meth:`Camera.project`; the ground-truth OBB of :meth:`Scene.truth_obb` is therefore exact
for the rendered image.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Mapping, Sequence

import cv2
import numpy as np
import pinocchio as pin

from ..camera import Camera
from ..errors import ConfigError
from .objects import MODELS, TARGETS, Sprite, sprite
from .scene import Scene
from .textures import KINDS, TABLE_SIDE, table_texture


@dataclass(frozen=True)
class Item:
    """An object on the table: ``model`` (a :data:`objects.MODELS` name), ``xy`` its centre in the
    table frame (m) and ``yaw`` (rad, from ``x_t`` toward ``y_t``)."""

    model: str
    xy: tuple[float, float]
    yaw: float


@dataclass(frozen=True)
class Appearance:
    """How a scene looks; drawn once per scene (all values reproducible from a seed).

    Attributes:
        table: texture kind (:data:`textures.KINDS`); ``table_seed`` its seed; ``table_angle`` (rad)
            how the texture lies on the table (a cutting mat is not squared to the camera).
        gain: overall brightness (1 = nominal); ``tint`` (3,) per-channel BGR factors.
        gradient: (2,) brightness change per 0.1 m along ``x_t``, ``y_t`` (light fixed in the world).
        shadow: shadow darkness in [0, 1]; ``shadow_offset`` (2,) m in the table frame.
        noise: sensor noise sigma (grey levels, 0-255).
        exposure: exposure time (s) for motion blur.
    """

    table: str = "wood"
    table_seed: int = 0
    gain: float = 1.0
    tint: tuple[float, float, float] = (1.0, 1.0, 1.0)
    gradient: tuple[float, float] = (0.0, 0.0)
    shadow: float = 0.2
    shadow_offset: tuple[float, float] = (0.0006, 0.0006)
    noise: float = 2.0
    exposure: float = 0.004
    table_angle: float = 0.0

    @classmethod
    def random(cls, rng: np.random.Generator, exposure: float | None = None,
               table_weights: Mapping[str, float] | None = None) -> "Appearance":
        """A random appearance: any table, brightness 0.6-1.35, tint ±10 %, gradients, shadows, noise 0.5-4.

        Args:
            table_weights: relative weight of a table kind (default 1 each), to show hard tables
                (a cutting mat's grid lines) more often.
        """
        ang = rng.uniform(0, 2 * np.pi)
        off = rng.uniform(0.0002, 0.0015)
        if table_weights is None:
            table = str(rng.choice(KINDS))
        else:
            w = np.array([float(table_weights.get(k, 1.0)) for k in KINDS])
            table = KINDS[int(rng.choice(len(KINDS), p=w / w.sum()))]
        return cls(table, int(rng.integers(1 << 30)), float(rng.uniform(0.6, 1.35)),
                   tuple(float(x) for x in rng.uniform(0.9, 1.1, 3)), tuple(float(x) for x in rng.uniform(-0.25, 0.25, 2)),
                   float(rng.uniform(0.0, 0.35)), (off * np.cos(ang), off * np.sin(ang)), float(rng.uniform(0.5, 4.0)),
                   float(rng.uniform(0.001, 0.012) if exposure is None else exposure), float(rng.uniform(-np.pi, np.pi)))


def blur_vector(camera: Camera, depth: float, uv: np.ndarray, twist: np.ndarray, exposure: float) -> np.ndarray:
    """Image displacement (2,) px of a static point at pixel ``uv`` and ``depth`` (m) during the
    exposure (s), for the camera twist (6,) ``(v, ω)`` in the camera frame (interaction matrix of a point)."""
    x, y = (uv[0] - camera.cx) / camera.fx, (uv[1] - camera.cy) / camera.fy
    v, w = twist[:3], twist[3:]
    xd = -v[0] / depth + x * v[2] / depth + x * y * w[0] - (1 + x * x) * w[1] + y * w[2]
    yd = -v[1] / depth + y * v[2] / depth + (1 + y * y) * w[0] - x * y * w[1] - x * w[2]
    return np.array([camera.fx * xd, camera.fy * yd]) * exposure


def _line_kernel(d: np.ndarray) -> np.ndarray | None:
    """A normalised line kernel along ``d`` (px), centred; None when the blur is negligible."""
    length = float(np.hypot(*d))
    if length < 0.3:
        return None
    r = int(np.ceil(length / 2)) + 1
    k = np.zeros((2 * r + 1, 2 * r + 1), np.float32)
    n = max(2, int(np.ceil(length * 4)))
    for s in np.linspace(-0.5, 0.5, n):
        x, y = r + s * d[0], r + s * d[1]
        x0, y0 = int(np.floor(x)), int(np.floor(y))
        fx, fy = x - x0, y - y0
        k[y0, x0] += (1 - fx) * (1 - fy)
        k[y0, x0 + 1] += fx * (1 - fy)
        k[y0 + 1, x0] += (1 - fx) * fy
        k[y0 + 1, x0 + 1] += fx * fy
    return k / k.sum()


def scaled_camera(camera: Camera, scale: float, width: int, height: int) -> Camera:
    """The camera seeing the same view resampled by ``scale`` (pixel centres kept)."""
    return replace(camera, width=int(width), height=int(height), fx=camera.fx * scale, fy=camera.fy * scale,
                   cx=(camera.cx + 0.5) * scale - 0.5, cy=(camera.cy + 0.5) * scale - 0.5)


def window_camera(camera: Camera, x0: int, y0: int, width: int, height: int) -> Camera:
    """The camera seeing only the window ``[x0, x0+width) × [y0, y0+height)`` of ``camera``'s image."""
    return replace(camera, width=int(width), height=int(height), cx=camera.cx - x0, cy=camera.cy - y0)


@dataclass
class Renderer:
    """Renders one scene: the table, the target and ``items`` (distractors), as seen from a pose.

    Attributes:
        scene: geometry (table frame, target pose and size).
        target: the target's model name.
        items: further objects on the table.
        look: the scene's :class:`Appearance`.
        seed: seeds the per-frame noise.
        texture_px: the table texture's side (px).
        keep_last: keep the last noise-free image and give it again (with new noise) while the
            camera, its twist and the view are exactly those it was drawn for: an arm at rest is
            drawn once. The images are the same either way.
    """

    scene: Scene
    target: str
    items: Sequence[Item] = ()
    look: Appearance = field(default_factory=Appearance)
    seed: int = 0
    texture_px: int = 1280
    keep_last: bool = True

    def __post_init__(self) -> None:
        self._rng = np.random.default_rng(self.seed)
        tex = table_texture(self.look.table, np.random.default_rng(self.look.table_seed), self.texture_px).astype(np.float32)
        n = self.texture_px
        self._tex_ppm = n / TABLE_SIDE
        c = (n - 1) / 2
        g = np.linspace(-c, c, n, dtype=np.float32) / self._tex_ppm / 0.1
        field_ = 1.0 + self.look.gradient[0] * g[None, :] + self.look.gradient[1] * g[:, None]
        tex *= (self.look.gain * np.clip(field_, 0.3, 2.0))[..., None] * np.array(self.look.tint, np.float32)
        self._tex = np.clip(tex, 0, 255).astype(np.uint8)
        sc = self.scene
        objs = [(self.target, (float((sc.center - sc.origin) @ sc.axes[:, 0]), float((sc.center - sc.origin) @ sc.axes[:, 1])),
                 sc.yaw)] + [(it.model, it.xy, it.yaw) for it in self.items]
        self._objects = []
        for model, xy, yaw in objs:
            spr = sprite(model)
            light = self.look.gain * (1.0 + self.look.gradient[0] * xy[0] / 0.1 + self.look.gradient[1] * xy[1] / 0.1)
            self._objects.append((spr, np.array(xy, float), float(yaw),
                                  np.array(self.look.tint, np.float32) * np.float32(np.clip(light, 0.3, 2.0))))
        self._noise: dict[tuple[int, int], np.ndarray] = {}
        self._lit: dict[tuple[int, int], np.ndarray] = {}
        self._last: tuple[tuple, np.ndarray] | None = None     # the last noise-free image and what it was drawn from

    @property
    def table_image(self) -> np.ndarray:
        """The table texture as lit (BGR uint8, side :attr:`texture_px`): the look's gain, tint and
        gradient baked in. Its pixel ``(j, i)`` (centre) lies at ``origin + (j − c) x + (i − c) y``
        over :attr:`table_ppm`, ``c = (texture_px − 1) / 2``, ``x, y`` the table axes turned by
        the look's ``table_angle``."""
        return self._tex

    @property
    def table_ppm(self) -> float:
        """The table texture's pixels per metre."""
        return self._tex_ppm

    @property
    def placed(self) -> list[tuple[Sprite, np.ndarray, float, np.ndarray]]:
        """Every object drawn, the target first: its sprite, its centre (2,) in the table frame
        (m), its yaw (rad) and its light (3,) BGR factors (the look's tint and gradient there)."""
        return list(self._objects)

    def _lit_level(self, i: int, lv_index: int) -> np.ndarray:
        """Object ``i``'s sprite level ``lv_index`` with its colour premultiplied by the object's
        light and by 255 (BGRA float32, alpha unchanged): computed once per renderer, so a frame
        composites with one multiply and one add."""
        key = (i, lv_index)
        lit = self._lit.get(key)
        if lit is None:
            spr, _, _, light = self._objects[i]
            lit = spr.levels[lv_index].bgra * np.append(light * 255.0, 1.0).astype(np.float32)
            self._lit[key] = lit
        return lit

    # ------------------------------------------------------------------ geometry
    def _world(self, xy: np.ndarray) -> np.ndarray:
        sc = self.scene
        return sc.origin + xy[0] * sc.axes[:, 0] + xy[1] * sc.axes[:, 1]

    @staticmethod
    def _H(K: np.ndarray, pose: pin.SE3, ex: np.ndarray, ey: np.ndarray, origin: np.ndarray) -> np.ndarray:
        """Homography from plane-grid px (axes ``ex, ey`` per px, grid origin at ``origin``) to image px."""
        Rt = pose.rotation.T
        return K @ np.column_stack([Rt @ ex, Rt @ ey, Rt @ (origin - pose.translation)])

    def _sprite_H(self, K: np.ndarray, pose: pin.SE3, lv, xy: np.ndarray, yaw: float,
                  shift: np.ndarray | None = None) -> np.ndarray:
        sc = self.scene
        a = np.cos(yaw) * sc.axes[:, 0] + np.sin(yaw) * sc.axes[:, 1]
        b = -np.sin(yaw) * sc.axes[:, 0] + np.cos(yaw) * sc.axes[:, 1]
        centre = self._world(xy if shift is None else xy + shift)
        return self._H(K, pose, a / lv.ppm, b / lv.ppm, centre - (lv.c[0] * a + lv.c[1] * b) / lv.ppm)

    def object_pixels(self, camera: Camera, pose: pin.SE3) -> list[tuple[str, np.ndarray, float]]:
        """Every object's model, image centre (2,) px and image angle of its long axis (rad)."""
        out = []
        for spr, xy, yaw, _ in self._objects:
            H = self._sprite_H(camera.K, pose, spr.levels[0], xy, yaw)
            c0 = np.array(spr.levels[0].c)
            p = H @ np.array([c0[0], c0[1], 1.0])
            q = H @ np.array([c0[0] + 10.0, c0[1], 1.0])
            u, v = p[:2] / p[2], q[:2] / q[2]
            out.append((spr.name, u, float(np.arctan2(v[1] - u[1], v[0] - u[0]))))
        return out

    # ------------------------------------------------------------------ rendering
    def render(self, camera: Camera, pose: pin.SE3, twist: np.ndarray | None = None,
               rng: np.random.Generator | None = None, view: np.ndarray | None = None,
               size: tuple[int, int] | None = None, hide_target: bool = False) -> np.ndarray:
        """The BGR uint8 image seen from ``pose`` (camera in base frame).

        Args:
            twist: (6,) camera twist ``(v, ω)`` in its own frame during the exposure (m/s, rad/s),
                for motion blur; None = still.
            rng: noise generator; the renderer's own seeded one by default.
            view: optional (2, 3) or (3, 3) affine from ``camera``'s pixels to the output's (a crop:
                any shift, scale and in-plane turn), with ``size`` (width, height) of the output.
                Default: the camera's own image.
            hide_target: draw the scene without its target (negative examples).
        """
        rng = self._rng if rng is None else rng
        # a camera at rest sees the same scene again: draw it once, only the sensor noise is new
        key = (camera, pose.homogeneous.tobytes(), None if twist is None else np.asarray(twist, float).tobytes(),
               None if view is None else np.asarray(view, float).tobytes(), size, hide_target)
        if self.keep_last and self._last is not None and self._last[0] == key:
            return self.add_noise(self._last[1], rng)
        clean = self._draw(camera, pose, twist, view, size, hide_target)
        self._last = (key, clean) if self.keep_last else None
        return self.add_noise(clean, rng)

    def _draw(self, camera: Camera, pose: pin.SE3, twist: np.ndarray | None, view: np.ndarray | None,
              size: tuple[int, int] | None, hide_target: bool) -> np.ndarray:
        """The noise-free image of :meth:`render` (the same arguments but ``rng``)."""
        V = np.eye(3) if view is None else np.vstack([np.asarray(view, float)[:2], [0, 0, 1.0]])
        W, H = (camera.width, camera.height) if size is None else (int(size[0]), int(size[1]))
        K = V @ camera.K
        vscale = float(np.sqrt(abs(np.linalg.det(V[:2, :2]))))
        n = self.scene.axes[:, 2]
        depth = float((self.scene.origin - pose.translation) @ n) / max(float(pose.rotation[:, 2] @ n), 1e-6)
        img_ppm = 0.5 * (camera.fx + camera.fy) / max(depth, 1e-6) * vscale
        centre_uv = np.array([camera.cx, camera.cy])
        d = (V[:2, :2] @ blur_vector(camera, depth, centre_uv, twist, self.look.exposure) if twist is not None else np.zeros(2))

        # table: rendered at the texture's own resolution at most, then resampled to the image
        s = min(1.0, self._tex_ppm / img_ppm)
        wt, ht = max(2, int(np.ceil(W * s))), max(2, int(np.ceil(H * s)))
        S = np.array([[s, 0, 0.5 * s - 0.5], [0, s, 0.5 * s - 0.5], [0, 0, 1.0]])
        c = (self.texture_px - 1) / 2
        ca, sa = np.cos(self.look.table_angle), np.sin(self.look.table_angle)
        x_t = ca * self.scene.axes[:, 0] + sa * self.scene.axes[:, 1]
        y_t = -sa * self.scene.axes[:, 0] + ca * self.scene.axes[:, 1]
        Ht = self._H(S @ K, pose, x_t / self._tex_ppm, y_t / self._tex_ppm, self.scene.origin - c * (x_t + y_t) / self._tex_ppm)
        table = cv2.warpPerspective(self._tex, Ht, (wt, ht), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        k = _line_kernel(d * s)
        if k is not None:
            table = cv2.filter2D(table, -1, k, borderType=cv2.BORDER_REFLECT)
        if (wt, ht) != (W, H):
            # back to full resolution (cv2.resize keeps pixel centres, as S does)
            table = cv2.resize(table, (W, H), interpolation=cv2.INTER_LINEAR)
        out = table            # a fresh array: the objects are drawn into it

        kernel = _line_kernel(d)
        pad = int(np.ceil(np.hypot(*d))) + 3
        sh = self.look.shadow_offset
        shadow_px = np.hypot(*sh) * img_ppm * 3 + 2
        for i in range(1 if hide_target else 0, len(self._objects)):
            spr, xy, yaw, _ = self._objects[i]
            k_lv = spr.level_index(img_ppm)
            lv = spr.levels[k_lv]
            Hs = self._sprite_H(K, pose, lv, xy, yaw)
            h_, w_ = lv.bgra.shape[:2]
            corners = np.array([[0, 0, 1], [w_ - 1, 0, 1], [w_ - 1, h_ - 1, 1], [0, h_ - 1, 1]], float) @ Hs.T
            if np.any(corners[:, 2] <= 0):
                continue
            uv = corners[:, :2] / corners[:, 2:]
            x0c = max(int(np.floor(uv[:, 0].min() - pad - shadow_px)), 0)
            y0c = max(int(np.floor(uv[:, 1].min() - pad - shadow_px)), 0)
            x1c = min(int(np.ceil(uv[:, 0].max() + pad + shadow_px)) + 1, W)
            y1c = min(int(np.ceil(uv[:, 1].max() + pad + shadow_px)) + 1, H)
            if x1c <= x0c or y1c <= y0c:
                continue
            T = np.array([[1, 0, -x0c], [0, 1, -y0c], [0, 0, 1.0]])
            roi = (x1c - x0c, y1c - y0c)
            lit = self._lit_level(i, k_lv)
            layer = cv2.warpPerspective(lit, T @ Hs, roi, flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
            if kernel is not None:
                layer = cv2.filter2D(layer, -1, kernel, borderType=cv2.BORDER_CONSTANT)
            keep = 1.0 - layer[..., 3]               # what the object leaves of the table
            if self.look.shadow > 0:
                Hsh = self._sprite_H(K, pose, lv, xy, yaw, np.array(sh))
                a_sh = cv2.warpPerspective(lv.alpha, T @ Hsh, roi, flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
                k_sh = 2 * int(max(0.5, np.hypot(*sh) * img_ppm)) + 1
                a_sh = cv2.stackBlur(a_sh, (k_sh, k_sh)) if k_sh > 1 else a_sh
                keep *= 1.0 - self.look.shadow * a_sh
            bg = out[y0c:y1c, x0c:x1c].astype(np.float32)
            bg *= keep[..., None]
            bg += layer[..., :3]
            out[y0c:y1c, x0c:x1c] = cv2.convertScaleAbs(bg)     # rounds and saturates to uint8
        return out

    def add_noise(self, img: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Gaussian sensor noise: a window of a per-size noise bank at a random offset, added as
        its positive and negative parts with uint8 saturation (two SIMD passes). Always a new
        array: ``img`` may be the kept image of :meth:`render`."""
        sigma = self.look.noise
        if sigma <= 0:
            return img.copy()
        H, W = img.shape[:2]
        bank = self._noise.get((H, W))
        if bank is None:
            n = np.round(np.random.default_rng(self.seed + 1).normal(0, sigma, (H + 61, W + 67, 3)))
            bank = (np.clip(n, 0, 255).astype(np.uint8), np.clip(-n, 0, 255).astype(np.uint8))
            self._noise[(H, W)] = bank
        oy, ox = int(rng.integers(61)), int(rng.integers(67))
        pos, neg = bank[0][oy:oy + H, ox:ox + W], bank[1][oy:oy + H, ox:ox + W]
        return cv2.subtract(cv2.add(img, pos), neg)


def target_sprite(task: str) -> Sprite:
    """The drawn model of the task named ``task`` (a target, or any other drawn model).

    Raises:
        ConfigError: no drawn model of that name.
    """
    if task not in MODELS:
        raise ConfigError(f"task '{task}': no drawn model of that name to render (known: {', '.join(TARGETS)})")
    return sprite(task)
