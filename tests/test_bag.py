"""A servo run as a ROS 2 bag (issue 15, point 1): ``servo --bag`` writes OUT/run.mcap, which
``rosbags`` and the ``mcap`` package (its ROS 2 decoder) both read back with every topic, one joint
state per control tick equal to trajectory.npz, the tf tree of the links and the camera, the
camera's intrinsics and the URDF; ``export-bag`` draws the same images again from the folder."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from collections import defaultdict
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

pytest.importorskip("rosbags")
pytest.importorskip("mcap_ros2")

from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402
from rosbags.highlevel import AnyReader  # noqa: E402

from ravs_joint.bag import TOPICS, BagSink  # noqa: E402
from ravs_joint.bag.messages import EPOCH_NS  # noqa: E402
from ravs_joint.bag.tree import CAMERA, OBJECT, TABLE, WORLD, RobotTree  # noqa: E402
from ravs_joint.cli import main  # noqa: E402
from ravs_joint.sim.run import resolve_config, run_servo  # noqa: E402

from conftest import robot  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SERVO = ["servo", "--robot", "ur5e", "--camera", "d435", "--task", "dsub", "--scene", "normal", "--detector", "oracle",
         "--duration", "2"]


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("bag") / "run"
    assert main([*SERVO, "--bag", "--quiet", "--out", str(out)]) == 0
    return out


def read_rosbags(path: Path) -> dict[str, list]:
    """topic -> [(log time ns, message)] read with rosbags."""
    msgs: dict[str, list] = defaultdict(list)
    with AnyReader([path]) as r:
        types = {c.topic: c.msgtype for c in r.connections}
        assert types == TOPICS
        for c, t, raw in r.messages():
            msgs[c.topic].append((t, r.deserialize(raw, c.msgtype)))
    return msgs


def read_mcap(path: Path) -> dict[str, list]:
    """topic -> [(log time ns, message)] read with mcap and its ROS 2 decoder."""
    msgs: dict[str, list] = defaultdict(list)
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert {ch.topic: summary.schemas[ch.schema_id].name for ch in summary.channels.values()} == TOPICS
        assert {ch.message_encoding for ch in summary.channels.values()} == {"cdr"}
        for _, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
            msgs[channel.topic].append((message.log_time, decoded))
    return msgs


def test_the_bag_reads_back_with_both_libraries(run):
    traj = np.load(run / "trajectory.npz", allow_pickle=False)
    doc = json.loads((run / "run.json").read_text())
    cam = doc["camera"]
    K = len(traj["t"])
    n_frames = int(round(doc["t_reached"] * cam["fps"])) + 1
    det_found = int(np.isfinite(traj["det_obb"][:, 0]).sum())
    ur5e = robot("ur5e")
    links = RobotTree(ur5e).links()
    for msgs in (read_rosbags(run / "run.mcap"), read_mcap(run / "run.mcap")):
        counts = {topic: len(v) for topic, v in msgs.items()}
        assert counts == {"/robot_description": 1, "/tf_static": 1, "/tf": K, "/joint_states": K, "/joint_command": K,
                          "/servo/twist": K, "/servo/error": K, "/servo/error_mm": K, "/servo/error_deg": K,
                          "/servo/status": len(doc["events"]), "/camera/image/compressed": n_frames,
                          "/camera/camera_info": n_frames, "/detection": det_found,
                          "/detection/marker": len(traj["det_t"])}, counts
        everything = [t for v in msgs.values() for t, _ in v]
        assert min(everything) == EPOCH_NS and max(everything) <= EPOCH_NS + round(doc["t_reached"] * 1e9) + round(
            doc["detector"]["latency"] * 1e9)
        for topic, v in msgs.items():
            times = [t for t, _ in v]
            assert all(b > a for a, b in zip(times, times[1:])) or topic == "/servo/status", topic
            assert all(b >= a for a, b in zip(times, times[1:])), topic
        # joint states: one per control tick, the joint values and the commands of trajectory.npz
        js = msgs["/joint_states"]
        assert [m.name for _, m in js[:1]] == [list(traj["joint_names"])]
        np.testing.assert_allclose(np.array([m.position for _, m in js]), traj["q"], rtol=0, atol=1e-9)
        np.testing.assert_allclose(np.array([m.velocity for _, m in js]), traj["qd_cmd"], rtol=0, atol=1e-9)
        stamps = np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for _, m in js])
        assert np.array_equal(stamps, [t for t, _ in js]) and np.all(np.diff(stamps) > 0)
        np.testing.assert_allclose((stamps - EPOCH_NS) * 1e-9, traj["t"], rtol=0, atol=1e-9)
        np.testing.assert_allclose(np.array([m.data for _, m in msgs["/joint_command"]]), traj["qd_cmd"], rtol=0, atol=1e-9)
        np.testing.assert_allclose([m.data for _, m in msgs["/servo/error_mm"]], 1e3 * np.hypot(*traj["err"][:, :2].T),
                                   rtol=0, atol=1e-9)
        # tf: the links and the camera's optical frame in one tree rooted at the base frame
        parent = {}
        for topic in ("/tf_static", "/tf"):
            for _, m in msgs[topic][:1]:
                for tr in m.transforms:
                    assert tr.child_frame_id not in parent, f"{tr.child_frame_id} has two parents"
                    parent[tr.child_frame_id] = tr.header.frame_id
        assert set(links) | {CAMERA, TABLE, OBJECT} <= set(parent)
        for frame in parent:
            seen = {frame}
            while frame != WORLD:
                frame = parent[frame]
                assert frame not in seen
                seen.add(frame)
        assert parent[CAMERA] == ur5e.ee_frame
        # the camera pose the tf chain gives at the last tick is the robot model's
        last = {tr.child_frame_id: tr for tr in msgs["/tf"][-1][1].transforms}
        static = {tr.child_frame_id: tr for tr in msgs["/tf_static"][0][1].transforms}
        pose = np.eye(4)
        frame = CAMERA
        while frame != WORLD:
            tr = (last.get(frame) or static[frame]).transform
            x, y, z, w = tr.rotation.x, tr.rotation.y, tr.rotation.z, tr.rotation.w
            R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                          [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                          [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
            M = np.eye(4)
            M[:3, :3], M[:3, 3] = R, [tr.translation.x, tr.translation.y, tr.translation.z]
            pose = M @ pose
            frame = parent[frame]
        truth = ur5e.camera_pose(ur5e.q_from_angles(traj["q"][-1]))
        np.testing.assert_allclose(pose[:3, 3], truth.translation, atol=1e-9)
        np.testing.assert_allclose(pose[:3, :3], truth.rotation, atol=1e-9)
        # camera_info: the camera config's intrinsics; the images are its size
        info = msgs["/camera/camera_info"][0][1]
        assert (info.width, info.height, info.distortion_model) == (cam["width"], cam["height"], "plumb_bob")
        np.testing.assert_array_equal(np.asarray(info.k).reshape(3, 3),
                                      [[cam["fx"], 0, cam["cx"]], [0, cam["fy"], cam["cy"]], [0, 0, 1]])
        np.testing.assert_array_equal(np.asarray(info.p).reshape(3, 4)[:, :3], np.asarray(info.k).reshape(3, 3))
        assert not np.any(info.d) and info.header.frame_id == CAMERA
        import cv2
        img = cv2.imdecode(np.frombuffer(bytes(msgs["/camera/image/compressed"][0][1].data), np.uint8), cv2.IMREAD_COLOR)
        assert img.shape == (cam["height"], cam["width"], 3)
        # the detection's corners around its centre, stamped with its frame's capture time
        _, poly = msgs["/detection"][0]
        corners = np.array([[p.x, p.y] for p in poly.polygon.points])
        i = int(np.flatnonzero(np.isfinite(traj["det_obb"][:, 0]))[0])
        np.testing.assert_allclose(corners.mean(axis=0), traj["det_obb"][i, :2], atol=1e-3)
        assert poly.header.stamp.sec * 10**9 + poly.header.stamp.nanosec == EPOCH_NS + round(traj["det_t"][i] * 1e9)
        # the URDF parses, and names every joint of the joint states
        text = msgs["/robot_description"][0][1].data
        urdf = ET.fromstring(text)
        assert urdf.tag == "robot" and set(traj["joint_names"]) <= {j.get("name") for j in urdf.iter("joint")}
        assert {link.get("name") for link in urdf.iter("link") if link.find("visual") is not None} >= set(links)
        assert pin.buildModelFromXML(text).nq == pin.buildModelFromUrdf(str(ur5e.urdf_path)).nq
        assert {s.message.split(" ")[0] for _, s in msgs["/servo/status"]} == {e["status"] for e in doc["events"]}
    assert sorted(p.name for p in run.iterdir()) == ["run.json", "run.mcap", "trajectory.npz"], "no temporary file left"


def test_export_bag_draws_the_images_the_run_saw(run, tmp_path, capsys):
    out = tmp_path / "again.mcap"
    assert main(["export-bag", str(run), "--out", str(out)]) == 0
    assert capsys.readouterr().out.startswith(f"wrote {out}:")
    live, again = read_mcap(run / "run.mcap"), read_mcap(out)
    assert {k: len(v) for k, v in live.items()} == {k: len(v) for k, v in again.items()}
    for (t0, a), (t1, b) in zip(live["/camera/image/compressed"], again["/camera/image/compressed"]):
        assert t0 == t1 and bytes(a.data) == bytes(b.data)
    with (run / "run.mcap").open("rb") as f, out.open("rb") as g:
        raw = [[(ch.topic, m.log_time, m.data) for _, ch, m in make_reader(h).iter_messages(log_time_order=True)]
               for h in (f, g)]
    assert raw[0] == raw[1], "the same run, the same messages"


def test_export_bag_refuses_a_folder_without_a_run_in_one_line(tmp_path, capsys):
    assert main(["export-bag", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not a run folder" in err and "run.json" in err, err
    assert main(["export-bag", str(tmp_path / "nowhere")]) == 2
    assert "no such folder" in capsys.readouterr().err


def test_without_the_extra_the_refusal_is_one_line(tmp_path, capsys, monkeypatch):
    import builtins
    real = builtins.__import__

    def no_rosbags(name, *args, **kwargs):
        if name.startswith("rosbags"):
            raise ImportError(f"No module named {name!r}")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_rosbags)
    out = tmp_path / "run"
    assert main([*SERVO, "--bag", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pip install ravs-joint[bag]" in err, err
    assert not out.exists(), "refused before the run"


def test_a_run_ended_by_an_exception_still_writes_its_bag(tmp_path):
    """The bag of the ticks done, like run.json (ended: interrupted) and trajectory.npz."""
    class Interrupting(BagSink):
        def __init__(self) -> None:
            super().__init__()
            keep = self.on_frame

            def on_frame(frame, obb):
                keep(frame, obb)
                if frame.t_capture > 0.5:
                    raise KeyboardInterrupt

            self.on_frame = on_frame

    out = tmp_path / "run"
    sink = Interrupting()
    with pytest.raises(KeyboardInterrupt):
        run_servo(resolve_config(robot="ur5e", duration=2.0), out, sinks=[sink])
    doc = json.loads((out / "run.json").read_text())
    assert doc["ended"] == "interrupted"
    traj = np.load(out / "trajectory.npz", allow_pickle=False)
    assert sink.counts["/joint_states"] == len(traj["t"]) < 1001
    assert sink.counts["/camera/image/compressed"] == int(np.floor(traj["t"][-1] * 60 + 1e-9)) + 1
    assert sorted(p.name for p in out.iterdir()) == ["run.json", "run.mcap", "trajectory.npz"]


def test_the_foxglove_layout_reads_topics_the_bag_has():
    layout = json.loads((ROOT / "tools" / "foxglove" / "ravs_joint_layout.json").read_text())
    panels = layout["configById"]
    used = set()
    for cfg in panels.values():
        image = cfg.get("imageMode", {})
        used |= {image[k] for k in ("imageTopic", "calibrationTopic") if k in image} | set(image.get("annotations", {}))
        used |= {layer["topic"] for layer in cfg.get("layers", {}).values() if layer.get("sourceType") == "topic"}
        used |= {path["value"].split(".")[0] for path in cfg.get("paths", [])}
        used |= {cfg["topicPath"]} if "topicPath" in cfg else set()
    assert used and used <= set(TOPICS), used - set(TOPICS)
    assert {"/camera/image/compressed", "/detection/marker", "/robot_description", "/servo/error_mm",
            "/joint_states"} <= used
    names = set()

    def leaves(node):
        return {node} if isinstance(node, str) else leaves(node["first"]) | leaves(node["second"])
    names = leaves(layout["layout"])
    assert names == set(panels)


@pytest.mark.parametrize("name", ["panda", "kinova"])
def test_the_tree_of_arms_with_locked_and_continuous_joints(name):
    """Panda's fingers are locked (Pinocchio's reduced model leaves their frames their own parent):
    the tree follows the URDF; the chain of transforms to the camera is the model's camera pose."""
    arm = robot(name)
    tree = RobotTree(arm)
    q = arm.q_from_angles(arm.home_angles + 0.1)
    edges = (*tree.fixed, *tree.moving, tree.camera)
    by_child = {e.child: (e, M) for e, M in zip(edges, tree.transforms(q, edges))}
    assert len(by_child) == len(edges) and {e.child for e in tree.moving} and tree.camera.parent != WORLD
    pose, frame = pin.SE3.Identity(), CAMERA
    while frame != WORLD:
        e, M = by_child[frame]
        pose, frame = M * pose, e.parent
    truth = arm.camera_pose(q)
    np.testing.assert_allclose(pose.translation, truth.translation, atol=1e-12)
    np.testing.assert_allclose(pose.rotation, truth.rotation, atol=1e-12)
