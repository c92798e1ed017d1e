"""Issue 13's real-time acceptance: ``ravs-joint run --driver sim --camera-source replay:DIR`` in real
time on this machine, the loop's period jitter (p50/p99/max) and missed deadlines reported.

First the frames of a servo run are rendered into DIR (a PNG folder with timestamps.csv, what
``ravs_joint.sources.FrameRecorder`` writes; kept and reused), then the run is replayed on the wall
clock, once with the control thread under SCHED_FIFO (the default ``realtime.priority=10``) and once
under normal scheduling (``realtime.priority=0``), the deadline trigger left at its defaults. The
machine's load average (``os.getloadavg``) is taken before each run. Writes results.json and
report.md to --out and prints the table.

Usage: python benchmarks/realtime_replay.py [--detector classical] [--duration 10] [--out benchmarks/results/realtime]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

from ravs_joint.sim.run import build_run, resolve_config, simulate_built
from ravs_joint.sources import FrameRecorder

SYSTEM = ["--robot", "ur5e", "--camera", "d435", "--task", "dsub", "--initial", "large", "--index", "3"]


def record(folder: Path, detector: str, duration: float) -> None:
    """Render the frames of the servo run of SYSTEM into ``folder`` (once)."""
    if (folder / "timestamps.csv").is_file():
        return
    cfg = resolve_config(robot="ur5e", camera="d435", task="dsub", initial="large", index=3, detector=detector,
                         duration=duration)
    rec = FrameRecorder(folder, fps=60.0)
    simulate_built(build_run(cfg), frame_sink=rec.on_frame)
    rec.close()


def replay(folder: Path, detector: str, duration: float, priority: int, out: Path) -> dict:
    load = os.getloadavg()
    cmd = [sys.executable, "-m", "ravs_joint.cli", "run", "--driver", "sim", "--camera-source", f"replay:{folder}",
           *SYSTEM, "--detector", detector, "--duration", str(duration), "--set", f"realtime.priority={priority}",
           "--out", str(out), "--quiet"]
    w0 = time.perf_counter()
    subprocess.run(cmd, check=True)
    wall = time.perf_counter() - w0
    doc = json.loads((out / "run.json").read_text())
    rt = doc["realtime_loop"]
    return {"priority": priority, "scheduling": rt["scheduling"], "load_avg_1_5_15": [round(x, 2) for x in load],
            "wall_s": round(wall, 2), "ended": doc["ended"], "watchdog_trip": doc["watchdog_trip"], "converged": doc["converged"],
            "final_error": doc["final_error"], "limit_ratios": doc["limit_ratios"], "timing": rt["timing"],
            "frames": rt["frames"], "detector_median_ms": (doc["detector_timing"]["measured_median_s"] or 0) * 1e3}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--detector", default="classical", help="classical (default) | cnn")
    ap.add_argument("--duration", type=float, default=10.0, help="seconds of the replayed run (default 10)")
    ap.add_argument("--out", default="benchmarks/results/realtime")
    a = ap.parse_args()
    out = Path(a.out)
    frames = out / f"frames_{a.detector}"
    record(frames, a.detector, a.duration + 0.5)
    rows = [replay(frames, a.detector, a.duration, p, out / f"run_{a.detector}_prio{p}") for p in (10, 0)]
    (out / f"results_{a.detector}.json").write_text(json.dumps(rows, indent=2) + "\n")
    lines = ["| scheduling | load (1 min) | ended | converged | period error p50 / p99 / max (ms) | wake p99 (ms) | "
             "missed deadlines | longest run | frames grabbed / skipped |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        t, pe = r["timing"], r["timing"]["period_error_ms"]
        lines.append(f"| {r['scheduling']} | {r['load_avg_1_5_15'][0]} | {r['ended']} | {r['converged']} | "
                     f"{pe['p50']:.3f} / {pe['p99']:.3f} / {pe['max']:.3f} | {t['wake_latency_ms']['p99']:.3f} | "
                     f"{t['missed_deadlines']} of {t['ticks']} | {t['longest_missed_run']} | "
                     f"{r['frames']['grabbed']} / {r['frames']['skipped']} |")
    text = "\n".join(lines)
    (out / f"report_{a.detector}.md").write_text(f"# run --driver sim --camera-source replay, {a.detector}, "
                                                  f"{a.duration:g} s, UR5e + D435 (T_R 2 ms)\n\n{text}\n")
    print(text)


if __name__ == "__main__":
    main()
