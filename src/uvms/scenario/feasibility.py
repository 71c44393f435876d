"""Which contact forces a strategy can hold at a goal: ``uvms feasible`` and the check
``uvms run`` and sweeps make before simulating.

The wrench balance and its maximisation are :func:`uvms.control.capacity.max_contact_force`;
this module says what each strategy is free to choose (docs/scenario.md, "Feasible force"):

* ``coupled``: the arm's posture and the vehicle's position (the whole UVMS moves); the vehicle's
  actuated attitude axes are levelled (yaw held) by the controller; an unactuated one (Nessie's
  roll) settles where it balances;
* ``decoupled``: the vehicle stops where Algorithm 1 switches (the arm base at the threshold L from
  the goal along the straight approach, plus the braking distance of its reference), level, yaw
  held, roll settling; the arm's posture is free among those that reach the goal from there, or,
  where none does (the goal beyond the arm's reach), that touch the object's plane within
  ``force_start_radius`` of it (where the strategy starts force control: an arm that cannot reach
  the goal pushes where it stops, a few mm beside it);
* ``free``: the physical bound when the attitude is the controller's to choose too: roll and pitch
  within the success criterion's tilt (20 deg), yaw free; posture and position free.

The feasible force keeps back ``reserve`` (default 10%) of every actuator's limit: the authority
a controller needs to reject disturbances and its estimate's errors (the default estimate's
buoyancy is off by 13 N, 2% of the weight). ``reserve=0`` gives the physical maximum.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from uvms.control.capacity import AXES, Capacity, cached_max_contact_force
from uvms.errors import ConfigError

STRATEGIES = ("coupled", "decoupled", "free")
DEFAULT_RESERVE = 0.1


#: the options only the decoupled strategy uses, each with the value that leaves it unset
DECOUPLED_ONLY = {"threshold": None, "decomposition": "distance", "arm_path": "cartesian"}


def decoupled_only(strategy: str, values: dict, controller: bool = False) -> list[tuple[str, str]]:
    """The options of ``values`` (name -> value) that are set (not their :data:`DECOUPLED_ONLY`
    value) although ``strategy`` is not the decoupled one, or although a user's controller
    (``controller``) runs instead of any strategy: ``(name, why)`` each, in the order of
    :data:`DECOUPLED_ONLY`. The one rule of ``uvms run`` and ``uvms feasible``."""
    out = []
    for name, unset in DECOUPLED_ONLY.items():
        if name not in values or values[name] == unset:
            continue
        if controller:
            out.append((name, "only the decoupled strategy uses it; --controller runs your own controller"))
        elif strategy != "decoupled":
            out.append(
                (name, f"only the decoupled strategy uses it; the {strategy} strategy has no task decomposition")
            )
    return out


class FeasibilityWarning(UserWarning):
    """F_des is above the largest force the strategy can hold at the goal."""


def hull_points_B(length: float) -> tuple[tuple[float, float, float], ...]:
    """Nose and tail of a hull of the given length along the body x axis, body frame."""
    return ((length / 2, 0.0, 0.0), (-length / 2, 0.0, 0.0))


def decoupled_stop_point(
    model, goal_W, threshold: float, trajectory_time: float, stop_decel: float, p_A0_W=(0.0, 0.0, 0.0)
) -> np.ndarray:
    """Where the decoupled strategy's vehicle comes to rest (p_WB, level, yaw 0), predicted from its
    reference: the arm base travels the cycloid from ``p_A0_W`` straight to the goal and the switch
    happens at distance ``threshold``; the reference then brakes at ``stop_decel`` along the same line
    (uvms.control.decoupled.DecoupledController._vehicle_ref)."""
    goal = np.asarray(goal_W, dtype=float)
    d = goal - np.asarray(p_A0_W, dtype=float)
    D = float(np.linalg.norm(d))
    if D <= threshold or D == 0.0:
        return np.asarray(p_A0_W, dtype=float) - model.arm_base_B
    u = d / D
    s_star = 1.0 - threshold / D  # fraction of the path travelled at the switch
    from scipy.optimize import brentq  # here: scipy.optimize's import is ~0.4 s

    w = 2.0 * math.pi / trajectory_time
    tau = brentq(lambda t: (w * t - math.sin(w * t)) / (2.0 * math.pi) - s_star, 0.0, trajectory_time)
    v = D / trajectory_time * (1.0 - math.cos(w * tau))
    brake = v * v / (2.0 * stop_decel) if stop_decel > 0 else 0.0
    p_A = goal - u * max(threshold - brake, 0.0)
    return p_A - model.arm_base_B


def feasible_force(
    model,
    goal_W,
    normal_W=(1.0, 0.0, 0.0),
    strategy: str = "coupled",
    *,
    reserve: float = DEFAULT_RESERVE,
    threshold: float | None = None,
    trajectory_time: float = 60.0,
    stop_decel: float = 0.03,
    hull_length: float | None = None,
    max_tilt_deg: float = 20.0,
    thrusters: bool = False,
    force_start_radius: float = 0.01,
    failed_thrusters=(),
    body_shapes: bool = False,
) -> Capacity:
    """Largest normal force ``strategy`` can hold at ``goal_W`` with ``model`` (module docstring).
    ``thrusters``: the vehicle's actuation is its thrusters' polytope (uvms.control.allocation)
    instead of the box of ``model.vehicle_force_limits``; ``failed_thrusters``: names of thrusters
    that give no thrust (with ``thrusters``; the polytope of the others). The optimum is kept in the per-user cache
    (uvms.control.cache): the same inputs give it back bit-identical without solving again."""
    if strategy not in STRATEGIES:
        raise ConfigError(f"strategy: expected one of {', '.join(STRATEGIES)}, got {strategy!r}")
    unlimited = unlimited_axes(model)
    if unlimited:
        return _unbounded(model, unlimited)
    if hull_length is not None:
        clearance = hull_points_B(hull_length) if hull_length else ()
    else:  # the nose and tail of the model file's hull (scenario.hull); none: the link origins only
        hull = model.scenario_value("hull") if hasattr(model, "scenario_value") else None
        clearance = hull.ends_B() if hull is not None else ()
    kw = dict(reserve=reserve, clearance_points_B=clearance)
    if body_shapes:  # whole-body contact: every body's collision shapes keep clear, not only its origin
        kw["body_shapes"] = True
    failed_thrusters = tuple(failed_thrusters)
    if failed_thrusters and not thrusters:
        raise ConfigError(
            "failed_thrusters: needs the thrusters as the actuators (thrusters: true, uvms feasible --thrusters)"
        )
    if thrusters:
        from uvms.control.allocation import thruster_set

        kw["thrusters"] = thruster_set(model).without(failed_thrusters) if failed_thrusters else thruster_set(model)
    if strategy == "free":
        return cached_max_contact_force(
            model, goal_W, normal_W, free_attitude=("roll", "pitch", "yaw"), max_tilt=math.radians(max_tilt_deg), **kw
        )
    # both strategies level the actuated attitude axes; an unactuated one settles where it balances
    lim = np.asarray(model.vehicle_force_limits, dtype=float)
    passive = tuple(a for a, i in zip(("roll", "pitch", "yaw"), (3, 4, 5)) if not lim[i] > 0.0)
    if strategy == "coupled":
        return cached_max_contact_force(
            model, goal_W, normal_W, free_attitude=passive, max_tilt=math.radians(max_tilt_deg), **kw
        )
    L = model.arm_length if threshold is None else float(threshold)
    p_WB = decoupled_stop_point(model, goal_W, L, trajectory_time, stop_decel)
    return cached_max_contact_force(
        model,
        goal_W,
        normal_W,
        free_attitude=passive,
        vehicle_position=p_WB,
        max_tilt=math.radians(max_tilt_deg),
        contact_radius=float(force_start_radius),
        **kw,
    )


def unlimited_axes(model) -> tuple[str, ...]:
    """The vehicle axes without an actuator limit (an infinite entry of ``vehicle_force_limits``):
    every axis of a dry URDF, which carries no actuation (docs/model-files.md)."""
    lim = np.asarray(model.vehicle_force_limits, dtype=float)
    return tuple(a for a, x in zip(AXES, lim) if not np.isfinite(x))


def _unbounded(model, axes) -> Capacity:
    """The answer for a vehicle without actuator limits: no finite bound. A vehicle that can react
    any wrench leaves only the joints' torques, and those vanish when the arm pushes along its own
    line (a stretched arm), so no force is out of reach; ``force_n`` is inf and ``binding`` says why."""
    q = model.neutral()
    q[7:] = model.joint_middle()
    why = (
        f"the model {model.name!r} has no actuator limits on {', '.join(axes)} (a bare URDF carries "
        "no actuation; give it in a model file's actuation.vehicle_force_limits, docs/model-files.md)",
    )
    return Capacity(math.inf, q, np.zeros(model.nv), why, (), 0.0, joint_names=tuple(model.joint_names))


_MEMO: dict = {}  # per process, on top of the on-disk cache of the optimum


def scenario_feasible_force(cfg, model=None) -> Capacity:
    """The feasible force of a scenario's goal and strategy on its (nominal) model, kept per process.
    ``model``: the scenario's model already loaded (without the current), to save loading it again."""
    key = (
        cfg.model,
        tuple(cfg.goal),
        (1.0, 0.0, 0.0),
        cfg.strategy,
        DEFAULT_RESERVE,
        cfg.threshold,
        cfg.trajectory_time,
        cfg.gains.pilim.stop_decel,
        tuple(cfg.current_W),
        cfg.thrusters,
        cfg.force_start_radius,
        failed_names(cfg),
        cfg.whole_body,
    )
    if key not in _MEMO:
        if model is None:
            from uvms.model import load_model

            model = load_model(cfg.model)
        if any(cfg.current_W):
            model = model.with_current(cfg.current_W)
        if len(_MEMO) >= 256:
            _MEMO.clear()
        _MEMO[key] = feasible_force(
            model,
            *key[1:4],
            reserve=key[4],
            threshold=key[5],
            trajectory_time=key[6],
            stop_decel=key[7],
            thrusters=cfg.thrusters,
            force_start_radius=cfg.force_start_radius,
            failed_thrusters=key[-2],
            body_shapes=key[-1],
        )
    return _MEMO[key]


def failed_names(cfg) -> tuple[str, ...]:
    """The scenario's failed thrusters (whenever they fail: the steady contact the feasible force is
    about comes after), sorted."""
    return tuple(sorted({n for n, _ in cfg.thruster_failures}))


def check_force(cfg, strict: bool = False, model=None) -> tuple[Capacity, str | None]:
    """Compare a scenario's F_des with its feasible force: (capacity, one-line warning or None).
    ``strict``: above it is a :class:`uvms.errors.ConfigError` instead of a warning. ``model``: see
    :func:`scenario_feasible_force`."""
    cap = scenario_feasible_force(cfg, model)
    if cfg.force_des <= cap.force_n + 1e-6:
        return cap, None
    why = "; ".join(cap.binding) or "no binding limit found"
    msg = (
        f"force_des: {cfg.force_des:g} N is above the largest force the {cfg.strategy} strategy can hold at "
        f"goal {list(cfg.goal)}, {cap.force_n:.1f} N ({100 * cap.reserve:.0f}% actuator reserve; binding: {why}); "
        f"see `uvms feasible`"
    )
    if strict:
        raise ConfigError(msg)
    warnings.warn(msg, FeasibilityWarning, stacklevel=2)
    return cap, msg


def describe(cap: Capacity, strategy: str, physical: Capacity | None = None) -> str:
    """Human-readable lines for ``uvms feasible``."""
    if not math.isfinite(cap.force_n):
        return f"feasible force: unbounded (strategy {strategy}): {cap.binding[0]}"
    lines = [
        f"feasible force: {cap.force_n:.1f} N (strategy {strategy}, {100 * cap.reserve:.0f}% of every "
        "actuator limit kept in reserve)"
    ]
    if physical is not None:
        lines.append(f"physical maximum (no reserve): {physical.force_n:.1f} N")
    lines.append("posture: " + ", ".join(f"{n} {v:+.3f}" for n, v in zip(cap.joint_names, cap.posture)) + " rad")
    r, p, y = np.degrees(cap.rpy)
    lines.append(
        f"vehicle: position {np.round(cap.q[:3], 3).tolist()} m, roll {r:+.1f}, pitch {p:+.1f}, "
        f"yaw {y:+.1f} deg (free: {', '.join(cap.free)})"
    )
    lines.append(f"vehicle command: {np.round(cap.tau[:6], 1).tolist()} (X, Y, Z N; K, M, N N m)")
    lines.append("binding: " + ("; ".join(cap.binding) or "none"))
    return "\n".join(lines)


def check_sweep(configs) -> list[str]:
    """The F_des check of a sweep, before it runs: one line per distinct (model, strategy, goal,
    F_des) above the feasible force; a configuration with ``strict_force`` raises ConfigError.
    ``configs``: validated scenario configurations (``uvms.scenario.parse_config`` of
    ``uvms.experiments.sweep.expand``'s dicts; this module is below the scenario's and does not
    import it)."""
    seen, msgs = set(), []
    for cfg in configs:
        if cfg.strategy not in ("coupled", "decoupled"):
            continue
        key = (
            cfg.model,
            cfg.strategy,
            tuple(cfg.goal),
            cfg.force_des,
            cfg.threshold,
            cfg.thrusters,
            cfg.force_start_radius,
            failed_names(cfg),
        )
        if key in seen:
            continue
        seen.add(key)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FeasibilityWarning)
            _, msg = check_force(cfg, strict=cfg.strict_force)
        if msg:
            msgs.append(msg)
    return msgs
