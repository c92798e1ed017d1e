"""The learned OBB detector: a coarse locator on the whole image, then a refiner on a canonical crop.

Stage 1, :class:`LocatorNet`: the image, resized to 128×96 (letterboxed), gives a centre heatmap
at stride 4 with the angle code (cos 2φ, sin 2φ) and log size maps; its peaks are the candidates.
Stage 2, :class:`RefinerNet`: a 96×96 crop of the original image, centred on the guess, turned by
its angle and scaled so its long side spans 60 px (the *canonical crop*), gives a heatmap read by
soft-argmax (sub-pixel by construction) with the residual angle, the size and a presence logit
pooled by the same heatmap. The refiner runs twice: from the locator's guess, then from its own.
Both stages see resized images only, so the detector is camera-agnostic.

While the target is tracked, a frame starts from the previous detection and the locator runs only
when the refiner loses it (``track``), which halves the latency.

Precision: the coarse stages (the locator and every refiner pass but the last, which only place
the next crop) run in bfloat16 where the CPU computes it natively (``coarse``), about 1.7x
faster; the last pass, which gives the output, is always float32.

Angle convention: DESIGN §3 (the long axis, from +u toward +v, wrapped to [−π/2, π/2)).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

from ..errors import ConfigError
from .image import ImageDetector
from .obb import OBB

LOC_SIZE = (96, 128)       # locator input (H, W)
STRIDE = 4                 # output stride of both nets
CROP = 96                  # refiner crop side (px)
CROP_SPAN = 60.0           # px of the crop spanned by the guessed long side
FORMAT = "ravs-joint-obb/1"
MEAN, STD = 0.45, 0.25


def _cbr(i: int, o: int, s: int = 1, d: int = 1) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(i, o, 3, s, d, dilation=d, bias=False), nn.BatchNorm2d(o), nn.ReLU(inplace=True))


class _UNet(nn.Module):
    """Four stride-2 stages (dilated at the two coarsest), two upsampling stages, heads at stride 4."""

    def __init__(self, widths: tuple[int, int, int, int], out: int) -> None:
        super().__init__()
        c = widths
        self.e1 = _cbr(3, c[0], 2)
        self.e2 = nn.Sequential(_cbr(c[0], c[1], 2), _cbr(c[1], c[1]))
        self.e3 = nn.Sequential(_cbr(c[1], c[2], 2), _cbr(c[2], c[2], 1, 2))
        self.e4 = nn.Sequential(_cbr(c[2], c[3], 2), _cbr(c[3], c[3], 1, 2))
        self.u3 = _cbr(c[3] + c[2], c[2])
        self.u2 = _cbr(c[2] + c[1], c[1])
        self.head = nn.Conv2d(c[1], out, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x2 = self.e2(self.e1(x))
        x3 = self.e3(x2)
        x4 = self.e4(x3)
        y = self.u3(torch.cat([F.interpolate(x4, size=x3.shape[-2:], mode="bilinear", align_corners=False), x3], 1))
        y = self.u2(torch.cat([F.interpolate(y, size=x2.shape[-2:], mode="bilinear", align_corners=False), x2], 1))
        return self.head(y)


class LocatorNet(_UNet):
    """(N, 3, 96, 128) -> (N, 5, 24, 32): heatmap logit, cos 2φ, sin 2φ, log(w/128), log(h/128)."""

    def __init__(self, widths: tuple[int, int, int, int] = (12, 24, 32, 48)) -> None:
        super().__init__(widths, 5)


class RefinerNet(_UNet):
    """(N, 3, 96, 96) -> (N, 6, 24, 24): heatmap logit, cos 2δ, sin 2δ, log(w/96), log(h/96), presence logit."""

    def __init__(self, widths: tuple[int, int, int, int] = (16, 32, 48, 64)) -> None:
        super().__init__(widths, 6)


# ----------------------------------------------------------------------------- geometry of the inputs
def cell_centres(h: int, w: int) -> tuple[np.ndarray, np.ndarray]:
    """Input-pixel coordinates of the output cells' centres (stride 4): ``xs`` (w,), ``ys`` (h,)."""
    return np.arange(w) * STRIDE + (STRIDE - 1) / 2.0, np.arange(h) * STRIDE + (STRIDE - 1) / 2.0


def letterbox_affine(width: int, height: int, size: tuple[int, int] = LOC_SIZE) -> np.ndarray:
    """(2, 3) map from original pixels to the locator input (aspect kept, centred, pixel centres kept)."""
    s = min(size[1] / width, size[0] / height)
    ox = (size[1] - width * s) / 2.0
    oy = (size[0] - height * s) / 2.0
    return np.array([[s, 0, (0.5 * s - 0.5) + ox], [0, s, (0.5 * s - 0.5) + oy]])


def letterbox(image: np.ndarray, size: tuple[int, int] = LOC_SIZE) -> tuple[np.ndarray, np.ndarray]:
    """The locator input (H, W, 3) uint8 by area resampling, and its (2, 3) affine from the original."""
    h, w = image.shape[:2]
    A = letterbox_affine(w, h, size)
    s = A[0, 0]
    nw, nh = max(1, int(round(w * s))), max(1, int(round(h * s)))
    small = cv2.resize(image, (nw, nh), interpolation=cv2.INTER_AREA)
    ox, oy = (size[1] - nw) // 2, (size[0] - nh) // 2
    if (nh, nw) == size:
        out = small                 # the image has the locator's aspect: no border
    else:
        out = np.zeros((size[0], size[1], 3), np.uint8)
        out[oy:oy + nh, ox:ox + nw] = small
    # the exact map of the resize actually done (rounded sizes)
    sx, sy = nw / w, nh / h
    A = np.array([[sx, 0, 0.5 * sx - 0.5 + ox], [0, sy, 0.5 * sy - 0.5 + oy]])
    return out, A


def crop_affine(cx: float, cy: float, angle: float, long_side: float, size: int = CROP,
                span: float = CROP_SPAN) -> np.ndarray:
    """(2, 3) map from original pixels to the canonical crop: centre to the crop centre, the angle
    to +u, ``long_side`` (px) to ``span`` crop px."""
    s = span / max(long_side, 1e-6)
    c, sn = np.cos(angle), np.sin(angle)
    R = s * np.array([[c, sn], [-sn, c]])
    o = (size - 1) / 2.0
    return np.column_stack([R, np.array([o, o]) - R @ np.array([cx, cy])])


class Pyramid:
    """An image and its halvings (``cv2.pyrDown``), built on demand; a crop reads the level that
    leaves a resampling factor in (1/2, 1], so no level is aliased.

    ``local``: halve only the crop's footprint (with a margin wider than the pyramid kernel's
    reach, so the pixels read are those of the whole-image level): for one or two crops of a
    frame that is much cheaper than halving the whole frame. Without it the levels are built
    whole and kept, for many crops of one image (training)."""

    MARGIN = 8          # px of a level around a local footprint (the 5-tap kernel reaches 2 per level)

    def __init__(self, image: np.ndarray, local: bool = False) -> None:
        self.levels = [image]
        self.local = local
        self._part: tuple[int, int, int, int, int, np.ndarray] | None = None   # lv, x0, y0, x1, y1, level

    def _local_level(self, A: np.ndarray, size: int, lv: int) -> tuple[int, int, np.ndarray]:
        """Level ``lv`` over the footprint of the crop ``A``: its origin (x0, y0) in original
        pixels and its pixels. The part built last is kept, a little wider than the footprint
        (5 % and 4 px of the level on each side), so a second pass near the first reuses it."""
        H, W = self.levels[0].shape[:2]
        f = 2 ** lv
        Ai = cv2.invertAffineTransform(A)
        c = Ai[:, :2] @ np.array([[0, size - 1, 0, size - 1], [0, 0, size - 1, size - 1]], float) + Ai[:, 2:]
        m = self.MARGIN * f
        lo, hi = c.min(1) - m, c.max(1) + m                     # (x, y) of the footprint with margin
        part = self._part
        if part is not None and part[0] == lv and part[1] <= max(lo[0], 0) and part[2] <= max(lo[1], 0) \
                and part[3] >= min(hi[0], W) and part[4] >= min(hi[1], H):
            return part[1], part[2], part[5]
        slack = 0.05 * (hi - lo) + 4 * f
        x0 = int(np.clip(np.floor((lo[0] - slack[0]) / f) * f, 0, max(W - f, 0)))
        y0 = int(np.clip(np.floor((lo[1] - slack[1]) / f) * f, 0, max(H - f, 0)))
        x1 = int(np.clip(np.ceil(hi[0] + slack[0]), x0 + f, W))
        y1 = int(np.clip(np.ceil(hi[1] + slack[1]), y0 + f, H))
        src = self.levels[0][y0:y1, x0:x1]
        for _ in range(lv):
            src = cv2.pyrDown(src)
        self._part = (lv, x0, y0, x1, y1, src)
        return x0, y0, src

    def _level(self, scale: float) -> int:
        h, w = self.levels[0].shape[:2]
        lv = 0
        while scale * 2 ** lv < 0.5 and min(h, w) / 2 ** (lv + 1) > 16:
            lv += 1
        return lv

    def crop(self, A: np.ndarray, size: int = CROP) -> np.ndarray:
        """The ``size``×``size`` crop of the map ``A`` (2, 3) from original pixels to crop pixels."""
        lv = self._level(float(np.sqrt(abs(np.linalg.det(A[:, :2])))))
        f = 2 ** lv
        x0 = y0 = 0
        if lv == 0:
            src = self.levels[0]
        elif self.local:
            x0, y0, src = self._local_level(A, size, lv)
        else:
            while len(self.levels) <= lv:
                self.levels.append(cv2.pyrDown(self.levels[-1]))
            src = self.levels[lv]
        # cv2.pyrDown centres its output pixel x on input pixel 2x, so u = x0 + f · u_lv
        up = np.array([[f, 0, x0], [0, f, y0], [0, 0, 1.0]])
        M = np.vstack([A, [0, 0, 1.0]]) @ up
        return cv2.warpAffine(src, M[:2], (size, size), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


def to_tensor(images: np.ndarray) -> torch.Tensor:
    """(N, H, W, 3) or (H, W, 3) uint8 BGR -> (N, 3, H, W) float32, normalised, in channels-last
    memory format (the image's own layout, so no copy is made to reorder it)."""
    a = images[None] if images.ndim == 3 else images
    return normalise(torch.from_numpy(np.ascontiguousarray(a)).permute(0, 3, 1, 2))


def normalise(t: torch.Tensor) -> torch.Tensor:
    """(N, 3, H, W) grey levels 0-255 (any dtype) -> float32 network input, (t / 255 - MEAN) / STD."""
    return (t.float() * (1.0 / 255.0) - MEAN) / STD


# ----------------------------------------------------------------------------- decoding
def soft_readout(out: torch.Tensor) -> dict[str, torch.Tensor]:
    """Refiner outputs (N, 6, h, w) -> pooled estimates, in crop px and radians:
    ``x, y`` (N,), ``delta`` (N,) residual angle, ``w, h`` (N,), ``presence`` logit (N,), ``p`` (N, h, w)."""
    n, _, h, w = out.shape
    p = torch.softmax(out[:, 0].reshape(n, -1), dim=1).reshape(n, h, w)
    xs = torch.arange(w, dtype=out.dtype) * STRIDE + (STRIDE - 1) / 2.0
    ys = torch.arange(h, dtype=out.dtype) * STRIDE + (STRIDE - 1) / 2.0
    x = (p.sum(1) * xs).sum(1)
    y = (p.sum(2) * ys).sum(1)
    pooled = (out[:, 1:] * p[:, None]).sum((2, 3))
    delta = 0.5 * torch.atan2(pooled[:, 1], pooled[:, 0])
    return {"x": x, "y": y, "delta": delta, "w": CROP * torch.exp(pooled[:, 2]), "h": CROP * torch.exp(pooled[:, 3]),
            "presence": pooled[:, 4], "p": p, "code": pooled[:, :2]}


@dataclass(frozen=True)
class Candidate:
    """A locator peak in original pixels: centre, angle (rad), sizes (px), score (0-1)."""

    cx: float
    cy: float
    angle: float
    w: float
    h: float
    score: float


def locator_candidates(out: np.ndarray, A: np.ndarray, threshold: float = 0.2, k: int = 5) -> list[Candidate]:
    """Peaks of the locator heatmap (5, h, w) mapped back to the original image through ``A`` (2, 3)."""
    heat = 1.0 / (1.0 + np.exp(-out[0]))
    mx = cv2.dilate(heat, np.ones((3, 3), np.uint8))
    ys, xs = np.nonzero((heat >= mx) & (heat > threshold))
    order = np.argsort(-heat[ys, xs])[:k]
    Ainv = cv2.invertAffineTransform(A)
    h, w = heat.shape
    cx_cells, cy_cells = cell_centres(h, w)
    out_c = []
    for i in order:
        y, x = ys[i], xs[i]
        y0, y1, x0, x1 = max(y - 1, 0), min(y + 2, h), max(x - 1, 0), min(x + 2, w)
        win = heat[y0:y1, x0:x1]
        u = float((win.sum(0) * cx_cells[x0:x1]).sum() / win.sum())
        v = float((win.sum(1) * cy_cells[y0:y1]).sum() / win.sum())
        p = Ainv @ np.array([u, v, 1.0])
        angle = 0.5 * float(np.arctan2(out[2, y, x], out[1, y, x]))
        s = 1.0 / A[0, 0]
        out_c.append(Candidate(float(p[0]), float(p[1]), angle, float(LOC_SIZE[1] * np.exp(out[3, y, x]) * s),
                               float(LOC_SIZE[1] * np.exp(out[4, y, x]) * s), float(heat[y, x])))
    return out_c


# ----------------------------------------------------------------------------- weights
def save_weights(path: str | Path, locator: LocatorNet, refiner: RefinerNet, meta: dict[str, Any]) -> None:
    """Write both nets (float16) and ``meta`` (task, training figures) to one ``.pt`` file."""
    half = lambda m: {k: (v.half() if v.is_floating_point() else v) for k, v in m.state_dict().items()}  # noqa: E731
    torch.save({"format": FORMAT, "locator": half(locator), "refiner": half(refiner), "meta": meta}, str(path))


def load_weights(path: str | Path) -> tuple[LocatorNet, RefinerNet, dict[str, Any]]:
    """Read a weights file written by :func:`save_weights`.

    Raises:
        ConfigError: missing, unreadable or not a ravs-joint detector file.
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"detector weights {path}: no such file")
    try:
        blob = torch.load(str(p), map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - any unreadable file is the user's input problem
        raise ConfigError(f"detector weights {path}: cannot read ({type(exc).__name__}: {str(exc).splitlines()[0][:120]})") from None
    if not isinstance(blob, dict) or blob.get("format") != FORMAT:
        raise ConfigError(f"detector weights {path}: not a ravs-joint OBB detector file (format {FORMAT})")
    loc, ref = LocatorNet(), RefinerNet()
    try:
        loc.load_state_dict({k: v.float() for k, v in blob["locator"].items()})
        ref.load_state_dict({k: v.float() for k, v in blob["refiner"].items()})
    except (RuntimeError, KeyError) as exc:
        raise ConfigError(f"detector weights {path}: the networks do not match this version ({str(exc).splitlines()[0][:120]})") from None
    return loc.eval(), ref.eval(), dict(blob.get("meta") or {})


# ----------------------------------------------------------------------------- the detector
@dataclass(frozen=True)
class CnnParams:
    """Attributes: ``threshold`` locator peak score for a candidate; ``presence`` refiner presence
    probability below which a refined candidate is rejected; ``track`` start from the previous
    detection; ``gate`` px scale (in units of the previous long side) of the consistency weight;
    ``passes`` refiner passes; ``tta`` while tracking, average the last pass with the crop turned
    by π (it lowers the static angle bias the servo converges to; a cold detection skips it);
    ``coarse`` the precision of the coarse stages (:data:`COARSE`): ``auto`` is bfloat16 where
    the CPU has native bfloat16 (AVX512-BF16 or AMX), else float32; ``tolerance`` (px of the
    image) a cold detection stops refining once the next pass would move the centre less than
    this (0: always ``passes``): a small target is then done in one pass, a large one, whose
    pixels demand more, in two."""

    threshold: float = 0.2
    presence: float = 0.5
    track: bool = True
    gate: float = 1.0
    passes: int = 2
    tta: bool = False
    coarse: str = "auto"
    tolerance: float = 0.75

    def __post_init__(self) -> None:
        if self.coarse not in COARSE:
            raise ConfigError(f"detector.cnn.coarse: expected one of {', '.join(COARSE)}, got {self.coarse!r}")


COARSE = ("auto", "bfloat16", "float32")
#: How much of a refiner pass's correction the next pass still makes: 2-5 % (median) on the
#: held-out sets, 5.5 % (dsub) and 12 % (horse) at the 90th percentile; 0.1 is used as the bound.
CONTRACTION = 0.1


def native_bfloat16() -> bool:
    """Whether this CPU runs bfloat16 convolutions natively (oneDNN with AVX512-BF16 or AMX)."""
    try:
        return bool(torch.backends.mkldnn.is_available() and torch.ops.mkldnn._is_mkldnn_bf16_supported())
    except (AttributeError, RuntimeError):
        return False


class _Deployed(nn.Module):
    """What runs at detection time: the raw image batch (N, H, W, 3) uint8 -> ``net`` in ``dtype``
    on the normalised input -> float32 output, with the refiner's read-out (:func:`soft_readout`)
    in the same graph as (N, 7): x, y (crop px), cos 2δ, sin 2δ codes, w, h (crop px), presence
    logit. One traced graph instead of a dozen eager operations before and after the net."""

    def __init__(self, net: nn.Module, dtype: torch.dtype, readout: bool) -> None:
        super().__init__()
        self.net, self.dtype, self.readout = net.to(dtype), dtype, readout

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = self.net(normalise(x.permute(0, 3, 1, 2)).to(self.dtype)).float()
        if not self.readout:
            return y
        r = soft_readout(y)
        return torch.stack([r["x"], r["y"], r["code"][:, 0], r["code"][:, 1], r["w"], r["h"], r["presence"]], 1)


def _freeze(net: nn.Module, size: tuple[int, int], dtype: torch.dtype = torch.float32,
            readout: bool = False) -> torch.jit.ScriptModule:
    """``net`` wrapped by :class:`_Deployed`, traced and frozen (batch norm folded into the
    convolutions) in channels-last memory format, which the images already have (H, W, 3)."""
    m = _Deployed(copy.deepcopy(net).to(memory_format=torch.channels_last), dtype, readout).eval()
    with torch.inference_mode():
        return torch.jit.freeze(torch.jit.trace(m, torch.zeros(1, *size, 3, dtype=torch.uint8),
                                                check_trace=False))   # the check costs a second a run


def _batch(images: list[np.ndarray]) -> torch.Tensor:
    """(N, H, W, 3) uint8 tensor of equal-sized images, sharing memory when N is 1."""
    return torch.from_numpy(np.ascontiguousarray(images[0])[None] if len(images) == 1 else np.stack(images))


class CnnDetector(ImageDetector):
    """``detect(image) -> OBB | None`` with the two-stage network (see the module docstring)."""

    kind = "cnn"

    def __init__(self, weights: str | Path, params: CnnParams | None = None, threads: int | None = 1,
                 overrides: dict[str, Any] | None = None) -> None:
        """Args:
            weights: a weights file (:func:`save_weights`).
            params: all settings; by default those the weights file recommends (its
                ``meta["inference"]``, e.g. ``tta`` for the horse) with ``overrides`` over them.
            threads: torch threads while detecting (None: leave torch's setting).
        """
        super().__init__()
        self.locator, self.refiner, self.meta = load_weights(weights)
        if params is None:
            known = CnnParams.__dataclass_fields__
            recommended = {k: v for k, v in dict(self.meta.get("inference") or {}).items() if k in known}
            params = CnnParams(**{**recommended, **(overrides or {})})
        self.params = params
        self.weights = str(weights)
        self.threads = threads
        self._nets_cache: tuple | None = None

    def _nets(self):
        """The locator, the coarse refiner (every pass but the last) and the final refiner, traced
        and frozen (:func:`_freeze`; about 1.5x faster on one thread), the coarse ones in the
        precision ``params.coarse`` asks for."""
        if self._nets_cache is None:
            bf16 = self.params.coarse == "bfloat16" or (self.params.coarse == "auto" and native_bfloat16())
            coarse = torch.bfloat16 if bf16 else torch.float32
            ref = _freeze(self.refiner, (CROP, CROP), readout=True)
            self._nets_cache = (_freeze(self.locator, LOC_SIZE, coarse),
                                _freeze(self.refiner, (CROP, CROP), coarse, readout=True) if bf16 else ref, ref)
        return self._nets_cache

    def candidates(self, image: np.ndarray) -> list[Candidate]:
        """The locator's candidates in ``image`` (checked BGR uint8), best first."""
        small, A = letterbox(image)
        loc = self._nets()[0]
        with torch.inference_mode():
            out = loc(_batch([small]))[0].numpy()
        return locator_candidates(out, A, self.params.threshold)

    def refine(self, pyr: Pyramid, cx: float, cy: float, angle: float, w: float, h: float,
               passes: int | None = None, tta: bool | None = None,
               tolerance: float | None = None) -> tuple[OBB, float]:
        """Refine a guess (centre px, angle rad, sizes px) ``passes`` times (default
        ``params.passes``), the last one averaged with the crop turned by π when ``tta`` (default
        ``params.tta``); returns the OBB and the presence probability.

        ``tolerance`` (px): stop as soon as a pass's correction of the centre, times
        :data:`CONTRACTION`, is below it (the next pass would change less than that); every pass
        is then float32, since any one can be the last."""
        _, coarse, final = self._nets()
        presence = 0.0
        n = self.params.passes if passes is None else passes
        tta = self.params.tta if tta is None else tta
        with torch.inference_mode():
            for k in range(n):
                angles = [angle, angle + np.pi] if (tta and k == n - 1) else [angle]
                As = [crop_affine(cx, cy, a, w) for a in angles]
                net = final if (k == n - 1 or tolerance is not None) else coarse
                r = net(_batch([pyr.crop(A) for A in As])).numpy()        # (len(As), 7), see _Deployed
                sx = sy = sw = sh = cs = sn = 0.0
                for i, A in enumerate(As):
                    # the crop map is a similarity: invert it in closed form
                    scale2 = A[0, 0] ** 2 + A[0, 1] ** 2
                    u, v = r[i, 0] - A[0, 2], r[i, 1] - A[1, 2]
                    sx += (A[0, 0] * u + A[1, 0] * v) / scale2
                    sy += (A[0, 1] * u + A[1, 1] * v) / scale2
                    a = angles[i] + 0.5 * float(np.arctan2(r[i, 3], r[i, 2]))
                    cs += np.cos(2 * a)
                    sn += np.sin(2 * a)
                    sw += r[i, 4] / np.sqrt(scale2)
                    sh += r[i, 5] / np.sqrt(scale2)
                m = len(As)
                step = float(np.hypot(sx / m - cx, sy / m - cy))
                cx, cy, w, h = float(sx / m), float(sy / m), float(sw / m), float(sh / m)
                angle = 0.5 * float(np.arctan2(sn, cs))
                presence = float(np.mean(1.0 / (1.0 + np.exp(-r[:, 6]))))
                if tolerance is not None and CONTRACTION * step < tolerance:
                    break
        return OBB.make(cx, cy, w, h, angle, presence), presence

    def _detect(self, img: np.ndarray) -> OBB | None:
        if self.threads:
            torch.set_num_threads(self.threads)
        pyr = Pyramid(img, local=True)
        P = self.params
        if P.track and self._prev is not None:
            prev = self._prev
            obb, pres = self.refine(pyr, prev.cx, prev.cy, prev.angle, prev.w, prev.h)
            if pres >= P.presence and self._inside(obb, img):
                return obb
        cands = self.candidates(img)
        if not cands:
            return None
        if self._prev is not None:
            prev = self._prev
            gate = P.gate * max(prev.w, 1.0)
            cands = sorted(cands, key=lambda c: -c.score * np.exp(-0.5 * ((c.cx - prev.cx) ** 2 + (c.cy - prev.cy) ** 2) / gate ** 2))
        for c in cands[:3]:
            # a first frame or a lost target: no test-time augmentation (it is for the steady state)
            obb, pres = self.refine(pyr, c.cx, c.cy, c.angle, c.w, c.h, tta=False, tolerance=P.tolerance or None)
            if pres >= P.presence and self._inside(obb, img):
                return OBB.make(obb.cx, obb.cy, obb.w, obb.h, obb.angle, min(1.0, c.score ** 0.5 * pres ** 0.5))
        return None

    @staticmethod
    def _inside(obb: OBB, img: np.ndarray) -> bool:
        h, w = img.shape[:2]
        return 0 <= obb.cx < w and 0 <= obb.cy < h and 2.0 <= obb.w < 4 * max(w, h)
