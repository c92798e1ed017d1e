"""bench paper / bench transfer: the grid, resuming, results.csv, the report (a tiny grid)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from ravs_joint.cli import main
from ravs_joint.errors import ConfigError
from ravs_joint.experiments import bench, executors, plots
from ravs_joint.experiments.bench import COLUMNS, Job, load_bench_config, paper_jobs, read_results, run_jobs, write_results
from ravs_joint.experiments.plots import report_figures
from ravs_joint.experiments.report import cell_stats, paper_report, reproduction_check


def tiny_config(tmp_path: Path) -> Path:
    """The paper configuration cut to one system, one task, one scene, the oracle detector."""
    cfg = load_bench_config("paper")
    cfg["systems"] = {"ur5e_d435": cfg["systems"]["ur5e_d435"]}
    cfg.update(tasks=["dsub"], scenes=["normal"], initial=["large"], detector="oracle")
    p = tmp_path / "tiny.yaml"
    p.write_text(yaml.safe_dump(cfg))
    return p


def test_paper_grid_is_the_papers_protocol():
    cfg = load_bench_config("paper")
    assert paper_jobs(cfg) == paper_jobs(cfg, ["joint", "cartesian"])     # the default planners
    jobs = paper_jobs(cfg, ["joint", "cartesian", "ibvs"])
    assert len(jobs) == 2 * 2 * 2 * 2 * 11 * 3          # systems, tasks, scenes, sets, runs, planners
    assert {j.planner for j in jobs} == {"joint", "cartesian", "ibvs"}
    assert len({j.rel_dir for j in jobs}) == len(jobs)
    quick = paper_jobs(cfg, ["joint"], quick=True)
    assert len(quick) == 16 and {j.index for j in quick} == {8}
    # the reproduction configuration reaches every run's resolved configuration
    c = next(j for j in jobs if j.system == "lrmate_aca2040").config()
    assert c["robot"]["cartesian"]["v_max"] == 0.025 and c["servo"]["U_r"] == 210.0
    with pytest.raises(ConfigError, match="unknown planner"):
        paper_jobs(cfg, ["joint", "teleport"])


def test_run_jobs_resumes_and_results_are_reproducible(tmp_path, monkeypatch):
    cfg = load_bench_config(str(tiny_config(tmp_path)))
    jobs = paper_jobs(cfg, ["joint", "cartesian", "ibvs"], indices=[8], duration=2.0)
    rows = run_jobs(jobs, tmp_path / "a", n_jobs=1)
    assert [r["planner"] for r in rows] == ["joint", "cartesian", "ibvs"]
    for r, j in zip(rows, jobs):
        doc = json.loads((tmp_path / "a" / j.rel_dir / "run.json").read_text())
        assert r["dx_mm"] == doc["final_error"]["dx_mm"] and doc["t_bound"] > 0 and doc["t_bound_phi"] > 0
        assert r["t_settle"] == doc["t_settle"] and doc["t_bound_parts"]["latency"] > 0
        assert (tmp_path / "a" / j.rel_dir / "trajectory.npz").is_file()
    csv_a = write_results(rows, tmp_path / "a" / "results.csv")
    assert csv_a.read_text().splitlines()[0].split(",") == list(COLUMNS)
    back = read_results(csv_a)
    assert back[0]["converged"] is rows[0]["converged"] and back[0]["ratio_j"] == rows[0]["ratio_j"] and back[0]["index"] == 8
    assert [r["t_settle"] for r in back] == [r["t_settle"] for r in rows]

    # resumed: nothing runs again
    calls = []
    monkeypatch.setattr(executors, "run_job", lambda job, root: calls.append(job))   # where the executor calls it
    again = run_jobs(jobs, tmp_path / "a", n_jobs=1)
    assert calls == [] and again == rows
    # a run judged by the older metrics (no t_settle, no t_bound_parts) is not reused
    doc_path = tmp_path / "a" / jobs[1].rel_dir / "run.json"
    doc = json.loads(doc_path.read_text())
    assert bench.finished(jobs[1], tmp_path / "a") == doc
    doc_path.write_text(json.dumps({k: v for k, v in doc.items() if k not in ("t_settle", "t_bound_parts")}))
    assert bench.finished(jobs[1], tmp_path / "a") is None
    run_jobs(jobs, tmp_path / "a", n_jobs=1)
    assert calls == [jobs[1]]
    calls.clear()
    doc_path.write_text(json.dumps(doc))
    # a changed configuration is not reused
    changed = [Job(**{**j.__dict__, "overrides": j.overrides + ("servo.N=3",)}) for j in jobs[:1]]
    run_jobs(changed, tmp_path / "a", n_jobs=1)
    assert len(calls) == 1
    monkeypatch.undo()

    # the same seed, another folder, two processes: the same results.csv
    rows_b = run_jobs(jobs, tmp_path / "b", n_jobs=2)
    assert write_results(rows_b, tmp_path / "b" / "results.csv").read_text() == csv_a.read_text()


def test_report_tables_carry_the_papers_values():
    row = {"system": "ur5e_d435", "task": "dsub", "scene": "normal", "initial": "small", "planner": "cartesian",
           "dx_mm": 0.1, "dy_mm": -0.2, "dphi_deg": 0.05, "t_r": 1.3, "t_phi": 0.6, "converged": True, "ratio_v": 0.2,
           "ratio_a": 1.2, "ratio_j": 22.0, "position_ok": True, "t_bound": 1.0, "t_bound_phi": 0.5,
           "dx0_mm": 35.0, "dy0_mm": 0.0, "dphi0_deg": -15.0, "t_settle": 1.6}
    rows = [row, {**row, "dx_mm": -0.3, "t_r": None, "t_settle": None}]
    st = cell_stats(rows)
    assert st["dx_mm"] == pytest.approx(0.2) and st["n_t_r"] == 1 and st["ratio_j"] == 22.0
    assert st["t_settle"] == 1.6 and st["n_t_settle"] == 1 and st["t_settle_over_bound"] == pytest.approx(1.6)
    text = paper_report(rows, {"command": "test"})
    assert "Table II" in text and "(1.36)" in text and "(0.25)" in text      # the paper's values beside ours
    assert "**22**" in text                                                   # a broken limit is marked
    assert "| t_r [s] | 1.30 (1/2) (1.36) |" in text                         # the t_r row is kept
    assert "| t_settle [s] | 1.60 (1/2) |" in text and "| t_settle / t_bound | 1.60 |" in text
    assert "t_r / t_bound" not in text
    table, ok = reproduction_check(rows)
    assert ok is True and "-4 % ✓" in table and "+2 % ✓" in table


def test_cli_bench_paper_and_transfer(tmp_path):
    conf = tiny_config(tmp_path)
    out = tmp_path / "paper"
    rc = main(["bench", "paper", "--config", str(conf), "--planners", "joint", "--indices", "8", "--duration", "2",
               "--jobs", "1", "--quiet", "--out", str(out)])
    assert rc == 0
    rows = read_results(out / "results.csv")
    assert len(rows) == 1 and rows[0]["planner"] == "joint" and rows[0]["ratio_j"] <= 1 + 1e-6
    report = (out / "report.md").read_text()
    assert "Table II" in report and "planner `joint`" in report
    for line in report.splitlines():
        if line.startswith("!["):
            assert (out / line.split("](")[1].rstrip(")")).is_file()
    out_t = tmp_path / "transfer"
    rc = main(["bench", "transfer", "--robots", "ur5e,so101", "--planners", "joint", "--detector", "oracle", "--indices", "8",
               "--duration", "3", "--jobs", "1", "--quiet", "--out", str(out_t)])
    assert rc == 0
    rows = read_results(out_t / "results.csv")
    assert {r["robot"] for r in rows} == {"ur5e", "so101"} and len(rows) == 4
    assert "so101" in (out_t / "report.md").read_text()
    assert main(["bench", "paper", "--planners", "warp", "--out", str(tmp_path / "x")]) == 2
    assert main(["bench", "paper", "--indices", "12", "--out", str(tmp_path / "x")]) == 2


def test_a_failing_figure_fails_the_report(tmp_path, monkeypatch):
    """A figure that raises is not skipped: all_plots raises a FigureError naming it, no report.md
    is written without it, and ``bench paper`` exits non-zero."""
    def broken(*args, **kwargs):
        raise RuntimeError("renderer exploded")

    monkeypatch.setattr(report_figures, "initial_errors", broken)
    with pytest.raises(plots.FigureError, match="'initial_errors'.*renderer exploded") as info:
        plots.all_plots([], tmp_path, tmp_path / "plots")
    assert isinstance(info.value.__cause__, RuntimeError)
    monkeypatch.setattr(bench, "run_jobs", lambda *args, **kwargs: [])  # the report step alone, on no runs
    out = tmp_path / "paper"
    with pytest.raises(plots.FigureError, match="initial_errors"):
        bench.bench_paper(out, config=str(tiny_config(tmp_path)))
    assert not (out / "report.md").exists()
    assert main(["bench", "paper", "--config", str(tiny_config(tmp_path)), "--quiet", "--out", str(out)]) == 1
    assert not (out / "report.md").exists()


def test_an_older_results_csv_without_t_settle_is_read(tmp_path):
    """results.csv written before ``t_settle`` (the last column) reads with t_settle None, and its
    report shows no ratio rather than failing."""
    row = {"system": "ur5e_d435", "robot": "ur5e", "camera": "d435", "task": "dsub", "scene": "normal",
           "initial": "small", "index": 3, "planner": "joint", "detector": "oracle", "dx_mm": 0.1, "dy_mm": -0.2,
           "dphi_deg": 0.05, "px": 0.3, "t_r": 1.3, "t_phi": 0.6, "converged": True, "ratio_v": 0.2, "ratio_a": 0.9,
           "ratio_j": 0.99, "position_ok": True, "t_bound": 1.0, "t_bound_phi": 0.5, "dx0_mm": 35.0, "dy0_mm": 0.0,
           "dphi0_deg": -15.0, "run_dir": "runs/x", "t_settle": 1.4}
    assert COLUMNS[-1] == "t_settle" and set(row) == set(COLUMNS)
    new = write_results([row], tmp_path / "new.csv")
    assert read_results(new) == [row]
    old_columns = COLUMNS[:-1]
    lines = new.read_text().splitlines()
    old = tmp_path / "old.csv"
    old.write_text("\n".join([",".join(old_columns), lines[1].rsplit(",", 1)[0]]) + "\n")
    back = read_results(old)
    assert back == [{**row, "t_settle": None}]
    assert "| t_settle / t_bound | – |" in paper_report(back, {"command": "test"})
