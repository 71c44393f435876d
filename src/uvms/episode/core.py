"""The episode core: the plant and its state (:class:`Physics`), what a scenario is beyond the robot
(:class:`Task`), and the loop that composes them with a controller or a policy (:class:`Episode`).

The split follows dm_control's Physics / Task / Environment: the physics knows the robot, its
state and the objects in the water; the task sets the initial state, turns an action into the
generalised command, says what is observed, rewarded, logged and measured, and when an episode
ends and whether it succeeded; the episode runs one control period per :meth:`Episode.step`.
``uvms run``, ``uvms sweep``, ``uvms reproduce`` and the Gymnasium environments all run their
episodes through :class:`Episode` (docs/tasks.md).

One control period: the command ``tau`` (the action through :meth:`Task.before_step`, or the
controller's on the measurement) is recorded with the state it was computed at, then held over
the period's physics steps (:meth:`Physics.step`, ``Simulator.step``'s RK4); the controller or the
policy then sees the measurement at the end of the period. :meth:`Episode.run` closes with one more
row at the final time (the command of that row is computed and recorded, not applied). This is the
one episode loop of uvms: ``uvms run``, ``uvms demo``, the sweeps' runners, the warm-up, the bench,
the environments and :func:`simulate` (a run's log from a simulator and a controller) all run it.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from uvms.errors import ConfigError, SimulationError
from uvms.sim.result import Recorder, TimeSeries
from uvms.sim.simulator import Measurement, Simulator, as_controller, checked_command, frozen
from uvms.validate import configuration, vector

_STATES = itertools.count()  # Physics.state_id: one number per state, unique in the process


class Physics:
    """The plant, its workspace and its state: what steps, senses and is observed. It holds a
    :class:`uvms.Simulator` (``simulator``: the model, the objects, the integrator, the sensors)
    and the state it advances: ``t`` (s), ``q`` (nq), ``v`` (nv),
    ``f_W`` (the contact force on the end-effector, world frame, N, at the end of the last period)
    and ``model`` (the plant). ``error`` is the :class:`uvms.SimulationError` that stopped the
    physics (a blow-up, a bad command), else None. The state changes through :meth:`reset` and
    :meth:`step` only; ``state_id`` is a number unique to the current state (in this process),
    new at each of them: what a task keys quantities of the state on (uvms.envs.tasks.StateCache).
    ``t`` is the time of the state, s: the tick count times the control period (set with the
    tick, never a running sum). ``q`` and ``v`` are float64 C-contiguous vectors, made at
    :meth:`reset` and changed in place by the steps (the compiled calls take them as they are).

    The thrusters' response of ``simulator.thrusters`` (a :class:`uvms.ThrusterLag`) acts here,
    on the vehicle's part of each command.

    What an environment needs besides: :meth:`reset` sets the state, :meth:`preset` gives the
    next period's outcome computed elsewhere (a batched step of many environments),
    :meth:`share_workspace` puts the simulator on another workspace of the same plant,
    :attr:`contact_state` is the objects' friction state, and :attr:`data` with
    :meth:`ensure_kinematics` the kinematics of the current state (what a task reads positions
    from)."""

    def __init__(self, simulator: Simulator):
        if not isinstance(simulator, Simulator):
            raise TypeError(f"simulator: expected a uvms.Simulator, got {type(simulator).__name__}")
        self.simulator = simulator
        self.model = simulator.model
        self.period = 1.0 / simulator.control_rate
        self._nv = self.model.nv
        self._preset: tuple | None = None  # (q, v, f_W, contact_state)
        self.reset(self.model.neutral())

    @classmethod
    def for_task(cls, model, task: Task, dt: float = 1e-3, control_rate: float = 10.0, **simulator_options):
        """The physics of ``model`` with the objects of ``task.contacts(model)`` in the water."""
        contacts = tuple(task.contacts(model))
        contact = None if not contacts else contacts[0] if len(contacts) == 1 else contacts
        try:
            sim = Simulator(model, dt=dt, control_rate=control_rate, contact=contact, **simulator_options)
        except (AttributeError, TypeError):  # a simulator that takes one object only
            if len(contacts) <= 1:
                raise
            raise ConfigError(
                f"task {type(task).__name__}: contacts: this simulator takes one object, got {len(contacts)}"
            ) from None
        return cls(sim)

    # ------------------------------------------------------------------ state
    def reset(self, q0, v0=None) -> None:
        """Time 0 at ``q0`` (its quaternion normalised) and ``v0`` (default rest); the contact force
        of that state; the thrusters' response at rest."""

        model = self.model
        self.q = configuration(model, q0, "q0").copy()  # ValueError naming q0 / v0 and the index
        self.v = np.zeros(model.nv) if v0 is None else vector("v0", v0, model.nv).copy()
        self.q[3:7] /= np.linalg.norm(self.q[3:7])
        self.state_id = next(_STATES)
        self.tick = 0
        self.t = self.tick * self.period
        self._t_sensed = 0.0
        self._sensed: Measurement | None = None
        self.error: SimulationError | None = None
        self._preset = None
        self.f_W = self.simulator.initial_contact(self.q, self.v)
        lag = self.simulator.thrusters
        self._lag = lag.start(self.period) if lag is not None else None

    @property
    def data(self):
        """The workspace (the simulator's :class:`uvms.dynamics.data.Data`): after
        :meth:`ensure_kinematics`, the kinematics of the current state."""
        return self.simulator.data

    @property
    def contact_state(self) -> np.ndarray:
        """The objects' friction state (anchor, stick or slip), one row per object, a view
        (``Simulator.contact_state``)."""
        return self.simulator.contact_state

    def ensure_kinematics(self) -> None:
        """The kinematics of the current ``q`` in :attr:`data` (computed again only when it holds
        another configuration's: ``Simulator.ensure_kinematics``)."""
        self.simulator.ensure_kinematics(self.q)

    def share_workspace(self, data) -> bool:
        """Use ``data`` (a :class:`uvms.dynamics.data.Data` of this plant) as the workspace; False
        (nothing changed) for another plant's. Physics that step one after the other may share one:
        each use of it computes what it reads, and the kinematics it holds are marked by
        configuration (``Data.kinematics_of``), so the numbers are the same."""
        sim = self.simulator
        if data.model_id != id(self.model) or data.P is not sim.data.P:
            return False
        sim.data = data
        return True

    def preset(self, q, v, f_W, contact_state=None) -> None:
        """The next :meth:`step`'s outcome, computed elsewhere (a batched call,
        :class:`uvms.sim.batch.BatchPhysics`, which gives ``Simulator.step``'s numbers bit for
        bit): the state (q, v), the contact force ``f_W`` and, with friction, the objects' friction
        state (rows of :attr:`contact_state`). The step then takes them instead of integrating
        (the thrusters' response still acts on its command). A period that failed in the batch is
        not preset: the step integrates it again and records its own error. A reset or a refused
        command drops it."""
        self._preset = (q, v, f_W, contact_state)

    def clear_preset(self) -> None:
        """Drop a :meth:`preset` outcome not taken."""
        self._preset = None

    def measurement(self) -> Measurement:
        """What the sensors read at the current state (``Simulator.sense``). Its time stamp is the
        previous period's start plus the period (it may differ from
        ``t`` in the last bit; a controller's reference is a function of that stamp). One reading per
        state: read again before the next step or reset, it is the same object."""
        if self._sensed is None:
            self._sensed = self.simulator.sense(self._t_sensed, self.q, self.v, self.f_W)
        return self._sensed

    def step(self, tau: np.ndarray) -> None:
        """One control period with ``tau`` held (the vehicle's part through the thrusters' response,
        if any). A blow-up sets ``error`` (and raises nothing); the state is then the diverged one."""
        if self._lag is not None:
            tau = self._lag.apply(tau)
        t = self.t
        self._sensed = None
        nxt = self._preset
        try:
            if nxt is None:
                self.f_W = self.simulator.step(self.q, self.v, tau, t)
            else:  # computed elsewhere: taken as it is
                self._preset = None
                self.q[:], self.v[:] = nxt[0], nxt[1]
                if nxt[3] is not None:
                    self.simulator.set_contact_state(nxt[3])
                self.f_W = nxt[2]
        except SimulationError as exc:
            self.error = exc
            self.state_id = next(_STATES)  # the diverged state
            return
        self.state_id = next(_STATES)
        self.tick += 1
        self.t = self.tick * self.period
        self._t_sensed = t + self.period

    def check_command(self, tau) -> np.ndarray | None:
        """``tau`` as a float array, or None with ``error`` set when it has the wrong shape or a
        non-finite entry (``uvms.sim.simulator.checked_command``); a refused command drops a
        :meth:`preset` outcome."""
        try:
            return checked_command(tau, self._nv, self.t)
        except SimulationError as exc:
            self.error = exc
            self._preset = None
            return None


class Task:
    """Everything a scenario is beyond the robot (dm_control's Task): the objects in the water,
    the initial state, how an action becomes a command, the observation, reward, log columns,
    metrics, termination and the verdict. Override what you need; every default is documented.

    ``config`` is whatever the task is built from (``uvms run --task module:Class`` passes the
    run's validated :class:`uvms.scenario.ScenarioConfig`)."""

    #: Whether :meth:`log` is a function of the physics state alone (its time, ``q``, ``v`` and
    #: what the task set at :meth:`initialize_episode`), never of the last action: an environment
    #: then computes it once per state, for the row it records and for its step's ``info``.
    log_of_state: bool = False

    def __init__(self, config: Any = None):
        self.config = config

    def contacts(self, model) -> tuple:
        """The objects in the water (contact objects of ``uvms.sim``). Default: none."""
        return ()

    def initialize_episode(self, physics: Physics, rng: np.random.Generator) -> None:
        """Set the initial state with ``physics.reset(q0, v0)``. Default: the model's neutral
        configuration at rest. ``rng`` is the episode's seeded generator: draw from it only."""
        physics.reset(physics.model.neutral())

    def before_step(self, action, physics: Physics) -> np.ndarray:
        """The generalised command tau (nv) of ``action``. Default: the action is tau."""
        return np.asarray(action, dtype=float)

    def get_observation(self, physics: Physics) -> dict:
        """What a policy sees. Default: the measurement's ``t``, ``q``, ``v``, ``wrench_E``."""
        m = physics.measurement()
        return {"t": m.t, "q": m.q, "v": m.v, "wrench_E": m.wrench_E}

    def get_reward(self, physics: Physics) -> float:
        """The reward of the period just ended. Default: 0."""
        return 0.0

    def get_termination(self, physics: Physics) -> tuple[bool, list[str]]:
        """Whether the episode ends now, and why. Default: when the physics diverged."""
        if physics.error is not None:
            return True, [physics.error.failure()]
        return False, []

    def log(self, physics: Physics) -> dict[str, float]:
        """Columns to record at this tick, beside the controller's (a column the controller logs
        itself keeps the controller's value). Default: none."""
        return {}

    def metrics(self, result: EpisodeResult) -> dict:
        """The episode's figures (JSON values), from ``result.result`` (the log). Default: none."""
        return {}

    def verdict(self, result: EpisodeResult) -> tuple[bool, list[str]]:
        """Whether the episode succeeded, and every reason it did not. Default: it did unless it
        terminated (``result.termination`` holds the termination's reasons)."""
        return not result.termination, list(result.termination)

    def report(self, result: EpisodeResult) -> str:
        """One line for a person (``uvms run`` prints it)."""
        verdict = "success" if result.success else f"FAILED: {'; '.join(result.reasons)}"
        figures = ", ".join(
            f"{k} {v:.4g}" for k, v in result.metrics.items() if isinstance(v, float) and math.isfinite(v)
        )
        return f"{type(self).__name__}: {figures or 'no metrics'}; {verdict}"


class StartAt(Task):
    """The task that is only a start: ``q0`` (default the model's neutral configuration) and
    ``v0`` (default rest), no objects of its own (the simulator's are in the water), no columns,
    metrics or early end beyond a divergence. ``Episode(simulator, StartAt(q0), controller)``
    is a controller's run from ``q0``."""

    def __init__(self, q0=None, v0=None):
        super().__init__()
        self.q0, self.v0 = q0, v0

    def initialize_episode(self, physics: Physics, rng: np.random.Generator) -> None:
        """``physics.reset(q0, v0)``."""
        physics.reset(physics.model.neutral() if self.q0 is None else self.q0, self.v0)


@dataclass(frozen=True)
class StepOutcome:
    """What one :meth:`Episode.step` gives: the observation at the end of the period, the reward,
    whether the task ended the episode and why, the command that was held (tau, nv) and ``info``."""

    observation: Any
    reward: float
    terminated: bool
    reasons: list[str]
    tau: np.ndarray
    info: dict = field(default_factory=dict)


@dataclass(frozen=True)
class EpisodeResult:
    """The outcome of :meth:`Episode.run` (python-control style): ``success`` and ``reasons`` (every
    failed criterion; empty on success), the task's metrics as attributes (``r.steady_force_n``)
    and in ``metrics``, the log ``result`` (a :class:`uvms.sim.TimeSeries`), ``termination`` (the
    reasons the task ended the episode early, empty if it ran its duration), ``error`` (the
    :class:`uvms.SimulationError` that stopped the physics, else None) and ``wall_time_s``."""

    success: bool
    reasons: list[str]
    metrics: dict
    result: TimeSeries | None
    duration_s: float
    wall_time_s: float
    termination: list[str] = field(default_factory=list)
    error: SimulationError | None = None

    def __getattr__(self, name: str):
        if name.startswith("__"):
            raise AttributeError(name)
        metrics = object.__getattribute__(self, "metrics")
        if name in metrics:
            return metrics[name]
        raise AttributeError(f"EpisodeResult has no field or metric {name!r}; metrics: {', '.join(metrics)}")

    def __dir__(self):
        return sorted(set(super().__dir__()) | set(self.metrics))

    @property
    def diverged(self) -> bool:
        """Whether the plant diverged (a controller's own failure is not a divergence)."""
        return self.error is not None and self.error.diverged

    @property
    def reason(self) -> str:
        """The reasons as one line, "; "-separated ("" on success)."""
        return "; ".join(self.reasons)

    def to_dict(self) -> dict:
        """The summary (JSON values; summary.json): the metrics, then ``diverged`` (and ``error``,
        ``error_type`` when it did), ``wall_time_s``, ``success``, ``reason`` and ``reasons``."""
        out = dict(self.metrics)
        out["diverged"] = self.diverged
        if self.error is not None:
            out["error"] = str(self.error)
            out["error_type"] = type(self.error).__name__
        out["wall_time_s"] = self.wall_time_s
        out["success"] = bool(self.success)
        out["reason"] = self.reason
        out["reasons"] = list(self.reasons)
        return out

    def to_json(self) -> str:
        """:meth:`to_dict` as strict JSON (NaN and Inf are null)."""
        from uvms.files import dumps

        return dumps(self.to_dict())

    def to_pandas(self):
        """The log as a :class:`pandas.DataFrame` (columns: :class:`uvms.sim.TimeSeries`)."""
        if self.result is None:
            raise ValueError("result: the episode recorded no samples")
        return self.result.to_pandas()

    def plot(self):
        """A matplotlib figure of the vehicle's position, the end-effector's and the contact force
        against time. (The six PNG files of ``uvms run --plots``: ``uvms.viz.plots.save_run_figures``;
        the episode core draws nothing else, presentation sits above it.)"""
        if self.result is None:
            raise ValueError("result: the episode recorded no samples")
        from uvms.extras import require

        with require("viz", "Episode.plot"):
            import matplotlib.pyplot as plt

        r = self.result
        fig, ax = plt.subplots(3, 1, sharex=True, figsize=(7, 7))
        for i, c in enumerate("xyz"):
            ax[0].plot(r.t, r.q[:, i], label=c)
            ax[1].plot(r.t, r.p_WE[:, i], label=c)
            ax[2].plot(r.t, r.f_contact_W[:, i], label=f"f{c}")
        for a, y in zip(ax, ("vehicle p_WB (m)", "end-effector p_WE (m)", "contact f_W (N)")):
            a.set_ylabel(y)
            a.legend(loc="best")
        ax[-1].set_xlabel("t (s)")
        fig.suptitle(f"{'success' if self.success else 'FAILED: ' + self.reason}"[:120])
        return fig


class Episode:
    """``Episode(physics_or_simulator, task, controller=None)``: :meth:`reset` (seeded), then
    :meth:`step` one control period at a time (an action, or the controller's command), or
    :meth:`run` a whole episode. The controller sees only measurements (``Simulator.sense``) and
    its own model; the task sees the physics.

    Without a controller (an environment), the caller gives each period's action, or its command
    already made (``command=``: an environment that turns actions into commands itself, a vector
    of them all at once), and :meth:`attach_log` adds a policy's columns to the log."""

    def __init__(self, physics_or_simulator, task: Task, controller=None):
        if isinstance(physics_or_simulator, Simulator):
            physics_or_simulator = Physics(physics_or_simulator)
        if not isinstance(physics_or_simulator, Physics):
            raise TypeError(
                f"physics_or_simulator: expected a uvms Physics or Simulator, got {type(physics_or_simulator).__name__}"
            )
        if not isinstance(task, Task):
            raise TypeError(f"task: expected a uvms.Task, got {type(task).__name__}")
        self.physics = physics_or_simulator
        self.task = task
        try:
            self.controller = None if controller is None else as_controller(controller)
        except TypeError as exc:
            raise TypeError(str(exc)) from None
        self._recorder: Recorder | None = None
        self._meas: Measurement | None = None
        self._extra_log: Callable[[], dict] | None = None
        self._log_key: object = None  # the task's log of one state (Task.log_of_state)
        self._log_row: dict[str, float] = {}

    def attach_log(self, log: Callable[[], dict] | None) -> None:
        """Record ``log()`` (a dict of scalars) with every period's command, as the controller's
        log is recorded (a column it gives keeps its value over the task's): a policy's references
        and phases reach the log and the metrics. None detaches it. (An episode with a controller
        records the controller's log.)"""
        self._extra_log = log

    def task_log(self) -> dict[str, float]:
        """The task's log columns at the current state (:meth:`Task.log`): once per state when the
        task's ``log_of_state`` says they are of the state alone (an environment asks at the end of
        a period for its ``info``, the episode again when it records the next period's row). The
        same dict both times: read it, do not change it."""
        task, ph = self.task, self.physics
        if not task.log_of_state:
            return task.log(ph)
        if ph.state_id != self._log_key:
            self._log_key, self._log_row = ph.state_id, task.log(ph)
        return self._log_row

    # ------------------------------------------------------------------ reset / step
    def reset(self, seed: int | None = None, capacity: int = 1024):
        """A new episode: the task's initial state (``seed`` seeds ``numpy.random.default_rng``, the
        generator the task draws from), the controller reset on the first measurement, an empty log
        (``capacity`` rows to start with; it grows). Returns the observation (the task's)."""
        self.rng = np.random.default_rng(seed)
        self._log_key = None  # a new episode: its task's options may differ at the same state
        self.task.initialize_episode(self.physics, self.rng)
        self.physics.simulator.check_start(self.physics.q)  # a start in collision is refused
        self._meas = self.physics.measurement()
        self._termination: list[str] = []
        if self.controller is not None:
            try:
                self.controller.reset(self._meas)
            except SimulationError as exc:  # the controller's reset failed: the episode ends at once
                self.physics.error = exc
                self._termination = [exc.failure()]
        self._recorder = Recorder(self.physics.model, max(int(capacity), 1))
        return self.task.get_observation(self.physics)

    def _command(self, action, command=None) -> np.ndarray | None:
        ph = self.physics
        if command is not None:  # made by the caller (the task's before_step applied)
            checked = ph.check_command(command)
            if checked is None and ph.error is not None and ph.error.what == "command shape":
                ph.error = None  # the caller's mistake, not the episode's: nothing happened
                raise ValueError(
                    f"command: expected a command of shape ({ph.model.nv},): one generalised force per "
                    f"velocity (6 for the vehicle, then one per joint), got shape {np.shape(command)}"
                )
            return checked
        if action is None:
            if self.controller is None:
                raise ValueError("action: required (this episode has no controller)")
            try:
                tau = self.controller(cast(Measurement, self._meas))  # (set by reset)
            except SimulationError as exc:  # the controller failed (uvms.cli.common.CheckedController)
                ph.error = exc
                return None
        else:
            tau = self.task.before_step(action, ph)
            checked = ph.check_command(tau)
            if checked is None and ph.error is not None and ph.error.what == "command shape":
                ph.error = None  # the caller's mistake, not the episode's: nothing happened
                nv = ph.model.nv
                made = (
                    ""
                    if type(self.task).before_step is Task.before_step
                    else f"; {type(self.task).__name__}.before_step made a command of shape {np.shape(tau)} from it"
                )
                raise ValueError(
                    f"action: expected a command of shape ({nv},): one generalised force per velocity "
                    f"(6 for the vehicle, then one per joint), got shape {np.shape(action)}{made}"
                )
            return checked
        return ph.check_command(tau)

    def _record(self, tau) -> None:
        ph, rec = self.physics, cast(Recorder, self._recorder)  # (set by reset)
        k = ph.tick
        if k >= len(rec.t):
            _grow(rec, max(2 * len(rec.t), k + 1))
        source = self._extra_log if self.controller is None else self.controller.log
        if source is None:  # the task's columns (read here, never changed: a task may keep the dict)
            row = self.task_log()
        else:
            try:
                row = dict(source())
            except SimulationError as exc:  # the controller's log failed: the row keeps the state only
                ph.error, row = exc, {}
            for key, val in self.task_log().items():
                row.setdefault(key, val)
        sim = ph.simulator
        if sim.sensing is not None:  # the navigation's estimate and its error beside the truth
            row = {**row, **sim.sensing.log()}
        sim.ensure_kinematics(ph.q)  # the log's end-effector position: the measurement's kinematics
        rec.record(k, ph.t, ph.q, ph.v, tau, ph.f_W, sim.data, row)

    def step(self, action=None, observe: bool = True, *, command=None) -> StepOutcome:
        """One control period: the command (``action`` through the task's ``before_step``, or the
        controller's when ``action`` is None, or ``command`` as it is: one made by the caller) is
        logged with the current state and held over the period; then the observation, reward and
        termination at its end. ``observe=False`` leaves the observation (None) and the reward
        (NaN) to the caller (a vector of environments computes them for all its environments at
        once)."""
        tau, terminated, reasons = self.advance(action, command=command)
        ph = self.physics
        if not observe:
            return frozen(
                StepOutcome,
                observation=None,
                reward=math.nan,
                terminated=terminated,
                reasons=reasons,
                tau=tau,
                info={"t": ph.t},
            )
        return frozen(
            StepOutcome,
            observation=self.task.get_observation(ph) if ph.error is None else None,
            reward=float(self.task.get_reward(ph)),
            terminated=terminated,
            reasons=reasons,
            tau=tau,
            info={"t": ph.t},
        )

    def advance(self, action=None, *, command=None) -> tuple[np.ndarray, bool, list[str]]:
        """The period of :meth:`step` without its observation and reward: the command held (NaN
        when it was refused), whether the episode ended and why (what an environment's step
        takes, computing the observation and reward itself)."""
        if self._recorder is None:
            raise RuntimeError("Episode.step: call reset() first")
        if self._termination:
            raise RuntimeError(f"Episode.step: the episode has ended ({'; '.join(self._termination)}); call reset()")
        ph = self.physics
        tau = self._command(action, command)
        if tau is not None:
            self._record(tau)
            ph.step(tau)
        else:
            ph.clear_preset()  # the period is not taken
            tau = np.full(ph.model.nv, np.nan)
        if ph.error is None:
            self._meas = ph.measurement()
        terminated, reasons = self.task.get_termination(ph)
        if ph.error is not None and not terminated:  # the physics cannot go on, whatever the task says
            terminated, reasons = True, [ph.error.failure()]
        if terminated:
            self._termination = list(reasons)
        return tau, bool(terminated), list(reasons)

    @property
    def recorder(self) -> Recorder | None:
        """The log's :class:`uvms.sim.result.Recorder` (None before :meth:`reset`): a vector of
        environments writes the rows of all its episodes itself (uvms.envs.vector), the numbers
        :meth:`step` would record."""
        return self._recorder

    def log(self) -> TimeSeries:
        """The log so far (rows at the control rate)."""
        if self._recorder is None:
            raise RuntimeError("Episode.log: call reset() first")
        sim = self.physics.simulator
        return self._recorder.result(sim.dt, sim.control_rate)

    # ------------------------------------------------------------------ whole episodes
    def run(
        self, duration: float, progress: Callable[[float, float], None] | None = None, seed: int | None = None
    ) -> EpisodeResult:
        """Reset (``seed``), run the controller for ``duration`` s (or until the task ends the
        episode), and return the :class:`EpisodeResult`: the task's metrics and verdict."""
        if self.controller is None:
            raise ValueError("Episode.run: needs a controller (Episode(physics, task, controller))")
        if isinstance(duration, (bool, str)) or not (np.isfinite(duration) and duration > 0):
            raise ConfigError(f"duration: expected a positive time in s, got {duration!r}")
        ph = self.physics
        n_ticks = int(math.floor(duration * ph.simulator.control_rate + 1e-9))
        t0 = time.perf_counter()
        self.reset(seed, capacity=n_ticks + 1)
        if not self._termination:  # (a controller whose reset failed ends the episode at once)
            for _ in range(n_ticks):
                if self.advance(None)[1]:
                    break
                if progress is not None:
                    progress(ph.t, duration)
            else:  # the final row: the command at the end, recorded and not applied
                tau = self._command(None)
                if tau is not None:
                    self._record(tau)
                else:
                    self._termination = self.task.get_termination(ph)[1] or [cast(SimulationError, ph.error).failure()]
        wall = time.perf_counter() - t0
        return self.result(duration, wall)

    def result(self, duration: float, wall_time_s: float = float("nan")) -> EpisodeResult:
        """The :class:`EpisodeResult` of the episode so far: the task's metrics and verdict."""
        res = self.log()
        # every field given, built as uvms.sim.simulator.frozen builds them (dataclasses.replace's
        # field-by-field copy costs ~30 us an episode end on a cold cache): the same objects
        fields = dict(
            success=False,
            reasons=[],
            metrics={},
            result=res if len(res.t) else None,
            duration_s=float(duration),
            wall_time_s=wall_time_s,
            termination=list(self._termination),
            error=self.physics.error,
        )
        fields["metrics"] = dict(self.task.metrics(frozen(EpisodeResult, **fields)))
        success, reasons = self.task.verdict(frozen(EpisodeResult, **fields))
        fields.update(success=bool(success), reasons=list(reasons))
        return frozen(EpisodeResult, **fields)


def simulate(
    simulator: Simulator,
    controller,
    duration: float,
    q0=None,
    v0=None,
    progress: Callable[[float, float], None] | None = None,
) -> TimeSeries:
    """The log of ``controller`` run for ``duration`` s from ``q0``, ``v0`` on ``simulator``: the
    episode ``Episode(simulator, StartAt(q0, v0), controller).run(duration)``'s log. A failure
    (a divergence, a bad command) raises its :class:`uvms.SimulationError`, the log up to it in the
    error's ``result``."""
    out = Episode(simulator, StartAt(q0, v0), controller).run(duration, progress=progress)
    if out.error is not None:
        out.error.result = out.result
        raise out.error
    assert out.result is not None  # (an episode that did not fail recorded its final row)
    return out.result


def _grow(rec: Recorder, n: int) -> None:
    """Room for ``n`` rows in ``rec`` (the recorded rows kept)."""
    for name in ("t", "q", "v", "tau", "f", "p_ee"):
        a = getattr(rec, name)
        b = np.zeros((n,) + a.shape[1:])
        b[: len(a)] = a
        setattr(rec, name, b)
    for key, a in rec.extra.items():
        b = np.full(n, np.nan)
        b[: len(a)] = a
        rec.extra[key] = b
