"""The reach-and-push as a Task (ReachAndPush) on the episode core: the paper's summaries unchanged
to 1e-9 (stored from the code before the core), the episode's log equal to the reference loop
(tests/reference_loop.py) bit for bit, a user's Task through ``uvms run --task``, the robot's scenario
block (postures, hull, defaults) read from its model file."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import uvms
from reference_loop import reference_loop
from uvms import scenario as S
from uvms.cli import main
from uvms.errors import ConfigError, ModelError
from uvms.scenario import check_goal

HERE = Path(__file__).parent
STORED = json.loads((HERE / "data" / "paper_summaries.json").read_text())["runs"]
ARGS = {
    "nessie-hdt": ["--goal", "2", "0", "-2", "--stiffness", "1e5", "--force", "50"],
    "bluerov2-alpha5": ["--model", "bluerov2-alpha5", "--goal", "2", "0", "-2", "--stiffness", "1e4", "--force", "20"],
}


def _agree(a, b, tol=1e-9) -> bool:
    if isinstance(a, float) or isinstance(b, float):
        if a is None or b is None:
            return a is b
        return (math.isnan(a) and math.isnan(b)) or abs(a - b) <= tol * max(1.0, abs(a))
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(_agree(x, y, tol) for x, y in zip(a, b))
    return a == b


@pytest.mark.parametrize("case", sorted(STORED))
def test_paper_summaries_unchanged(case, tmp_path, capsys):
    """``uvms run --json`` of the paper's stiff case and of the rig's case, both strategies: every
    key of the summary the code before the episode core wrote agrees to 1e-9."""
    model, strategy = case.split()
    rc = main(["run", "--strategy", strategy, *ARGS[model], "--json", "--no-animation", "--out", str(tmp_path / "run")])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0
    old = STORED[case]
    bad = {k: (old[k], out.get(k)) for k in old if not _agree(old[k], out.get(k))}
    assert not bad
    assert out["success"] and out["reasons"] == [] and out["reason"] == ""
    assert json.loads((tmp_path / "run" / "summary.json").read_text()) == out


@pytest.mark.parametrize(
    "cfg",
    [
        dict(strategy="coupled", stiffness=1e5, force_des=50.0, duration=20.0),
        dict(strategy="decoupled", stiffness=1e5, force_des=50.0, duration=20.0),
        dict(strategy="coupled", stiffness=1e4, thruster_lag=True, duration=10.0),
    ],
)
def test_episode_log_equals_the_reference_loop(cfg):
    """run_scenario (an Episode of ReachAndPush) and the control loop written out from build()'s
    pieces (tests/reference_loop.py: the loop the code had before) give the same log bit for bit,
    hence the same metrics."""
    out = S.run_scenario(cfg)
    plant, est, sim, ctrl, q0 = S.build(S.parse_config(cfg))
    ref = reference_loop(sim, ctrl, out.config.duration, q0)
    for k in ("t", "q", "v", "tau", "f_contact_W", "p_WE"):
        np.testing.assert_array_equal(getattr(out.result, k), getattr(ref, k), err_msg=k)
    assert list(out.result.extra) == list(ref.extra)
    for k in ref.extra:
        np.testing.assert_array_equal(out.result.extra[k], ref.extra[k], err_msg=k)
    m = S.push_metrics(out.config, plant, ref)
    assert all(_agree(m[k], out.summary[k], 0.0) for k in m)


def test_episode_result_fields_and_summary():
    out = S.run_scenario(dict(strategy="coupled", stiffness=1e4, duration=8.0))
    ep = out.episode
    assert isinstance(ep, uvms.EpisodeResult) and out.summary == ep.to_dict()
    assert ep.steady_force_n == out.summary["steady_force_n"] and ep.contact is False
    assert not ep.success and ep.reasons == ["no contact"] and ep.reason == "no contact"
    assert ep.samples == len(ep.result.t) == 81
    df = ep.to_pandas()
    np.testing.assert_array_equal(df["f_n"].to_numpy(), ep.result.extra["f_n"])


def test_user_controller_gets_the_tasks_columns(tmp_path):
    """A controller that logs nothing: the task's columns (the normal force, force control while
    in contact, no reference) are in the log; its position error is null, not invented."""
    s = S.setup(dict(strategy="coupled", stiffness=1e4, duration=2.0))
    ep = S.run_episode(s, lambda meas: np.zeros(s.plant.nv))
    ex = ep.result.extra
    assert list(ex) == ["f_n", "force_active", "ref_x", "ref_y", "ref_z"]
    np.testing.assert_array_equal(ex["f_n"], ep.result.f_contact_W[:, 0])  # the plane's normal is +x
    assert np.isnan(ex["ref_x"]).all() and math.isnan(ep.position_grms_m)


def test_user_task_through_uvms_run(tmp_path, capsys):
    """A Task subclass in a file outside src/ through ``uvms run --task file.py:Name``: its log
    column, metrics and verdict are the run's, the same as an Episode of it run directly."""
    spec = f"{HERE / 'user_tasks' / 'depth_task.py'}:KeepDepth"
    rc = main(
        [
            "run",
            "--strategy",
            "coupled",
            "--goal",
            "2",
            "0",
            "-2",
            "--stiffness",
            "1e4",
            "--force",
            "50",
            "--duration",
            "6",
            "--task",
            spec,
            "--json",
            "--no-animation",
            "--out",
            str(tmp_path / "r"),
        ]
    )
    s = json.loads(capsys.readouterr().out)
    assert rc == 0 and s["task"] == spec
    import importlib.util

    sp = importlib.util.spec_from_file_location("depth_task_direct", HERE / "user_tasks" / "depth_task.py")
    mod = importlib.util.module_from_spec(sp)
    sp.loader.exec_module(mod)
    cfg = S.parse_config(dict(strategy="coupled", stiffness=1e4, force_des=50.0, duration=6.0))
    setup = S.setup(cfg, mod.KeepDepth(cfg))
    assert setup.physics.simulator.contact is None  # the user's task has no object in the water
    ep = S.run_episode(setup, S.strategy_controller(setup.config, setup.estimate, setup.plant))
    assert s["max_depth_error_m"] == ep.max_depth_error_m > 0.0
    assert s["success"] == ep.success == (ep.max_depth_error_m <= 0.5)
    import csv

    with open(tmp_path / "r" / "timeseries.csv", newline="") as f:
        header = next(csv.reader(f))
    assert "depth_error_m" in header and "ref_x" in header  # the task's column beside the controller's


@pytest.mark.parametrize(
    "spec, words",
    [
        ("uvms.errors:ConfigError", ["--task", "expected a subclass of uvms.Task"]),
        ("no_such_module_xyz:T", ["--task", "cannot import"]),
    ],
)
def test_task_option_errors(capsys, tmp_path, spec, words):
    rc = main(
        [
            "run",
            "--strategy",
            "coupled",
            "--goal",
            "2",
            "0",
            "-2",
            "--stiffness",
            "1e4",
            "--force",
            "50",
            "--task",
            spec,
            "--out",
            str(tmp_path / "r"),
        ]
    )
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and all(w in err for w in words), err


# ---------------------------------------------------------------------- the model file's scenario block
def test_postures_and_defaults_come_from_the_model_file():
    nessie, rov = uvms.load_model("nessie-hdt"), uvms.load_model("bluerov2-alpha5")
    start, working = S.postures(S.parse_config(dict(strategy="decoupled")), nessie)
    np.testing.assert_array_equal(start, nessie.scenario.stowed_posture.value)
    np.testing.assert_array_equal(working, nessie.scenario.working_posture.value)
    assert S.ReachAndPush(dict())._model is None
    q0 = S.ReachAndPush(dict()).initial_q(nessie)
    np.testing.assert_array_equal(q0[7:], nessie.scenario.stowed_posture.value)
    assert np.allclose(q0[:3], -nessie.arm_base_B)
    start, working = S.postures(S.parse_config(dict(strategy="decoupled", model="bluerov2-alpha5")), rov)
    np.testing.assert_array_equal(start, 0.5 * (rov.lower + rov.upper))
    assert working == "capacity"
    cfg = S.parse_config(dict(model="bluerov2-alpha5", gains={"smc": {"k": [1.0, 2.0, 3.0]}}))
    d = rov.scenario.defaults.value
    assert (cfg.force_des, cfg.dt, cfg.gains.smc.tangent_damping) == (
        d["force_des"],
        d["dt"],
        d["gains"]["smc"]["tangent_damping"],
    )
    assert cfg.gains.smc.k == (1.0, 2.0, 3.0)  # nested keys merge one by one


def test_hull_of_each_robot(tmp_path):
    """Nessie's 1.7 m cylinder and the BlueROV2 Heavy's own box: a goal just inside each is
    refused, naming the shape; a goal just outside the box (but inside Nessie's cylinder) is not."""
    nessie, rov = uvms.load_model("nessie-hdt"), uvms.load_model("bluerov2-alpha5")
    for model, inside in ((nessie, (0.8, 0.0, 0.0)), (rov, (0.2, 0.0, 0.0))):
        goal = tuple(np.asarray(inside) - model.arm_base_B)
        with pytest.raises(ConfigError, match="inside the vehicle's hull.*" + model.scenario.hull.value.shape):
            S.setup(dict(model=model.name, goal=goal, duration=1.0))
    beyond_box = tuple(np.array([0.25, 0.0, 0.0]) - rov.arm_base_B)
    assert nessie.scenario.hull.value.contains([0.25, 0.0, 0.0])
    S.setup(dict(model="bluerov2-alpha5", goal=beyond_box, duration=1.0))  # no error: outside the box


def test_a_model_file_without_or_with_a_bad_scenario_block(tmp_path):
    import shutil

    import yaml

    src = Path(uvms.load_model("nessie-hdt").source_path)
    raw = yaml.safe_load(src.read_text())
    shutil.copy(src.with_suffix(".urdf"), tmp_path / "nessie_hdt.urdf")
    raw.pop("scenario")
    (tmp_path / "bare.yaml").write_text(yaml.safe_dump(raw))
    bare = uvms.load_model(tmp_path / "bare.yaml")
    assert bare.scenario is None
    np.testing.assert_array_equal(S.ReachAndPush(dict()).initial_q(bare)[7:], 0.5 * (bare.lower + bare.upper))
    check_goal(S.parse_config(dict(goal=(-0.3, 0.0, -0.15))), bare)  # no hull: nothing refused
    raw["scenario"] = {"hull": {"value": {"shape": "box", "radius": 0.1}, "source": "test"}}
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(raw))
    with pytest.raises(ModelError, match="scenario.hull.*box hull takes size"):
        uvms.load_model(tmp_path / "bad.yaml")


def test_a_user_controller_does_not_build_the_strategys(tmp_path, capsys, monkeypatch):
    """``--controller``: the built-in controller (its start-up optimisations) is never built."""

    def refuse(*args, **kwargs):
        raise AssertionError("the strategy's controller was built")

    monkeypatch.setattr(S, "strategy_controller", refuse)
    mod = tmp_path / "zero_ctrl.py"
    mod.write_text("import numpy as np\ndef zero(meas):\n    return np.zeros(12)\n")
    rc = main(
        [
            "run",
            "--goal",
            "2",
            "0",
            "-2",
            "--stiffness",
            "1e4",
            "--force",
            "50",
            "--duration",
            "1",
            "--controller",
            f"{mod}:zero",
            "--json",
            "--no-animation",
            "--out",
            str(tmp_path / "r"),
        ]
    )
    s = json.loads(capsys.readouterr().out)
    # a 1 s run never reaches the object: a failed run, exit status 1 (docs/conventions.md)
    assert rc == 1 and s["strategy"] == "custom" and s["samples"] == 11 and s["reasons"] == ["no contact"]


def test_the_scenario_api_names_a_wrong_argument():
    """strategy_controller and contact_goal take a ScenarioConfig or a mapping of its keys, and a
    wrong type of any argument is a TypeError naming it (not an AttributeError from inside)."""
    from uvms.scenario import contact_goal, strategy_controller

    model = uvms.load_model("nessie-hdt")
    assert contact_goal({"goal": [2, 0, -2]}).goal_W == (2.0, 0.0, -2.0)
    with pytest.raises(TypeError, match="scenario: expected a ScenarioConfig or a mapping"):
        contact_goal("x")
    with pytest.raises(TypeError, match="scenario: expected"):
        strategy_controller(None, model)
    with pytest.raises(TypeError, match="estimate: expected a uvms Model"):
        strategy_controller({"goal": [2, 0, -2]}, "x")
    with pytest.raises(TypeError, match="plant: expected a uvms Model"):
        strategy_controller({"goal": [2, 0, -2]}, model, 5)
