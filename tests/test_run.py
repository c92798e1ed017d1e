"""``ravs-joint run``: the dry run (--driver sim --camera-source render) on the wall clock writes
servo's files and converges like servo; a replay of rendered frames drives it; the registry
refuses what this build has not in one line.

The wall-clock runs here judge outputs and convergence, never times: their deadline trigger is
set out of reach (the machine is shared and its load is not the test's), and the watchdog's
triggers are tested on a manual clock in test_watchdog.py.
"""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from conftest import NO_DEADLINE
from ravs_joint.cli import main
from ravs_joint.core.watchdog import Halt
from ravs_joint.errors import ConfigError
from ravs_joint.experiments.bench import row_from_run
from ravs_joint.planning.limits import RATIO_TOLERANCE
from ravs_joint.realtime.clock import ManualClock
from ravs_joint.realtime.frames import InlineFeed
from ravs_joint.realtime.registry import DRIVERS, SOURCES, parse_choice
from ravs_joint.realtime.run import resolve_run_config, run_command
from ravs_joint.sim.run import build_run, resolve_config, simulate_built
from ravs_joint.sources import FrameRecorder

ARGS = ["--robot", "ur5e", "--initial", "large", "--index", "3", "--duration", "3.5"]


@pytest.fixture(scope="module")
def servo_and_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("run")
    assert main(["servo", *ARGS, "--out", str(root / "servo"), "--quiet"]) == 0
    assert main(["run", "--driver", "sim", "--camera-source", "render", *ARGS, *NO_DEADLINE,
                 "--out", str(root / "run"), "--quiet"]) == 0
    return root


def test_dry_run_writes_servos_files_and_converges_like_servo(servo_and_run):
    root = servo_and_run
    servo, run = (json.loads((root / d / "run.json").read_text()) for d in ("servo", "run"))
    assert set(servo) <= set(run), set(servo) - set(run)
    assert run["ended"] == "completed" and run["watchdog_trip"] is None
    assert servo["converged"] and run["converged"]
    for k in ("dx_mm", "dy_mm"):
        assert abs(run["final_error"][k] - servo["final_error"][k]) < 0.3
    assert abs(run["final_error"]["dphi_deg"] - servo["final_error"]["dphi_deg"]) < 0.2
    lim = 1.0 + RATIO_TOLERANCE
    assert all(run["limit_ratios"][k] <= lim for k in ("velocity", "acceleration", "jerk")) and run["position_limit_ok"]
    assert run["realtime"]["driver"] == "sim" and run["watchdog"]["frame_timeout"] == 2    # the configuration
    rt = run["realtime_loop"]
    assert rt["driver"] == "sim" and rt["camera_source"] == "render"
    assert set(rt["timing"]["period_error_ms"]) == {"p50", "p99", "max"} and rt["timing"]["missed_deadlines"] >= 0
    # the duration's ticks, and the stop if the arm was still commanded to move at the end (here the
    # last millionths of the held height and tilt corrections: one zero row)
    stop = rt["final_stop"]
    assert stop["reason"] in (None, "duration")
    assert rt["timing"]["ticks"] == round(3.5 / 0.002) + 1 + stop["ticks"] and rt["frames"]["grabbed"] > 100
    # trajectory.npz: servo's arrays, plain, one row per tick
    with np.load(root / "servo" / "trajectory.npz", allow_pickle=False) as s, \
            np.load(root / "run" / "trajectory.npz", allow_pickle=False) as r:
        assert set(s.files) == set(r.files)
        assert r["q"].shape == (rt["timing"]["ticks"], 6) and r["err"].shape == (rt["timing"]["ticks"], 4)
        assert np.allclose(np.diff(r["t"]), 0.002)
    # the readers of servo's files take these
    job = SimpleNamespace(system="ur5e_d435", robot="ur5e", camera="d435", task="dsub", scene="normal", initial="large",
                          index=3, planner="joint", detector="oracle", rel_dir="run")
    assert row_from_run(job, run)["converged"] is True
    from ravs_joint.experiments.plots.per_run import run_progression
    assert run_progression(root, "run", root / "plots").is_file()


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """The frames of a classical servo run (UR5e, dsub, small error #2), as a PNG folder with timestamps."""
    folder = tmp_path_factory.mktemp("rec") / "frames"
    cfg = resolve_config(robot="ur5e", initial="small", index=2, detector="classical", duration=2.6)
    rec = FrameRecorder(folder, fps=60.0)
    res = simulate_built(build_run(cfg), frame_sink=rec.on_frame)
    rec.close()
    return folder, res


def test_replay_of_rendered_frames_drives_the_run(recording):
    folder, recorded = recording
    cfg = resolve_run_config(camera_source=f"replay:{folder}", robot="ur5e", initial="small", index=2,
                             detector="classical", duration=2.5)
    summary, res, rec = run_command(cfg, None, clock=ManualClock(), feed_type=InlineFeed)
    assert summary["ended"] == "completed" and rec.trip is None
    assert rec.frames["grabbed"] == 151 and rec.frames["skipped"] == 0     # every frame to 2.5 s at 60 fps, on time
    # the same images drive the same motion: the arm ends where the recorded run's arm was
    k = int(np.searchsorted(recorded.t, 2.5 - 1e-9))
    assert np.max(np.abs(res.q[-1] - recorded.q[k])) < 1e-3
    assert summary["final_error"]["px"] < 1.5


def test_replay_that_ends_stops_the_arm(recording):
    folder, _ = recording
    cfg = resolve_run_config(camera_source=f"replay:{folder}", robot="ur5e", initial="small", index=2,
                             detector="classical", duration=4.0)
    summary, res, rec = run_command(cfg, None, clock=ManualClock(), feed_type=InlineFeed)
    assert summary["ended"] == "watchdog" and rec.trip.halt is Halt.FRAMES_STOPPED
    assert summary["watchdog_trip"]["status"] == "FRAMES_STOPPED" and summary["watchdog_trip"]["code"] == 12
    assert rec.frames["stream_ended"] and np.all(res.qd_cmd[-1] == 0.0)


def test_registry_parses_and_refuses_in_one_line(tmp_path, capsys, monkeypatch):
    assert parse_choice("ur:10.0.0.2", DRIVERS, "--driver").arg == "10.0.0.2"
    assert parse_choice("replay:/a:b/c", SOURCES, "--camera-source").arg == "/a:b/c"
    assert parse_choice("realsense", SOURCES, "--camera-source").arg is None
    assert parse_choice("basler:4010", SOURCES, "--camera-source").arg == "4010"
    for text, reg in (("ur", DRIVERS), ("sim:x", DRIVERS), ("webcam", SOURCES), ("replay", SOURCES)):
        with pytest.raises(ConfigError):
            parse_choice(text, reg, "--x")
    # a kind whose module is missing from a build (its SDK not installed) is refused before anything is built
    from ravs_joint.realtime.registry import Entry, factory_of
    monkeypatch.setitem(DRIVERS, "mujoco", Entry("ravs_joint.no_such_module:realtime_driver"))
    assert main(["run", "--robot", "ur5e", "--driver", "mujoco", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not available in this build" in err[0] and "no_such_module" in err[0], err
    monkeypatch.undo()
    # ur, realsense, basler and mujoco are (tests/test_ur_driver.py, tests/test_sources_sdk.py and
    # tests/test_mujoco.py run them through run)
    for text, reg, opt in (("ur:10.0.0.2", DRIVERS, "--driver"), ("realsense", SOURCES, "--camera-source"),
                           ("basler:4010", SOURCES, "--camera-source"), ("mujoco", DRIVERS, "--driver"),
                           ("mujoco", SOURCES, "--camera-source")):
        assert callable(factory_of(parse_choice(text, reg, opt), reg, opt))     # in this build (the SDKs load lazily)
    assert not (tmp_path / "x").exists()
    assert main(["run", "--robot", "ur5e", "--camera-source", f"replay:{tmp_path}", "--out", str(tmp_path / "x")]) == 2
    assert "give --detector classical or cnn" in capsys.readouterr().err
    assert main(["run", "--robot", "ur5e", "--set", "watchdog.frame_timout=1", "--out", str(tmp_path / "x")]) == 2
    assert "watchdog.frame_timout" in capsys.readouterr().err
