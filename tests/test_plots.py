"""Figures of the bench reports: every function writes a readable PNG from real (short) runs, the
joint-limit figure reports exactly the logged limit ratios (max over ticks of |commanded joint
velocity, or its finite differences over T_R| / the joint's limit), missing groups are skipped,
and importing the figures changes no matplotlib state."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from ravs_joint.experiments import plots
from ravs_joint.experiments.bench import COLUMNS
from ravs_joint.experiments.plots.common import fmt_ratio
from ravs_joint.planning.limits import limit_ratios
from ravs_joint.sim.run import resolve_config, run_servo

# (robot, camera, scene, initial set, index, planner, duration s): two systems, both planners,
# both scenes and both sets, 2-3 s each with the oracle (about a second in all).
RUNS = [("ur5e", "d435", "normal", "large", 8, "joint", 3.0),
        ("ur5e", "d435", "normal", "large", 8, "cartesian", 3.0),
        ("lrmate200id7l", "aca2040", "normal", "large", 8, "joint", 3.0),
        ("ur5e", "d435", "clutter", "small", 3, "joint", 2.0)]


def result_row(cfg: dict, s: dict, run_dir: Path, system: str) -> dict:
    """A results.csv row (typed) from a run's configuration and summary."""
    ini, fe, lr = cfg["initial"], s["final_error"], s["limit_ratios"]
    return {"system": system, "robot": cfg["robot"]["name"], "camera": cfg["camera"]["name"],
            "task": cfg["task"]["name"], "scene": cfg["scene"]["name"], "initial": ini["set"], "index": ini["index"],
            "planner": cfg["planner"]["name"], "detector": cfg["detector"]["kind"], "dx_mm": fe["dx_mm"],
            "dy_mm": fe["dy_mm"], "dphi_deg": fe["dphi_deg"], "px": fe["px"], "t_r": s["t_r"], "t_phi": s["t_phi"],
            "converged": s["converged"], "ratio_v": lr["velocity"], "ratio_a": lr["acceleration"],
            "ratio_j": lr["jerk"], "position_ok": s["position_limit_ok"], "t_bound": s["t_bound"],
            "t_bound_phi": s["t_bound_phi"], "dx0_mm": ini["dx_mm"], "dy0_mm": ini["dy_mm"],
            "dphi0_deg": ini["dphi_deg"], "run_dir": str(run_dir), "t_settle": s["t_settle"]}


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    """``(root, rows)`` of a small bench of real runs."""
    root = tmp_path_factory.mktemp("bench")
    rows = []
    for robot, camera, scene, ini, i, planner, duration in RUNS:
        cfg = resolve_config(robot=robot, camera=camera, task="dsub", scene=scene, detector="oracle", planner=planner,
                             initial=ini, index=i, duration=duration)
        system = f"{robot}_{camera}"
        run_dir = Path("runs") / system / "dsub" / scene / f"{ini}_{i:02d}" / planner
        s, _ = run_servo(cfg, out=root / run_dir)
        rows.append(result_row(cfg, s, run_dir, system))
    assert set(rows[0]) == set(COLUMNS)          # the rows are results.csv's
    return root, rows


def assert_png(path: Path, min_w: int = 400, min_h: int = 300) -> None:
    assert path.suffix == ".png" and path.is_file() and path.stat().st_size > 5000, path
    img = cv2.imread(str(path))
    assert img is not None, path
    h, w = img.shape[:2]
    assert min_w <= w <= 4000 and min_h <= h <= 4000, (path, w, h)
    assert img.std() > 5, "blank image"


def test_import_leaves_matplotlib_alone(tmp_path):
    """Importing the figures and drawing one neither imports pyplot nor switches the backend."""
    code = ("import sys, matplotlib; matplotlib.use('svg'); "
            "from ravs_joint.experiments import plots; "
            f"plots.initial_errors({str(tmp_path)!r}); "
            "assert matplotlib.get_backend() == 'svg', matplotlib.get_backend(); "
            "assert 'matplotlib.pyplot' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)
    assert_png(tmp_path / "initial_errors.png")


def test_initial_errors(tmp_path):
    assert_png(plots.initial_errors(tmp_path))


def test_error_boxplots(bench, tmp_path):
    _, rows = bench
    path = plots.error_boxplots(rows, tmp_path)  # lrmate has no clutter run: an empty panel
    assert_png(path)
    assert path.name == "errors_dsub_joint.png"
    with pytest.raises(ValueError):
        plots.error_boxplots(rows, tmp_path, task="horse")


def test_both_systems_profiles(bench, tmp_path):
    root, rows = bench
    assert_png(plots.both_systems_profiles(rows, root, tmp_path))
    with pytest.raises(ValueError):
        plots.both_systems_profiles(rows, root, tmp_path, index=0)


def test_run_progression(bench, tmp_path):
    root, rows = bench
    for row in (rows[0], rows[2]):
        assert_png(plots.run_progression(root, row["run_dir"], tmp_path), 800, 600)


def test_detection_series_is_the_front_end(bench):
    """The normalized directions plotted are those of eq. (2)-(3) with run.json's U_r, U_phi and
    target: far from the target unit length, and zero-crossing as the run converges."""
    root, rows = bench
    run = plots.load_run(root, rows[0]["run_dir"])
    det = plots.detection_series(run, plots.load_trajectory(root, rows[0]["run_dir"]))
    U_r = run["servo"]["U_r"]
    far = det["px"] >= U_r
    assert far.any() and (~far).any()
    np.testing.assert_allclose(np.hypot(*det["r_n"][far].T), 1.0, atol=1e-9)
    near = ~far & np.isfinite(det["px"])
    np.testing.assert_allclose(np.hypot(*det["r_n"][near].T), det["px"][near] / U_r, atol=1e-9)
    assert np.all(np.abs(det["phi_n"][np.isfinite(det["phi_n"])]) <= 1.0)
    assert det["px"][-1] < 2.0  # converged on the image centre (target_px null)


def test_joint_limit_ratios_match_limit_ratios(bench, tmp_path):
    root, rows = bench
    dirs = {r["planner"]: r["run_dir"] for r in rows[:2]}
    assert set(dirs) == {"joint", "cartesian"}
    fig, maxima = plots.joint_limits_figure(root, dirs)
    titles = [ax.get_title() for ax in fig.axes]
    for planner, run_dir in dirs.items():
        traj = plots.load_trajectory(root, run_dir)
        ref = limit_ratios(traj["qd_cmd"], float(traj["T_R"]), traj["qd_max"], traj["qdd_max"], traj["qddd_max"])
        series = plots.limit_ratio_series(traj)
        for key in ("velocity", "acceleration", "jerk"):
            assert maxima[planner][key] == pytest.approx(getattr(ref, key), rel=1e-12)
            assert series["max"][key] == pytest.approx(getattr(ref, key), rel=1e-12)
            np.testing.assert_allclose(series["max_per_joint"][key], getattr(ref, f"{key}_per_joint"), rtol=1e-12)
            assert any(t.startswith(planner) and fmt_ratio(maxima[planner][key]) in t for t in titles)
        logged = json.loads((root / run_dir / "run.json").read_text())["limit_ratios"]
        assert maxima[planner] == pytest.approx(logged, rel=1e-9)
        # independent finite differences of the commanded velocity over T_R (at rest before the first tick)
        qd = traj["qd_cmd"]
        a = np.diff(np.vstack([np.zeros((1, qd.shape[1])), qd]), axis=0) / traj["T_R"]
        j = np.diff(np.vstack([np.zeros((1, qd.shape[1])), a]), axis=0) / traj["T_R"]
        np.testing.assert_allclose(series["acceleration"], a / traj["qdd_max"], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(series["jerk"], j / traj["qddd_max"], rtol=1e-9, atol=1e-9)
    assert maxima["cartesian"]["jerk"] > 2.0 >= 1.0 + 1e-6 >= maxima["joint"]["jerk"]  # the symlog case is exercised
    path = plots.joint_limits(root, dirs, tmp_path, name="demo")
    assert path.name == "joint_limits_demo.png"
    assert_png(path, 800, 600)


def test_transfer_summary(bench, tmp_path):
    _, rows = bench
    missing = dict(rows[-1], t_r=None, ratio_j=None, converged=False)  # a run that never reached 1 px
    assert_png(plots.transfer_summary([*rows, missing], tmp_path), 800, 600)
    assert_png(plots.transfer_summary([], tmp_path / "empty"), 400, 200)  # no runs: says so, does not raise


def test_all_plots(bench, tmp_path):
    root, rows = bench
    paths = plots.all_plots(rows, root, tmp_path / "all")
    assert {"initial_errors", "errors_dsub_joint", "errors_dsub_cartesian", "profiles_joint", "profiles_cartesian",
            "progression", "joint_limits"} <= set(paths)
    for p in paths.values():
        assert_png(p)
    assert "ur5e_d435_dsub_normal_large_08" in paths["progression"].name


def test_all_plots_tolerates_missing_groups(bench, tmp_path):
    root, rows = bench
    assert set(plots.all_plots([], root, tmp_path / "none")) == {"initial_errors"}
    # only the clutter small run: no large #8, no normal scene, one planner; a lost run folder
    lone = [rows[3], dict(rows[0], run_dir="runs/gone/joint")]
    paths = plots.all_plots(lone, root, tmp_path / "lone")
    assert {"initial_errors", "errors_dsub_joint", "progression", "joint_limits"} <= set(paths)
    for p in paths.values():
        assert_png(p)
    odd = [dict(r, index=None, t_r=None, t_settle=None, dx_mm=None) for r in rows]
    assert "initial_errors" in plots.all_plots(odd, root, tmp_path / "odd")
