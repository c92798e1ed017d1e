"""bench on Ray (issue 15): the same jobs as Ray tasks on a local 2-CPU Ray give the same run
folders and a results.csv byte for byte the local executor's; resuming skips the finished runs.
One Ray instance for the module (its start-up takes seconds)."""

from __future__ import annotations

import sys

import pytest

from ravs_joint.cli import main
from ravs_joint.errors import ConfigError
from ravs_joint.experiments import bench

from test_bench import tiny_config

ray = pytest.importorskip("ray")

#: 2 planners x 2 initial sets, 2-s runs, the oracle detector (a cnn run in a fresh Ray worker first imports
#: torch and builds its nets: tens of seconds on a loaded host for nothing this test checks)
GRID = ["--planners", "joint,cartesian", "--indices", "8", "--duration", "2"]


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def _config(tmp_path):
    """The tiny paper configuration with both initial sets and the oracle detector."""
    import yaml
    p = tiny_config(tmp_path)
    cfg = yaml.safe_load(p.read_text())
    cfg.update(initial=["small", "large"], detector="oracle")
    p.write_text(yaml.safe_dump(cfg))
    return p


def _mtimes(root):
    return {p.relative_to(root): p.stat().st_mtime_ns for p in sorted(root.glob("runs/**/run.json"))}


def test_ray_gives_the_local_results_csv_byte_for_byte(tmp_path, local_ray, capsys):
    conf = str(_config(tmp_path))
    a, b = tmp_path / "local", tmp_path / "ray"
    assert main(["bench", "paper", "--config", conf, *GRID, "--jobs", "2", "--quiet", "--out", str(a)]) == 0
    capsys.readouterr()
    assert main(["bench", "paper", "--config", conf, *GRID, "--executor", "ray", "--out", str(b)]) == 0
    err = capsys.readouterr().err     # the progress bar, as the local executor shows it: lines in a log
    assert "\r" not in err and "run: 100%" in err and "4/4" in err.splitlines()[-1], err
    assert len((a / "results.csv").read_text().splitlines()) == 1 + 4
    assert (a / "results.csv").read_bytes() == (b / "results.csv").read_bytes()
    assert sorted(_mtimes(a)) == sorted(_mtimes(b))
    for rel in _mtimes(a):   # the per-run files came back to the driver, whole
        assert (b / rel.parent / "trajectory.npz").read_bytes() == (a / rel.parent / "trajectory.npz").read_bytes()
    assert not list(b.glob("runs/**/*.part"))

    # resumed on Ray: a removed run is run again, the others are kept as they are
    before = _mtimes(b)
    gone = sorted(before)[0]
    for p in (b / gone.parent).iterdir():
        p.unlink()
    assert main(["bench", "paper", "--config", conf, *GRID, "--executor", "ray", "--quiet", "--out", str(b)]) == 0
    after = _mtimes(b)
    assert sorted(after) == sorted(before)
    assert [r for r in after if after[r] != before.get(r)] == [gone]
    assert (a / "results.csv").read_bytes() == (b / "results.csv").read_bytes()


def test_without_ray_one_line_names_the_extra(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "ray", None)      # import ray fails
    with pytest.raises(ConfigError, match=r"pip install ravs-joint\[cluster\]"):
        bench.make_executor("ray")
    assert main(["bench", "paper", "--config", str(tiny_config(tmp_path)), "--planners", "joint", "--indices", "8",
                 "--executor", "ray", "--quiet", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install ravs-joint[cluster]" in err[0], err


def test_address_needs_the_ray_executor(tmp_path, capsys):
    assert main(["bench", "paper", "--planners", "joint", "--address", "auto", "--out", str(tmp_path / "x")]) == 2
    assert "--address: only with --executor ray" in capsys.readouterr().err
