"""Bad input on the command line (issue 14): each is exit status 2 with one line naming the file,
field or argument and what would fix it, never a traceback."""

from __future__ import annotations

import io
import random
import re
from pathlib import Path

import pytest
import yaml

from ravs_joint.cli import main
from ravs_joint.config import CONFIG_DIR
from ravs_joint.bars import LOG_SECONDS, progress_bar
from ravs_joint.sim.resolve import resolve_config

from conftest import arm7_args

SHORT = ["--duration", "0.05"]   # a run that is wrongly accepted still ends quickly


def refusal(capsys: pytest.CaptureFixture[str], *args: str) -> str:
    """The one error line of ``ravs-joint ARGS``, which must exit with status 2 and no traceback."""
    code = main([str(a) for a in args])
    err = capsys.readouterr().err
    assert code == 2, (code, err)
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    return lines[0]


def arm7() -> list[str]:
    """``--urdf`` options of the 7-DoF test arm without its limits YAML (no acceleration or jerk limits)."""
    a = arm7_args()
    return ["--urdf", a["urdf"], "--ee-frame", "flange", f"--home-q={a['home_q']}"]


def robot_yaml(tmp_path: Path, **keys: object) -> Path:
    """A robot YAML for the test arm with ``keys`` added (no limits: the arm's are in its limits file)."""
    a = arm7_args()
    path = tmp_path / "arm7.yaml"
    path.write_text(yaml.safe_dump({"name": "arm7", "urdf": a["urdf"], "ee_frame": "flange",
                                    "home_q": [float(x) for x in a["home_q"].split(",")], **keys}))
    return path


# --- 1, 2: files that are not UTF-8 text ---------------------------------------------------

BINARY = {"random bytes": random.Random(14).randbytes(400), "control bytes": bytes(range(32)) * 8}


def _file_args(kind: str, path: Path, tmp_path: Path) -> list[str]:
    if kind == "limits":
        return ["check-robot", *arm7(), "--limits", str(path)]
    if kind == "robot":
        return ["check-robot", "--robot", str(path)]
    return ["servo", "--robot", "ur5e", "--camera", str(path), "--out", str(tmp_path / "out"), *SHORT]


@pytest.mark.parametrize("content", BINARY, ids=list(BINARY))
@pytest.mark.parametrize("kind", ["limits", "robot", "camera"])
def test_a_binary_yaml_file_is_not_text(tmp_path, capsys, kind, content):
    path = tmp_path / f"{kind}.yaml"
    path.write_bytes(BINARY[content])
    line = refusal(capsys, *_file_args(kind, path, tmp_path))
    assert str(path) in line and "not UTF-8 text" in line, line


def test_a_latin1_comment_names_the_file_byte_and_line(tmp_path, capsys):
    path = tmp_path / "limits.yaml"
    text = Path(arm7_args()["limits"]).read_text() + "# café\n"
    path.write_bytes(text.encode("latin-1"))
    offset, line_no = text.encode("latin-1").index(b"\xe9"), text.count("\n")
    line = refusal(capsys, "check-robot", *arm7(), "--limits", str(path))
    assert str(path) in line and "not UTF-8 text" in line, line
    assert f"offset {offset}" in line and f"line {line_no}" in line and "save it as UTF-8" in line, line


def test_a_control_character_in_a_yaml_text_file_is_one_line(tmp_path, capsys):
    path = tmp_path / "limits.yaml"
    text = Path(arm7_args()["limits"]).read_text()
    path.write_text(text + "# a stray \x01 byte\n")
    line = refusal(capsys, "check-robot", *arm7(), "--limits", str(path))
    assert str(path) in line and f"not valid YAML (line {text.count(chr(10)) + 1})" in line and "#x01" in line, line


# --- 3: booleans are true or false -----------------------------------------------------------

@pytest.mark.parametrize("value", ["flase", "maybe", "1"])
def test_set_default_limits_takes_only_a_boolean(tmp_path, capsys, value):
    line = refusal(capsys, "servo", *arm7(), "--set", f"robot.default_limits={value}",
                   "--out", str(tmp_path / "out"), *SHORT)
    assert "robot.default_limits" in line and f"got {yaml.safe_load(value)!r}" in line and "true or false" in line, line


def test_default_limits_in_a_robot_yaml_takes_only_a_boolean(tmp_path, capsys):
    line = refusal(capsys, "check-robot", "--robot", str(robot_yaml(tmp_path, default_limits="maybe")))
    assert "robot.default_limits" in line and "'maybe'" in line, line


@pytest.mark.parametrize("spelling", ["true", "True", "on", "yes"])
def test_yaml_spellings_of_true_opt_in(tmp_path, capsys, spelling):
    path = robot_yaml(tmp_path)
    path.write_text(path.read_text() + f"default_limits: {spelling}\n")
    assert main(["check-robot", "--robot", str(path)]) == 0, capsys.readouterr().err


# --- 4: --index with an explicit --initial -------------------------------------------------

def test_index_with_an_explicit_initial_error_is_refused(tmp_path, capsys):
    line = refusal(capsys, "servo", "--robot", "ur5e", "--initial=10,10,5", "--index", "11",
                   "--out", str(tmp_path / "out"), *SHORT)
    assert "--index 11" in line and "--initial" in line and "small or large" in line, line


def test_the_default_index_goes_with_an_explicit_initial_error():
    assert resolve_config(robot="ur5e", initial="10,10,5", index=0)["initial"]["set"] == "custom"


# --- 5: a folder where a file is expected --------------------------------------------------

def _folder_args(option: str, folder: Path, out: Path) -> list[str]:
    if option == "--limits":
        return ["check-robot", *arm7(), "--limits", str(folder)]
    if option == "--urdf":
        return ["check-robot", "--urdf", str(folder), "--ee-frame", "flange"]
    if option == "--robot":
        return ["check-robot", "--robot", str(folder)]
    if option.startswith("detector."):   # a file given by --set: the cnn's weights, the classical's shape
        detector = "cnn" if option == "detector.weights" else "classical"
        return ["servo", "--robot", "ur5e", "--detector", detector, "--set", f"{option}={folder}",
                "--out", str(out), *SHORT]
    return ["servo", "--robot", "ur5e", option, str(folder), "--out", str(out), *SHORT]


@pytest.mark.parametrize("option", ["--limits", "--urdf", "--robot", "--camera", "--task", "detector.weights",
                                    "detector.classical.shape"])
def test_a_folder_given_for_a_file_is_called_a_folder(tmp_path, capsys, option):
    folder = tmp_path / "somedir"
    folder.mkdir()
    line = refusal(capsys, *_folder_args(option, folder, tmp_path / "out"))
    assert str(folder) in line and "is a folder, not a file" in line, line


# --- 6: the camera's frame rate --------------------------------------------------------------

def _camera(tmp_path: Path, fps: float) -> Path:
    cfg = yaml.safe_load((CONFIG_DIR / "cameras" / "d435.yaml").read_text())
    path = tmp_path / "fast.yaml"
    path.write_text(yaml.safe_dump({**cfg, "name": "fast", "fps": fps}))
    return path


def test_a_frame_rate_above_the_maximum_is_refused_with_its_value(tmp_path, capsys):
    line = refusal(capsys, "servo", "--robot", "ur5e", "--camera", str(_camera(tmp_path, 100000)),
                   "--out", str(tmp_path / "out"), *SHORT)
    assert "camera.fps" in line and "100000" in line and "1000 Hz" in line and "0.0000" not in line, line


def test_a_frame_rate_above_the_controller_rate_names_both_rates(tmp_path, capsys):
    line = refusal(capsys, "servo", "--robot", "ur5e", "--camera", str(_camera(tmp_path, 600)),
                   "--out", str(tmp_path / "out"), *SHORT)   # the UR5e's controller runs at 500 Hz
    assert "camera.fps 600" in line and "500 Hz" in line and "sim.T_R" in line, line


# --- 7: a continuous joint without <limit> -----------------------------------------------------

_LINK = ('<link name="{}"><inertial><mass value="1"/>'
         '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>')
_LIMIT = '<limit lower="-3" upper="3" velocity="2" effort="10"/>'
_URDF = ('<?xml version="1.0"?><robot name="cont3">' + "".join(_LINK.format(n) for n in ("base", "l1", "l2", "l3"))
         + f'<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>{_LIMIT}</joint>'
         + '<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.3 0 0"/>'
         + f'<axis xyz="0 1 0"/>{_LIMIT}</joint>'
         + '<joint name="wrist" type="continuous"><parent link="l2"/><child link="l3"/><origin xyz="0.3 0 0"/>'
         + '<axis xyz="0 0 1"/></joint></robot>')


def test_a_continuous_joint_without_a_limit_tag_asks_for_a_velocity(tmp_path, capsys):
    urdf, limits = tmp_path / "cont3.urdf", tmp_path / "cont3_limits.yaml"
    urdf.write_text(_URDF)
    joints = {n: {"acceleration": 5.0, "jerk": 50.0} for n in ("j1", "j2", "wrist")}
    limits.write_text(yaml.safe_dump({"joints": joints}))
    line = refusal(capsys, "check-robot", "--urdf", str(urdf), "--ee-frame", "l3", "--limits", str(limits))
    assert "the URDF gives no velocity limit" in line and "'wrist'" in line, line
    assert "joints.wrist.velocity" in line and "--limits" in line and "inf" not in line, line
    joints["wrist"]["velocity"] = 3.0
    limits.write_text(yaml.safe_dump({"joints": joints}))
    # the fix it names (with a mount that turns the camera down: l3's z axis points up at home)
    assert main(["check-robot", "--urdf", str(urdf), "--ee-frame", "l3", "--limits", str(limits),
                 "--camera-mount=0,0,0,3.141592653589793,0,0"]) == 0


# --- 8: a duration whose per-tick records cannot fit -----------------------------------------

def test_a_duration_whose_records_exceed_the_budget_is_refused_before_the_output_folder(tmp_path, capsys):
    out = tmp_path / "out"
    line = refusal(capsys, "servo", "--robot", "ur5e", "--duration", "1e9", "--out", out)
    assert "--duration" in line and "1e+09 s" in line and "2 GiB" in line and "at most" in line, line
    assert "Unable to allocate" not in line and not out.exists(), line


def test_the_longest_duration_that_fits_is_accepted():
    from ravs_joint.errors import ConfigError
    from ravs_joint.sim.records import check_duration, max_duration
    longest = max_duration(0.002, 6)
    assert longest > 3600, "an hour of a 500 Hz, 6-joint run fits"
    check_duration(longest, 0.002, 6)
    with pytest.raises(ConfigError, match="at most"):
        check_duration(1.01 * longest, 0.002, 6)


def test_the_duration_help_names_the_record_budget(capsys):
    with pytest.raises(SystemExit):
        main(["servo", "--help"])
    assert "2 GiB" in " ".join(capsys.readouterr().out.split())


def test_a_refusal_during_a_run_removes_only_the_folder_the_run_created(tmp_path, capsys, monkeypatch):
    import ravs_joint.sim.run as run
    from ravs_joint.errors import ConfigError

    def refuse(*args, **kwargs):
        raise ConfigError("refused during the run")
    monkeypatch.setattr(run, "simulate_built", refuse)
    new = tmp_path / "new" / "out"
    assert "refused during the run" in refusal(capsys, "servo", "--robot", "ur5e", "--out", new, *SHORT)
    assert not (tmp_path / "new").exists()
    old = tmp_path / "old"
    old.mkdir()
    (old / "keep.txt").write_text("mine")
    refusal(capsys, "servo", "--robot", "ur5e", "--out", old, *SHORT)
    assert sorted(p.name for p in old.iterdir()) == ["keep.txt"]


# --- 9: the moving average's size --------------------------------------------------------------

def test_a_moving_average_beyond_its_bound_is_refused_with_value_and_bound(tmp_path, capsys):
    line = refusal(capsys, "servo", "--robot", "ur5e", "--set", "servo.N=100000000", "--out", tmp_path / "out", *SHORT)
    assert "servo.N" in line and "got 100000000" in line and "at most 1000" in line, line


def test_the_largest_moving_average_is_accepted():
    from ravs_joint.planning import ServoParams
    assert ServoParams.from_config({"N": 1000}).N == 1000 and ServoParams.from_config({}).N == 5


# --- 10: a file that is not detector weights -------------------------------------------------

def _not_weights(path: Path, kind: str) -> Path:
    if kind == "random bytes":
        path.write_bytes(random.Random(3).randbytes(2000))
    else:   # a zip archive, as a .pt file is, holding something else
        import zipfile
        with zipfile.ZipFile(path, "w") as z:
            z.writestr("a.txt", "hello")
    return path


@pytest.mark.parametrize("kind", ["random bytes", "zip archive"])
def test_a_file_that_is_not_weights_is_called_so_without_torch_text(tmp_path, capsys, kind):
    path = _not_weights(tmp_path / "garbage.bin", kind)
    line = refusal(capsys, "servo", "--robot", "ur5e", "--detector", "cnn", "--set", f"detector.weights={path}",
                   "--out", tmp_path / "out", *SHORT)
    assert str(path) in line and "is not a ravs-joint weights file" in line and "ravs-joint train" in line, line
    for torch_text in ("Unpickling", "weights_only", "PyTorch 2.6", "inline_container", "enforce fail", "Error:"):
        assert torch_text not in line, line


# --- 11: a file that is not a video ----------------------------------------------------------

def test_a_file_that_is_not_a_video_gets_only_the_projects_line(tmp_path, capfd):
    video = tmp_path / "notavideo.mp4"
    video.write_text("this is not a video\n" * 10)
    line = refusal(capfd, "detect", "--video", video, "--model", "classical", "--task", "dsub", "--out", tmp_path / "out")
    assert str(video) in line and "cannot open it as a video" in line and "moov" not in line, line
    assert not (tmp_path / "out").exists()


def test_a_replay_of_a_file_that_is_not_a_video_prints_nothing(tmp_path, capfd):
    from ravs_joint.camera import Camera
    from ravs_joint.errors import ConfigError
    from ravs_joint.sources.replay import ReplayFrames
    video = tmp_path / "notavideo.mp4"
    video.write_text("this is not a video\n" * 10)
    camera = Camera.from_config(yaml.safe_load((CONFIG_DIR / "cameras" / "d435.yaml").read_text()), "camera")
    with pytest.raises(ConfigError, match="cannot open it as a video"):
        ReplayFrames(video, camera)
    assert capfd.readouterr().err == ""


# --- 12: image folders with unreadable images ------------------------------------------------

def _images(folder: Path, good: int, bad: int) -> list[Path]:
    """``good`` readable noise images then ``bad`` files of random bytes named .png, in name order."""
    import cv2
    import numpy as np
    folder.mkdir()
    rng, paths = np.random.default_rng(12), []
    for i in range(good + bad):
        p = folder / f"{i:03d}.png"
        if i < good:
            cv2.imwrite(str(p), rng.integers(0, 256, (48, 64, 3), dtype=np.uint8))
        else:
            p.write_bytes(random.Random(i).randbytes(500))
        paths.append(p)
    return paths


def _detect(folder: Path, out: Path, *extra: str) -> list[str]:
    return ["detect", "--images", str(folder), "--model", "classical", "--task", "dsub", "--out", str(out), *extra]


def test_a_folder_of_unreadable_images_is_refused_and_leaves_no_output(tmp_path, capsys):
    paths, out = _images(tmp_path / "imgs", good=0, bad=3), tmp_path / "out"
    line = refusal(capsys, *_detect(tmp_path / "imgs", out))
    assert "--images" in line and "3 images" in line and str(paths[0]) in line and "cannot read" in line, line
    assert not out.exists()


def test_unreadable_images_among_readable_ones_are_skipped_and_counted(tmp_path, capsys):
    paths = _images(tmp_path / "imgs", good=3, bad=0)
    paths[1].write_bytes(random.Random(1).randbytes(500))
    out = tmp_path / "out"
    assert main(_detect(tmp_path / "imgs", out, "--quiet")) == 0
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "skipped 1 of 3 images" in lines[0] and str(paths[1]) in lines[0], lines
    rows = (out / "detections.csv").read_text().splitlines()[1:]
    assert [r.split(",")[0] for r in rows] == ["0", "2"], "frames are numbered by their file's place in the folder"


# --- 13: progress in a log that is not a terminal ----------------------------------------------

class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_in_a_log_is_plain_lines_the_first_and_the_last():
    """tqdm off a terminal: no carriage returns; 100 quick epochs give the start line and the last,
    with the total, the rate and the stats as the postfix."""
    stream = io.StringIO()
    bar = progress_bar("epoch", stream=stream)
    for k in range(1, 101):
        bar(k, 100, {"loss": 1.0 / k})
    text = stream.getvalue()
    assert "\r" not in text, text
    lines = text.splitlines()
    assert len(lines) == 2 and lines[0].startswith("epoch:") and "1/100" in lines[0], lines
    assert "100/100" in lines[-1] and "loss=0.01" in lines[-1] and "epoch/s" in lines[-1], lines


def test_progress_in_a_log_is_a_line_every_ten_seconds_at_most(monkeypatch):
    clock = iter(float(s) for s in range(100_000))
    monkeypatch.setattr("tqdm.std.time", lambda: next(clock))    # tqdm's clock: a second a reading
    stream = io.StringIO()
    bar = progress_bar("image", stream=stream)
    for k in range(1, 101):
        bar(k, 10_000)
    lines = stream.getvalue().splitlines()
    assert "\r" not in stream.getvalue()
    seconds = [int(ln.split("[")[1].split("<")[0].split(":")[1]) for ln in lines[1:]]   # [00:SS<..
    assert len(lines) >= 3 and all(b - a >= LOG_SECONDS for a, b in zip(seconds, seconds[1:])), lines
    assert re.search(r"\[00:\d\d<1:\d\d:\d\d, ", lines[-1]), lines    # tqdm's [elapsed<remaining]: the ETA


def test_progress_on_a_terminal_redraws_one_line():
    stream = _Terminal()
    bar = progress_bar("epoch", stream=stream)
    for k in range(1, 6):
        bar(k, 5)
    text = stream.getvalue()
    assert text.count("\r") >= 2 and text.count("\n") == 1 and text.endswith("\n"), text
    assert "5/5" in text.split("\r")[-1]


def test_a_quiet_bar_shows_nothing_and_a_bar_nothing_before_its_first_call():
    stream = io.StringIO()
    progress_bar("run", stream=stream)                  # made, then the command is refused
    assert stream.getvalue() == ""
    bar = progress_bar("run", stream=stream, disable=True)
    bar(3, 5)
    bar(5, 5)
    assert stream.getvalue() == ""


def test_detect_progress_in_a_log_has_no_carriage_returns(tmp_path, capsys):
    _images(tmp_path / "imgs", good=30, bad=0)
    assert main(_detect(tmp_path / "imgs", tmp_path / "out")) == 0
    err = capsys.readouterr().err
    assert "\r" not in err and "30/30" in err and err.startswith("frame: "), err


def test_a_huge_file_is_refused_before_it_is_read(tmp_path, capsys):
    """A configuration file of 20 MiB or a URDF of 70 MiB (sparse files: nothing is written) is not
    read into memory: one line names the file and the size it may have."""
    big_yaml, big_urdf = tmp_path / "limits.yaml", tmp_path / "arm.urdf"
    for path, size in ((big_yaml, 20 << 20), (big_urdf, 70 << 20)):
        with open(path, "wb") as f:
            f.truncate(size)
    line = refusal(capsys, "check-robot", "--robot", "ur5e", "--limits", big_yaml)
    assert "is 20 MiB: a configuration file is at most 16 MiB" in line and str(big_yaml) in line, line
    line = refusal(capsys, "check-robot", "--urdf", big_urdf, "--ee-frame", "tool0")
    assert "is 70 MiB: a URDF is at most 64 MiB" in line and str(big_urdf) in line, line


def test_an_image_larger_than_any_sensor_is_refused(tmp_path, capsys):
    """Found: a camera of 200000 x 200000 px ran into OpenCV's 'Failed to allocate 94815051852 bytes'."""
    cam = tmp_path / "cam.yaml"
    cam.write_text("width: 200000\nheight: 480\nfx: 600\nfy: 600\ncx: 320\ncy: 240\nfps: 30\n")
    line = refusal(capsys, "servo", "--robot", "ur5e", "--camera", cam, "--detector", "cnn", *SHORT, "--out", tmp_path / "o")
    assert "camera.width: at most 16384 px, got 200000" in line, line
    assert not (tmp_path / "o").exists()
