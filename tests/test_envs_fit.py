"""uvms.envs fit for learning: rewards that never pay for ending early, reward terms, float32
spaces within finite bounds, reset options, the goal-conditioned form, rgb_array rendering,
contact-free tasks through ``uvms run --task`` and the PPO example's saved policy
(docs/environments.md)."""

from __future__ import annotations

import importlib.util
import re
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import uvms.envs  # noqa: F401, E402  (registers the ids)
from uvms.errors import ConfigError  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ROBOTS = ("nessie-hdt", "bluerov2-alpha5")
ACTIONS = ("generalized", "thrusters")


def _has(module: str) -> bool:
    return importlib.util.find_spec(module) is not None


def _make(task, model="bluerov2-alpha5", action_type="generalized", **kw):
    if task == "Push" and action_type == "thrusters":
        kw["thrusters"] = True
    elif action_type == "thrusters":
        kw["action_type"] = "thrusters"
    return gym.make(f"uvms/{task}-v0", model=model, **kw)


def _episode(env, policy, seed):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    total, steps = 0.0, 0
    while True:
        _, r, terminated, truncated, info = env.step(policy(rng))
        total += r
        steps += 1
        if terminated or truncated:
            return total, steps, terminated and not info["success"], info


# ---------------------------------------------------------------- ending early never pays
@pytest.mark.parametrize(
    "task,model,opts",
    [
        ("Reach", "nessie-hdt", {}),
        ("Reach", "bluerov2-alpha5", {}),
        ("StationKeep", "nessie-hdt", {"duration": 15.0}),
        ("StationKeep", "bluerov2-alpha5", {"duration": 15.0}),
        ("Push", "nessie-hdt", {"duration": 20.0}),
    ],
)
def test_ending_early_never_beats_the_zero_action(task, model, opts):
    """Seeded random, constant +1 / -1 and zero policies: an episode that fails or diverges
    before its time limit returns less than the zero action's full episode, and its failure term
    is the periods left at the task's worst period."""
    env = _make(task, model, **opts)
    shape = env.action_space.shape
    zero_return = {}
    policies = {
        "zero": lambda rng: np.zeros(shape),
        "+1": lambda rng: np.ones(shape),
        "-1": lambda rng: -np.ones(shape),
        "random": lambda rng: rng.uniform(-1.0, 1.0, shape),
    }
    ended_early = 0
    u = env.unwrapped
    for seed in (0, 1, 2):
        zero_return[seed] = _episode(env, policies["zero"], seed)[0]
        for name, policy in policies.items():
            total, steps, failed, info = _episode(env, policy, seed)
            if failed and steps < u.max_steps:
                ended_early += 1
                if name != "zero":  # (StationKeep's zero action drifts off on nessie-hdt: it ends early too)
                    assert total < zero_return[seed], (name, seed, total, zero_return[seed])
                left = u.max_steps - steps
                assert info["reward_terms"]["failure"] == pytest.approx(-u.task.worst_period_cost() * left, rel=1e-12)
    assert ended_early > 0  # the property was exercised


def test_push_divergence_is_charged_for_the_periods_left():
    """The issue's case: Push on nessie-hdt, seed 2, random actions diverges; it now costs the
    penalty plus every period left at the worst period, far below the zero action's return."""
    env = _make("Push", "nessie-hdt")
    shape = env.action_space.shape
    total, steps, failed, info = _episode(env, lambda rng: rng.uniform(-1.0, 1.0, shape), 2)
    u = env.unwrapped
    assert failed and steps < u.max_steps and "diverged" in "; ".join(info["reasons"])
    terms = info["reward_terms"]
    assert terms["divergence"] == -u.divergence_penalty
    assert terms["failure"] == -u.task.worst_period_cost() * (u.max_steps - steps)
    zero, _, _, _ = _episode(env, lambda rng: np.zeros(shape), 2)
    assert total < zero


# ---------------------------------------------------------------- reward terms
@pytest.mark.parametrize("task", ["Reach", "StationKeep", "Push"])
def test_reward_terms_sum_to_the_reward(task):
    env = _make(task, "bluerov2-alpha5", duration=3.0)
    rng = np.random.default_rng(3)
    for seed in (0, 1):
        env.reset(seed=seed)
        while True:
            _, r, te, tr, info = env.step(rng.uniform(-0.3, 0.3, env.action_space.shape))
            terms = info["reward_terms"]
            assert isinstance(terms, dict) and terms
            assert sum(terms.values()) == r
            if te or tr:
                break


def test_a_users_task_reward_is_one_term():
    from uvms.envs import UVMSEnv

    sys.path.insert(0, str(ROOT / "tests" / "user_tasks"))
    try:
        from depth_task import KeepDepth
    finally:
        sys.path.remove(str(ROOT / "tests" / "user_tasks"))
    from uvms.scenario import parse_config

    env = UVMSEnv(KeepDepth(parse_config({})), duration=0.3)
    env.reset(seed=0)
    _, r, *_, info = env.step(np.zeros(env.action_space.shape))
    assert info["reward_terms"] == {"task": r}


# ---------------------------------------------------------------- spaces and checkers
@pytest.mark.parametrize("task", ["Reach", "StationKeep", "Push"])
@pytest.mark.parametrize("model", ROBOTS)
@pytest.mark.parametrize("action_type", ACTIONS)
def test_float32_finite_spaces_pass_both_checkers_without_warnings(task, model, action_type):
    from gymnasium.utils.env_checker import check_env

    env = _make(task, model, action_type, duration=1.0)
    for space in (env.observation_space, env.action_space):
        assert space.dtype == np.float32
        assert np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=True)
        if _has("stable_baselines3"):
            from stable_baselines3.common.env_checker import check_env as sb3_check_env

            sb3_check_env(env.unwrapped, warn=True)
    # every observation of a rollout is in the space: the bounds hold
    obs, _ = env.reset(seed=1)
    rng = np.random.default_rng(1)
    for _ in range(10):
        assert env.observation_space.contains(obs)
        obs, _, te, tr, _ = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
        if te or tr:
            break
    assert env.observation_space.contains(obs)


@pytest.mark.parametrize("task", ["Reach", "StationKeep", "Push"])
def test_float32_observations_round_the_float64_ones(task):
    """With ``dtype="float64"`` the environment gives its float64 numbers; the float32 default
    gives the same numbers rounded (and the same rewards)."""
    a = _make(task, "bluerov2-alpha5", duration=2.0)
    b = _make(task, "bluerov2-alpha5", duration=2.0, dtype="float64")
    assert b.observation_space.dtype == np.float64
    oa, _ = a.reset(seed=4)
    ob, _ = b.reset(seed=4)
    rng = np.random.default_rng(4)
    for _ in range(15):
        assert np.array_equal(oa, ob.astype(np.float32))
        act = rng.uniform(-0.5, 0.5, a.action_space.shape)
        oa, ra, *_ = a.step(act)
        ob, rb, *_ = b.step(act)
        assert ra == rb


# ---------------------------------------------------------------- reset options
def test_reset_options_set_the_goal_object_state_and_randomisation():
    env = _make("Reach", "bluerov2-alpha5")
    u = env.unwrapped
    L = u.observation_layout
    o1, _ = env.reset(seed=5)
    o2, _ = env.reset(seed=5)
    assert np.array_equal(o1, o2)  # no options: the seed's episode
    goal = np.array([0.3, 0.1, 0.2])
    o, _ = env.reset(seed=5, options={"goal_W": goal})
    assert np.allclose(o[L["error_W"]], (goal - o[L["p_WE"]]).astype(np.float32), atol=1e-6)
    assert np.array_equal(u.task.goal, goal)
    q = u.physics.q.copy()
    q[2] += 0.25
    v = np.zeros(u.plant.nv)
    v[0] = 0.1
    o, _ = env.reset(seed=5, options={"q": q, "v": v})
    assert np.array_equal(u.physics.q, q) and np.array_equal(u.physics.v, v)
    assert np.array_equal(o[L["q"]], q.astype(np.float32))
    # this episode's randomisation, then the environment's again
    env.reset(seed=5, options={"randomize": {"joint_noise_rad": 0.2}})
    moved = u.physics.q[7:].copy()
    env.reset(seed=5)
    assert not np.array_equal(moved, u.physics.q[7:])
    with pytest.raises(ConfigError, match=r"unknown option 'goal'.*goal_W, object, q, v, randomize"):
        env.reset(options={"goal": goal})
    with pytest.raises(ConfigError, match="'q': expected"):
        env.reset(options={"q": [0.0, 1.0]})
    with pytest.raises(ConfigError, match="beyond the workspace"):
        env.reset(options={"goal_W": [500.0, 0.0, 0.0]})
    with pytest.raises(ConfigError, match="no object"):
        env.reset(options={"object": {"stiffness": 1e4}})


def test_push_reset_options_move_its_object():
    env = _make("Push", "bluerov2-alpha5", duration=2.0)
    u = env.unwrapped
    L = u.observation_layout
    env.reset(seed=0)
    goal = np.array(u.task.goal) + [0.2, 0.0, 0.1]
    o, _ = env.reset(seed=0, options={"goal_W": goal, "object": {"stiffness": 2e4}})
    assert np.array_equal(o[L["goal_W"]], goal.astype(np.float32))
    assert u.contacts[0].stiffness == 2e4 and np.array_equal(u.contacts[0].point_W, goal)
    assert u.task.config.stiffness == 2e4
    with pytest.raises(ConfigError, match=r"unknown key 'radius' \(keys: point_W, stiffness\)"):
        env.reset(options={"object": {"radius": 1.0}})


def test_vector_env_takes_reset_options():
    vec = gym.make_vec("uvms/Reach-v0", num_envs=2, vectorization_mode="vector_entry_point", model="bluerov2-alpha5")
    goal = [0.3, 0.0, 0.25]
    obs, _ = vec.reset(seed=0, options={"goal_W": goal})
    assert obs.dtype == np.float32
    for e in vec.unwrapped.envs:
        assert np.array_equal(e.task.goal, goal)
    with pytest.raises(ConfigError, match="randomize"):
        vec.reset(options={"randomize": {"mismatch": {"mass_scale": [0.9, 1.1]}}})


# ---------------------------------------------------------------- goal-conditioned
@pytest.mark.parametrize("task", ["Reach", "Push"])
def test_goal_conditioned_observation_and_compute_reward(task):
    from gymnasium.utils.env_checker import check_env

    env = _make(task, "bluerov2-alpha5", goal_conditioned=True, duration=2.0)
    assert set(env.observation_space.spaces) == {"observation", "achieved_goal", "desired_goal"}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=True)
    u = env.unwrapped
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(0)
    ags, dgs, infos, rewards = [], [], [], []
    for _ in range(12):
        obs, r, te, tr, info = env.step(rng.uniform(-0.3, 0.3, env.action_space.shape))
        assert env.observation_space.contains(obs)
        assert np.array_equal(obs["achieved_goal"], obs["observation"][u.observation_layout["p_WE"]])
        # the step's reward from its goals (float32 goals: to their rounding)
        assert u.compute_reward(obs["achieved_goal"], obs["desired_goal"], info) == pytest.approx(r, abs=1e-5)
        ags.append(obs["achieved_goal"])
        dgs.append(obs["desired_goal"])
        infos.append(info)
        rewards.append(r)
        if te or tr:
            break
    batch = u.compute_reward(np.array(ags), np.array(dgs), np.array(infos, dtype=object))
    assert batch.shape == (len(rewards),)
    np.testing.assert_allclose(batch, rewards, atol=1e-5)
    # a relabelled goal at the achieved position: the distance term vanishes, the rest stays
    at_goal = u.compute_reward(np.array(ags), np.array(ags), np.array(infos, dtype=object))
    rest = [sum(x for k, x in i["reward_terms"].items() if k != "distance") for i in infos]
    np.testing.assert_allclose(at_goal, rest, rtol=0, atol=1e-12)
    with pytest.raises(ConfigError, match="goal_conditioned"):
        _make("StationKeep", "bluerov2-alpha5", goal_conditioned=True)


def test_her_trains_on_the_goal_conditioned_reach():
    pytest.importorskip("torch")
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import SAC, HerReplayBuffer

    env = _make("Reach", "bluerov2-alpha5", goal_conditioned=True, duration=1.0)
    agent = SAC(
        "MultiInputPolicy",
        env,
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs={"n_sampled_goal": 2, "goal_selection_strategy": "future", "copy_info_dict": True},
        learning_starts=20,
        batch_size=16,
        train_freq=1,
        gradient_steps=1,
        policy_kwargs={"net_arch": [16, 16]},
        seed=0,
        device="cpu",
        verbose=0,
    )
    agent.learn(total_timesteps=24)
    assert agent._n_updates >= 1  # at least one gradient step on relabelled samples
    buffer = agent.replay_buffer
    sample = buffer.sample(8)
    assert np.all(np.isfinite(sample.rewards.numpy()))


# ---------------------------------------------------------------- rgb_array and video
def test_rgb_array_draws_the_state():
    env = _make("Push", "bluerov2-alpha5", render_mode="rgb_array", duration=1.0)
    env.reset(seed=0)
    a = env.render()
    assert a.dtype == np.uint8 and a.ndim == 3 and a.shape[2] == 3
    assert np.array_equal(a, env.render())  # the same state, the same image
    q = env.unwrapped.physics.q.copy()
    q[7:] = env.unwrapped.plant.lower + 0.1
    env.reset(seed=0, options={"q": q})
    assert not np.array_equal(a, env.render())  # the arm moved: the image changed


def test_record_video_writes_an_mp4(tmp_path):
    pytest.importorskip("moviepy")
    imageio = pytest.importorskip("imageio")
    from gymnasium.wrappers import RecordVideo

    folder = tmp_path / "video"
    env = RecordVideo(
        _make("Reach", "bluerov2-alpha5", render_mode="rgb_array", duration=0.8),
        str(folder),
        episode_trigger=lambda k: True,
        disable_logger=True,
    )
    env.reset(seed=0)
    while True:
        *_, te, tr, _ = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
        if te or tr:
            break
    env.close()
    videos = sorted(folder.glob("*.mp4"))
    assert videos
    frames = list(imageio.v3.imiter(videos[0], plugin="pyav") if _has("av") else imageio.mimread(videos[0]))
    assert len(frames) >= 5 and frames[0].ndim == 3


# ---------------------------------------------------------------- uvms run --task
def _hold_depth_module(tmp_path) -> str:
    doc = (ROOT / "docs" / "environments.md").read_text()
    block = re.search(
        r"```python\n(import numpy as np\nimport uvms\nfrom uvms\.envs import UVMSEnv\n.*?)```", doc, re.DOTALL
    ).group(1)
    (tmp_path / "hold_depth.py").write_text(block)
    return str(tmp_path / "hold_depth.py")


def test_uvms_run_takes_the_documented_contact_free_task(tmp_path, capsys):
    """The docs' HoldDepth(z_W=2.0) through ``uvms run --task``: no push flags, its own 10 s
    duration, a zero command; a task whose constructor fails is one line."""
    import csv

    from uvms.cli import main

    path = _hold_depth_module(tmp_path)
    out = tmp_path / "run"
    status = main(["run", "--task", f"{path}:HoldDepth", "--out", str(out), "--no-animation"])
    assert status == 0
    with open(out / "timeseries.csv") as f:
        rows = list(csv.DictReader(f))
    assert float(rows[-1]["t"]) == pytest.approx(10.0)
    (tmp_path / "bad_task.py").write_text(
        "import uvms\nclass Bad(uvms.Task):\n    def __init__(self, config):\n        raise ValueError('no water')\n"
    )
    assert main(["run", "--task", f"{tmp_path / 'bad_task.py'}:Bad", "--out", str(tmp_path / "bad")]) == 2
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("uvms: error:")]
    assert len(lines) == 1 and "Bad(config) failed: ValueError: no water" in lines[0]


# ---------------------------------------------------------------- the PPO example
def test_train_ppo_saves_a_policy_that_reloads(tmp_path, capsys):
    pytest.importorskip("torch")
    pytest.importorskip("stable_baselines3")
    spec = importlib.util.spec_from_file_location("train_ppo", ROOT / "examples" / "train_ppo.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    import numba
    import torch

    out = tmp_path / "ppo"
    threads = torch.get_num_threads(), numba.get_num_threads()
    assert (
        mod.main(["--steps", "64", "--num-envs", "2", "--n-steps", "32", "--eval-seeds", "1", "--out", str(out)]) == 0
    )
    assert (torch.get_num_threads(), numba.get_num_threads()) == threads  # its one thread given back
    printed = capsys.readouterr().out
    for name in ("learned (PPO, reloaded)", "zero action", "PD"):
        assert re.search(rf"{re.escape(name)}: mean return -?\d", printed), printed
    assert (out / mod.POLICY_FILE).exists() and (out / mod.NORMALIZE_FILE).exists()
    # reloaded, the policy acts on raw observations through the saved statistics

    env = gym.make("uvms/Reach-v0", model="bluerov2-alpha5")
    policy = mod.load_policy(out, env)
    obs, _ = env.reset(seed=0)
    a = policy(obs)
    assert a.shape == env.action_space.shape and np.all(np.abs(a) <= 1.0)
    # the plain numbers (ppo_reach_policy.json) are the same policy: numpy in float64 against
    # SB3's torch in float32, on the observations of an episode it acts in
    import json

    plain = mod.numpy_policy(json.loads((out / mod.NUMBERS_FILE).read_text()), env)
    for _ in range(30):
        a = policy(obs)
        np.testing.assert_allclose(plain(obs), a, rtol=0, atol=1e-5)
        obs, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            obs, _ = env.reset(seed=1)
    with pytest.raises(ValueError, match="numpy_policy"):
        mod.numpy_policy(json.loads((out / mod.NUMBERS_FILE).read_text()), gym.make("uvms/Reach-v0"))
