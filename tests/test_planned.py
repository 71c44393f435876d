"""The planned trajectory (uvms.control.planner, ``trajectory: planned``): its path ends at the
goal, its time parameterisation keeps the inverse dynamics within the limits it was planned to,
the runs on it command no more than the actuators' limits during the approach, and the
decoupled strategy reaches the goal on it where Algorithm 1 with L = 0.4 m pins its joints."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("toppra")

import uvms  # noqa: E402
from uvms.control.coupled import capacity_posture  # noqa: E402
from uvms.control.planner import plan_approach  # noqa: E402
from uvms.scenario import ScenarioConfig, contact_goal, run_scenario, setup  # noqa: E402

STIFF = dict(goal=(2.0, 0.0, -2.0), stiffness=1e5, force_des=50.0)
FLEXIBLE = dict(goal=(4.0, 2.0, -3.0), stiffness=1e3, force_des=50.0)
VEHICLE = ("tau_X", "tau_Y", "tau_Z", "tau_K", "tau_M", "tau_N")


def _plan(case):
    cfg = ScenarioConfig(strategy="coupled", **case)
    s = setup(cfg)
    task = contact_goal(cfg)
    q0 = s.task.initial_q(s.plant)
    plan = plan_approach(s.estimate, q0, task.goal_W, capacity_posture(s.estimate, task), cfg.gains.pilim.speed_limit)
    return s.estimate, q0, task, plan


@pytest.fixture(scope="module")
def plans():
    return {name: _plan(case) for name, case in (("stiff", STIFF), ("flexible", FLEXIBLE))}


@pytest.mark.parametrize("case", ["stiff", "flexible"])
def test_planned_path_starts_at_rest_and_ends_at_rest_at_the_goal(plans, case):
    est, q0, task, plan = plans[case]
    data = est.create_data()
    np.testing.assert_allclose(plan.q[0], q0, atol=1e-9)
    np.testing.assert_allclose(plan.p_E[-1], task.goal_W, atol=1e-6)
    # the end-effector at the goal by the model's own forward kinematics of the last configuration
    # (the model's tool frame: its last frame, on the end-effector's body)
    assert est.frame_body[-1] == est.ee_body
    np.testing.assert_allclose(
        uvms.frame_pose(est, data, plan.q[-1], est.frame_names[-1])[:3, 3], task.goal_W, atol=1e-6
    )
    assert np.all(plan.v[0] == 0.0) and np.all(plan.v[-1] == 0.0)
    # the vehicle keeps its start attitude; the joints stay inside their limits all along
    np.testing.assert_allclose(plan.q[:, 3:7], np.broadcast_to(q0[3:7], plan.q[:, 3:7].shape), atol=1e-12)
    assert np.all(plan.q[:, 7:] >= est.lower) and np.all(plan.q[:, 7:] <= est.upper)


@pytest.mark.parametrize("case", ["stiff", "flexible"])
def test_planned_parameterisation_keeps_the_inverse_dynamics_within_its_limits(plans, case):
    """uvms.inverse_dynamics at every 10 ms sample of the parameterised path (q, v, a as the
    controllers read them), against the limits TOPP-RA held it to (half the vehicle's generalised
    force limits, unactuated roll free, and half the joints' effort limits): at or under them,
    with 1% for the samples between TOPP-RA's grid points. The joint and vehicle speeds too."""
    est, _, _, plan = plans[case]
    data = est.create_data()
    tau = np.array([uvms.inverse_dynamics(est, data, q, v, a) for q, v, a in zip(plan.q, plan.v, plan.a)])
    ratio = np.abs(tau) / plan.limits
    assert np.all(np.isinf(plan.limits) == (np.concatenate([est.vehicle_force_limits, est.effort_limit]) <= 0.0))
    assert ratio.max() <= 1.01, f"inverse dynamics at {ratio.max():.3f} of the planning limits"
    assert np.all(np.abs(plan.v[:, 6:]) <= 0.5 * np.asarray(est.velocity_limit) * 1.01)
    # the plan moves: it is time-optimal, not at rest inside the limits
    assert ratio.max() > 0.5


@pytest.fixture(scope="module")
def threshold_runs():
    case = dict(strategy="decoupled", threshold=0.4, **STIFF)
    return {traj: run_scenario(dict(case, trajectory=traj)) for traj in ("cycloid", "planned")}


def test_planned_decoupled_run_reaches_the_goal_where_threshold_0_4_does_not(threshold_runs):
    bad, good = threshold_runs["cycloid"].summary, threshold_runs["planned"].summary
    assert not bad["contact"] and len(bad["joint_limit_hits"]) > 0
    assert good["contact"] and good["success"], good["reasons"]
    assert not good["pinned_joints"]


def test_planned_run_commands_within_the_limits_during_the_approach(threshold_runs):
    """The commanded generalised vehicle force (tau_X..tau_N, against vehicle_force_limits) and
    joint torques (against effort_limit) in the planned run's timeseries, from the start to the
    first contact: strictly under the limits (the controllers clip at the limits, so a command
    at them would be a saturated one; none is)."""
    out = threshold_runs["planned"]
    df = out.result.to_pandas()
    model = uvms.load_model(ScenarioConfig().model)
    first = df.index[df["force_active"] > 0.5][0]
    approach = df.loc[: first - 1]
    lim_v = np.asarray(model.vehicle_force_limits, dtype=float)
    tau_v = approach[list(VEHICLE)].to_numpy()
    act = lim_v > 0.0
    assert np.all(tau_v[:, ~act] == 0.0)
    assert np.max(np.abs(tau_v[:, act]) / lim_v[act]) < 1.0
    joints = [c for c in df.columns if c.startswith("tau_") and c not in VEHICLE]
    assert len(joints) == model.nj
    assert np.max(np.abs(approach[joints].to_numpy()) / np.asarray(model.effort_limit)) < 1.0


@pytest.mark.parametrize(
    "extra, words",
    [
        (["--arm-path", "joint"], ["--arm-path", "planned trajectory"]),
        (["--decomposition", "reachable"], ["--decomposition", "planned trajectory"]),
        (["--current", "0.1", "0", "0"], ["trajectory: planned", "current"]),
    ],
)
def test_what_the_planner_cannot_take_is_a_one_line_error(capsys, tmp_path, extra, words):
    from uvms.cli import main

    rc = main(
        [
            "run",
            "--strategy",
            "decoupled",
            "--goal",
            "2",
            "0",
            "-2",
            "--stiffness",
            "1e5",
            "--force",
            "50",
            "--trajectory",
            "planned",
            *extra,
            "--out",
            str(tmp_path / "run"),
            "--no-animation",
        ]
    )
    lines = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("uvms: error: "), lines
    err = lines[0]
    assert all(w in err for w in words), err


def test_cycloid_default_is_left_out_of_the_configuration_dump():
    """Run folders' identities and cache keys of every cycloid run stay those written before the
    key existed; a planned configuration keeps its key and reads back the same."""
    base = ScenarioConfig()
    assert "trajectory" not in base.model_dump() and "trajectory" not in json.loads(base.model_dump_json())
    assert ScenarioConfig.model_validate({"trajectory": "cycloid"}).model_dump() == base.model_dump()
    planned = ScenarioConfig.model_validate({"trajectory": "planned"})
    assert planned.model_dump()["trajectory"] == "planned"
    assert ScenarioConfig.model_validate(planned.model_dump()) == planned
