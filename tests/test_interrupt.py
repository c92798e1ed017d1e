"""Files are never stale or broken (issue 14, point 3): a servo run interrupted by SIGINT or
SIGTERM, or ended by an internal error, still writes run.json (saying how it ended) and
trajectory.npz, its video plays, and ``--out`` into a folder of an earlier run replaces that run
whole."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from ravs_joint.cli import main
from ravs_joint.core.servo import ServoCore
from ravs_joint.interrupt import stop_on_signals
from ravs_joint.outdir import partial_path, replacing
from ravs_joint.sim.run import build_run, resolve_config, run_servo, simulate_built

ROOT = Path(__file__).resolve().parents[1]
SERVO = ["servo", "--robot", "ur5e", "--detector", "oracle"]


def video_frames(path: Path) -> int:
    """The frames OpenCV reads from ``path`` one by one (0 when it cannot open it)."""
    cap = cv2.VideoCapture(str(path))
    n = 0
    while cap.read()[0]:
        n += 1
    cap.release()
    return n


def run_json(out: Path) -> dict:
    return json.loads((out / "run.json").read_text())


def assert_trajectory_matches(out: Path, doc: dict) -> np.lib.npyio.NpzFile:
    """trajectory.npz loads and holds one row per tick up to run.json's ``t_reached``."""
    traj = np.load(out / "trajectory.npz", allow_pickle=False)
    t, T_R = traj["t"], float(traj["T_R"])
    assert len(t) == int(round(doc["t_reached"] / T_R)) + 1 and t[-1] == pytest.approx(doc["t_reached"])
    assert traj["q"].shape[0] == traj["qd_cmd"].shape[0] == traj["err"].shape[0] == len(t)
    return traj


def start_servo(out: Path) -> subprocess.Popen:
    """The CLI servoing for 60 s with a video, in a subprocess, once its loop has written a frame."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}
    proc = subprocess.Popen([sys.executable, "-m", "ravs_joint.cli", *SERVO, "--duration", "60", "--video", "--out", str(out)],
                            env=env, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    marker, deadline = partial_path(out / "video.mp4"), time.monotonic() + 120
    while not marker.exists():   # the video's first frame: the loop runs and the handlers are in
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            pytest.fail(f"the run did not start: {proc.communicate()}")
        time.sleep(0.05)
    time.sleep(0.3)   # a few simulated seconds more: an interruption in the middle of the run
    return proc


@pytest.mark.parametrize("sig, status", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_ends_the_run_with_its_status_one_line_and_every_file(tmp_path, sig, status):
    out = tmp_path / "out"
    proc = start_servo(out)
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == status, (proc.returncode, stderr)
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    doc = run_json(out)
    assert doc["ended"] == "interrupted" and doc["signal"] == sig.name and 0 <= doc["t_reached"] < 60, doc
    assert lines[0] == (f"ravs-joint servo: interrupted by {sig.name} at t = {doc['t_reached']:.2f} s of 60 s: "
                        f"wrote {out / 'run.json'} (ended: interrupted), trajectory.npz and video.mp4"), lines[0]
    assert stdout == ""
    assert_trajectory_matches(out, doc)
    frames = video_frames(out / "video.mp4")
    assert abs(frames - (int(doc["t_reached"] * doc["camera"]["fps"] + 1e-9) + 1)) <= 1, "a frame per capture"
    assert sorted(p.name for p in out.iterdir()) == ["run.json", "trajectory.npz", "video.mp4"], "no temporary file left"


def test_the_handlers_are_restored_after_the_block(tmp_path):
    def mine(signum, frame):
        raise AssertionError("not during the block")
    previous = signal.signal(signal.SIGTERM, mine)
    try:
        with stop_on_signals() as stop:
            assert not stop()
            os.kill(os.getpid(), signal.SIGTERM)
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.01)
            assert stop() and stop.name == "SIGTERM" and stop.exit_status == 143, "the first signal counts"
        assert signal.getsignal(signal.SIGTERM) is mine and signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGTERM, previous)


def test_a_stop_ends_the_loop_at_that_tick(ur5e):
    built = build_run(resolve_config(robot="ur5e", duration=1.0), ur5e)
    asked = []

    def stop() -> bool:
        asked.append(1)
        return len(asked) == 40
    res = simulate_built(built, stop=stop)
    T_R = built.spec.sim.T_R
    assert len(res.t) == 40 and res.t[-1] == pytest.approx(39 * T_R)
    assert res.q.shape[0] == res.qd_cmd.shape[0] == res.twist_cmd.shape[0] == res.err.shape[0] == 40


def fail_at(monkeypatch: pytest.MonkeyPatch, tick: int, exc: BaseException) -> None:
    """ServoCore.command raises ``exc`` at its ``tick``-th call (0-based) of every run."""
    command, calls = ServoCore.command, []

    def failing(self, t, q, qd):
        calls.append(t)
        if len(calls) == tick + 1:
            raise exc
        return command(self, t, q, qd)
    monkeypatch.setattr(ServoCore, "command", failing)


def test_an_internal_error_writes_the_run_so_far_then_goes_on(tmp_path, monkeypatch):
    fail_at(monkeypatch, 150, RuntimeError("planner bug"))
    out, before = tmp_path / "out", signal.getsignal(signal.SIGTERM)
    with pytest.raises(RuntimeError, match="planner bug"):
        run_servo(resolve_config(robot="ur5e", duration=1.0), out, video=out / "video.mp4", interruptible=True)
    doc = run_json(out)
    assert doc["ended"] == "error" and doc["error"] == "RuntimeError('planner bug')", doc
    assert doc["t_reached"] == pytest.approx(149 * doc["sim"]["T_R"]) and "final_error" in doc
    assert_trajectory_matches(out, doc)
    assert video_frames(out / "video.mp4") > 0
    assert signal.getsignal(signal.SIGTERM) is before, "the handlers are restored on an error too"


def test_an_internal_error_is_exit_1_with_its_traceback(tmp_path, monkeypatch, capsys):
    fail_at(monkeypatch, 0, RuntimeError("planner bug"))
    out = tmp_path / "out"
    assert main([*SERVO, "--duration", "0.2", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "Traceback" in err
    assert err.startswith(f"ravs-joint servo: internal error (a bug, its traceback below): wrote {out / 'run.json'} (ended: error)"), err
    doc = run_json(out)
    assert doc["ended"] == "error" and doc["t_reached"] is None and "final_error" not in doc, "not one tick done"
    assert np.load(out / "trajectory.npz")["t"].shape == (0,)


def test_a_keyboard_interrupt_in_library_use_writes_the_run_then_goes_on(tmp_path, monkeypatch):
    fail_at(monkeypatch, 100, KeyboardInterrupt())
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        run_servo(resolve_config(robot="ur5e", duration=1.0), out)
    doc = run_json(out)
    assert doc["ended"] == "interrupted" and doc["signal"] == "SIGINT", doc
    assert_trajectory_matches(out, doc)


def test_a_completed_run_says_so(tmp_path):
    summary, res = run_servo(resolve_config(robot="ur5e", duration=0.2), tmp_path)
    doc = run_json(tmp_path)
    assert doc["ended"] == summary["ended"] == "completed" and "signal" not in doc and "error" not in doc
    assert doc["t_reached"] == pytest.approx(0.2)


def test_out_into_an_earlier_run_replaces_it_whole(tmp_path, capsys):
    out = tmp_path / "out"
    assert main([*SERVO, "--duration", "0.3", "--video", "--out", str(out), "--quiet"]) == 0
    (out / "notes.txt").write_text("mine")
    assert (out / "video.mp4").is_file()
    assert main([*SERVO, "--duration", "0.2", "--out", str(out), "--quiet"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "run.json", "trajectory.npz"]
    assert run_json(out)["sim"]["duration"] == 0.2 and (out / "notes.txt").read_text() == "mine"
    with pytest.raises(SystemExit):
        main(["servo", "--help"])
    assert "replaced whole" in " ".join(capsys.readouterr().out.split())


def test_a_file_is_replaced_only_when_complete(tmp_path):
    path = tmp_path / "run.json"
    path.write_text("old")
    with pytest.raises(OSError):
        with replacing(path) as tmp:
            tmp.write_text("half")
            raise OSError("disk full")
    assert path.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["run.json"]
    with replacing(path) as tmp:
        tmp.write_text("new")
    assert path.read_text() == "new" and sorted(p.name for p in tmp_path.iterdir()) == ["run.json"]


def test_a_refused_detect_in_an_existing_folder_leaves_no_half_written_csv(tmp_path, capsys, monkeypatch):
    import ravs_joint.experiments.detection as detection
    from ravs_joint.errors import ImageError

    class Refuses:
        calls = 0

        def detect(self, image):
            Refuses.calls += 1
            if Refuses.calls == 3:
                raise ImageError("not a BGR image")
            return None
    monkeypatch.setattr(detection, "make_detector", lambda *a, **k: Refuses())
    images = tmp_path / "imgs"
    images.mkdir()
    for i in range(5):
        cv2.imwrite(str(images / f"{i:03d}.png"), np.full((48, 64, 3), 40 * i, np.uint8))
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    code = main(["detect", "--images", str(images), "--model", "classical", "--task", "dsub", "--out", str(out), "--quiet"])
    assert code == 2 and "frame 2" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]


def test_an_interrupted_detect_leaves_no_half_written_files(tmp_path, monkeypatch):
    """Ctrl-C in the middle of ``detect`` left a detections.csv of the frames done and an
    unfinished annotated.mp4; now both are written under temporary names, removed on the
    interruption."""
    import ravs_joint.experiments.detection as detection

    class Interrupted:
        calls = 0

        def detect(self, image):
            Interrupted.calls += 1
            if Interrupted.calls == 3:
                raise KeyboardInterrupt
            return None
    images = tmp_path / "imgs"
    images.mkdir()
    for i in range(5):
        cv2.imwrite(str(images / f"{i:03d}.png"), np.full((48, 64, 3), 40 * i, np.uint8))
    out = tmp_path / "out"
    monkeypatch.setattr(detection, "make_detector", lambda *a, **k: Interrupted())
    with pytest.raises(KeyboardInterrupt):
        detection.detect_media("classical", str(out), images=str(images), task="dsub", quiet=True)
    assert not any(p.name.endswith((".csv", ".mp4")) for p in out.iterdir()), sorted(p.name for p in out.iterdir())
