"""Training end to end: a tiny run on an exported folder, through the command line, lowers the loss."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import torch

from ravs_joint.perception.augment import FolderSource, locator_example
from ravs_joint.perception.dataset import open_dataset
from ravs_joint.perception.training import TrainParams, train
from ravs_joint.perception.weights_io import load_weights


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", "import sys; from ravs_joint.cli import main; sys.exit(main())", *args],
                          capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("usb")
    p = cli("dataset", "export", "--task", "usb", "--scene", "clutter", "--n", "12", "--cameras", "d435", "--out",
            str(out), "--quiet", "--seed", "4")
    assert p.returncode == 0, p.stderr
    return out


def test_export_writes_images_and_labels(folder):
    ds = open_dataset(folder)
    assert len(ds.images) == 12 and len(ds.train) == 9 and len(ds.val) == 3
    img, labels = ds.load(0)
    assert img.shape == (480, 640, 3) and len(labels) == 1
    assert 0 < labels[0].cx < 640 and labels[0].w > labels[0].h > 5


def test_export_takes_a_task_file_with_one_working_distance(tmp_path):
    """Failed before (a TypeError, exit 1): a scalar ``working_distance`` in a task file."""
    import yaml
    from ravs_joint.config import CONFIG_DIR
    cfg = yaml.safe_load((CONFIG_DIR / "tasks" / "dsub.yaml").read_text())
    cfg["working_distance"] = 0.3
    task = tmp_path / "that.yaml"
    task.write_text(yaml.safe_dump(cfg))
    p = cli("dataset", "export", "--task", str(task), "--scene", "normal", "--n", "2", "--cameras", "d435", "--out",
            str(tmp_path / "out"), "--quiet")
    assert p.returncode == 0, p.stderr
    assert len(open_dataset(tmp_path / "out").images) == 2


def test_loss_falls_on_a_new_object(folder):
    """From scratch, 12 images of the USB stick (never seen by the shipped weights)."""
    ds = open_dataset(folder)
    imgs, labs = zip(*(ds.load(i) for i in ds.train))
    torch.manual_seed(0)
    _, _, hist = train(FolderSource(list(imgs), list(labs)), TrainParams(epochs=6, batch=4, steps_per_epoch=3, threads=2))
    assert all(np.isfinite(hist))
    assert np.mean(hist[-2:]) < 0.6 * hist[0], hist


def test_locator_augmentation_keeps_labels_on_the_object(folder):
    ds = open_dataset(folder)
    img, labels = ds.load(0)
    rng = np.random.default_rng(0)
    for _ in range(5):
        inp, targets = locator_example(img, labels, rng)
        (u, v, phi, w, h), = targets
        assert inp.shape == (96, 128, 3)
        assert w / h == pytest.approx(labels[0].w / labels[0].h, rel=1e-6)


def test_train_command_end_to_end(folder, tmp_path):
    out = tmp_path / "usb.pt"
    p = cli("train", "--data", str(folder), "--out", str(out), "--epochs", "3", "--batch", "4", "--quiet", "--task", "usb",
            "--threads", "2")
    assert p.returncode == 0, p.stderr
    assert "validation (3 images;" in p.stdout and "mAP50-95" in p.stdout
    loc, ref, meta = load_weights(out)
    assert meta["task"] == "usb" and meta["train_images"] == 9 and len(meta["loss_history"]) == 3
    assert out.stat().st_size < 2_000_000
    # the weights load as a detector and run on the folder
    js = tmp_path / "eval.json"
    p = cli("eval-detector", "--model", str(out), "--data", str(folder), "--json", str(js))
    assert p.returncode == 0, p.stderr
    assert json.loads(js.read_text())["images"] == 12
    p = cli("detect", "--images", str(folder / "images"), "--model", str(out), "--out", str(tmp_path / "det"), "--quiet")
    assert p.returncode == 0, p.stderr
    rows = (tmp_path / "det" / "detections.csv").read_text().splitlines()
    assert rows[0] == "frame,t_s,cx,cy,w,h,angle_deg,score" and len(rows) == 13
    assert (tmp_path / "det" / "annotated.mp4").stat().st_size > 1000


@pytest.mark.parametrize("args, needle", [
    (["train", "--data", "/nonexistent", "--out", "x.pt"], "no images/ folder"),
    (["train", "--data", "FOLDER", "--out", "x.pt", "--epochs", "0"], "--epochs"),
    (["train", "--data", "FOLDER", "--out", "x.pt", "--init", "nosuchtask"], "--init nosuchtask"),
    (["eval-detector", "--model", "nosuch", "--data", "FOLDER"], "--model nosuch"),
    (["eval-detector", "--model", "/tmp/missing.pt", "--data", "FOLDER"], "no such file"),
    (["detect", "--video", "/nonexistent.mp4", "--model", "dsub", "--out", "OUT"], "no such file"),
    (["detect", "--images", "/nonexistent", "--model", "dsub", "--out", "OUT"], "no images there"),
    (["dataset", "export", "--task", "dsub", "--n", "0", "--out", "OUT"], "--n"),
    (["dataset", "export", "--task", "nosuch", "--n", "2", "--out", "OUT"], "unknown task"),
    (["dataset", "export", "--task", "dsub", "--scene", "busy", "--n", "2", "--out", "OUT"], "--scene"),
])
def test_bad_input_is_one_line(folder, tmp_path, args, needle):
    p = cli(*[str(folder) if a == "FOLDER" else str(tmp_path / "o") if a == "OUT" else
              str(tmp_path / a) if a == "x.pt" else a for a in args])
    assert p.returncode == 2, (p.returncode, p.stderr)
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert "Traceback" not in p.stderr and len(lines) == 1 and needle in lines[0], p.stderr


def test_detect_on_a_video_file(tmp_path):
    """OpenCV footage in, one CSV row per frame and an annotated video out (shipped dsub weights)."""
    import cv2
    from test_perception import views
    clip = tmp_path / "clip.mp4"
    frames = [img for img, _ in views("dsub", "d435", 8, "clutter", seed=5)]
    vw = cv2.VideoWriter(str(clip), cv2.VideoWriter_fourcc(*"mp4v"), 30.0, (640, 480))
    for f in frames:
        vw.write(f)
    vw.release()
    p = cli("detect", "--video", str(clip), "--model", "dsub", "--out", str(tmp_path / "out"), "--quiet")
    assert p.returncode == 0, p.stderr
    rows = (tmp_path / "out" / "detections.csv").read_text().splitlines()[1:]
    assert len(rows) == 8 and sum(1 for r in rows if r.split(",")[2]) >= 7
    cap = cv2.VideoCapture(str(tmp_path / "out" / "annotated.mp4"))
    assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == 8
