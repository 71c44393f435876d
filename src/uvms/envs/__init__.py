"""uvms as Gymnasium environments (Gymnasium 1.x; docs/environments.md).

``import uvms.envs`` registers ``uvms/Push-v0``, ``uvms/Reach-v0`` and ``uvms/StationKeep-v0``;
without the import, ``gymnasium.make("uvms.envs:uvms/Reach-v0")`` imports it (Gymnasium 1.x has no
plugin entry points any more). Every id has a ``vector_entry_point``:
``gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")`` is a
:class:`uvms.envs.vector.UVMSVectorEnv`.
"""

from __future__ import annotations

from uvms.envs.env import Randomization, UVMSEnv

__all__ = ["UVMSEnv", "Randomization", "register_envs", "ENV_IDS", "make_env"]

ENV_IDS = ("uvms/Push-v0", "uvms/Reach-v0", "uvms/StationKeep-v0")

# The options UVMSEnv takes; every other keyword of gymnasium.make goes to the task.
ENV_OPTIONS = (
    "model",
    "action_type",
    "normalize",
    "duration",
    "dt",
    "control_rate",
    "mismatch",
    "current_W",
    "randomize",
    "divergence_penalty",
    "render_mode",
    "render_path",
    "dtype",
    "goal_conditioned",
    "wrench_range",
)


def _task_class(name: str):
    from uvms.envs import tasks

    if name == "Push":
        from uvms.envs.push import Push

        return Push
    return getattr(tasks, name)


def make_env(task: str, **kwargs) -> UVMSEnv:
    """``UVMSEnv(Task(**task options), **env options)`` for the task named ``task`` (Push, Reach,
    StationKeep) or a Task instance."""
    env_kw = {k: kwargs.pop(k) for k in ENV_OPTIONS if k in kwargs}
    kwargs.pop("max_episode_steps", None)  # the time limit is the task's duration
    if isinstance(task, str):
        cls = _task_class(task)
        # Push: these are keys of its scenario; the environment takes them from the task (env_defaults)
        for k in getattr(cls, "scenario_keys", ()):
            if k in env_kw:
                kwargs[k] = env_kw[k] if k == "model" else env_kw.pop(k)
        try:
            task = cls(**kwargs)
        except TypeError as exc:
            from uvms.errors import ConfigError

            raise ConfigError(f"{task}: {exc}") from None
    elif kwargs:
        from uvms.errors import ConfigError

        raise ConfigError(f"make_env: unknown options {', '.join(sorted(kwargs))} (task options go to the Task)")
    # a task that brings its own environment options (Push: its scenario's dt, mismatch...)
    env_defaults = getattr(task, "env_defaults", None)
    return UVMSEnv(task, **{**(env_defaults() if env_defaults is not None else {}), **env_kw})


def make_vec(task: str, num_envs: int = 1, **kwargs):
    """The vector entry point: :class:`uvms.envs.vector.UVMSVectorEnv` (``autoreset_mode`` one of its
    options, every other keyword as :func:`make_env`'s)."""
    from uvms.envs.vector import UVMSVectorEnv

    kwargs.pop("max_episode_steps", None)
    return UVMSVectorEnv(task, num_envs=num_envs, **kwargs)


def register_envs() -> None:
    """Register the three ids with Gymnasium (idempotent)."""
    from uvms.extras import require

    with require("gym", "uvms.envs"):
        import gymnasium

    for env_id in ENV_IDS:
        if env_id in gymnasium.registry:
            continue
        name = env_id.split("/")[1].split("-")[0]
        gymnasium.register(
            id=env_id,
            # (gymnasium's creator protocols take keywords alone; ours take the task by keyword too: kwargs)
            entry_point=make_env,  # type: ignore[arg-type]
            vector_entry_point=make_vec,  # type: ignore[arg-type]
            kwargs={"task": name},
            disable_env_checker=False,
        )


register_envs()
