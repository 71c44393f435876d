"""A scenario built and run: the plant, the controller's estimated model, the task and the
physics (``setup``), the built-in strategy's controller, and one run (``run_scenario``).

The world frame is NED with its origin at the arm base at t = 0 (the paper: "the world
coordinates are represented at the point of contact between the base of the manipulator and
the vehicle"). The end-effector's reference starts where the end-effector actually is at t = 0,
which is neither of the paper's two inconsistent start points (docs/scenario.md).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from uvms.control.cache import prime_kernel
from uvms.control.coupled import CoupledController, capacity_posture
from uvms.control.gains import sized_gains
from uvms.episode import Episode, EpisodeResult, Physics, Task
from uvms.errors import ConfigError
from uvms.model import Model, load_model
from uvms.scenario.config import ScenarioConfig, contact_goal, parse_config, postures
from uvms.scenario.feasibility import check_force
from uvms.scenario.push import ReachAndPush
from uvms.sim import PlaneContact, ThrusterLag, TimeSeries
from uvms.sim.simulator import Controller


def _sensing(cfg: ScenarioConfig, plant, est, task):
    """``sensors: nominal``: the model file's sensors on the plant, navigation for the controller
    (the DVL's beams see the task's planes)."""
    if cfg.sensors == "off":
        return None
    if plant.sensors is None:
        raise ConfigError(
            f"key 'sensors': model {plant.name!r} has no sensors: block in its model file (docs/sensing.md)"
        )
    from uvms.sensing import NavTuning, Sensing

    planes = [(c.point_W, c.normal_W) for c in task.contacts(plant) if isinstance(c, PlaneContact)]
    if cfg.contact_navigation and getattr(est.sensors, "contact", None) is None:
        raise ConfigError(
            f"key 'contact_navigation': model {est.name!r} has no sensors.contact block in its model file (docs/sensing.md)"
        )
    if cfg.contact_navigation:
        slip = float(est.sensors.contact.slip_ratio.value)  # the friction cone the navigation assumes
        if cfg.friction_pair[0] < slip:
            import warnings

            warnings.warn(
                f"contact_navigation: the contact's static friction {cfg.friction_pair[0]:g} is below the "
                f"{slip:g} the navigation assumes (model {est.name!r}, sensors.contact.slip_ratio): the "
                f"end-effector slides, and the aiding enters and releases the contact over and over",
                UserWarning,
                stacklevel=2,
            )
    try:
        return Sensing(
            plant,
            est,
            seed=cfg.sensor_seed,
            noise_scale=cfg.sensor_noise_scale,
            latency_s=cfg.sensor_latency_s,
            seabed_depth_m=cfg.seabed_depth,
            planes=planes,
            tuning=NavTuning(joint_rates=cfg.sensor_joint_rates == "drives"),
            faults=cfg.dvl_faults,
            contact_normal_W=contact_goal(cfg).normal_W if cfg.contact_navigation else None,
        )
    except ValueError as exc:  # faults asked of a model file without the DVL's fault figures
        raise ConfigError(f"key 'dvl_faults': {exc}") from None


def check_goal(cfg: ScenarioConfig, model) -> None:
    """A goal inside the vehicle's hull at t = 0 (the model file's ``scenario.hull``; the vehicle
    level at the start, so world and body axes agree) is a ConfigError."""
    hull = model.scenario_value("hull")
    p_WB0 = -model.arm_base_B
    if hull is not None and hull.contains(np.asarray(cfg.goal) - p_WB0):
        raise ConfigError(
            f"goal: {list(cfg.goal)} lies inside the vehicle's hull at t = 0 "
            f"({hull.describe()} around {[float(x) for x in np.round(p_WB0 + np.asarray(hull.center), 3)]})"
        )


def _check_surface(plant, task) -> None:
    """A vehicle that starts above the sea surface is refused (ConfigError, one line): its
    bodies' origins and, where the model file gives one, the top of its hull (the vehicle starts
    level) at the task's initial state. In a run, the buoyancy stays that of the whole displaced
    volume: the surface is not modelled as a free boundary (docs/sea.md)."""
    initial = getattr(task, "initial_q", None)
    if initial is None:
        return
    from uvms.dynamics.api import body_poses

    q0 = initial(plant)
    _, p_W = body_poses(plant, plant.create_data(), q0)
    top = float(np.min(np.asarray(p_W)[:, 2]))
    hull = plant.scenario_value("hull")
    if hull is not None:
        half = hull.radius if hull.shape == "cylinder" else hull.size[2] / 2
        top = min(top, float(q0[2] + hull.center[2] - half))
    if top < plant.surface_z:
        raise ConfigError(
            f"surface_z: the vehicle starts above the surface: its top at z = {top:.3f} m, the surface "
            f"at z = {plant.surface_z:g} m (NED: depth = z - surface_z)"
        )


@dataclass
class ScenarioRun:
    """A scenario's run: its configuration, the :class:`uvms.EpisodeResult` (``episode``), its
    summary (``episode.to_dict()``, the JSON of summary.json) and the log (``result``)."""

    config: ScenarioConfig
    summary: dict
    result: TimeSeries | None
    episode: EpisodeResult | None = None


@dataclass
class Setup:
    """A scenario before its controller: the plant, the controller's estimated model, the task and
    the physics (the simulator with the task's objects and the thrusters' response)."""

    config: ScenarioConfig
    plant: Model
    estimate: Model
    task: Task
    physics: Physics


def setup(cfg: ScenarioConfig | dict, task: Task | None = None) -> Setup:
    """Plant, estimated model, task (default :class:`ReachAndPush` of the scenario) and physics of a
    scenario; a goal inside the hull or an infeasible F_des (with ``strict_force``) is a ConfigError."""
    cfg = parse_config(cfg)
    plant = load_model(cfg.model)
    check_goal(cfg, plant)
    check_force(cfg, strict=cfg.strict_force, model=plant)
    if any(cfg.current_W):
        plant = plant.with_current(cfg.current_W)
    mm = cfg.mismatch
    est = plant.perturbed(
        mass_scale=mm.mass_scale,
        added_mass_scale=mm.added_mass_scale,
        damping_scale=mm.damping_scale,
        lift_scale=mm.lift_scale,
        volume_scale=mm.volume_scale,
    )
    sea = cfg.sea()
    if sea is not None:  # the plant's water; the controllers' estimate knows only the constant current
        plant = plant.with_sea(sea)
    task = ReachAndPush(cfg) if task is None else task
    for m in (plant, est):  # their kernels' parameters, the speed governor's gain from the cache
        prime_kernel(m)
    _check_surface(plant, task)
    if cfg.thrusters and cfg.thruster_lag:
        raise ConfigError(
            "scenario: keys 'thrusters' and 'thruster_lag': choose one (thrusters include "
            "each thruster's response, the model file's actuation.thruster_response)"
        )
    try:
        physics = Physics.for_task(
            plant,
            task,
            dt=cfg.dt,
            control_rate=cfg.control_rate,
            thrusters=ThrusterLag.of_model(plant, cfg.control_rate) if cfg.thruster_lag else None,
            sensing=_sensing(cfg, plant, est, task),
            whole_body=cfg.whole_body,
        )
    except ConfigError as exc:
        raise ConfigError(f"scenario: {exc}") from None
    return Setup(config=cfg, plant=plant, estimate=est, task=task, physics=physics)


def strategy_controller(cfg: ScenarioConfig | dict, estimate: Model, plant: Model | None = None):
    """The scenario's built-in controller (its strategy) on the controller's ``estimate`` of the
    model, through the thrusters with ``thrusters: true``.

    ``plant`` (default: the estimate) sizes what is the vehicle's and not the controller's: the
    start posture's check and the thrusters' response with ``thrusters: true``."""
    cfg = parse_config(cfg)
    if cfg.tangent_priority == "friction" and not cfg.friction_pair[0] > 0.0:
        raise ConfigError(
            "key 'tangent_priority': 'friction' leaves the contact's tangent plane to its static friction, and "
            "the contact is frictionless (key 'friction'): nothing would hold the end-effector along it"
        )
    for name, m in (("estimate", estimate), ("plant", plant)):
        if m is not None and not isinstance(m, Model):
            raise TypeError(f"{name}: expected a uvms Model (uvms.load_model), got {type(m).__name__}")
    est = estimate
    plant = estimate if plant is None else plant
    task = contact_goal(cfg)
    period = 1.0 / cfg.control_rate
    _, working = postures(cfg, plant)
    if isinstance(working, str):  # "capacity"; with whole-body contact, every body's shapes kept clear
        working = capacity_posture(est, task, body_shapes=cfg.whole_body)
    try:
        if cfg.strategy == "coupled":
            ctrl: Controller = CoupledController(
                est,
                task,
                sized_gains(cfg.gains, est, period),
                period,
                normal_priority=cfg.normal_priority,
                posture=working,
                odometry_hold=cfg.odometry_hold,
                trajectory=cfg.trajectory,
                tangent_priority=cfg.tangent_priority,
            )
        else:
            from uvms.control.decoupled import DecoupledController  # with SciPy's optimisers: ~0.4 s

            ctrl = DecoupledController(
                est,
                task,
                cfg.gains,
                period,
                threshold=cfg.threshold,
                normal_priority=cfg.normal_priority,
                posture=working,
                decomposition=cfg.decomposition,
                arm_path=cfg.arm_path,
                odometry_hold=cfg.odometry_hold,
                trajectory=cfg.trajectory,
                tangent_priority=cfg.tangent_priority,
            )
    except ValueError as exc:  # a gain sized for another joint count, an axis the model lacks
        raise ConfigError(f"scenario: {exc}") from None
    nav = getattr(est.sensors, "navigation", None) if cfg.sensors != "off" and est.sensors is not None else None
    if nav is not None:  # without a velocity measurement: hold, stop translating (docs/sensing.md)
        from uvms.control.fallback import NavigationFallback

        ctrl = NavigationFallback(ctrl, est, float(nav.dvl_timeout_s.value))
    if cfg.failed_thrusters and not cfg.thrusters:
        raise ConfigError("scenario: key 'failed_thrusters' needs thrusters: true (the thrusters as the actuators)")
    if cfg.thrusters:
        from uvms.control.allocation import ThrusterActuation, thruster_set

        # the plant's thrusters respond as the plant model says; the controller sees its estimate's
        ctrl = ThrusterActuation(
            ctrl, thruster_set(plant), period, estimate=thruster_set(est), failures=cfg.thruster_failures
        )
    return ctrl


def build(cfg: ScenarioConfig):
    """Plant model, estimated model, simulator, controller and initial state of a scenario
    (the pieces of :func:`setup` and :func:`strategy_controller`)."""
    s = setup(cfg)
    ctrl = strategy_controller(s.config, s.estimate, s.plant)
    assert isinstance(s.task, ReachAndPush)  # setup's default task
    return s.plant, s.estimate, s.physics.simulator, ctrl, s.task.initial_q(s.plant)


def run_episode(s: Setup, controller, progress: Callable[[float, float], None] | None = None) -> EpisodeResult:
    """The scenario's episode with ``controller``, for ``duration`` s: its :class:`uvms.EpisodeResult`."""
    return Episode(s.physics, s.task, controller).run(s.config.duration, progress=progress)


def run_scenario(cfg: ScenarioConfig | dict, progress: Callable[[float, float], None] | None = None) -> ScenarioRun:
    """Run one scenario with its strategy's controller; a diverged run returns its partial log
    with ``summary['diverged']``."""
    s = setup(cfg)
    ep = run_episode(s, strategy_controller(s.config, s.estimate, s.plant), progress)
    return ScenarioRun(config=s.config, summary=ep.to_dict(), result=ep.result, episode=ep)
