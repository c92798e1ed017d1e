"""``bench clock`` (realtime/probe.py): the lateness statistics, the probe loop on clocks a test
moves, and bad input refused in one line. The wall-clock smoke run judges the output, never times."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ravs_joint.cli import main
from ravs_joint.errors import ConfigError
from ravs_joint.realtime.clock import ManualClock
from ravs_joint.realtime.probe import ProbeParams, format_table, lateness_stats, probe_clock


class LateClock(ManualClock):
    """Wakes ``late[k]`` s after the k-th time asked for."""

    def __init__(self, late):
        super().__init__()
        self.late, self.k = list(late), 0

    def sleep_until(self, t):
        super().sleep_until(t + self.late[self.k])
        self.k += 1


class TickingClock(ManualClock):
    """Moves 0.1 ms at every reading (a busy-wait ends)."""

    def now(self):
        self.advance(1e-4)
        return super().now()


def test_lateness_stats_counts_the_tail():
    late = np.r_[np.full(985, 1e-4), np.full(11, 0.007), np.full(4, 0.012)]
    s = lateness_stats(late)
    assert s["wakeups"] == 1000 and s["over_5ms"] == 15 and s["over_10ms"] == 4
    ms = s["lateness_ms"]
    assert ms["p50"] == pytest.approx(0.1) and ms["max"] == pytest.approx(12.0) and ms["p99"] == pytest.approx(7.0)
    with pytest.raises(ValueError, match=r"shape \(2, 2\)"):
        lateness_stats(np.zeros((2, 2)))


def test_probe_measures_what_the_clock_gives():
    late = [0.0, 3e-3, 0.0, 0.015, 1e-4]
    got = probe_clock(ProbeParams(period=0.002, duration=0.010, priority=0), LateClock(late))
    assert got.shape == (5,)
    # due times stay k * period: a wake-up late past the next due time carries into it (3 ms late
    # at 2 ms leaves the next 1 ms late, 15 ms at 6 ms the next 13 ms), as in the servo loop
    assert np.allclose(got, [0.0, 3e-3, 1e-3, 0.015, 0.013])


def test_probe_that_spins_wakes_on_time_on_a_clock_that_moves():
    got = probe_clock(ProbeParams(period=0.002, duration=0.02, priority=0, spin=0.0005), TickingClock())
    assert got.shape == (10,) and np.all(got >= 0) and np.all(got <= 2e-4 + 1e-12)     # the busy-wait's last reading and the lateness's


@pytest.mark.parametrize("kw, says", [
    (dict(period=0.0), "--period must be positive"), (dict(duration=0.001), "at least one period"),
    (dict(priority=100), "0 (normal) to 99"), (dict(spin=0.002), "--spin must be in [0, period)"),
])
def test_bad_probe_settings_are_refused(kw, says):
    with pytest.raises(ConfigError) as e:
        ProbeParams(**kw)
    assert says in str(e.value)


def test_bench_clock_writes_its_rows(tmp_path, capsys):
    out = tmp_path / "sub" / "clock.json"
    assert main(["bench", "clock", "--duration", "0.1", "--priorities", "0", "--json", str(out)]) == 0
    rows = json.loads(out.read_text())
    assert len(rows) == 1 and rows[0]["scheduling"] == "normal" and rows[0]["wakeups"] == 50
    assert {"lateness_ms", "over_5ms", "over_10ms"} <= set(rows[0]) and set(rows[0]["lateness_ms"]) == {"p50", "p99", "p99.9", "max"}
    text = capsys.readouterr().out
    assert format_table(rows) in text and "deadline_margin (10 ms)" in text


@pytest.mark.parametrize("args, says", [
    (["--period", "0"], "--period must be positive"), (["--priorities", "100"], "0 (normal) to 99"),
    (["--priorities", "ten"], "--priorities: expected comma-separated integers"), (["--priorities", ","], "names no priority"),
    (["--json", "/proc/no/such.json"], "--json /proc/no: cannot write there"),
])
def test_bad_bench_clock_input_is_one_line(args, says, capsys):
    assert main(["bench", "clock", "--duration", "0.01", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and says in err[0], err
