"""Action spaces of the environments: what a policy commands and how it reaches the plant.

``"generalized"``: the vehicle's generalised force [X, Y, Z, K, M, N] (body frame FRD, about the
vehicle frame's origin) and one torque (or force) per joint, in the model's order. Normalised
(the default), action i in [-1, 1] is ``tau_i = a_i * limit_i`` with the limits of the model file
(``vehicle_force_limits``, ``effort_limit``); an axis the model cannot actuate (limit 0: Nessie's
roll) stays in the space and gives nothing. ``normalize=False`` takes the same command in SI units,
within [-limit, limit] (what :mod:`uvms.policies` use to give the commands of ``uvms run`` bit for
bit: a division then a multiplication by the limit can change the last bit).

``"thrusters"``: one command per thruster of the model file's ``actuation.thrusters``, then one per
joint. Normalised, a thrust command is ``a * max_forward`` for a >= 0 and ``a * max_reverse`` below;
each thrust then follows the model's response (``actuation.thruster_response``: a pure delay of whole
control periods, then a first-order lag, uvms.control.allocation) and the vehicle receives
``B u``, B the thrusters' geometry. The thrusters' state belongs to the plant: it is reset with the
episode and the observation does not show it (a real vehicle reports commands, not thrusts).

Actions outside the space are clipped to it (Gymnasium's convention for Box actions).
"""

from __future__ import annotations

import math

import numpy as np

from uvms.dynamics.fastcall import Entry
from uvms.envs import kernels as EK
from uvms.errors import ConfigError
from uvms.validate import is_f64_vector

_ACTUATE = Entry(EK.actuate)

ACTION_TYPES = ("generalized", "thrusters")


def _finite_limits(name: str, lim: np.ndarray, model) -> np.ndarray:
    lim = np.asarray(lim, dtype=float)
    bad = ~np.isfinite(lim) | (lim < 0)
    if bad.any():
        raise ConfigError(
            f"action_type: model {model.name!r} gives no finite {name} for axis {int(np.argmax(bad))} "
            f"(its model file's limits, docs/model-files.md); a normalised action needs one"
        )
    return lim


def _clip(a, low, high) -> np.ndarray:
    """``np.clip(a, low, high)`` of finite actions (the environment checks them), in two ufunc
    calls: the same numbers without np.clip's dispatch."""
    return np.minimum(np.maximum(a, low), high)


class GeneralizedActuation:
    """``"generalized"`` actions: ``tau = clip(a) * scale`` (see the module docstring)."""

    kind = "generalized"
    #: No state between periods: a call on an (N, nv) array of N environments' actions is N calls
    #: on its rows, bit for bit (elementwise operations), so a vector of environments calls it once.
    stateless = True

    def __init__(self, model, period: float, normalize: bool = True):
        self.limits = np.concatenate(
            [
                _finite_limits("vehicle_force_limits", model.vehicle_force_limits, model),
                _finite_limits("effort_limit", model.effort_limit, model),
            ]
        )
        self.normalize = bool(normalize)
        self.low = -np.ones(model.nv) if self.normalize else -self.limits
        self.high = np.ones(model.nv) if self.normalize else self.limits.copy()
        self.labels = tuple(f"tau_{c}" for c in "XYZKMN") + tuple(f"tau_{n}" for n in model.joint_names)
        # checked: one compiled call, where its numbers are NumPy's (no bound is a zero)
        self._scale = self.limits if self.normalize else np.ones(model.nv)
        self._compiled = bool(np.all(self.low != 0.0) and np.all(self.high != 0.0))

    def reset(self) -> None:
        pass

    def __call__(self, action: np.ndarray) -> np.ndarray:
        a = np.minimum(np.maximum(action, self.low), self.high)  # _clip
        return a * self.limits if self.normalize else a

    def checked(self, action: np.ndarray) -> np.ndarray | None:
        """``self(action)`` of a float64 action of the space's shape, or None when an entry is
        not finite; in one compiled call (uvms.envs.kernels.actuate) where that gives the same
        numbers (multiplied by 1 without normalisation: the same number)."""
        if not (self._compiled and is_f64_vector(action, self._scale.shape[0])):
            return finite_then(self, action)
        tau = np.empty(self._scale.shape[0])
        return tau if _ACTUATE.call(action, self.low, self.high, self._scale, tau) else None

    def state(self) -> dict:
        return {}


class ThrusterCommands:
    """``"thrusters"`` actions on the plant's thrusters (see the module docstring)."""

    kind = "thrusters"
    stateless = False  # the thrusters' response: one call per environment

    def __init__(self, model, period: float, normalize: bool = True):
        from uvms.control.allocation import thruster_set

        try:
            self.thrusters = thruster_set(model)
        except ConfigError as exc:
            raise ConfigError(f"action_type 'thrusters': {exc}") from None
        T = self.thrusters
        self.effort = _finite_limits("effort_limit", model.effort_limit, model)
        self.normalize = bool(normalize)
        n = T.n
        if self.normalize:
            self.low, self.high = -np.ones(n + model.nj), np.ones(n + model.nj)
        else:
            assert T.max_reverse is not None  # (a constructed ThrusterSet's)
            self.low = np.concatenate([-T.max_reverse, -self.effort])
            self.high = np.concatenate([T.max_thrust, self.effort])
        self.a = 0.0 if T.cutoff_hz is None else math.exp(-2.0 * math.pi * T.cutoff_hz * period)
        self.delay = T.delay_ticks(period)
        self.labels = tuple(f"thrust_{n}" for n in T.names) + tuple(f"tau_{n}" for n in model.joint_names)
        self.reset()

    def reset(self) -> None:
        self.u = np.zeros(self.thrusters.n)
        self.pending = [np.zeros(self.thrusters.n) for _ in range(self.delay)]

    def checked(self, action: np.ndarray) -> np.ndarray | None:
        """``self(action)``, or None (and no change of the thrusters' state) when an entry is not finite."""
        return finite_then(self, action)

    def __call__(self, action: np.ndarray) -> np.ndarray:
        T = self.thrusters
        a = _clip(action, self.low, self.high)
        u_cmd, tj = a[: T.n], a[T.n :]
        if self.normalize:
            u_cmd = np.where(u_cmd >= 0.0, u_cmd * T.max_thrust, u_cmd * T.max_reverse)
            tj = tj * self.effort
        self.pending.append(u_cmd)
        self.u = self.a * self.u + (1.0 - self.a) * self.pending.pop(0)
        return np.concatenate([T.matrix @ self.u, tj])

    def state(self) -> dict:
        return {f"thrust_{n}": float(v) for n, v in zip(self.thrusters.names, self.u)}


def finite_then(actuation, a: np.ndarray) -> np.ndarray | None:
    """``actuation(a)`` of a float array ``a`` whose entries are all finite, else None (not called)."""
    if not math.isfinite(a @ a) and not np.isfinite(a).all():  # a NaN or Inf makes a.a one
        return None
    return actuation(a)


def actuation(action_type: str, model, period: float, normalize: bool = True):
    """The actuation of ``action_type`` for ``model`` at the control ``period`` (s)."""
    if action_type == "generalized":
        return GeneralizedActuation(model, period, normalize)
    if action_type == "thrusters":
        return ThrusterCommands(model, period, normalize)
    raise ConfigError(f"action_type: expected one of {', '.join(ACTION_TYPES)}, got {action_type!r}")
