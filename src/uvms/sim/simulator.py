"""Fixed-step simulation of the UVMS plant with a sampled (zero-order-hold) controller.

The plant is integrated with RK4 at ``dt`` (default 1 ms); the controller runs every
``1 / control_rate`` s (default 10 Hz) and its command is held in between. The contact with the
environment is a compliant frictionless plane (paper Eq. 3). The state is checked after every
control period: a NaN, an Inf or a speed above ``max_speed`` stops the run with
:class:`uvms.SimulationError`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Protocol

import numpy as np

from uvms.dynamics import kernels as K
from uvms.errors import ConfigError, SimulationError
from uvms.sim.result import Result


@dataclass(frozen=True)
class PlaneContact:
    """A compliant frictionless plane: F = Ke * penetration along the normal (paper Eq. 3).

    ``normal_W`` points into the object, the direction in which the end-effector pushes.
    ``damping`` (N s/m) is optional contact damping; the force never pulls.
    """

    point_W: tuple[float, float, float]
    normal_W: tuple[float, float, float] = (1.0, 0.0, 0.0)
    stiffness: float = 1e3
    damping: float = 0.0

    def __post_init__(self):
        p = np.asarray(self.point_W, dtype=float)
        n = np.asarray(self.normal_W, dtype=float)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ConfigError(f"contact point_W: expected 3 finite numbers (m), got {self.point_W!r}")
        if n.shape != (3,) or not np.all(np.isfinite(n)) or np.linalg.norm(n) == 0:
            raise ConfigError(f"contact normal_W: expected a non-zero 3-vector, got {self.normal_W!r}")
        if not (np.isfinite(self.stiffness) and self.stiffness > 0):
            raise ConfigError(f"contact stiffness: expected a positive value in N/m, got {self.stiffness!r}")
        if not (np.isfinite(self.damping) and self.damping >= 0):
            raise ConfigError(f"contact damping: expected a value >= 0 in N s/m, got {self.damping!r}")

    def array(self) -> np.ndarray:
        n = np.asarray(self.normal_W, dtype=float)
        n = n / np.linalg.norm(n)
        C = np.zeros(K.C_N)
        C[K.C_ON] = 1.0
        C[K.C_PX:K.C_PZ + 1] = self.point_W
        C[K.C_NX:K.C_NZ + 1] = n
        C[K.C_KE] = self.stiffness
        C[K.C_KD] = self.damping
        return C


@dataclass(frozen=True)
class ThrusterLag:
    """Thruster response of the vehicle's generalised force, at the control rate.

    The defaults are Nessie's: its thrusters, seen at 10 Hz, behave like a first-order low-pass at
    0.55 Hz after a one-sample delay (the lab's vehicle stack; ../shared/reference/PARAMETERS.md).
    A scenario's ``thruster_lag: true`` takes the model file's ``actuation.thruster_response``.
    The paper leaves the thruster model out (its Sec. 5); this is an option to test that
    simplification.
    Applied per control period: tau_k = a tau_{k-1} + (1 - a) u_{k-d}, a = exp(-2 pi f_c T).
    """

    cutoff_hz: float = 0.55
    delay_ticks: int = 1

    def __post_init__(self):
        if not (np.isfinite(self.cutoff_hz) and self.cutoff_hz > 0):
            raise ConfigError(f"thruster cutoff_hz: expected a positive frequency in Hz, got {self.cutoff_hz!r}")
        if not (isinstance(self.delay_ticks, int) and self.delay_ticks >= 0):
            raise ConfigError(f"thruster delay_ticks: expected a whole number >= 0, got {self.delay_ticks!r}")


@dataclass(frozen=True)
class Measurement:
    """What the controller sees at a control tick (all SI).

    ``q``/``v`` follow the model layout: vehicle pose from navigation (p_WB NED, quaternion
    x, y, z, w), body velocities (v_B, omega_B), joint encoders and rates. ``wrench_E`` is the
    wrist force/torque sensor: the force the environment exerts on the end-effector, in the
    end-effector frame E, [f (3), n (3)]. With sensing on (``Simulator(..., sensing=...)``),
    ``q``, ``v`` and ``wrench_E`` are the navigation's estimate and ``readings`` the sensor
    readings that arrived since the last tick, each with its time stamp (uvms.sensing.Reading).
    """

    t: float
    q: np.ndarray
    v: np.ndarray
    wrench_E: np.ndarray
    readings: tuple = ()


class Controller(Protocol):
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
    raise TypeError(f"controller: expected a Controller (reset, __call__, log) or a function f(meas) -> tau, "
                    f"got {type(controller).__name__}")


class ZeroController:
    """Commands nothing: the UVMS drifts under its own restoring and hydrodynamic forces."""

    def __init__(self, nv: int):
        self.nv = nv

    def reset(self, meas: Measurement) -> None:
        pass

    def __call__(self, meas: Measurement) -> np.ndarray:
        return np.zeros(self.nv)

    def log(self) -> dict[str, float]:
        return {}


@dataclass
class Simulator:
    """Plant simulator: ``Simulator(model, dt=1e-3, control_rate=10.0, contact=None)``.

    ``max_speed`` bounds every generalised velocity (m/s, rad/s); beyond it the state is
    considered to have blown up.
    """

    model: object
    dt: float = 1e-3
    control_rate: float = 10.0
    contact: PlaneContact | None = None
    max_speed: float = 100.0
    thrusters: ThrusterLag | None = None
    sensing: object = None  # uvms.sensing.Sensing: the controller sees its estimate (docs/sensing.md); None: the truth
    _data: object = field(default=None, init=False, repr=False)

    def __post_init__(self):
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise ConfigError(f"dt: expected a positive physics step in s, got {self.dt!r}")
        if not (np.isfinite(self.control_rate) and self.control_rate > 0):
            raise ConfigError(f"control_rate: expected a positive rate in Hz, got {self.control_rate!r}")
        n = (1.0 / self.control_rate) / self.dt
        if abs(n - round(n)) > 1e-6 or round(n) < 1:
            raise ConfigError(
                f"control_rate: the control period 1/{self.control_rate} s must be a whole number "
                f"of physics steps dt = {self.dt} s"
            )
        self.substeps = int(round(n))
        self._data = self.model.create_data()
        self._C = self.contact.array() if self.contact is not None else np.zeros(K.C_N)

    # ------------------------------------------------------------------ pieces
    def sense(self, t: float, q: np.ndarray, v: np.ndarray, f_W: np.ndarray) -> Measurement:
        """Sensor readings of the true state. The wrist sensor reads in the end-effector frame."""
        P, W = self._data.P, self._data.W
        K.kinematics(P, W, q)
        R_WE = W.Rw[self.model.ee_body] @ self.model.R_ee
        if self.sensing is not None:
            return self.sensing.measure(t, q, v, f_W, R_WE)
        wrench = np.zeros(6)
        wrench[:3] = R_WE.T @ f_W
        return Measurement(t=t, q=q.copy(), v=v.copy(), wrench_E=wrench)

    def step(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, t: float = 0.0) -> np.ndarray:
        """Advance (q, v) in place by one control period with the held command ``tau``.

        Returns the contact force on the end-effector (world frame) at the end of the period.
        """
        f_W = np.zeros(3)
        rc = K.rk4_steps(self._data.P, self._data.W, self._C, q, v, tau, self.dt, self.substeps, f_W,
                         self.max_speed)
        if rc != 0:
            k = abs(rc) - 1
            ts = t + (k + 1) * self.dt
            if rc < 0:
                raise SimulationError(f"simulation diverged at t = {ts:.3f} s: mass matrix not positive definite",
                                      time_s=ts, what="mass matrix")
            what = _what_diverged(q, v, self.max_speed)
            raise SimulationError(f"simulation diverged at t = {ts:.3f} s: {what}", time_s=ts, what=what)
        return f_W

    # ------------------------------------------------------------------ runs
    def run(
        self,
        controller,
        duration: float,
        q0: np.ndarray | None = None,
        v0: np.ndarray | None = None,
        progress: Callable[[float, float], None] | None = None,
    ) -> Result:
        """Simulate ``duration`` seconds and return the log sampled at the control rate."""
        model = self.model
        controller = as_controller(controller)
        if not (np.isfinite(duration) and duration > 0):
            raise ConfigError(f"duration: expected a positive time in s, got {duration!r}")
        from uvms.dynamics.api import _arr, _q

        q = model.neutral() if q0 is None else _q(model, q0, "q0").copy()  # ValueError naming q0 / v0 and the index
        v = np.zeros(model.nv) if v0 is None else _arr("v0", v0, model.nv).copy()
        q[3:7] /= np.linalg.norm(q[3:7])
        n_ticks = int(math.floor(duration * self.control_rate + 1e-9))
        period = 1.0 / self.control_rate
        log = _Log(model, n_ticks + 1)
        f_W = _initial_contact(self, q, v)
        meas = self.sense(0.0, q, v, f_W)
        controller.reset(meas)
        if self.thrusters is not None:
            a = math.exp(-2.0 * math.pi * self.thrusters.cutoff_hz * period)
            pending = [np.zeros(6) for _ in range(self.thrusters.delay_ticks)]
            applied = np.zeros(6)
        for k in range(n_ticks + 1):
            t = k * period
            tau = np.asarray(controller(meas), dtype=float)
            if tau.shape != (model.nv,):
                raise SimulationError(f"controller returned a command of shape {tau.shape}, expected ({model.nv},)",
                                      time_s=t, what="command shape")
            if not np.all(np.isfinite(tau)):
                j = int(np.flatnonzero(~np.isfinite(tau))[0])
                raise SimulationError(f"non-finite command tau[{j}] = {tau[j]} at t = {t:.3f} s",
                                      time_s=t, what=f"command tau[{j}]")
            extra = controller.log()
            if self.sensing is not None:  # the estimate and its error beside the truth
                extra = {**extra, **self.sensing.log()}
            log.record(k, t, q, v, tau, f_W, self._data, extra)
            if k == n_ticks:
                break
            if self.thrusters is not None:  # the vehicle gets the lagged, delayed command
                pending.append(tau[:6].copy())
                applied = a * applied + (1.0 - a) * pending.pop(0)
                tau = tau.copy()
                tau[:6] = applied
            try:
                f_W = self.step(q, v, tau, t)
            except SimulationError as exc:
                exc.result = log.result(self.dt, self.control_rate)  # the log up to the failure
                raise
            meas = self.sense(t + period, q, v, f_W)
            if progress is not None:
                progress(t + period, duration)
        return log.result(self.dt, self.control_rate)


def _initial_contact(sim: Simulator, q, v) -> np.ndarray:
    P, W = sim._data.P, sim._data.W
    K.kinematics(P, W, q)
    K.velocities(P, W, v)
    pe, ve, f = np.zeros(3), np.zeros(3), np.zeros(3)
    K.ee_state(P, W, v, pe, ve)
    K.contact_force(sim._C, pe, ve, f)
    return f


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


class _Log:
    """Pre-allocated log of one run at the control rate."""

    def __init__(self, model, n: int):
        self.model = model
        self.t = np.zeros(n)
        self.q = np.zeros((n, model.nq))
        self.v = np.zeros((n, model.nv))
        self.tau = np.zeros((n, model.nv))
        self.f = np.zeros((n, 3))
        self.p_ee = np.zeros((n, 3))
        self.extra: dict[str, np.ndarray] = {}
        self.n = 0
        self.ie, self.r_ee = model.ee_body, np.asarray(model.p_ee, dtype=float)

    def record(self, k, t, q, v, tau, f_W, data, extra):
        """Row k; ``data`` holds the kinematics at q (Simulator.sense computed them)."""
        self.t[k], self.q[k], self.v[k], self.tau[k], self.f[k] = t, q, v, tau, f_W
        W = data.W
        self.p_ee[k] = W.pw[self.ie] + W.Rw[self.ie] @ self.r_ee
        cols = self.extra
        for key, val in extra.items():
            arr = cols.get(key)
            if arr is None:
                arr = cols[key] = np.full(len(self.t), np.nan)
            arr[k] = val
        self.n = k + 1

    def result(self, dt, control_rate) -> Result:
        n = self.n
        return Result(
            model_name=self.model.name,
            joint_names=self.model.joint_names,
            t=self.t[:n], q=self.q[:n], v=self.v[:n], tau=self.tau[:n], f_contact_W=self.f[:n],
            p_WE=self.p_ee[:n], extra={k: a[:n] for k, a in self.extra.items()},
            dt=dt, control_rate=control_rate,
        )
