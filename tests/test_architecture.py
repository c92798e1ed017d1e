"""ARCHITECTURE.md's examples run: a robot driver, a frame source, a detector and a planner of the
reader's own, then all four together to convergence."""

from __future__ import annotations

import re
from pathlib import Path

from ravs_joint.core import Detector, FrameSource, RobotDriver

DOC = Path(__file__).resolve().parents[1] / "ARCHITECTURE.md"


def _blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)


def test_the_four_how_to_examples_and_their_use_run(capsys):
    blocks = _blocks()
    assert len(blocks) == 5, "a driver, a frame source, a detector, a planner, all four together"
    namespace: dict = {}
    for code in blocks:
        exec(compile(code, str(DOC), "exec"), namespace)
    assert isinstance(namespace["driver"], RobotDriver)
    assert isinstance(namespace["source"], FrameSource)
    assert isinstance(namespace["NoisyTruth"](), Detector)
    assert "converged:" in capsys.readouterr().out
