"""The environments' own tasks: Reach and StationKeep (uvms.episode.Task subclasses).

Every task observes the measurement a controller gets (time, navigation pose and velocities,
joint encoders and rates, wrist wrench: :class:`uvms.Measurement`) plus task quantities computed
from it with the robot's kinematics (which a controller knows: kinematic parameters are not
among the mismatched ones). Rewards are sums of weighted terms; each weight is an option
(``weights=dict(distance=2.0)``), documented in docs/environments.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import TYPE_CHECKING, TypeVar

import numpy as np

from uvms.dynamics import kernels as K
from uvms.dynamics.fastcall import Entry
from uvms.envs import kernels as EK
from uvms.episode import Task
from uvms.errors import ConfigError, plain
from uvms.validate import is_f64_vector

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

_Terms = TypeVar("_Terms", bound="DataclassInstance")


def term_weights(cls: type[_Terms], given, what: str = "weights", positive: bool = False) -> _Terms:
    """``given`` (None, a mapping of term -> number, or a ``cls``) as a ``cls``; an unknown term
    is a ConfigError naming it (``what``: the option's name; ``positive``: every number > 0)."""
    if given is None:
        return cls()
    if isinstance(given, cls):
        return given
    if not isinstance(given, dict):
        raise ConfigError(f"{what}: expected a mapping of term -> number, got {type(given).__name__}")
    names = {f.name for f in fields(cls)}
    for k, w in given.items():
        if k not in names:
            raise ConfigError(f"{what}: unknown term {k!r} (terms: {', '.join(sorted(names))})")
        if not (isinstance(w, (int, float)) and math.isfinite(w) and (w > 0 or not positive)):
            raise ConfigError(f"{what}: {k}: expected a finite number{' > 0' if positive else ''}, got {plain(w)}")
    return replace(cls(), **{k: float(w) for k, w in given.items()})


def bounded(x: float, bound: float) -> float:
    """``x`` clipped to ``bound`` from above (a term's bound: docs/environments.md, "Rewards")."""
    return x if x <= bound else bound


def failure_charge(task, physics) -> float:
    """What a failure costs: the periods left to the time limit, each at the task's worst
    period (:meth:`worst_period_cost`) plus its ``failure`` weight."""
    return task.worst_period_cost() * periods_left(task, physics)


def _positive(name: str, x) -> float:
    if isinstance(x, bool) or not (isinstance(x, (int, float)) and math.isfinite(x) and x > 0):
        raise ConfigError(f"{name}: expected a positive number, got {plain(x)}")
    return float(x)


def norm(x) -> float:
    """``np.linalg.norm`` of a float64 vector as NumPy computes it (``sqrt(x.dot(x))``), without
    its argument handling: the same number, bit for bit, at a fraction of the cost."""
    return math.sqrt(x.dot(x))


class Effort:
    """``Effort(model)(tau)``: the mean square of the command relative to the model's limits
    (actuated axes only), the limits gathered once."""

    def __init__(self, model):
        lim = np.concatenate([model.vehicle_force_limits, model.effort_limit])
        self.actuated = (lim > 0) & np.isfinite(lim)
        self.limits = lim[self.actuated]
        self._index = np.flatnonzero(self.actuated)
        self._work = np.empty(self._index.shape[0])
        self._nv = lim.shape[0]
        self._compiled = self._index.shape[0] <= EK.PAIRWISE_MAX

    def __call__(self, tau) -> float:
        """np.mean((tau[actuated] / limits) ** 2), bit for bit, in one compiled call
        (uvms.envs.kernels.effort: NumPy's order of additions) for a float64 vector of nv."""
        if self._compiled and is_f64_vector(tau, self._nv):
            return _EFFORT.call(tau, self._index, self.limits, self._work)
        e = (np.asarray(tau)[self.actuated] / self.limits) ** 2
        return float(e.sum() / e.size)

    def rows(self, taus) -> np.ndarray:
        """The effort of each row of ``taus`` (N, nv), bit for bit the calls on the rows (a sum
        along axis 1 adds in another order than NumPy's pairwise sum of one row and can differ in
        the last bit; the compiled rows add each in the order of one)."""
        taus = np.ascontiguousarray(taus, dtype=float)
        if taus.ndim != 2 or taus.shape[1] != self._nv:
            raise ValueError(f"taus: expected an array of shape (N, {self._nv}), got {taus.shape}")
        if not self._compiled:
            return np.array([self(r) for r in taus])
        return _EFFORT_ROWS.call(taus, self._index, self.limits, self._work, np.empty(taus.shape[0]))


def row_norms(x) -> np.ndarray:
    """The :func:`norm` of each row of ``x`` (N, 3) at once, bit for bit (``x.dot(x)`` of three
    numbers adds their squares in order, as this sum along the rows does); also
    ``np.linalg.norm(x, axis=1)``'s numbers (the same sum of the same squares) without its
    argument handling."""
    return np.sqrt(np.add.reduce(x * x, axis=1))


def stacked(rows) -> tuple[np.ndarray, ...]:
    """Equal-length tuples (one per environment) as one array per position, stacked over them."""
    return tuple(np.array(c) for c in zip(*rows))


def measured_batch(physics) -> dict:
    """``Task.get_observation``'s default entries (the measurement's ``t``, ``q``, ``v``,
    ``wrench_E``) of a sequence of physics, each stacked over them: (N, ...) arrays."""
    meas = [ph.measurement() for ph in physics]
    return {
        "t": np.array([m.t for m in meas]),
        "q": np.array([m.q for m in meas]),
        "v": np.array([m.v for m in meas]),
        "wrench_E": np.array([m.wrench_E for m in meas]),
    }


def tilt_deg(quat) -> float:
    """The vehicle's tilt from upright, deg (uvms.rotations.tilt from the quaternion's R[2, 2]:
    1 - 2 (x^2 + y^2), without building a rotation)."""
    x, y = quat[:2].tolist()
    n2 = float(quat.dot(quat))
    return math.degrees(math.acos(max(-1.0, min(1.0, 1.0 - 2.0 * (x * x + y * y) / n2))))


class StateCache:
    """Quantities of one physics state computed once: ``get(physics, fn)`` calls ``fn(physics)``
    again only when the state changed (``Physics.state_id``: new at every reset and step)."""

    def __init__(self):
        self.key, self.value = None, None

    def get(self, physics, fn):
        if physics.state_id != self.key:
            self.key, self.value = physics.state_id, fn(physics)
        return self.value


_EFFORT = Entry(EK.effort)
_SWEEP_AT = Entry(EK.sweep_at)
_EFFORT_ROWS = Entry(EK.effort_rows)
_EE_STATE = Entry(K.ee_state, by_model=True)
_EE_MOTION = Entry(EK.ee_motion, by_model=True)


def physics_ee_state(physics, velocity: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """The end-effector position and velocity, world NED, at the physics' state, by the compiled
    kernels on its workspace, whose kinematics the state's measurement computed
    (``Physics.ensure_kinematics``: computed again only when they are of another
    configuration): the same numbers without computing the kinematics twice.
    ``velocity=False``: the position only (None for the velocity; the position needs no body
    velocities, so they are not computed). The physics' ``q`` and ``v`` go to the compiled entries
    as they are: :class:`uvms.episode.Physics` makes them float64 C-contiguous vectors at its reset
    and its steps change them in place."""
    v = physics.v
    physics.ensure_kinematics()
    data = physics.data
    p, u = np.zeros(3), np.zeros(3)
    if velocity:
        _EE_MOTION.call(data.P, data.W, v, p, u)  # velocities then ee_state, in one call
        return p, u
    _EE_STATE.call(data.P, data.W, v, p, u)
    return p, None


@dataclass(frozen=True)
class PositionBounds:
    """What bounds an environment's positions and speeds: ``t_max`` (its time limit, s),
    ``position_m`` (the vehicle's position per axis: it starts within the workspace and moves
    no faster than sqrt(3) times the speed limit), ``ee_position_m`` (the end-effector's, the
    arm's reach further), ``error_m`` (a goal within the workspace minus the end-effector),
    ``ee_speed`` (the end-effector's speed at the speed limit of every velocity), ``workspace_m``."""

    t_max: float
    position_m: float
    ee_position_m: float
    error_m: float
    ee_speed: float
    workspace_m: float
    max_speed: float


def position_bounds(env) -> PositionBounds:
    """The :class:`PositionBounds` of ``env`` (a uvms.envs.UVMSEnv)."""
    from uvms.envs.env import WORKSPACE_M

    m, ms = env.plant, float(env.simulator.max_speed)
    t_max = env.max_steps / env.control_rate
    reach = float(np.linalg.norm(m.arm_base_B)) + m.arm_length
    p = WORKSPACE_M + math.sqrt(3.0) * ms * t_max
    ee_speed = math.sqrt(3.0) * ms * (1.0 + reach) + ms * m.nj * m.arm_length
    return PositionBounds(
        t_max=t_max,
        position_m=p,
        ee_position_m=p + reach,
        error_m=WORKSPACE_M + p + reach,
        ee_speed=ee_speed,
        workspace_m=WORKSPACE_M,
        max_speed=ms,
    )


def symmetric_bounds(x: float, n: int = 3) -> tuple[np.ndarray, np.ndarray]:
    return -x * np.ones(n), x * np.ones(n)


def periods_left(task, physics) -> float:
    """Control periods from now to the time limit: the environment's (``time_limit_s``, which it
    sets: its ``duration`` option may override the task's), else the task's ``duration``."""
    limit = getattr(task, "time_limit_s", None)
    return max(0.0, (task.duration if limit is None else limit) - physics.t) * physics.simulator.control_rate


def start_state(model, posture=None) -> np.ndarray:
    """The vehicle level with the arm base at the world origin (as uvms run), the arm at
    ``posture`` (default: the middle of every joint's range, 0 for a continuous joint)."""
    q = model.neutral()
    q[:3] = -model.arm_base_B
    if posture is None:
        lo, hi = model.lower, model.upper
        posture = np.where(np.isfinite(lo) & np.isfinite(hi), 0.5 * (lo + hi), 0.0)
    posture = np.asarray(posture, dtype=float)
    if posture.shape != (model.nj,):
        raise ConfigError(f"start_posture: expected {model.nj} joint angles for model {model.name}, got {posture.size}")
    q[7:] = posture
    return q


@dataclass(frozen=True)
class ReachWeights:
    """Reward of Reach per control period: ``- distance |p_goal - p_WE| (m) - speed |v_WE| (m/s)
    - effort mean((tau / limit)^2) + success`` (once, when the hold is complete), each term
    clipped at its bound (:class:`ReachBounds`), and at a failure the periods left to the time
    limit, each charged at the worst period (every term at its bound) plus ``failure`` (so that
    failing early never pays)."""

    distance: float = 1.0
    speed: float = 0.1
    effort: float = 0.01
    success: float = 10.0
    failure: float = 2.0


@dataclass(frozen=True)
class ReachBounds:
    """The bounds at which Reach's reward terms are clipped: ``distance`` m, ``speed`` m/s,
    ``effort`` (the mean square of the command over its limits: 1 at the limits of a
    ``"generalized"`` action; thrusters' ``B u`` can exceed the vehicle's limits)."""

    distance: float = 10.0
    speed: float = 10.0
    effort: float = 10.0


class OfState(Task):
    """A task whose quantities of a state are computed once per state: ``_of_state(physics)``,
    a tuple whose last entry is the state's log row, kept in ``self._cache`` (a
    :class:`StateCache`, keyed on ``Physics.state_id``) for the observation, reward, termination
    and log to read (the row is the same dict at every read of the state: read it, do not change
    it)."""

    log_of_state = True  # its log is of the state alone (uvms.Task.log_of_state)

    def _state(self, physics):
        """This state's tuple of ``_of_state``, computed once."""
        return self._cache.get(physics, self._of_state)

    def log(self, physics):
        return self._state(physics)[-1]


class _EndsOncePerState(OfState):
    """An :class:`OfState` task whose termination, ``(ended, reasons)``, is judged with the
    state's quantities, the entry before the log row (the reward asks for it again in the same
    state). A diverged physics ends it as the base Task says."""

    def get_termination(self, physics):
        if physics.error is not None:
            return super().get_termination(physics)
        return self._state(physics)[-2]


class Reach(_EndsOncePerState):
    """The end-effector to a point, then hold still there, no contact.

    ``goal_W`` (m, NED) or, by default, ``offset`` from the end-effector's start in units of the
    arm's length (forward and down: the point moves with the robot's size); ``goal_noise_m``
    draws the goal uniformly within that half-width per axis at every reset. Success: within
    ``radius`` (m) moving slower than ``speed_tolerance`` (m/s) for ``hold_s`` seconds; failure:
    the vehicle tilts beyond ``max_tilt_deg``.

    Observation entries beyond the measurement: ``p_WE`` (end-effector position, m), ``error_W``
    (goal - p_WE, m), ``v_WE`` (end-effector velocity, m/s), world NED.
    """

    def __init__(
        self,
        goal_W=None,
        *,
        offset=(0.3, 0.0, 0.15),
        goal_noise_m: float = 0.0,
        radius: float = 0.05,
        speed_tolerance: float = 0.05,
        hold_s: float = 2.0,
        max_tilt_deg: float = 30.0,
        duration: float = 20.0,
        start_posture=None,
        weights=None,
        bounds=None,
    ):
        super().__init__()
        self.goal_W = None if goal_W is None else np.asarray(goal_W, dtype=float)
        if self.goal_W is not None and (self.goal_W.shape != (3,) or not np.all(np.isfinite(self.goal_W))):
            raise ConfigError(f"goal_W: expected 3 finite numbers (m, NED), got {plain(goal_W)}")
        self.offset = np.asarray(offset, dtype=float)
        if self.offset.shape != (3,) or not np.all(np.isfinite(self.offset)):
            raise ConfigError(f"offset: expected 3 finite numbers (arm lengths), got {plain(offset)}")
        if isinstance(goal_noise_m, bool) or not (
            isinstance(goal_noise_m, (int, float)) and math.isfinite(goal_noise_m) and goal_noise_m >= 0
        ):
            raise ConfigError(f"goal_noise_m: expected a half-width >= 0 in m, got {plain(goal_noise_m)}")
        self.goal_noise_m = float(goal_noise_m)
        self.radius = _positive("radius", radius)
        self.speed_tolerance = _positive("speed_tolerance", speed_tolerance)
        self.hold_s = _positive("hold_s", hold_s)
        self.max_tilt_deg = _positive("max_tilt_deg", max_tilt_deg)
        self.duration = _positive("duration", duration)
        self.start_posture = start_posture
        self.weights = term_weights(ReachWeights, weights)
        self.bounds = term_weights(ReachBounds, bounds, "bounds", positive=True)
        self.reward_terms: dict[str, float] = {}

    def worst_period_cost(self) -> float:
        """The cost of a period at every term's bound, plus the ``failure`` weight: what each
        period left costs at a failure (a live period costs no more than the bound part)."""
        w, b = self.weights, self.bounds
        return abs(w.distance) * b.distance + abs(w.speed) * b.speed + abs(w.effort) * b.effort + w.failure

    def set_goal(self, goal_W, physics) -> None:
        """A new goal for the episode just reset (``reset(options={"goal_W": ...})``)."""
        self.goal = np.ascontiguousarray(goal_W, dtype=float)
        self._held, self.success = 0, False
        self._cache = StateCache()

    def initialize_episode(self, physics, rng):
        model = physics.model
        self._cache = StateCache()
        self.goal, self._held, self.success = None, 0, False
        q0 = start_state(model, self.start_posture)
        physics.reset(q0, np.zeros(model.nv))
        p0 = self._ee(physics)[0]
        goal = self.goal_W if self.goal_W is not None else p0 + self.offset * model.arm_length
        if self.goal_noise_m > 0:
            goal = goal + rng.uniform(-self.goal_noise_m, self.goal_noise_m, 3)
        self.goal = np.ascontiguousarray(goal, dtype=float)  # (the compiled reach_state reads it)
        self._cache = StateCache()  # the hold counts from the start with the goal known
        self._tau = np.zeros(model.nv)
        self._effort = Effort(model)

    def _ee(self, physics):
        """End-effector position and velocity, world NED, of this state."""
        return self._state(physics)[:2]

    def _of_state(self, physics):
        """(p_WE, v_WE, goal - p_WE, its norm, the norm of v_WE, tilt (deg), termination, log row)
        of this state (uvms.envs.kernels.reach_state), and the hold."""
        p, v = physics_ee_state(physics)
        if self.goal is None:  # initialize_episode: the goal from the start
            return p, v, None, math.nan, math.nan, math.nan, (False, []), {}
        error = np.empty(3)
        d, s, tilt = _REACH_STATE.call(physics.q, p, v, self.goal, error)
        # the hold: once per new state (this is cached per state), so before any reward or termination
        inside = d <= self.radius and s <= self.speed_tolerance
        self._held = self._held + 1 if inside else 0
        self.success = self._held / physics.simulator.control_rate >= self.hold_s - 1e-9
        if self.success:
            ended = True, []
        elif tilt > self.max_tilt_deg:
            ended = True, [f"attitude beyond {self.max_tilt_deg:g} deg (the vehicle tilted {tilt:.0f} deg)"]
        else:
            ended = False, []
        return p, v, error, d, s, tilt, ended, {"distance_m": d, "ee_speed": s}

    def before_step(self, action, physics):
        self._tau = np.asarray(action, dtype=float)
        return self._tau

    def get_observation(self, physics):
        p, v, error = self._state(physics)[:3]
        return {**super().get_observation(physics), "p_WE": p, "error_W": error, "v_WE": v}

    @staticmethod
    def observation_bounds(env) -> dict:
        """The bounds of the entries beyond the measurement (:class:`PositionBounds`)."""
        b = position_bounds(env)
        return {
            "p_WE": symmetric_bounds(b.ee_position_m),
            "error_W": symmetric_bounds(b.error_m),
            "v_WE": symmetric_bounds(b.ee_speed),
        }

    def get_reward(self, physics):
        d, s = self._state(physics)[3:5]
        w, b = self.weights, self.bounds
        terms = {
            "distance": -w.distance * bounded(d, b.distance),
            "speed": -(w.speed * bounded(s, b.speed)),
            "effort": -(w.effort * bounded(self._effort(self._tau), b.effort)),
            "success": 0.0,
            "failure": 0.0,
        }
        r = terms["distance"] + terms["speed"] + terms["effort"]
        if self.success:
            terms["success"] = w.success
            r = r + w.success
        elif self.get_termination(physics)[0]:
            terms["failure"] = -failure_charge(self, physics)
            r = r + terms["failure"]
        self.reward_terms = terms
        return r

    @staticmethod
    def batch_observation_reward(tasks, physics):
        """:meth:`get_observation` and :meth:`get_reward` of N tasks at once (uvms.envs.vector),
        bit for bit the per-task calls: the end-effector states (and with them the hold) per
        task, the terms over the arrays, the success bonus and the failure's cost per task."""
        obs = measured_batch(physics)
        p, v, error = stacked(t._state(ph)[:3] for t, ph in zip(tasks, physics))
        obs.update(p_WE=p, error_W=error, v_WE=v)
        w = np.array([(t.weights.distance, t.weights.speed, t.weights.effort) for t in tasks])
        b = np.array([(t.bounds.distance, t.bounds.speed, t.bounds.effort) for t in tasks])
        effort = tasks[0]._effort.rows(np.array([t._tau for t in tasks]))  # one model's limits for all
        t_d = -w[:, 0] * np.minimum(row_norms(error), b[:, 0])
        t_s = -(w[:, 1] * np.minimum(row_norms(v), b[:, 1]))
        t_e = -(w[:, 2] * np.minimum(effort, b[:, 2]))
        reward = t_d + t_s + t_e
        for j, (t, ph) in enumerate(zip(tasks, physics)):
            terms = {
                "distance": float(t_d[j]),
                "speed": float(t_s[j]),
                "effort": float(t_e[j]),
                "success": 0.0,
                "failure": 0.0,
            }
            if t.success:
                terms["success"] = t.weights.success
                reward[j] += t.weights.success
            elif t.get_termination(ph)[0]:
                terms["failure"] = -failure_charge(t, ph)
                reward[j] += terms["failure"]
            t.reward_terms = terms
        return obs, reward

    def metrics(self, result):
        if result.result is None:
            return {}
        d = row_norms(np.asarray(result.result.p_WE) - self.goal)  # (np.linalg.norm(axis=1)'s numbers)
        return {"final_distance_m": float(d[-1]), "min_distance_m": float(d.min())}

    def verdict(self, result):
        if self.success:
            return True, []
        return False, list(result.termination) or [f"did not hold within {self.radius:g} m for {self.hold_s:g} s"]


@dataclass(frozen=True)
class StationKeepWeights:
    """Reward of StationKeep per control period: ``- position |e_p| (m) - attitude |e_R| (rad)
    - velocity |v_B, omega_B| - effort mean((tau / limit)^2)``, the velocity and effort terms
    clipped at their bounds (:class:`StationKeepBounds`; a live period's position error is
    within ``max_position_error_m`` and its attitude error within pi), and at a failure the
    periods left to the time limit, each charged at the worst period plus ``failure`` (ending
    an episode early never pays)."""

    position: float = 1.0
    attitude: float = 1.0
    velocity: float = 0.1
    effort: float = 0.01
    failure: float = 2.0


@dataclass(frozen=True)
class StationKeepBounds:
    """The bounds at which StationKeep's velocity (|v_B, omega_B|, m/s and rad/s together) and
    effort terms are clipped."""

    velocity: float = 10.0
    effort: float = 10.0


class JointReference:
    """A joint trajectory: ``ref(t) -> (q_ref, qdot_ref)`` (nj each) from ``fn(t)``, which
    returns them for an array of times; ``at(t)``, optional, returns them for one time (1-D
    arrays, the numbers of ``fn`` at that time bit for bit, without its array of times)."""

    def __init__(self, fn, nj: int, source: str, at=None):
        self.fn, self.nj, self.source = fn, nj, source
        self._at = at
        self._bounds: tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]] | None = None
        self._t: float | None = None  # the last time asked for, and its reference
        self._value: tuple[np.ndarray, np.ndarray] | None = None

    def __call__(self, t: float):
        """The reference at ``t``; the last time's is kept (a period asks for it up to four times:
        command, observation, log), as read-only float64 C-contiguous vectors of nj (what the
        compiled calls take: a ValueError naming the one of another length) so that no caller can
        change it."""
        if t != self._t:
            if self._at is not None:
                q, qd = self._at(t)
            else:
                q, qd = self.fn(np.array([t]))
                q, qd = _vector("q_ref", q[0], self.nj), _vector("qdot_ref", qd[0], self.nj)
            q.setflags(write=False)  # (flags.writeable = False, without the flags object)
            qd.setflags(write=False)
            self._t, self._value = t, (q, qd)
        return self._value

    def bounds(self, t_max: float) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
        """Bounds of ``(q_ref, qdot_ref)`` over [0, t_max]: the analytic ones of a sweep, else the
        extremes of the reference at 100 Hz widened by 1 (rad, rad/s): a smooth reference moves
        far less than that between two samples."""
        if self._bounds is not None:
            return self._bounds
        t = np.linspace(0.0, t_max, max(2, int(math.ceil(t_max * 100.0)) + 1))
        q, qd = self.fn(t)
        return (q.min(axis=0) - 1.0, q.max(axis=0) + 1.0), (qd.min(axis=0) - 1.0, qd.max(axis=0) + 1.0)

    @classmethod
    def recording(cls, prefix, model) -> JointReference:
        """The joint angles of a pool recording (uvms.recordings.hinsdale), as the replays fit
        them (uvms.experiments.replay.fit_joints: a smoothing spline within 0.25 deg RMS, held at
        its ends), from the start of its commanded trajectory (its metadata's start_time, else its
        first sample)."""
        from uvms.recordings import hinsdale
        from uvms.recordings.joints import fit_joints

        run = hinsdale.read_run(prefix)
        fit = fit_joints(run, model.joint_names)
        t0 = run.start_time if run.start_time is not None else fit.t0

        def fn(t):
            q, qd, _ = fit(t + t0)
            return q, qd

        return cls(fn, model.nj, f"recording {run.name}")

    @classmethod
    def sweep(cls, model, period_s: float = 10.0) -> JointReference:
        """A generic smooth sweep: every joint swings sinusoidally about the middle of its range by a
        quarter of the range (at most 0.6 rad; 0.5 rad for a continuous joint), one period
        ``period_s``, the joints a quarter period apart so that the arm's reaction moves every
        vehicle axis."""
        lo, hi = model.lower, model.upper
        finite = np.isfinite(lo) & np.isfinite(hi)
        mid = model.joint_middle()  # 0 for a continuous joint (no inf - inf warning)
        amp = np.where(finite, np.minimum(0.25 * (hi - lo), 0.6), 0.5)
        phase = 0.5 * np.pi * np.arange(model.nj)
        w = 2.0 * np.pi / period_s

        def fn(t):
            arg = w * t[:, None] + phase[None, :]
            return mid + amp * (np.sin(arg) - np.sin(phase)), amp * w * np.cos(arg)

        sin_phase, amp_w = np.sin(phase), amp * w
        phase, amp, mid = (np.ascontiguousarray(x, dtype=float) for x in (phase, amp, mid))
        nj = model.nj
        sweep = EK.Sweep(w, phase, sin_phase, amp, mid, amp_w)

        def at(t):  # fn's operations at one time, in one compiled call (uvms.envs.kernels.sweep_at)
            q, qd = np.empty(nj), np.empty(nj)
            _SWEEP_AT.call(float(t), sweep, q, qd)
            return q, qd

        ref = cls(fn, model.nj, f"sweep {period_s:g} s", at)
        # |sin(.) - sin(phase)| <= 2 and |cos| <= 1, widened by a rounding's worth
        ref._bounds = ((mid - 2.0 * amp - 1e-9, mid + 2.0 * amp + 1e-9), (-amp_w - 1e-9, amp_w + 1e-9))
        return ref


_POSE_ERRORS = Entry(EK.pose_errors)
_JOINT_SERVO = Entry(EK.joint_servo)
_STATION_STATE = Entry(EK.station_state)
_REACH_STATE = Entry(EK.reach_state)


def _vector(name: str, x, n: int) -> np.ndarray:
    """``x`` as the compiled calls take it, a float64 C-contiguous vector of length ``n`` (itself
    when it is one: no copy), else a ValueError naming it. (A read-only array is taken as it is:
    numba's array is the same structure either way.)"""
    if is_f64_vector(x, n):
        return x
    a = np.ascontiguousarray(x, dtype=float)
    if a.shape != (n,):
        raise ValueError(f"{name}: expected a vector of length {n}, got shape {a.shape}")
    return a


def pose_errors(q, p0, quat0) -> tuple[np.ndarray, np.ndarray]:
    """StationKeep's errors at ``q`` from the pose (``p0``, attitude quaternion ``quat0``, x, y, z,
    w as uvms'): the position error ``R_WB^T (p0 - p_WB)`` (body frame, m) and the rotation vector
    of ``R_WB^-1 R_0`` (rad): ``scipy.spatial.transform.Rotation``'s numbers, bit for bit, by one
    compiled call (uvms.envs.kernels.pose_errors; :func:`pose_errors_scipy` is the same through
    Rotation, ~15 us a state more). A quaternion of zero or NaN norm is a ValueError, as Rotation's."""
    q = _vector("q", q, len(q))
    if q.shape[0] < 7:
        raise ValueError(f"q: expected a configuration (p_WB, quaternion, joints), got {q.shape[0]} numbers")
    e_p, e_R = np.empty(3), np.empty(3)
    if _POSE_ERRORS.call(q, _vector("p0", p0, 3), _vector("quat0", quat0, 4), e_p, e_R) != 0:
        raise ValueError("pose_errors: q[3:7], quat0: a quaternion of zero or NaN norm")
    return e_p, e_R


def pose_errors_scipy(q, p0, quat0) -> tuple[np.ndarray, np.ndarray]:
    """:func:`pose_errors` through ``scipy.spatial.transform.Rotation`` (the independent check)."""
    from scipy.spatial.transform import Rotation

    R_WB = Rotation.from_quat(q[3:7])
    return R_WB.apply(p0 - q[:3], inverse=True), (R_WB.inv() * Rotation.from_quat(quat0)).as_rotvec()


class StationKeep(_EndsOncePerState):
    """Hold the vehicle's start pose while the arm follows a joint trajectory.

    The trajectory: ``recording`` (a pool recording's prefix, e.g.
    ``DATA/traj005-1``, DATA a copy of the Hinsdale trials' folder, docs/sources.md; for a model whose joints it drives) or a
    generic sweep (:meth:`JointReference.sweep`). The arm is driven by its own joint servo (as
    the Reach Alpha's firmware does), a rate command through the joint's friction with an
    integral for the arm's weight: ``tau_j = b_j (qdot_ref + e / T_s + integral(e) / (T_s T_i))``,
    ``e = q_ref - q``, ``b_j`` the model file's joint friction, ``T_s = servo_time_constant``,
    ``T_i = servo_integral_time``, clipped to the effort limits (the joints are
    friction-dominated: a rate command through friction is stable at 10 Hz where a stiff PD on
    the light wrist is not; T_s = 0.2 s is two control periods, the stiffest that stays well
    damped); the action's joint torques add to it. Failure: the vehicle more than
    ``max_position_error_m`` from its pose, or tilted beyond ``max_tilt_deg``. The episode has no
    success before its time limit: holding to the end is the task.

    Observation entries beyond the measurement: ``position_error_B`` (the start position minus
    the position, body frame, m), ``attitude_error_B`` (rotation vector from the attitude to the
    start attitude, body frame, rad), ``q_ref`` and ``qdot_ref`` (the arm's reference).
    """

    def __init__(
        self,
        recording=None,
        duration: float = 30.0,
        servo_time_constant: float = 0.2,
        servo_integral_time: float = 1.0,
        max_position_error_m: float = 1.0,
        max_tilt_deg: float = 30.0,
        weights=None,
        bounds=None,
    ):
        super().__init__()
        self.recording = recording
        self.duration = _positive("duration", duration)
        self.servo_time_constant = _positive("servo_time_constant", servo_time_constant)
        self.servo_integral_time = _positive("servo_integral_time", servo_integral_time)
        self.max_position_error_m = _positive("max_position_error_m", max_position_error_m)
        self.max_tilt_deg = _positive("max_tilt_deg", max_tilt_deg)
        self.weights = term_weights(StationKeepWeights, weights)
        self.bounds = term_weights(StationKeepBounds, bounds, "bounds", positive=True)
        self.reward_terms: dict[str, float] = {}
        self._ref_for = None

    def worst_period_cost(self) -> float:
        """The cost of a live period with every term at its bound (the position error at
        ``max_position_error_m``, the attitude error at pi), plus the ``failure`` weight."""
        w, b = self.weights, self.bounds
        return (
            abs(w.position) * self.max_position_error_m
            + abs(w.attitude) * math.pi
            + abs(w.velocity) * b.velocity
            + abs(w.effort) * b.effort
            + w.failure
        )

    def _reference(self, model) -> JointReference:
        if self._ref_for != model.joint_names:
            self.reference = (
                JointReference.recording(self.recording, model)
                if self.recording is not None
                else JointReference.sweep(model)
            )
            self._ref_for = model.joint_names
        return self.reference

    def initialize_episode(self, physics, rng):
        model = physics.model
        ref = self._reference(model)
        q0 = start_state(model, ref(0.0)[0])
        physics.reset(q0, np.zeros(model.nv))
        self.p0 = q0[:3].copy()
        self._quat0 = q0[3:7].copy()
        self._b = np.ascontiguousarray(model.joint_friction, dtype=float)
        self._low = np.ascontiguousarray(-model.effort_limit, dtype=float)
        self._high = np.ascontiguousarray(model.effort_limit, dtype=float)
        self._integral = np.zeros(model.nj)
        self._period = 1.0 / physics.simulator.control_rate
        self._cache = StateCache()
        self._tau = np.zeros(model.nv)
        self._effort = Effort(model)

    def before_step(self, action, physics):
        """The action plus the joint servo, ``tau_j = clip(a_j + b_j (qdot_ref + e / T_s +
        integral(e) / (T_s T_i)))``, in one compiled call (uvms.envs.kernels.joint_servo: NumPy's
        operations on the arrays, element by element). (The physics' ``q`` and the reference go
        as they are: both are float64 C-contiguous vectors, see :func:`physics_ee_state` and
        :class:`JointReference`.)"""
        q_ref, qd_ref = self.reference(physics.t)
        nj = self._integral.shape[0]
        if not is_f64_vector(action, nj + 6):
            action = _vector("action", action, nj + 6)
        Ts = self.servo_time_constant
        self._tau = _JOINT_SERVO.call(
            action,
            physics.q,
            q_ref,
            qd_ref,
            self._integral,
            EK.JointServo(self._b, self._low, self._high, self._period, Ts, Ts * self.servo_integral_time),
            np.empty(nj + 6),
        )
        return self._tau

    def _of_state(self, physics):
        """(e_p, e_R, |e_p|, |e_R|, |v[:6]|, tilt (deg), max |q_ref - q_arm|, (q_ref, qdot_ref),
        termination, log row) of this state (uvms.envs.kernels.station_state: one compiled call)."""
        e_p, e_R = np.empty(3), np.empty(3)
        ref = self.reference(physics.t)
        n_p, n_R, n_v, tilt, arm, rc = _STATION_STATE.call(physics.q, physics.v, self.p0, self._quat0, ref[0], e_p, e_R)
        if rc != 0:
            raise ValueError("pose_errors: q[3:7], quat0: a quaternion of zero or NaN norm")
        reasons = []
        if n_p > self.max_position_error_m:
            reasons.append(f"drifted {n_p:.2f} m from the pose (> {self.max_position_error_m:g} m)")
        if tilt > self.max_tilt_deg:
            reasons.append(f"attitude beyond {self.max_tilt_deg:g} deg (the vehicle tilted {tilt:.0f} deg)")
        return (
            e_p,
            e_R,
            n_p,
            n_R,
            n_v,
            tilt,
            arm,
            ref,
            (bool(reasons), reasons),
            {"position_error_m": n_p, "attitude_error_rad": n_R, "arm_error_rad": arm},
        )

    def get_observation(self, physics):
        s = self._state(physics)
        e_p, e_R, (q_ref, qd_ref) = s[0], s[1], s[7]
        return {
            **super().get_observation(physics),
            "position_error_B": e_p,
            "attitude_error_B": e_R,
            "q_ref": q_ref,
            "qdot_ref": qd_ref,
        }

    def observation_bounds(self, env) -> dict:
        """The bounds of the entries beyond the measurement: the position error within the
        workspace's diagonal and the distance covered at the speed limit, the attitude error's
        rotation vector within pi, the reference within its own range (:meth:`JointReference.bounds`)."""
        b = position_bounds(env)
        ref = self._reference(env.plant)
        (q_lo, q_hi), (qd_lo, qd_hi) = ref.bounds(b.t_max)
        e = 2.0 * math.sqrt(3.0) * b.workspace_m + 3.0 * b.max_speed * b.t_max
        return {
            "position_error_B": symmetric_bounds(e),
            "attitude_error_B": symmetric_bounds(math.pi),
            "q_ref": (q_lo, q_hi),
            "qdot_ref": (qd_lo, qd_hi),
        }

    def get_reward(self, physics):
        n_p, n_R, n_v = self._state(physics)[2:5]
        w, b = self.weights, self.bounds
        terms = {
            "position": -w.position * n_p,
            "attitude": -(w.attitude * n_R),
            "velocity": -(w.velocity * bounded(n_v, b.velocity)),
            "effort": -(w.effort * bounded(self._effort(self._tau), b.effort)),
            "failure": 0.0,
        }
        r = terms["position"] + terms["attitude"] + terms["velocity"] + terms["effort"]
        if self.get_termination(physics)[0]:
            terms["failure"] = -failure_charge(self, physics)
            r = r + terms["failure"]
        self.reward_terms = terms
        return r

    def metrics(self, result):
        if result.result is None:
            return {}
        e = row_norms(np.asarray(result.result.q)[:, :3] - self.p0)  # (np.linalg.norm(axis=1)'s numbers)
        # np.sqrt(np.mean(e ** 2)): its sum then the division by the count, without np.mean's wrapping
        return {"position_rms_m": float(np.sqrt(np.add.reduce(e**2) / e.shape[0])), "position_max_m": float(e.max())}

    def verdict(self, result):
        return not result.termination, list(result.termination)
