"""The ``ravs-joint`` command (DESIGN §7).

Exit status: 0 the command finished (a run that did not converge still finished: the result
says so), 2 invalid input (one line naming the bad argument, file or field; no traceback),
1 an internal error (a bug: the traceback is printed).
"""

from __future__ import annotations

import argparse
import json
import sys
import traceback
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from . import __version__
from .config import available
from .errors import ConfigError, RavsError

EXIT_OK, EXIT_INTERNAL, EXIT_INPUT = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(EXIT_INPUT)


def _robot_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("robot (either --robot or --urdf with --ee-frame)")
    g.add_argument("--robot", help=f"packaged robot config name ({', '.join(available('robots'))}) or a robot YAML")
    g.add_argument("--urdf", help="URDF file, or an example-robot-data name / erd:<path>")
    g.add_argument("--ee-frame", help="frame the camera is mounted on")
    g.add_argument("--home-q", help="home joint values Q1,..,Qn (rad, one per joint after locking); "
                                    "write --home-q=-1.5,... when the first value is negative")
    g.add_argument("--camera-mount", help="camera optical frame in the ee frame: X,Y,Z,ROLL,PITCH,YAW (m, rad)")
    g.add_argument("--limits", help="limits YAML: joints: {NAME: {velocity, acceleration, jerk}}")
    g.add_argument("--lock", help="joints to lock: J1,J2 or J1=POS,J2=POS (rad or m)")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="ravs-joint", description="Robot-agnostic visual servoing with joint-space planning.")
    p.add_argument("--version", action="version", version=f"ravs-joint {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    s = sub.add_parser("servo", help="run one closed-loop servo simulation and write run.json + trajectory.npz")
    _robot_args(s)
    s.add_argument("--camera", default="d435", help=f"camera name ({', '.join(available('cameras'))}) or YAML file")
    s.add_argument("--task", default="dsub", help=f"task ({', '.join(available('tasks'))}) or YAML file")
    s.add_argument("--scene", default="normal", help="normal | clutter")
    s.add_argument("--initial", default="large", help="small | large | DX_MM,DY_MM,DPHI_DEG (--initial=-30,20,5 if negative)")
    s.add_argument("--index", type=int, default=0, help="run of the initial-error set, 0-10")
    s.add_argument("--planner", default=None, help="joint | cartesian | ibvs (default: joint)")
    s.add_argument("--detector", default=None, help="oracle (default) | classical | cnn")
    s.add_argument("--duration", type=float, default=None, help="seconds (default 20)")
    s.add_argument("--seed", type=int, default=None, help="random seed (default 0)")
    s.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override any resolved configuration value by its dotted run.json key")
    s.add_argument("--out", required=True, help="output folder")
    s.add_argument("--video", action="store_true", help="also write OUT/video.mp4: the camera view with the detected OBB, "
                                                        "the target and the OBB's path (rendered even for the oracle)")
    s.add_argument("--quiet", action="store_true", help="print nothing but errors")

    c = sub.add_parser("check-robot", help="load a robot and report DoF, limits, camera pose at home and problems")
    _robot_args(c)
    c.add_argument("--json", action="store_true", help="print the report as JSON")

    ds = sub.add_parser("dataset", help="rendered datasets in the YOLO-OBB format")
    dsub_ = ds.add_subparsers(dest="dataset_command", required=True, parser_class=_Parser)
    e = dsub_.add_parser("export", help="render images of a task and write YOLO-OBB labels")
    e.add_argument("--task", required=True, help=f"task ({', '.join(available('tasks'))}) or a task YAML")
    e.add_argument("--scene", default="clutter", help="normal | clutter (default clutter)")
    e.add_argument("--n", type=int, required=True, help="number of images")
    e.add_argument("--cameras", default="d435,aca2040", help="camera names or YAMLs, taken in turn (default d435,aca2040)")
    e.add_argument("--initial", default="any", help="any (target anywhere, any yaw) | large (within the large initial error)")
    e.add_argument("--split", action="store_true", help="write train/ and val/ (75/25) instead of a flat folder")
    e.add_argument("--seed", type=int, default=0)
    e.add_argument("--out", required=True, help="dataset folder (DIR/images, DIR/labels)")
    e.add_argument("--quiet", action="store_true")

    t = sub.add_parser("train", help="train the OBB network on a YOLO-OBB folder (rendered or your own labelled images)")
    t.add_argument("--data", required=True, help="dataset folder (flat: split 75/25 here; or train/ and val/)")
    t.add_argument("--out", required=True, help="weights file to write (.pt)")
    t.add_argument("--epochs", type=int, default=100, help="passes over the training images (default 100)")
    t.add_argument("--batch", type=int, default=16, help="images per step (default 16)")
    t.add_argument("--lr", type=float, default=0.01, help="SGD learning rate (default 0.01)")
    t.add_argument("--val", type=float, default=0.25, help="validation share of a flat folder (default 0.25)")
    t.add_argument("--init", default=None, help="start from a weights file or a task's shipped weights (e.g. dsub)")
    t.add_argument("--task", default=None, help="task name stored in the weights (default: the folder's name)")
    t.add_argument("--threads", type=int, default=None, help="torch threads (default: all cores)")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--quiet", action="store_true")

    ev = sub.add_parser("eval-detector", help="mAP50, mAP50-95, detection rate, centre/angle errors and latency on a folder")
    ev.add_argument("--model", required=True, help="weights file, a task with shipped weights (dsub, horse), or classical")
    ev.add_argument("--data", required=True, help="YOLO-OBB folder (its val/ split if it has one, else every image)")
    ev.add_argument("--task", default=None, help="task for --model classical (its aspect)")
    ev.add_argument("--json", default=None, help="also write the figures to this JSON file")
    ev.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")

    dt = sub.add_parser("detect", help="run a detector on a video or an image folder: CSV of OBBs and an annotated video")
    src = dt.add_mutually_exclusive_group(required=True)
    src.add_argument("--video", help="video file (anything OpenCV reads)")
    src.add_argument("--images", help="folder of images, in name order")
    dt.add_argument("--model", required=True, help="weights file, a task with shipped weights, or classical")
    dt.add_argument("--task", default=None, help="task for --model classical")
    dt.add_argument("--fps", type=float, default=30.0, help="frame rate for --images (default 30)")
    dt.add_argument("--out", required=True, help="output folder (detections.csv, annotated.mp4)")
    dt.add_argument("--quiet", action="store_true")

    b = sub.add_parser("bench", help="experiment grids in parallel, resumable: paper (Tables II-IV) and transfer (every robot)")
    bsub = b.add_subparsers(dest="bench_command", required=True, parser_class=_Parser)
    bp = bsub.add_parser("paper", help="the paper's grid (2 systems x 2 tasks x 2 scenes x 2 sets x 11 runs) per planner")
    bp.add_argument("--quick", action="store_true", help="one run per cell (index 8 of each set)")
    bp.add_argument("--planners", default=None, help="comma-separated: joint, cartesian, ibvs (default: the configuration's, joint,cartesian)")
    bp.add_argument("--config", default="paper", help="bench configuration name or YAML (default: paper, the reproduction configuration)")
    bt = bsub.add_parser("transfer", help="the dsub task with the same weights on every robot config, small and large errors")
    bt.add_argument("--robots", default=None, help=f"comma-separated robot configs (default all: {', '.join(available('robots'))})")
    bt.add_argument("--planners", default="joint,cartesian", help="comma-separated (default joint,cartesian)")
    bt.add_argument("--camera", default="d435")
    bt.add_argument("--task", default="dsub")
    bt.add_argument("--scene", default="normal", help="normal | clutter (default normal)")
    bt.add_argument("--detector", default="cnn", help="cnn (default) | classical | oracle")
    bt.add_argument("--quick", action="store_true", help="three runs per set (indices 0, 4, 8) instead of 11")
    for q in (bp, bt):
        q.add_argument("--jobs", type=int, default=2, help="parallel processes (default 2)")
        q.add_argument("--indices", default=None, help="runs of each set, e.g. 0,4,8 (default all 11)")
        q.add_argument("--duration", type=float, default=None, help="seconds per run (default 20, the paper's)")
        q.add_argument("--seed", type=int, default=None, help="random seed (default 0)")
        q.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                       help="override a value of every run (after the configuration's own)")
        q.add_argument("--out", required=True, help="output folder (results.csv, report.md, plots/, runs/)")
        q.add_argument("--quiet", action="store_true", help="no progress bar")

    d = sub.add_parser("demo", help="UR5e, dsub, large initial error, both planners side by side")
    d.add_argument("--out", default="runs/demo", help="output folder (default runs/demo)")
    d.add_argument("--index", type=int, default=3, help="run of the large set (default 3)")
    return p


def _fmt(v: Any, spec: str = ".3f") -> str:
    return "-" if v is None else format(v, spec)


def cmd_servo(a: argparse.Namespace) -> int:
    from .sim.run import resolve_config, run_servo

    cfg = resolve_config(robot=a.robot, urdf=a.urdf, ee_frame=a.ee_frame, home_q=a.home_q, camera_mount=a.camera_mount,
                         limits=a.limits, lock=a.lock, camera=a.camera, task=a.task, scene=a.scene, initial=a.initial,
                         index=a.index, planner=a.planner, detector=a.detector, duration=a.duration, seed=a.seed,
                         overrides=a.overrides)
    summary, _ = run_servo(cfg, Path(a.out), video=Path(a.out) / "video.mp4" if a.video else None)
    if not a.quiet:
        fe, lr = summary["final_error"], summary["limit_ratios"]
        print(f"{cfg['robot']['name']} + {cfg['camera']['name']}, {cfg['task']['name']}, planner {cfg['planner']['name']}, "
              f"initial {cfg['initial']['dx_mm']:.1f} mm, {cfg['initial']['dy_mm']:.1f} mm, {cfg['initial']['dphi_deg']:.1f} deg")
        print(f"  converged {summary['converged']}  final dx {fe['dx_mm']:.4f} mm  dy {fe['dy_mm']:.4f} mm  "
              f"dphi {fe['dphi_deg']:.4f} deg  ({fe['px']:.3f} px)")
        print(f"  t_r {_fmt(summary['t_r'])} s (bound {summary['t_bound']:.3f})  t_phi {_fmt(summary['t_phi'])} s "
              f"(bound {summary['t_bound_phi']:.3f})")
        print(f"  limit ratios: velocity {lr['velocity']:.3f}  acceleration {lr['acceleration']:.3f}  jerk {lr['jerk']:.3f}  "
              f"positions {'ok' if summary['position_limit_ok'] else 'OUT OF RANGE'}")
        print(f"  wrote {Path(a.out) / 'run.json'} and trajectory.npz" + (" and video.mp4" if a.video else ""))
    return EXIT_OK


def cmd_check_robot(a: argparse.Namespace) -> int:
    from .robot import RobotModel
    from .config import load_named
    from .sim.run import resolve_robot

    cfg = resolve_robot(a.robot, a.urdf, a.ee_frame, a.home_q, a.camera_mount, a.limits, a.lock, load_named("planner", "default"))
    robot = RobotModel.from_config(cfg)
    info = robot.describe()
    lim = robot.limits
    problems = []
    clearance = np.minimum(robot.home_angles - lim.lower, lim.upper - robot.home_angles)
    for name, c in zip(lim.names, clearance):
        if np.isfinite(c) and c < 0.3:
            problems.append(f"joint {name} is {c:.3f} rad from a position limit at home")
    if info["jacobian_condition"] > 100:
        problems.append(f"camera Jacobian condition number {info['jacobian_condition']:.1f} at home: near a singularity")
    J = robot.camera_jacobian(robot.home_q)
    if np.linalg.matrix_rank(J[[0, 1, 5]], tol=1e-6) < 3:
        problems.append("the camera cannot translate in x, y and turn about its optical axis at home")
    if robot.nv < 6:
        problems.append(f"{robot.nv} DoF: camera height and tilt are held only in the least-squares sense")
    z = np.asarray(info["camera_z_axis"])
    if abs(z[2]) < 0.99:
        problems.append(f"camera optical axis at home is {np.degrees(np.arccos(min(1.0, abs(z[2])))):.1f} deg from vertical")
    info["problems"] = problems
    info["limits"] = {n: {"velocity": float(v), "acceleration": float(ac), "jerk": float(j), "lower": float(lo), "upper": float(hi)}
                      for n, v, ac, j, lo, hi in zip(lim.names, lim.velocity, lim.acceleration, lim.jerk, lim.lower, lim.upper)}
    if a.json:
        print(json.dumps(info, indent=2))
        return EXIT_OK
    print(f"robot {info['name']}  ({info['urdf']})")
    print(f"  DoF {info['dof']} (nq {info['nq']}), ee frame {info['ee_frame']}")
    print(f"  {'joint':<24}{'home':>9}{'lower':>9}{'upper':>9}{'vel':>8}{'acc':>8}{'jerk':>9}")
    for n, h in zip(lim.names, robot.home_angles):
        L = info["limits"][n]
        print(f"  {n:<24}{h:>9.4f}{L['lower']:>9.3f}{L['upper']:>9.3f}{L['velocity']:>8.3f}{L['acceleration']:>8.2f}{L['jerk']:>9.1f}")
    p, zc = info["camera_position"], info["camera_z_axis"]
    print(f"  camera at home: position ({p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f}) m, optical axis ({zc[0]:.3f}, {zc[1]:.3f}, {zc[2]:.3f})")
    print(f"  camera Jacobian at home: condition number {info['jacobian_condition']:.2f}, sigma_min {info['jacobian_sigma_min']:.4f}")
    print("  problems: " + ("none" if not problems else ""))
    for pr in problems:
        print(f"    - {pr}")
    return EXIT_OK


def cmd_demo(a: argparse.Namespace) -> int:
    from .sim.run import resolve_config, run_servo

    out = Path(a.out)
    rows = {}
    for planner in ("cartesian", "joint"):
        cfg = resolve_config(robot="ur5e", camera="d435", task="dsub", initial="large", index=a.index, planner=planner)
        summary, _ = run_servo(cfg, out / planner)
        rows[planner] = summary
    ini = cfg["initial"]
    print(f"ravs-joint demo: UR5e + D435, dsub, large initial error #{a.index} "
          f"({ini['dx_mm']:.1f} mm, {ini['dy_mm']:.1f} mm, {ini['dphi_deg']:.1f} deg), oracle detector, 20 s")
    print(f"{'':28}{'cartesian (paper)':>20}{'joint (ravs-joint)':>20}")
    lines = [("converged", lambda s: str(s["converged"])),
             ("final dx [mm]", lambda s: f"{s['final_error']['dx_mm']:.4f}"),
             ("final dy [mm]", lambda s: f"{s['final_error']['dy_mm']:.4f}"),
             ("final dphi [deg]", lambda s: f"{s['final_error']['dphi_deg']:.4f}"),
             ("t_r [s] (bound)", lambda s: f"{_fmt(s['t_r'])} ({s['t_bound']:.2f})"),
             ("t_phi [s] (bound)", lambda s: f"{_fmt(s['t_phi'])} ({s['t_bound_phi']:.2f})"),
             ("joint velocity / limit", lambda s: f"{s['limit_ratios']['velocity']:.3f}"),
             ("joint accel. / limit", lambda s: f"{s['limit_ratios']['acceleration']:.3f}"),
             ("joint jerk / limit", lambda s: f"{s['limit_ratios']['jerk']:.3f}"),
             ("joint positions in range", lambda s: str(s["position_limit_ok"])),
             ("camera accel. / own limit", lambda s: f"{s['twist_limit_ratios']['a']:.3f}"),
             ("camera jerk / own limit", lambda s: f"{s['twist_limit_ratios']['j']:.3f}"),
             ("camera yaw jerk / own limit", lambda s: f"{s['twist_limit_ratios']['zeta']:.3f}"),
             ("Ruckig fallbacks", lambda s: str(s["event_counts"].get("FALLBACK_RUCKIG", 0)))]
    for label, f in lines:
        print(f"{label:<28}{f(rows['cartesian']):>20}{f(rows['joint']):>20}")
    print("Joint ratios: commanded joint signal against the robot's joint limits; camera ratios: the commanded")
    print("camera twist against the Cartesian limits the paper's planner plans with. Above 1 = a broken limit.")
    print(f"runs written under {out}/cartesian and {out}/joint (run.json, trajectory.npz)")
    return EXIT_OK


def cmd_dataset(a: argparse.Namespace) -> int:
    from .experiments.detection import export_dataset
    n = export_dataset(a.task, a.scene, a.n, a.out, [c for c in a.cameras.split(",") if c], a.seed, a.initial, a.split,
                       a.quiet)
    if not a.quiet:
        print(f"wrote {n} images and labels under {a.out}")
    return EXIT_OK


def cmd_train(a: argparse.Namespace) -> int:
    from .experiments.detection import format_summary, train_folder
    fig = train_folder(a.data, a.out, epochs=a.epochs, batch=a.batch, lr=a.lr, init=a.init, val_fraction=a.val,
                       seed=a.seed, threads=a.threads, task=a.task, quiet=a.quiet)
    print(f"trained on {fig['train_images']} images in {fig['minutes']:.1f} min, loss {fig['loss_first']:.3f} -> "
          f"{fig['loss_last']:.3f}; wrote {a.out}")
    if fig.get("val_images"):
        print(f"validation ({fig['val_images']} images):")
        print(format_summary(fig))
    return EXIT_OK


def cmd_eval(a: argparse.Namespace) -> int:
    import torch
    from .experiments.detection import eval_indices, evaluate, format_summary, make_detector
    from .perception.dataset import open_dataset
    torch.set_num_threads(max(1, a.threads))
    det = make_detector(a.model, a.task)
    if hasattr(det, "threads"):
        det.threads = max(1, a.threads)
    ds = open_dataset(a.data)
    idx = eval_indices(ds)
    s = evaluate(det, ds, idx, progress=sys.stderr.isatty()).summary()
    print(format_summary(s))
    if a.json:
        Path(a.json).parent.mkdir(parents=True, exist_ok=True)
        Path(a.json).write_text(json.dumps({"model": a.model, "data": a.data, **s}, indent=2) + "\n")
    return EXIT_OK


def cmd_detect(a: argparse.Namespace) -> int:
    from .experiments.detection import detect_media
    s = detect_media(a.model, a.out, video=a.video, images=a.images, task=a.task, fps=a.fps, quiet=a.quiet)
    print(f"{s['frames']} frames, {s['detected']} with a detection, median {s['median_ms']:.2f} ms; "
          f"wrote {s['csv']} and {s['video']}")
    return EXIT_OK


def _int_list(text: str | None, what: str) -> list[int] | None:
    if text is None:
        return None
    try:
        return [int(x) for x in text.split(",") if x.strip() != ""]
    except ValueError:
        raise ConfigError(f"{what}: expected comma-separated integers, got {text!r}") from None


def cmd_bench(a: argparse.Namespace) -> int:
    from .experiments.bench import bench_paper, bench_transfer
    from .progress import progress_bar
    if a.jobs < 1:
        raise ConfigError(f"--jobs: must be at least 1, got {a.jobs}")
    indices = _int_list(a.indices, "--indices")
    if indices is not None and any(not 0 <= i <= 10 for i in indices):
        raise ConfigError(f"--indices: runs of a set are 0..10, got {a.indices}")
    bar = None if a.quiet else progress_bar("run")
    common = dict(n_jobs=a.jobs, overrides=a.overrides, indices=indices, duration=a.duration, progress=bar)
    if a.bench_command == "paper":
        planners = a.planners.split(",") if a.planners else None
        paths = bench_paper(a.out, config=a.config, planners=planners, quick=a.quick, seed=a.seed, **common)
    else:
        if a.quick and indices is None:
            common["indices"] = [0, 4, 8]
        robots = a.robots.split(",") if a.robots else None
        paths = bench_transfer(a.out, robots=robots, planners=a.planners.split(","), camera=a.camera, task=a.task,
                               scene=a.scene, detector=a.detector, seed=a.seed or 0, **common)
    if not a.quiet:
        for name, p in paths.items():
            print(f"{name}: {p}")
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    handlers = {"servo": cmd_servo, "check-robot": cmd_check_robot, "demo": cmd_demo, "dataset": cmd_dataset,
                "train": cmd_train, "eval-detector": cmd_eval, "detect": cmd_detect, "bench": cmd_bench}
    try:
        return handlers[args.command](args)
    except RavsError as exc:
        sys.stderr.write(f"ravs-joint {args.command}: error: {exc}\n")
        return EXIT_INPUT
    except KeyboardInterrupt:
        return 130
    except Exception:  # a bug: keep the traceback
        traceback.print_exc()
        return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
