"""Fixed-step simulation of the UVMS plant with a sampled (zero-order-hold) controller.

The plant is integrated with RK4 at ``dt`` (default 1 ms); the controller runs every
``1 / control_rate`` s (default 10 Hz) and its command is held in between. The contact with the
environment is compliant (paper Eq. 3), frictionless unless an object has ``friction``: one or
several objects of :mod:`uvms.sim.contact` (plane, cylinder, sphere), their forces summed. The
contacts' friction state (anchor, stick or slip) lives in the simulator's contact array
(:attr:`Simulator.contact_state`), carried from one :meth:`Simulator.step` to the next and cleared
by :meth:`Simulator.initial_contact` at the start of an episode. The state is checked after every
control period: a NaN, an Inf or a speed above ``max_speed`` stops the run with
:class:`uvms.SimulationError`.

:class:`Simulator` is the low-level stepping API: one control period at a time (:meth:`Simulator.step`),
the sensors' reading (:meth:`Simulator.sense`) and the workspace (``data``). The loop that runs a whole
episode with a controller is :class:`uvms.Episode` (its :class:`uvms.episode.Physics` holds a simulator
and the state), the one loop of ``uvms run``, the demo, the sweeps and the environments.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from uvms.dynamics import kernels as K
from uvms.dynamics.fastcall import Entry, bind, f64, is_f64
from uvms.dynamics.params import with_bodies
from uvms.errors import ConfigError, SimulationError, plain
from uvms.rotations import cross3
from uvms.sim.contact import PlaneContact, contact_array  # noqa: F401 (PlaneContact: its former home)
from uvms.validate import is_f64_vector

if TYPE_CHECKING:
    from uvms.dynamics.data import Data
    from uvms.model import Model


@dataclass(frozen=True)
class ThrusterLag:
    """Thruster response of the vehicle's generalised force, at the control rate.

    ``cutoff_hz`` is the first-order low-pass's cutoff, Hz; ``delay_ticks`` the whole control
    periods of pure delay before it (default none). A robot's own response is in its model file
    (``actuation.thruster_response``): :meth:`of_model` reads it, and a scenario's
    ``thruster_lag: true`` takes it. The paper leaves the thruster model out (its Sec. 5); this is
    an option to test that simplification.
    Applied per control period: tau_k = a tau_{k-1} + (1 - a) u_{k-d}, a = exp(-2 pi f_c T).
    """

    cutoff_hz: float
    delay_ticks: int = 0

    @classmethod
    def of_model(cls, model, control_rate: float) -> ThrusterLag:
        """The model's own thruster response (its file's ``actuation.thruster_response``) at the
        control rate ``control_rate`` (Hz): the delay in whole control periods."""
        r = getattr(model, "thruster_response", None)
        if r is None or r.cutoff_hz is None:
            raise ConfigError(
                f"thruster_lag: model {model.name!r} gives no thruster response (its model file lacks "
                "actuation.thruster_response with a cutoff_hz, docs/model-files.md)"
            )
        return cls(cutoff_hz=float(r.cutoff_hz), delay_ticks=int(round(float(r.delay_s) * control_rate)))

    def __post_init__(self):
        if not (np.isfinite(self.cutoff_hz) and self.cutoff_hz > 0):
            raise ConfigError(f"thruster cutoff_hz: expected a positive frequency in Hz, got {plain(self.cutoff_hz)}")
        if not (isinstance(self.delay_ticks, int) and self.delay_ticks >= 0):
            raise ConfigError(f"thruster delay_ticks: expected a whole number >= 0, got {plain(self.delay_ticks)}")

    def start(self, period: float) -> _LagState:
        """The response at rest, for a control loop of ``period`` s: ``.apply(tau)`` gives the
        command with its vehicle part lagged and delayed (a copy), one call per control period."""
        return _LagState(math.exp(-2.0 * math.pi * self.cutoff_hz * period), self.delay_ticks)


# The kinematics for the episode core and the tasks, through the compiled overload
# (uvms.dynamics.fastcall.Entry: numba's type resolution of the P and W named tuples costs ~20 us a
# call, more than the kinematics themselves); any other q goes through the dispatcher, which gives
# the same numbers. (Simulator.sense uses it too; Simulator.step binds rk4_steps with uvms.dynamics.fastcall.bind.)
_KINEMATICS = Entry(K.kinematics, by_model=True)


def kinematics(data, q) -> None:
    """``kernels.kinematics`` on ``data`` at ``q`` (the compiled entry for a float64 C-contiguous ``q``)."""
    if is_f64_vector(q, data.W.tq.shape[0] + 1):
        _KINEMATICS.call(data.P, data.W, q)
    else:
        K.kinematics(data.P, data.W, q)


class _LagState:
    def __init__(self, a: float, delay_ticks: int):
        self.a = a
        self.pending = [np.zeros(6) for _ in range(delay_ticks)]
        self.applied = np.zeros(6)

    def apply(self, tau: np.ndarray) -> np.ndarray:
        self.pending.append(tau[:6].copy())
        self.applied = self.a * self.applied + (1.0 - self.a) * self.pending.pop(0)
        tau = tau.copy()
        tau[:6] = self.applied
        return tau


_F64 = np.dtype(np.float64)


def checked_command(tau, nv: int, t: float) -> np.ndarray:
    """A controller's command as a float array of shape (nv,), every entry finite; else a
    :class:`uvms.SimulationError` naming the shape or the entry and the time. A float64 array
    is checked as it is (np.asarray would return it unchanged, at a call's cost)."""
    if type(tau) is not np.ndarray or tau.dtype is not _F64:
        tau = np.asarray(tau, dtype=float)
    if tau.shape != (nv,):
        raise SimulationError(
            f"controller returned a command of shape {tau.shape}, expected ({nv},)", time_s=t, what="command shape"
        )
    if not math.isfinite(tau @ tau) and not np.all(np.isfinite(tau)):  # a NaN or Inf makes tau.tau one
        j = int(np.flatnonzero(~np.isfinite(tau))[0])
        raise SimulationError(
            f"non-finite command tau[{j}] = {tau[j]} at t = {t:.3f} s", time_s=t, what=f"command tau[{j}]"
        )
    return tau


@dataclass(frozen=True)
class Measurement:
    """What the controller sees at a control tick (all SI).

    ``q``/``v`` follow the model layout: vehicle pose from navigation (p_WB NED, quaternion
    x, y, z, w), body velocities (v_B, omega_B), joint encoders and rates. ``wrench_E`` is the
    wrist force/torque sensor: the wrench the environment exerts on the end-effector, in the
    end-effector frame E's axes, [f (3), n (3)]: the contact force (normal and friction) and its
    torque about the sensor's origin, the origin of the end-effector's body (the wrist; the
    force acts at the tool point, ``Model.p_ee`` from there). With sensing on (``Simulator(..., sensing=...)``),
    ``q``, ``v`` and ``wrench_E`` are the navigation's estimate and ``readings`` the sensor
    readings that arrived since the last tick, each with its time stamp (uvms.sensing.Reading),
    and ``q_odom``/``v_odom`` the same with the vehicle from the navigation's odometry (REP 105:
    no absolute position fixes; continuous, drifting slowly; None without sensing), and
    ``dvl_age_s`` the seconds since the last DVL velocity the navigation took (None without
    sensing; the controllers' fallback, docs/sensing.md).
    """

    t: float
    q: np.ndarray
    v: np.ndarray
    wrench_E: np.ndarray
    readings: tuple = ()
    q_odom: np.ndarray | None = None
    v_odom: np.ndarray | None = None
    dvl_age_s: float | None = None


_NO_FORCE = np.zeros(3).tobytes()


def frozen(cls, **fields):
    """``cls(**fields)`` of a frozen dataclass with every field given (its defaults are not
    applied), without the generated ``__init__``'s ``object.__setattr__`` per field (~0.5 us a
    Measurement, once per control period): the same object, equal and as immutable."""
    obj = object.__new__(cls)
    obj.__dict__.update(fields)
    return obj


class Controller(Protocol):
    """What an episode calls at each control tick: ``reset(meas)`` once at the start,
    ``controller(meas) -> tau`` (the generalised command, nv) at each tick, and ``log()`` for the
    scalars to record. A plain function ``f(meas) -> tau`` is wrapped by :func:`as_controller`."""

    def reset(self, meas: Measurement) -> None: ...

    def __call__(self, meas: Measurement) -> np.ndarray:
        """Return the generalised command tau (nv) held until the next tick."""

    def log(self) -> dict[str, float]:
        """Scalars to record at this tick (references, phase, sliding variables...)."""


class _FunctionController:
    """A plain function ``f(meas) -> tau`` (or an object with ``__call__`` only) as a Controller:
    the missing ``reset`` and ``log`` do nothing."""

    def __init__(self, f):
        self.f = f
        self._reset = getattr(f, "reset", None)
        self._log = getattr(f, "log", None)

    def reset(self, meas: Measurement) -> None:
        if self._reset is not None:
            self._reset(meas)

    def __call__(self, meas: Measurement) -> np.ndarray:
        return self.f(meas)

    def log(self) -> dict[str, float]:
        return self._log() if self._log is not None else {}


def as_controller(controller) -> Controller:
    """``controller`` as a :class:`Controller`: a full one unchanged, a function ``f(meas) -> tau``
    wrapped with no-op ``reset`` and ``log``; anything else is a ``TypeError`` naming the argument."""
    if all(callable(getattr(controller, m, None)) for m in ("reset", "__call__", "log")):
        return controller
    if callable(controller):
        return _FunctionController(controller)
    raise TypeError(
        f"controller: expected a Controller (reset, __call__, log) or a function f(meas) -> tau, "
        f"got {type(controller).__name__}"
    )


def _real(x) -> bool:
    """A number a time or a rate can be: a real number, not True/False nor a string."""
    return isinstance(x, numbers.Real) and not isinstance(x, (bool, np.bool_))


class ZeroController:
    """Commands nothing: the UVMS drifts under its own restoring and hydrodynamic forces.
    ``nv``: the model's number of velocities (``model.nv``: 6 for the vehicle, one per joint)."""

    def __init__(self, nv: int):
        if isinstance(nv, bool) or not isinstance(nv, (int, np.integer)) or nv < 6:
            raise ValueError(
                f"nv: expected the model's number of velocities, a whole number >= 6 (model.nv: 6 "
                f"for the vehicle, one per joint), got {nv!r}"
            )
        self.nv = int(nv)

    def reset(self, meas: Measurement) -> None:
        """Nothing to reset."""
        pass

    def __call__(self, meas: Measurement) -> np.ndarray:
        return np.zeros(self.nv)

    def log(self) -> dict[str, float]:
        """Nothing to record."""
        return {}


@dataclass
class Simulator:
    """Plant simulator: ``Simulator(model, dt=1e-3, control_rate=10.0, contact=None)``.

    ``contact`` is None, one object of :mod:`uvms.sim.contact` (``PlaneContact``,
    ``CylinderContact``, ``SphereContact``) or a sequence of them; the wrist force is the sum of
    their forces.

    ``max_speed`` bounds every generalised velocity (m/s, rad/s); beyond it the state is
    considered to have blown up.

    ``data`` is the workspace (a :class:`uvms.dynamics.data.Data` of the model): it holds the
    kinematics of the last :meth:`sense` (``data.kinematics_of`` says of which configuration) and
    is overwritten by every :meth:`step`. It may be replaced by another workspace of the same model
    (:meth:`uvms.episode.Physics.share_workspace`). A whole episode is :class:`uvms.Episode`'s:
    ``Episode(simulator, task, controller).run(duration)``, or :func:`uvms.simulate` for the log alone.
    """

    model: Model
    dt: float = 1e-3
    control_rate: float = 10.0
    contact: object = None  # None, a contact object or a sequence of them
    max_speed: float = 100.0
    thrusters: ThrusterLag | None = None
    sensing: Any = None  # uvms.sensing.Sensing: the controller sees its estimate (docs/sensing.md); None: the truth
    # every link's collision shapes touch the objects too (docs/contact.md, "Whole-body contact");
    # False (the default), or a model without collision shapes: the end-effector point alone
    whole_body: bool = False
    data: Data = field(init=False, repr=False)

    def __post_init__(self):
        self.model.require_dynamics("simulation")  # one line for a kinematic description (no inertials)
        if not (_real(self.dt) and np.isfinite(self.dt) and self.dt > 0):
            raise ConfigError(f"dt: expected a positive physics step in s, got {plain(self.dt)}")
        if not (_real(self.control_rate) and np.isfinite(self.control_rate) and self.control_rate > 0):
            raise ConfigError(f"control_rate: expected a positive rate in Hz, got {plain(self.control_rate)}")
        n = (1.0 / self.control_rate) / self.dt
        if abs(n - round(n)) > 1e-6 or round(n) < 1:
            raise ConfigError(
                f"control_rate: the control period 1/{self.control_rate} s must be a whole number "
                f"of physics steps dt = {self.dt} s"
            )
        self.substeps = int(round(n))
        self.data = self.model.create_data()
        if not isinstance(self.whole_body, bool):
            raise ConfigError(f"whole_body: expected True or False, got {plain(self.whole_body)}")
        ns = len(getattr(self.model, "collision", ())) if self.whole_body else 0
        # (objects, K.C_N), one row per object; with whole-body contact, a pair row per shape and object
        self._C = contact_array(self.contact, shapes=ns)
        # with pair rows, the step's kernel model is of its own type, whose step compiles the shapes' code
        # (without shapes there are none: no kernel to load for it)
        self._bodies = bool(ns) and K.pair_layout(self._C, ns)[1]
        # the physics kernel of every period, bound to its argument types at the first call
        # (uvms.dynamics.fastcall), and the end-effector frame's indices
        self._rk4 = None
        self._ee_body, self._R_ee = int(self.model.ee_body), self.model.R_ee
        # the current's slow variation (uvms.dynamics.sea.GaussMarkov), one realisation per simulator
        sea = getattr(self.model, "sea", None)
        self._gm = sea.current_variation.process() if sea is not None and sea.current_variation is not None else None
        # the tool point seen from the F/T sensor's origin (the end-effector body's), in E's axes
        self._r_E = self._R_ee.T @ np.asarray(self.model.p_ee, dtype=float)

    # ------------------------------------------------------------------ pieces
    def sense(self, t: float, q: np.ndarray, v: np.ndarray, f_W: np.ndarray) -> Measurement:
        """Sensor readings of the true state. The wrist sensor reads in the end-effector frame."""
        W = self.data.W
        kinematics(self.data, q)
        self.data.kinematics_of = q.tobytes()  # (uvms.dynamics.data.Data.kinematics_of)
        if self.sensing is not None:
            return self.sensing.measure(t, q, v, f_W, W.Rw[self._ee_body] @ self._R_ee)
        wrench = np.zeros(6)
        # no contact (+0.0) on a finite state: the rotated force is +0.0 whatever the rotation (a
        # matrix product adds its terms to +0.0), so neither product is needed for the same numbers
        if not (type(f_W) is np.ndarray and f_W.tobytes() == _NO_FORCE and math.isfinite(q.dot(q))):
            wrench[:3] = (W.Rw[self._ee_body] @ self._R_ee).T @ f_W
            wrench[3:] = cross3(self._r_E, wrench[:3])  # about the sensor's origin
        return frozen(
            Measurement,
            t=t,
            q=q.copy(),
            v=v.copy(),
            wrench_E=wrench,
            readings=(),
            q_odom=None,
            v_odom=None,
            dvl_age_s=None,
        )

    def ensure_kinematics(self, q: np.ndarray) -> None:
        """The kinematics of ``q`` in ``data`` (what the log's end-effector position is read
        from): computed again unless the last :meth:`sense` was of this very configuration and
        nothing has stepped since."""
        data = self.data
        if data.kinematics_of is None or data.kinematics_of != q.tobytes():
            kinematics(data, q)
            data.kinematics_of = q.tobytes()

    def step(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, t: float | None = None) -> np.ndarray:
        """Advance (q, v) in place by one control period with the held command ``tau``, from
        time ``t`` (s; the water's clock, for waves: default, where the last step ended).

        Returns the contact force on the end-effector (world frame) at the end of the period.
        """
        f_W = np.zeros(3)
        data = self.data
        data.kinematics_of = None  # the RK4 stages overwrite data's kinematics
        flow = data.W.scr[K.F_ROW]  # the water's clock (waves) and slow current, kernels.F_*
        if t is None:
            t = float(flow[K.F_T0])
        flow[K.F_T0] = t
        if self._gm is not None:
            flow[K.F_GX : K.F_GZ + 1] = self._gm.value(int(round(t * self.control_rate)), 1.0 / self.control_rate)
        steps = K.RK4Step(float(self.dt), self.substeps, float(self.max_speed))
        P = with_bodies(data.P) if self._bodies else data.P
        args = (P, data.W, self._C, (q, v), f64(tau), steps, f_W)
        if self._rk4 is None:
            self._rk4 = bind(K.rk4_steps, *args)
        # q and v are advanced in place: the bound kernel only for float64 C arrays (else numba's dispatcher)
        rc = (self._rk4 if is_f64(q) and is_f64(v) else K.rk4_steps)(*args)
        if rc != 0:
            k = abs(rc) - 1
            ts = t + (k + 1) * self.dt
            if rc < 0:
                raise SimulationError(
                    f"simulation diverged at t = {ts:.3f} s: mass matrix not positive definite",
                    time_s=ts,
                    what="mass matrix",
                )
            what = _what_diverged(q, v, self.max_speed)
            raise SimulationError(f"simulation diverged at t = {ts:.3f} s: {what}", time_s=ts, what=what)
        return f_W

    @property
    def contact_state(self) -> np.ndarray:
        """The contacts' friction state (anchor, stick or slip), one row per object: columns
        ``uvms.dynamics.kernels.C_AX:C_MODE + 1`` of the contact array, a view (what a batched step
        carries from and back to this simulator, :class:`uvms.sim.batch.BatchPhysics`)."""
        return self._C[:, K.C_AX : K.C_MODE + 1]

    def set_contact_state(self, rows) -> None:
        """Set :attr:`contact_state` from ``rows`` (its first rows: a batch pads to its largest
        number of objects)."""
        C = self._C
        C[:, K.C_AX : K.C_MODE + 1] = rows[: C.shape[0]]

    def initial_contact(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The contact force at the start of an episode, at (q, v); the friction state cleared (no
        object touched yet: an anchor is set where the first step finds the point in contact)."""
        K.reset_friction(self._C)
        P, W = self.data.P, self.data.W
        self.ensure_kinematics(q)  # (and the simulator knows whose kinematics its data now holds)
        K.velocities(P, W, v)
        pe, ve, f = np.zeros(3), np.zeros(3), np.zeros(3)
        K.ee_state(P, W, v, pe, ve)
        K.contact_force(self._C, pe, ve, f)
        return f

    def check_start(self, q: np.ndarray) -> None:
        """Refuse a start in collision (ConfigError, one line naming the body and the object): a
        body but the end-effector's inside an object at ``q`` (with whole-body contact)."""
        if not self.whole_body_on:
            return
        self.ensure_kinematics(q)
        inside = self.collisions_at()
        if inside:
            body, obj, d = inside[0]
            raise ConfigError(
                f"the run starts in collision: body '{body}' is {d * 1e3:.1f} mm inside object {obj} "
                f"({_object_name(self._C, obj)}); start clear of every object"
            )

    @property
    def whole_body_on(self) -> bool:
        """Whether every link's collision shapes touch the objects (the contact array has pair rows)."""
        return self._bodies

    def collisions_at(self) -> list[tuple[str, int, float]]:
        """(body, object index, penetration m) of every body but the end-effector's whose collision
        shapes are inside an object, at the kinematics in ``data``, deepest first ([] without
        whole-body contact)."""
        if not self.whole_body_on:
            return []
        model = self.model
        n, _ = K.pair_layout(self._C, len(model.collision))
        D = np.zeros((len(model.collision), n))
        K.shape_depths(self.data.P, self.data.W, self._C, D)
        worst: dict[tuple[str, int], float] = {}
        for sh, row in zip(model.collision, D):
            if sh.body == model.ee_body:
                continue
            for o, d in enumerate(row):
                if d > 0.0:
                    key = (model.body_names[sh.body], o)
                    worst[key] = max(worst.get(key, 0.0), float(d))
        return sorted(((b, o, d) for (b, o), d in worst.items()), key=lambda x: -x[2])

    def collisions(self) -> list[dict]:
        """The record of whole-body contact since the episode began: per body but the
        end-effector's and object touched, ``body``, ``object`` (its index), ``first_time_s`` (the
        start of the first step in contact) and ``peak_force_n`` (the largest contact force of its
        shapes at a step's start), in order of first contact ([] without whole-body contact)."""
        if not self.whole_body_on:
            return []
        model, C = self.model, self._C
        n, _ = K.pair_layout(C, len(model.collision))
        seen: dict[tuple[str, int], dict] = {}
        for s, sh in enumerate(model.collision):
            if sh.body == model.ee_body:
                continue
            for o in range(n):
                r = C[n + s * n + o]
                if r[K.C_HIT] == 0.0:
                    continue
                key = (model.body_names[sh.body], o)
                e = seen.setdefault(key, {"body": key[0], "object": o, "first_time_s": math.inf, "peak_force_n": 0.0})
                e["first_time_s"] = min(e["first_time_s"], float(r[K.C_T1]))
                e["peak_force_n"] = max(e["peak_force_n"], float(r[K.C_PEAK]))
        return sorted(seen.values(), key=lambda e: (e["first_time_s"], e["body"], e["object"]))


def _object_name(C: np.ndarray, o: int) -> str:
    return {K.CT_PLANE: "a plane", K.CT_SPHERE: "a sphere", K.CT_CYLINDER: "a cylinder"}.get(int(C[o, K.C_TYPE]), "?")


def _what_diverged(q, v, max_speed) -> str:
    for i, x in enumerate(q):
        if not math.isfinite(x):
            return f"state q[{i}] = {x}"
    for i, x in enumerate(v):
        if not math.isfinite(x):
            return f"state v[{i}] = {x}"
        if abs(x) > max_speed:
            return f"state v[{i}] = {x:.3g} exceeds {max_speed:g} (blow-up)"
    return "state left the admissible set"
