"""N environments of one task as one :class:`gymnasium.vector.VectorEnv`.

``gymnasium.make_vec("uvms/Reach-v0", num_envs=N, vectorization_mode="vector_entry_point", ...)``
builds a :class:`UVMSVectorEnv`: N :class:`uvms.envs.UVMSEnv` of the same options, each with its
own task, generator and randomisation. ``reset(seed=s)`` seeds environment i with ``s + i`` (as
Gymnasium's SyncVectorEnv), so environment i of the vector equals a single environment reset with
``seed=s + i``, bit for bit. Autoreset follows Gymnasium 1.x's default, ``NEXT_STEP``: the step
after an environment's episode ended resets it and returns its first observation with reward 0
and neither flag set (the action given for it is ignored).
"""
from __future__ import annotations

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from uvms.errors import ConfigError


class UVMSVectorEnv(VectorEnv):
    """``UVMSVectorEnv(task, num_envs, **options)``: ``task`` a task name (``"Push"``,
    ``"Reach"``, ``"StationKeep"``) or a function returning a new Task; ``options`` those of
    :func:`uvms.envs.make_env` (environment and task options)."""

    metadata = {"render_modes": ["html"], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, task, num_envs: int = 1, **options):
        from uvms.envs import make_env

        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ConfigError(f"num_envs: expected a positive integer, got {num_envs!r}")
        if not (isinstance(task, str) or callable(task)):
            raise ConfigError(f"task: expected a task name or a function returning a new Task, got "
                              f"{type(task).__name__}")
        self.envs = [make_env(task if isinstance(task, str) else task(), **dict(options)) for _ in range(num_envs)]
        first = self.envs[0]
        self.num_envs = num_envs
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(first.observation_space, num_envs)
        self.action_space = batch_space(first.action_space, num_envs)
        self.render_mode = first.render_mode
        self.metadata = {**self.metadata, "render_fps": first.metadata["render_fps"]}
        self.observation_layout = first.observation_layout
        self._autoreset = np.zeros(num_envs, dtype=bool)

    def reset(self, *, seed=None, options=None):
        n = self.num_envs
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed: expected an int or {n} seeds, got {len(seeds)}")
        obs = np.zeros(self.observation_space.shape)
        infos: dict = {}
        for i, (env, s) in enumerate(zip(self.envs, seeds)):
            obs[i], info = env.reset(seed=s, options=options)
            infos = self._add_info(infos, info, i)
        self._autoreset[:] = False
        return obs, infos

    def step(self, actions):
        actions = np.asarray(actions, dtype=float)
        if actions.shape != self.action_space.shape:
            raise ValueError(f"actions: expected shape {self.action_space.shape}, got {actions.shape}")
        n = self.num_envs
        obs = np.zeros(self.observation_space.shape)
        rewards = np.zeros(n)
        terminated = np.zeros(n, dtype=bool)
        truncated = np.zeros(n, dtype=bool)
        infos: dict = {}
        for i, env in enumerate(self.envs):
            if self._autoreset[i]:
                obs[i], info = env.reset()
            else:
                obs[i], rewards[i], terminated[i], truncated[i], info = env.step(actions[i])
            infos = self._add_info(infos, info, i)
        self._autoreset = terminated | truncated
        return obs, rewards, terminated, truncated, infos

    def render(self):
        return tuple(env.render() for env in self.envs)

    def close_extras(self, **kwargs):
        for env in self.envs:
            env.close()
