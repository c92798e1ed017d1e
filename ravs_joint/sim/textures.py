"""Procedural table-top textures: wood, cutting mat, laminate, fabric, cardboard, dark metal.

A texture is a square BGR uint8 image covering ``TABLE_SIDE`` metres of the table plane,
centred on the table origin, at ``size`` px a side. All randomness comes from the generator
passed in, so a scene's table is reproducible from its seed.
"""

from __future__ import annotations

import cv2
import numpy as np

TABLE_SIDE = 0.60          # m, side of the textured table square
KINDS = ("wood", "mat", "laminate", "fabric", "cardboard", "metal")


def _smooth(rng: np.random.Generator, size: int, cells: int) -> np.ndarray:
    """Smooth noise in about [-1, 1] (size, size) float32, ``cells`` features a side."""
    small = rng.normal(size=(cells + 3, cells + 3)).astype(np.float32)
    big = cv2.resize(small, (size * (cells + 3) // cells, size * (cells + 3) // cells), interpolation=cv2.INTER_CUBIC)
    o = size // cells
    return big[o:o + size, o:o + size] / 1.5


def table_texture(kind: str, rng: np.random.Generator, size: int = 1280) -> np.ndarray:
    """A (size, size, 3) uint8 BGR texture of ``kind`` (one of :data:`KINDS`).

    Raises:
        ValueError: unknown kind.
    """
    yy, xx = np.mgrid[0:size, 0:size].astype(np.float32) / size
    px_per_mm = size / (TABLE_SIDE * 1000.0)
    jitter = rng.uniform(0.85, 1.15, 3).astype(np.float32)
    if kind == "wood":
        base = np.array([0.25, 0.45, 0.68], np.float32) * rng.uniform(0.6, 1.2)
        warp = _smooth(rng, size, 5) * rng.uniform(0.003, 0.012)
        freq = rng.uniform(25, 60)
        rings = np.sin(2 * np.pi * (yy + warp + 0.02 * _smooth(rng, size, 40)) * freq)
        fine = _smooth(rng, size, 200)
        img = base * (1 + 0.12 * rings[..., None] + 0.05 * fine[..., None] + 0.08 * _smooth(rng, size, 4)[..., None])
    elif kind == "mat":
        base = np.array(rng.choice([[0.30, 0.45, 0.15], [0.45, 0.30, 0.12], [0.18, 0.18, 0.20]]), np.float32)
        img = np.broadcast_to(base, (size, size, 3)).copy() * (1 + 0.04 * _smooth(rng, size, 60)[..., None])
        step = 10.0 * px_per_mm
        line = (np.abs(((xx * size) % step) - step / 2) > step / 2 - 0.7) | (np.abs(((yy * size) % step) - step / 2) > step / 2 - 0.7)
        img[line] = img[line] * 0.4 + 0.55
    elif kind == "laminate":
        base = np.array([0.80, 0.80, 0.78], np.float32) * rng.uniform(0.7, 1.05)
        speck = rng.random((size, size)).astype(np.float32)
        img = base * (1 + 0.05 * _smooth(rng, size, 120)[..., None] - 0.25 * (speck > 0.985)[..., None])
    elif kind == "fabric":
        hue = rng.uniform(0, 1, 3).astype(np.float32) * 0.5 + 0.15
        weave = np.sin(xx * size * 1.3) * np.sin(yy * size * 1.3)
        img = hue * (1 + 0.06 * weave[..., None] + 0.08 * _smooth(rng, size, 150)[..., None])
    elif kind == "cardboard":
        base = np.array([0.45, 0.60, 0.72], np.float32) * rng.uniform(0.8, 1.1)
        fib = cv2.blur(rng.normal(size=(size, size)).astype(np.float32), (9, 1))
        img = base * (1 + 0.05 * fib[..., None] + 0.06 * _smooth(rng, size, 10)[..., None])
    elif kind == "metal":
        base = np.full(3, rng.uniform(0.18, 0.35), np.float32)
        brush = cv2.blur(rng.normal(size=(size, size)).astype(np.float32), (41, 1)) * 3
        img = base * (1 + 0.06 * brush[..., None] + 0.05 * _smooth(rng, size, 8)[..., None])
    else:
        raise ValueError(f"unknown table texture '{kind}' (known: {', '.join(KINDS)})")
    img = np.clip(img * jitter, 0, 1)
    return (img * 255 + 0.5).astype(np.uint8)
