"""The configuration of a run is resolved once into checked specs; every part is built from them
and run.json records the effective values."""

from __future__ import annotations

import json

import pytest
import yaml

from ravs_joint.config import CONFIG_DIR
from ravs_joint.errors import ConfigError
from ravs_joint.sim.run import build_run, resolve_config, run_servo
from ravs_joint.sim.spec import RunSpec, config_digest


def test_the_classical_detector_follows_set_task_object_size():
    """Failed before: the classical detector took its aspect from the packaged task file."""
    built = build_run(resolve_config(robot="ur5e", detector="classical", duration=0.1,
                                     overrides=["task.object_size=[0.050, 0.010]"]))
    assert built.detector.params.aspect == pytest.approx(5.0)
    assert built.spec.task.object_size == (0.050, 0.010)


def test_the_classical_detector_follows_a_task_file_given_by_path(tmp_path):
    """Failed before: a task file of the dsub model with its own size got the packaged dsub's aspect."""
    task = yaml.safe_load((CONFIG_DIR / "tasks" / "dsub.yaml").read_text())
    task["object_size"] = [0.060, 0.020]
    path = tmp_path / "long_dsub.yaml"
    path.write_text(yaml.safe_dump(task))
    built = build_run(resolve_config(robot="ur5e", detector="classical", task=str(path), duration=0.1))
    assert built.detector.params.aspect == pytest.approx(3.0)


def test_run_json_records_what_the_weights_recommend_and_what_auto_chose(tmp_path):
    """Failed before: run.json said tta null (the horse weights turn it on) and coarse auto."""
    cfg = resolve_config(robot="ur5e", task="horse", detector="cnn", duration=0.1)
    assert cfg["detector"]["cnn"]["tta"] is None and cfg["detector"]["cnn"]["coarse"] == "auto"
    run_servo(cfg, tmp_path)
    doc = json.loads((tmp_path / "run.json").read_text())
    assert doc["detector"]["cnn"]["tta"] is True
    assert doc["detector"]["cnn"]["coarse"] in ("bfloat16", "float32")
    assert doc["config_digest"] == config_digest(cfg)
    # the effective configuration is a configuration: run again from it, the same detector settings
    again = {k: doc[k] for k in cfg}
    assert build_run(again).detector.settings() == doc["detector"]["cnn"]


def test_every_section_is_checked_before_anything_is_built():
    cfg = resolve_config(robot="ur5e", duration=0.1)
    for key, value, needle in [("servo", {"U_r": -1}, r"servo\.U_r"), ("planner", {"name": "joint", "guard": {"extra": 1}},
                                                                    r"planner\.guard: unknown key"),
                               ("run", {"seed": 1.5}, r"run\.seed"), ("sim", {"duration": 1, "T_R": 0.5}, r"sim\.T_R"),
                               ("task", {"name": "dsub", "object_size": [0.01, 0.02]}, "long side first")]:
        bad = {**cfg, key: value}
        with pytest.raises(ConfigError, match=needle):
            RunSpec.from_config(bad)
