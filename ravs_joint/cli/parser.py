"""The ``ravs-joint`` command line: its parser (every subcommand and option)."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from .. import __version__
from ..config import available
from ..sim.faults import FORMS
from ..sim.records import RECORD_BUDGET, max_duration, size_text

EXIT_OK, EXIT_INTERNAL, EXIT_INPUT = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(EXIT_INPUT)

    def _get_values(self, action: argparse.Action, arg_strings: list[str]):  # type: ignore[override]
        # '--OPT=--' reaches an option of one value as [] (argparse drops the '--'), which it then
        # stores as an empty list; refuse it as the missing value it is
        if action.option_strings and action.nargs is None and arg_strings in (["--"], []):
            self.error(f"argument {'/'.join(action.option_strings)}: expected one argument (a value, not '--')")
        return super()._get_values(action, arg_strings)


def robot_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("robot (--robot, or --urdf / --mjcf with --ee-frame)")
    g.add_argument("--robot", help=f"packaged robot config name ({', '.join(available('robots'))}) or a robot YAML")
    g.add_argument("--urdf", help="URDF file, or an example-robot-data name / erd:<path>")
    g.add_argument("--mjcf", help="MJCF (MuJoCo XML) file, instead of --urdf")
    g.add_argument("--ee-frame", help="frame the camera is mounted on")
    g.add_argument("--home-q", help="home joint values Q1,..,Qn (rad, one per joint after locking); "
                                    "write --home-q=-1.5,... when the first value is negative")
    g.add_argument("--camera-mount", help="camera optical frame in the ee frame: X,Y,Z,ROLL,PITCH,YAW (m, rad)")
    g.add_argument("--limits", help="limits YAML: joints: {NAME: {velocity, acceleration, jerk}}, and optionally "
                                    "default_limits: true")
    g.add_argument("--lock", help="joints to lock: J1,J2 or J1=POS,J2=POS (rad or m)")
    g.add_argument("--default-limits", action="store_true",
                   help="a joint without an acceleration or jerk limit gets the documented defaults (acceleration = "
                        "2 x velocity /s, jerk = 10 x acceleration /s); each value defaulted is named in the output "
                        "and in run.json's robot_info.limits_defaulted")


def duration_help(default: str) -> str:
    """The help of a ``--duration`` option: simulated seconds, and the record budget that bounds them."""
    return (f"simulated seconds ({default}); at most what a run's per-tick records fit in {size_text(RECORD_BUDGET)}: "
            f"about {max_duration(0.002, 6) / 60:.0f} min at a 500 Hz controller with 6 joints (a longer one is "
            "refused with the limit for its robot)")


def run_args(p: argparse.ArgumentParser, faults: bool = True, world: bool = True) -> None:
    """What one run servoes and how: camera, task, scene, initial error, planner, detector, time,
    overrides (and ``--fault``, unless ``faults`` is False; ``--world`` unless ``world`` is False:
    ``run`` takes its world from ``--driver``)."""
    p.add_argument("--camera", default="d435", help=f"camera name ({', '.join(available('cameras'))}) or YAML file")
    p.add_argument("--task", default="dsub", help=f"task ({', '.join(available('tasks'))}) or YAML file")
    p.add_argument("--scene", default="normal", help="normal | clutter")
    p.add_argument("--initial", default="large", help="small | large | DX_MM,DY_MM,DPHI_DEG (--initial=-30,20,5 if negative)")
    p.add_argument("--index", type=int, default=0, help="run of the initial-error set, 0-10")
    p.add_argument("--planner", default=None, help="joint | joint-position | cartesian | ibvs (default: joint)")
    p.add_argument("--detector", default=None, help="oracle (default) | classical | cnn | yolo (an Ultralytics OBB model: "
                                                    "--set detector.weights=M.pt or M.onnx; pip install ravs-joint[yolo])")
    p.add_argument("--duration", type=float, default=None, help=duration_help("default 20"))
    if world:
        p.add_argument("--world", default=None, choices=("kinematic", "mujoco"),
                       help="kinematic (default: the project's simulator, joints follow their commands exactly) | "
                            "mujoco (MuJoCo's physics and its rendered camera; pip install ravs-joint[mujoco]; "
                            "settings under --set sim.mujoco.KEY=VALUE)")
    p.add_argument("--seed", type=int, default=None, help="random seed (default 0)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override any resolved configuration value by its dotted run.json key")
    if faults:
        fault_arg(p)


def bench_default_limits(p: argparse.ArgumentParser) -> None:
    """``--default-limits`` of a bench: ``robot.default_limits=true`` in every run."""
    p.add_argument("--default-limits", action="store_true",
                   help="documented defaults for the acceleration and jerk limits a robot does not give, in every run "
                        "(as --set robot.default_limits=true)")


def executor_args(p: argparse.ArgumentParser) -> None:
    """``--jobs``, ``--executor`` and ``--address`` of a bench grid."""
    p.add_argument("--jobs", type=int, default=None,
                   help="parallel runs: processes (default 2); with --executor ray the CPUs of the local Ray it starts "
                        "(default all of this host's), or with --address the most tasks in flight (default no cap)")
    p.add_argument("--executor", choices=("local", "ray"), default="local",
                   help="local: processes on this host (default); ray: each run a Ray task, its files sent back here "
                        "(pip install ravs-joint[cluster])")
    p.add_argument("--address", default=None, metavar="ADDR",
                   help="with --executor ray: join a running cluster (auto: the one `ray start` made here, or "
                        "RAY_ADDRESS; or HOST:PORT); without it a local Ray is started and shut down at the end")


def fault_arg(p: argparse.ArgumentParser, every: str = "") -> None:
    """``--fault SPEC``, repeatable (:mod:`ravs_joint.sim.faults`)."""
    p.add_argument("--fault", action="append", default=[], metavar="SPEC",
                   help=f"inject a fault{every}, repeatable: " + ", ".join(FORMS) + " (T0, DUR, TAU in s; P a fraction "
                        "0-1; PX pixels along the image x; MS the std of an extra per-frame delay in ms); "
                        "recorded in run.json's faults")


def robot_kwargs(a: argparse.Namespace) -> dict[str, Any]:
    """The robot options of a parsed command line, as :func:`~ravs_joint.sim.resolve.resolve_robot` takes them."""
    return dict(robot=a.robot, urdf=a.urdf, mjcf=a.mjcf, ee_frame=a.ee_frame, home_q=a.home_q, camera_mount=a.camera_mount,
                limits=a.limits, lock=a.lock, default_limits=a.default_limits)


def run_kwargs(a: argparse.Namespace) -> dict[str, Any]:
    """The robot and run options of a parsed command line, as ``resolve_config`` takes them."""
    return dict(robot_kwargs(a), camera=a.camera, task=a.task, scene=a.scene, initial=a.initial, index=a.index,
                planner=a.planner, detector=a.detector, duration=a.duration, seed=a.seed, overrides=a.overrides,
                faults=getattr(a, "fault", None), world=getattr(a, "world", None))


def realtime_run_args(sub: Any) -> None:
    """``run``: the servo in real time on a driver and a camera source, with the watchdog."""
    from ..realtime.registry import DRIVERS, SOURCES, forms
    r = sub.add_parser("run", help="run the servo in real time on a robot driver and a camera source, with a watchdog; "
                                   "writes run.json + trajectory.npz as servo does (--driver sim: the dry run)")
    r.add_argument("--driver", default="sim", help=f"{forms(DRIVERS)} (default sim: the simulated robot in real time, "
                                                   "nothing moves)")
    r.add_argument("--camera-source", default="render", help=f"{forms(SOURCES)} (default render: the project's renderer "
                                                             "draws the simulated robot's view)")
    robot_args(r)
    run_args(r, faults=False, world=False)
    r.add_argument("--out", required=True, help="output folder, as servo's (run.json, trajectory.npz)")
    r.add_argument("--quiet", action="store_true", help="print nothing but errors")


def speed_args(bsub: Any) -> None:
    """``bench speed``: v_max x robots x planners x initial errors, the oracle detector."""
    q = bsub.add_parser("speed", help="v_max sweep (the other Cartesian limits scaled with it, capped by the joint limits) "
                                      "x robots x planners x initial errors, oracle detector")
    q.add_argument("--v", default=None, help="comma-separated linear speeds v_max, m/s (default 0.05,0.1,0.2,0.3,0.5)")
    q.add_argument("--robots", default=None, help="comma-separated ROBOT or ROBOT:CAMERA (default "
                                                  "ur5e,lrmate200id7l:aca2040,panda,xarm7; camera d435 unless given)")
    q.add_argument("--planners", default="joint,cartesian,ibvs,joint-position",
                   help="comma-separated (default joint,cartesian,ibvs,joint-position)")
    q.add_argument("--indices", default=None, help="runs of each initial set, small and large (default 2,7)")
    q.add_argument("--duration", type=float, default=8.0, help=duration_help("per run, default 8"))
    executor_args(q)
    q.add_argument("--seed", type=int, default=None, help="random seed (default 0)")
    q.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a value of every run (after the sweep's own limits)")
    fault_arg(q, " into every run")
    bench_default_limits(q)
    q.add_argument("--out", required=True, help="output folder (results.csv, report.md, plots/, runs/)")
    q.add_argument("--quiet", action="store_true", help="no progress bar")


def add_robot_args(sub: Any) -> None:
    """``add-robot``: a robot config written from a URDF alone (ee frame, lock, mount, home by IK, limits)."""
    r = sub.add_parser("add-robot", help="write a robot YAML from a URDF: ee frame, joints to lock, camera mount along "
                                         "the tool axis, a camera-down home found by IK, the limits")
    src = r.add_mutually_exclusive_group(required=True)
    src.add_argument("--urdf", help="URDF file, or an example-robot-data name / erd:<path>")
    src.add_argument("--mjcf", help="MJCF (MuJoCo XML) file; its keyframe 'home', if any, is the first IK seed")
    r.add_argument("--ee-frame", help="frame the camera is mounted on (default: proposed, the tip of the chain)")
    r.add_argument("--lock", help="joints to lock: J1,J2 or J1=POS,J2=POS (rad or m); joints that do not move the "
                                  "ee frame are locked anyway")
    r.add_argument("--limits", help="limits YAML: joints: {NAME: {velocity, acceleration, jerk}} (URDFs carry no "
                                    "acceleration or jerk)")
    r.add_argument("--default-limits", action="store_true", help="write default_limits: true (documented defaults "
                                                                   "for the acceleration and jerk limits not given)")
    r.add_argument("--camera", default="d435", help=f"camera name ({', '.join(available('cameras'))}) or YAML: picks "
                                                    "the task's working distance")
    r.add_argument("--task", default="dsub", help=f"task ({', '.join(available('tasks'))}) or YAML: its working distance")
    r.add_argument("--out", required=True, help="robot YAML to write (ROBOT.yaml)")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="ravs-joint", description="Robot-agnostic visual servoing with joint-space planning.")
    p.add_argument("--version", action="version", version=f"ravs-joint {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    s = sub.add_parser("servo", help="run one closed-loop servo simulation and write run.json + trajectory.npz")
    robot_args(s)
    run_args(s)
    s.add_argument("--out", required=True, help="output folder; a run there before is replaced whole: its run.json, "
                                                "trajectory.npz, video.mp4 and run.mcap are removed first (other files are left alone)")
    s.add_argument("--video", action="store_true", help="also write OUT/video.mp4: the camera view with the detected OBB, "
                                                        "the target and the OBB's path (rendered even for the oracle)")
    s.add_argument("--bag", action="store_true", help="also write OUT/run.mcap: the run as a ROS 2 bag (MCAP) for "
                                                      "Foxglove, RViz 2 and PlotJuggler (needs: pip install ravs-joint[bag])")
    s.add_argument("--quiet", action="store_true", help="print nothing but errors")

    eb = sub.add_parser("export-bag", help="write a finished run's ROS 2 bag (MCAP) from its run.json and trajectory.npz, "
                                           "the camera images drawn again")
    eb.add_argument("run_dir", metavar="RUN_DIR", help="the run's folder (servo --out)")
    eb.add_argument("--out", default=None, metavar="FILE", help="the bag to write (default RUN_DIR/run.mcap)")
    eb.add_argument("--quiet", action="store_true", help="print nothing but errors")

    c = sub.add_parser("check-robot", help="load a robot and report DoF, limits, camera pose at home and problems")
    robot_args(c)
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
    t.add_argument("--backend", default="cnn", choices=("cnn", "yolo"),
                   help="cnn (default): this project's network; yolo: an Ultralytics OBB model from its YAML, nothing "
                        "downloaded (pip install ravs-joint[yolo]); --lr, --val, --init and --task are the cnn's")
    t.add_argument("--model-yaml", default="yolov8n-obb.yaml",
                   help="yolo: the architecture, a YAML file or one Ultralytics ships with its scale letter "
                        "(default yolov8n-obb.yaml; e.g. yolo11n-obb.yaml)")
    t.add_argument("--imgsz", type=int, default=640, help="yolo: square network input in px (default 640)")
    t.add_argument("--onnx", action="store_true", help="yolo: also export OUT.onnx (runs with onnxruntime alone)")
    t.add_argument("--epochs", type=int, default=None,
                   help="passes over the training images (default: cnn 250, yolo 100)")
    t.add_argument("--batch", type=int, default=16, help="images per step (default 16)")
    t.add_argument("--lr", type=float, default=0.01, help="SGD learning rate (default 0.01)")
    t.add_argument("--val", type=float, default=0.25, help="validation share of a flat folder (default 0.25)")
    t.add_argument("--init", default=None, help="start from a weights file or a task's shipped weights (default dsub)")
    t.add_argument("--from-scratch", action="store_true", help="start from untrained networks instead of --init's")
    t.add_argument("--no-paste", dest="paste", action="store_false",
                   help="do not re-composite images (pasting the labelled objects onto the other images)")
    t.add_argument("--no-mine", dest="mine", action="store_false", help="do not mine the locator's hard negatives")
    t.add_argument("--task", default=None, help="task name stored in the weights (default: the folder's name)")
    t.add_argument("--threads", type=int, default=None, help="torch threads (default: all cores)")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--quiet", action="store_true")

    ev = sub.add_parser("eval-detector", help="mAP50, mAP50-95, detection rate, centre/angle errors and latency on a folder")
    ev.add_argument("--model", required=True, help="weights file, a task with shipped weights (dsub, horse), classical, "
                                                    "or an Ultralytics OBB model (.pt or .onnx)")
    ev.add_argument("--data", required=True, help="YOLO-OBB folder (its val/ split if it has one, else every image)")
    ev.add_argument("--task", default=None, help="task for --model classical (its aspect)")
    ev.add_argument("--json", default=None, help="also write the figures to this JSON file")
    ev.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")

    dt = sub.add_parser("detect", help="run a detector on a video or an image folder: CSV of OBBs and an annotated video")
    src = dt.add_mutually_exclusive_group(required=True)
    src.add_argument("--video", help="video file (anything OpenCV reads)")
    src.add_argument("--images", help="folder of images, in name order")
    dt.add_argument("--model", required=True, help="weights file, a task with shipped weights, classical, "
                                                    "or an Ultralytics OBB model (.pt or .onnx)")
    dt.add_argument("--task", default=None, help="task for --model classical")
    dt.add_argument("--fps", type=float, default=30.0, help="frame rate for --images (default 30)")
    dt.add_argument("--out", required=True, help="output folder (detections.csv, annotated.mp4)")
    dt.add_argument("--quiet", action="store_true")

    b = sub.add_parser("bench", help="experiment grids in parallel, resumable: paper (Tables II-IV), transfer (every robot), speed (v_max sweep); compute (costs); clock (the machine's timing)")
    bsub = b.add_subparsers(dest="bench_command", required=True, parser_class=_Parser)
    bp = bsub.add_parser("paper", help="the paper's grid (2 systems x 2 tasks x 2 scenes x 2 sets x 11 runs) per planner")
    bp.add_argument("--quick", action="store_true", help="one run per cell (index 8 of each set)")
    bp.add_argument("--planners", default=None, help="comma-separated: joint, joint-position, cartesian, ibvs (default: the configuration's, joint,cartesian)")
    bp.add_argument("--config", default="paper", help="bench configuration name or YAML (default: paper, the reproduction configuration)")
    bc = bsub.add_parser("compute", help="what the loop costs: per-detection planning (6, 7, 12 DoF), detectors, renderer, "
                                         "real-time factors of a 20-s run (oracle; cnn in clutter)")
    bc.add_argument("--json", default=None, metavar="FILE", help="also write the figures to FILE (JSON)")
    bc.add_argument("--quick", action="store_true", help="few samples and 2-s runs (a smoke test)")
    bk = bsub.add_parser("clock", help="what this machine gives a lone periodic loop: its wake-up lateness per "
                                       "scheduling, against the watchdog's deadline margin")
    bk.add_argument("--period", type=float, default=0.002, help="s between wake-ups (default 0.002, the UR5e's T_R)")
    bk.add_argument("--duration", type=float, default=60.0, help="s per probe (default 60)")
    bk.add_argument("--priorities", default="10,0", help="comma-separated SCHED_FIFO priorities, 0 normal (default 10,0)")
    bk.add_argument("--spin", type=float, default=0.0, help="also probe busy-waiting the last SPIN s of each period")
    bk.add_argument("--json", default=None, metavar="FILE", help="also write the rows to FILE (JSON)")
    bt = bsub.add_parser("transfer", help="the dsub task with the same weights on every robot config, small and large errors")
    bt.add_argument("--robots", default=None, help=f"comma-separated robot configs (default all: {', '.join(available('robots'))})")
    bt.add_argument("--planners", default="joint,cartesian", help="comma-separated (default joint,cartesian)")
    bt.add_argument("--camera", default="d435")
    bt.add_argument("--task", default="dsub")
    bt.add_argument("--scene", default="normal", help="normal | clutter (default normal)")
    bt.add_argument("--detector", default="cnn", help="cnn (default) | classical | oracle")
    bt.add_argument("--quick", action="store_true", help="three runs per set (indices 0, 4, 8) instead of 11")
    for q in (bp, bt):
        executor_args(q)
        q.add_argument("--indices", default=None, help="runs of each set, e.g. 0,4,8 (default all 11)")
        q.add_argument("--duration", type=float, default=None, help=duration_help("per run, default 20, the paper's"))
        q.add_argument("--seed", type=int, default=None, help="random seed (default 0)")
        q.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                       help="override a value of every run (after the configuration's own)")
        fault_arg(q, " into every run")
        bench_default_limits(q)
        q.add_argument("--out", required=True, help="output folder (results.csv, report.md, plots/, runs/)")
        q.add_argument("--quiet", action="store_true", help="no progress bar")
    speed_args(bsub)

    add_robot_args(sub)
    realtime_run_args(sub)

    d = sub.add_parser("demo", help="UR5e, dsub, large initial error, both planners side by side")
    d.add_argument("--out", default="runs/demo", help="output folder (default runs/demo)")
    d.add_argument("--index", type=int, default=3, help="run of the large set (default 3)")
    return p
