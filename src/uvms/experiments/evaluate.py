"""Policy evaluation in parallel: episodes as runs of the sweep engine (uvms.experiments.sweep).

One configuration is one episode::

    {"env": "uvms/Reach-v0", "options": {...gymnasium.make keywords...},
     "policy": "zero" | "coupled" | "decoupled" | "package.module:factory",
     "policy_options": {...}, "seed": 0}

A factory is called as ``factory(env, **policy_options)`` and returns ``policy(obs) -> action``
(``uvms.policies.Coupled`` is one). :func:`episode_runner` runs it and returns the summary (the
return, the number of steps, how it ended and the task's metrics) and the log; :func:`evaluate`
runs many through :func:`uvms.experiments.sweep.run_sweep`, so the same machinery serves one
process (``workers=1``), a local process pool (``workers=N``) or a Dask cluster
(``scheduler="tcp://host:8786"``, a ``distributed.Client`` or a ``LocalCluster``), resumes
interrupted evaluations and records failures. Every episode is seeded: the same table comes out
of any of them, bit for bit.
"""

from __future__ import annotations

import importlib
import math
from typing import TYPE_CHECKING, cast

import numpy as np

from uvms.errors import ConfigError, plain

if TYPE_CHECKING:
    from uvms.envs.env import UVMSEnv

BUILTIN_POLICIES = ("zero", "coupled", "decoupled")


def _policy(spec: str, env, options: dict):
    if spec == "zero":
        zero = np.zeros(env.action_space.shape)
        return lambda obs: zero
    if spec in ("coupled", "decoupled"):
        from uvms import policies

        return getattr(policies, spec.capitalize())(env, **options)
    if not isinstance(spec, str) or ":" not in spec:
        raise ConfigError(
            f"policy: expected one of {', '.join(BUILTIN_POLICIES)} or 'package.module:factory', got {plain(spec)}"
        )
    mod, _, attr = spec.partition(":")
    try:
        factory = getattr(importlib.import_module(mod), attr)
    except (ImportError, AttributeError) as exc:
        raise ConfigError(f"policy {spec!r}: cannot import it: {exc}") from None
    return factory(env, **options)


def _validate(config: dict) -> None:
    for key in config:
        if key not in ("env", "options", "policy", "policy_options", "seed"):
            raise ConfigError(f"unknown key {key!r} (keys: env, options, policy, policy_options, seed)")
    if not isinstance(config.get("env"), str):
        raise ConfigError("env: expected an environment id such as 'uvms/Reach-v0'")
    seed = config.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise ConfigError(f"seed: expected an integer, got {plain(seed)}")


def episode_runner(config: dict):
    """One episode of ``config`` (module docstring): ``(summary, log DataFrame)``."""
    import gymnasium

    import uvms.envs  # noqa: F401  (registers the ids in this process, a worker's too)

    _validate(config)
    env = gymnasium.make(config["env"], **dict(config.get("options") or {}))
    policy = _policy(config.get("policy", "zero"), env.unwrapped, dict(config.get("policy_options") or {}))
    obs, _ = env.reset(seed=int(config.get("seed", 0)))
    total, steps = 0.0, 0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total += float(reward)
        steps += 1
        if terminated or truncated:
            break
    metrics = {k: v for k, v in info.get("metrics", {}).items() if isinstance(v, (bool, int, float, str)) or v is None}
    summary = {
        "return": total,
        "steps": steps,
        "terminated": bool(terminated),
        "success": info.get("success"),
        "reason": "; ".join(info.get("reasons", [])),
        **{f"metric.{k}": v for k, v in metrics.items()},
    }
    if not math.isfinite(total):
        summary["return"] = None
    return summary, cast("UVMSEnv", env.unwrapped).result().to_pandas()  # (a uvms id's environment)


episode_runner.validate_config = _validate  # type: ignore[attr-defined]


def evaluate(
    env_id: str,
    policy="zero",
    seeds=(0,),
    options: dict | None = None,
    *,
    policy_options: dict | None = None,
    out_dir=None,
    workers: int = 1,
    scheduler=None,
    progress: bool = False,
):
    """Evaluate ``policy`` on ``env_id`` for each seed of ``seeds``: the summary table (one row
    per episode, a pandas DataFrame), written with every episode's log under ``out_dir``."""
    from uvms.experiments.sweep import run_sweep

    if out_dir is None:
        raise ConfigError("out_dir: the evaluation writes its episodes there (a folder)")
    configs = [
        {
            "env": env_id,
            "options": dict(options or {}),
            "policy": policy,
            "policy_options": dict(policy_options or {}),
            "seed": int(s),
        }
        for s in seeds
    ]
    return run_sweep(
        configs,
        out_dir,
        runner=episode_runner,
        workers=workers,
        scheduler=scheduler,
        progress=progress,
        name=f"evaluate {env_id}",
    )
