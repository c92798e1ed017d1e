"""Procedural object models: the paper's dsub and horse, their look-alikes, clutter, a spare object.

Each model is drawn once, in its own frame on the table plane (x along the long side, y along
the short side, millimetres, origin at the centre of its oriented box), into a :class:`Sprite`:
premultiplied BGR colour and coverage (alpha) at a fine resolution, with a mip pyramid so the
renderer can resample it without aliasing.

The silhouette is rasterised at 4×4 supersampling from exact polygons and its box is fitted to
``size`` exactly, so the coverage crosses 1/2 on the true outline and the ground-truth OBB (the
projected box) is right to a hundredth of a millimetre. Interior detail (pins, mane, texture,
shading) is drawn at the sprite's own resolution.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Callable

import cv2
import numpy as np

_SS = 4  # silhouette supersampling


@dataclass(frozen=True)
class SpriteLevel:
    """One mip level: ``bgra`` (H, W, 4) float32, colour premultiplied by alpha in [0, 1];
    ``ppm`` px per metre; ``c`` (2,) the pixel (j, i) of the object's origin; ``alpha`` its coverage."""

    bgra: np.ndarray
    ppm: float
    c: tuple[float, float]
    alpha: np.ndarray = field(default=None, repr=False)   # (H, W) float32 coverage, contiguous

    def __post_init__(self) -> None:
        object.__setattr__(self, "alpha", np.ascontiguousarray(self.bgra[..., 3]))


@dataclass(frozen=True)
class Sprite:
    """A drawn object: ``size`` (long, short) in m, mip ``levels`` from the finest, ``height`` (m,
    for its shadow) and ``name``."""

    name: str
    size: tuple[float, float]
    levels: tuple[SpriteLevel, ...]
    height: float = 0.01

    def level_index(self, ppm: float) -> int:
        """The index of the coarsest level still at least as fine as ``ppm`` (px per m in the image)."""
        best = 0
        for k, lv in enumerate(self.levels):
            if lv.ppm >= ppm:
                best = k
        return best


@dataclass
class _Painter:
    """Draws in object millimetres onto a colour canvas and a supersampled silhouette mask."""

    L: float
    S: float
    ppmm: float                      # px per mm at base resolution
    margin: int = 4
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))

    def __post_init__(self) -> None:
        self.W = int(np.ceil(self.L * self.ppmm)) + 2 * self.margin
        self.H = int(np.ceil(self.S * self.ppmm)) + 2 * self.margin
        self.W += self.W % 2
        self.H += self.H % 2
        self.color = np.zeros((self.H, self.W, 3), np.float32)
        self.mask = np.zeros((self.H * _SS, self.W * _SS), np.uint8)
        self.c = ((self.W - 1) / 2.0, (self.H - 1) / 2.0)

    # coordinates -------------------------------------------------------------
    def px(self, pts_mm: np.ndarray) -> np.ndarray:
        """mm (N, 2) -> base pixel coordinates (N, 2)."""
        return np.asarray(pts_mm, float) * self.ppmm + np.array(self.c)

    def _fixed(self, pts_px: np.ndarray, scale: float = 1.0) -> np.ndarray:
        return np.round(pts_px * scale * 16.0).astype(np.int32).reshape(-1, 1, 2)

    # drawing -----------------------------------------------------------------
    def fill(self, pts_mm: np.ndarray, bgr, silhouette: bool = True, hole: bool = False) -> None:
        """Fill a polygon (N, 2) mm in colour ``bgr`` (0-1); add it to (or cut it from) the silhouette."""
        p = self.px(pts_mm)
        if bgr is not None:
            cv2.fillPoly(self.color, [self._fixed(p)], tuple(float(x) for x in bgr), cv2.LINE_AA, shift=4)
        if silhouette or hole:
            sub = (p + 0.5) * _SS - 0.5           # base pixel centre j -> subpixel centres
            cv2.fillPoly(self.mask, [self._fixed(sub)], 0 if hole else 255, cv2.LINE_8, shift=4)

    def line(self, pts_mm: np.ndarray, bgr, width_mm: float) -> None:
        p = self.px(pts_mm)
        cv2.polylines(self.color, [self._fixed(p)], False, tuple(float(x) for x in bgr),
                      max(1, int(round(width_mm * self.ppmm))), cv2.LINE_AA, shift=4)

    def texture(self, amount: float, streak: float = 0.0) -> None:
        """Multiplicative fine grain; ``streak`` > 0 stretches it along x (brushed metal), in mm."""
        n = self.rng.normal(size=(self.H, self.W)).astype(np.float32)
        if streak > 0:
            k = max(3, int(streak * self.ppmm) | 1)
            n = cv2.blur(n, (k, 1)) * np.sqrt(k)
        n = cv2.GaussianBlur(n, (0, 0), 0.6)
        self.color *= (1.0 + amount * n)[..., None]

    def shade(self, relief_mm: float = 1.2, strength: float = 0.35, light=(-0.6, -0.8)) -> None:
        """Lambert-like relief shading from the blurred silhouette (lit from ``light``, image axes)."""
        m = cv2.resize(self.mask, (self.W, self.H), interpolation=cv2.INTER_AREA).astype(np.float32) / 255.0
        h = cv2.GaussianBlur(m, (0, 0), max(0.5, relief_mm * self.ppmm))
        gx = cv2.Sobel(h, cv2.CV_32F, 1, 0, ksize=3) / 8.0
        gy = cv2.Sobel(h, cv2.CV_32F, 0, 1, ksize=3) / 8.0
        scale = relief_mm * self.ppmm
        s = 1.0 + strength * scale * (gx * light[0] + gy * light[1]) * -1.0
        self.color *= np.clip(s, 0.4, 1.6)[..., None]

    def sprite(self, name: str, height: float) -> Sprite:
        alpha = cv2.resize(self.mask, (self.W, self.H), interpolation=cv2.INTER_AREA).astype(np.float32) / 255.0
        bgra = np.dstack([np.clip(self.color, 0, 1) * alpha[..., None], alpha]).astype(np.float32)
        ppm, c = self.ppmm * 1000.0, self.c
        levels = [SpriteLevel(bgra, ppm, c)]
        while min(bgra.shape[:2]) > 16:
            h, w = bgra.shape[0] // 2 * 2, bgra.shape[1] // 2 * 2
            bgra = cv2.resize(bgra[:h, :w], (w // 2, h // 2), interpolation=cv2.INTER_AREA)
            ppm, c = ppm / 2.0, ((c[0] - 0.5) / 2.0, (c[1] - 0.5) / 2.0)
            levels.append(SpriteLevel(bgra, ppm, c))
        return Sprite(name, (self.L / 1000.0, self.S / 1000.0), tuple(levels), height)


# ----------------------------------------------------------------------------- shapes (mm)
def ellipse(c, axes, angle_deg: float = 0.0, n: int = 72) -> np.ndarray:
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    a = np.deg2rad(angle_deg)
    x, y = axes[0] * np.cos(t), axes[1] * np.sin(t)
    return np.column_stack([c[0] + x * np.cos(a) - y * np.sin(a), c[1] + x * np.sin(a) + y * np.cos(a)])


def rounded_rect(cx, cy, w, h, r, n: int = 10) -> np.ndarray:
    r = min(r, w / 2, h / 2)
    pts = []
    for (sx, sy, a0) in ((1, 1, 0), (-1, 1, 90), (-1, -1, 180), (1, -1, 270)):
        ox, oy = cx + sx * (w / 2 - r), cy + sy * (h / 2 - r)
        for t in np.deg2rad(np.linspace(a0, a0 + 90, n)):
            pts.append((ox + r * np.cos(t), oy + r * np.sin(t)))
    return np.array(pts)


def _fit_box(polys: list[np.ndarray], L: float, S: float) -> Callable[[np.ndarray], np.ndarray]:
    """Affine map sending the polygons' bounding box exactly onto [-L/2, L/2] x [-S/2, S/2]."""
    allp = np.vstack(polys)
    lo, hi = allp.min(0), allp.max(0)
    scale = np.array([L, S]) / (hi - lo)
    centre = (lo + hi) / 2
    return lambda p: (np.asarray(p, float) - centre) * scale


def _trapezoid(cx, w_top, w_bot, h, r: float = 1.0) -> np.ndarray:
    """D-sub shell outline (rounded trapezoid), wide side at -y."""
    c = np.array([[-w_top / 2, -h / 2], [w_top / 2, -h / 2], [w_bot / 2, h / 2], [-w_bot / 2, h / 2]])
    out = []
    for i in range(4):
        p0, p1, p2 = c[i - 1], c[i], c[(i + 1) % 4]
        d0, d1 = (p0 - p1) / np.linalg.norm(p0 - p1), (p2 - p1) / np.linalg.norm(p2 - p1)
        out.extend([p1 + d0 * r, p1 + (d0 + d1) * r * 0.3, p1 + d1 * r])
    return np.array(out) + [cx, 0]


# ----------------------------------------------------------------------------- models
def _dsub(L: float, S: float, pins_top: int, shell_top: float, name: str, seed: int,
          steel=(0.70, 0.71, 0.74), insulator=(0.10, 0.09, 0.08)) -> Sprite:
    p = _Painter(L, S, ppmm=800.0 / L, rng=np.random.default_rng(seed))
    flange = rounded_rect(0, 0, L, S, 0.9)
    p.fill(flange, steel)
    p.texture(0.05, streak=3.0)
    p.shade(relief_mm=0.5, strength=0.25)
    hx = L / 2 - 3.2 * S / 17
    for sx in (-1, 1):   # hex jack screws (brass) with a dark bore
        p.fill(ellipse((sx * hx, 0), (2.3 * S / 17, 2.3 * S / 17), 30, n=6), (0.30, 0.62, 0.80), silhouette=False)
        p.fill(ellipse((sx * hx, 0), (1.1 * S / 17, 1.1 * S / 17)), (0.10, 0.12, 0.14), silhouette=False)
    sh = 0.60 * S
    p.fill(_trapezoid(0, shell_top, shell_top - 3.0, sh, 1.6), tuple(min(1, c * 1.12) for c in steel), silhouette=False)
    p.fill(_trapezoid(0, shell_top - 1.6, shell_top - 4.4, sh - 1.6, 1.2), insulator, silhouette=False)
    pitch = (shell_top - 5.5) / max(pins_top - 1, 1)
    for row, n in ((-1, pins_top), (1, pins_top - 1)):
        for k in range(n):
            x = (k - (n - 1) / 2) * pitch
            p.fill(ellipse((x, row * sh * 0.2), (0.45, 0.45), n=16), (0.25, 0.70, 0.85), silhouette=False)
    p.shade(relief_mm=0.35, strength=0.15)
    return p.sprite(name, 0.008)


def _quadruped(L: float, S: float, name: str, seed: int, coat, dark, ear: float = 1.0, leg: float = 1.0,
               head: float = 1.0, blaze: bool = True) -> Sprite:
    """A side-view quadruped toy lying on the table (horse; with other proportions a donkey)."""
    body = ellipse((5, -2), (24, 11))
    neck = np.array([(-13, -9), (-22, -21), (-30, -18), (-17, 0)])
    hd = ellipse((-30, -14.5), (9.0 * head, 5.5 * head), 40)
    muzzle = ellipse((-34.5, -9.5), (5.0 * head, 4.2 * head), 25)
    ears = [np.array([(-29.5, -18), (-27.2, -19 - 6 * ear), (-25.2, -19 - 6 * ear), (-24.5, -18.5)]),
            np.array([(-25.5, -18.5), (-23.8, -19 - 5.4 * ear), (-22.2, -19 - 5.4 * ear), (-21.5, -17.5)])]
    legs = []
    y_hoof = 6 + 17 * leg
    for x0, lean in ((-14, -1.5), (-7, 1.0), (14, -1.0), (21, 2.0)):
        legs.append(np.array([(x0 - 2.3, 4), (x0 + 2.3, 4), (x0 + lean + 2.0, y_hoof), (x0 + lean - 2.0, y_hoof)]))
    hooves = [np.array([(lg[3][0] - 0.4, lg[3][1] - 0.3), (lg[2][0] + 0.4, lg[2][1] - 0.3),
                        (lg[2][0] + 0.5, y_hoof + 2.5), (lg[3][0] - 0.5, y_hoof + 2.5)]) for lg in legs]
    tail = np.array([(27, -9), (33, -8), (37.5, -1), (38.5, 7), (35.5, 8), (33, 2), (27, -3)])
    tips = [ellipse((-26.2, -19 - 6 * ear), (1.0, 0.8), n=24), ellipse((-23.0, -19 - 5.4 * ear), (0.8, 0.7), n=24),
            ellipse((37.2, 6.6), (1.8, 2.0), n=24)]   # blunt extremes, so the box is what one sees
    sil = [body, neck, hd, muzzle, *ears, *legs, *hooves, tail, *tips]
    f = _fit_box(sil, L, S)
    p = _Painter(L, S, ppmm=800.0 / L, rng=np.random.default_rng(seed))
    for poly in [body, neck, hd, muzzle, *ears, *legs]:
        p.fill(f(poly), coat)
    for poly in hooves:
        p.fill(f(poly), (0.12, 0.12, 0.13))
    p.fill(f(tail), dark)
    for tip, col in zip(tips, (coat, coat, dark)):
        p.fill(f(tip), col)
    p.texture(0.06)
    p.shade(relief_mm=2.5, strength=0.45)
    mane = np.array([(-14, -9.5), (-21, -20.5), (-24, -19.5), (-17, -8)])
    p.fill(f(mane), dark, silhouette=False)
    if blaze:
        p.fill(f(ellipse((-32, -13), (4.5, 1.2), 35)), (0.85, 0.87, 0.88), silhouette=False)
    p.fill(f(ellipse((-28.5, -16.5), (1.0, 1.0), n=16)), (0.03, 0.03, 0.03), silhouette=False)
    p.fill(f(ellipse((-38, -8), (0.8, 0.6), n=12)), (0.05, 0.05, 0.05), silhouette=False)
    # a saddle cloth, so the long axis reads at a glance
    p.fill(f(rounded_rect(6, -6, 14, 9, 2)), (0.12, 0.15, 0.55), silhouette=False)
    p.fill(f(rounded_rect(6, -6, 12, 7, 2)), (0.18, 0.22, 0.68), silhouette=False)
    return p.sprite(name, 0.012)


def _usb(L: float, S: float, name: str, seed: int) -> Sprite:
    """A USB stick: a blue plastic body and a metal plug (never used to train the shipped weights)."""
    p = _Painter(L, S, ppmm=800.0 / L, rng=np.random.default_rng(seed))
    body_w = 0.74 * L
    p.fill(rounded_rect(-L / 2 + body_w / 2, 0, body_w, S, 3.0), (0.65, 0.35, 0.10))
    plug = rounded_rect((body_w - 0.5) / 2, 0, L - body_w + 0.5, 0.75 * S, 0.5)
    p.fill(plug, (0.78, 0.78, 0.80))
    p.texture(0.04)
    p.shade(relief_mm=1.5, strength=0.4)
    for sy in (-1, 1):
        x = L / 2 - (L - body_w) / 2
        p.fill(rounded_rect(x, sy * 0.17 * S, 2.2, 1.8, 0.2), (0.15, 0.15, 0.15), silhouette=False)
    p.fill(ellipse((-L / 2 + 3.2, 0), (1.4, 1.4)), None, silhouette=False, hole=True)
    p.fill(rounded_rect(-L / 2 + body_w * 0.55, 0, body_w * 0.45, S * 0.45, 1.0), (0.85, 0.85, 0.85), silhouette=False)
    return p.sprite(name, 0.008)


def _coin(d: float, name: str, seed: int, bgr) -> Sprite:
    p = _Painter(d, d, ppmm=300.0 / d, rng=np.random.default_rng(seed))
    p.fill(ellipse((0, 0), (d / 2, d / 2), n=96), bgr)
    p.fill(ellipse((0, 0), (d / 2 * 0.82, d / 2 * 0.82), n=96), tuple(c * 0.85 for c in bgr), silhouette=False)
    p.texture(0.05)
    p.shade(relief_mm=0.6, strength=0.3)
    return p.sprite(name, 0.002)


def _washer(d: float, name: str, seed: int) -> Sprite:
    p = _Painter(d, d, ppmm=300.0 / d, rng=np.random.default_rng(seed))
    p.fill(ellipse((0, 0), (d / 2, d / 2), n=96), (0.72, 0.72, 0.72))
    p.fill(ellipse((0, 0), (d / 4.5, d / 4.5), n=64), None, silhouette=False, hole=True)
    p.texture(0.06, streak=1.0)
    p.shade(relief_mm=0.4, strength=0.3)
    return p.sprite(name, 0.002)


def _nut(d: float, name: str, seed: int) -> Sprite:
    p = _Painter(d, d * np.sqrt(3) / 2, ppmm=300.0 / d, rng=np.random.default_rng(seed))
    p.fill(ellipse((0, 0), (d / 2, d / 2), 0, n=6), (0.62, 0.64, 0.66))
    p.fill(ellipse((0, 0), (d / 4, d / 4), n=48), (0.15, 0.15, 0.15), silhouette=False)
    p.texture(0.05)
    p.shade(relief_mm=0.5, strength=0.35)
    return p.sprite(name, 0.004)


def _block(L: float, S: float, name: str, seed: int, bgr) -> Sprite:
    """An eraser-like rounded block: a plain rectangle of about the target's size."""
    p = _Painter(L, S, ppmm=500.0 / L, rng=np.random.default_rng(seed))
    p.fill(rounded_rect(0, 0, L, S, 1.5), bgr)
    p.fill(rounded_rect(-L * 0.15, 0, L * 0.55, S, 0.5), tuple(min(1.0, c * 1.3 + 0.1) for c in bgr), silhouette=False)
    p.texture(0.04)
    p.shade(relief_mm=1.0, strength=0.35)
    return p.sprite(name, 0.01)


def _screw(L: float, name: str, seed: int) -> Sprite:
    p = _Painter(L, L * 0.3, ppmm=500.0 / L, rng=np.random.default_rng(seed))
    hd = L * 0.3
    p.fill(rounded_rect(-L / 2 + hd * 0.25, 0, hd * 0.5, hd, 0.5), (0.6, 0.6, 0.62))
    p.fill(rounded_rect(hd * 0.25, 0, L - hd * 0.5, hd * 0.45, 0.2), (0.55, 0.56, 0.58))
    for k in np.linspace(-L / 2 + hd * 0.7, L / 2 - 1, 12):
        p.line(np.array([(k, -hd * 0.22), (k + 0.6, hd * 0.22)]), (0.35, 0.35, 0.36), 0.25)
    p.texture(0.05)
    p.shade(relief_mm=0.5, strength=0.3)
    return p.sprite(name, 0.004)


def _resistor(L: float, name: str, seed: int) -> Sprite:
    p = _Painter(L, 2.8, ppmm=600.0 / L, rng=np.random.default_rng(seed))
    p.fill(rounded_rect(0, 0, L, 0.6, 0.3), (0.7, 0.7, 0.7))
    p.fill(rounded_rect(0, 0, L * 0.27, 2.8, 1.2), (0.55, 0.75, 0.85))
    for k, c in zip(np.linspace(-0.09, 0.08, 4) * L, ((0.1, 0.3, 0.6), (0, 0, 0), (0.1, 0.5, 0.9), (0.2, 0.7, 0.8))):
        p.fill(rounded_rect(k, 0, 0.5, 2.8, 0.1), c, silhouette=False)
    p.shade(relief_mm=0.4, strength=0.3)
    return p.sprite(name, 0.003)


# name -> (factory, long side mm, short side mm); sizes match the task configs for targets
MODELS: dict[str, Callable[[], Sprite]] = {
    "dsub": lambda: _dsub(41.0, 17.0, 8, 25.0, "dsub", 1),
    "dsub9": lambda: _dsub(31.0, 12.5, 5, 17.0, "dsub9", 2),
    "dsub25": lambda: _dsub(53.0, 17.0, 13, 39.0, "dsub25", 3),
    "horse": lambda: _quadruped(80.0, 50.0, "horse", 4, coat=(0.16, 0.30, 0.55), dark=(0.07, 0.09, 0.16)),
    "donkey": lambda: _quadruped(68.0, 46.0, "donkey", 5, coat=(0.50, 0.52, 0.55), dark=(0.25, 0.25, 0.27),
                                 ear=1.9, leg=0.8, head=1.15, blaze=False),
    "usb": lambda: _usb(45.0, 16.0, "usb", 6),
    "coin": lambda: _coin(23.0, "coin", 7, (0.30, 0.50, 0.72)),
    "coin_silver": lambda: _coin(25.0, "coin_silver", 8, (0.72, 0.73, 0.74)),
    "washer": lambda: _washer(16.0, "washer", 9),
    "nut": lambda: _nut(10.0, "nut", 10),
    "eraser": lambda: _block(38.0, 16.0, "eraser", 11, (0.35, 0.35, 0.85)),
    "eraser_blue": lambda: _block(42.0, 18.0, "eraser_blue", 12, (0.80, 0.45, 0.20)),
    "screw": lambda: _screw(22.0, "screw", 13),
    "resistor": lambda: _resistor(26.0, "resistor", 14),
}

TARGETS = ("dsub", "horse", "usb")
LOOKALIKES = {"dsub": ("dsub25", "dsub9", "eraser"), "horse": ("donkey",), "usb": ("eraser_blue", "dsub25")}
CLUTTER = ("coin", "coin_silver", "washer", "nut", "eraser", "eraser_blue", "screw", "resistor")


@lru_cache(maxsize=None)
def sprite(name: str) -> Sprite:
    """The drawn model ``name`` (cached per process).

    Raises:
        KeyError: unknown model.
    """
    if name not in MODELS:
        raise KeyError(name)
    return MODELS[name]()
