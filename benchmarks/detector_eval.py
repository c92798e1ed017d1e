"""Held-out rendered test sets and the detectors' figures on them (issue 3 acceptance).

For each task: N images (default 500), clutter, both cameras in turn, the target anywhere within
the large initial error (70 mm, ±25°), working distance ±10 %, a seed unseen in training. Prints
the cnn's figures per task (and per camera), and the classical detector's on the normal scene.

    python benchmarks/detector_eval.py [--tasks dsub,horse] [--n 500] [--out runs/detector_eval]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch

from ravs_joint.experiments.detection import evaluate, export_dataset, format_summary, make_detector
from ravs_joint.perception.dataset import open_dataset


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--tasks", default="dsub,horse")
    p.add_argument("--n", type=int, default=500)
    p.add_argument("--seed", type=int, default=12345)
    p.add_argument("--out", default="runs/detector_eval")
    p.add_argument("--classical-n", type=int, default=200)
    a = p.parse_args()
    torch.set_num_threads(1)
    out = Path(a.out)
    report = {}
    for task in a.tasks.split(","):
        for scene, n, models in (("clutter", a.n, ["cnn"]), ("normal", a.classical_n, ["classical", "cnn"])):
            folder = out / f"{task}_{scene}"
            if not (folder / "images").is_dir() or len(list((folder / "images").iterdir())) != n:
                export_dataset(task, scene, n, str(folder), ["d435", "aca2040"], a.seed, "large", quiet=True)
            ds = open_dataset(folder)
            for model in models:
                det = make_detector(task if model == "cnn" else "classical", task)
                for cam in ("all", "d435", "aca2040"):
                    idx = [i for i, f in enumerate(ds.images) if cam == "all" or f"_{cam}_" in f.name]
                    s = evaluate(det, ds, idx, progress=False).summary()
                    report[f"{task}/{scene}/{model}/{cam}"] = s
                    print(f"== {task} {scene} {model} camera {cam}")
                    print(format_summary(s))
    (out / "figures.json").write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
