"""uvms/Push-v0: the paper's reach-and-push (uvms.scenario.ReachAndPush) as an environment."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uvms.envs.tasks import (
    Effort,
    OfState,
    StateCache,
    bounded,
    measured_batch,
    norm,
    physics_ee_state,
    row_norms,
    stacked,
    term_weights,
)
from uvms.model import DEFAULT_MODEL
from uvms.scenario import NO_REFERENCE, ReachAndPush, parse_config


@dataclass(frozen=True)
class PushWeights:
    """Reward of Push per control period: ``- distance |p_goal - p_WE| (m) - force |F_des - f_n| /
    F_des - effort mean((tau / limit)^2)``, f_n the contact force along the object's normal
    (zero before contact: the force term then costs its full weight, which pays the reach),
    each term clipped at its bound (:class:`PushBounds`). Push ends early only when the
    simulation diverges: the environment then charges the periods left, each at the worst
    period (every term at its bound) plus ``failure``."""

    distance: float = 1.0
    force: float = 1.0
    effort: float = 0.01
    failure: float = 0.0


@dataclass(frozen=True)
class PushBounds:
    """The bounds at which Push's reward terms are clipped: ``distance`` m (the vehicle adrift
    for the scenario's 150 s at zero action ends 28 m from the object with the default model),
    ``force`` (the relative force error: 20 is a force of 21 F_des), ``effort``."""

    distance: float = 50.0
    force: float = 20.0
    effort: float = 10.0


class Push(ReachAndPush, OfState):
    """The reach-and-push of ``uvms run``: every scenario key (docs/scenario.md: ``goal``,
    ``stiffness``, ``force_des``, ``duration``, ``dt``, ``mismatch``, ``current_W``...) is a task
    option; its ``dt``, ``control_rate``, ``mismatch`` and ``current_W`` become the environment's.
    The time limit is the scenario's ``duration`` plus one period: the last step applies the command
    at t = duration, the row ``uvms run`` logs last, so that the log has ``uvms run``'s rows.
    Metrics and verdict are ``uvms run``'s (info["metrics"], info["success"], info["reasons"] at
    the episode's end). The episode ends early only when it diverges.

    Observation entries beyond the measurement: ``p_WE`` and ``error_W`` (goal - p_WE), m;
    ``goal_W`` and ``normal_W`` (the object: the plane's point and normal, as drawn by the
    randomisation); ``force_des`` (N) and ``f_n`` (the force the end-effector exerts on the object
    along its normal, N: the wrist sensor's reading, positive when pushing).
    """

    # scenario keys that are also environment options: make_env gives them to the scenario, and the
    # environment takes them back from env_defaults
    scenario_keys = ("model", "duration", "dt", "control_rate", "mismatch", "current_W")

    def __init__(self, model=DEFAULT_MODEL, weights=None, bounds=None, **scenario):
        super().__init__(parse_config({**scenario, "model": str(model)}))
        self.weights = term_weights(PushWeights, weights)
        self.bounds = term_weights(PushBounds, bounds, "bounds", positive=True)
        self._terms: dict = {}
        self._terms_of: tuple | None = None  # (the batch's term arrays, this task's row)
        self.duration = self.config.duration
        self._nominal = self.config

    @property
    def reward_terms(self) -> dict:
        """The terms of the last reward (:meth:`get_reward`, or the batched form's row)."""
        if self._terms_of is not None:
            terms, j = self._terms_of
            self._terms, self._terms_of = {k: float(x[j]) for k, x in terms.items()}, None
        return self._terms

    @reward_terms.setter
    def reward_terms(self, terms: dict) -> None:
        self._terms, self._terms_of = terms, None

    def worst_period_cost(self) -> float:
        """The cost of a period at every term's bound, plus the ``failure`` weight: what each
        period left costs when the simulation diverges."""
        w, b = self.weights, self.bounds
        return abs(w.distance) * b.distance + abs(w.force) * b.force + abs(w.effort) * b.effort + w.failure

    def env_defaults(self) -> dict:
        c = self.config
        return {
            "dt": c.dt,
            "control_rate": c.control_rate,
            "duration": c.duration + 1.0 / c.control_rate,
            "mismatch": c.mismatch.model_dump(),
            "current_W": tuple(c.current_W),
            **({"action_type": "thrusters"} if c.thrusters else {}),
        }

    def initialize_episode(self, physics, rng):
        from uvms.scenario import contact_goal

        objects = physics.simulator.contact
        c = objects[0] if isinstance(objects, (tuple, list)) else objects
        cfg = self._nominal
        if tuple(c.point_W) != tuple(cfg.goal) or c.stiffness != cfg.stiffness:  # the randomisation moved it
            cfg = cfg.model_copy(update={"goal": tuple(c.point_W), "stiffness": float(c.stiffness)})
        self.config, self.contact_goal = cfg, contact_goal(cfg)
        self.goal = np.asarray(cfg.goal, dtype=float)
        self._cache = StateCache()
        self._tau = np.zeros(physics.model.nv)
        self._effort = Effort(physics.model)
        self._force_des = np.array([cfg.force_des])
        self._force_des.flags.writeable = False  # one array for every observation: nobody may change it
        super().initialize_episode(physics, rng)

    def _ee(self, physics):
        """The end-effector position and the pushing force of this state, computed once per state."""
        return self._state(physics)[:2]

    def _of_state(self, physics):
        """(p_WE, f_n, goal - p_WE, its norm, [f_n], log row) of this state (uvms.envs.tasks.OfState):
        ReachAndPush's columns with ``f_n`` positive when pushing, as the controllers log it."""
        p = physics_ee_state(physics, velocity=False)[0]
        f_n = -float(self._n_W @ physics.f_W)
        error = self.goal - p
        row = {"f_n": f_n, "force_active": float(f_n > 0.0), **NO_REFERENCE}
        return p, f_n, error, norm(error), np.array([f_n]), row

    def before_step(self, action, physics):
        self._tau = np.asarray(action, dtype=float)
        return self._tau

    def get_observation(self, physics):
        p, _, error, _, f_n = self._state(physics)[:5]
        return {
            **super().get_observation(physics),
            "p_WE": p,
            "error_W": error,
            "goal_W": self.goal,
            "normal_W": self._n_W,
            "force_des": self._force_des,
            "f_n": f_n,
        }

    @staticmethod
    def observation_bounds(env) -> dict:
        """The bounds of the entries beyond the measurement (uvms.envs.tasks.PositionBounds; the
        forces within the wrist sensor's range, ``wrench_range``: ``f_n`` is clipped to it)."""
        from uvms.envs.tasks import position_bounds, symmetric_bounds

        b = position_bounds(env)
        f = env.wrench_range
        return {
            "p_WE": symmetric_bounds(b.ee_position_m),
            "error_W": symmetric_bounds(b.error_m),
            "goal_W": symmetric_bounds(b.workspace_m),
            "normal_W": symmetric_bounds(1.0),
            "force_des": (np.zeros(1), np.array([f])),
            "f_n": symmetric_bounds(f, 1),
        }

    def pushing_force(self, physics) -> float:
        """The force the end-effector exerts on the object along the normal, N (``f_W`` is the
        object's force on the end-effector, hence the sign)."""
        return self._ee(physics)[1]

    log = OfState.log  # (ReachAndPush's comes first in the order of the bases)

    def get_reward(self, physics):
        w, b, (_, f_n, _, d) = self.weights, self.bounds, self._state(physics)[:4]
        terms = {
            "distance": -w.distance * bounded(d, b.distance),
            "force": -(
                bounded(w.force * abs(self.config.force_des - f_n) / self.config.force_des, abs(w.force) * b.force)
                if w.force >= 0
                else w.force * bounded(abs(self.config.force_des - f_n) / self.config.force_des, b.force)
            ),
            "effort": -(w.effort * bounded(self._effort(self._tau), b.effort)),
        }
        self.reward_terms = terms
        return terms["distance"] + terms["force"] + terms["effort"]

    #: :meth:`batch_observation_reward` takes the states' measurement and end-effector positions
    #: computed for all (uvms.envs.vector: ``measured``); the episode ends only when it diverges.
    batch_measured = True

    @staticmethod
    def batch_before_step(tasks, taus):
        """:meth:`before_step` of N tasks (uvms.envs.vector) on the rows of ``taus`` (N, nv,
        float64): each keeps its row; returns ``taus``."""
        for t, tau in zip(tasks, taus):
            t._tau = tau
        return taus

    @staticmethod
    def batch_constants(tasks) -> dict:
        """What :meth:`batch_observation_reward` reads of N tasks that stays over an episode (the
        goals, the objects' normals, the desired forces, the weights and bounds), as arrays: a
        vector of environments keeps them until one of its environments resets."""
        return {
            "goal": np.array([t.goal for t in tasks]),
            "normal": np.array([t._n_W for t in tasks]),
            "normals": [t._n_W for t in tasks],
            "f_n0": np.array([-float(t._n_W @ np.zeros(3)) for t in tasks]),  # f_n without contact
            "force_des": np.array([t.config.force_des for t in tasks]),
            "w": np.array([(t.weights.distance, t.weights.force, t.weights.effort) for t in tasks]),
            "b": np.array([(t.bounds.distance, t.bounds.force, t.bounds.effort) for t in tasks]),
        }

    @staticmethod
    def batch_observation_reward(tasks, physics, measured=None):
        """:meth:`get_observation` and :meth:`get_reward` of N tasks at their physics at once
        (uvms.envs.vector): the observation entries as (N, ...) arrays and the rewards (N,), bit
        for bit those of the per-task calls. The end-effector states are per task (compiled
        kinematics, cached per state for the log); the rest is arithmetic over the arrays.

        ``measured``, a dict: the caller computed the states' quantities for all: ``obs`` (the
        measurement's ``t``, ``q``, ``v``, ``wrench_E``, (N, ...) arrays), ``p_WE`` (N, 3), ``f_W``
        (N, 3, the contact forces), ``tau``
        (N, nv, the commands held), ``touching`` (the indices of the states whose contact force is
        not +0.0) and ``constants`` (:meth:`batch_constants`). The tasks' caches
        are then left alone (a task computes its state's quantities again if asked), and the
        return has two more entries: the reward terms and the log columns (:meth:`log`), each a
        dict of (N,) arrays."""
        if measured is None:
            c = Push.batch_constants(tasks)
            obs = measured_batch(physics)
            p, f_n = stacked(t._ee(ph) for t, ph in zip(tasks, physics))
            tau = np.array([t._tau for t in tasks])
        else:
            c, obs, p, tau = measured["constants"], dict(measured["obs"]), measured["p_WE"], measured["tau"]
            f_n, normals = c["f_n0"].copy(), c["normals"]
            f_W = measured["f_W"]
            for j in measured["touching"]:  # f_W not +0.0: the force as _of_state computes it
                f_n[j] = -float(normals[j] @ f_W[j])
        goal, force_des, w, b = c["goal"], c["force_des"], c["w"], c["b"]
        error = goal - p
        obs.update(p_WE=p, error_W=error, goal_W=goal, normal_W=c["normal"], force_des=force_des, f_n=f_n)
        effort = tasks[0]._effort.rows(tau)  # one model's limits for all
        t_d = -w[:, 0] * np.minimum(row_norms(error), b[:, 0])
        # the force term as get_reward computes it: (w |F_des - f_n|) / F_des, then clipped
        wf = w[:, 1] * np.abs(force_des - f_n) / force_des
        t_f = -np.where(
            w[:, 1] >= 0,
            np.minimum(wf, np.abs(w[:, 1]) * b[:, 1]),
            w[:, 1] * np.minimum(np.abs(force_des - f_n) / force_des, b[:, 1]),
        )
        t_e = -(w[:, 2] * np.minimum(effort, b[:, 2]))
        reward = t_d + t_f + t_e
        terms = {"distance": t_d, "force": t_f, "effort": t_e}
        if measured is None:
            for t, d, f, e in zip(tasks, t_d.tolist(), t_f.tolist(), t_e.tolist()):
                t.reward_terms = {"distance": d, "force": f, "effort": e}
            return obs, reward
        for j, t in enumerate(tasks):  # (each task's dict made when it is read)
            t._terms_of = (terms, j)
        nan = np.full(len(tasks), np.nan)
        log = {"f_n": f_n, "force_active": (f_n > 0.0).astype(float), **{k: nan for k in NO_REFERENCE}}
        return obs, reward, terms, log
