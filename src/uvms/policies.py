"""The paper's two strategies as policies on the environments (uvms.envs).

``uvms.policies.Coupled(env)`` and ``Decoupled(env)`` map an observation of ``uvms/Push-v0`` to an
action. Each builds the controller ``uvms run`` builds for the environment's task (its scenario
with the strategy set), on the environment's estimated model ``env.estimate`` (never the plant),
and feeds it the measurement the observation carries (``t``, ``q``, ``v``, ``wrench_E``). On the
same task the commands are those of ``uvms run``, bit for bit, with ``normalize=False`` (actions
in SI units); with normalised actions they are divided by the limits, and the environment's
multiplication back can differ in the last bit.

With ``action_type="thrusters"`` the policy allocates the vehicle's command to the thrusters of the
estimated model (the allocation of ``uvms run --thrusters``, uvms.control.allocation) and returns
the thrust commands; the environment applies the plant's thruster response.

A new episode (an observation at t = 0) resets the controller, and rebuilds it when the
environment's randomisation moved the goal.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from uvms.errors import ConfigError


class StrategyPolicy:
    """A built-in strategy as a policy; see the module docstring. ``scenario`` overrides keys of
    the environment's scenario for the controller (gains, threshold, ...)."""

    strategy = "coupled"

    def __init__(self, env, **scenario):
        u = getattr(env, "unwrapped", env)
        config = getattr(u.task, "config", None)
        if config is None or not hasattr(config, "goal"):
            raise ConfigError(
                f"env: {type(self).__name__} needs a Push environment (a task with a scenario), "
                f"got task {type(u.task).__name__}"
            )
        self.env = u
        self.overrides = {**scenario, "strategy": self.strategy, "thrusters": False}
        self.layout = u.observation_layout
        self._built_for = None
        self._build(config)
        u.attach_log(self.log)  # its references and phases reach the episode's log and metrics

    def _build(self, config) -> None:
        from uvms.control.allocation import ThrusterActuation, thruster_set
        from uvms.scenario import parse_config, strategy_controller

        u = self.env
        cfg = parse_config({**config.model_dump(), **self.overrides})
        # the controller's own model for everything it knows (postures and limits are kinematic)
        ctrl = strategy_controller(cfg, u.estimate)
        self.thrusts = None
        if u.actuation.kind == "thrusters":
            est = thruster_set(u.estimate)
            # allocation only: the commanded thrusts leave the policy at once (a = 0, no delay); the
            # environment's plant gives them its response
            ctrl = ThrusterActuation(
                ctrl, dataclasses.replace(est, cutoff_hz=None, delay_s=0.0), 1.0 / cfg.control_rate, estimate=est
            )
            self.thrusts = ctrl
        self.controller, self._built_for = ctrl, config

    def measurement(self, obs):
        """The ``uvms.Measurement`` that the flat observation ``obs`` holds (time, q, v, wrist force)."""
        from uvms.sim import Measurement

        L = self.layout
        obs = self.env.full_precision(obs)
        return Measurement(
            t=float(obs[L["t"]][0]), q=obs[L["q"]].copy(), v=obs[L["v"]].copy(), wrench_E=obs[L["wrench_E"]].copy()
        )

    def reset(self, obs) -> None:
        """Start an episode at ``obs`` (done by ``__call__`` at t = 0)."""
        if self.env.task.config is not self._built_for:
            self._build(self.env.task.config)
        self.controller.reset(self.measurement(obs))

    def __call__(self, obs) -> np.ndarray:
        meas = self.measurement(obs)
        if meas.t == 0.0:
            self.reset(obs)
        tau = np.asarray(self.controller(meas), dtype=float)
        act = self.env.actuation
        if self.thrusts is not None:
            u = self.thrusts.u
            a = np.concatenate([u, tau[6:]])
            if act.normalize:
                T = act.thrusters
                a[: T.n] = np.where(u >= 0.0, u / T.max_thrust, u / T.max_reverse)
                a[T.n :] = tau[6:] / act.effort
            return a
        if not act.normalize:
            return tau
        lim = act.limits
        return np.divide(tau, lim, out=np.zeros_like(tau), where=lim > 0)

    def log(self) -> dict:
        """The controller's log of its last tick (references, phase, sliding variables)."""
        return self.controller.log()


class Coupled(StrategyPolicy):
    """The coupled strategy (paper Sec. 3.2; uvms.control.coupled) as a policy."""

    strategy = "coupled"


class Decoupled(StrategyPolicy):
    """The decoupled strategy (paper Sec. 3.1; uvms.control.decoupled) as a policy."""

    strategy = "decoupled"
