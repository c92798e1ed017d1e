"""The ``ravs-joint`` subcommands, one function each: parsed arguments in, exit status out."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError, RavsError
from .parser import EXIT_OK, robot_kwargs, run_kwargs


def _fmt(v: Any, spec: str = ".3f") -> str:
    return "-" if v is None else format(v, spec)


def _interrupted(summary: dict[str, Any], duration: float, out: Path, extra: list[str]) -> int:
    """Say that the run of ``duration`` s was interrupted and what it wrote (one line, stderr;
    ``extra``: the names of the other files written); the exit status, 128 + the signal's number."""
    import signal
    files = f"{out / 'run.json'} (ended: interrupted), " + _and(["trajectory.npz", *extra])
    t = summary["t_reached"]
    sys.stderr.write(f"ravs-joint servo: interrupted by {summary['signal']} at t = {t:.2f} s of "
                     f"{duration:g} s: wrote {files}\n")
    return 128 + int(signal.Signals[summary["signal"]])


def _and(names: list[str]) -> str:
    """``a, b and c``."""
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


def cmd_servo(a: argparse.Namespace) -> int:
    from ..robot import RobotModel
    from ..sim.outputs import BAG, VIDEO
    from ..sim.run import resolve_config, run_servo

    sinks = []
    if a.bag:
        from ..bag import BagSink
        sinks.append(BagSink())          # refused here, before the run, without the extra
    cfg = resolve_config(**run_kwargs(a))
    out = Path(a.out)
    robot = RobotModel.from_config(cfg["robot"])
    try:
        summary, _ = run_servo(cfg, out, robot=robot, video=out / VIDEO if a.video else None, interruptible=True,
                               sinks=sinks)
    except RavsError:
        raise
    except Exception:      # a bug: the traceback follows; say first what was kept of the run
        if (out / "run.json").is_file():
            sys.stderr.write(f"ravs-joint servo: internal error (a bug, its traceback below): wrote {out / 'run.json'} "
                             "(ended: error) and trajectory.npz with the ticks done\n")
        raise
    warning = robot.limit_warning()
    if warning:   # after the run: a refusal before it stays one line
        sys.stderr.write(f"ravs-joint servo: warning: {warning}\n")
    extra = [n for n, asked in ((VIDEO, a.video), (BAG, a.bag)) if asked and (out / n).is_file()]
    if summary["ended"] == "interrupted":
        return _interrupted(summary, cfg["sim"]["duration"], out, extra)
    if not a.quiet:
        fe, lr = summary["final_error"], summary["limit_ratios"]
        print(f"{cfg['robot']['name']} + {cfg['camera']['name']}, {cfg['task']['name']}, planner {cfg['planner']['name']}, "
              f"initial {cfg['initial']['dx_mm']:.1f} mm, {cfg['initial']['dy_mm']:.1f} mm, {cfg['initial']['dphi_deg']:.1f} deg")
        if robot.limits.defaulted:
            print(f"  limits defaulted (default_limits): {', '.join(robot.limits.defaulted)}")
        print(f"  converged {summary['converged']}  final dx {fe['dx_mm']:.4f} mm  dy {fe['dy_mm']:.4f} mm  "
              f"dphi {fe['dphi_deg']:.4f} deg  ({fe['px']:.3f} px)")
        if not summary["converged"]:
            print(f"  not converged: {summary['why_not_converged']}")
        print(f"  t_r {_fmt(summary['t_r'])} s  t_phi {_fmt(summary['t_phi'])} s  t_settle {_fmt(summary['t_settle'])} s  "
              f"(bound {summary['t_bound']:.3f} s, limited by {summary['t_bound_parts']['limiting']})")
        print(f"  limit ratios: velocity {lr['velocity']:.3f}  acceleration {lr['acceleration']:.3f}  jerk {lr['jerk']:.3f}  "
              f"positions {'ok' if summary['position_limit_ok'] else 'OUT OF RANGE'}")
        print(f"  wrote {Path(a.out) / 'run.json'}, " + _and(["trajectory.npz", *extra]))
    return EXIT_OK


def cmd_export_bag(a: argparse.Namespace) -> int:
    from ..bag import export_bag
    path, counts = export_bag(a.run_dir, a.out)
    if not a.quiet:
        print(f"wrote {path}: {sum(counts.values())} messages on {len(counts)} topics "
              f"({counts.get('/camera/image/compressed', 0)} images, {counts.get('/joint_states', 0)} joint states)")
    return EXIT_OK


def cmd_run(a: argparse.Namespace) -> int:
    """``ravs-joint run``: the servo in real time (:mod:`ravs_joint.realtime.run`)."""
    from ..realtime.run import resolve_run_config, run_command
    from ..robot import RobotModel

    cfg = resolve_run_config(driver=a.driver, camera_source=a.camera_source, **run_kwargs(a))
    out = Path(a.out)
    robot = RobotModel.from_config(cfg["robot"])
    summary, _, _ = run_command(cfg, out, robot=robot, interruptible=True)
    if summary["ended"] == "interrupted":
        return _interrupted(summary, cfg["sim"]["duration"], out, False)
    if not a.quiet:
        fe, lr, rt = summary["final_error"], summary["limit_ratios"], summary["realtime_loop"]
        tm = rt["timing"]
        print(f"{cfg['robot']['name']} + {cfg['camera']['name']}, {cfg['task']['name']}, driver {rt['driver']}, "
              f"camera {rt['camera_source']}, planner {cfg['planner']['name']}, detector {cfg['detector']['kind']}")
        if summary["watchdog_trip"] is not None:
            w = summary["watchdog_trip"]
            print(f"  watchdog {w['status']} at {w['t_trigger']:.3f} s: {w['detail']}; at rest at {w['t_at_rest']:.3f} s")
        print(f"  ended {summary['ended']} at {_fmt(summary['t_reached'])} s  converged {summary['converged']}  "
              f"final dx {fe['dx_mm']:.4f} mm  dy {fe['dy_mm']:.4f} mm  dphi {fe['dphi_deg']:.4f} deg")
        pe = tm["period_error_ms"]
        print(f"  loop {tm['ticks']} ticks at {tm['T_R_ms']:g} ms ({rt['scheduling']}): period error p50 {_fmt(pe['p50'])} "
              f"p99 {_fmt(pe['p99'])} max {_fmt(pe['max'])} ms, missed deadlines {tm['missed_deadlines']} "
              f"(longest run {tm['longest_missed_run']})")
        print(f"  limit ratios: velocity {lr['velocity']:.3f}  acceleration {lr['acceleration']:.3f}  jerk {lr['jerk']:.3f}  "
              f"positions {'ok' if summary['position_limit_ok'] else 'OUT OF RANGE'}")
        print(f"  wrote {out / 'run.json'} and trajectory.npz")
    return EXIT_OK


def cmd_check_robot(a: argparse.Namespace) -> int:
    """Report the robot; exit 2 (after the report) if its home camera does not look down."""
    from ..robot import RobotModel
    from ..robot.tilt import MAX_TILT_DEG, refuse_tilted
    from ..config import load_named
    from ..sim.resolve import resolve_robot

    cfg = resolve_robot(**robot_kwargs(a), defaults=load_named("planner", "default"))
    robot = RobotModel.from_config(cfg)
    info = robot.describe()
    lim = robot.limits
    problems = []
    clearance = np.minimum(robot.home_angles - lim.lower, lim.upper - robot.home_angles)
    span = lim.upper - lim.lower
    for name, kind, c, r in zip(lim.names, robot.joint_kinds, clearance, span):
        # 0.3 rad for a revolute joint; a prismatic one in metres, the same share of its stroke (at most 5 cm)
        near, unit = (min(0.05, 0.15 * r), "m") if kind == "prismatic" else (0.3, "rad")
        if np.isfinite(c) and c < near:
            problems.append(f"joint {name} is {c:.3f} {unit} from a position limit at home")
    if info["jacobian_condition"] > 100:
        problems.append(f"camera Jacobian condition number {info['jacobian_condition']:.1f} at home: near a singularity")
    J = robot.camera_jacobian(robot.home_q)
    if np.linalg.matrix_rank(J[[0, 1, 5]], tol=1e-6) < 3:
        problems.append("the camera cannot translate in x, y and turn about its optical axis at home")
    if robot.nv < 6:
        problems.append(f"{robot.nv} DoF: camera height and tilt are held only in the least-squares sense")
    tilt = robot.home_tilt()
    if tilt.total > MAX_TILT_DEG:
        problems.append(f"camera optical axis at home is tilted {tilt.text()}, more than {MAX_TILT_DEG:g} deg: servo refuses it")
    warning = robot.limit_warning()
    if warning:
        problems.append(warning)
    info["problems"] = problems
    info["limits"] = {n: {"velocity": float(v), "acceleration": float(ac), "jerk": float(j), "lower": float(lo), "upper": float(hi)}
                      for n, v, ac, j, lo, hi in zip(lim.names, lim.velocity, lim.acceleration, lim.jerk, lim.lower, lim.upper)}
    if a.json:
        print(json.dumps(info, indent=2))
    else:
        _print_robot_report(info, robot)
    if warning and tilt.total <= MAX_TILT_DEG:   # one line on stderr either way
        sys.stderr.write(f"ravs-joint check-robot: warning: {warning}\n")
    refuse_tilted(tilt, robot.name)
    return EXIT_OK


def _print_robot_report(info: dict[str, Any], robot: Any) -> None:
    """check-robot's report as text: ``info`` from :meth:`RobotModel.describe` with its problems."""
    lim = robot.limits
    print(f"robot {info['name']}  ({info['urdf']})")
    print(f"  DoF {info['dof']} (nq {info['nq']}), ee frame {info['ee_frame']}")
    print(f"  {'joint':<24}{'home':>9}{'lower':>9}{'upper':>9}{'vel':>8}{'acc':>8}{'jerk':>9}")
    for n, h in zip(lim.names, robot.home_angles):
        L = info["limits"][n]
        print(f"  {n:<24}{h:>9.4f}{L['lower']:>9.3f}{L['upper']:>9.3f}{L['velocity']:>8.3f}{L['acceleration']:>8.2f}{L['jerk']:>9.1f}")
    if lim.defaulted:
        print(f"  limits defaulted (default_limits: acceleration = 2 x velocity /s, jerk = 10 x acceleration /s): "
              f"{', '.join(lim.defaulted)}")
    p, zc, g = info["camera_position"], info["camera_z_axis"], info["gravity"]
    print(f"  camera at home: position ({p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f}) m, optical axis ({zc[0]:.3f}, {zc[1]:.3f}, {zc[2]:.3f})")
    print(f"  camera tilt at home: {robot.home_tilt().text()}, gravity ({g[0]:g}, {g[1]:g}, {g[2]:g})")
    print(f"  camera Jacobian at home: condition number {info['jacobian_condition']:.2f}, sigma_min {info['jacobian_sigma_min']:.4f}")
    print("  problems: " + ("none" if not info["problems"] else ""))
    for pr in info["problems"]:
        print(f"    - {pr}")


def cmd_demo(a: argparse.Namespace) -> int:
    from ..sim.run import resolve_config, run_servo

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
    from ..experiments.detection import export_dataset
    n = export_dataset(a.task, a.scene, a.n, a.out, [c for c in a.cameras.split(",") if c], a.seed, a.initial, a.split,
                       a.quiet)
    if not a.quiet:
        print(f"wrote {n} images and labels under {a.out}")
    return EXIT_OK


def cmd_train(a: argparse.Namespace) -> int:
    if a.backend == "yolo":
        return _train_yolo(a)
    from ..experiments.detection import format_summary, train_folder
    fig = train_folder(a.data, a.out, batch=a.batch, lr=a.lr, init=a.init, from_scratch=a.from_scratch,
                       val_fraction=a.val, seed=a.seed, threads=a.threads, task=a.task, quiet=a.quiet, paste=a.paste,
                       mine=a.mine, **({} if a.epochs is None else {"epochs": a.epochs}))
    start = f"from {fig['init']}" if fig["init"] else "from scratch"
    print(f"trained {start} on {fig['train_images']} images in {fig['minutes']:.1f} min, loss {fig['loss_first']:.3f} -> "
          f"{fig['loss_last']:.3f}; wrote {a.out}")
    if fig.get("val_images"):
        cut = fig["presence"]
        print(f"validation ({fig['val_images']} images; presence threshold {cut['threshold']:.2f} learned: keeps "
              f"{cut['hits_kept']:.1%} of {cut['hits']} candidates on the target, refuses {cut['misses_refused']:.1%} "
              f"of {cut['misses']} elsewhere):")
        print(format_summary(fig))
        if fig["warnings"]:
            print(f"warning: poor validation figures: {'; '.join(fig['warnings'])}. Label more images like those it "
                  "misses, train longer (--epochs), or check the labels", file=sys.stderr)
    return EXIT_OK


def _train_yolo(a: argparse.Namespace) -> int:
    """``train --backend yolo``: an Ultralytics OBB model from its YAML (:mod:`..experiments.yolo_train`)."""
    from ..experiments.yolo_train import YoloTrainParams, train_yolo
    if a.init is not None:
        raise ConfigError("--init: the yolo backend trains from the model YAML only (no pretrained weights)")
    cfg = {**({} if a.epochs is None else {"epochs": a.epochs}), "batch": a.batch, "imgsz": a.imgsz, "model_yaml": a.model_yaml, "seed": a.seed,
           "onnx": a.onnx, **({} if a.threads is None else {"threads": a.threads})}
    fig = train_yolo(a.data, a.out, YoloTrainParams.from_config(cfg, "train"),
                     log=(lambda *_: None) if a.quiet else print)
    val = fig["val"]
    print(f"trained {fig['model_yaml']} on {fig['n_train']} images in {fig['train_s'] / 60:.1f} min; validation "
          f"({fig['n_val']} images): mAP50 {val.get('metrics/mAP50(B)', float('nan')):.3f}, mAP50-95 "
          f"{val.get('metrics/mAP50-95(B)', float('nan')):.3f}; wrote {', '.join(fig['files'])}")
    return EXIT_OK


def cmd_eval(a: argparse.Namespace) -> int:
    import torch
    from ..experiments.detection import eval_indices, evaluate, format_summary, make_detector
    from ..perception.dataset import open_dataset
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
    from ..experiments.detection import detect_media
    s = detect_media(a.model, a.out, video=a.video, images=a.images, task=a.task, fps=a.fps, quiet=a.quiet)
    if s["skipped"]:
        sys.stderr.write(f"ravs-joint detect: warning: skipped {s['skipped']} of {s['skipped'] + s['frames']} images "
                         f"that OpenCV cannot read (the first: {s['first_skipped']}); detections.csv has no row for "
                         "them\n")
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


def _bench_speed(a: argparse.Namespace, common: dict[str, Any]) -> dict[str, Path]:
    from ..experiments.speed import DEFAULT_V, bench_speed
    try:
        speeds = [float(x) for x in a.v.split(",") if x.strip() != ""] if a.v else list(DEFAULT_V)
    except ValueError:
        raise ConfigError(f"--v: expected comma-separated speeds in m/s, got {a.v!r}") from None
    robots = [x for x in a.robots.split(",") if x.strip()] if a.robots else None
    return bench_speed(a.out, speeds=speeds, robots=robots, planners=a.planners.split(","), seed=a.seed or 0, **common)


def _bench_clock(a: argparse.Namespace) -> int:
    from ..outdir import output_folder, replacing
    from ..realtime.probe import bench_clock
    priorities = _int_list(a.priorities, "--priorities") or []
    if a.json is None:
        bench_clock(priorities, a.period, a.duration, a.spin)
        return EXIT_OK
    path = Path(a.json)
    with output_folder(path.parent, "--json"):        # an unwritable path is refused before the probes
        rows = bench_clock(priorities, a.period, a.duration, a.spin)
        with replacing(path) as tmp:
            tmp.write_text(json.dumps(rows, indent=2) + "\n")
    print(f"wrote {path}")
    return EXIT_OK


def cmd_bench(a: argparse.Namespace) -> int:
    from ..experiments.bench import bench_paper, bench_transfer
    from ..bars import progress_bar
    if a.bench_command == "compute":
        from ..experiments.compute import main as compute_main
        return compute_main([*(["--json", a.json] if a.json else []), *(["--quick"] if a.quick else [])])
    if a.bench_command == "clock":
        return _bench_clock(a)
    if a.jobs is not None and a.jobs < 1:
        raise ConfigError(f"--jobs: must be at least 1, got {a.jobs}")
    if a.address is not None and a.executor != "ray":
        raise ConfigError("--address: only with --executor ray")
    indices = _int_list(a.indices, "--indices")
    if indices is not None and any(not 0 <= i <= 10 for i in indices):
        raise ConfigError(f"--indices: runs of a set are 0..10, got {a.indices}")
    bar = None if a.quiet else progress_bar("run")
    overrides = [*a.overrides, *(["robot.default_limits=true"] if a.default_limits else [])]
    common = dict(n_jobs=a.jobs, overrides=overrides, indices=indices, duration=a.duration, faults=a.fault, progress=bar,
                  executor=a.executor, address=a.address)
    if a.bench_command == "paper":
        planners = a.planners.split(",") if a.planners else None
        paths = bench_paper(a.out, config=a.config, planners=planners, quick=a.quick, seed=a.seed, **common)
    elif a.bench_command == "speed":
        paths = _bench_speed(a, common)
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


def cmd_add_robot(a: argparse.Namespace) -> int:
    from ..experiments.add_robot import request_from_args, write_robot

    req = request_from_args(a.urdf, a.ee_frame, a.lock, a.limits, a.default_limits, a.camera, a.task, a.out,
                           mjcf=a.mjcf)
    _, lines = write_robot(req, a.out)
    print("\n".join(lines))
    return EXIT_OK
