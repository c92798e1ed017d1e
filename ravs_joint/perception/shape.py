"""Shape models: a target's outline in its own box frame, fitted to image edges under perspective.

The box of a silhouette (its extremes in the image) is not the projected object box once the
camera is tilted: the image of the object's centre is not the centre of its image box. For the
toy horse a 3° tilt moves it by up to 0.6 px at 640×480 and 1 px at 2048×1536 (median 0.29 and
0.53 px over the held-out views, with a perfect outline and the true angle), so no box fitted to
the silhouette alone is within 0.3 px. With the outline known, the homography from the object's
plane to the image is fitted to the edge points instead (:func:`fit_homography`: point-to-tangent
ICP, Gauss-Newton with Huber weights), and the box is that homography's image of the object's
box (:func:`box_of`), whose centre is right under perspective.

Model coordinates are in units of half the long side, origin at the box centre, x along the long
side: the box is [-1, 1] × [-a, a] with a = short / long.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from scipy.spatial import cKDTree

from ..config import refuse_folder
from ..errors import ConfigError
from .edges import iso_crossings
from .obb import OBB

FORMAT = "ravs-joint-shape/1"


@dataclass(frozen=True)
class ShapeModel:
    """An outline: ``points`` (N, 2) and unit outward ``normals`` (N, 2), in half long sides,
    origin at the box centre, x along the long side; ``aspect`` short / long of the box;
    ``file`` the file it was read from (:meth:`load`), if any."""

    points: np.ndarray
    normals: np.ndarray
    aspect: float
    name: str = ""
    file: str | None = None

    def __post_init__(self) -> None:
        p, n = np.asarray(self.points), np.asarray(self.normals)
        if p.ndim != 2 or p.shape[1] != 2 or n.shape != p.shape or len(p) < 16:
            raise ValueError(f"ShapeModel: points {p.shape} and normals {n.shape} must both be (N, 2), N >= 16")
        if not 0 < self.aspect <= 1:
            raise ValueError(f"ShapeModel: aspect (short / long) must be in (0, 1], got {self.aspect}")

    @classmethod
    def from_coverage(cls, alpha: np.ndarray, origin: tuple[float, float], half_long: float, aspect: float,
                      n: int = 2500, name: str = "") -> "ShapeModel":
        """The outline of a coverage image ``alpha`` (H, W) in [0, 1] of the object alone, drawn
        with its box axis-aligned: ``origin`` (2,) px of the box centre, ``half_long`` px of half
        its long side. The outline is the coverage's 1/2 crossing (sub-pixel), ``n`` points of it."""
        a = np.asarray(alpha, np.float32)
        pts = iso_crossings(a, 0.5, np.ones(a.shape, bool))
        g = cv2.GaussianBlur(a, (0, 0), 1.5)
        gy, gx = np.gradient(g)
        mx, my = pts[:, 0].astype(np.float32), pts[:, 1].astype(np.float32)
        nrm = -np.column_stack([cv2.remap(gx.astype(np.float32), mx, my, cv2.INTER_LINEAR).ravel(),
                                cv2.remap(gy.astype(np.float32), mx, my, cv2.INTER_LINEAR).ravel()])
        nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
        keep = np.random.default_rng(0).permutation(len(pts))[:n]
        return cls((pts[keep] - np.asarray(origin, float)) / half_long, nrm[keep], float(aspect), name)

    def save(self, path: str | Path) -> None:
        """Write the model to an ``.npz`` file."""
        np.savez_compressed(str(path), format=FORMAT, points=self.points.astype(np.float32),
                            normals=self.normals.astype(np.float32), aspect=self.aspect, name=self.name)

    @classmethod
    def load(cls, path: str | Path) -> "ShapeModel":
        """Read a model written by :meth:`save`.

        Raises:
            ConfigError: missing, unreadable or not a shape file.
        """
        p = Path(path)
        refuse_folder(p, "shape model", (".npz",))
        if not p.is_file():
            raise ConfigError(f"shape model {path}: no such file")
        try:
            with np.load(str(p), allow_pickle=False) as z:
                if str(z["format"]) != FORMAT:
                    raise KeyError("format")
                return cls(z["points"].astype(float), z["normals"].astype(float), float(z["aspect"]), str(z["name"]), str(p))
        except (OSError, ValueError, KeyError) as exc:
            raise ConfigError(f"shape model {path}: not a ravs-joint shape file ({FORMAT}): {exc}") from None


@dataclass(frozen=True)
class ShapeFit:
    """A fitted homography ``H`` (3, 3) from model to image px, the RMS of its inlier residuals
    ``rms`` (px) and the fraction of model points matched to an edge ``matched``."""

    H: np.ndarray
    rms: float
    matched: float


def project(H: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Image points (N, 2) px of model points ``x`` (N, 2) under ``H`` (3, 3), and their depths w (N,)."""
    y = x @ H[:, :2].T + H[:, 2]
    return y[:, :2] / y[:, 2:], y[:, 2]


def fit_homography(H: np.ndarray, model: ShapeModel, edges: np.ndarray, iters: int = 4, gate: float = 4.0,
                   huber: float = 1.0, tree: cKDTree | None = None) -> ShapeFit:
    """Refine ``H`` (3, 3, model to image) so the model's outline lies on the edge points
    ``edges`` (M, 2) px: each model point is paired with its nearest edge point within ``gate``
    px, the residual is their distance along the outline's normal there (point to tangent), and
    ``iters`` Gauss-Newton steps with Huber weights (``huber`` px) update H ← H (I + D), D with
    eight parameters (D₃₃ = 0)."""
    tree = cKDTree(edges) if tree is None else tree
    X, N = model.points, model.normals
    rms, matched = np.inf, 0.0
    for _ in range(max(iters, 1)):
        m, w = project(H, X)
        u, v = m[:, 0], m[:, 1]
        # image normals: the model normals through the projection's local linear map A, A^-T n
        a00, a01 = (H[0, 0] - u * H[2, 0]) / w, (H[0, 1] - u * H[2, 1]) / w
        a10, a11 = (H[1, 0] - v * H[2, 0]) / w, (H[1, 1] - v * H[2, 1]) / w
        nx, ny = a11 * N[:, 0] - a10 * N[:, 1], -a01 * N[:, 0] + a00 * N[:, 1]
        norm = np.maximum(np.hypot(nx, ny), 1e-12)
        nx, ny = nx / norm, ny / norm
        d, j = tree.query(m, distance_upper_bound=gate)
        ok = np.isfinite(d)
        matched = float(ok.mean())
        if ok.sum() < 16:
            return ShapeFit(H, np.inf, matched)
        q, mo, xo, wo, nxo, nyo = edges[j[ok]], m[ok], X[ok], w[ok], nx[ok], ny[ok]
        r = nxo * (q[:, 0] - mo[:, 0]) + nyo * (q[:, 1] - mo[:, 1])
        wt = huber / np.maximum(np.abs(r), huber)
        rms = float(np.sqrt(np.sum(wt * r * r) / wt.sum()))
        # d(residual)/dD: dy = H D x_h, du = (dy_0 - u dy_2) / w, dv = (dy_1 - v dy_2) / w
        xh = np.column_stack([xo, np.ones(len(xo))])
        cols = []
        for row in range(3):
            for col in range(3):
                if row == 2 and col == 2:
                    continue
                dy = H[:, row][None, :] * xh[:, col:col + 1]
                cols.append((nxo * (dy[:, 0] - mo[:, 0] * dy[:, 2]) + nyo * (dy[:, 1] - mo[:, 1] * dy[:, 2])) / wo)
        J = np.column_stack(cols)
        JW = J * wt[:, None]
        A = J.T @ JW
        A += 1e-6 * np.trace(A) / 8 * np.eye(8)
        D = np.append(np.linalg.solve(A, JW.T @ r), 0.0).reshape(3, 3)
        H = H @ (np.eye(3) + D)
        H = H / H[2, 2]
    return ShapeFit(H, rms, matched)


def initial_homographies(box: OBB) -> list[np.ndarray]:
    """The four similarities (3, 3) that put the model's box on ``box``: its long axis either way
    and the outline either side up (an object seen from its other face is mirrored)."""
    half = box.w / 2
    out = []
    for mirror in (1.0, -1.0):
        for flip in (0.0, np.pi):
            c, s = np.cos(box.angle + flip), np.sin(box.angle + flip)
            out.append(np.array([[half * c, -half * s * mirror, box.cx], [half * s, half * c * mirror, box.cy], [0, 0, 1.0]]))
    return out


def fit_shape(model: ShapeModel, edges: np.ndarray, box: OBB, iters: int = 4) -> ShapeFit:
    """The best fit of ``model`` to ``edges`` (M, 2) px from a first ``box``: each start of
    :func:`initial_homographies` refined 3 steps, the one of least RMS then ``iters`` more. The
    starts use as many model points as there are edge points (a small image has fewer), the
    last steps all of them."""
    tree = cKDTree(edges)
    stride = max(1, len(model.points) // max(len(edges), 400))
    coarse = ShapeModel(model.points[::stride], model.normals[::stride], model.aspect, model.name) if stride > 1 else model
    fits = [fit_homography(H0, coarse, edges, 3, tree=tree) for H0 in initial_homographies(box)]
    best = min(fits, key=lambda f: f.rms if f.matched > 0.5 else np.inf)
    return fit_homography(best.H, model, edges, iters, tree=tree)


def box_of(H: np.ndarray, aspect: float, score: float = 1.0) -> OBB:
    """The image OBB of the model's box under ``H``: centre the image of the box centre, long axis
    and sides from the images of the mid-points of its four sides."""
    p, _ = project(H, np.array([[0.0, 0.0], [1.0, 0.0], [-1.0, 0.0], [0.0, aspect], [0.0, -aspect]]))
    ax = p[1] - p[2]
    return OBB.make(p[0, 0], p[0, 1], float(np.hypot(*ax)), float(np.hypot(*(p[3] - p[4]))),
                    float(np.arctan2(ax[1], ax[0])), score)
