"""Train on 200 labelled images of an object the shipped weights never saw (the USB stick), and
measure on held-out images of it (issue 3 acceptance: centre median ≤ 1 px, angle median ≤ 1°,
within 15 minutes on 2 cores).

It runs exactly what a user would: `ravs-joint dataset export` (200 images, clutter, both
cameras), `ravs-joint train` with the paper's defaults (75/25 split, 100 epochs, batch 16,
lr 0.01), then `ravs-joint eval-detector` on 200 further images of a different seed.

    python benchmarks/train_new_object.py [--init dsub] [--out runs/usb]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path


def sh(*args: str) -> None:
    print("$ ravs-joint " + " ".join(args), flush=True)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "ravs_joint.cli", *args], check=True)
    print(f"  ({time.perf_counter() - t0:.0f} s)", flush=True)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--out", default="runs/usb")
    p.add_argument("--init", default=None, help="start from these shipped weights (e.g. dsub); default from scratch")
    p.add_argument("--n", type=int, default=200)
    p.add_argument("--epochs", type=int, default=100)
    a = p.parse_args()
    out = Path(a.out)
    if not (out / "train" / "images").is_dir():
        sh("dataset", "export", "--task", "usb", "--scene", "clutter", "--n", str(a.n), "--out", str(out / "train"),
           "--seed", "101", "--quiet")
    if not (out / "test" / "images").is_dir():
        sh("dataset", "export", "--task", "usb", "--scene", "clutter", "--n", "200", "--initial", "large",
           "--out", str(out / "test"), "--seed", "202", "--quiet")
    name = f"usb_{a.init or 'scratch'}.pt"
    args = ["train", "--data", str(out / "train"), "--out", str(out / name), "--epochs", str(a.epochs), "--task", "usb"]
    if a.init:
        args += ["--init", a.init]
    sh(*args)
    sh("eval-detector", "--model", str(out / name), "--data", str(out / "test"), "--json", str(out / f"{name}.json"))


if __name__ == "__main__":
    main()
