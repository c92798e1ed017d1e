"""The learned OBB detector: a coarse locator on the whole image, then a refiner on a canonical crop.

Stage 1, :class:`.nets.LocatorNet`: the image, resized to 128×96 (letterboxed), gives a centre
heatmap at stride 4 with the angle code (cos 2φ, sin 2φ) and log size maps; its peaks are the
candidates. Stage 2, :class:`.nets.RefinerNet`: a 96×96 crop of the original image, centred on
the guess, turned by its angle and scaled so its long side spans 60 px (the *canonical crop*,
:mod:`.geometry`), gives a heatmap read by soft-argmax (sub-pixel by construction) with the
residual angle, the size and a presence logit pooled by the same heatmap (:mod:`.decoding`).
The refiner runs twice: from the locator's guess, then from its own. Both stages see resized
images only, so the detector is camera-agnostic.

A cold frame (the first, or the target lost) refines the locator's best candidates, at most
``candidates`` of those scoring within ``rival`` of the best, and takes the one whose locator
score, presence and shape agree best: a weights file trained on a user's labelled images holds
the object's aspect and sizes (:class:`.prior.ObjectPrior`), and a candidate whose refined box
is not of that shape weighs less; the presence threshold such a file recommends was learned on
its validation images.

While the target is tracked, a frame starts from the previous detection and the locator runs only
when the refiner loses it (``track``), which halves the latency; at rest one refiner pass is
enough (``track_tolerance``), which halves it again.

Precision: the coarse stages (the locator and every refiner pass but the last, which only place
the next crop) run in bfloat16 where the CPU computes it natively (``coarse``), about 1.7x
faster; the last pass, which gives the output, is always float32 (:mod:`.deploy`).

Angle convention: the long axis, from +u toward +v, wrapped to [−π/2, π/2).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
import torch

from ..config import Params, at_least, boolean, non_negative, param, positive
from ..errors import ConfigError
from .decoding import Candidate, locator_candidates
from .deploy import freeze, image_batch, native_bfloat16, use_threads
from .geometry import CROP, LOC_SIZE, crop_affine, letterbox
from .image import ImageDetector
from .obb import OBB
from .prior import ObjectPrior
from .pyramid import Pyramid
from .weights_io import load_weights

COARSE = ("auto", "bfloat16", "float32")
#: How much of a refiner pass's correction the next pass still makes: 2-5 % (median) on the
#: held-out sets, 5.5 % (dsub) and 12 % (horse) at the 90th percentile; 0.1 is used as the bound.
CONTRACTION = 0.1
#: Settings that a configured None leaves to the weights file's recommendation (else the default).
DEFERRED = ("track", "tta", "coarse", "presence", "tolerance", "track_tolerance")


def _coarse(value: Any, where: str) -> str:
    """The ``coarse`` setting, one of :data:`COARSE`."""
    if value not in COARSE:
        raise ConfigError(f"{where}: expected one of {', '.join(COARSE)}, got {value!r}")
    return value


@dataclass(frozen=True)
class CnnParams(Params):
    """Attributes: ``threshold`` locator peak score for a candidate; ``presence`` refiner presence
    probability below which a refined candidate is rejected; ``track`` start from the previous
    detection; ``gate`` px scale (in units of the previous long side) of the consistency weight;
    ``passes`` refiner passes; ``tta`` while tracking, average the last pass with the crop turned
    by π (it lowers the static angle bias the servo converges to; a cold detection skips it);
    ``coarse`` the precision of the coarse stages (:data:`COARSE`): ``auto`` is bfloat16 where
    the CPU has native bfloat16 (AVX512-BF16 or AMX), else float32; ``tolerance`` (px of the
    image) a cold detection stops refining once the next pass would move the centre less than
    this (0: always ``passes``): a small target is then done in one pass, a large one, whose
    pixels demand more, in two; ``track_tolerance`` (px) the same for a tracked frame without
    ``tta``: at rest the previous detection is within the detector's noise of the new one, so one
    float32 pass leaves at most ``CONTRACTION`` times that step (0.05 px at the default: stop when
    the first pass moved the centre less than 0.5 px); a moving target gets every pass."""

    SECTION = "detector.cnn"

    threshold: float = param(0.2, positive)
    presence: float = param(0.5, positive)
    track: bool = param(True, boolean)
    gate: float = param(1.0, positive)
    passes: int = param(2, at_least(1))
    tta: bool = param(False, boolean)
    coarse: str = param("auto", _coarse)
    tolerance: float = param(0.75, non_negative)
    track_tolerance: float = param(0.05, non_negative)
    candidates: int = param(3, at_least(1))
    rival: float = param(0.3, positive)
    low_threshold: float = param(0.05, positive)

    def __post_init__(self) -> None:
        _coarse(self.coarse, f"{self.SECTION}.coarse")


def _read_back(r: np.ndarray, As: list[np.ndarray], angles: list[float]) -> tuple[float, ...]:
    """A refiner pass's read-outs ``r`` (len(As), 7) of the crops ``As`` (cut at ``angles``) back in
    the image, averaged over the crops: ``cx, cy, w, h`` (px), angle (rad) and presence (0-1)."""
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
    presence = float(np.mean(1.0 / (1.0 + np.exp(-r[:, 6]))))
    return float(sx / m), float(sy / m), float(sw / m), float(sh / m), 0.5 * float(np.arctan2(sn, cs)), presence


class CnnDetector(ImageDetector):
    """``detect(image) -> OBB | None`` with the two-stage network (see the module docstring)."""

    kind = "cnn"

    def __init__(self, weights: str | Path, params: CnnParams | None = None, threads: int | None = 1,
                 overrides: dict[str, Any] | None = None) -> None:
        """Args:
            weights: a weights file (:func:`.weights_io.save_weights`).
            params: all settings; by default those the weights file recommends (its
                ``meta["inference"]``, e.g. ``tta`` for the horse) with ``overrides`` (a
                ``detector.cnn`` mapping, checked; None for one of :data:`DEFERRED` keeps the
                recommendation) over them.
            threads: torch threads while detecting, set once here for the process (None: leave
                torch's setting).

        Raises:
            ConfigError: unreadable weights, or an override out of its range.
        """
        super().__init__()
        self.locator, self.refiner, self.meta = load_weights(weights)
        if params is None:
            known = {f.name for f in fields(CnnParams)}
            recommended = {k: v for k, v in dict(self.meta.get("inference") or {}).items() if k in known}
            given = {k: v for k, v in (overrides or {}).items() if v is not None or k not in DEFERRED}
            params = CnnParams.from_config({**recommended, **given})
        self.params = params
        self.prior = ObjectPrior.from_meta(self.meta)
        self.weights = str(weights)
        self.threads = threads
        bf16 = params.coarse == "bfloat16" or (params.coarse == "auto" and native_bfloat16())
        self.coarse = "bfloat16" if bf16 else "float32"       # the precision actually used
        self._nets_cache: tuple | None = None
        use_threads(threads)

    def settings(self) -> dict[str, Any]:
        """The effective ``detector.cnn`` settings as plain values for run.json: every
        :class:`CnnParams` field after the weights' recommendations, ``coarse`` resolved to the
        precision used (``bfloat16`` or ``float32``), and ``threads``. Given back as the section,
        they build the same detector on this machine."""
        return {**self.params.as_config(), "coarse": self.coarse, "threads": self.threads}

    def _nets(self):
        """The locator, the coarse refiner (every pass but the last) and the final refiner, traced
        and frozen (:func:`.deploy.freeze`; about 1.5x faster on one thread), the coarse ones in
        the precision ``params.coarse`` asks for."""
        if self._nets_cache is None:
            bf16 = self.coarse == "bfloat16"
            coarse = torch.bfloat16 if bf16 else torch.float32
            ref = freeze(self.refiner, (CROP, CROP), readout=True)
            self._nets_cache = (freeze(self.locator, LOC_SIZE, coarse),
                                freeze(self.refiner, (CROP, CROP), coarse, readout=True) if bf16 else ref, ref)
        return self._nets_cache

    def locate(self, image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The locator's output (5, h, w) on ``image`` (checked BGR uint8) and the (2, 3) map of
        its input from the image."""
        small, A = letterbox(image)
        loc = self._nets()[0]
        with torch.inference_mode():
            return loc(image_batch([small]))[0].numpy(), A

    def candidates(self, image: np.ndarray, threshold: float | None = None) -> list[Candidate]:
        """The locator's candidates in ``image`` (checked BGR uint8) scoring above ``threshold``
        (default ``params.threshold``), best first."""
        out, A = self.locate(image)
        return locator_candidates(out, A, self.params.threshold if threshold is None else threshold)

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
                r = net(image_batch([pyr.crop(A) for A in As])).numpy()        # (len(As), 7), see deploy.Deployed
                ncx, ncy, w, h, angle, presence = _read_back(r, As, angles)
                step = float(np.hypot(ncx - cx, ncy - cy))
                cx, cy = ncx, ncy
                if tolerance is not None and CONTRACTION * step < tolerance:
                    break
        return OBB.make(cx, cy, w, h, angle, presence), presence

    def follow(self, pyr: Pyramid, img: np.ndarray, prev: OBB) -> OBB | None:
        """A tracked frame: the refiner from the previous detection ``prev`` (``track_tolerance``,
        ``tta``), or None when it has lost the target (presence below ``presence``, or outside
        the image)."""
        P = self.params
        early = None if P.tta else (P.track_tolerance or None)   # tta's last pass is a pair: no early stop
        obb, pres = self.refine(pyr, prev.cx, prev.cy, prev.angle, prev.w, prev.h, tolerance=early)
        return obb if pres >= P.presence and self._inside(obb, img) else None

    def polish(self, pyr: Pyramid, cx: float, cy: float, angle: float, w: float, h: float) -> tuple[OBB, float]:
        """A cold frame's refinement of a guess (centre px, angle rad, sizes px; no tta, stopped by
        ``tolerance``): the OBB and its presence."""
        return self.refine(pyr, cx, cy, angle, w, h, tta=False, tolerance=self.params.tolerance or None)

    def _detect(self, img: np.ndarray) -> OBB | None:
        pyr = Pyramid(img, local=True)
        P = self.params
        if P.track and self._prev is not None:
            obb = self.follow(pyr, img, self._prev)
            if obb is not None:
                return obb
        out, A = self.locate(img)
        best = self.choose(pyr, img, locator_candidates(out, A, P.threshold), P.presence)
        if best is None and P.low_threshold < P.threshold:    # a target the locator scores low: presence decides
            low = [c for c in locator_candidates(out, A, P.low_threshold) if c.score <= P.threshold]
            best = self.choose(pyr, img, low, P.presence)
        return None if best is None else best[0]

    def choose(self, pyr: Pyramid, img: np.ndarray, cands: list[Candidate],
               presence: float) -> tuple[OBB, float] | None:
        """The best of the locator's candidates ``cands`` in a cold frame, refined, and its log
        weight; None when none has a presence of at least ``presence``. See :meth:`weigh`."""
        best = None
        for c, key, obb, pres in self.refined(pyr, img, cands, presence):
            if pres < presence:
                continue
            w = self.weigh(key, pres, obb)
            if best is None or w > best[1]:
                best = (OBB.make(obb.cx, obb.cy, obb.w, obb.h, obb.angle, min(1.0, c.score ** 0.5 * pres ** 0.5)), w)
        return best

    def refined(self, pyr: Pyramid, img: np.ndarray, cands: list[Candidate],
                presence: float = 0.0) -> list[tuple[Candidate, float, OBB, float]]:
        """The candidates a cold frame refines: ranked by the locator score times (while a
        previous detection is known) a Gaussian of the distance to it (``gate`` times its long
        side), at most ``candidates`` of them; once one has a presence of at least ``presence``,
        only those ranking at least ``rival`` times the first. For each: the candidate, its rank
        key, the refined OBB and its presence (0-1); those refined outside the image are left out."""
        P = self.params
        if not cands:
            return []
        prev = self._prev
        gate = P.gate * max(prev.w, 1.0) if prev is not None else 0.0
        keys = [c.score if prev is None else
                c.score * np.exp(-0.5 * ((c.cx - prev.cx) ** 2 + (c.cy - prev.cy) ** 2) / gate ** 2) for c in cands]
        ranked = sorted(zip(keys, cands), key=lambda kc: -kc[0])
        top = max(ranked[0][0], 1e-12)
        out: list[tuple[Candidate, float, OBB, float]] = []
        for key, c in ranked[:P.candidates]:
            if key < P.rival * top and any(r[3] >= presence for r in out):
                break
            # a first frame or a lost target: no test-time augmentation (it is for the steady state)
            obb, pres = self.polish(pyr, c.cx, c.cy, c.angle, c.w, c.h)
            if self._inside(obb, img):
                out.append((c, float(key), obb, pres))
        return out

    def weigh(self, key: float, presence: float, obb: OBB) -> float:
        """The log weight of a refined candidate: half the logs of its rank key (locator score
        and consistency) and of its presence, plus the object prior's log weight of its box
        (none without a prior)."""
        w = 0.5 * np.log(max(key, 1e-12)) + 0.5 * np.log(max(presence, 1e-12))
        return float(w + (self.prior.log_weight(obb) if self.prior is not None else 0.0))

    @staticmethod
    def _inside(obb: OBB, img: np.ndarray) -> bool:
        h, w = img.shape[:2]
        return 0 <= obb.cx < w and 0 <= obb.cy < h and 2.0 <= obb.w < 4 * max(w, h)
