"""The detector workflow behind the command line: export a dataset, train, evaluate, run on footage.

- :func:`export_dataset`: rendered images and YOLO-OBB labels (``ravs-joint dataset export``);
- :func:`train_folder`: train the two-stage network on any YOLO-OBB folder (``ravs-joint train``);
- :func:`evaluate`: mAP50, mAP50-95, detection rate, centre and angle errors, latency
  (``ravs-joint eval-detector``);
- :func:`detect_media`: a detector over a video or an image folder, to CSV and an annotated video
  (``ravs-joint detect``).
"""

from __future__ import annotations

import csv
import itertools
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator

import cv2
import numpy as np

from ..config import file_kind
from ..errors import ConfigError, ImageError
from ..outdir import output_folder, replacing
from ..perception import load_detector, shipped_weights
from ..perception.dataset import Dataset, open_dataset
from ..perception.draw import draw_obb
from ..perception.metrics import Evaluation
from ..bars import ProgressBar, progress_bar
from ..sources.capture import open_video

#: The image files ``detect --images`` reads from a folder.
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp")
#: What ``detect`` writes into its folder: an earlier detect's are replaced, a refused one's removed.
DETECT_FILES = ("detections.csv", "annotated.mp4", "summary.json")


def export_dataset(task: str, scene: str, n: int, out: str, cameras: list[str], seed: int = 0, initial: str = "any",
                   split: bool = False, quiet: bool = False) -> int:
    """Render ``n`` images of ``task`` into a YOLO-OBB folder ``out``; returns the count."""
    from ..sim.datasets import export
    if scene not in ("normal", "clutter"):
        raise ConfigError(f"--scene: unknown scene '{scene}' (known: normal, clutter)")
    if initial not in ("any", "large"):
        raise ConfigError(f"--initial: expected any or large, got '{initial}'")
    if n < 1:
        raise ConfigError(f"--n: expected at least 1 image, got {n}")
    with output_folder(out):      # an unusable path is one line; a refused export leaves no folder it made
        return export(task, scene, n, out, cameras, seed, initial, split, progress=None if quiet else progress_bar("image"))


def make_detector(model: str, task: str | None = None, track: bool = False):
    """A detector from ``model``: ``classical``, a weights file, an Ultralytics OBB model (``.pt``
    checkpoint or ``.onnx`` export), or a task name with shipped weights
    (``oracle`` sees no images, so it is not one of them).

    Raises:
        ConfigError: none of these.
    """
    if model == "classical":
        return load_detector("classical", task=task)
    from ..perception.yolo import model_kind
    if model_kind(model) is not None:
        return load_detector("yolo", weights=model, track=track)
    if model.endswith(".pt") or Path(model).is_file():
        return load_detector("cnn", weights=model, track=track)
    if shipped_weights(model) is not None:
        return load_detector("cnn", task=model, track=track)
    raise ConfigError(f"--model {model}: not a weights file, 'classical', or a task with shipped weights")


def evaluate(detector, data: Dataset, indices: list[int], period: float = math.pi, progress: bool = True) -> Evaluation:
    """Run ``detector`` on each image of ``data`` at ``indices`` (independently: no tracking)
    against its first target."""
    return evaluate_samples(detector, (data.load(i) for i in indices), len(indices), period, progress)


def evaluate_samples(detector, samples: Iterable[tuple[np.ndarray, list]], count: int, period: float = math.pi,
                     progress: bool = True) -> Evaluation:
    """:func:`evaluate` on images already loaded: ``samples`` yields ``(image, labels)`` pairs
    (``count`` of them, for the progress bar)."""
    ev = Evaluation(period=period)
    bar = progress_bar("image") if progress else None
    for k, (img, labels) in enumerate(samples):
        detector.reset()
        w0 = time.perf_counter()
        det = detector.detect(img)
        ev.add(labels[0] if labels else None, det, time.perf_counter() - w0)
        if bar is not None:
            bar(k + 1, count)
    return ev


def eval_indices(data: Dataset) -> list[int]:
    """The validation split of a split folder, every image of a flat one."""
    return data.val if data.val and data.train and _is_split(data) else list(range(len(data.images)))


def _is_split(data: Dataset) -> bool:
    return any(p.parent.name == "val" for p in data.images)


def format_summary(s: dict[str, Any]) -> str:
    f = lambda v, spec=".3f": "-" if v is None else format(v, spec)  # noqa: E731
    return "\n".join([
        f"images {s['images']}  targets {s['targets']}  detections {s['detections']}",
        f"detection rate   {f(s['detection_rate'], '.4f')}",
        f"mAP50            {f(s['mAP50'], '.4f')}",
        f"mAP50-95         {f(s['mAP50_95'], '.4f')}",
        f"centre error px  median {f(s['centre_px_median'])}  p95 {f(s['centre_px_p95'])}  "
        f"(every detection: p95 {f(s.get('centre_px_p95_all'))}, worst {f(s.get('centre_px_max_all'), '.1f')})",
        f"angle error deg  median {f(s['angle_deg_median'])}  p95 {f(s['angle_deg_p95'])}  "
        f"(every detection: p95 {f(s.get('angle_deg_p95_all'))})",
        f"off by > {s.get('off_px', 3):g} px   {s.get('off', '-')} of {s['targets']} targets (missed or elsewhere)",
        f"latency ms       median {f(s['latency_ms_median'], '.2f')}"])


#: The validation figures below which ``train`` warns: (key, bound, "min" or "max", what it is).
POOR = (("detection_rate", 0.99, "min", "detection rate"), ("centre_px_p95_all", 2.0, "max", "centre error p95 (px)"),
        ("angle_deg_p95_all", 2.0, "max", "angle error p95 (deg)"), ("off_share", 0.01, "max", "share of images off by > 3 px"))
#: The weights a training starts from unless told otherwise (``--from-scratch``).
DEFAULT_INIT = "dsub"


def poor_figures(fig: dict[str, Any]) -> list[str]:
    """One line for each validation figure of ``fig`` that misses its bound in :data:`POOR`."""
    out = []
    for key, bound, kind, what in POOR:
        v = fig.get(key)
        if v is None:
            continue
        if (kind == "min" and v < bound) or (kind == "max" and v > bound):
            out.append(f"{what} {v:.3g} is {'below' if kind == 'min' else 'above'} {bound:g}")
    return out


def _init_nets(init: str | None, from_scratch: bool):
    """The nets a training starts from: ``init`` (a weights file or a task with shipped weights;
    :data:`DEFAULT_INIT` when None), or new ones when ``from_scratch``."""
    from ..perception.nets import LocatorNet, RefinerNet
    from ..perception.weights_io import load_weights
    if from_scratch:
        if init is not None:
            raise ConfigError("train: give --init or --from-scratch, not both")
        return LocatorNet(), RefinerNet(), None
    name = init or DEFAULT_INIT
    path = name if (name.endswith(".pt") or Path(name).is_file()) else shipped_weights(name)
    if path is None:
        raise ConfigError(f"--init {name}: not a weights file or a task with shipped weights")
    loc, ref, _ = load_weights(path)
    return loc.train(), ref.train(), name


def train_folder(data_dir: str, out: str, *, epochs: int = 250, batch: int = 16, lr: float = 0.01, init: str | None = None,
                 from_scratch: bool = False, val_fraction: float = 0.25, seed: int = 0, threads: int | None = None,
                 task: str | None = None, quiet: bool = False, paste: bool = True, mine: bool = True) -> dict[str, Any]:
    """Train on a YOLO-OBB folder, write ``out`` and return the validation figures.

    One epoch is one pass over the training images (``ceil(n / batch)`` steps); every step
    takes ``batch`` locator inputs and ``2·batch`` refiner crops from them, augmented: half of
    them from images re-composited with other images' targets pasted in (``paste``,
    :mod:`ravs_joint.perception.composite`), and a fifth of the crops centred on the hard
    negatives the locator is mined for every few epochs (``mine``,
    :mod:`ravs_joint.perception.mining`). Training starts from ``init`` (a weights file or a
    task name: its shipped weights; :data:`DEFAULT_INIT` by default) unless ``from_scratch``.

    The weights file also gets what the detector uses to choose among candidates: the object's
    aspect and sizes (:class:`ravs_joint.perception.prior.ObjectPrior`) and, learned on the
    validation images, the presence threshold (:mod:`ravs_joint.perception.calibrate`); it
    recommends every refiner pass (``tolerance`` and ``track_tolerance`` 0: the early stops'
    bound was measured on the shipped weights only). The
    validation figures include the tail (``*_all``, ``off``) and ``warnings`` lists those
    that are poor (:data:`POOR`).
    """
    from ..perception.augment import FolderSource
    from ..perception.calibrate import learn_presence
    from ..perception.composite import PasteParams
    from ..perception.mining import mine_negatives
    from ..perception.prior import ObjectPrior
    from ..perception.training import TrainParams, save, train
    if epochs < 1 or batch < 1 or not (lr > 0):
        raise ConfigError("--epochs and --batch must be at least 1 and --lr positive")
    if not 0 <= val_fraction < 1:
        raise ConfigError(f"--val: expected a fraction in [0, 1), got {val_fraction}")
    ds = open_dataset(data_dir, val_fraction, seed)
    if not ds.train:
        raise ConfigError(f"--data {data_dir}: no training images after the split")
    images, labels = [], []
    for i in ds.train:
        img, lab = ds.load(i)
        images.append(img)
        labels.append(lab)
    if not any(labels):
        raise ConfigError(f"--data {data_dir}: no class-0 labels in the training images")
    loc, ref, start = _init_nets(init, from_scratch)
    steps = max(1, math.ceil(len(images) / batch))
    params = TrainParams(epochs=epochs, batch=batch, lr=lr, steps_per_epoch=steps, seed=seed, threads=threads)
    source = FolderSource(images, labels, paste=PasteParams() if paste else None, scale=(0.6, 1.6))
    every = max(1, epochs // 8)

    def after_epoch(epoch: int, locator, _refiner) -> None:
        if mine and epoch % every == 0 and epoch < epochs:
            source.negatives = mine_negatives(locator, images, labels)

    t0 = time.perf_counter()
    loc, ref, hist = train(source, params, init=(loc, ref), progress=None if quiet else progress_bar(),
                           after_epoch=after_epoch)
    minutes = (time.perf_counter() - t0) / 60
    prior = ObjectPrior.learn(labels)
    meta: dict[str, Any] = {"task": task or Path(data_dir).resolve().name, "source": str(data_dir), "epochs": epochs,
                            "batch": batch, "lr": lr, "init": start, "train_images": len(images), "minutes": minutes,
                            "paste": paste, "mine": mine, "loss_history": hist,
                            "object": prior.as_meta() if prior is not None else None}
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    save(out, loc, ref, meta)
    figures: dict[str, Any] = {"train_images": len(images), "val_images": len(ds.val), "minutes": minutes,
                               "loss_first": hist[0], "loss_last": hist[-1], "init": start, "warnings": []}
    if ds.val:
        val = [ds.load(i) for i in ds.val]
        cut = learn_presence(load_detector("cnn", weights=out, track=False), [v[0] for v in val],
                             [v[1][0] if v[1] else None for v in val])
        # the early stops' bound (cnn.CONTRACTION) was measured on the shipped weights' held-out sets, not on
        # these: they refine every pass
        meta["inference"] = {"presence": cut.threshold, "tolerance": 0.0, "track_tolerance": 0.0}
        figures["presence"] = {"threshold": cut.threshold, "hits": cut.hits, "misses": cut.misses,
                               "hits_kept": cut.kept, "misses_refused": cut.refused}
        save(out, loc, ref, meta)
        det = load_detector("cnn", weights=out, track=False)
        summary = evaluate_samples(det, val, len(val), progress=False).summary()   # the images loaded above
        figures.update(summary)
        figures["off_share"] = summary["off"] / summary["targets"] if summary["targets"] else None
        figures["warnings"] = poor_figures(figures)
    figures["minutes_total"] = (time.perf_counter() - t0) / 60
    meta["validation"] = figures
    save(out, loc, ref, meta)
    return figures


@dataclass
class _Media:
    """The frames of a video file or an image folder.

    Attributes:
        frames: the images in order (None for an image file OpenCV cannot read).
        fps: their rate (Hz): the video's own, else the one given.
        release: what releases the source.
        files: the image files, in name order (None for a video).
        count: how many frames there are (a video's own estimate; None if it gives none).
    """

    frames: Iterator[np.ndarray | None]
    fps: float
    release: Callable[[], None]
    files: list[Path] | None = None
    count: int | None = None


def _media_frames(video: str | None, images: str | None, fps: float) -> _Media:
    """The frames of a video file or an image folder.

    Raises:
        ConfigError: no such video, one OpenCV cannot open, or no images in the folder.
    """
    if video is not None:
        if file_kind(video, "--video") != "file":
            raise ConfigError(f"--video {video}: no such file")
        cap = open_video(video)
        if not cap.isOpened():
            cap.release()
            raise ConfigError(f"--video {video}: OpenCV cannot open it as a video: give a file FFmpeg reads "
                              "(.mp4, .avi, .mkv...)")

        def gen() -> Iterator[np.ndarray]:
            while True:
                ok, frame = cap.read()
                if not ok:
                    break
                yield frame
        count = int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) or None
        return _Media(gen(), cap.get(cv2.CAP_PROP_FPS) or fps, cap.release, None, count)
    folder = Path(images or "")
    try:
        files = sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES) \
            if file_kind(folder, "--images") == "folder" else []
    except OSError as exc:   # a folder without permission to list it
        raise ConfigError(f"--images {images}: cannot list the folder ({exc.strerror or exc})") from None
    if not files:
        raise ConfigError(f"--images {images}: no images there")
    return _Media((cv2.imread(str(p), cv2.IMREAD_COLOR) for p in files), fps, lambda: None, files, len(files))


def _readable(frames: Iterator[np.ndarray | None], skipped: list[int]) -> Iterator[tuple[int, np.ndarray]]:
    """The frames that could be read, each with its place in the source; the places of the
    others are appended to ``skipped``."""
    for i, frame in enumerate(frames):
        if frame is None:
            skipped.append(i)
        else:
            yield i, frame


def _nothing_read(video: str | None, images: str | None, media: _Media) -> ConfigError:
    """The refusal of a source of which not one frame could be read."""
    if media.files is None:
        return ConfigError(f"--video {video}: OpenCV opened it but could not read a single frame")
    return ConfigError(f"--images {images}: OpenCV cannot read any of its {len(media.files)} images (the first: "
                       f"{media.files[0]}): give image files ({', '.join(IMAGE_SUFFIXES)}) that are not damaged")


def _csv_row(n: int, fps: float, obb) -> list[Any]:
    """The detections.csv row of frame ``n``: frame, t_s, then the box or six empty fields."""
    row: list[Any] = [n, f"{n / fps:.4f}"]
    return row + ([f"{obb.cx:.3f}", f"{obb.cy:.3f}", f"{obb.w:.3f}", f"{obb.h:.3f}", f"{np.rad2deg(obb.angle):.3f}",
                   f"{obb.score:.3f}"] if obb is not None else [""] * 6)


def detect_media(model: str, out: str, video: str | None = None, images: str | None = None, task: str | None = None,
                 fps: float = 30.0, quiet: bool = False) -> dict[str, Any]:
    """Run a detector over a video file or an image folder (tracking across frames); writes
    ``out/detections.csv`` (frame, t_s, cx, cy, w, h, angle_deg, score; empty fields when none)
    and ``out/annotated.mp4``. Returns counts and the median detector time.

    A frame is numbered by its place in the video or the folder (name order): an image file
    OpenCV cannot read is skipped (no row), counted under ``skipped``, its path the
    ``first_skipped``. Nothing is written unless a frame is read, and ``out`` is removed again if
    this call made it and is then refused (in a folder that existed, the files this call writes:
    :data:`DETECT_FILES`). The video capture and writer are released on every
    path, an error of the detector's included.

    Raises:
        ConfigError: the model or the source is bad, not one frame can be read, or the detector
            refuses a frame.
    """
    if (video is None) == (images is None):
        raise ConfigError("detect: give exactly one of --video FILE or --images DIR")
    det = make_detector(model, task, track=True)
    media = _media_frames(video, images, fps)
    skipped: list[int] = []
    try:
        frames = _readable(media.frames, skipped)
        first = next(frames, None)
        if first is None:
            raise _nothing_read(video, images, media)
        with output_folder(out, replaces=DETECT_FILES) as od:
            bar = None if quiet else progress_bar("frame")
            n, found, secs = _detect_frames(det, itertools.chain([first], frames), od, media.fps, bar, media.count)
            summary = {"frames": n, "detected": found, "median_ms": float(np.median(secs) * 1e3),
                       "skipped": len(skipped),
                       "first_skipped": str(media.files[skipped[0]]) if skipped and media.files else None,
                       "csv": str(od / "detections.csv"), "video": str(od / "annotated.mp4")}
            (od / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    finally:
        media.release()
    return summary


def _detect_frames(det, frames: Iterable[tuple[int, np.ndarray]], od: Path, fps: float, bar: ProgressBar | None,
                   count: int | None) -> tuple[int, int, list[float]]:
    """Detect every ``(place, frame)`` into ``od/detections.csv`` and ``od/annotated.mp4`` (at
    ``fps`` Hz), showing the progress on ``bar`` against ``count`` frames; returns the frames,
    the detections and each detection's wall time (s). Both files are written under temporary
    names and moved into place once every frame is done (:func:`~ravs_joint.outdir.replacing`):
    an interrupted or refused detect leaves neither half-written."""
    writer = None
    n = found = 0
    secs: list[float] = []
    try:
        with replacing(od / "detections.csv") as csv_path, replacing(od / "annotated.mp4") as video_path:
            try:
                with open(csv_path, "w", newline="") as fh:
                    wr = csv.writer(fh)
                    wr.writerow(["frame", "t_s", "cx", "cy", "w", "h", "angle_deg", "score"])
                    for i, frame in frames:
                        t0 = time.perf_counter()
                        try:
                            obb = det.detect(frame)
                        except ImageError as exc:
                            raise ConfigError(f"frame {i}: {exc}") from None
                        secs.append(time.perf_counter() - t0)
                        wr.writerow(_csv_row(i, fps, obb))
                        found += obb is not None
                        if writer is None:
                            writer = cv2.VideoWriter(str(video_path), cv2.VideoWriter_fourcc(*"mp4v"), fps,
                                                     (frame.shape[1], frame.shape[0]))
                        writer.write(draw_obb(frame.copy(), obb))
                        n += 1
                        if bar is not None:
                            bar(i + 1, count, {"detected": found})
            finally:
                if writer is not None:
                    writer.release()     # before the move: the file is complete
    finally:
        if bar is not None:
            bar.close()
    return n, found, secs
