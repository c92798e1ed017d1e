"""Median time of the renderer and of the detectors on one thread, 640x480 (D435) and 2048x1536
(acA2040) frames.

`cnn cold` runs the locator and the refiner until its next pass would move the centre by less than
`detector.cnn.tolerance` (0.75 px; a first frame, or a lost target); `cnn tracking` starts from the
previous detection (every later frame of a sequence), two passes. Timing is noisy
on shared machines: medians over many frames, measured in one run.

    python benchmarks/detector_latency.py [--frames 300] [--tasks dsub,horse] [--cameras d435,aca2040]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from ravs_joint.perception import load_detector
from ravs_joint.sim.datasets import load_cameras, load_task, random_scene, random_view


def frames(task: str, camera: str, n: int, seed: int = 99):
    tv, cam = load_task(task), load_cameras([camera])[0]
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        r, Z = random_scene(tv, cam, rng, "clutter", "large", 0.1)
        v = random_view(r, cam, Z, rng, move=False)
        if v is not None:
            out.append(r.render(cam, v.pose, v.twist, rng))
    return out


def render_times(task: str, camera: str, scene: str, n: int = 100) -> float:
    """Median ms to render one frame of a servo-like sequence (the camera moving, blur on)."""
    import cv2
    cv2.setNumThreads(1)
    tv, cam = load_task(task), load_cameras([camera])[0]
    rng = np.random.default_rng(7)
    ts = []
    for _ in range(4):
        r, Z = random_scene(tv, cam, rng, scene, "large", 0.1)
        v = random_view(r, cam, Z, rng, move=False)
        if v is None:
            continue
        r.render(cam, v.pose)
        for k in range(n // 4):
            twist = np.array([0.02, -0.01, 0, 0, 0, 0.05]) * (k % 3)
            t0 = time.perf_counter()
            r.render(cam, v.pose, twist)
            ts.append(time.perf_counter() - t0)
    return float(np.median(ts) * 1e3)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--frames", type=int, default=300)
    p.add_argument("--tasks", default="dsub,horse")
    p.add_argument("--cameras", default="d435,aca2040")
    a = p.parse_args()
    torch.set_num_threads(1)
    print(f"{'task':6} {'camera':8} {'render normal ms':>17} {'render clutter ms':>18}")
    for task in a.tasks.split(","):
        for camera in a.cameras.split(","):
            print(f"{task:6} {camera:8} {render_times(task, camera, 'normal'):17.2f} {render_times(task, camera, 'clutter'):18.2f}")
    print(f"{'task':6} {'camera':8} {'detector':14} {'median ms':>10} {'p90 ms':>8}")
    for task in a.tasks.split(","):
        for camera in a.cameras.split(","):
            imgs = frames(task, camera, 40)
            for name, kind, kw in (("cnn cold", "cnn", {"track": False}), ("cnn tracking", "cnn", {"track": True}),
                                   ("classical", "classical", {})):
                det = load_detector(kind, task=task, **kw)
                det.detect(imgs[0])      # warm-up (trace, allocations)
                ts = []
                for k in range(a.frames):
                    img = imgs[k % len(imgs)]
                    if kw.get("track"):
                        det.reset()
                        det.detect(img)  # the previous frame's detection, then time the next
                    elif hasattr(det, "reset"):
                        det.reset()
                    t0 = time.perf_counter()
                    det.detect(img)
                    ts.append(time.perf_counter() - t0)
                print(f"{task:6} {camera:8} {name:14} {np.median(ts) * 1e3:10.2f} {np.percentile(ts, 90) * 1e3:8.2f}")


if __name__ == "__main__":
    main()
