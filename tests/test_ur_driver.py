"""The UR driver with substitute RTDE interfaces: command mapping, stop paths, connection error.

No controller or URSim is available here: the two ur_rtde interface objects are replaced by fakes
that record every call.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import robot
from ravs_joint.core import LoopTiming, RobotDriver, run_loop
from ravs_joint.drivers import CB3_T_R, E_SERIES_T_R, URDriver
from ravs_joint.errors import CommandRefused, DeviceError


class FakeControl:
    """Records the calls a URDriver makes on an RTDEControlInterface."""

    def __init__(self, speedj_result: bool = True) -> None:
        self.calls: list[tuple] = []
        self.speedj_result = speedj_result

    def speedJ(self, qd, acceleration=0.5, time=0.0):
        self.calls.append(("speedJ", list(qd), acceleration, time))
        return self.speedj_result

    def speedStop(self, a=10.0):
        self.calls.append(("speedStop", a))
        return True

    def servoStop(self, a=10.0):
        self.calls.append(("servoStop", a))
        return True

    def stopScript(self):
        self.calls.append(("stopScript",))

    def disconnect(self):
        self.calls.append(("disconnect",))

    def names(self) -> list[str]:
        return [c[0] for c in self.calls]


class FakeReceive:
    def __init__(self, q, qd) -> None:
        self.q, self.qd = list(q), list(qd)

    def getActualQ(self):
        return self.q

    def getActualQd(self):
        return self.qd

    def disconnect(self):
        self.disconnected = True


#: what stop() does: speedStop, stopScript, then the control interface disconnected
STOPPED = ["speedStop", "stopScript", "disconnect"]


def _driver(**kw):
    ur5e = robot("ur5e")
    control, receive = FakeControl(**kw), FakeReceive(ur5e.home_q, np.zeros(6))
    ticks = iter(np.arange(1000) * 0.5)
    return URDriver(control, receive, ur5e, clock=lambda: float(next(ticks))), control, receive


def test_the_ur5e_model_has_the_controllers_joint_order_and_signs():
    # UR's published DH parameters of the UR5e (the controller's kinematics, base -> flange)
    d, a, alpha = [0.1625, 0, 0, 0.1333, 0.0997, 0.0996], [0, -0.425, -0.3922, 0, 0, 0], [np.pi / 2, 0, 0, np.pi / 2, -np.pi / 2, 0]

    def dh(q):
        T = np.eye(4)
        for i in range(6):
            ct, st, ca, sa = np.cos(q[i]), np.sin(q[i]), np.cos(alpha[i]), np.sin(alpha[i])
            T = T @ np.array([[ct, -st * ca, st * sa, a[i] * ct], [st, ct * ca, -ct * sa, a[i] * st], [0, sa, ca, d[i]], [0, 0, 0, 1]])
        return T

    ur5e = robot("ur5e")
    assert ur5e.joint_names == ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                                "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")
    for q in np.random.default_rng(0).uniform(-np.pi, np.pi, (50, 6)):
        rel = ur5e.frame_pose(q, "base").inverse() * ur5e.frame_pose(q, "tool0")
        T = dh(q)
        np.testing.assert_allclose(rel.translation, T[:3, 3], atol=1e-12)
        np.testing.assert_allclose(rel.rotation, T[:3, :3], atol=1e-12)


def test_commands_go_out_as_speedj_in_order_with_the_acceleration_and_period():
    drv, control, receive = _driver()
    assert isinstance(drv, RobotDriver) and drv.T_R == E_SERIES_T_R == 0.002 and CB3_T_R == 0.008
    qd = np.array([0.1, -0.2, 0.3, -0.4, 0.5, -0.6])
    drv.send_velocity(qd)
    (name, sent, acc, dt), = control.calls
    assert name == "speedJ" and sent == qd.tolist() and dt == 0.002
    assert acc == 15.0               # the largest joint acceleration limit of the UR5e config (wrists)
    assert drv.stop_acceleration == 10.0
    # the CB3 period
    cb3 = URDriver(FakeControl(), receive, robot("ur5e"), T_R=CB3_T_R)
    cb3.send_velocity(qd)
    assert cb3.control.calls[0][3] == 0.008


def test_the_state_is_read_back_with_a_timestamp():
    drv, control, receive = _driver()
    receive.q, receive.qd = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6], [0.0, 0.01, 0.0, 0.0, -0.02, 0.0]
    s0, s1 = drv.read_state(), drv.read_state()
    np.testing.assert_array_equal(s0.q, receive.q)
    np.testing.assert_array_equal(s0.qd, receive.qd)
    assert (s0.t, s1.t) == (0.0, 0.5)
    receive.q = [0.0] * 5
    with pytest.raises(DeviceError, match="5 joint positions"):
        drv.read_state()
    assert control.names() == STOPPED


def test_a_normal_exit_stops_once():
    drv, control, _ = _driver()
    with drv:
        drv.send_velocity(np.full(6, 0.01))
        drv.stop()                   # an explicit stop inside the block, then the block's exit
    assert control.names() == ["speedJ", *STOPPED]
    assert control.calls[1] == ("speedStop", 10.0)


@pytest.mark.parametrize("exc", [RuntimeError("boom"), KeyboardInterrupt()])
def test_an_exception_or_ctrl_c_inside_the_block_stops_once(exc):
    drv, control, _ = _driver()
    with pytest.raises(type(exc)):
        with drv:
            drv.send_velocity(np.full(6, 0.01))
            raise exc
    assert control.names() == ["speedJ", *STOPPED]


@pytest.mark.parametrize("bad", [[0, 0, 3.2, 0, 0, 0], [0, 0, 0, 0, 0, np.nan], [0.0] * 5])
def test_an_over_limit_or_malformed_command_is_refused_after_stopping(bad):
    drv, control, _ = _driver()
    with pytest.raises(CommandRefused, match="refused command") as info:
        with drv:
            drv.send_velocity(np.full(6, 0.01))
            drv.send_velocity(np.asarray(bad, dtype=float))
    assert control.names() == ["speedJ", *STOPPED]   # never sent, stopped exactly once
    if len(bad) == 6 and np.isfinite(bad).all():
        assert "elbow_joint at 3.2 rad/s exceeds its velocity limit 3.14159 rad/s" in str(info.value)
    with pytest.raises(CommandRefused, match="after stop"):
        drv.send_velocity(np.zeros(6))


def test_a_command_at_the_limit_is_sent():
    drv, control, _ = _driver()
    drv.send_velocity(np.full(6, np.pi * (1 + 1e-7)))
    assert control.names() == ["speedJ"]


def test_a_refused_speedj_stops():
    drv, control, _ = _driver(speedj_result=False)
    with pytest.raises(DeviceError, match="refused speedJ"):
        drv.send_velocity(np.zeros(6))
    assert control.names() == ["speedJ", *STOPPED]


def test_stop_script_runs_when_speed_stop_raises():
    drv, control, receive = _driver()

    def broken(a):
        raise RuntimeError("lost connection")

    control.speedStop = broken
    with pytest.raises(RuntimeError, match="lost connection"):
        drv.stop()
    assert control.names() == ["stopScript", "disconnect"] and receive.disconnected
    drv.stop()
    assert control.names() == ["stopScript", "disconnect"]


def test_the_loop_stops_the_driver_on_its_way_out():
    # run_loop with the UR driver against a fixed state: the core never moves (no detections), and
    # run_loop's stop() on exit is the driver's speedStop + stopScript
    from conftest import ScriptedFrames, TruthDetector
    from ravs_joint.sim.run import build_run, resolve_config

    drv, control, _ = _driver()
    built = build_run(resolve_config(robot="ur5e", duration=0.01))
    core, cam = built.core, built.spec.camera
    run_loop(core, drv, ScriptedFrames(cam, []), TruthDetector(), LoopTiming(duration=0.01))
    names = control.names()
    assert names[-3:] == STOPPED and names[:-3] == ["speedJ"] * 6
    assert all(c[1] == [0.0] * 6 for c in control.calls[:-3])


def test_no_controller_fails_in_one_line(capfd):
    pytest.importorskip("rtde_control", reason="the [ur] extra (ur_rtde) is not installed")
    with pytest.raises(DeviceError) as info:
        URDriver.from_host("127.0.0.1", robot("ur5e"))
    assert str(info.value) == "Could not connect to 127.0.0.1:30004: is the robot on and is RTDE enabled?"
    assert capfd.readouterr().err == ""          # ur_rtde's own 'connect: Connection refused' is silenced


def test_without_ur_rtde_the_install_line_is_named(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "rtde_control", None)
    with pytest.raises(DeviceError, match=r"ur_rtde is not installed: pip install ravs-joint\[ur\]"):
        URDriver.from_host("127.0.0.1", robot("ur5e"))


def _fake_rtde(monkeypatch, control_cls, receive_factory):
    """ur_rtde's two modules replaced by ones whose interfaces are ``control_cls`` and ``receive_factory``."""
    import sys
    import types

    control_mod, receive_mod = types.ModuleType("rtde_control"), types.ModuleType("rtde_receive")
    control_mod.RTDEControlInterface, receive_mod.RTDEReceiveInterface = control_cls, receive_factory
    monkeypatch.setitem(sys.modules, "rtde_control", control_mod)
    monkeypatch.setitem(sys.modules, "rtde_receive", receive_mod)


def test_no_controller_fails_in_one_line_with_substitute_modules(monkeypatch):
    def refused(host):   # what ur_rtde 1.6 raises when nothing listens on 30004
        raise RuntimeError(f"Error: Could not connect to: {host} at 30004, verify the IP")

    _fake_rtde(monkeypatch, refused, refused)
    with pytest.raises(DeviceError) as info:
        URDriver.from_host("192.168.1.10", robot("ur5e"))
    assert str(info.value) == "Could not connect to 192.168.1.10:30004: is the robot on and is RTDE enabled?"
    # the receive interface connects, the control interface does not: the first is disconnected
    receivers = []

    def receive(host):
        receivers.append(FakeReceive(np.zeros(6), np.zeros(6)))
        return receivers[-1]

    _fake_rtde(monkeypatch, refused, receive)
    with pytest.raises(DeviceError, match="Could not connect to 192.168.1.10:30004"):
        URDriver.from_host("192.168.1.10", robot("ur5e"))
    assert receivers[0].disconnected


def test_from_host_takes_the_controllers_step_time(monkeypatch):
    class Control(FakeControl):
        def __init__(self, host):
            super().__init__()

        def getStepTime(self):
            return 0.008

    _fake_rtde(monkeypatch, Control, lambda host: FakeReceive(np.zeros(6), np.zeros(6)))
    drv = URDriver.from_host("ur-cb3", robot("ur5e"))
    assert drv.T_R == 0.008
    assert URDriver.from_host("ur-cb3", robot("ur5e"), T_R=0.002).T_R == 0.002


# --- through ravs-joint run (--driver ur:HOST) ---------------------------------------------------


def test_run_with_no_controller_exits_2_in_one_line(tmp_path, capfd):
    from ravs_joint.cli import main

    code = main(["run", "--robot", "ur5e", "--driver", "ur:127.0.0.1", "--out", str(tmp_path / "x"), "--quiet"])
    err = capfd.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    try:
        import rtde_control  # noqa: F401
    except ImportError:      # the extra not installed: its install line
        assert err[0].endswith("ur_rtde is not installed: pip install ravs-joint[ur]"), err
    else:
        assert err[0] == ("ravs-joint run: error: Could not connect to 127.0.0.1:30004: is the robot on and is RTDE "
                          "enabled?"), err
    assert not (tmp_path / "x").exists()


def test_run_without_ur_rtde_names_the_extra_in_one_line(tmp_path, monkeypatch, capsys):
    import sys

    from ravs_joint.cli import main

    monkeypatch.setitem(sys.modules, "rtde_control", None)
    assert main(["run", "--robot", "ur5e", "--driver", "ur:10.0.0.2", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["ravs-joint run: error: UR driver: ur_rtde is not installed: pip install ravs-joint[ur]"], err


class FakeArm:
    """A UR controller behind substitute RTDE interfaces: each speedJ moves the joints by its
    velocity for one step (``step`` s, what ``getStepTime`` reports)."""

    def __init__(self, q, step: float = 0.002) -> None:
        self.q, self.qd, self.step = np.array(q, float), np.zeros(6), step
        self.control = FakeControl()
        arm = self

        class Control:
            def __init__(self, host):
                arm.hosts.append(host)

            def getStepTime(self):
                return arm.step

            def speedJ(self, qd, acceleration, time):
                arm.qd = np.array(qd, float)
                arm.q = arm.q + arm.qd * arm.step
                return arm.control.speedJ(qd, acceleration, time)

            def __getattr__(self, name):      # speedStop, stopScript, disconnect: recorded
                return getattr(arm.control, name)

        class Receive(FakeReceive):
            def __init__(self, host):
                arm.hosts.append(host)

            def getActualQ(self):
                return list(arm.q)

            def getActualQd(self):
                return list(arm.qd)

        self.hosts: list[str] = []
        self.Control, self.Receive = Control, Receive


def test_run_refuses_a_robot_that_is_not_a_ur_before_connecting(tmp_path, monkeypatch, capsys):
    from ravs_joint.cli import main

    arm = FakeArm(np.zeros(6))
    _fake_rtde(monkeypatch, arm.Control, arm.Receive)
    assert main(["run", "--robot", "lrmate200id7l", "--driver", "ur:10.0.0.2", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "the robot 'lrmate200id7l' is not a UR arm" in err[0] and "give --robot ur5e" in err[0], err
    assert arm.hosts == []                    # nothing connected


def test_run_refuses_a_controller_period_that_is_not_the_runs_and_stops_the_driver(tmp_path, monkeypatch, capsys):
    from ravs_joint.cli import main

    arm = FakeArm(robot("ur5e").home_q, step=0.008)      # a CB3 controller, the run at the UR5e's 2 ms
    _fake_rtde(monkeypatch, arm.Control, arm.Receive)
    assert main(["run", "--robot", "ur5e", "--driver", "ur:ur-cb3", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "its period 0.008 s is not the run's sim.T_R 0.002 s (give --set sim.T_R=0.008)" in err[0], err
    assert arm.control.names() == STOPPED and not (tmp_path / "x").exists()   # speedStop, stopScript, disconnected


@pytest.fixture(scope="module")
def short_recording(tmp_path_factory):
    """The frames of a classical servo run (UR5e, dsub, small error #2) for 0.6 s, with timestamps."""
    from ravs_joint.sim.run import build_run, resolve_config, simulate_built
    from ravs_joint.sources import FrameRecorder

    folder = tmp_path_factory.mktemp("urrec") / "frames"
    rec = FrameRecorder(folder, fps=60.0)
    simulate_built(build_run(resolve_config(robot="ur5e", initial="small", index=2, detector="classical", duration=0.6)),
                   frame_sink=rec.on_frame)
    rec.close()
    return folder


def test_run_streams_speedj_to_a_substitute_controller_and_stops_it(short_recording, monkeypatch):
    # --driver ur:HOST through the registry's factory: the commands go out as speedJ at the
    # controller's period with the model's acceleration limit, the joints come back from
    # getActualQ on the run's clock, and the run ends with speedStop, stopScript, disconnect
    from ravs_joint.realtime.clock import ManualClock
    from ravs_joint.realtime.frames import InlineFeed
    from ravs_joint.realtime.run import resolve_run_config, run_command

    ur5e = robot("ur5e")
    arm = FakeArm(ur5e.home_q)
    _fake_rtde(monkeypatch, arm.Control, arm.Receive)
    cfg = resolve_run_config(driver="ur:10.0.0.2", camera_source=f"replay:{short_recording}", robot="ur5e",
                             initial="small", index=2, detector="classical", duration=0.5)
    summary, res, rec = run_command(cfg, None, clock=ManualClock(), feed_type=InlineFeed)
    assert arm.hosts == ["10.0.0.2", "10.0.0.2"]              # the receive and control interfaces
    assert summary["realtime_loop"]["driver"] == "ur:10.0.0.2" and rec.trip is None
    names = arm.control.names()
    assert names[-3:] == STOPPED and set(names[:-3]) == {"speedJ"}
    speedj = arm.control.calls[:-3]
    assert len(speedj) == rec.loop.t.size == summary["realtime_loop"]["timing"]["ticks"]
    assert all(c[2] == float(np.max(ur5e.limits.acceleration)) and c[3] == 0.002 for c in speedj)
    np.testing.assert_array_equal(np.array([c[1] for c in speedj]), rec.loop.qd_cmd)   # each command as sent
    assert np.any(rec.loop.qd_cmd != 0.0) and rec.frames["grabbed"] >= 25
    # the joints the controller reported are the run's trajectory: the home plus the commands' steps
    np.testing.assert_allclose(res.q[-1], ur5e.home_q + 0.002 * rec.loop.qd_cmd[:-1].sum(axis=0), atol=1e-12)
