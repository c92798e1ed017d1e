"""Random malformed input (issue 14, point 5): configs, ``--set`` overrides, URDF fragments and
command lines fed to the loaders and the CLI, which may only accept them or refuse them with the
documented one-line error.

Accepted outcomes:

* a loader: it returns, or raises a :class:`~ravs_joint.errors.RavsError` whose message is one
  non-empty line naming the file, field or argument;
* the CLI: exit 0, or exit 2 with exactly one stderr line ``ravs-joint CMD: error: ...``; never
  exit 1, never a traceback, never a hang, never an output folder left by a refused command.

The examples are derandomized (a fixed seed per test, no example database), so CI sees the same
inputs each run; an unlucky failure found while editing a strategy is reproduced by its printed
example. Each bug these found has a plain regression test with its minimal input at the end.
"""

from __future__ import annotations

import contextlib
import functools
import io
import math
import os
import re
import signal
import sys
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

import cv2
import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis.control import currently_in_test_context
from hypothesis import strategies as st

from ravs_joint.camera import Camera
from ravs_joint.cli import main
from ravs_joint.config import CONFIG_DIR, load_yaml
from ravs_joint.errors import RavsError
from ravs_joint.robot import RobotModel
from ravs_joint.sim.resolve import resolve_config, resolve_robot
from ravs_joint.sim.spec import RunSpec

from conftest import DATA, arm7_args

#: Hypothesis settings of every property here: a fixed seed per test and no database, so the same
#: examples run every time; no deadline (a first call loads a module or a detector).
def props(n: int) -> settings:
    return settings(max_examples=n, deadline=None, derandomize=True, database=None, print_blob=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


HANG_S = 20.0   # one example taking longer than this is a hang


# --- what an accepted outcome looks like ---------------------------------------------------

@dataclass(frozen=True)
class Outcome:
    """What one CLI call did: exit status (None: it reached the stubbed simulation), stderr."""

    code: int | None
    err: str


class _Accepted(BaseException):
    """Raised by a stubbed simulation or grid: the command's input was checked and accepted.
    A BaseException, so the CLI's ``except Exception`` does not turn it into exit 1."""


@contextlib.contextmanager
def _no_hang(seconds: float = HANG_S) -> Iterator[None]:
    """Fail the example with TimeoutError if the block runs longer than ``seconds``."""
    def alarm(signum: int, frame: Any) -> None:
        raise TimeoutError(f"no answer within {seconds} s: a hang")
    old = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


@contextlib.contextmanager
def _captured_err() -> Iterator[list[str]]:
    """Everything written to stderr in the block, from Python and from C/C++ code (file
    descriptor 2), as one string in the yielded list; stdout is swallowed."""
    box: list[str] = []
    py_err = io.StringIO()
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            with contextlib.redirect_stderr(py_err), contextlib.redirect_stdout(io.StringIO()):
                yield box
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            box.append(tmp.read().decode(errors="replace") + py_err.getvalue())


def _note(outcome: str) -> None:
    """Count accepted and refused inputs (``--hypothesis-show-statistics`` shows the mix)."""
    if currently_in_test_context():
        event(outcome)


def run_cli(argv: Sequence[str]) -> Outcome:
    """``ravs-joint ARGV`` in this process (its stdout swallowed)."""
    code: int | None
    with _captured_err() as box, _no_hang():
        try:
            code = main(list(argv))
        except SystemExit as exc:   # argparse: --help, or a usage error
            code = exc.code if isinstance(exc.code, int) else 2
        except _Accepted:
            code = None
    return Outcome(code, box[0])


def assert_cli_ok_or_refused(out: Outcome, command: str, folder: Path | None = None) -> None:
    """Exit 0 (or the stubbed run reached), or exit 2 with one ``ravs-joint COMMAND...: error:``
    line; a refused command leaves no ``folder``."""
    assert "Traceback" not in out.err, out.err
    assert out.code in (None, 0, 2), (out.code, out.err)
    _note("accepted" if out.code != 2 else "refused")
    if out.code != 2:
        return
    lines = [ln for ln in out.err.splitlines() if ln.strip()]
    assert len(lines) == 1, out.err
    assert re.match(r"ravs-joint( [\w-]+)*: error: \S", lines[0]), lines[0]   # argparse: the parser's own prog
    if folder is not None:
        assert not folder.exists(), f"a refused command left {folder}: {lines[0]}"


def refused_or_accepted(call: Callable[[], Any], names: Sequence[str]) -> str | None:
    """Run ``call``; None if it returns, else its RavsError's message, which must be one line
    naming one of ``names`` (the file, field or argument). Any other exception fails."""
    with _no_hang():
        try:
            call()
        except RavsError as exc:
            msg = str(exc)
        else:
            _note("accepted")
            return None
    _note("refused")
    assert msg.strip() and "\n" not in msg and "\r" not in msg, repr(msg)
    assert "Traceback" not in msg, msg
    assert any(n in msg for n in names), f"names none of {list(names)}: {msg}"
    return msg


# --- random values -------------------------------------------------------------------------

NAN, INF = float("nan"), float("inf")
SPECIAL = [NAN, INF, -INF, -1, -1.0, 0, 0.0, -0.0, 1e308, -1e308, 1e-320, 10 ** 30, -(10 ** 30), 2 ** 63, True, False,
           None, "", "nan", "inf", "1", "-1", "0x10", "abc", "flase", "1e400", [], [1], [1, 2, 3], {}, {"a": 1}]
scalars = st.one_of(st.sampled_from(SPECIAL), st.floats(allow_nan=True, allow_infinity=True),
                    st.integers(min_value=-(10 ** 20), max_value=10 ** 20), st.booleans(), st.none(),
                    st.text(max_size=6))
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=5), inner,
                                                                                          max_size=3), max_leaves=6)


def leaf_paths(doc: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path (keys and list indices) to a value of ``doc``, the containers included."""
    out = [prefix] if prefix else []
    if isinstance(doc, dict):
        for k, v in doc.items():
            out += leaf_paths(v, (*prefix, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            out += leaf_paths(v, (*prefix, i))
    return out


def _mutate(doc: Any, op: str, path: tuple, value: Any) -> Any:
    """``doc`` (changed in place) with the value at ``path`` set to ``value``, dropped, or a new
    key beside it (``op`` set | drop | add)."""
    if not path:
        return value if op == "set" else doc
    node = doc
    for p in path[:-1]:
        node = node[p]
    last = path[-1]
    if op == "set":
        node[last] = value
    elif op == "drop":
        del node[last]
    elif isinstance(node, dict):
        node[f"unknown_{abs(hash(str(value))) % 97}"] = value
    return doc


@st.composite
def mutated(draw: st.DrawFn, base: Any, extra_paths: Sequence[tuple] = ()) -> Any:
    """``base`` (a valid config mapping) after 1-4 random edits: values set to random ones,
    keys dropped, unknown keys added; sometimes the whole document replaced."""
    import copy
    doc = copy.deepcopy(base)
    if draw(st.integers(0, 19)) == 0:
        return draw(values)
    for _ in range(draw(st.integers(1, 4))):
        paths = leaf_paths(doc) + list(extra_paths)
        if not paths or not isinstance(doc, dict):
            break
        path = draw(st.sampled_from(paths))
        op = draw(st.sampled_from(["set", "set", "set", "drop", "add"]))
        try:
            # a copy: the edits below change the document in place, and a drawn value must stay as drawn
            doc = _mutate(doc, op, path, copy.deepcopy(draw(values)))
        except (KeyError, IndexError, TypeError):   # an extra path no longer there after an earlier edit
            continue
    return doc


ENCODINGS = ["utf-16", "utf-16-be", "utf-32", "latin-1", "cp1252", "shift_jis", "utf-8-sig", "koi8-r", "cp037"]


@st.composite
def file_bytes(draw: st.DrawFn, text: str) -> bytes:
    """The bytes of a config file: random bytes, ``text`` in another encoding with some non-ASCII
    characters, or ``text`` cut short or spliced with random bytes."""
    kind = draw(st.sampled_from(["random", "encoding", "splice", "cut"]))
    if kind == "random":
        return draw(st.binary(min_size=0, max_size=300))
    if kind == "encoding":
        extra = draw(st.sampled_from(["# café\n", "name: Größe\n", "# 日本語\n", "# \u2603 ☃\n", "# ÿþ\n"]))
        enc = draw(st.sampled_from(ENCODINGS))
        return (text + extra).encode(enc, errors="replace")
    raw = text.encode()
    at = draw(st.integers(0, len(raw)))
    if kind == "cut":
        return raw[:at]
    return raw[:at] + draw(st.binary(min_size=1, max_size=8)) + raw[at:]


def _yaml_text(doc: Any) -> str:
    """``doc`` as YAML (NaN and infinities as YAML's .nan and .inf)."""
    return yaml.safe_dump(doc, allow_unicode=True, sort_keys=False)


def _packaged(kind: str, name: str) -> dict[str, Any]:
    return yaml.safe_load((CONFIG_DIR / kind / f"{name}.yaml").read_text())


@functools.lru_cache(maxsize=None)
def _ur5e() -> RobotModel:
    return RobotModel.from_config(resolve_robot(robot="ur5e"))


def _check_run(cfg: dict[str, Any], robot: RobotModel | None = None) -> None:
    """Check a resolved configuration and build the run's parts (not simulated)."""
    from ravs_joint.sim.run import build_run
    build_run(cfg, robot)


def _tmp() -> tempfile.TemporaryDirectory:
    return tempfile.TemporaryDirectory(prefix="ravs-props-")


# --- 1. config YAML files --------------------------------------------------------------------

ARM7 = arm7_args()
ARM7_LIMITS = yaml.safe_load(Path(ARM7["limits"]).read_text())


def _limits_check(path: Path) -> None:
    cfg = resolve_robot(urdf=ARM7["urdf"], ee_frame="flange", home_q=ARM7["home_q"], limits=str(path))
    RobotModel.from_config(cfg)


def _camera_check(path: Path) -> None:
    _check_run(resolve_config(robot="ur5e", camera=str(path)), _ur5e())


def _robot_yaml_base() -> dict[str, Any]:
    doc = _packaged("robots", "ur5e")
    doc.pop("limits_source")
    doc.pop("description")
    return doc


def _robot_check(path: Path) -> None:
    cfg = resolve_config(robot=str(path))
    _check_run(cfg)


def _task_check(path: Path) -> None:
    _check_run(resolve_config(robot="ur5e", task=str(path)), _ur5e())


#: kind -> (a valid document, how to load a file of it, the names a refusal may give)
FILES: dict[str, tuple[Any, Callable[[Path], None], tuple[str, ...]]] = {
    "limits": (ARM7_LIMITS, _limits_check, ("limits", "joint")),
    "camera": (_packaged("cameras", "d435"), _camera_check, ("camera",)),
    "robot": (_robot_yaml_base(), _robot_check, ("robot", "joint", "home", "camera mount", "URDF", "ee frame", "lock",
                                                  "cartesian", "T_R", "servo", "--duration")),
    "task": (_packaged("tasks", "dsub"), _task_check, ("task",)),
}


def _file_names(kind: str, path: Path) -> tuple[str, ...]:
    return (str(path), *FILES[kind][2])


@pytest.mark.parametrize("kind", list(FILES))
@props(110)
@given(data=st.data())
def test_random_config_mappings_are_loaded_or_refused_in_one_line(kind: str, data: st.DataObject) -> None:
    base, check, _ = FILES[kind]
    extra = [("joints", "a1", "lower"), ("joints", "a3", "upper"), ("joints", "a1", "velocity")] if kind == "limits" else []
    doc = data.draw(mutated(base, extra), label="document")
    with _tmp() as d:
        path = Path(d) / f"{kind}.yaml"
        path.write_text(_yaml_text(doc))
        refused_or_accepted(lambda: check(path), _file_names(kind, path))


@pytest.mark.parametrize("kind", list(FILES))
@props(30)
@given(data=st.data())
def test_random_bytes_and_encodings_are_refused_in_one_line(kind: str, data: st.DataObject) -> None:
    base, check, _ = FILES[kind]
    raw = data.draw(file_bytes(_yaml_text(base)), label="bytes")
    with _tmp() as d:
        path = Path(d) / f"{kind}.yaml"
        path.write_bytes(raw)
        refused_or_accepted(lambda: check(path), _file_names(kind, path))


# --- 2. --set overrides ----------------------------------------------------------------------

BASE_CFG = resolve_config(robot="ur5e")
SET_KEYS = [".".join(map(str, p)) for p in leaf_paths(BASE_CFG) if all(isinstance(k, str) for k in p)]
SET_VALUES = ["nan", "inf", "-inf", "-1", "0", "0.0", "1e9", "1e400", "100000000", "flase", "maybe", "true", "false",
              "null", "", "[]", "[1, 2]", "[nan, 1]", "{}", "{a: 1}", "abc", "'5'", "-0", "1.5", "3", "cnn", "classical",
              "oracle", "joint", "ibvs", "cartesian", "joint-position", "clutter", "[0, 0, 0, 0, 0, 0]", "{velocity: -1}",
              "garbage.bin", "/", ".", "2.", "0.001", "1e-9"]
set_values = st.one_of(st.sampled_from(SET_VALUES), st.text(max_size=8).filter(lambda s: "\n" not in s),
                       st.floats(allow_nan=True, allow_infinity=True).map(repr), st.integers(-(10 ** 12), 10 ** 12).map(str))
set_keys = st.one_of(st.sampled_from(SET_KEYS), st.sampled_from(SET_KEYS).map(lambda k: k + ".x"),
                     st.sampled_from(["robot.joints.elbow_joint.velocity", "robot.joints.nope.jerk", "robot.lock.wrist_3_joint",
                                      "servo.n", "sim", "nope", "", ".", "robot..name", "detector.cnn.passes",
                                      "detector.classical.aspect", "robot.cartesian", "planner.diffik.weights"]))
assignments = st.lists(st.tuples(set_keys, set_values).map(lambda kv: f"{kv[0]}={kv[1]}"), min_size=1, max_size=3)

_SET_NAMES = ("--set", *sorted({k.split(".")[0] for k in SET_KEYS}), "--detector", "--duration", "initial error",
              "joint", "home", "camera mount", "URDF", "ee frame", "lock", "weights", "cannot", "--planner")


@props(230)
@given(sets=assignments)
def test_random_set_overrides_are_built_or_refused_in_one_line(sets: list[str]) -> None:
    def check() -> None:
        _check_run(resolve_config(robot="ur5e", overrides=sets))
    refused_or_accepted(check, _SET_NAMES)


NUMERIC_KEYS = [k for k in SET_KEYS if isinstance(functools.reduce(lambda n, p: n[p], k.split("."), BASE_CFG), (int, float))
                and not k.startswith(("sim.", "initial."))]


@props(15)
@given(sets=st.lists(st.tuples(st.sampled_from(NUMERIC_KEYS), st.sampled_from(["0", "0.5", "1", "2", "3", "10", "true"]))
                     .map(lambda kv: f"{kv[0]}={kv[1]}"), min_size=1, max_size=2))
def test_accepted_overrides_run_for_a_moment(sets: list[str]) -> None:
    """A sample of plausible overrides of numbers simulated for 0.05 s: the run ends and its
    summary is made, or it is refused in one line."""
    from ravs_joint.sim.run import run_servo
    try:
        cfg = resolve_config(robot="ur5e", overrides=[*sets, "sim.duration=0.05"])
    except RavsError:
        return
    with _tmp() as d:
        out = Path(d) / "out"
        refused_or_accepted(lambda: run_servo(cfg, out), _SET_NAMES)


# --- 3. URDF fragments -------------------------------------------------------------------------

_LINK = ('<link name="{}"><inertial><origin xyz="0 0 0.05"/><mass value="1"/>'
         '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>')
_JOINT = ('<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
          '<origin xyz="{xyz}" rpy="0 0 0"/><axis xyz="{axis}"/>'
          '<limit lower="-3" upper="3" velocity="2" effort="10"/></joint>')
SMALL_URDF = ('<?xml version="1.0"?><robot name="small">' + "".join(_LINK.format(n) for n in ("base", "l1", "l2", "l3"))
              + _JOINT.format(name="j1", kind="revolute", parent="base", child="l1", xyz="0 0 0.1", axis="0 0 1")
              + _JOINT.format(name="j2", kind="revolute", parent="l1", child="l2", xyz="0.3 0 0", axis="0 1 0")
              + _JOINT.format(name="j3", kind="continuous", parent="l2", child="l3", xyz="0.3 0 0", axis="0 0 1")
              + '<link name="tool"/><joint name="fix" type="fixed"><parent link="l3"/><child link="tool"/>'
              + '<origin xyz="0 0 0.05" rpy="3.14159 0 0"/></joint></robot>')
URDF_NUMBERS = ["nan", "inf", "-inf", "-1", "0", "1e308", "-1e308", "1e-300", "", "abc", "1 2", "1 2 3 4", "0 0 0",
                "1,0,0", "0x1", "1e400", "3", "-3", "0.5 0.5 0.5", "NaN 0 1", "   ", "+5"]
URDF_NAMES = ["base", "l1", "l2", "l3", "tool", "j1", "j2", "j3", "fix", "", "camera", "robot", "limit", "joint",
              "link", "x y", "é"]
JOINT_TYPES = ["revolute", "continuous", "prismatic", "fixed", "floating", "planar", "spherical", "", "REVOLUTE", "bogus"]


def _urdf_edit(root: ET.Element, draw: st.DrawFn) -> None:
    """One random edit of the element tree under ``root``: drop, duplicate or rename an element;
    drop, rename or set an attribute."""
    elems = list(root.iter())
    el = draw(st.sampled_from(elems))
    op = draw(st.sampled_from(["drop", "dup", "rename", "attr_drop", "attr_rename", "attr_set", "attr_set", "attr_set"]))
    parents = {c: p for p in elems for c in p}
    if op in ("drop", "dup") and el in parents:
        parent = parents[el]
        if op == "drop":
            parent.remove(el)
        else:
            parent.insert(list(parent).index(el), ET.fromstring(ET.tostring(el)))
    elif op == "rename":
        el.tag = draw(st.sampled_from(["link", "joint", "limit", "origin", "axis", "parent", "child", "robot", "x",
                                       "inertial", "mass"]))
    elif el.attrib and op in ("attr_drop", "attr_rename"):
        key = draw(st.sampled_from(sorted(el.attrib)))
        value = el.attrib.pop(key)
        if op == "attr_rename":
            el.set(draw(st.sampled_from(["name", "type", "xyz", "rpy", "lower", "upper", "velocity", "link", "zz"])), value)
    elif op == "attr_set":
        key = draw(st.sampled_from(sorted(el.attrib) or ["name"]))
        pool = JOINT_TYPES if key == "type" else URDF_NAMES if key in ("name", "link") else URDF_NUMBERS
        el.set(key, draw(st.one_of(st.sampled_from(pool), st.sampled_from(URDF_NUMBERS),
                                   st.floats(allow_nan=True, allow_infinity=True).map(repr))))


@st.composite
def urdf_texts(draw: st.DrawFn) -> str:
    """The small URDF after 1-4 tree edits, then perhaps cut short (unclosed tags) or not XML at all."""
    root = ET.fromstring(SMALL_URDF)
    for _ in range(draw(st.integers(1, 4))):
        _urdf_edit(root, draw)
    text = ET.tostring(root, encoding="unicode")
    tail = draw(st.sampled_from(["keep"] * 6 + ["cut", "junk", "not xml"]))
    if tail == "cut":
        return text[:draw(st.integers(0, len(text)))]
    if tail == "junk":
        at = draw(st.integers(0, len(text)))
        return text[:at] + draw(st.sampled_from(["<", ">", "&", "<x>", "</robot>", "\x00", "]]>", '"'])) + text[at:]
    if tail == "not xml":
        return draw(st.text(max_size=40))
    return text


@props(230)
@given(text=urdf_texts(), ee=st.sampled_from(["tool", "l3", "l2", "base", "flange", ""]),
       home=st.sampled_from([None, "0,0,0", "0.1,0.2,0.3", "nan,0,0", "0,0", "9,9,9"]),
       limits=st.booleans())
def test_random_urdf_fragments_are_checked_or_refused_in_one_line(text: str, ee: str, home: str | None,
                                                                  limits: bool) -> None:
    with _tmp() as d:
        urdf = Path(d) / "small.urdf"
        urdf.write_text(text)
        args = ["check-robot", "--urdf", str(urdf), "--ee-frame", ee]
        if home is not None:
            args.append(f"--home-q={home}")
        if limits:
            lim = Path(d) / "limits.yaml"
            lim.write_text(yaml.safe_dump({"joints": {j: {"acceleration": 5.0, "jerk": 50.0} for j in ("j1", "j2", "j3")}}))
            args += ["--limits", str(lim)]
        else:   # --set robot.default_limits=true is not an option of check-robot: a robot YAML says it
            robot = Path(d) / "robot.yaml"
            robot.write_text(yaml.safe_dump({"name": "small", "urdf": str(urdf), "ee_frame": ee, "default_limits": True,
                                             **({"home_q": [float(x) if x != "nan" else NAN for x in home.split(",")]}
                                                if home else {})}))
            args = ["check-robot", "--robot", str(robot)]
        assert_cli_ok_or_refused(run_cli(args), "check-robot")


# --- 4. command lines ----------------------------------------------------------------------------

@dataclass(frozen=True)
class Media:
    """Files a random command line may name, under ``root``."""

    root: Path

    def __getattr__(self, name: str) -> Path:   # images, video, noise, empty_dir, text
        names = {"images": "imgs", "video": "tiny.mp4", "noise": "noise.bin", "empty_dir": "empty", "text": "text.yaml"}
        if name not in names:
            raise AttributeError(name)
        return self.root / names[name]


@pytest.fixture(scope="module")
def media(tmp_path_factory: pytest.TempPathFactory) -> Media:
    """Two tiny images, a 3-frame video, a file of random bytes, an empty folder, a text file."""
    m = Media(tmp_path_factory.mktemp("media"))
    m.images.mkdir()
    rng = np.random.default_rng(5)
    frames = [rng.integers(0, 256, (48, 64, 3), dtype=np.uint8) for _ in range(3)]
    for i, f in enumerate(frames[:2]):
        cv2.imwrite(str(m.images / f"{i}.png"), f)
    w = cv2.VideoWriter(str(m.video), cv2.VideoWriter_fourcc(*"mp4v"), 30.0, (64, 48))
    for f in frames:
        w.write(f)
    w.release()
    m.noise.write_bytes(rng.integers(0, 256, 600, dtype=np.uint8).tobytes())
    m.empty_dir.mkdir()
    m.text.write_text("just: [text\n")
    return m


GARBAGE = ["", "nan", "inf", "-1", "0", "1e400", "abc", "flase", ",", ",,,", "1,2", "=", "--", "-", "é", " ", "x" * 300]


def _paths(m: Media) -> list[str]:
    return [str(m.noise), str(m.empty_dir), str(m.text), str(m.root / "missing.yaml"), str(m.images), str(m.video),
            str(m.root / "missing")]


def _option_values(m: Media) -> dict[str, list[str]]:
    """Plausible and bad values of each option of servo, check-robot, detect and bench."""
    arm = [ARM7["urdf"], ARM7["limits"], ARM7["home_q"]]
    files = _paths(m)
    return {
        "--robot": ["ur5e", "panda", "so101", "nope", *files],
        "--urdf": [ARM7["urdf"], "ur5e.urdf", "panda", "erd:nope.urdf", str(DATA / "malformed.urdf"),
                   str(DATA / "two_dof.urdf"), *files],
        "--ee-frame": ["flange", "tool0", "base", "nope", ""],
        "--home-q": [ARM7["home_q"], "0,0,0,0,0,0", "nan,0,0,0,0,0,0", "1e400,0", "0,,0", "a,b"],
        "--camera-mount": ["0,0,0,0,0,0", "1000,0,0,0,0,0", "0,0,0", "nan,0,0,0,0,0", "0,0,0,0,0,1e308"],
        "--limits": [*arm[1:2], *files],
        "--lock": ["a1", "a1=0.1", "a1=x", "nope", "a1=9", "=", ",a2"],
        "--camera": ["d435", "aca2040", "nope", *files],
        "--task": ["dsub", "horse", "usb", "nope", *files],
        "--scene": ["normal", "clutter", "nope"],
        "--initial": ["small", "large", "10,10,5", "1e9,0,0", "nan,0,0", "1,2", "huge"],
        "--index": ["0", "10", "11", "-1", "1.5", "x", "99999999999999999999"],
        "--planner": ["joint", "cartesian", "ibvs", "joint-position", "nope"],
        "--detector": ["oracle", "classical", "nope", "cnn"],
        "--duration": ["0.05", "0", "-1", "nan", "inf", "1e9", "1e-9", "x"],
        "--seed": ["0", "1", "-1", "x", "1e3", "99999999999999999999999"],
        "--set": ["servo.N=3", "servo.N=0", "servo.N=flase", "robot.default_limits=maybe", "sim.T_R=nan",
                  "detector.latency=-1", "nope=1", "servo.U_r=auto", "noequals", "camera.fps=100000"],
        "--model": ["classical", str(m.noise), str(m.empty_dir), "nope", str(m.root / "missing.pt")],
        "--fps": ["30", "0", "-1", "nan", "inf", "1e9", "x"],
        "--video": [str(m.video), *files],
        "--images": [str(m.images), *files],
        "--jobs": ["1", "0", "-1", "x", "2"],
        "--indices": ["0", "0,4,8", "11", "-1", "x", "", "1,,2"],
        "--planners": ["joint", "joint,cartesian", "nope", "", ","],
        "--robots": ["ur5e", "ur5e:d435", "ur5e:nope", "nope", "", ","],
        "--config": ["paper", "nope", *files],
        "--v": ["0.1", "0,0.1", "-1", "nan", "x", ""],
        "--executor": ["local", "ray", "dask"],
        "--address": ["auto", "127.0.0.1:1"],
        "--json": [str(m.root / "o.json")],
    }


#: command (as words) -> options it takes, flags it takes
COMMANDS: dict[tuple[str, ...], tuple[tuple[str, ...], tuple[str, ...]]] = {
    ("servo",): (("--robot", "--urdf", "--ee-frame", "--home-q", "--camera-mount", "--limits", "--lock", "--camera",
                  "--task", "--scene", "--initial", "--index", "--planner", "--detector", "--duration", "--seed", "--set"),
                 ("--video", "--quiet", "--default-limits")),
    ("check-robot",): (("--robot", "--urdf", "--ee-frame", "--home-q", "--camera-mount", "--limits", "--lock"),
                       ("--json", "--default-limits")),
    ("detect",): (("--video", "--images", "--model", "--task", "--fps"), ("--quiet",)),
    ("bench", "paper"): (("--planners", "--config", "--jobs", "--executor", "--address", "--indices", "--duration", "--seed", "--set"),
                         ("--quick", "--quiet")),
    ("bench", "transfer"): (("--robots", "--planners", "--camera", "--task", "--scene", "--detector", "--jobs", "--executor", "--address",
                             "--indices", "--duration", "--seed", "--set"), ("--quick", "--quiet")),
    ("bench", "speed"): (("--v", "--robots", "--planners", "--indices", "--duration", "--jobs", "--executor", "--address", "--seed", "--set"),
                         ("--quiet",)),
    ("bench", "compute"): (("--json",), ("--quick",)),
}
_HAS_OUT = {("servo",), ("detect",), ("bench", "paper"), ("bench", "transfer"), ("bench", "speed")}


@st.composite
def command_lines(draw: st.DrawFn, command: tuple[str, ...], m: Media) -> list[str]:
    """A random command line of ``command``: 0-6 of its options (now and then an option of
    another command, a misspelt one or a bare value) with values from each option's pool or
    garbage, its flags, and usually ``--out`` a fresh folder."""
    options, flags = COMMANDS[command]
    pool = _option_values(m)
    argv = list(command)
    if command in (("servo",), ("check-robot",)) and draw(st.integers(0, 4)) > 0:   # mostly a robot: a deeper check
        argv += draw(st.sampled_from([["--robot", "ur5e"], ["--urdf", ARM7["urdf"], "--ee-frame", "flange",
                                                             f"--home-q={ARM7['home_q']}", "--limits", ARM7["limits"]]]))
    if command == ("detect",) and draw(st.integers(0, 3)) > 0:
        argv += draw(st.sampled_from([["--images", str(m.images)], ["--video", str(m.video)]]))
        argv += ["--model", draw(st.sampled_from(pool["--model"]))]
    for _ in range(draw(st.integers(0, 6))):
        kind = draw(st.integers(0, 19))
        if kind == 0:
            argv.append(draw(st.sampled_from(["--nope", "-x", "--robots", "--help-me", "positional", "--"])))
            continue
        opt = draw(st.sampled_from(options))
        value = draw(st.one_of(st.sampled_from(pool.get(opt, GARBAGE)), st.sampled_from(GARBAGE)))
        # not --opt=--: argparse's own bug (it gives the option an empty list), a strict xfail below
        argv.append(f"{opt}={value}" if value != "--" and draw(st.booleans()) else opt)
        if "=" not in argv[-1]:
            argv.append(value)
    argv += draw(st.lists(st.sampled_from(flags), max_size=2, unique=True))
    return argv


@contextlib.contextmanager
def _stubbed_runs() -> Iterator[None]:
    """The CLI with its simulation and grids replaced by 'accepted': a servo whose input is
    checked and built, a bench grid whose configurations are checked, stop there (_Accepted)."""
    import ravs_joint.experiments.bench as bench
    import ravs_joint.experiments.compute as compute
    import ravs_joint.experiments.speed as speed
    import ravs_joint.sim.run as run

    def simulate(*args: Any, **kwargs: Any) -> None:
        raise _Accepted

    def run_jobs(jobs: Sequence[Any], *args: Any, **kwargs: Any) -> None:
        for job in jobs[:1]:
            _check_run(job.config())
        raise _Accepted

    def compute_main(argv: Sequence[str]) -> int:
        raise _Accepted

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(run, "simulate_built", simulate)
        mp.setattr(bench, "run_jobs", run_jobs)
        mp.setattr(speed, "run_jobs", run_jobs)
        mp.setattr(compute, "main", compute_main)
        yield


CLI_EXAMPLES = {("servo",): 130, ("check-robot",): 80, ("detect",): 40, ("bench", "paper"): 20,
                ("bench", "transfer"): 20, ("bench", "speed"): 20, ("bench", "compute"): 10}


def _cli_property(command: tuple[str, ...]) -> Callable[..., None]:
    @props(CLI_EXAMPLES[command])
    @given(data=st.data())
    def prop(media: Media, data: st.DataObject) -> None:
        m = media
        argv = data.draw(command_lines(command, m), label="argv")
        with _tmp() as d:
            out = Path(d) / "new" / "out"
            if command in _HAS_OUT and data.draw(st.integers(0, 9), label="has --out") > 0:
                argv += ["--out", str(out)]
            with _stubbed_runs():
                outcome = run_cli(argv)
            assert_cli_ok_or_refused(outcome, " ".join(command), Path(d) / "new")
    return prop


test_random_servo_command_lines = _cli_property(("servo",))
test_random_check_robot_command_lines = _cli_property(("check-robot",))
test_random_detect_command_lines = _cli_property(("detect",))
test_random_bench_paper_command_lines = _cli_property(("bench", "paper"))
test_random_bench_transfer_command_lines = _cli_property(("bench", "transfer"))
test_random_bench_speed_command_lines = _cli_property(("bench", "speed"))
test_random_bench_compute_command_lines = _cli_property(("bench", "compute"))


def test_the_examples_sum_to_at_least_a_thousand() -> None:
    """Issue 14 asks for at least 1,000 random inputs: the properties' max_examples, times their
    parametrizations, as the decorators set them."""
    total = 0
    for name, test in globals().items():
        if name.startswith("test_") and hasattr(test, "_hypothesis_internal_use_settings"):
            marks = [m for m in getattr(test, "pytestmark", []) if m.name == "parametrize"]
            total += test._hypothesis_internal_use_settings.max_examples * math.prod(len(m.args[1]) for m in marks)
    assert total >= 1000, total


def test_the_stubs_let_a_good_command_through_and_a_bad_one_be_refused() -> None:
    """The property's harness itself: a good servo reaches the stubbed simulation; a bad one is
    one line, exit 2; a traceback (exit 1) would fail its check."""
    with _tmp() as d, _stubbed_runs():
        good = run_cli(["servo", "--robot", "ur5e", "--out", str(Path(d) / "a")])
        bad = run_cli(["servo", "--robot", "ur5e", "--set", "servo.N=0", "--out", str(Path(d) / "b")])
    assert good.code is None, good
    assert bad.code == 2 and "servo.N" in bad.err and not (Path(d) / "b").exists(), bad
    with pytest.raises(AssertionError):
        assert_cli_ok_or_refused(Outcome(1, "Traceback (most recent call last):\n  boom\n"), "servo")
    with pytest.raises(ZeroDivisionError):
        refused_or_accepted(lambda: 1 / 0, ["x"])
    with pytest.raises(AssertionError):
        assert_cli_ok_or_refused(Outcome(2, "ravs-joint servo: error: one\nand two\n"), "servo")


# --- regression tests of the bugs the properties found -------------------------------------------

def test_set_cannot_replace_a_whole_section() -> None:
    """Found: ``--set sim=nan`` (TypeError), ``--set robot=nan`` (AttributeError), ``--set sim={}``
    (KeyError 'T_R'): tracebacks from resolve_config. A mapping below a section stays settable."""
    for item in ("sim=nan", "robot=nan", "sim={}", "servo={N: 3}"):
        msg = refused_or_accepted(lambda: resolve_config(robot="ur5e", overrides=[item]), ["--set"])
        section = item.split("=")[0]
        assert msg is not None and f"--set {section}: a whole section cannot be replaced" in msg \
            and f"--set {section}." in msg, msg
    cfg = resolve_config(robot="ur5e", overrides=["robot.lock={}", "detector.cnn={passes: 1}"])
    assert cfg["robot"]["lock"] == {} and cfg["detector"]["cnn"] == {"passes": 1}


LONG = "x" * 300   # longer than a file name may be (ENAMETOOLONG)


@pytest.mark.parametrize("argv", [
    ["check-robot", "--robot", LONG],
    ["check-robot", "--urdf", LONG, "--ee-frame", "flange"],
    ["check-robot", "--urdf", LONG + ".urdf", "--ee-frame", "flange"],
    ["check-robot", "--robot", "ur5e", "--limits", LONG],
    ["servo", "--robot", "ur5e", "--camera", LONG, "--out", "OUT"],
    ["servo", "--robot", "ur5e", "--task", LONG, "--out", "OUT"],
    ["servo", "--robot", "ur5e", "--out", "OUT/" + LONG, "--duration", "0.05"],
    ["detect", "--images", LONG, "--model", "classical", "--task", "dsub", "--out", "OUT"],
    ["detect", "--video", LONG, "--model", "classical", "--task", "dsub", "--out", "OUT"],
    ["bench", "paper", "--config", LONG, "--out", "OUT"],
    ["train", "--data", LONG, "--out", "OUT"],
    ["eval-detector", "--data", LONG, "--model", "dsub"],
    ["dataset", "export", "--task", "dsub", "--n", "2", "--out", "OUT/" + LONG],
], ids=["robot", "urdf", "urdf-suffix", "limits", "camera", "task", "out", "images", "video", "bench-config",
        "train-data", "eval-data", "dataset-out"])
def test_a_name_too_long_for_the_file_system_is_one_line(argv: list[str]) -> None:
    """Found: an OSError (File name too long) traceback, exit 1, from Path.is_file/exists/is_dir."""
    with _tmp() as d:
        out = run_cli([a.replace("OUT", str(Path(d) / "new")) for a in argv])
        assert out.code == 2, out
        assert_cli_ok_or_refused(out, argv[0], Path(d) / "new")
        assert "File name too long" in out.err and " characters)" in out.err, out.err   # the path cut short


@pytest.mark.parametrize("argv", [["check-robot", "--robot=--"], ["servo", "--robot", "ur5e", "--duration=--", "--out", "x"]],
                         ids=["robot", "duration"])
def test_an_option_given_as_double_dash_is_refused_in_one_line(argv: list[str]) -> None:
    out = run_cli(argv)
    assert out.code == 2, out
    assert_cli_ok_or_refused(out, argv[0])


@pytest.mark.parametrize("item", ["robot.ee_frame=1", "robot.ee_frame=.nan", "robot.urdf=[1, 2]", "robot.name={a: 1}"])
def test_a_robot_name_field_that_is_not_text_is_one_line(item: str) -> None:
    """Found (hypothesis 6.173): ``ee_frame: nan`` in a robot YAML, or ``--set robot.ee_frame=1``,
    reached Pinocchio as a number: a Boost.Python.ArgumentError traceback."""
    from ravs_joint.sim.run import build_run
    msg = refused_or_accepted(lambda: build_run(resolve_config(robot="ur5e", overrides=[item])), ["robot config"])
    key = item.split("=")[0].split(".")[1]
    assert msg is not None and f"'{key}' must be" in msg and "(text)" in msg, msg
