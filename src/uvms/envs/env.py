"""A uvms Task as a Gymnasium environment (docs/environments.md).

:class:`UVMSEnv` composes the plant (a :class:`uvms.Simulator` in a :class:`uvms.episode.Physics`),
one :class:`uvms.episode.Task` and an action space (:mod:`uvms.envs.actions`). One ``step`` is one
control period (0.1 s at the default 10 Hz) of ``substeps`` RK4 steps with the command held.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from uvms.extras import require

with require("gym", "uvms.envs"):
    import gymnasium as gym

from uvms.envs.actions import actuation
from uvms.episode import Physics, Task
from uvms.errors import ConfigError, plain
from uvms.model import DEFAULT_MODEL

MISMATCH_KEYS = ("mass_scale", "added_mass_scale", "damping_scale", "lift_scale", "volume_scale")

#: The keys of ``reset(options=...)`` (docs/environments.md, "Reset options").
RESET_OPTIONS = ("goal_W", "object", "q", "v", "randomize")

#: Start positions and goals lie within this half-width of the world origin, per axis, m (checked
#: at every reset): with the speed limit, it bounds every position the observation holds.
WORKSPACE_M = 100.0


def _flag(name: str, x) -> bool:
    """A boolean option: ``True`` or ``False`` only (a string such as ``"no"`` is not false)."""
    if not isinstance(x, (bool, np.bool_)):
        raise ConfigError(f"{name}: expected True or False, got {type(x).__name__} {x!r}")
    return bool(x)


def _number(name: str, x, what: str = "a positive number", positive: bool = True) -> float:
    """A finite number (positive with ``positive``); True/False and strings are refused."""
    if (
        isinstance(x, (bool, np.bool_))
        or not isinstance(x, (int, float, np.integer, np.floating))
        or not math.isfinite(x)
        or (positive and not x > 0)
    ):
        raise ConfigError(f"{name}: expected {what}, got {x!r}")
    return float(x)


def _pair(name: str, v, positive: bool = True) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in v)
    except (TypeError, ValueError):
        raise ConfigError(f"randomize: {name}: expected a range [low, high], got {plain(v)}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi and (lo > 0 or not positive)):
        raise ConfigError(f"randomize: {name}: expected finite low <= high{' > 0' if positive else ''}, got {plain(v)}")
    return lo, hi


def _vec3(name: str, v) -> tuple[float, float, float]:
    a = np.asarray(v, dtype=float).ravel() if np.ndim(v) else np.full(3, float(v))
    if a.shape != (3,) or not np.all(np.isfinite(a)) or np.any(a < 0):
        raise ConfigError(f"randomize: {name}: expected a half-width >= 0 or three of them, got {plain(v)}")
    return float(a[0]), float(a[1]), float(a[2])


@dataclass(frozen=True)
class Randomization:
    """Domain randomisation, drawn at every reset from the environment's seeded generator
    (``env.np_random``), in this order:

    * ``mismatch``: scale factors of the PLANT against the model file, each uniform in its range
      (keys of :meth:`uvms.Model.perturbed`: ``mass_scale``, ``added_mass_scale``, ``damping_scale``,
      ``lift_scale``, ``volume_scale``); the policies' estimated model (``env.estimate``) does not
      follow the draw;
    * ``current_W``: a water current uniform in +-half-width per NED axis, m/s;
    * ``object_offset_m``: the contact objects moved uniformly within +-half-width per axis, m;
    * ``stiffness``: the objects' stiffness log-uniform in [low, high], N/m;
    * then the task's own draws (``Task.initialize_episode``), then
    * ``joint_noise_rad`` / ``position_noise_m``: the initial joint angles and vehicle position,
      uniform within +-half-width.
    """

    mismatch: dict = field(default_factory=dict)
    current_W: tuple[float, float, float] = (0.0, 0.0, 0.0)
    object_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    stiffness: tuple[float, float] | None = None
    joint_noise_rad: float = 0.0
    position_noise_m: float = 0.0

    @classmethod
    def of(cls, spec) -> Randomization:
        """``spec`` as a ``Randomization``: None (no randomisation), a ``Randomization``, or a
        mapping of its fields; anything else is a ``ConfigError`` naming ``randomize``."""
        if spec is None:
            return cls()
        if isinstance(spec, cls):
            return spec
        if not isinstance(spec, dict):
            raise ConfigError(f"randomize: expected a mapping, got {type(spec).__name__}")
        known = {f for f in cls.__dataclass_fields__}
        for k in spec:
            if k not in known:
                raise ConfigError(f"randomize: unknown key {k!r} (keys: {', '.join(sorted(known))})")
        mm = spec.get("mismatch", {}) or {}
        if not isinstance(mm, dict):
            raise ConfigError("randomize: mismatch: expected a mapping of scale -> [low, high]")
        for k in mm:
            if k not in MISMATCH_KEYS:
                raise ConfigError(f"randomize: mismatch: unknown scale {k!r} (scales: {', '.join(MISMATCH_KEYS)})")
        noise = {}
        for k in ("joint_noise_rad", "position_noise_m"):
            x = spec.get(k, 0.0)
            noise[k] = _number(f"randomize: {k}", x, "a half-width >= 0", positive=False)
            if noise[k] < 0:
                raise ConfigError(f"randomize: {k}: expected a half-width >= 0, got {plain(x)}")
        return cls(
            mismatch={k: _pair(f"mismatch.{k}", mm[k]) for k in sorted(mm)},
            current_W=_vec3("current_W", spec.get("current_W", 0.0)),
            object_offset_m=_vec3("object_offset_m", spec.get("object_offset_m", 0.0)),
            stiffness=None if spec.get("stiffness") is None else _pair("stiffness", spec["stiffness"]),
            **noise,
        )

    @property
    def changes_model(self) -> bool:
        """Whether the draws change the plant's parameters (not only its objects)."""
        return bool(self.mismatch) or any(self.current_W)

    @property
    def changes_plant(self) -> bool:
        return bool(self.mismatch) or any(self.current_W) or any(self.object_offset_m) or self.stiffness is not None


def _model(model):
    from uvms.model import Model, load_model

    if isinstance(model, Model):
        return model
    if not isinstance(model, (str, Path)):
        raise ConfigError(
            f"model: expected a model name, a model file's path or a uvms Model, got {type(model).__name__}"
        )
    return load_model(model)


def _default_dt(model) -> float:
    """The model's physics step of ``uvms run`` (its model file's scenario default, else 1 ms)."""
    from uvms.scenario import model_defaults

    return float(model_defaults(model.source_path).get("dt", 1e-3))


def _moved(contact, offset, stiffness):
    """``contact`` moved by ``offset`` (m) with ``stiffness`` (N/m, None: unchanged)."""
    changes = {}
    for attr in ("point_W", "center_W"):
        if hasattr(contact, attr):
            changes[attr] = tuple(float(x) for x in np.asarray(getattr(contact, attr)) + offset)
    if stiffness is not None:
        changes["stiffness"] = float(stiffness)
    return replace(contact, **changes)


def check_reset_options(options) -> dict:
    """``reset``'s options as a dict, every key one of :data:`RESET_OPTIONS` (None: none); an
    unknown key is a :class:`uvms.ConfigError` naming it and the accepted ones."""
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise ConfigError(f"reset: options: expected a mapping or None, got {type(options).__name__}")
    for k in options:
        if k not in RESET_OPTIONS:
            raise ConfigError(f"reset: options: unknown option {k!r} (options: {', '.join(RESET_OPTIONS)})")
    return options


def _vector_option(name: str, x, n: int) -> np.ndarray:
    """A reset option of ``n`` finite numbers, as a float64 vector (a copy)."""
    try:
        a = np.array(x, dtype=float).ravel()
    except (TypeError, ValueError):
        a = None
    if a is None or a.shape != (n,) or not np.all(np.isfinite(a)):
        raise ConfigError(f"reset: options {name!r}: expected {n} finite numbers, got {x!r}")
    return a


class UVMSEnv(gym.Env):
    """A :class:`uvms.episode.Task` as a Gymnasium environment.

    Parameters
    ----------
    task : uvms.episode.Task
        What the episode is (initial state, objects, observation, reward, termination).
    model : str, path or uvms.Model
        A built-in model's name (default :data:`uvms.model.DEFAULT_MODEL`) or a model file.
    action_type : ``"generalized"`` or ``"thrusters"``; ``normalize`` : actions in [-1, 1] (default)
        or in SI units (uvms.envs.actions).
    duration : float, optional
        Time limit, s (default: the task's ``duration``, else 30 s): ``truncated`` once reached.
    dt, control_rate : physics step (default: the model's ``uvms run`` step) and action rate (10 Hz).
    current_W : 3 numbers, optional
        A constant water current, m/s, NED (randomisation adds to it).
    mismatch : mapping, optional
        The estimated model handed to model-based policies (``env.estimate``): scale factors of
        :meth:`uvms.Model.perturbed`, default the paper's mismatch of ``uvms run``
        (uvms.scenario.Mismatch).
    randomize : mapping or :class:`Randomization`, optional
    divergence_penalty : float
        Cost of the period in which the simulation diverged (the episode terminates); the periods
        left are charged too, each at the task's ``worst_period_cost()`` when it has one.
    render_mode : ``"html"``, ``"rgb_array"`` or None; ``render_path`` : where ``render()``
        writes the animation (``"html"``).
    dtype : the observation's and action's float type, ``"float32"`` (default) or ``"float64"``
        (the float64 numbers the float32 ones are rounded from).
    goal_conditioned : bool
        A Dict observation (``observation``, ``achieved_goal``, ``desired_goal``) and
        :meth:`compute_reward`, for a task with a goal (Reach, Push).
    wrench_range : float
        The wrist sensor's range (N and N m): the observed wrench (and Push's ``f_n``) is clipped
        to it.
    """

    metadata = {"render_modes": ["html", "rgb_array"], "render_fps": 10}

    def __new__(cls, *args, **kwargs):
        if cls is UVMSEnv and kwargs.get("goal_conditioned"):
            cls = GoalConditionedEnv
        return super().__new__(cls)

    def __init__(
        self,
        task,
        model=DEFAULT_MODEL,
        *,
        action_type: str = "generalized",
        normalize: bool = True,
        duration: float | None = None,
        dt: float | None = None,
        control_rate: float = 10.0,
        mismatch: dict | None = None,
        current_W=None,
        randomize=None,
        divergence_penalty: float = 100.0,
        render_mode: str | None = None,
        render_path=None,
        dtype="float32",
        goal_conditioned: bool = False,
        wrench_range: float = 1e6,
    ):
        from pydantic import ValidationError

        from uvms.errors import format_validation_error
        from uvms.scenario import Mismatch

        if not isinstance(task, Task):
            raise ConfigError(f"task: expected a uvms.Task, got {type(task).__name__}")
        self.task = task
        self.nominal = _model(model)
        if current_W is not None and any(current_W):
            self.nominal = self.nominal.with_current(current_W)
        if render_mode not in (None, "html", "rgb_array"):
            raise ConfigError(f"render_mode: expected 'html', 'rgb_array' or None, got {plain(render_mode)}")
        try:
            self.dtype = np.dtype(dtype)
        except TypeError:
            self.dtype = None
        if self.dtype not in (np.dtype(np.float32), np.dtype(np.float64)):
            raise ConfigError(f"dtype: expected 'float32' or 'float64', got {dtype!r}")
        if not (isinstance(wrench_range, (int, float)) and math.isfinite(wrench_range) and wrench_range > 0):
            raise ConfigError(f"wrench_range: expected a positive number (N, N m), got {wrench_range!r}")
        self.wrench_range = float(wrench_range)
        self.render_mode = render_mode
        self.render_path = None if render_path is None else Path(render_path)
        normalize = _flag("normalize", normalize)
        self.dt = _default_dt(self.nominal) if dt is None else _number("dt", dt, "a positive step in s")
        self.control_rate = _number("control_rate", control_rate, "a positive rate in Hz")
        self.metadata = {**self.metadata, "render_fps": self.control_rate}
        duration = getattr(task, "duration", 30.0) if duration is None else duration
        self.duration = _number("duration", duration, "a positive time limit in s")
        self.max_steps = int(math.floor(self.duration * self.control_rate + 1e-9))
        if hasattr(task, "duration") and not hasattr(task, "env_defaults"):
            # the failure's charge counts the periods to this time limit (uvms.envs.tasks.periods_left)
            try:
                # an attribute of the environments' own tasks, not of every Task (tasks.periods_left)
                setattr(task, "time_limit_s", self.max_steps / self.control_rate)  # noqa: B010
            except AttributeError:  # (a task that takes no new attribute charges to its own duration)
                pass
        self.divergence_penalty = _number("divergence_penalty", divergence_penalty, "a finite number", positive=False)
        try:
            mm = Mismatch.model_validate(mismatch or {})
        except ValidationError as exc:
            raise ConfigError(format_validation_error("mismatch", exc)) from None
        self.estimate = self.nominal.perturbed(**mm.model_dump())
        self.randomization = Randomization.of(randomize)
        self.actuation = actuation(action_type, self.nominal, 1.0 / self.control_rate, normalize)
        self.action_type = action_type
        self.action_space = gym.spaces.Box(
            self.actuation.low.astype(self.dtype), self.actuation.high.astype(self.dtype), dtype=self.dtype
        )
        self._physics: Physics  # the plant and its state: _build's
        self._contacts0 = tuple(task.contacts(self.nominal))
        self._build(self.nominal, self._contacts0)
        task.initialize_episode(self._physics, np.random.default_rng(0))  # the observation's layout
        obs = task.get_observation(self._physics)
        self.observation_layout = {}
        i = 0
        for k, x in obs.items():
            n = int(np.size(x))
            self.observation_layout[k] = slice(i, i + n)
            i += n
        self._obs_size = i
        low, high = self._observation_bounds(obs)
        self.observation_low, self.observation_high = low, high  # float64: what the clips use
        # the sensor's range (without an object in the water the wrench is zero: nothing to clip)
        self._clip = [k for k in self.observation_layout if k in ("wrench_E", "f_n")] if self._contacts0 else []
        self._clip_index = np.concatenate(
            [np.arange(self._obs_size)[self.observation_layout[k]] for k in self._clip] or [np.zeros(0, dtype=int)]
        )
        box = gym.spaces.Box(low.astype(self.dtype), high.astype(self.dtype), dtype=self.dtype)
        self.goal_conditioned = bool(goal_conditioned)
        if self.goal_conditioned:
            if not hasattr(task, "goal") or "p_WE" not in self.observation_layout:
                raise ConfigError(f"goal_conditioned: {type(task).__name__} has no goal (Reach and Push have one)")
            sl = self.observation_layout["p_WE"]
            goal_box = gym.spaces.Box(box.low[sl], box.high[sl], dtype=self.dtype)
            self.observation_space = gym.spaces.Dict(
                {"observation": box, "achieved_goal": goal_box, "desired_goal": goal_box}
            )
        else:
            self.observation_space = box
        self._action_shape = self.action_space.shape  # (a property of the Box)
        self._needs_reset = True
        self._renderer = None
        self._ever_reset = False  # (which message a step before reset() gives)

    def _observation_bounds(self, obs: dict) -> tuple[np.ndarray, np.ndarray]:
        """The observation's bounds (float64), per entry: the speed limit bounds every velocity
        (``Simulator.max_speed``: beyond it the run diverges), positions by where they start
        (within :data:`WORKSPACE_M`) and the time limit at that speed, the quaternion's entries by
        1, the wrench by the sensor's range, and a task's own entries by its
        ``observation_bounds(env)`` (a dict of entry -> (low, high)); an entry without a bound is
        +-inf."""
        from uvms.envs.tasks import position_bounds

        m, ms = self.plant, float(self.simulator.max_speed)
        b = position_bounds(self)
        n = self._obs_size
        low, high = np.full(n, -np.inf), np.full(n, np.inf)
        joint_lo = np.where(np.isfinite(m.lower), m.lower, -WORKSPACE_M) - ms * b.t_max
        joint_hi = np.where(np.isfinite(m.upper), m.upper, WORKSPACE_M) + ms * b.t_max
        own = {
            "t": (np.array([0.0]), np.array([b.t_max])),
            "q": (
                np.concatenate([-b.position_m * np.ones(3), -np.ones(4), joint_lo]),
                np.concatenate([b.position_m * np.ones(3), np.ones(4), joint_hi]),
            ),
            "v": (-ms * np.ones(m.nv), ms * np.ones(m.nv)),
            "wrench_E": (-self.wrench_range * np.ones(6), self.wrench_range * np.ones(6)),
        }
        task_bounds = getattr(self.task, "observation_bounds", None)
        if task_bounds is not None:
            own.update(task_bounds(self))
        for k, sl in self.observation_layout.items():
            if k in own:
                lo, hi = own[k]
                low[sl], high[sl] = lo, hi
        return low, high

    # ------------------------------------------------------------------ plant
    def _build(self, plant, contacts) -> None:
        from uvms.episode import Episode, Physics
        from uvms.sim import Simulator

        contact = None if not contacts else (contacts[0] if len(contacts) == 1 else contacts)
        self.simulator = Simulator(plant, dt=self.dt, control_rate=self.control_rate, contact=contact)
        self._physics = Physics(self.simulator)
        # no controller: the environment gives every period's command (UVMSEnv.command), and a
        # policy's log (attach_log) is recorded with it
        self.episode = Episode(self._physics, self.task)
        self.episode.attach_log(getattr(self, "_policy_log", None))
        self.plant, self.contacts = plant, contacts

    def _draw_plant(self, rng, r=None) -> None:
        r = self.randomization if r is None else r
        if not r.changes_plant:
            if self.plant is not self.nominal:
                self._build(self.nominal, self._contacts0)
            return
        plant = self.nominal
        if r.mismatch:
            plant = plant.perturbed(**{k: float(rng.uniform(lo, hi)) for k, (lo, hi) in r.mismatch.items()})
        if any(r.current_W):
            plant = plant.with_current(plant.current_W + rng.uniform(-1.0, 1.0, 3) * np.asarray(r.current_W))
        contacts = self._contacts0
        if contacts and (any(r.object_offset_m) or r.stiffness is not None):
            moved = []
            for c in contacts:
                off = rng.uniform(-1.0, 1.0, 3) * np.asarray(r.object_offset_m)
                k = (
                    None
                    if r.stiffness is None
                    else math.exp(rng.uniform(math.log(r.stiffness[0]), math.log(r.stiffness[1])))
                )
                moved.append(_moved(c, off, k))
            contacts = tuple(moved)
        self._build(plant, contacts)

    @property
    def physics(self):
        """The plant and its state (:class:`uvms.episode.Physics`); ``simulator`` is its
        :class:`uvms.Simulator`."""
        return self._physics

    @property
    def steps(self) -> int:
        """The periods stepped in this episode."""
        return self._steps

    @property
    def policy_log(self):
        """The log attached with :meth:`attach_log` (None: none)."""
        return getattr(self, "_policy_log", None)

    @property
    def clips(self) -> bool:
        """Whether :meth:`clip_observation` has entries to clip (an object in the water)."""
        return bool(self._clip)

    def took_step(self, flat: np.ndarray) -> None:
        """A period stepped for this environment by a vector of them (uvms.envs.vector), which
        gives the infos itself: one that ends neither by the task nor by the time limit, ``flat``
        its observation (float64): counted, and the observation kept, as :meth:`step` does."""
        self._steps += 1
        self._obs = flat

    def share_workspace(self, data) -> bool:
        """Use ``data`` (a :class:`uvms.dynamics.data.Data` of this environment's plant) as the
        physics' workspace (:meth:`uvms.episode.Physics.share_workspace`); False (nothing changed)
        for another plant's. A vector of environments gives all of them one (uvms.envs.vector):
        their steps run one after the other and the numbers are the same, while one workspace
        stays in the cache where 64 would not."""
        return self._physics.share_workspace(data)

    def attach_log(self, log) -> None:
        """Record ``log()`` (a dict of scalars) with every period's command, as an episode records
        its controller's log (:meth:`uvms.Episode.attach_log`): a policy's references and phases
        then reach the log and the metrics (uvms.policies do this)."""
        self._policy_log = log
        self.episode.attach_log(log)

    # ------------------------------------------------------------------ gymnasium
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """A new episode. ``options`` (docs/environments.md, "Reset options"): ``goal_W`` (the
        goal, m NED: Reach's point, Push's object), ``object`` (the contact objects' position
        ``point_W``/``center_W`` and ``stiffness``), ``q`` and ``v`` (the initial state, after the
        task's and the randomisation's), ``randomize`` (this episode's randomisation in place of
        the environment's); any other key is a ConfigError listing these. Without options the
        episode is the one of the same seed, bit for bit."""
        opts = check_reset_options(options)
        super().reset(seed=seed)
        rng = self.np_random
        r = self.randomization if "randomize" not in opts else Randomization.of(opts["randomize"])
        self._draw_plant(rng, r)
        if "object" in opts or ("goal_W" in opts and not hasattr(self.task, "set_goal")):
            self._place_objects(opts)
        # the task draws from a generator seeded from the environment's: reproducible from reset(seed)
        obs = self.episode.reset(seed=int(rng.integers(2**63)), capacity=self.max_steps + 1)
        ph = self._physics
        changed = False
        if "goal_W" in opts and hasattr(self.task, "set_goal"):
            self.task.set_goal(_vector_option("goal_W", opts["goal_W"], 3), ph)
            changed = True
        if r.joint_noise_rad > 0 or r.position_noise_m > 0:
            q = ph.q.copy()
            q[7:] = np.clip(
                q[7:] + rng.uniform(-r.joint_noise_rad, r.joint_noise_rad, self.plant.nj),
                self.plant.lower,
                self.plant.upper,
            )
            q[:3] += rng.uniform(-r.position_noise_m, r.position_noise_m, 3)
            ph.reset(q, ph.v)
            changed = True
        if "q" in opts or "v" in opts:
            q = _vector_option("q", opts["q"], self.plant.nq) if "q" in opts else ph.q.copy()
            v = _vector_option("v", opts["v"], self.plant.nv) if "v" in opts else ph.v.copy()
            if "q" in opts:
                n = float(np.linalg.norm(q[3:7]))
                if not n > 0:
                    raise ConfigError("reset: options 'q': q[3:7], the attitude quaternion, has zero norm")
                q[3:7] /= n
            ph.reset(q, v)
            changed = True
        if changed:
            obs = self.task.get_observation(ph)
        self._check_start()
        self.actuation.reset()
        self._steps = 0
        self._needs_reset = False
        self._ever_reset = True
        self._obs = self._flat(obs)
        return self._out(self._obs), {"t": ph.t}

    def _check_start(self) -> None:
        """The start within the observation's bounds: the vehicle and the goal within
        :data:`WORKSPACE_M`, the joints within their ranges, the speeds within the limit."""
        ph, m = self._physics, self.plant
        q, v = ph.q, ph.v
        if np.any(np.abs(q[:3]) > WORKSPACE_M):
            raise ConfigError(
                f"reset: the vehicle starts at {np.round(q[:3], 3).tolist()} m, beyond the workspace "
                f"(+-{WORKSPACE_M:g} m per axis)"
            )
        goal = getattr(self.task, "goal", None)
        if goal is not None and np.any(np.abs(goal) > WORKSPACE_M):
            raise ConfigError(
                f"reset: the goal {np.round(goal, 3).tolist()} m is beyond the workspace (+-{WORKSPACE_M:g} m per axis)"
            )
        bad = (q[7:] < m.lower - 1e-9) | (q[7:] > m.upper + 1e-9)
        if bad.any():
            j = int(np.argmax(bad))
            raise ConfigError(
                f"reset: joint {m.joint_names[j]!r} starts at {q[7 + j]:.4g} rad, outside its range "
                f"[{m.lower[j]:.4g}, {m.upper[j]:.4g}]"
            )
        if np.any(np.abs(v) > self.simulator.max_speed):
            raise ConfigError(f"reset: a start speed beyond the limit {self.simulator.max_speed:g} (m/s, rad/s)")

    def _place_objects(self, opts: dict) -> None:
        """The objects of ``options["object"]`` (and Push's ``goal_W``: its object's point)."""
        if not self.contacts:
            raise ConfigError(
                f"reset: options {'object' if 'object' in opts else 'goal_W'}: "
                f"{type(self.task).__name__} has no object in the water"
            )
        spec = dict(opts.get("object") or {})
        if not isinstance(opts.get("object", {}), dict):
            raise ConfigError("reset: options 'object': expected a mapping (point_W or center_W, stiffness)")
        if "goal_W" in opts:
            spec["point_W"] = opts["goal_W"]
        moved = []
        for c in self.contacts:
            allowed = tuple(a for a in ("point_W", "center_W") if hasattr(c, a)) + ("stiffness",)
            changes: dict[str, float | tuple[float, ...]] = {}
            for k, x in spec.items():
                if k not in allowed:
                    raise ConfigError(f"reset: options 'object': unknown key {k!r} (keys: {', '.join(allowed)})")
                if k == "stiffness":
                    if not (isinstance(x, (int, float)) and math.isfinite(x) and x > 0):
                        raise ConfigError(
                            f"reset: options 'object': stiffness: expected a positive number (N/m), got {x!r}"
                        )
                    changes[k] = float(x)
                else:
                    changes[k] = tuple(float(y) for y in _vector_option(f"object.{k}", x, 3))
            moved.append(replace(c, **changes))
        self._build(self.plant, tuple(moved))

    def _flat(self, obs: dict) -> np.ndarray:
        """The observation dict as the Box's vector: each entry into its slice of the layout (the
        values of concatenating them, without the temporaries)."""
        out = np.empty(self._obs_size)
        layout = self.observation_layout
        for k, x in obs.items():
            try:
                out[layout[k]] = x
            except ValueError:  # an entry of more than one dimension: flattened, as concatenate would
                out[layout[k]] = np.ravel(x)
        if self._clip:
            self.clip_observation(out)
        return out

    def clip_observation(self, flat: np.ndarray) -> np.ndarray:
        """The sensor's range on flat observations (the last axis: one or many), in place: the
        wrench (and Push's ``f_n``) within +-``wrench_range``."""
        x = flat[..., self._clip_index]
        if np.abs(x).max() > self.wrench_range:  # (rarely: one check of every clipped entry)
            flat[..., self._clip_index] = np.clip(x, -self.wrench_range, self.wrench_range)
        return flat

    def _out(self, flat: np.ndarray):
        """The observation as the space holds it: the flat vector in the space's dtype (a copy), or
        with ``goal_conditioned`` the Dict of it, the end-effector's position and the goal."""
        o = flat.astype(self.dtype)
        if not self.goal_conditioned:
            return o
        task = self.task
        assert hasattr(task, "goal")  # goal_conditioned: __init__ checked that the task has one
        return {
            "observation": o,
            "achieved_goal": o[self.observation_layout["p_WE"]].copy(),
            "desired_goal": np.asarray(task.goal, dtype=self.dtype),
        }

    def full_precision(self, obs) -> np.ndarray:
        """``obs`` (a flat observation, or a goal-conditioned one's ``observation``) as float64: the
        environment's own float64 numbers when ``obs`` is its last observation rounded (what a
        model-based policy, uvms.policies, reads: the controller then sees what ``uvms run``'s
        sees, bit for bit), else ``obs`` converted."""
        if isinstance(obs, dict):
            obs = obs["observation"]
        a = np.asarray(obs)
        last = getattr(self, "_obs", None)
        if (
            a.dtype != np.float64
            and last is not None
            and a.shape == last.shape
            and np.array_equal(last.astype(a.dtype), a)
        ):
            return last
        return np.asarray(a, dtype=float)

    def command(self, action) -> np.ndarray:
        """The generalised command (nv) of ``action`` for the coming period: the actuation
        (uvms.envs.actions), then the task's ``before_step``."""
        if self._needs_reset:
            raise gym.error.ResetNeeded(self.reset_needed())
        a = np.asarray(action, dtype=float)
        if a.shape != self._action_shape:
            raise ValueError(f"action: expected shape {self._action_shape}, got {a.shape}")
        tau = self.actuation.checked(a)
        if tau is None:
            raise ValueError("action: expected finite numbers")
        return self.task_command(tau)

    def reset_needed(self, who: str = "step") -> str:
        """Why this environment cannot step: never reset, or its episode ended."""
        if not self._ever_reset:
            return f"{who}: call reset() before the first step()"
        return f"{who}: the episode ended; call reset() to start the next one"

    def task_command(self, tau) -> np.ndarray:
        """The generalised command of the actuated (checked, clipped, scaled) action ``tau``: the
        task's ``before_step``. A vector of environments actuates all its actions at once, then
        calls this per environment."""
        return np.asarray(self.task.before_step(tau, self._physics), dtype=float)

    def step(self, action):
        """Gymnasium's ``step``: hold the command of ``action`` over one control period; returns
        ``(observation, reward, terminated, truncated, info)``."""
        # finish: Episode.step's period, observation and reward, without the StepOutcome to unpack
        ep, ph = self.episode, self._physics
        _, terminated, reasons = ep.advance(command=self.command(action))
        task = self.task
        obs = task.get_observation(ph) if ph.error is None else None
        reward = float(task.get_reward(ph))
        return self._concluded(None if obs is None else self._flat(obs), reward, terminated, reasons)

    def finish(self, tau):
        """The period with the command ``tau`` (from :meth:`command`): the episode's step and the
        five values of ``step``."""
        return self.conclude(self.episode.step(command=tau))

    def conclude(self, out, obs=None, reward=None):
        """The five values of ``step`` from the episode's step ``out``; ``obs`` (the flat
        observation) and ``reward`` when the caller computed them (``Episode.step(observe=False)``:
        a vector of environments, the task's ``batch_observation_reward``)."""
        if obs is None:
            reward = out.reward
            obs = None if out.observation is None else self._flat(out.observation)
        return self._concluded(obs, reward, out.terminated, out.reasons)

    def _concluded(self, obs, reward, terminated, reasons):
        """The five values of ``step`` from the period's flat observation (None: the physics
        diverged), reward and termination."""
        ph = self._physics
        self._steps += 1
        if ph.error is not None:  # the last finite observation stays; the period is penalised
            cost = getattr(self.task, "worst_period_cost", None)
            charge = cost() * (self.max_steps - self._steps) if cost is not None else 0.0
            terms = {"divergence": -self.divergence_penalty, "failure": -charge}
            reward = -self.divergence_penalty - charge
        else:
            self._obs = obs
            terms = getattr(self.task, "reward_terms", None)
            terms = dict(terms) if isinstance(terms, dict) and terms else {"task": reward}
        truncated = not terminated and self._steps >= self.max_steps
        info = {"t": ph.t, "reward_terms": terms}
        # the task's log columns that have a value here (a NaN "no reference" is left out)
        for k, x in self.episode.task_log().items():
            if not (isinstance(x, float) and math.isnan(x)):
                info[k] = x
        if not self.actuation.stateless:  # (a stateless actuation's state is {})
            info.update(self.actuation.state())
        info["reason"] = "; ".join(reasons)
        if terminated or truncated:
            self._needs_reset = True
            res = self.episode.result(ph.t)
            info["metrics"] = dict(res.metrics)
            info["success"] = bool(res.success)
            info["reasons"] = list(res.reasons)
            if self.render_mode == "html" and self.render_path is not None:
                self.render()
        return self._out(self._obs), reward, terminated, truncated, info

    # ------------------------------------------------------------------ record
    def result(self):
        """The episode so far as a :class:`uvms.sim.TimeSeries` (control-rate samples: the state
        at the start of each period and the command held over it)."""
        return self.episode.log()

    def render(self):
        """``render_mode="html"``: the episode so far as one self-contained HTML page (the
        three.js view of ``uvms animate``), returned and, with ``render_path``, written there.
        ``render_mode="rgb_array"``: the current state drawn offscreen (uvms.envs.render: the
        links from the kinematics, matplotlib's Agg canvas), an (H, W, 3) uint8 image."""
        if self.render_mode == "rgb_array":
            from uvms.envs.render import StateRenderer

            if self._renderer is None or self._renderer.model is not self.plant:
                self._renderer = StateRenderer(self.plant)
            return self._renderer.draw(self._physics, self.task, self.contacts)
        if self.render_mode != "html":
            return None
        from uvms.viz.animate import animation_html

        res = self.result()
        if len(res.t) == 0:  # nothing stepped yet: the initial state
            ph = self._physics
            t, q = np.array([ph.t]), ph.q[None, :]
            kw = {}
        else:
            t, q = res.t, res.q
            kw = {"p_WE": res.p_WE, "f_W": res.f_contact_W}
        c = self.contacts[0] if self.contacts else None
        if c is not None and hasattr(c, "normal_W"):
            kw["plane"] = (np.asarray(c.point_W, dtype=float), np.asarray(c.normal_W, dtype=float))
        text = animation_html(self.plant, t, q, title=f"uvms: {type(self.task).__name__} on {self.plant.name}", **kw)
        if self.render_path is not None:
            from uvms.files import atomic_write_text

            atomic_write_text(self.render_path, text)
        return text


class GoalConditionedEnv(UVMSEnv):
    """A :class:`UVMSEnv` built with ``goal_conditioned=True`` (``UVMSEnv(...,
    goal_conditioned=True)`` is one): the Dict observation and :meth:`compute_reward`. (A
    separate class: Stable-Baselines3 takes an environment with ``compute_reward`` for a
    goal-conditioned one.)"""

    def compute_reward(self, achieved_goal, desired_goal, info):
        """The reward of steps with the goal ``desired_goal`` where the end-effector was at
        ``achieved_goal`` (each (3,) or (N, 3); ``info`` the step's info, or N of them): the
        distance term of the task's reward computed again (clipped at its bound), plus every other
        term of ``info["reward_terms"]`` as the step had it. For the goal the step had, it is the
        step's reward (to rounding: the terms are added in another order). For hindsight
        relabelling (Stable-Baselines3's HerReplayBuffer)."""
        ag = np.asarray(achieved_goal, dtype=float)
        dg = np.asarray(desired_goal, dtype=float)
        d = np.sqrt(np.sum((dg - ag) ** 2, axis=-1))
        w, b = self.task.weights.distance, self.task.bounds.distance
        infos = [info] if isinstance(info, dict) else list(np.ravel(np.asarray(info, dtype=object)))
        if not all(isinstance(i, dict) and "reward_terms" in i for i in infos):
            raise ValueError(
                "compute_reward: info: expected the steps' infos, with their reward_terms "
                "(Stable-Baselines3's HerReplayBuffer keeps them with copy_info_dict=True)"
            )
        rest = np.array([sum(x for k, x in i["reward_terms"].items() if k != "distance") for i in infos])
        out = -w * np.minimum(d, b) + (rest[0] if d.ndim == 0 else rest.reshape(d.shape))
        return float(out) if np.ndim(out) == 0 else out
