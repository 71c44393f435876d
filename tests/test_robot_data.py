"""Robot data lives in model files: the generic code names no built-in model, and what it used to
hold of one (the hull, the arm's posture gains, the thruster response, the rig of the pool
recordings) comes from that model's file."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

import uvms
from uvms.errors import ConfigError, ModelError
from uvms.model import DEFAULT_MODEL, builtin_models

SRC = Path(uvms.__file__).parent


def test_generic_code_names_no_builtin_model():
    """Outside ``uvms/model/data`` and the one constant ``DEFAULT_MODEL``, no source file names a
    built-in model, by its name or its file's."""
    names = set()
    for name, fname in builtin_models().items():
        names |= {name, Path(fname).stem, Path(fname).stem.replace("_", "-")}
    pattern = re.compile("|".join(re.escape(n) for n in sorted(names)))
    found = []
    for f in sorted(SRC.rglob("*.py")):
        if "data" in f.relative_to(SRC).parts[:2] and f.relative_to(SRC).parts[0] == "model":
            continue
        for i, line in enumerate(f.read_text(encoding="utf-8").splitlines(), 1):
            if pattern.search(line) and not line.startswith("DEFAULT_MODEL = "):
                found.append(f"{f.relative_to(SRC)}:{i}: {line.strip()}")
    assert not found, "\n".join(found)
    assert DEFAULT_MODEL in builtin_models()


def test_builtin_models_are_the_shipped_files():
    """Every model file shipped in uvms/model/data is a built-in model under the name it declares,
    and loads under it."""
    data = SRC / "model" / "data"
    files = sorted(p.name for p in data.glob("*.yaml"))
    assert sorted(builtin_models().values()) == files
    for name in builtin_models():
        assert uvms.load_model(name).name == name


def test_default_gains_are_designed_for_the_default_model():
    """The gains' design point (the inertia and arm mass they were set for, which other robots'
    gains are scaled from) is the default model's estimated plant, within 5%: the numbers in the
    gain defaults are that model's, not another robot's."""
    from uvms.control.gains import Gains
    from uvms.scenario import Mismatch

    model = uvms.load_model(DEFAULT_MODEL)
    est = model.perturbed(**Mismatch().model_dump())  # the controller's estimate of a scenario
    q = model.neutral()
    q[7:] = model.scenario_value("stowed_posture")
    M = np.diag(uvms.mass_matrix(est, est.create_data(), q))
    g = Gains()
    np.testing.assert_allclose(M[:6], g.pilim.design_inertia, rtol=0.05)
    assert float(np.mean(M[4:6])) == pytest.approx(g.null.design_inertia, rel=0.05)
    assert float(np.sum(est.mass[1:])) == pytest.approx(g.arm.design_arm_mass, rel=0.05)


def test_posture_gains_per_joint_come_from_the_model_file():
    """The default model's arm has its per-joint posture gains in its model file; any other model
    gets the generic one value per joint (what it got before: the median of those)."""
    from uvms.scenario import ScenarioConfig

    base = dict(strategy="coupled", goal=(2.0, 0.0, -2.0), stiffness=1e5, force_des=20.0)
    own = ScenarioConfig.model_validate(base).gains.null
    defaults = uvms.load_model(DEFAULT_MODEL).scenario_value("defaults")["gains"]["null"]
    assert own.posture_kp == tuple(defaults["posture_kp"]) and own.posture_kd == tuple(defaults["posture_kd"])
    for name in builtin_models():
        if name == DEFAULT_MODEL:
            continue
        g = ScenarioConfig.model_validate({**base, "model": name}).gains.null
        assert g.posture_kp == float(np.median(defaults["posture_kp"]))
        assert g.posture_kd == float(np.median(defaults["posture_kd"]))


def test_feasibility_clearance_is_the_model_files_hull():
    """The feasibility check keeps the nose and tail of the model file's hull behind the object's
    surface: the same figure as giving the hull's length by hand, and another without it."""
    from uvms.scenario.feasibility import feasible_force

    model = uvms.load_model(DEFAULT_MODEL)
    hull = model.scenario_value("hull")
    assert hull.ends_B() == ((hull.length / 2, 0.0, 0.0), (-hull.length / 2, 0.0, 0.0))
    goal = (1.2, 0.0, -2.0)  # close: the nose binds
    a = feasible_force(model, goal)
    b = feasible_force(model, goal, hull_length=hull.length)
    c = feasible_force(model, goal, hull_length=0.0)
    assert a.force_n == b.force_n
    assert c.force_n >= a.force_n


def test_thruster_lag_of_model_reads_its_file():
    model = uvms.load_model(DEFAULT_MODEL)
    r = model.thruster_response
    lag = uvms.ThrusterLag.of_model(model, 10.0)
    assert lag.cutoff_hz == r.cutoff_hz and lag.delay_ticks == round(r.delay_s * 10.0)
    with pytest.raises(TypeError):
        uvms.ThrusterLag()  # no robot's cutoff as a default


def test_replay_model_is_the_rig_named_by_its_model_file():
    import yaml

    from uvms.experiments.replay import default_model
    from uvms.model.model import recording_model
    from uvms.recordings import hinsdale as H

    rig = default_model()
    doc = yaml.safe_load((SRC / "model" / "data" / builtin_models()[rig]).read_text(encoding="utf-8"))
    assert H.DATASET in doc["recordings"]["value"]
    assert recording_model(H.DATASET) == rig
    with pytest.raises(ModelError, match="no built-in model is the rig"):
        recording_model("no-such-recordings")


def test_animate_refuses_a_run_that_names_no_model(tmp_path):
    """A folder whose configuration names no model is an error; a scenario's configuration without
    the key (a sweep's run) ran the default model, by the scenario's own rule."""
    from uvms.scenario import ScenarioConfig
    from uvms.viz.animate import load_run

    d = tmp_path / "run"
    d.mkdir()
    joints = uvms.load_model(DEFAULT_MODEL).joint_names
    (d / "timeseries.csv").write_text(
        ",".join(["t", "x", "y", "z", "qx", "qy", "qz", "qw"] + [f"q_{j}" for j in joints])
        + "\n"
        + ",".join(["0"] * 7 + ["1"] + ["0"] * len(joints))
        + "\n"
    )
    (d / "config.json").write_text(json.dumps({"duration": 1.0}))
    with pytest.raises(ConfigError, match="name no model"):
        load_run(d)
    (d / "config.json").write_text(json.dumps({"strategy": "coupled", "goal": [2.0, 0.0, -2.0]}))
    model, _ = load_run(d)
    assert model.name == ScenarioConfig.model_fields["model"].default == DEFAULT_MODEL
