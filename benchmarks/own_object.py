"""Side by side on a user's own object (issue 16, point 3): the project's detector (``cnn``) and an
Ultralytics YOLO-OBB model (``yolo``), each trained on the same 200 images of an object the
shipped weights never saw and evaluated on the same 100 held-out images.

Per object (``usb``, ``L``, ``T``), ``benchmarks/own_object_data.py`` (an independent renderer:
textured tables, one target, five distractors, YOLO-OBB labels) writes the training images
(``--seed-train``) and the held-out images (``--seed-test``). Then, as a user would:

    ravs-joint train --data TRAIN --out OUT/cnn_<obj>.pt                 # its defaults
    ravs-joint train --backend yolo --data TRAIN --out OUT/yolo_<obj>.pt  # when ultralytics is importable

(timed, in a subprocess), and every model is run through the public API, one torch thread,
``reset()`` then ``detect(img)`` on each held-out image (no tracking). The figures are computed
here from the per-image errors:

- detection rate: share of images where the detector returned a box (whatever object);
- centre error (px) and angle error (deg) median and p95 over the images with a box; the angle
  error is taken modulo pi for every object: an OBB angle only has period pi (the label of an L
  or a T, a box, cannot tell its two ends apart either);
- images off by > 3 px: a miss, or a box whose centre is > 3 px from the label's (a wrong object
  counts here), "of N";
- correct (IoU >= 0.5) as an extra figure, training minutes, one-thread latency median (ms) of
  ``detect`` at 640x480.

Writes OUT/results.json, OUT/table.md and OUT/errors_<detector>_<obj>.csv (one row per image, to
inspect the gross errors); ``--skip-train`` reuses existing model files.

    python benchmarks/own_object.py [--objects usb,L,T] [--n-train 200] [--n-test 100] [--epochs E]
        [--out runs/own_object] [--skip-train] [--backends cnn,yolo]
"""

from __future__ import annotations

import argparse
import csv
import importlib.util
import json
import math
import shlex
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import own_object_data as ood  # noqa: E402

OFF_PX = 3.0
COLUMNS = ["detection rate", "centre error median", "centre p95", "angle median", "angle p95",
           "images off by > 3 px", "correct (IoU >= 0.5)", "training minutes", "latency median (1 thread, 640x480)"]


def ensure_data(obj: str, n: int, seed: int, out: Path) -> Path:
    """The dataset folder of (obj, n, seed), written unless it is already there."""
    stamp = out / "own_object_data.json"
    want = {"object": obj, "n": n, "seed": seed}
    if stamp.is_file() and json.loads(stamp.read_text()) == want:
        return out
    t0 = time.perf_counter()
    if (out / "images").is_dir():      # stale: other settings
        for sub in ("images", "labels"):
            for f in (out / sub).glob("*"):
                f.unlink()
    ood.write_dataset(obj, n, seed, out, quiet=True)
    stamp.write_text(json.dumps(want))
    print(f"  data {out}: {n} images of '{obj}' (seed {seed}) in {time.perf_counter() - t0:.0f} s", flush=True)
    return out


def cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "ravs_joint.cli", *args]


def train_has_backend() -> bool:
    r = subprocess.run(cli("train", "--help"), capture_output=True, text=True)
    return "--backend" in r.stdout


def train(backend: str, data: Path, model: Path, epochs: int | None, threads: int | None, log: Path,
          extra: list[str] | None = None) -> float | None:
    """Train ``backend`` on ``data`` into ``model`` (its defaults but ``--epochs`` and the ``extra``
    options); minutes, or None."""
    args = ["train"] + (["--backend", backend] if backend != "cnn" else []) + ["--data", str(data), "--out", str(model)]
    if epochs is not None:
        args += ["--epochs", str(epochs)]
    args += list(extra or [])
    if threads is not None:
        args += ["--threads", str(threads)]
    print("$ ravs-joint " + " ".join(args), flush=True)
    t0 = time.perf_counter()
    with open(log, "w") as f:
        p = subprocess.Popen(cli(*args), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        for line in p.stdout:
            f.write(line)
            f.flush()
            if not line.startswith("\r"):
                print("  | " + line.rstrip(), flush=True)
        rc = p.wait()
    minutes = (time.perf_counter() - t0) / 60.0
    if rc != 0 or not model.is_file():
        print(f"  training {backend} failed (exit {rc}); see {log}", flush=True)
        return None
    print(f"  ({minutes:.1f} min)", flush=True)
    return minutes


def make(backend: str, model: Path):
    """The detector of a model file through the public API, one thread."""
    from ravs_joint.perception import load_detector
    if backend == "cnn":
        return load_detector("cnn", weights=str(model), threads=1)
    try:
        return load_detector(backend, weights=str(model), threads=1)
    except Exception as first:  # noqa: BLE001 - the eval path may know the model file instead
        from ravs_joint.experiments.detection import make_detector
        try:
            return make_detector(str(model))
        except Exception:  # noqa: BLE001
            raise first from None


def evaluate(det, data: Path) -> list[dict]:
    """One row per held-out image: the label, the detection and its errors, the latency."""
    import cv2
    from ravs_joint.perception.dataset import read_label
    from ravs_joint.perception.metrics import obb_iou
    rows = []
    files = sorted((data / "images").glob("*.png"))
    warm = cv2.imread(str(files[0]))
    det.reset()
    det.detect(warm)                     # the first call builds what is cached
    for f in files:
        img = cv2.imread(str(f), cv2.IMREAD_COLOR)
        truth = read_label(data / "labels" / (f.stem + ".txt"), img.shape[1], img.shape[0])[0]
        det.reset()
        t0 = time.perf_counter()
        d = det.detect(img)
        ms = (time.perf_counter() - t0) * 1e3
        row = {"image": f.name, "cx": truth.cx, "cy": truth.cy, "w": truth.w, "h": truth.h,
               "angle_deg": math.degrees(truth.angle), "detected": d is not None, "latency_ms": ms}
        if d is not None:
            da = (d.angle - truth.angle + 0.5 * math.pi) % math.pi - 0.5 * math.pi
            row.update(det_cx=d.cx, det_cy=d.cy, det_w=d.w, det_h=d.h, det_angle_deg=math.degrees(d.angle),
                       score=d.score, centre_err_px=float(math.hypot(d.cx - truth.cx, d.cy - truth.cy)),
                       angle_err_deg=abs(math.degrees(da)), iou=float(obb_iou(truth, d)))
        rows.append(row)
    return rows


def figures(rows: list[dict], minutes: float | None) -> dict:
    n = len(rows)
    hit = [r for r in rows if r["detected"]]
    ce = np.array([r["centre_err_px"] for r in hit])
    ae = np.array([r["angle_err_deg"] for r in hit])
    q = lambda v, p: float(np.percentile(v, p)) if len(v) else None  # noqa: E731
    off = sum(1 for r in rows if not r["detected"] or r["centre_err_px"] > OFF_PX)
    return {"images": n, "detection_rate": len(hit) / n if n else None,
            "centre_px_median": q(ce, 50), "centre_px_p95": q(ce, 95),
            "angle_deg_median": q(ae, 50), "angle_deg_p95": q(ae, 95),
            "off_3px": off, "correct_iou50": sum(1 for r in hit if r["iou"] >= 0.5),
            "centre_px_max": float(ce.max()) if len(ce) else None,
            "training_minutes": minutes,
            "latency_ms_median": float(np.median([r["latency_ms"] for r in rows])) if rows else None}


def fmt(v, spec: str, unit: str = "") -> str:
    return "—" if v is None else f"{v:{spec}}{unit}"


def table_md(results: dict) -> str:
    lines = ["| object | detector | " + " | ".join(COLUMNS) + " |", "|---|---|" + "---|" * len(COLUMNS)]
    for obj, per in results["objects"].items():
        for backend, r in per.items():
            if "skipped" in r:
                lines.append(f"| {obj} | {backend} | skipped: {r['skipped']} |" + " |" * (len(COLUMNS) - 1))
                continue
            f = r["figures"]
            lines.append(" | ".join([
                f"| {obj}", backend, fmt(f["detection_rate"], ".3f"), fmt(f["centre_px_median"], ".2f", " px"),
                fmt(f["centre_px_p95"], ".2f", " px"), fmt(f["angle_deg_median"], ".2f", "°"),
                fmt(f["angle_deg_p95"], ".2f", "°"), f"{f['off_3px']} of {f['images']}",
                f"{f['correct_iou50']} of {f['images']}", fmt(f["training_minutes"], ".1f"),
                fmt(f["latency_ms_median"], ".1f", " ms")]) + " |")
    return "\n".join(lines) + "\n"


def write_csv(rows: list[dict], path: Path) -> None:
    keys = ["image", "detected", "centre_err_px", "angle_err_deg", "iou", "cx", "cy", "w", "h", "angle_deg",
            "det_cx", "det_cy", "det_w", "det_h", "det_angle_deg", "score", "latency_ms"]
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{r[k]:.4f}" if isinstance(r.get(k), float) else r.get(k, "")) for k in keys})


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--objects", default="usb,L,T", help="comma-separated: usb, L, T (default all three)")
    p.add_argument("--backends", default="cnn,yolo", help="comma-separated: cnn, yolo (default both)")
    p.add_argument("--yolo-args", default="", help="more options for train --backend yolo, e.g. \"--epochs 30 --imgsz 320\"")
    p.add_argument("--n-train", type=int, default=200)
    p.add_argument("--n-test", type=int, default=100)
    p.add_argument("--seed-train", type=int, default=1601)
    p.add_argument("--seed-test", type=int, default=1602)
    p.add_argument("--epochs", type=int, default=None, help="passed to train (default: train's own default)")
    p.add_argument("--threads", type=int, default=None, help="passed to train (default: train's own default)")
    p.add_argument("--out", default="runs/own_object")
    p.add_argument("--skip-train", action="store_true", help="reuse existing model files (train only missing ones)")
    a = p.parse_args(argv)
    objects = [o.strip() for o in a.objects.split(",") if o.strip()]
    backends = [b.strip() for b in a.backends.split(",") if b.strip()]
    for o in objects:
        if o not in ood.OBJECTS:
            p.error(f"--objects: unknown '{o}' (known: {', '.join(ood.OBJECTS)})")
    for b in backends:
        if b not in ("cnn", "yolo"):
            p.error(f"--backends: unknown '{b}' (known: cnn, yolo)")
    if a.seed_train == a.seed_test:
        p.error("--seed-train and --seed-test must differ (held-out images)")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    import torch
    torch.set_num_threads(1)      # this process evaluates on one thread (not in the environment:
                                  # the training subprocess keeps train's default, all cores)
    yolo_why = None
    if "yolo" in backends:
        if importlib.util.find_spec("ultralytics") is None or subprocess.run(
                [sys.executable, "-c", "import ultralytics"], capture_output=True).returncode != 0:
            yolo_why = "ultralytics is not importable (pip install ravs-joint[yolo])"
        elif not train_has_backend():
            yolo_why = "this ravs-joint train has no --backend option yet"
        if yolo_why:
            print(f"yolo: skipped: {yolo_why}", flush=True)
    results = {"settings": {k: getattr(a, k) for k in ("n_train", "n_test", "seed_train", "seed_test", "epochs")},
               "off_px": OFF_PX, "angle_period": "pi", "objects": {}}
    jpath = out / "results.json"
    for obj in objects:
        print(f"== {obj}", flush=True)
        train_dir = ensure_data(obj, a.n_train, a.seed_train, out / f"data_{obj}_train")
        test_dir = ensure_data(obj, a.n_test, a.seed_test, out / f"data_{obj}_test")
        per = results["objects"].setdefault(obj, {})
        for backend in backends:
            if backend == "yolo" and yolo_why:
                per[backend] = {"skipped": yolo_why}
                continue
            model = out / f"{backend}_{obj}.pt"
            minutes = None
            tfile = out / f"{backend}_{obj}.train.json"
            if a.skip_train and model.is_file():
                print(f"  reusing {model}", flush=True)
                if tfile.is_file():
                    minutes = json.loads(tfile.read_text()).get("minutes")
            else:
                minutes = train(backend, train_dir, model, a.epochs, a.threads, out / f"{backend}_{obj}.train.log",
                                shlex.split(a.yolo_args) if backend == "yolo" else None)
                if minutes is None:
                    per[backend] = {"skipped": f"training failed (see {backend}_{obj}.train.log)"}
                    continue
                tfile.write_text(json.dumps({"minutes": minutes, "epochs": a.epochs, "n_train": a.n_train}))
            try:
                det = make(backend, model)
            except Exception as e:  # noqa: BLE001 - a detector kind not there yet is a skip, said why
                per[backend] = {"skipped": f"cannot load {model.name}: {e}"}
                print(f"  {backend}: skipped: {per[backend]['skipped']}", flush=True)
                continue
            rows = evaluate(det, test_dir)
            write_csv(rows, out / f"errors_{backend}_{obj}.csv")
            f = figures(rows, minutes)
            per[backend] = {"model": str(model), "figures": f}
            worst = sorted((r for r in rows if not r["detected"] or r["centre_err_px"] > OFF_PX),
                           key=lambda r: -r.get("centre_err_px", 1e9))[:5]
            per[backend]["worst"] = [{"image": r["image"], "centre_err_px": r.get("centre_err_px")} for r in worst]
            jpath.write_text(json.dumps(results, indent=2))
    jpath.write_text(json.dumps(results, indent=2))
    md = table_md(results)
    notes = (f"\nHeld-out: {a.n_test} images per object (seed {a.seed_test}); training: {a.n_train} (seed "
             f"{a.seed_train}); errors over the images with a box; angle modulo pi; off = a miss or centre "
             f"> {OFF_PX:g} px.\n")
    (out / "table.md").write_text(md + notes)
    print()
    print(md + notes)
    print(f"wrote {jpath}, {out / 'table.md'}, {out}/errors_*.csv")


if __name__ == "__main__":
    main()
