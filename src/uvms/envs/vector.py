"""N environments of one task as one :class:`gymnasium.vector.VectorEnv`.

``gymnasium.make_vec("uvms/Reach-v0", num_envs=N, vectorization_mode="vector_entry_point", ...)``
builds a :class:`UVMSVectorEnv`: N :class:`uvms.envs.UVMSEnv` of the same options, each with its
own task, generator and randomisation. ``reset(seed=s)`` seeds environment i with ``s + i`` (as
Gymnasium's SyncVectorEnv), so environment i of the vector equals a single environment reset with
``seed=s + i``, bit for bit.

Stepping: every environment's command (its actuation and task), the physics in compiled calls
(:class:`uvms.sim.batch.BatchPhysics`: numba ``prange`` over the environments, the interpreter
lock released; row i is ``Simulator.step``'s result bit for bit), then every environment's
observation, reward and termination. The environments are stepped in two groups (halves), so
that the Python of one group (its commands, its outcomes) runs while the other group's physics
runs in a worker thread: on 2 cores the Python no longer leaves a core idle. That needs one plant for all:
with randomised plant parameters (``randomize`` ``mismatch`` or ``current_W``) each environment
has its own model and the vector steps them one after the other (``batched`` says which).
Objects moved by the randomisation are per environment either way. Autoreset follows Gymnasium 1.x's default, ``NEXT_STEP``: the step
after an environment's episode ended resets it and returns its first observation with reward 0
and neither flag set (the action given for it is ignored). ``autoreset_mode="same_step"``
(Gymnasium's ``SAME_STEP``, what Stable-Baselines3 expects) resets it in the step that ended the
episode: the observation returned is the new episode's first, the final one is in
``info["final_obs"]`` and the final info in ``info["final_info"]``.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from uvms.errors import ConfigError


class UVMSVectorEnv(VectorEnv):
    """``UVMSVectorEnv(task, num_envs, **options)``: ``task`` a task name (``"Push"``,
    ``"Reach"``, ``"StationKeep"``) or a function returning a new Task; ``options`` those of
    :func:`uvms.envs.make_env` (environment and task options; a ``render_path`` becomes one page
    per environment, ``<stem>-<i>.html``)."""

    metadata = {"render_modes": ["html"], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, task, num_envs: int = 1, autoreset_mode="next_step", **options):
        from uvms.envs import make_env

        modes = {"next_step": AutoresetMode.NEXT_STEP, "same_step": AutoresetMode.SAME_STEP}
        mode = autoreset_mode if isinstance(autoreset_mode, AutoresetMode) else modes.get(autoreset_mode)
        if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise ConfigError(f"autoreset_mode: expected 'next_step' or 'same_step', got {autoreset_mode!r}")
        self.autoreset_mode = mode

        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ConfigError(f"num_envs: expected a positive integer, got {num_envs!r}")
        if not (isinstance(task, str) or callable(task)):
            raise ConfigError(f"task: expected a task name or a function returning a new Task, got "
                              f"{type(task).__name__}")
        def opts(i):  # with render_path, environment i writes its own page: <stem>-<i>.html
            o = dict(options)
            if o.get("render_path") is not None:
                p = Path(o["render_path"])
                o["render_path"] = p.with_name(f"{p.stem}-{i}{p.suffix}")
            return o

        self.envs = [make_env(task if isinstance(task, str) else task(), **opts(i)) for i in range(num_envs)]
        first = self.envs[0]
        self.num_envs = num_envs
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(first.observation_space, num_envs)
        self.action_space = batch_space(first.action_space, num_envs)
        self.render_mode = first.render_mode
        self.metadata = {**self.metadata, "render_fps": first.metadata["render_fps"], "autoreset_mode": mode}
        self.observation_layout = first.observation_layout
        self._autoreset = np.zeros(num_envs, dtype=bool)
        sim = first.simulator
        self.batched = not first.randomization.changes_model and sim.thrusters is None
        # batched: the environments in two groups, each one BatchPhysics; while one group's physics
        # runs (compiled, the interpreter lock released, in a worker thread) the Python of the other's
        # commands or outcomes runs here. A group of one environment is a batch of one.
        self._groups: list[tuple[slice, object]] = []
        self._worker = None
        if self.batched:
            from uvms.sim.batch import BatchPhysics

            h = (num_envs + 1) // 2
            for sl in (slice(0, h), slice(h, num_envs)) if num_envs > 1 else (slice(0, 1),):
                self._groups.append((sl, BatchPhysics(first.plant, sl.stop - sl.start, dt=sim.dt,
                                                      substeps=sim.substeps,
                                                      contacts=[e.contacts for e in self.envs[sl]],
                                                      max_speed=sim.max_speed)))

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
            obs[i], info = self._reset_one(i, seed=s, options=options)
            infos = self._add_info(infos, info, i)
        self._autoreset[:] = False
        return obs, infos

    def _reset_one(self, i: int, **kw):
        out = self.envs[i].reset(**kw)
        for sl, batch in self._groups:  # its objects, as its randomisation drew them
            if sl.start <= i < sl.stop:
                batch.set_env_contacts(i - sl.start, self.envs[i].contacts)
        return out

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
        taus = np.zeros((n, self.envs[0].plant.nv))
        same = self.autoreset_mode == AutoresetMode.SAME_STEP

        def commands(sl):
            for i in range(sl.start, sl.stop):
                if not self._autoreset[i]:
                    taus[i] = self.envs[i].command(actions[i])

        def outcomes(sl, infos):
            for i in range(sl.start, sl.stop):
                env = self.envs[i]
                if self._autoreset[i]:
                    obs[i], info = self._reset_one(i)
                else:
                    obs[i], rewards[i], terminated[i], truncated[i], info = env.finish(taus[i])
                    if same and (terminated[i] or truncated[i]):  # as Gymnasium's SyncVectorEnv
                        infos = self._add_info(infos, {"final_obs": obs[i].copy(), "final_info": info}, i)
                        obs[i], info = self._reset_one(i)
                infos = self._add_info(infos, info, i)
            return infos

        if not self._groups:  # one plant per environment: each steps alone
            commands(slice(0, n))
            infos = outcomes(slice(0, n), infos)
        else:
            # group 0's commands, its physics started; group 1's commands meanwhile; group 1's physics
            # started, group 0's outcomes meanwhile; group 1's outcomes. Every environment's numbers
            # are those of stepping them one after the other (each its own workspace and state).
            pending = None
            try:
                for g, (sl, batch) in enumerate(self._groups):
                    commands(sl)
                    if pending is not None:
                        self._preset(*pending[0], pending[1].result())
                    q = np.array([env.physics.q for env in self.envs[sl]])
                    v = np.array([env.physics.v for env in self.envs[sl]])
                    pending = ((sl, q, v), self._submit(batch.step, q, v, taus[sl]))
                    if g > 0:
                        infos = outcomes(self._groups[g - 1][0], infos)
                self._preset(*pending[0], pending[1].result())
                pending = None
            finally:
                if pending is not None:  # a command raised: let the started physics finish first
                    pending[1].result()
            infos = outcomes(self._groups[-1][0], infos)
        self._autoreset = (terminated | truncated) & (not same)
        return obs, rewards, terminated, truncated, infos

    def _submit(self, f, *args):
        """``f(*args)`` in the worker thread (one, started on first use): a future. With one group
        there is nothing to overlap: called here."""
        from concurrent.futures import Future

        if len(self._groups) == 1:
            done = Future()
            done.set_result(f(*args))
            return done
        if self._worker is None:
            from concurrent.futures import ThreadPoolExecutor

            self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="uvms-batch")
        return self._worker.submit(f, *args)

    def _preset(self, sl, q, v, result) -> None:
        """The batched period's outcome handed to the environments of group ``sl``."""
        f_W, rc = result
        for j, i in enumerate(range(sl.start, sl.stop)):
            if not self._autoreset[i] and rc[j] == 0:  # a failed period is integrated again, and raises
                self.envs[i].simulator.preset(q[j], v[j], f_W[j])

    def render(self):
        return tuple(env.render() for env in self.envs)

    def close_extras(self, **kwargs):
        if self._worker is not None:
            self._worker.shutdown(wait=True)
            self._worker = None
        for env in self.envs:
            env.close()
