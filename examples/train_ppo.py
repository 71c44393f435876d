"""Train Reach with Stable-Baselines3 PPO on the vector environment (``pip install 'uvms[rl]'``).

uvms/Reach-v0 on bluerov2-alpha5 (its light arm and vehicle: a quick task), 8 environments in one
:class:`uvms.envs.vector.UVMSVectorEnv`, 20 s episodes at 10 Hz. PPO's observation normalisation
matters here: the observation mixes time (s), positions (m), quaternions and velocities.

    python examples/train_ppo.py --steps 200000 --out out/train-ppo

(8 minutes on two shared cores: torch and the environments' batch on one thread each, ``--threads``.)

Writes ``learning_curve.png`` (mean episode return against environment steps), ``ppo_reach.zip``
(the policy) and ``vecnormalize.pkl`` (the observation normalisation's statistics: the policy was
trained on normalised observations and acts on nothing else), then reloads both, as a user would,
and prints the return of the learned policy beside the zero action's and the hand-tuned PD's on
the same evaluation seeds. ``load_policy(out)`` gives ``policy(obs) -> action`` for raw
observations of one environment. tests/test_envs_fit.py runs it for a few hundred steps.

``ppo_reach_policy.json`` holds the same deterministic policy as plain numbers (the normalisation's
statistics and the actor's layers), which :func:`numpy_policy` evaluates without torch. The
``uvms benchmark`` entry ``ppo (example)`` (:func:`benchmark_policy`, on its Reach task: nessie-hdt, 30 s) is
the committed ``train_ppo_policy.json``, trained on goals drawn around Reach's default offset
(never the benchmark's held-out offsets or seeds) by

    python examples/train_ppo.py --model nessie-hdt --duration 30 --goal-noise-m 0.2 \
        --steps 200000 --out out/train-ppo-nessie
    cp out/train-ppo-nessie/ppo_reach_policy.json examples/train_ppo_policy.json
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def as_sb3_vec_env(vec, seed: int):
    """A Gymnasium vector environment in SAME_STEP autoreset as Stable-Baselines3's VecEnv (SB3
    has its own vector API: reset() -> obs, step -> obs, rewards, dones, infos with
    ``terminal_observation`` and ``TimeLimit.truncated``)."""
    from stable_baselines3.common.vec_env import VecEnv

    class Adapter(VecEnv):
        def __init__(self):
            super().__init__(vec.num_envs, vec.single_observation_space, vec.single_action_space)
            self._seed = seed

        def reset(self):
            obs, _ = vec.reset(seed=self._seed)
            self._seed = None
            return obs

        def step_async(self, actions):
            self._actions = np.asarray(actions)

        def step_wait(self):
            obs, rew, term, trunc, info = vec.step(self._actions)
            infos = [{} for _ in range(vec.num_envs)]
            for i in np.flatnonzero(term | trunc):
                infos[i] = {"terminal_observation": info["final_obs"][i], "TimeLimit.truncated": bool(trunc[i])}
            return obs, rew, term | trunc, infos

        def close(self):
            vec.close()

        def get_attr(self, name, indices=None):
            return [getattr(e, name) for e in self._envs(indices)]

        def set_attr(self, name, value, indices=None):
            for e in self._envs(indices):
                setattr(e, name, value)

        def env_method(self, name, *args, indices=None, **kwargs):
            return [getattr(e, name)(*args, **kwargs) for e in self._envs(indices)]

        def env_is_wrapped(self, wrapper_class, indices=None):
            return [False for _ in self._envs(indices)]

        def _envs(self, indices):
            return [vec.envs[i] for i in self._get_indices(indices)]

    return Adapter()


POLICY_FILE, NORMALIZE_FILE, NUMBERS_FILE = "ppo_reach.zip", "vecnormalize.pkl", "ppo_reach_policy.json"
#: the policy of the benchmark's ``ppo (example)`` entry (``NUMBERS_FILE`` of the run in the docstring)
BENCHMARK_FILE = Path(__file__).with_name("train_ppo_policy.json")


def load_policy(out, env):
    """``policy(obs) -> action`` of the policy saved in ``out`` for ``env`` (one environment,
    raw observations): the PPO model and its VecNormalize statistics, reloaded."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    out = Path(out)
    norm = VecNormalize.load(str(out / NORMALIZE_FILE), DummyVecEnv([lambda: env]))
    norm.training, norm.norm_reward = False, False  # evaluation: the statistics as they were saved
    agent = PPO.load(out / POLICY_FILE, device="cpu")

    def policy(obs):
        action, _ = agent.predict(norm.normalize_obs(np.asarray(obs)[None, :]), deterministic=True)
        return action[0]

    return policy


def policy_numbers(agent, norm) -> dict:
    """The deterministic policy of ``agent`` (SB3 PPO, an MlpPolicy) on observations normalised by
    ``norm`` (VecNormalize) as plain numbers: the statistics, and the actor's layers (weights,
    biases; tanh between them, the action the last layer's output clipped to the action space)."""
    import torch

    net = agent.policy
    if net.activation_fn is not torch.nn.Tanh:
        raise ValueError(f"policy_numbers: expected tanh activations, got {net.activation_fn.__name__}")
    linear = [m for m in net.mlp_extractor.policy_net if isinstance(m, torch.nn.Linear)] + [net.action_net]
    return {
        "obs_mean": norm.obs_rms.mean.tolist(),
        "obs_var": norm.obs_rms.var.tolist(),
        "epsilon": float(norm.epsilon),
        "clip_obs": float(norm.clip_obs),
        "layers": [
            {"weight": _float32_digits(m.weight), "bias": _float32_digits(m.bias)}  # (torch's float32, exact)
            for m in linear
        ],
    }


def _float32_digits(t) -> list:
    """A float32 tensor's values as 9-digit decimals (float32 comes back from them exactly)."""
    return np.vectorize(lambda x: float(f"{x:.9g}"))(t.detach().numpy().astype(float)).tolist()


def numpy_policy(numbers: dict, env):
    """``policy(obs) -> action`` of :func:`policy_numbers`' output, in numpy (no torch)."""
    mean, var = np.asarray(numbers["obs_mean"], dtype=float), np.asarray(numbers["obs_var"], dtype=float)
    scale, clip = np.sqrt(var + float(numbers["epsilon"])), float(numbers["clip_obs"])
    layers = [(np.asarray(m["weight"], dtype=float), np.asarray(m["bias"], dtype=float)) for m in numbers["layers"]]
    space = getattr(env, "unwrapped", env).action_space
    if mean.shape != getattr(env, "unwrapped", env).observation_space.shape or layers[-1][1].shape != space.shape:
        raise ValueError(
            f"numpy_policy: a policy of observations {mean.shape} and actions {layers[-1][1].shape}, "
            f"an environment of {env.observation_space.shape} and {space.shape}"
        )

    def policy(obs):
        x = np.clip((np.asarray(obs, dtype=float) - mean) / scale, -clip, clip)
        for w, b in layers[:-1]:
            x = np.tanh(w @ x + b)
        w, b = layers[-1]
        return np.clip(w @ x + b, space.low, space.high).astype(space.dtype)

    return policy


def benchmark_policy(env):
    """The committed PPO policy (``train_ppo_policy.json``) as the ``uvms benchmark`` entry
    ``ppo (example)``: ``benchmark_policy(env)(obs) -> action`` on the benchmark's Reach environment."""
    import json

    return numpy_policy(json.loads(BENCHMARK_FILE.read_text()), env)


benchmark_policy.benchmark_tasks = ("reach",)


def pd_policy(env, kp: float = 5.0, kd: float = 2.0):
    """A hand-tuned PD on the end-effector, by the vehicle alone: its force (body frame, normalised,
    clipped to the action's range) ``kp e - kd v_WE`` rotated from the world, the joints at zero
    torque; a baseline that needs no learning (kp, kd: the best of four pairs tried on bluerov2-alpha5,
    where it holds the goal: return +8.3 against the zero action's -76.5)."""
    u = env.unwrapped
    L = u.observation_layout
    from uvms.rotations import matrix_from_quat

    def policy(obs):
        obs = np.asarray(obs, dtype=float)
        q, e, v_e = obs[L["q"]], obs[L["error_W"]], obs[L["v_WE"]]
        f_W = kp * e - kd * v_e
        f_B = matrix_from_quat(q[3:7]).T @ f_W
        a = np.zeros(u.action_space.shape)
        a[:3] = np.clip(f_B, -1.0, 1.0)
        return a

    return policy


def episode_return(env, policy, seed: int) -> float:
    obs, _ = env.reset(seed=seed)
    total = 0.0
    while True:
        obs, r, terminated, truncated, _ = env.step(policy(obs))
        total += float(r)
        if terminated or truncated:
            return total


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--model", default="bluerov2-alpha5")
    p.add_argument("--num-envs", type=int, default=8)
    p.add_argument("--steps", type=int, default=200_000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="out/train-ppo")
    p.add_argument("--n-steps", type=int, default=256, help="PPO's rollout length per environment")
    p.add_argument("--eval-seeds", type=int, default=5, help="evaluation episodes (seeds 1000...)")
    p.add_argument("--threads", type=int, default=1, help="threads of torch and of the vector env's batch (numba)")
    p.add_argument("--duration", type=float, default=None, help="Reach's episode (s; default its own, 20 s)")
    p.add_argument("--goal-noise-m", type=float, default=0.0, help="Reach's goal drawn within this half-width (m)")
    a = p.parse_args(argv)

    from uvms.extras import require

    with require("rl", "examples/train_ppo.py"):
        import gymnasium as gym
        from stable_baselines3 import PPO
        from stable_baselines3.common.callbacks import BaseCallback
        from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    import numba
    import torch

    import uvms.envs  # noqa: F401  (registers the ids)

    # one thread each by default: torch's and numba's OpenMP pools spin-wait for work, so with two
    # threads on two cores each holds the cores while the other runs (SB3's update of a 64x64 MLP
    # took 8 x the CPU time beside numba's threads); the environments' outputs do not depend on it
    before = torch.get_num_threads(), numba.get_num_threads()  # given back after training
    torch.set_num_threads(a.threads)
    numba.set_num_threads(min(a.threads, numba.config.NUMBA_NUM_THREADS))
    task = {"goal_noise_m": a.goal_noise_m} | ({} if a.duration is None else {"duration": a.duration})
    vec = gym.make_vec(
        "uvms/Reach-v0",
        num_envs=a.num_envs,
        vectorization_mode="vector_entry_point",
        autoreset_mode="same_step",
        model=a.model,
        randomize={"joint_noise_rad": 0.1},
        **task,
    )
    venv = VecNormalize(VecMonitor(as_sb3_vec_env(vec, seed=a.seed)), norm_obs=True, norm_reward=True)

    curve = []

    class Curve(BaseCallback):
        def _on_step(self) -> bool:
            for info in self.locals["infos"]:
                if "episode" in info:
                    curve.append((self.num_timesteps, info["episode"]["r"]))
            return True

    agent = PPO(
        "MlpPolicy",
        venv,
        seed=a.seed,
        n_steps=a.n_steps,
        batch_size=min(256, a.n_steps * a.num_envs),
        verbose=0,
        device="cpu",
    )
    try:
        agent.learn(total_timesteps=a.steps, callback=Curve())
    finally:
        torch.set_num_threads(before[0])
        numba.set_num_threads(before[1])
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    agent.save(out / POLICY_FILE)
    venv.save(str(out / NORMALIZE_FILE))  # the observations' statistics: the policy needs them
    numbers = {"model": a.model, "task": task, "steps": a.steps, "seed": a.seed} | policy_numbers(agent, venv)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps, returns = np.array(curve).T if curve else (np.zeros(0), np.zeros(0))
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(steps, returns, ".", alpha=0.3, label="episodes")
    if len(returns) >= 20:
        k = np.ones(20) / 20
        ax.plot(steps[19:], np.convolve(returns, k, mode="valid"), label="mean of 20")
    ax.set_xlabel("environment steps")
    ax.set_ylabel("episode return")
    ax.legend()
    fig.savefig(out / "learning_curve.png", dpi=120)
    print(f"{len(curve)} training episodes; {out / 'learning_curve.png'}")

    # the saved policy reloaded, as a user would, against zero action and the PD on the same seeds
    env = gym.make("uvms/Reach-v0", model=a.model, **task)
    zero = np.zeros(env.action_space.shape, dtype=env.action_space.dtype)
    seeds = range(1000, 1000 + a.eval_seeds)
    rows = {
        "learned (PPO, reloaded)": load_policy(out, env),
        "learned (plain numbers)": numpy_policy(numbers, env),
        "zero action": lambda obs: zero,
        "PD": pd_policy(env),
    }
    for name, policy in rows.items():
        r = [episode_return(env, policy, s) for s in seeds]
        numbers[name] = float(np.mean(r))
        print(f"{name}: mean return {np.mean(r):.2f} over {len(r)} episodes (seeds {seeds[0]}-{seeds[-1]})")
    numbers["eval_seeds"] = list(seeds)
    import json

    layers = numbers.pop("layers")  # the returns first, the layers last: a file to read
    (out / NUMBERS_FILE).write_text(json.dumps(numbers | {"layers": layers}))
    print(f"the policy as plain numbers: {out / NUMBERS_FILE}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
