"""An independent synthetic renderer of a user's own object (issue 16): top-down 640x480 views of
a textured table with ONE target object and FIVE distractors, written as a YOLO-OBB folder
(``DIR/images/NAME.png``, ``DIR/labels/NAME.txt``: ``0 x1 y1 x2 y2 x3 y3 x4 y4``, corners
normalised by the image size, in order around the box, the long side first).

It uses numpy and OpenCV only, nothing of ``ravs_joint`` (not its scene renderer, textures or
label writer): the point is data this project's renderer did not make.

Targets (``--object``): ``usb`` (a USB stick, 45 x 16 mm: a plastic body and a metal plug with
two holes), ``L`` (an L bracket, 50 x 30 mm box) and ``T`` (a T part, 54 x 42 mm box). The
label is the object's box in its own frame (the minimal box aligned with its long axis; for L
and T the bounding box of the shape in its frame), long side first.

Tables: wood grain, noise/granite, fabric weave, gradients, tiles / cutting-mat grid lines,
printed-paper clutter; random colour, illumination gradient and vignetting. Objects get a random
scale (target long side 60-220 px), rotation and position (the target fully inside), edge
shading, a soft shadow; the image colour jitter, blur, sensor noise and sometimes JPEG artefacts.
Distractors (look-alike boxes of the target's size and colour, USB-like sticks of other colours
and aspects, coins, nuts, cables, pens, rectangles of the target's colour, the other shapes) may
touch the target but never cover more than 10 % of it. Every image is a function of
(object, seed, index) only.

    python benchmarks/own_object_data.py --object usb --n 200 --seed 1 --out data/own_usb
    python benchmarks/own_object_data.py --object L --n 12 --seed 1 --out /tmp/L --sheet /tmp/L.png
"""

from __future__ import annotations

import argparse
import math
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

W, H = 640, 480
N_DISTRACTORS = 5
MAX_COVER = 0.10            # a distractor covers at most this share of the target's mask
OBJECTS = ("usb", "L", "T")
SUB = 4                      # fillPoly sub-pixel bits
SS = 4                       # supersampling of the masks (anti-aliasing: the mean of SS x SS samples)

# the target's colour (BGR, 0-1) per object, jittered per image
TARGET_COLOUR = {"usb": (0.72, 0.36, 0.10), "L": (0.16, 0.34, 0.84), "T": (0.12, 0.70, 0.88)}


# ---------------------------------------------------------------------------------------------
# shapes: parts in the object's own frame (mm, x along the long axis)

@dataclass
class Part:
    kind: str                       # "poly" (filled), "stroke" (polyline of width mm), "cut" (hole)
    pts: np.ndarray                 # (N, 2) mm
    colour: tuple = (0.5, 0.5, 0.5)
    material: str = "plastic"       # plastic | metal | paint | dark
    width: float = 0.0              # stroke width (mm)


@dataclass
class Shape:
    name: str
    parts: list[Part]
    box: tuple = (0.0, 0.0, 0.0, 0.0)     # x0, y0, x1, y1 (mm): the label box in the object frame
    height: float = 3.0                   # mm above the table (the shadow's offset)
    meta: dict = field(default_factory=dict)


def rect(x0, y0, x1, y1) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], float)


def rrect(x0, y0, x1, y1, r, n=6) -> np.ndarray:
    """A rounded rectangle (corner radius r mm)."""
    r = max(0.0, min(r, 0.5 * (x1 - x0), 0.5 * (y1 - y0)))
    if r < 1e-6:
        return rect(x0, y0, x1, y1)
    pts = []
    for (cx, cy, a0) in ((x1 - r, y0 + r, -90), (x1 - r, y1 - r, 0), (x0 + r, y1 - r, 90), (x0 + r, y0 + r, 180)):
        for k in range(n + 1):
            a = math.radians(a0 + 90.0 * k / n)
            pts.append((cx + r * math.cos(a), cy + r * math.sin(a)))
    return np.array(pts, float)


def circle(cx, cy, r, n=40) -> np.ndarray:
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.stack([cx + r * np.cos(a), cy + r * np.sin(a)], 1)


def polygon_n(cx, cy, r, n, phase=0.0) -> np.ndarray:
    a = phase + np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.stack([cx + r * np.cos(a), cy + r * np.sin(a)], 1)


def usb_shape(colour, length=45.0, width=16.0, plug_len=12.0, plug_w=12.0, cap=False, name="usb") -> Shape:
    """A USB stick: rounded plastic body, metal plug with two square holes, a keyring hole."""
    x0, x1 = -0.5 * length, 0.5 * length
    xb = x1 - plug_len
    hw, pw = 0.5 * width, 0.5 * plug_w
    dark = tuple(0.7 * c for c in colour)
    light = tuple(min(1.0, 0.25 + 0.8 * c) for c in colour)
    parts = [
        Part("poly", rrect(x0, -hw, xb + 0.8, hw, min(2.5, 0.2 * width)), colour, "plastic"),
        Part("poly", rrect(x0 + 0.18 * length, -0.62 * hw, xb - 0.12 * length, 0.62 * hw, 1.0), dark, "plastic"),
        Part("poly", rect(x0 + 0.22 * length, -0.08 * hw, x0 + 0.22 * length + 0.15 * length, 0.08 * hw), light, "paint"),
        Part("poly", rect(xb, -pw, x1, pw), (0.78, 0.78, 0.80), "metal"),
        Part("poly", rect(xb, -pw, xb + 0.9, pw), (0.35, 0.35, 0.37), "dark"),
        Part("poly", rect(x1 - 0.55 * plug_len, -0.55 * pw, x1 - 0.55 * plug_len + 0.22 * plug_len, -0.15 * pw),
             (0.10, 0.10, 0.11), "dark"),
        Part("poly", rect(x1 - 0.55 * plug_len, 0.15 * pw, x1 - 0.55 * plug_len + 0.22 * plug_len, 0.55 * pw),
             (0.10, 0.10, 0.11), "dark"),
        Part("cut", circle(x0 + 0.09 * length, 0.0, 0.12 * width, 24)),
    ]
    if cap:          # a cap put on the back end (it stays inside the box)
        parts.insert(1, Part("poly", rrect(x0, -hw, x0 + 0.18 * length, hw, min(2.5, 0.2 * width)), light, "plastic"))
    return Shape(name, parts, (x0, -hw, x1, hw), height=0.45 * width)


def l_shape(colour, a=50.0, b=30.0, t=12.0, name="L") -> Shape:
    """An L bracket: a long arm of a x t along x (top), a short arm down the left, two screw holes."""
    x0, y0, x1, y1 = -0.5 * a, -0.5 * b, 0.5 * a, 0.5 * b
    poly = np.array([[x0, y0], [x1, y0], [x1, y0 + t], [x0 + t, y0 + t], [x0 + t, y1], [x0, y1]], float)
    parts = [Part("poly", poly, colour, "paint"),
             Part("poly", np.array([[x0 + t, y0 + t], [x0 + t + 1.2, y0 + t], [x0 + t + 1.2, y1], [x0 + t, y1]]),
                  tuple(0.75 * c for c in colour), "paint"),
             Part("cut", circle(x1 - 0.22 * a, y0 + 0.5 * t, 0.2 * t, 28)),
             Part("cut", circle(x0 + 0.5 * t, y1 - 0.3 * b, 0.2 * t, 28))]
    return Shape(name, parts, (x0, y0, x1, y1), height=3.0)


def t_shape(colour, a=54.0, b=42.0, t=12.0, s=14.0, name="T") -> Shape:
    """A T part: a bar of a x t along x (top), a stem of width s down the middle, a hole in the stem."""
    x0, y0, x1, y1 = -0.5 * a, -0.5 * b, 0.5 * a, 0.5 * b
    hs = 0.5 * s
    poly = np.array([[x0, y0], [x1, y0], [x1, y0 + t], [hs, y0 + t], [hs, y1], [-hs, y1], [-hs, y0 + t],
                     [x0, y0 + t]], float)
    parts = [Part("poly", poly, colour, "plastic"),
             Part("poly", rect(x0 + 2, y0 + 0.42 * t, x1 - 2, y0 + 0.58 * t), tuple(0.8 * c for c in colour), "plastic"),
             Part("cut", circle(0.0, y1 - 0.35 * s, 0.22 * s, 28))]
    return Shape(name, parts, (x0, y0, x1, y1), height=4.0)


def target_shape(obj: str, colour) -> Shape:
    return {"usb": usb_shape, "L": l_shape, "T": t_shape}[obj](colour)


PALETTE = [(0.10, 0.10, 0.75), (0.12, 0.12, 0.12), (0.90, 0.90, 0.88), (0.20, 0.60, 0.15), (0.55, 0.15, 0.45),
           (0.70, 0.70, 0.72), (0.10, 0.45, 0.85), (0.15, 0.80, 0.85), (0.45, 0.30, 0.20), (0.80, 0.55, 0.35),
           (0.30, 0.20, 0.60), (0.60, 0.60, 0.20)]


def jitter_colour(rng, c, hue=6.0, sat=0.12, val=0.12) -> tuple:
    """``c`` (BGR 0-1) with its hue moved by up to ``hue`` deg and saturation/value scaled."""
    px = np.uint8([[np.clip(np.array(c) * 255, 0, 255)]])
    hsv = cv2.cvtColor(px, cv2.COLOR_BGR2HSV).astype(float)[0, 0]
    hsv[0] = (hsv[0] + rng.uniform(-hue, hue) / 2.0) % 180
    hsv[1] = np.clip(hsv[1] * rng.uniform(1 - sat, 1 + sat), 0, 255)
    hsv[2] = np.clip(hsv[2] * rng.uniform(1 - val, 1 + val), 0, 255)
    out = cv2.cvtColor(np.uint8([[hsv]]), cv2.COLOR_HSV2BGR)[0, 0] / 255.0
    return tuple(float(v) for v in out)


def hue_of(c) -> tuple[float, float]:
    hsv = cv2.cvtColor(np.uint8([[np.clip(np.array(c) * 255, 0, 255)]]), cv2.COLOR_BGR2HSV)[0, 0]
    return float(hsv[0]) * 2.0, float(hsv[1]) / 255.0


def other_colour(rng, target) -> tuple:
    """A palette colour clearly not the target's (hue ≥ 40 deg away, or grey)."""
    th, ts = hue_of(target)
    for _ in range(20):
        c = PALETTE[rng.integers(len(PALETTE))]
        h, s = hue_of(c)
        d = abs((h - th + 180) % 360 - 180)
        if s < 0.25 or d > 40:
            return jitter_colour(rng, c, 10, 0.2, 0.2)
    return jitter_colour(rng, (0.12, 0.12, 0.12))


def distractor(rng, kind: str, obj: str, tcol, tbox_mm) -> Shape:
    """One distractor of ``kind`` for target ``obj`` (colour ``tcol``, box length x width mm)."""
    tl, tw = tbox_mm
    if kind == "lookalike_box":          # a box of the target's size and colour
        l, w = tl * rng.uniform(0.8, 1.25), tw * rng.uniform(0.8, 1.3)
        c = jitter_colour(rng, tcol, 14, 0.25, 0.25)
        parts = [Part("poly", rrect(-l / 2, -w / 2, l / 2, w / 2, rng.uniform(0, 0.2) * w), c, "plastic")]
        if rng.random() < 0.5:
            parts.append(Part("poly", rect(-0.3 * l, -0.15 * w, 0.2 * l, 0.15 * w), (0.9, 0.9, 0.9), "paint"))
        return Shape(kind, parts, height=0.3 * w)
    if kind == "usb_other":              # another USB-like stick, other colour and/or aspect
        length = rng.uniform(34, 60)
        width = rng.uniform(11, 21)
        if obj == "usb" and abs(length / width - 45 / 16) < 0.4 and rng.random() < 0.8:
            length *= 1.3
        c = other_colour(rng, tcol) if obj == "usb" else PALETTE[rng.integers(len(PALETTE))]
        return usb_shape(c, length, width, plug_len=rng.uniform(10, 13), plug_w=min(12.0, width * 0.8),
                         cap=rng.random() < 0.3, name=kind)
    if kind == "coin":
        r = rng.uniform(8, 13.5)
        c = [(0.55, 0.62, 0.72), (0.30, 0.45, 0.72), (0.70, 0.72, 0.74), (0.25, 0.60, 0.80)][rng.integers(4)]
        return Shape(kind, [Part("poly", circle(0, 0, r, 48), c, "metal"),
                            Part("poly", circle(0, 0, 0.82 * r, 48), tuple(0.85 * v for v in c), "metal"),
                            Part("poly", rect(-0.3 * r, -0.25 * r, 0.3 * r, 0.25 * r), tuple(0.75 * v for v in c), "metal")],
                     height=1.5)
    if kind == "nut":
        r = rng.uniform(5, 11)
        c = (0.62, 0.63, 0.66) if rng.random() < 0.7 else (0.35, 0.55, 0.70)
        return Shape(kind, [Part("poly", polygon_n(0, 0, r, 6), c, "metal"),
                            Part("poly", circle(0, 0, 0.78 * r, 36), tuple(0.85 * v for v in c), "metal"),
                            Part("cut", circle(0, 0, 0.5 * r, 32))], height=0.8 * r)
    if kind == "cable":
        n = 5
        length = rng.uniform(80, 220)
        xs = np.linspace(-length / 2, length / 2, n)
        ys = np.cumsum(rng.normal(0, length * 0.12, n))
        ys -= ys.mean()
        t = np.linspace(0, 1, 40)
        pts = np.stack([np.interp(t, np.linspace(0, 1, n), xs), np.interp(t, np.linspace(0, 1, n), ys)], 1)
        pts = cv2.GaussianBlur(pts.reshape(-1, 1, 2), (1, 9), 0).reshape(-1, 2) if len(pts) > 9 else pts
        c = [(0.08, 0.08, 0.08), (0.88, 0.88, 0.86), (0.50, 0.50, 0.50), (0.10, 0.10, 0.70), (0.60, 0.30, 0.05)][rng.integers(5)]
        return Shape(kind, [Part("stroke", pts, c, "plastic", rng.uniform(3, 6))], height=2.0)
    if kind == "pen":
        l, w = rng.uniform(115, 145), rng.uniform(8, 11)
        c = PALETTE[rng.integers(len(PALETTE))]
        cc = PALETTE[rng.integers(len(PALETTE))]
        return Shape(kind, [Part("poly", rrect(-l / 2, -w / 2, l / 2 - 12, w / 2, 1.5), c, "plastic"),
                            Part("poly", np.array([[l / 2 - 12, -w / 2], [l / 2, -0.6], [l / 2, 0.6], [l / 2 - 12, w / 2]]),
                                 (0.80, 0.80, 0.82), "metal"),
                            Part("poly", rrect(-l / 2, -w / 2, -l / 2 + 0.35 * l, w / 2, 1.5), cc, "plastic"),
                            Part("poly", rect(-l / 2 + 5, -0.18 * w, -l / 2 + 0.3 * l, 0.18 * w), (0.75, 0.75, 0.78), "metal")],
                     height=0.5 * w)
    if kind == "rect_colour":            # a rectangle of the target's colour, another aspect
        l = tl * rng.uniform(0.5, 1.8)
        w = l / rng.uniform(1.0, 5.0)
        return Shape(kind, [Part("poly", rect(-l / 2, -w / 2, l / 2, w / 2), jitter_colour(rng, tcol, 8, 0.15, 0.2), "paint")],
                     height=1.0)
    if kind in ("usb", "L", "T"):        # the other shapes (or the same shape in another colour)
        c = other_colour(rng, tcol) if kind == obj else (jitter_colour(rng, tcol, 10) if rng.random() < 0.5
                                                         else PALETTE[rng.integers(len(PALETTE))])
        if kind == "usb":
            return usb_shape(c, name=kind)
        if kind == "L":
            return l_shape(c, rng.uniform(40, 60), rng.uniform(25, 40), rng.uniform(9, 14), name=kind)
        return t_shape(c, rng.uniform(45, 60), rng.uniform(35, 50), rng.uniform(9, 14), rng.uniform(10, 16), name=kind)
    raise ValueError(kind)


DISTRACTOR_KINDS = ("lookalike_box", "usb_other", "coin", "nut", "cable", "pen", "rect_colour", "usb", "L", "T")


def pick_distractors(rng, obj: str) -> list[str]:
    """Five kinds: two look-alikes at least, then any."""
    look = ["lookalike_box", "rect_colour", "usb_other" if obj == "usb" else obj]
    others = [k for k in DISTRACTOR_KINDS if k != obj or obj != "usb"]
    kinds = [look[rng.integers(len(look))], look[rng.integers(len(look))]]
    while len(kinds) < N_DISTRACTORS:
        kinds.append(others[rng.integers(len(others))])
    return [kinds[i] for i in rng.permutation(len(kinds))]


# ---------------------------------------------------------------------------------------------
# tables

def value_noise(rng, h, w, cells) -> np.ndarray:
    """Smooth noise in [0, 1] with about ``cells`` cells across the larger side."""
    cy = max(2, int(round(cells * h / max(h, w)))) + 3
    cx = max(2, int(round(cells * w / max(h, w)))) + 3
    g = rng.random((cy, cx)).astype(np.float32)
    big = cv2.resize(g, (int(w * cx / (cx - 3)) + 2, int(h * cy / (cy - 3)) + 2), interpolation=cv2.INTER_CUBIC)
    oy, ox = (big.shape[0] - h) // 2, (big.shape[1] - w) // 2
    return big[oy:oy + h, ox:ox + w]


def fbm(rng, h, w, base=4, octaves=5) -> np.ndarray:
    out = np.zeros((h, w), np.float32)
    amp, tot = 1.0, 0.0
    for k in range(octaves):
        out += amp * value_noise(rng, h, w, base * 2 ** k)
        tot += amp
        amp *= 0.5
    return out / tot


def colourize(t, c0, c1) -> np.ndarray:
    c0, c1 = np.array(c0, np.float32), np.array(c1, np.float32)
    return c0 + t[..., None] * (c1 - c0)


def rand_colour(rng, lo=0.15, hi=0.9) -> np.ndarray:
    return rng.uniform(lo, hi, 3).astype(np.float32)


def rotate_crop(img, rng) -> np.ndarray:
    """A random rotation of a square texture, cropped to W x H."""
    s = img.shape[0]
    m = cv2.getRotationMatrix2D((s / 2, s / 2), rng.uniform(0, 180), 1.0)
    r = cv2.warpAffine(img, m, (s, s), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT)
    oy, ox = (s - H) // 2, (s - W) // 2
    return r[oy:oy + H, ox:ox + W]


S = 820   # square texture side (covers the image at any rotation)


def table_wood(rng):
    y, x = np.mgrid[0:S, 0:S].astype(np.float32)
    warp = fbm(rng, S, S, 3, 4) * rng.uniform(40, 120)
    period = rng.uniform(10, 40)
    rings = 0.5 + 0.5 * np.sin(2 * np.pi * (y + warp + 0.02 * x * rng.uniform(-1, 1)) / period)
    rings = rings ** rng.uniform(1.5, 4)
    streak = cv2.resize(rng.random((S, max(4, S // 60))).astype(np.float32), (S, S), interpolation=cv2.INTER_LINEAR)
    t = np.clip(0.65 * rings + 0.35 * streak, 0, 1)
    base = np.array([[0.35, 0.55, 0.75], [0.20, 0.33, 0.50], [0.45, 0.62, 0.78], [0.12, 0.20, 0.30],
                     [0.55, 0.65, 0.72]][rng.integers(5)], np.float32) * rng.uniform(0.8, 1.15, 3)
    img = colourize(t, base, base * rng.uniform(0.55, 0.8))
    if rng.random() < 0.5:       # planks
        pw = rng.uniform(90, 220)
        seam = (np.abs(((x + rng.uniform(0, pw)) % pw)) < 2.0).astype(np.float32)
        img *= (1 - 0.5 * cv2.GaussianBlur(seam, (5, 5), 0))[..., None]
    return rotate_crop(img, rng)


def table_noise(rng):
    t = fbm(rng, H, W, rng.uniform(2, 8), 6)
    t = (t - t.min()) / (np.ptp(t) + 1e-6)
    img = colourize(t, rand_colour(rng), rand_colour(rng))
    if rng.random() < 0.6:     # speckles (granite, laminate)
        sp = (rng.random((H, W)) < rng.uniform(0.01, 0.08)).astype(np.float32)
        sp = cv2.GaussianBlur(sp, (3, 3), 0)
        img = img * (1 - sp[..., None]) + sp[..., None] * rand_colour(rng, 0.0, 1.0)
    return img


def table_fabric(rng):
    y, x = np.mgrid[0:S, 0:S].astype(np.float32)
    p = rng.uniform(3, 9)
    u, v = x / p, y / p
    over = ((np.floor(u) + np.floor(v)) % 2 == 0) if rng.random() < 0.6 else ((np.floor(u) + np.floor(v)) % 4 < 2)
    wx = 0.5 + 0.5 * np.cos(2 * np.pi * (v % 1 - 0.5))   # weft thread profile
    wy = 0.5 + 0.5 * np.cos(2 * np.pi * (u % 1 - 0.5))
    t = np.where(over, wx, wy).astype(np.float32)
    t = 0.6 + 0.4 * t
    c0, c1 = rand_colour(rng), rand_colour(rng)
    cmix = colourize(fbm(rng, S, S, 3, 3), c0, c0 * 0.6 + c1 * 0.4)
    img = cmix * t[..., None] * (0.85 + 0.3 * fbm(rng, S, S, 40, 2))[..., None]
    return rotate_crop(img.astype(np.float32), rng)


def table_gradient(rng):
    y, x = np.mgrid[0:H, 0:W].astype(np.float32)
    a = rng.uniform(0, 2 * np.pi)
    t = (x * np.cos(a) + y * np.sin(a))
    t = (t - t.min()) / (np.ptp(t) + 1e-6)
    if rng.random() < 0.4:
        cx, cy = rng.uniform(0, W), rng.uniform(0, H)
        t = np.clip(np.hypot(x - cx, y - cy) / rng.uniform(300, 700), 0, 1)
    img = colourize(t, rand_colour(rng), rand_colour(rng))
    return img * (0.93 + 0.14 * fbm(rng, H, W, 20, 3))[..., None]


def table_tiles(rng):
    y, x = np.mgrid[0:S, 0:S].astype(np.float32)
    if rng.random() < 0.5:     # tiles with grout
        ts = rng.uniform(40, 160)
        gw = rng.uniform(1.5, 5)
        ix, iy = np.floor(x / ts), np.floor(y / ts)
        grout = ((x % ts) < gw) | ((y % ts) < gw)
        base = rand_colour(rng, 0.3, 0.95)
        hsh = ((ix * 73856093 + iy * 19349663) % 1000 / 1000.0).astype(np.float32)
        tile = base * (0.9 + 0.2 * hsh)[..., None]
        gc = base * rng.uniform(0.4, 0.7) if rng.random() < 0.6 else np.float32([0.85, 0.85, 0.85])
        img = np.where(grout[..., None], gc, tile) * (0.92 + 0.16 * fbm(rng, S, S, 30, 2))[..., None]
    else:                      # a cutting mat: thin lines, every fifth thicker
        gs = rng.uniform(12, 40)
        base = np.float32([[0.25, 0.45, 0.20], [0.30, 0.30, 0.30], [0.55, 0.30, 0.15], [0.20, 0.20, 0.55]][rng.integers(4)])
        base = base * rng.uniform(0.8, 1.2, 3).astype(np.float32)
        line = base * 0.3 + 0.6
        thin = ((x % gs) < 1.2) | ((y % gs) < 1.2)
        thick = ((x % (5 * gs)) < 2.5) | ((y % (5 * gs)) < 2.5)
        img = np.where((thin | thick)[..., None], line, base) * (0.95 + 0.1 * fbm(rng, S, S, 20, 2))[..., None]
    img = cv2.GaussianBlur(img.astype(np.float32), (3, 3), 0.7)
    return rotate_crop(img, rng)


CHARS = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789    "


def table_paper(rng):
    kinds = [table_wood, table_noise, table_gradient, table_fabric]
    img = kinds[rng.integers(len(kinds))](rng).copy()
    for _ in range(rng.integers(2, 7)):
        sw, sh = rng.uniform(160, 380), rng.uniform(200, 420)
        paper = np.clip(rng.uniform(0.82, 0.98) * rng.uniform(0.95, 1.05, 3), 0, 1) * 255
        sheet = np.empty((int(sh), int(sw), 3), np.uint8)
        sheet[:] = paper.astype(np.uint8)
        yy = rng.uniform(12, 25)
        while yy < sh - 10:
            if rng.random() < 0.1:
                x0 = rng.uniform(10, sw / 2)
                cv2.rectangle(sheet, (int(x0), int(yy)), (int(x0 + rng.uniform(20, sw / 2)), int(yy + rng.uniform(15, 60))),
                              tuple(255 * float(v) for v in rand_colour(rng, 0.05, 0.8)), -1 if rng.random() < 0.5 else 1,
                              cv2.LINE_AA)
                yy += 60
                continue
            txt = "".join(CHARS[rng.integers(len(CHARS))] for _ in range(int(sw / 7)))
            ink = tuple(255 * float(v) for v in (rand_colour(rng, 0.0, 0.3) if rng.random() < 0.85 else rand_colour(rng, 0.1, 0.8)))
            cv2.putText(sheet, txt, (8, int(yy)), cv2.FONT_HERSHEY_SIMPLEX, rng.uniform(0.25, 0.45), ink, 1, cv2.LINE_AA)
            yy += rng.uniform(9, 18)
        sheet = sheet.astype(np.float32) / 255.0
        m = np.ones(sheet.shape[:2], np.float32)
        c = np.array([rng.uniform(-50, W + 50), rng.uniform(-50, H + 50)])
        rot = cv2.getRotationMatrix2D((sw / 2, sh / 2), rng.uniform(0, 360), 1.0)
        rot[:, 2] += c - np.array([sw / 2, sh / 2])
        ws = cv2.warpAffine(sheet, rot, (W, H), flags=cv2.INTER_LINEAR)
        wm = cv2.warpAffine(m, rot, (W, H), flags=cv2.INTER_LINEAR)
        shadow = cv2.GaussianBlur(np.roll(wm, (3, 3), (0, 1)), (0, 0), 3)
        img = img * (1 - 0.25 * shadow)[..., None]
        img = img * (1 - wm[..., None]) + ws * wm[..., None]
    return img


TABLES = {"wood": table_wood, "noise": table_noise, "fabric": table_fabric, "gradient": table_gradient,
          "tiles": table_tiles, "paper": table_paper}


# ---------------------------------------------------------------------------------------------
# drawing

@dataclass
class Pose:
    cx: float
    cy: float
    theta: float     # rad, object x axis from image +x toward +y
    s: float         # px per mm

    def apply(self, pts: np.ndarray) -> np.ndarray:
        c, sn = math.cos(self.theta), math.sin(self.theta)
        p = np.asarray(pts, float) * self.s
        return np.stack([self.cx + c * p[:, 0] - sn * p[:, 1], self.cy + sn * p[:, 0] + c * p[:, 1]], 1)


def shape_extent(shape: Shape, pose: Pose) -> tuple[int, int, int, int]:
    pts = np.concatenate([pose.apply(p.pts) for p in shape.parts])
    pad = 4 + max([p.width for p in shape.parts] + [0]) * pose.s
    x0, y0 = np.floor(pts.min(0) - pad).astype(int)
    x1, y1 = np.ceil(pts.max(0) + pad).astype(int)
    return x0, y0, x1, y1


def part_mask(part: Part, pose: Pose, roi, size) -> np.ndarray:
    """The anti-aliased mask (float32 0-1) of one part in the ROI."""
    m = np.zeros((size[0] * SS, size[1] * SS), np.uint8)
    p = pose.apply(part.pts) - np.array([roi[0], roi[1]])
    p = (p + 0.5) * SS - 0.5                       # pixel centres at integers, at SS x the resolution
    ip = np.round(p * (1 << SUB)).astype(np.int32).reshape(-1, 1, 2)
    if part.kind == "stroke":
        wpx = max(1, int(round(part.width * pose.s * SS)))
        cv2.polylines(m, [ip], False, 255, wpx, cv2.LINE_8, SUB)
    else:
        cv2.fillPoly(m, [ip], 255, cv2.LINE_8, SUB)
    return cv2.resize(m, (size[1], size[0]), interpolation=cv2.INTER_AREA).astype(np.float32) / 255.0


def object_mask(shape: Shape, pose: Pose) -> np.ndarray:
    """The object's full-frame mask (float32 0-1)."""
    full = np.zeros((H, W), np.float32)
    x0, y0, x1, y1 = shape_extent(shape, pose)
    cx0, cy0, cx1, cy1 = max(0, x0), max(0, y0), min(W, x1), min(H, y1)
    if cx1 <= cx0 or cy1 <= cy0:
        return full
    roi = (cx0, cy0)
    size = (cy1 - cy0, cx1 - cx0)
    m = np.zeros(size, np.float32)
    for part in shape.parts:
        pm = part_mask(part, pose, roi, size)
        m = m * (1 - pm) if part.kind == "cut" else np.maximum(m, pm)
    full[cy0:cy1, cx0:cx1] = m
    return full


def draw_object(img: np.ndarray, shape: Shape, pose: Pose, light: dict, rng) -> np.ndarray:
    """Composite ``shape`` at ``pose`` onto ``img`` (in place) with its shadow; its full-frame mask."""
    full = np.zeros((H, W), np.float32)
    off = -np.array(light["dir"]) * shape.height * pose.s * light["shadow_len"]
    x0, y0, x1, y1 = shape_extent(shape, pose)
    sig = 1.0 + 0.5 * np.hypot(*off) + light["shadow_soft"]
    pad = int(3 * sig + np.hypot(*off)) + 2
    cx0, cy0, cx1, cy1 = max(0, x0 - pad), max(0, y0 - pad), min(W, x1 + pad), min(H, y1 + pad)
    if cx1 <= cx0 or cy1 <= cy0:
        return full
    roi = (cx0, cy0)
    size = (cy1 - cy0, cx1 - cx0)
    yy, xx = np.mgrid[0:size[0], 0:size[1]].astype(np.float32)
    xx += cx0
    yy += cy0
    lx, ly = light["dir"]
    mask = np.zeros(size, np.float32)
    col = np.zeros(size + (3,), np.float32)
    ca, sa = math.cos(pose.theta), math.sin(pose.theta)
    scale = max(8.0, float(np.ptp(np.concatenate([pose.apply(p.pts) for p in shape.parts]), 0).max()))
    for part in shape.parts:
        pm = part_mask(part, pose, roi, size)
        if part.kind == "cut":
            mask *= 1 - pm
            continue
        c = np.array(part.colour, np.float32)
        if part.material == "metal":
            n = rng.random(size).astype(np.float32)
            k = np.zeros((1, 15), np.float32)
            k[:] = 1 / 15.0
            m = cv2.getRotationMatrix2D((7, 0), -math.degrees(pose.theta), 1.0)
            kern = cv2.warpAffine(np.pad(k, ((7, 7), (0, 0))), m, (15, 15))
            kern /= kern.sum() + 1e-6
            brushed = cv2.filter2D(n, -1, kern)
            proj = ((xx - pose.cx) * ca + (yy - pose.cy) * sa) / scale
            band = np.exp(-((proj - light["spec_pos"]) / 0.18) ** 2)
            tex = (0.85 + 0.3 * (brushed - 0.5))[..., None] * c + 0.35 * band[..., None]
        elif part.material == "plastic":
            n = cv2.GaussianBlur(rng.random(size).astype(np.float32), (0, 0), 1.2)
            tex = c * (0.96 + 0.08 * (n - 0.5) * 4)[..., None]
        else:
            tex = np.broadcast_to(c, size + (3,))
        col = col * (1 - pm[..., None]) + tex * pm[..., None]
        mask = np.maximum(mask, pm)
    # shading: a light gradient across the object and lit / shaded edges (a bevel)
    grad = 1.0 + light["grad"] * (((xx - pose.cx) * lx + (yy - pose.cy) * ly) / scale)
    g = cv2.GaussianBlur(mask, (0, 0), max(0.7, 0.5 * pose.s))
    gx = cv2.Sobel(g, cv2.CV_32F, 1, 0, ksize=3) / 8.0
    gy = cv2.Sobel(g, cv2.CV_32F, 0, 1, ksize=3) / 8.0
    emb = -(gx * lx + gy * ly) * light["bevel"] * max(1.0, 0.5 * pose.s)
    col = np.clip(col * grad[..., None] + emb[..., None], 0, 1.2)
    # the soft shadow on what is below, then the object
    M = np.float32([[1, 0, off[0]], [0, 1, off[1]]])
    sh = cv2.warpAffine(mask, M, (size[1], size[0]))
    sh = cv2.GaussianBlur(sh, (0, 0), sig)
    patch = img[cy0:cy1, cx0:cx1]
    patch *= (1 - light["shadow"] * sh)[..., None]
    patch[:] = patch * (1 - mask[..., None]) + col * mask[..., None]
    full[cy0:cy1, cx0:cx1] = mask
    return full


# ---------------------------------------------------------------------------------------------
# one image

def image_rng(obj: str, seed: int, index: int) -> np.random.Generator:
    return np.random.default_rng([zlib.crc32(obj.encode()), int(seed), int(index)])


def table_contrast_ok(table: np.ndarray, colour) -> bool:
    lab_t = cv2.cvtColor(np.clip(table[::8, ::8], 0, 1).astype(np.float32), cv2.COLOR_BGR2LAB).reshape(-1, 3).mean(0)
    lab_c = cv2.cvtColor(np.float32([[colour]]), cv2.COLOR_BGR2LAB)[0, 0]
    return float(np.linalg.norm(lab_t - lab_c)) > 22.0


def render(obj: str, seed: int, index: int) -> tuple[np.ndarray, np.ndarray, dict]:
    """Image ``index`` of (``obj``, ``seed``): BGR uint8 (H, W, 3), the label corners (4, 2) px in
    order around the box (long side first), and an info dict (``target_mask``: the target's own
    unoccluded mask, ``visible``: its share not covered, ``table``, ``distractors``, ...)."""
    if obj not in OBJECTS:
        raise ValueError(f"--object {obj}: one of {', '.join(OBJECTS)}")
    rng = image_rng(obj, seed, index)
    tcol = jitter_colour(rng, TARGET_COLOUR[obj], 6, 0.12, 0.15)
    target = target_shape(obj, tcol)
    bx0, by0, bx1, by1 = target.box
    tl, tw = bx1 - bx0, by1 - by0
    tname = list(TABLES)[rng.integers(len(TABLES))]
    for _ in range(6):
        table = TABLES[tname](rng).astype(np.float32)
        if table_contrast_ok(table, tcol):
            break
        tname = list(TABLES)[rng.integers(len(TABLES))]
    img = np.ascontiguousarray(np.clip(table, 0, 1))
    # the target: long side 60-220 px, fully inside
    long_px = rng.uniform(60, 220)
    s = long_px / tl
    theta = rng.uniform(-np.pi, np.pi)
    corners_mm = rect(bx0, by0, bx1, by1)
    for _ in range(100):
        pose = Pose(rng.uniform(0, W), rng.uniform(0, H), theta, s)
        cpx = pose.apply(corners_mm)
        if cpx[:, 0].min() >= 4 and cpx[:, 0].max() <= W - 5 and cpx[:, 1].min() >= 4 and cpx[:, 1].max() <= H - 5:
            break
    else:
        pose = Pose(W / 2, H / 2, theta, s)
        cpx = pose.apply(corners_mm)
    tmask = object_mask(target, pose)
    tarea = float(tmask.sum())
    # distractors: positions where each covers at most MAX_COVER of the target
    placed = []
    occupied = tmask.copy()
    for kind in pick_distractors(rng, obj):
        sh = distractor(rng, kind, obj, tcol, (tl, tw))
        best = None
        ref_area = max(1.0, float(object_mask(sh, Pose(W / 2, H / 2, 0, s)).sum()))
        for attempt in range(40):
            dp = Pose(rng.uniform(-0.05 * W, 1.05 * W), rng.uniform(-0.05 * H, 1.05 * H), rng.uniform(-np.pi, np.pi), s)
            dm = object_mask(sh, dp)
            area = float(dm.sum()) + 1e-6
            cover = float((dm * tmask).sum()) / tarea
            crowd = float((dm * np.clip(occupied - tmask, 0, 1)).sum()) / area
            if cover <= MAX_COVER and area > 0.3 * ref_area:      # at least 30 % of it in view
                score = cover + crowd
                if best is None or score < best[0]:
                    best = (score, dp, dm)
                if crowd < 0.05:
                    break
        if best is None:
            continue
        placed.append((sh, best[1], rng.random() < 0.5))
        occupied = np.maximum(occupied, best[2])
    # lighting
    a = rng.uniform(0, 2 * np.pi)
    light = {"dir": (math.cos(a), math.sin(a)), "shadow": rng.uniform(0.2, 0.55), "shadow_len": rng.uniform(0.3, 1.2),
             "shadow_soft": rng.uniform(0.5, 4.0), "grad": rng.uniform(0.0, 0.25), "bevel": rng.uniform(0.6, 2.0),
             "spec_pos": rng.uniform(-0.4, 0.4)}
    above = []
    for sh, dp, on_top in placed:
        if on_top:
            above.append((sh, dp))
        else:
            draw_object(img, sh, dp, light, rng)
    draw_object(img, target, pose, light, rng)
    cover_mask = np.zeros((H, W), np.float32)
    for sh, dp in above:
        cover_mask = np.maximum(cover_mask, draw_object(img, sh, dp, light, rng))
    visible = 1.0 - float((cover_mask * tmask).sum()) / tarea
    # the light over the table, the camera
    yy, xx = np.mgrid[0:H, 0:W].astype(np.float32)
    b = rng.uniform(0, 2 * np.pi)
    illum = 1.0 + rng.uniform(0, 0.35) * (((xx - W / 2) * math.cos(b) + (yy - H / 2) * math.sin(b)) / W)
    r2 = ((xx - W / 2) ** 2 + (yy - H / 2) ** 2) / (W / 2) ** 2
    vign = 1.0 - rng.uniform(0.0, 0.35) * r2
    img *= (illum * vign)[..., None] * rng.uniform(0.75, 1.2)
    img *= rng.uniform(0.88, 1.12, 3).astype(np.float32)              # white balance
    img = np.clip(img, 0, 1) ** rng.uniform(0.85, 1.15)
    u = rng.random()
    if u < 0.4:
        img = cv2.GaussianBlur(img, (0, 0), rng.uniform(0.4, 1.3))
    elif u < 0.55:
        L = int(rng.integers(3, 8))
        k = np.zeros((L, L), np.float32)
        k[L // 2, :] = 1.0 / L
        k = cv2.warpAffine(k, cv2.getRotationMatrix2D(((L - 1) / 2, (L - 1) / 2), rng.uniform(0, 180), 1.0), (L, L))
        img = cv2.filter2D(img, -1, k / (k.sum() + 1e-6))
    sigma = rng.uniform(0.003, 0.02)
    img = img + rng.normal(0, 1, img.shape).astype(np.float32) * (sigma + 0.02 * np.sqrt(np.clip(img, 0, 1)) * rng.uniform(0, 1))
    out = np.clip(img * 255 + 0.5, 0, 255).astype(np.uint8)
    if rng.random() < 0.3:
        ok, buf = cv2.imencode(".jpg", out, [cv2.IMWRITE_JPEG_QUALITY, int(rng.integers(30, 80))])
        out = cv2.imdecode(buf, cv2.IMREAD_COLOR)
    info = {"target_mask": tmask, "visible": visible, "table": tname, "pose": pose, "colour": tcol,
            "distractors": [(sh.name, dp, on_top) for sh, dp, on_top in placed]}
    return out, cpx, info


def label_line(corners_px: np.ndarray, cls: int = 0) -> str:
    c = np.asarray(corners_px, float) / np.array([W, H])
    return f"{cls} " + " ".join(f"{v:.7f}" for v in c.ravel())


def write_dataset(obj: str, n: int, seed: int, out: str | Path, quiet: bool = False) -> Path:
    """Write ``n`` images of ``obj`` (seed ``seed``) as a flat YOLO-OBB folder at ``out``."""
    out = Path(out)
    (out / "images").mkdir(parents=True, exist_ok=True)
    (out / "labels").mkdir(parents=True, exist_ok=True)
    for i in range(n):
        img, corners, info = render(obj, seed, i)
        name = f"{obj}_{seed}_{i:05d}"
        cv2.imwrite(str(out / "images" / f"{name}.png"), img)
        lines = [label_line(corners)]
        (out / "labels" / f"{name}.txt").write_text("\n".join(lines) + "\n")
        if not quiet and (i + 1) % 50 == 0:
            print(f"  {i + 1}/{n} images", flush=True)
    return out


def contact_sheet(folder: str | Path, out: str | Path, n: int = 12, cols: int = 4, scale: float = 0.5) -> Path:
    """A grid of the first ``n`` images of a folder with their label boxes drawn (green; the first,
    long, side red), each scaled by ``scale``."""
    folder = Path(folder)
    files = sorted((folder / "images").glob("*.png"))[:n]
    tiles = []
    for f in files:
        img = cv2.imread(str(f))
        lab = (folder / "labels" / (f.stem + ".txt")).read_text().split()
        p = (np.array([float(v) for v in lab[1:9]]).reshape(4, 2) * np.array([W, H]))
        cv2.polylines(img, [np.round(p * 16).astype(np.int32).reshape(-1, 1, 2)], True, (0, 255, 0), 1, cv2.LINE_AA, 4)
        cv2.line(img, tuple(np.round(p[0]).astype(int)), tuple(np.round(p[1]).astype(int)), (0, 0, 255), 2, cv2.LINE_AA)
        cv2.putText(img, f.stem, (8, 30), cv2.FONT_HERSHEY_SIMPLEX, 0.9, (255, 255, 255), 2, cv2.LINE_AA)
        tiles.append(cv2.resize(img, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA))
    while len(tiles) % cols:
        tiles.append(np.zeros_like(tiles[0]))
    rows = [np.hstack(tiles[i:i + cols]) for i in range(0, len(tiles), cols)]
    sheet = np.vstack(rows)
    cv2.imwrite(str(out), sheet, [cv2.IMWRITE_JPEG_QUALITY, 85])   # (ignored for .png)
    return Path(out)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--object", choices=OBJECTS, default="usb")
    p.add_argument("--n", type=int, default=200)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True, help="dataset folder to write (DIR/images, DIR/labels)")
    p.add_argument("--sheet", default=None, help="also write a contact sheet PNG of the first 16 images (half size)")
    p.add_argument("--quiet", action="store_true")
    a = p.parse_args(argv)
    write_dataset(a.object, a.n, a.seed, a.out, quiet=a.quiet)
    if a.sheet:
        contact_sheet(a.out, a.sheet, n=16)
    if not a.quiet:
        print(f"wrote {a.n} images of '{a.object}' (seed {a.seed}) to {a.out}")


if __name__ == "__main__":
    main()
