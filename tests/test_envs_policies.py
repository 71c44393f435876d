"""uvms.policies: the paper's strategies on uvms/Push-v0 give the commands and the summary of
``uvms run`` bit for bit; Push passes Gymnasium's checker."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import uvms.envs  # noqa: E402,F401
from uvms.envs import make_env  # noqa: E402

# contact at ~20 s (a 20 s cycloid) and 5 s of it: both strategies' force phase in 25 s
SHORT = dict(trajectory_time=20.0, duration=25.0)


def _same(a, b) -> bool:
    return (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b)) or a == b


def _run_policy(env, policy):
    obs, _ = env.reset(seed=0)
    while True:
        obs, _, terminated, truncated, info = env.step(policy(obs))
        if terminated or truncated:
            return info


@pytest.mark.parametrize(
    "strategy,model,action_type",
    [
        ("coupled", "nessie-hdt", "generalized"),
        ("decoupled", "nessie-hdt", "generalized"),
        ("coupled", "bluerov2-alpha5", "thrusters"),
        ("decoupled", "bluerov2-alpha5", "thrusters"),  # PILIM told the estimate's thrusters (use_thrusters)
    ],
)
def test_policies_give_the_commands_and_summary_of_uvms_run(strategy, model, action_type):
    from uvms.policies import Coupled, Decoupled
    from uvms.scenario import run_scenario

    # the scenario of uvms run; its key thrusters: true makes the environment's actions thrusters
    sc = dict(
        SHORT,
        model=model,
        strategy=strategy,
        goal=(2.0, 0.0, -2.0),
        stiffness=1e5 if model == "nessie-hdt" else 1e4,
        thrusters=action_type == "thrusters",
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # F_des above the feasible force: said once by each
        out = run_scenario(sc)
        env = make_env("Push", normalize=False, **sc)
    assert env.action_type == action_type
    policy = (Coupled if strategy == "coupled" else Decoupled)(env)
    info = _run_policy(env, policy)
    assert np.array_equal(env.result().tau, out.result.tau)  # every command, bit for bit
    assert np.array_equal(env.result().q, out.result.q)
    differ = [k for k in info["metrics"] if not _same(info["metrics"][k], out.summary[k])]
    assert differ == []
    assert info["success"] == out.summary["success"] and info["reasons"] == out.summary["reasons"]
    assert out.summary["contact"]  # the comparison covers the force phase


def test_normalised_policy_actions_within_rounding():
    from uvms.policies import Coupled

    env = make_env("Push", model="nessie-hdt", trajectory_time=5.0, duration=3.0)
    raw = make_env("Push", model="nessie-hdt", trajectory_time=5.0, duration=3.0, normalize=False)
    _run_policy(env, Coupled(env))
    _run_policy(raw, Coupled(raw))
    a, b = env.result().tau, raw.result().tau
    assert np.all(np.abs(a[:, :6]) <= env.nominal.vehicle_force_limits * (1 + 1e-12))
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("model", ["nessie-hdt", "bluerov2-alpha5"])
@pytest.mark.parametrize("action_type", ["generalized", "thrusters"])
def test_push_check_env_and_object_randomisation(model, action_type):
    from gymnasium.utils.env_checker import check_env

    env = gym.make(
        "uvms/Push-v0",
        model=model,
        action_type=action_type,
        duration=1.0,
        randomize={"object_offset_m": [0.2, 0.2, 0.2], "stiffness": [1e3, 1e5]},
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # float32, finite bounds: no warning
        check_env(env.unwrapped, skip_render_check=True)
    u = env.unwrapped
    obs, _ = env.reset(seed=4)
    L = u.observation_layout
    c = u.contacts[0]
    assert np.array_equal(obs[L["goal_W"]], np.float32(c.point_W)) and u.task.config.stiffness == c.stiffness
    assert 1e3 <= c.stiffness <= 1e5 and np.all(np.abs(np.subtract(c.point_W, (2.0, 0.0, -2.0))) <= 0.2)
    assert obs[L["force_des"]][0] == u.task.config.force_des


def test_policy_follows_a_randomised_goal():
    from uvms.policies import Coupled

    env = make_env("Push", model="nessie-hdt", duration=1.0, randomize={"object_offset_m": 0.2})
    policy = Coupled(env)
    goals = []
    for seed in (1, 2):
        obs, _ = env.reset(seed=seed)
        policy(obs)
        goals.append(tuple(policy.controller.task.goal_W))
        assert goals[-1] == tuple(env.task.config.goal) == tuple(env.contacts[0].point_W)
    assert goals[0] != goals[1]
