"""N environments of one task as one :class:`gymnasium.vector.VectorEnv`.

``gymnasium.make_vec("uvms/Reach-v0", num_envs=N, vectorization_mode="vector_entry_point", ...)``
builds a :class:`UVMSVectorEnv`: N :class:`uvms.envs.UVMSEnv` of the same options, each with its
own task, generator and randomisation. ``reset(seed=s)`` seeds environment i with ``s + i`` (as
Gymnasium's SyncVectorEnv), so environment i of the vector equals a single environment reset with
``seed=s + i``, bit for bit.

Stepping: every environment's command first (its actuation and task), then the physics of all N
in one compiled call (:class:`uvms.sim.batch.BatchPhysics`: numba ``prange`` over the
environments, the interpreter lock released; row i is ``Simulator.step``'s result bit for bit),
then every environment's observation, reward and termination. An ordinary step of a task whose
batched form takes the states' quantities (Push: every environment steps, none ends) runs in
arrays: the end-effector frames of all states in one compiled call, the episodes' log rows from
them, the measurement, observations, rewards and infos over the arrays, and per environment
only its physics taking its outcome (``_step_all``; any other step goes per environment, the
same numbers bit for bit: tests/test_envs_vector_batched.py). That needs one plant for all:
with randomised plant parameters (``randomize`` ``mismatch`` or ``current_W``) each environment
has its own model and the vector steps them one after the other (``batched`` says which;
``batch`` is the BatchPhysics, None when not batched, and ``batch_wall_s``/``batch_cpu_s`` the
wall and this thread's CPU time spent in its compiled call, accumulated over the steps).
Objects moved by the randomisation are per environment either way. Autoreset follows Gymnasium 1.x's default, ``NEXT_STEP``: the step
after an environment's episode ended resets it and returns its first observation with reward 0
and neither flag set (the action given for it is ignored). ``autoreset_mode="same_step"``
(Gymnasium's ``SAME_STEP``, what Stable-Baselines3 expects) resets it in the step that ended the
episode: the observation returned is the new episode's first, the final one is in
``info["final_obs"]`` and the final info in ``info["final_info"]``.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from uvms.extras import require

with require("gym", "uvms.envs"):
    import gymnasium as gym
    from gymnasium.vector import AutoresetMode, VectorEnv
    from gymnasium.vector.utils import batch_space

from uvms.errors import ConfigError
from uvms.rotations import cross3


def _randomization(spec):
    from uvms.envs.env import Randomization

    return Randomization.of(spec)


_NAN_BITS = np.array(np.nan).view(np.uint64)  # the NaN a Recorder fills its new columns with


class _Hooks(NamedTuple):
    """A task class's batched ``before_step`` and its constants (Push's ``batch_before_step``,
    ``batch_constants``), for the vector's step in arrays."""

    before_step: Any
    constants: Any


class _Ended(NamedTuple):
    """The states a step in arrays ended at (``UVMSVectorEnv._step_all``): their ids, the task's log
    columns (keys, values (N, K)), ticks, times, contact forces and the log's end-effector
    positions: the next period's rows while the states are the same."""

    ids: list
    keys: list
    log: np.ndarray
    tick: list
    t: np.ndarray
    f_W: np.ndarray
    p_ee: np.ndarray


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
            raise ConfigError(
                f"task: expected a task name or a function returning a new Task, got {type(task).__name__}"
            )

        def opts(i):  # with render_path, environment i writes its own page: <stem>-<i>.html
            o = dict(options)
            if o.get("render_path") is not None:
                p = Path(o["render_path"])
                o["render_path"] = p.with_name(f"{p.stem}-{i}{p.suffix}")
            return o

        self.envs = [make_env(task if isinstance(task, str) else task(), **opts(i)) for i in range(num_envs)]
        first = self.envs[0]
        if first.goal_conditioned:
            raise ConfigError(
                "goal_conditioned: the vector environment steps flat observations; wrap single "
                "environments (gymnasium.vector.SyncVectorEnv, Stable-Baselines3's DummyVecEnv)"
            )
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
        self.batch = None
        self.batch_wall_s = self.batch_cpu_s = 0.0
        # the task's batched observation and reward (one plant for all: its limits are everyone's)
        kind = type(first.task)
        hook = getattr(kind, "batch_observation_reward", None)
        same_kind = all(type(e.task) is kind for e in self.envs)
        self._batched_task = hook if (self.batched and same_kind and callable(hook)) else None
        self._workspace = None
        if self.batched:
            from uvms.sim.batch import BatchPhysics

            self.batch = BatchPhysics(
                first.plant,
                num_envs,
                dt=sim.dt,
                substeps=sim.substeps,
                contacts=[e.contacts for e in self.envs],
                max_speed=sim.max_speed,
            )
            self._workspace = first.plant.create_data()  # one for all (UVMSEnv.share_workspace)
            for env in self.envs:
                env.share_workspace(self._workspace)
        # the step of all in arrays (_step_all): a task whose batched form takes the states'
        # measurement and end-effector positions (Push's batch_measured), one actuation for all
        # without a state of its own, no navigation between the plant and the observation
        self._hooks = _Hooks(getattr(kind, "batch_before_step", None), getattr(kind, "batch_constants", None))
        self._all_at_once = (
            self._batched_task is not None
            and getattr(kind, "batch_measured", False)
            and callable(self._hooks.before_step)
            and callable(self._hooks.constants)
            and first.actuation.stateless
            and all(e.simulator.sensing is None for e in self.envs)
        )
        if self._all_at_once:
            from uvms.dynamics.fastcall import Entry
            from uvms.envs.kernels import ee_frames

            m = first.plant
            self._frames = Entry(ee_frames, by_model=True)
            self._ee_body = int(m.ee_body)
            self._r_ee = np.asarray(m.p_ee, dtype=float)  # as the log's Recorder
            self._R_ee = m.R_ee  # as the wrist sensor's Simulator.sense
            self._r_E = self._R_ee.T @ self._r_ee
            self._max_steps = min(e.max_steps for e in self.envs)
            self._recorders: tuple | None = None  # (log keys, every episode's Recorder and columns)
            self._ended: _Ended | None = None  # how the last step in arrays ended (_record_all)
            self._tasks = [e.task for e in self.envs]
            self._constants: dict | None = None  # the task's batch_constants, until a reset
            self._R_buf, self._pw_buf, self._u_buf = np.empty((num_envs, 3, 3)), np.empty((num_envs, 3)), np.empty(3)

    def reset(self, *, seed=None, options=None):
        from uvms.envs.env import check_reset_options

        check_reset_options(options)  # before any sub-environment resets
        n = self.num_envs
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed: expected an int or {n} seeds, got {len(seeds)}")
        if options and "randomize" in options and self.batched and _randomization(options["randomize"]).changes_model:
            raise ConfigError(
                "reset: options 'randomize': a draw of the plant's parameters (mismatch, current_W) "
                "needs a vector built with them (its environments then have their own plants)"
            )
        obs = np.zeros(self.observation_space.shape, dtype=self.observation_space.dtype)
        infos: dict = {}
        for i, (_env, s) in enumerate(zip(self.envs, seeds)):
            obs[i], info = self._reset_one(i, seed=s, options=options)
            infos = self._add_info(infos, info, i)
        self._autoreset[:] = False
        return obs, infos

    def _reset_one(self, i: int, **kw):
        out = self.envs[i].reset(**kw)
        self._constants = None  # (its goal and object may have moved)
        if self.batch is not None:  # its objects, as its randomisation drew them
            self.batch.set_env_contacts(i, self.envs[i].contacts)
            self.envs[i].share_workspace(self._workspace)  # (a plant rebuilt with moved objects has its own)
        return out

    def step(self, actions):
        actions = np.asarray(actions, dtype=float)
        if actions.shape != self.action_space.shape:
            raise ValueError(f"actions: expected shape {self.action_space.shape}, got {actions.shape}")
        n = self.num_envs
        taus = self._commands(actions)
        batch = self.batch
        if batch is not None:
            physics = [env.physics for env in self.envs]
            q = np.array([ph.q for ph in physics])
            v = np.array([ph.v for ph in physics])
            all_at_once = self._ordinary_step(physics, taus)
            if all_at_once:  # the rows the episodes record, at the states before the period
                t_prev = self._record_all(physics, q, v, taus)
            friction = batch.has_friction
            if friction:  # the friction state (anchor, stick/slip) of each physics goes with its state
                for i, env in enumerate(self.envs):
                    batch.set_contact_state(i, env.physics.contact_state)
            t0, c0 = time.perf_counter(), time.thread_time()
            f_W, rc = batch.step(q, v, taus)
            self.batch_wall_s += time.perf_counter() - t0
            self.batch_cpu_s += time.thread_time() - c0
            if all_at_once and not rc.any():
                return self._step_all(physics, (t_prev, q, v, f_W), taus, friction)
            # else each environment's own step (a row recorded above is recorded again, the same numbers)
            for i, env in enumerate(self.envs):
                if not self._autoreset[i] and rc[i] == 0:  # a failed period is integrated again, and raises
                    env.physics.preset(q[i], v[i], f_W[i], batch.contact_state(i) if friction else None)
        obs = np.zeros(self.observation_space.shape, dtype=self.observation_space.dtype)
        rewards = np.zeros(n)
        terminated = np.zeros(n, dtype=bool)
        truncated = np.zeros(n, dtype=bool)
        same = self.autoreset_mode == AutoresetMode.SAME_STEP
        env_infos: list = [None] * n
        final: list = [None] * n
        observed = self._observe_batch(taus)
        for i, env in enumerate(self.envs):
            if self._autoreset[i]:
                obs[i], env_infos[i] = self._reset_one(i)
            else:
                if observed is None:
                    out = env.finish(taus[i])
                else:
                    out = env.conclude(*observed[i])
                obs[i], rewards[i], terminated[i], truncated[i], info = out
                if same and (terminated[i] or truncated[i]):  # as Gymnasium's SyncVectorEnv
                    final[i] = {"final_obs": obs[i].copy(), "final_info": info}
                    obs[i], info = self._reset_one(i)
                env_infos[i] = info
        infos = self._gather_infos(final)
        infos = self._gather_infos(env_infos, infos)
        self._autoreset = (terminated | truncated) & (not same)
        return obs, rewards, terminated, truncated, infos

    def _ordinary_step(self, physics: list, taus: np.ndarray) -> bool:
        """Whether this step can run in arrays (:meth:`_step_all`): every environment steps (none
        resets), none reaches its time limit, no policy's log is attached and every command is
        finite."""
        if not self._all_at_once or self._autoreset.any() or not np.isfinite(taus).all():
            return False
        envs = self.envs
        # (an episode's log has room for max_steps + 1 rows, and its tick is at most its steps)
        if max([env.steps for env in envs]) + 1 >= self._max_steps:
            return False
        return all([env.policy_log is None for env in envs])

    def _ee_frames(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The end-effector positions (N, 3, a new array) of the states ``q``, ``v``, and its
        body's world rotations and origins in ``_R_buf``, ``_pw_buf``, computed on the shared
        workspace (whose kinematics are then of no state: marked so)."""
        ws = self._workspace
        assert ws is not None  # (_all_at_once: batched, one workspace for all)
        p = np.empty((q.shape[0], 3))
        self._frames.call(ws.P, ws.W, q, v, self._ee_body, (p, self._R_buf, self._pw_buf, self._u_buf))
        ws.kinematics_of = None
        return p

    def _record_all(self, physics: list, q: np.ndarray, v: np.ndarray, taus: np.ndarray) -> np.ndarray:
        """Every episode's row of this period (:meth:`uvms.Episode.step` records it), into each
        episode's own log (``Episode.recorder``): the state, the command, the contact force, the
        end-effector position (the Recorder's expression, over the rows) and the task's log
        columns; those the last step computed when the states are the very ones it ended at.
        Returns the states' times (N,)."""
        ids = [ph.state_id for ph in physics]
        last = self._ended
        same = last is not None and last.ids == ids  # (no reset and no step of its own since)
        if last is not None and same:
            keys, x, k, t, f, p_ee = last.keys, last.log, last.tick, last.t, last.f_W, last.p_ee
        else:
            self._ee_frames(q, v)
            p_ee = np.add(self._pw_buf, self._R_buf @ self._r_ee)
            rows = [env.episode.task_log() for env in self.envs]
            keys = list(rows[0])
            x = np.array([[row[key] for key in keys] for row in rows], dtype=float).reshape(len(rows), len(keys))
            k = [ph.tick for ph in physics]
            t = np.array([ph.t for ph in physics])
            f = np.array([ph.f_W for ph in physics])
        # a column of the standard NaN in every row is left as its Recorder made it (filled with it)
        written = [key for key, blank in zip(keys, (x.view(np.uint64) == _NAN_BITS).all(axis=0).tolist()) if not blank]
        if len(written) < len(keys):
            x = x[:, [keys.index(key) for key in written]]
        recs, columns = self._logs(keys, written, same)
        for rec, cols, r, ti, qi, vi, taui, fi, pi, xi in zip(
            recs, columns, k, t.tolist(), q, v, taus, f, p_ee, x.tolist()
        ):
            rec.t[r], rec.q[r], rec.v[r], rec.tau[r], rec.f[r], rec.p_ee[r] = ti, qi, vi, taui, fi, pi
            for col, val in zip(cols, xi):
                col[r] = val
            rec.n = r + 1
        return t

    def _logs(self, keys: list, written: list, same: bool) -> tuple[list, list]:
        """Every episode's Recorder with its log columns ``keys`` (each made as its ``record``
        makes one), and those of ``written``; looked up again for an episode that reset since
        (``same``: the states are those the last step in arrays ended at, so no episode did)."""
        known = self._recorders
        if known is None or known[0] != (keys, written):
            known = self._recorders = ((keys, written), [None] * self.num_envs, [None] * self.num_envs)
        elif same:
            return known[1], known[2]
        _, recs, columns = known
        for i, env in enumerate(self.envs):
            rec = env.episode.recorder
            assert rec is not None  # (every environment stepping was reset: _commands checked)
            if rec is not recs[i]:
                for key in keys:
                    if key not in rec.extra:
                        rec.extra[key] = np.full(len(rec.t), np.nan)
                recs[i], columns[i] = rec, [rec.extra[key] for key in written]
        return recs, columns

    def _step_all(self, physics: list, state: tuple, taus: np.ndarray, friction: bool):
        """An ordinary step (:meth:`_ordinary_step`) after the batched physics, in arrays: the
        measurement (the wrist sensor's expression per environment in contact), the end-effector
        positions, the task's observations and rewards of all at once; each physics takes its
        outcome; the infos in Gymnasium's convention (key -> array, ``_key`` its mask). ``state``:
        the times the period started at, and the batch's states and contact forces at its end."""
        n = self.num_envs
        t_prev, q, v, f_W = state
        p_WE = self._ee_frames(q, v)
        p_ee = np.add(self._pw_buf, self._R_buf @ self._r_ee)  # the next period's row (_record_all)
        wrench = np.zeros((n, 6))
        bits = f_W.view(np.uint64)
        touching = np.flatnonzero(bits.any(axis=1)).tolist() if bits.any() else []  # f_W not +0.0
        for j in touching:  # in contact: Simulator.sense's wrench
            wrench[j, :3] = (self._R_buf[j] @ self._R_ee).T @ f_W[j]
            wrench[j, 3:] = cross3(self._r_E, wrench[j, :3])
        tasks = self._tasks
        if self._constants is None:
            self._constants = self._hooks.constants(tasks)
        measured = {
            "obs": {"t": t_prev + physics[0].period, "q": q, "v": v, "wrench_E": wrench},
            "p_WE": p_WE,
            "f_W": f_W,
            "tau": taus,
            "touching": touching,
            "constants": self._constants,
        }
        assert self._batched_task is not None  # (_all_at_once)
        entries, rewards, terms, log = self._batched_task(tasks, physics, measured)
        flat = self._flat(entries, n)
        batch = self.batch
        assert batch is not None  # (_all_at_once: batched)
        for i, (env, ph, qi, vi, fi, tau, obs_i) in enumerate(zip(self.envs, physics, q, v, f_W, taus, flat)):
            ph.preset(qi, vi, fi, batch.contact_state(i) if friction else None)
            ph.step(tau)
            env.took_step(obs_i)
        t = [ph.t for ph in physics]
        k = [ph.tick for ph in physics]
        ids = [ph.state_id for ph in physics]
        obs = flat.astype(self.observation_space.dtype)
        every = np.ones(n, dtype=np.bool_)
        t_now = np.array(t)
        infos: dict = {"t": t_now, "_t": every}
        sub = {}
        for key, x in terms.items():
            sub[key], sub[f"_{key}"] = np.array(x, dtype=float), every.copy()
        infos["reward_terms"], infos["_reward_terms"] = sub, every.copy()
        keys = list(log)
        for key in keys:  # a NaN column ("no reference") is left out, as the environment's info does
            x = np.asarray(log[key], dtype=float)
            has = ~np.isnan(x)
            if has.any():
                infos[key], infos[f"_{key}"] = np.where(has, x, 0.0), has
        columns = np.stack([log[key] for key in keys], axis=1)
        self._ended = _Ended(ids, keys, columns, k, t_now.copy(), f_W, p_ee)
        reason = np.full(n, "", dtype=object)
        infos["reason"], infos["_reason"] = reason, every.copy()
        no = np.zeros(n, dtype=bool)
        return obs, np.asarray(rewards, dtype=float), no, no.copy(), infos

    def _flat(self, entries: dict, rows: int) -> np.ndarray:
        """The task's batched observation entries as the flat observations (rows, size), clipped
        to the sensor's range."""
        shape = self.single_observation_space.shape
        assert shape is not None  # a Box: the environment's flat observation vector
        flat = np.empty((rows, shape[0]))
        layout = self.observation_layout
        for key, x in entries.items():
            flat[:, layout[key]] = np.asarray(x).reshape(rows, -1)
        if self.envs[0].clips:
            self.envs[0].clip_observation(flat)
        return flat

    def _observe_batch(self, taus: np.ndarray) -> list | None:
        """With one plant for all and a task with a batched form (its ``batch_observation_reward``,
        docs/environments.md): every stepping environment's episode step without its observation
        and reward, then those of all of them in one call. Returns, per environment, the arguments
        of :meth:`UVMSEnv.conclude` (None for one about to reset); None without a batched form
        (each environment then finishes its own period)."""
        if self._batched_task is None:
            return None
        live = np.flatnonzero(~self._autoreset)
        observed: list = [None] * self.num_envs
        ok = []
        for i in live:
            env = self.envs[i]
            observed[i] = (env.episode.step(command=taus[i], observe=False),)
            if env.physics.error is None:  # a diverged period keeps its last observation
                ok.append(i)
        if ok:
            entries, rewards = self._batched_task([self.envs[i].task for i in ok], [self.envs[i].physics for i in ok])
            flat = self._flat(entries, len(ok))
            for j, i in enumerate(ok):
                observed[i] += (flat[j], float(rewards[j]))
        return observed

    def _commands(self, actions: np.ndarray) -> np.ndarray:
        """Every stepping environment's command (N, nv; zero for one about to reset). The actions
        are checked all at once before any task sees its own (a bad action changes no
        environment); a stateless actuation (``"generalized"``) acts on all N rows in one call
        (elementwise: row i is ``env.actuation(actions[i])`` bit for bit), then each task's
        ``before_step`` (:meth:`UVMSEnv.task_command`)."""
        live = np.flatnonzero(~self._autoreset)
        envs = self.envs
        stale = [i for i in live.tolist() if envs[i]._needs_reset]
        if stale:
            raise gym.error.ResetNeeded(envs[stale[0]].reset_needed(f"step: environment {stale[0]}"))
        bad = ~np.isfinite(actions[live]).all(axis=1)
        if bad.any():
            raise ValueError(f"actions[{int(live[np.argmax(bad)])}]: expected finite numbers")
        first = self.envs[0].actuation
        actuated = first(actions) if first.stateless else None
        if self._all_at_once and len(live) == self.num_envs:  # every task's before_step at once
            assert actuated is not None  # (_all_at_once: a stateless actuation)
            taus = np.array(actuated, dtype=float)
            return self._hooks.before_step(self._tasks, taus)
        taus = np.zeros((self.num_envs, self.envs[0].plant.nv))
        for i in live.tolist():
            env = self.envs[i]
            taus[i] = env.task_command(actuated[i] if actuated is not None else env.actuation(actions[i]))
        return taus

    def _gather_infos(self, env_infos: list, infos: dict | None = None) -> dict:
        """The N environments' ``info`` dicts (None: no info) as one, as ``VectorEnv._add_info``
        called per environment makes it: per key an array over the environments (its dtype from
        the first environment that has the key) and the mask ``_key``. A scalar key is gathered in
        one assignment over the environments that have it, a dict (``reward_terms``, ``metrics``)
        by the same gathering of its entries; ``final_obs`` and anything else goes through
        ``_add_info``."""
        infos = {} if infos is None else infos
        present = [(i, info) for i, info in enumerate(env_infos) if info is not None]
        if not present:
            return infos
        keys = present[0][1].keys()
        columns: dict = {}
        if all(info.keys() == keys for _, info in present):  # the usual step: every info has the same keys
            for key in keys:
                columns[key] = [(i, info[key]) for i, info in present]
        else:
            for i, info in present:
                for key, value in info.items():
                    columns.setdefault(key, []).append((i, value))
        n = self.num_envs
        for key, rows in columns.items():
            value = rows[0][1]
            if key not in infos and key != "final_obs" and all(type(v) is dict for _, v in rows):
                # a dict per environment (reward_terms, metrics): gathered the same way, one level down
                sub: list = [None] * n
                for i, v in rows:
                    sub[i] = v
                mask = np.zeros(n, dtype=np.bool_)
                mask[[i for i, _ in rows]] = True
                infos[key], infos[f"_{key}"] = self._gather_infos(sub), mask
                continue
            scalar = type(value) in (int, float, bool) or isinstance(value, np.number)
            if key in infos or not (scalar or isinstance(value, str)):
                for i, v in rows:
                    infos = self._add_info(infos, {key: v}, i)
                continue
            idx = [i for i, _ in rows]
            if scalar:
                array = np.zeros(n, dtype=type(value))
                array[idx] = [v for _, v in rows]
            else:  # an object array, as _add_info makes one for a string
                array = np.full(n, fill_value=None, dtype=object)
                for i, v in rows:
                    array[i] = v
            mask = np.zeros(n, dtype=np.bool_)
            mask[idx] = True
            infos[key], infos[f"_{key}"] = array, mask
        return infos

    def render(self):
        return tuple(env.render() for env in self.envs)

    def close_extras(self, **kwargs):
        for env in self.envs:
            env.close()
