"""Thrusters as the vehicle's actuators (an option): geometry, allocation and response.

The controllers command a generalised vehicle force tau_v = [X, Y, Z, K, M, N] (body frame,
about the vehicle frame's origin). Real thrusters deliver ``tau_v = B u``, with ``u`` the thrusts
(N), each within ``[-u_max, u_max]``; ``B``'s column k is ``[d_k; r_k x d_k]`` for a thruster at
``r_k`` pushing along the unit vector ``d_k``. The achievable generalised forces are the polytope
``{B u : |u| <= u_max}``, not the box of ``model.vehicle_force_limits``.

Allocation (:class:`ThrusterSet.allocate`) is constrained least squares, SciPy's ``lsq_linear``
(bounded-variable least squares): ``min |B u - tau_v|`` over the thrust bounds, the smallest-norm
solution among exact ones (a tiny Tikhonov term). A command inside the polytope is met exactly
(residual ~1e-12); outside, the solver's best thrusts and the residual are returned (and logged by
:class:`ThrusterActuation`).

Response: each thruster follows its command through a pure delay of d control periods and a
first-order lag at the cut-off f_c, per control period T:
u_k = a u_(k-1) + (1 - a) u_cmd,(k-d), a = exp(-2 pi f_c T) (exact for a command held over the
period: at the ticks, a step gives the continuous lag's 1 - exp(-2 pi f_c t)). f_c and the delay
are the model's (its model file's ``actuation.thruster_response``: Nessie's 0.55 Hz after 0.1 s,
vehicle_core, docs/sources.md; the BlueROV2 Heavy's T200s 3.98 Hz, no delay); a model file
without it gives thrusters that follow their command at once (a = 0, d = 0), the paper's
actuators. d = round(delay_s / T).

Geometry data: the model file's ``actuation.thrusters`` list (name, ``xyz`` and ``direction`` in
the body frame FRD, ``max_forward`` and ``max_reverse`` in N, with their source: docs/model-files.md),
``model.thrusters`` once loaded; :func:`thruster_set` builds the matrix from it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import lsq_linear

from uvms.errors import ConfigError, plain
from uvms.validate import is_integral, is_real


@dataclass(frozen=True)
class Allocation:
    """Result of :meth:`ThrusterSet.allocate`: thrusts ``u`` (N), the wrench they give ``tau``
    (= B u), the ``residual`` (commanded - achieved) and whether the command was met (``exact``)."""

    u: np.ndarray
    tau: np.ndarray
    residual: np.ndarray
    exact: bool


@dataclass(frozen=True)
class ThrusterSet:
    """A vehicle's thrusters: ``names``, ``positions_B`` (n x 3, m), ``directions_B`` (n x 3),
    ``max_thrust`` (n, N, forward) and ``max_reverse`` (n, N, magnitude; default: ``max_thrust``).
    Each thrust u_k lies in ``[-max_reverse_k, max_thrust_k]``."""

    names: tuple[str, ...]
    positions_B: np.ndarray
    directions_B: np.ndarray
    max_thrust: np.ndarray
    source: str = ""
    max_reverse: np.ndarray | None = None  # None: max_thrust (never None once constructed)
    cutoff_hz: float | None = None  # response: first-order lag's corner, Hz (None: no lag)
    delay_s: float = 0.0  # response: pure delay before the lag, s
    matrix: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        P = np.asarray(self.positions_B, dtype=float).reshape(-1, 3)
        D = np.asarray(self.directions_B, dtype=float).reshape(-1, 3)
        u = np.asarray(self.max_thrust, dtype=float).ravel()
        ur = u if self.max_reverse is None else np.asarray(self.max_reverse, dtype=float).ravel()
        n = len(self.names)
        if P.shape[0] != n or D.shape[0] != n or u.shape != (n,) or ur.shape != (n,):
            raise ValueError(
                f"thrusters: {n} names but {P.shape[0]} positions, {D.shape[0]} directions and "
                f"{u.size} forward, {ur.size} reverse limits"
            )
        norms = np.linalg.norm(D, axis=1)
        if np.any(norms == 0) or not np.all(np.isfinite(D)) or not np.all(np.isfinite(P)):
            raise ValueError("thrusters: every direction must be a finite non-zero vector, every position finite")
        if not (np.all(u > 0) and np.all(ur > 0)):
            raise ValueError(f"thrusters: max_thrust and max_reverse must be positive, got {u.tolist()}, {ur.tolist()}")
        _check_response(self.cutoff_hz, self.delay_s)
        D = D / norms[:, None]
        object.__setattr__(self, "positions_B", P)
        object.__setattr__(self, "directions_B", D)
        object.__setattr__(self, "max_thrust", u)
        object.__setattr__(self, "max_reverse", ur)
        object.__setattr__(self, "matrix", np.vstack([D.T, np.cross(P, D).T]))

    @property
    def n(self) -> int:
        return len(self.names)

    def without(self, failed) -> ThrusterSet:
        """The set with the thrusters named in ``failed`` removed (a failed thruster gives no thrust:
        the allocation goes on with the others); a name not in the set is a ConfigError naming it."""
        failed = tuple(failed)
        unknown = [f for f in failed if f not in self.names]
        if unknown:
            raise ConfigError(
                f"failed_thrusters: unknown thruster(s) {unknown}; the thrusters are {', '.join(self.names)}"
            )
        keep = [k for k, n in enumerate(self.names) if n not in failed]
        if not keep:
            raise ConfigError("failed_thrusters: every thruster failed; at least one must work")
        assert self.max_reverse is not None  # (__post_init__ set it)
        return ThrusterSet(
            tuple(self.names[k] for k in keep),
            self.positions_B[keep],
            self.directions_B[keep],
            self.max_thrust[keep],
            source=self.source,
            max_reverse=self.max_reverse[keep],
            cutoff_hz=self.cutoff_hz,
            delay_s=self.delay_s,
        )

    def delay_ticks(self, period: float) -> int:
        """The response's delay as a whole number of control periods, round(delay_s / T)."""
        return int(math.floor(self.delay_s / period + 0.5 + 1e-9))

    def allocate(self, tau_v, tol: float = 1e-9) -> Allocation:
        """Thrusts for the generalised force ``tau_v`` (6), within their limits (see module docstring)."""
        tau_v = np.asarray(tau_v, dtype=float)
        if tau_v.shape != (6,) or not np.all(np.isfinite(tau_v)):
            raise ValueError(f"tau_v: expected 6 finite numbers (X, Y, Z N; K, M, N N m), got {plain(tau_v)}")
        B = self.matrix
        # a tiny Tikhonov row picks the smallest thrusts among the exact solutions (B has a null space)
        eps = 1e-6
        A = np.vstack([B, eps * np.eye(self.n)])
        b = np.concatenate([tau_v, np.zeros(self.n)])
        assert self.max_reverse is not None  # (__post_init__ set it)
        res = lsq_linear(A, b, bounds=(-self.max_reverse, self.max_thrust), method="bvls", tol=1e-12)
        u = np.clip(res.x, -self.max_reverse, self.max_thrust)
        tau = B @ u
        r = tau_v - tau
        scale = max(1.0, float(np.max(np.abs(tau_v))))
        return Allocation(u=u, tau=tau, residual=r, exact=bool(np.max(np.abs(r)) <= 1e-6 * scale + tol))

    def box(self) -> np.ndarray:
        """The largest pure force or moment along each generalised axis, alone (6): the box the
        polytope's axes reach (for comparison with ``model.vehicle_force_limits``)."""
        from scipy.optimize import linprog

        out = np.zeros(6)
        assert self.max_reverse is not None  # (__post_init__ set it)
        for i in range(6):
            A_eq = np.delete(self.matrix, i, axis=0)
            c = -self.matrix[i]
            r = linprog(c, A_eq=A_eq, b_eq=np.zeros(5), bounds=list(zip(-self.max_reverse, self.max_thrust)))
            out[i] = -r.fun if r.status == 0 else 0.0
        return out


def _check_response(cutoff_hz, delay_s) -> None:
    if cutoff_hz is not None and not (is_real(cutoff_hz) and math.isfinite(cutoff_hz) and cutoff_hz > 0):
        raise ConfigError(
            f"thruster cutoff_hz: expected a positive frequency in Hz or None (no lag), got {plain(cutoff_hz)}"
        )
    if not (is_real(delay_s) and math.isfinite(delay_s) and delay_s >= 0):
        raise ConfigError(f"thruster delay_s: expected a delay >= 0 in s, got {plain(delay_s)}")


def thruster_set(model) -> ThrusterSet:
    """The thrusters of ``model`` (its model file's ``actuation.thrusters``, ``model.thrusters``) with
    its response (``actuation.thruster_response``; none in the file: no lag, no delay), or a
    one-line ConfigError naming the model and the missing key."""
    entries = tuple(getattr(model, "thrusters", ()) or ())
    if not entries:
        raise ConfigError(
            f"thrusters: model {model.name!r} has no thrusters (its model file lacks "
            f"actuation.thrusters, docs/model-files.md)"
        )
    resp = getattr(model, "thruster_response", None)
    return ThrusterSet(
        tuple(t.name for t in entries),
        np.array([t.xyz for t in entries], dtype=float),
        np.array([t.direction for t in entries], dtype=float),
        np.array([t.max_forward for t in entries], dtype=float),
        source="model file",
        max_reverse=np.array([t.max_reverse for t in entries], dtype=float),
        cutoff_hz=None if resp is None else resp.cutoff_hz,
        delay_s=0.0 if resp is None else float(resp.delay_s),
    )


class ThrusterActuation:
    """The vehicle's thrusters between a controller and the plant, at the control rate.

    Wraps a controller: its generalised vehicle command is allocated to the thrusters
    (:meth:`ThrusterSet.allocate`, with the controller's ``estimate`` of them), each thrust
    follows its command with the plant's response (``thrusters``: ``delay_ticks`` samples, then
    a first-order lag at ``cutoff_hz``; by default the plant model's, :func:`thruster_set`; the
    controller never sees the thrusts), and the plant receives B u (the plant's B). A controller
    with a ``use_thrusters(thrusters, cutoff_hz)`` hook (decoupled: PILIM's lag bound) is given
    the ``estimate`` and ITS cut-off: controllers see their own estimated model, never the
    plant's. ``estimate`` defaults to ``thrusters`` (pass the estimated model's set,
    ``thruster_set(est)``, as uvms.scenario does). Logged per tick: every thrust
    (``thrust_<name>``), the allocation residual's norm (``alloc_residual``: N and N m together),
    ``alloc_exact`` and the commanded generalised force (``cmd_X`` ... ``cmd_N``).

    ``failures``: ``(name, t_fail)`` pairs: from ``t_fail`` (s) on the thruster gives no thrust, and
    the allocation (the controller's estimate knows it from the same tick: the vehicle's fault
    report) distributes the command over the others (:meth:`ThrusterSet.without`); a failed
    thruster's command and thrust are 0 from then on (its lag state too)."""

    def __init__(
        self,
        controller,
        thrusters: ThrusterSet,
        period: float,
        cutoff_hz: float | None = None,
        delay_ticks: int | None = None,
        estimate: ThrusterSet | None = None,
        failures=(),
    ):
        if not (is_real(period) and math.isfinite(period) and period > 0):
            raise ConfigError(f"thruster period: expected a positive control period in s, got {plain(period)}")
        if cutoff_hz is not None:
            _check_response(cutoff_hz, 0.0)
        if delay_ticks is not None and not (is_integral(delay_ticks) and delay_ticks >= 0):
            raise ConfigError(f"thruster delay_ticks: expected a whole number >= 0, got {plain(delay_ticks)}")
        self.controller = controller
        self.thrusters = thrusters
        self.estimate = thrusters if estimate is None else estimate
        if self.estimate.n != thrusters.n:
            raise ConfigError(f"thruster estimate: {self.estimate.n} thrusters, the plant has {thrusters.n}")
        self.cutoff_hz = thrusters.cutoff_hz if cutoff_hz is None else float(cutoff_hz)
        self.a = 0.0 if self.cutoff_hz is None else math.exp(-2.0 * math.pi * self.cutoff_hz * period)
        self.delay_ticks = thrusters.delay_ticks(period) if delay_ticks is None else int(delay_ticks)
        self._log: dict[str, float] = {}
        self.failures = tuple((str(n), float(t)) for n, t in failures)
        for n, t in self.failures:
            if n not in thrusters.names:
                raise ConfigError(
                    f"failed_thrusters: unknown thruster {n!r}; the thrusters are {', '.join(thrusters.names)}"
                )
            if not (math.isfinite(t) and t >= 0):
                raise ConfigError(f"failed_thrusters: thruster {n!r}: expected a failure time >= 0 in s, got {t!r}")
        self.failed: tuple[str, ...] = ()
        self.failed_at: dict[str, float] = {}  # name: the tick it was taken out of the allocation
        self._alloc = self.estimate  # the set the allocation uses (the estimate less the failed ones)
        self._keep = np.arange(thrusters.n)
        hook = getattr(controller, "use_thrusters", None)
        if hook is not None:  # a controller that saturates inside the polytope (decoupled: PILIM)
            hook(self.estimate, self.estimate.cutoff_hz)

    def __getattr__(self, name):  # model, task, strategy... of the wrapped controller
        return getattr(self.__dict__["controller"], name)

    def reset(self, meas) -> None:
        """Reset the wrapped controller and the thrusters: every thrust zero, the delay line empty."""
        self.controller.reset(meas)
        self.u = np.zeros(self.thrusters.n)
        self.pending = [np.zeros(self.thrusters.n) for _ in range(self.delay_ticks)]
        self.failed, self._alloc, self._keep = (), self.estimate, np.arange(self.thrusters.n)
        self.failed_at = {}

    def _fail(self, t: float) -> None:
        """Take the thrusters failed by ``t`` out of the allocation."""
        now = tuple(n for n, tf in self.failures if tf <= t + 1e-9)
        if len(now) == len(self.failed):
            return
        for n in now:
            self.failed_at.setdefault(n, float(t))
        self.failed = now
        self._alloc = self.estimate.without(now)
        self._keep = np.array([k for k, n in enumerate(self.thrusters.names) if n not in now], dtype=int)

    def __call__(self, meas) -> np.ndarray:
        tau = np.array(self.controller(meas), dtype=float)
        if self.failures:
            self._fail(float(meas.t))
        alloc = self._alloc.allocate(tau[:6])
        u_cmd = alloc.u
        if self.failed:  # the allocation's thrusts, a failed thruster's 0
            u_cmd = np.zeros(self.thrusters.n)
            u_cmd[self._keep] = alloc.u
        self.pending.append(u_cmd)
        self.u = self.a * self.u + (1.0 - self.a) * self.pending.pop(0)
        if self.failed:  # a failed thruster gives nothing, whatever was still in its delay line or lag
            dead = np.setdiff1d(np.arange(self.thrusters.n), self._keep)
            self.u[dead] = 0.0
            for p in self.pending:
                p[dead] = 0.0
        cmd = tau[:6].copy()
        tau[:6] = self.thrusters.matrix @ self.u
        hook = getattr(self.controller, "account_actuation", None)
        if hook is not None:  # the controller's anti-windup: what the allocation could give
            hook(alloc.tau)
        self._log = {
            **{f"thrust_{n}": float(v) for n, v in zip(self.thrusters.names, self.u)},
            "alloc_residual": float(np.linalg.norm(alloc.residual)),
            "alloc_exact": float(alloc.exact),
            **{f"cmd_{c}": float(v) for c, v in zip("XYZKMN", cmd)},
        }
        return tau

    def log(self) -> dict[str, float]:
        """The wrapped controller's log and, per tick, each thrust (``thrust_<name>``), the
        allocation's residual and exactness, and the commanded generalised force (``cmd_X`` ...
        ``cmd_N``)."""
        return {**self.controller.log(), **self._log}
