"""One reach-and-push scenario of the paper's Section 4: configuration, run and metrics.

The world frame is NED with its origin at the arm base at t = 0 (the paper: "the world
coordinates are represented at the point of contact between the base of the manipulator and
the vehicle"). The end-effector's reference starts where the end-effector actually is at t = 0,
which is neither of the paper's two inconsistent start points (docs/scenario.md).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_serializer, model_validator

from uvms.control.coupled import CoupledController, capacity_posture
from uvms.control.gains import Gains, sized_gains
from uvms.control.task import ContactTask, tangent_basis
from uvms.episode import Episode, EpisodeResult, Physics, Task
from uvms.errors import ConfigError, format_validation_error
from uvms.experiments.feasibility import check_force, scenario_feasible_force
from uvms.model import DEFAULT_MODEL, Model, load_model
from uvms.rotations import tilt as tilt_of
from uvms.sim import PlaneContact, Result, ThrusterLag
from uvms.sim.collisions import collision_reason
from uvms.validate import variant_keys

Vec3 = tuple[float, float, float]
Vec6 = tuple[float, float, float, float, float, float]


@dataclass(frozen=True)
class SuccessCriteria:
    """When a run counts as a success (docs/scenario.md): contact, the vehicle upright, no joint
    pinned at a limit, F_des held, not diverged, and holding still over the last ``window_s`` of
    contact (tangential excursion <= 1 cm peak-to-peak, force ripple <= 5% of F_des)."""

    window_s: float = 30.0  # judged over the last 30 s of contact
    max_tilt_deg: float = 20.0  # tilt of the vehicle's z axis from the vertical, whole run (ours: 3x the
    # worst roll of the 80 Table 1 runs, 6.3 deg)
    force_tolerance: float = 0.05  # |steady force - F_des| <= 5% F_des
    tangential_p2p_m: float = 0.01  # end-effector excursion along the contact plane, peak-to-peak
    ripple_ratio: float = 0.05  # force ripple, peak-to-peak, relative to F_des
    pinned_tolerance_rad: float = 0.01  # a joint this close to a limit ...
    pinned_fraction: float = 0.1  # ... for more than this fraction of the window is pinned
    saturation_ratio: float = 0.999  # an actuator at this fraction of its limit is saturated
    # A tangential motion that grows tenfold between the first and the last third of the window
    # is unstable, however small it still is (above a floor of round-off): the decoupled strategy
    # at the paper's stiff goal grows from round-off, 2e-8 m p2p at 150 s, to a 6 cm limit cycle
    # by ~220 s, which the 1 cm bound alone would only see in longer runs.
    growth_ratio: float = 10.0
    growth_floor_m: float = 1e-9


CRITERIA = SuccessCriteria()


class Mismatch(BaseModel):
    """Errors of the controller's estimated model relative to the plant (scale factors).

    The paper says only that the estimate "does not match exactly" the simulated model. Ours: a
    3% weighing error on every mass and inertia, 1% on displaced volumes, added masses from strip
    theory 20% low, damping and lift 25% high (typical spread between strip-theory/empirical
    coefficients and tank tests, Fossen 2011 Ch. 6)."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    mass_scale: float = Field(1.03, gt=0)
    added_mass_scale: float = Field(0.8, gt=0)
    damping_scale: float = Field(1.25, gt=0)
    lift_scale: float = Field(1.25, gt=0)
    volume_scale: float = Field(1.01, gt=0)


class WavesConfig(BaseModel):
    """The ``waves:`` block (docs/sea.md): linear (Airy) waves over the scenario. ``kind``
    ``regular``: one wave of ``height`` (crest to trough, m) and ``period`` (s); ``jonswap``: an
    irregular long-crested sea of significant height ``hs`` (m), peak period ``tp`` (s), peak
    enhancement ``gamma``, drawn as ``components`` waves from ``seed``. Both travel towards
    ``direction`` (degrees from north towards east, NED). ``water_depth`` (m) defaults to the
    scenario's seabed below its surface (``seabed_depth - surface_z``)."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    kind: Literal["regular", "jonswap"]
    height: float | None = Field(None, ge=0, description="regular: crest-to-trough height, m")
    period: float | None = Field(None, gt=0, description="regular: period, s")
    hs: float | None = Field(None, ge=0, description="jonswap: significant wave height, m")
    tp: float | None = Field(None, gt=0, description="jonswap: peak period, s")
    gamma: float = Field(3.3, ge=1, le=10, description="jonswap: peak enhancement factor")
    components: int = Field(32, ge=1, le=1000, description="jonswap: number of wave components")
    seed: int = Field(0, ge=0, description="jonswap: seed of the components' frequencies and phases")
    direction: float = Field(0.0, description="direction the waves travel towards, degrees from north towards east")
    water_depth: float | None = Field(
        None, gt=0, description="water depth for the dispersion relation, m (default: seabed_depth - surface_z)"
    )

    @model_validator(mode="after")
    def _kind_keys(self):
        keys = {"regular": ("height", "period"), "jonswap": ("hs", "tp")}
        variant_keys(self, keys, self.kind, f"{self.kind} waves take", "kind")
        return self


class CurrentVariation(BaseModel):
    """The ``current_variation:`` block: a first-order Gauss-Markov current added to
    ``current_W`` (docs/sea.md), per NED axis of stationary standard deviation ``sigma`` (m/s)
    and time constant ``time_constant`` (s), from ``seed``."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    sigma: Vec3
    time_constant: float = Field(gt=0)
    seed: int = Field(0, ge=0)

    @field_validator("sigma")
    @classmethod
    def _sigma(cls, v):
        if not all(math.isfinite(x) and x >= 0 for x in v):
            raise ValueError(f"expected 3 finite numbers >= 0 (m/s), got {list(v)}")
        return v


class ScenarioConfig(BaseModel):
    """A scenario, validated. All values SI (m, N, N/m, s)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    strategy: Literal["coupled", "decoupled"] = "coupled"
    goal: Vec3 = Field((2.0, 0.0, -2.0), description="object centre, world NED, m")
    stiffness: float = Field(1e3, gt=0, description="environment stiffness Ke, N/m")
    force_des: float = Field(50.0, gt=0, description="desired contact force, N (paper: 100 N; docs/scenario.md)")
    threshold: float | None = Field(None, gt=0, description="task-decomposition threshold L, m (default: arm length)")
    decomposition: Literal["distance", "reachable"] = Field(
        "distance", description="decoupled switch: Algorithm 1's distance test, or ours: the goal is reachable"
    )
    arm_path: Literal["cartesian", "joint"] = Field(
        "cartesian",
        description="decoupled arm reference after the switch: a straight Cartesian cycloid, "
        "or ours: a joint-space cycloid to an inverse-kinematics solution for the goal",
    )
    trajectory: Literal["cycloid", "planned"] = Field(
        "cycloid",
        description="the approach: the paper's cycloids, or ours: the whole UVMS's path planned and "
        "time-parameterised under the thrusters' and joints' limits (TOPP-RA, uvms[plan]; docs/control.md)",
    )
    duration: float = Field(150.0, gt=0)
    model: str = DEFAULT_MODEL
    trajectory_time: float = Field(60.0, gt=0, description="cycloid duration t_f, s")
    arm_trajectory_time: float = Field(20.0, gt=0, description="arm cycloid after the switch (decoupled), s")
    force_start_radius: float = Field(
        0.01, gt=0, description="force control starts within this distance of the goal, m"
    )
    dt: float = Field(1e-3, gt=0, description="physics step, s")
    control_rate: float = Field(10.0, gt=0, description="controller rate, Hz")
    current_W: Vec3 = (0.0, 0.0, 0.0)
    current_profile: tuple[tuple[float, float], ...] | None = Field(
        None,
        description="the current's profile: rows [depth below the surface m, factor on current_W], depths "
        "increasing; linear between rows, the end rows' factors beyond (docs/sea.md). Default: uniform",
    )
    current_variation: CurrentVariation | None = Field(
        None,
        description="a slowly varying current added to current_W: first-order Gauss-Markov per NED axis "
        "(sigma m/s, time_constant s, seed; docs/sea.md). Default: none",
    )
    surface_z: float = Field(
        -5.0,
        description="the sea surface, world NED z, m: depth = z - surface_z (default "
        "5 m above the arm base at t = 0: the reproduction's shallowest goal, z = -3 m, keeps "
        "the vehicle 1 m or more under water; docs/sea.md). A vehicle that starts above it is refused",
    )
    waves: WavesConfig | None = Field(
        None, description="linear waves: a regular wave or a JONSWAP sea (docs/sea.md). Default: none"
    )
    contact_damping: float = Field(0.0, ge=0, description="contact damping, N s/m (paper: none)")
    friction: float | tuple[float, float] = Field(
        0.0,
        description="Coulomb friction of the contact plane: a coefficient, or [mu_s, mu_k] (static, kinetic; "
        "mu_k <= mu_s), by an anchored tangential spring (docs/contact.md); 0: frictionless, as the paper",
    )
    collisions: Literal["fail", "allow", "off"] = Field(
        "off",
        description="whole-body contact: every link's collision shapes touch the object, and a contact by a "
        "body other than the end-effector is recorded (summary 'collisions'); 'fail': it fails the run "
        "(reason 'collision'), 'allow': recorded only; 'off' (default, the paper's): the end-effector "
        "point alone (docs/contact.md)",
    )
    thruster_lag: bool = Field(
        False,
        description="the thrusters' response on the vehicle's generalised force: the "
        "model file's actuation.thruster_response (Nessie: 0.55 Hz first order after one "
        "10 Hz sample); the paper leaves it out",
    )
    thrusters: bool = Field(
        False,
        description="the vehicle's thrusters as its actuators (allocation by constrained "
        "least squares, per-thruster limits and the model's response, actuation.thruster_response: "
        "Nessie 0.55 Hz after one sample, BlueROV2 T200 3.98 Hz; uvms.control.allocation); "
        "the paper has none",
    )
    normal_priority: Literal["force", "position"] = "force"
    sensors: Literal["off", "nominal"] = Field(
        "off",
        description="'nominal': the controllers see the navigation's estimate from the model file's sensors "
        "(uvms.sensing, docs/sensing.md); 'off': the true state, as the paper",
    )
    # le: uvms.sensing.sensors.MAX_NOISE_SCALE (not imported here: a scenario without sensors needs no sensing)
    sensor_noise_scale: float = Field(
        1.0,
        ge=0,
        le=1000.0,
        description="multiplies every sensor noise figure "
        "(0: exact readings; at most 1000: beyond any sensor, and the filters' "
        "covariances stay finite)",
    )
    sensor_latency_s: float | None = Field(
        None, ge=0, description="every sensor's latency, s (default: the model file's)"
    )
    sensor_seed: int = Field(0, ge=0, description="seed of the sensors' noise")
    sensor_joint_rates: Literal["drives", "encoders"] = Field(
        "drives",
        description="the arm's joint rates: 'drives' the drives' velocity channel where the model file's "
        "encoders have one; 'encoders' differentiated from the encoder angles (g-h filter; docs/sensing.md)",
    )
    odometry_hold: bool = Field(
        True,
        description="with sensors: in contact the controllers hold still in the "
        "navigation's odometry frame (no acoustic fixes; REP 105); false: on the map estimate",
    )
    seabed_depth: float = Field(
        5.0,
        description="depth of a flat seabed under the scenario, world NED z, m (the DVL's "
        "beams range to it; ours: 5 m below the arm base at t = 0, 6.5-7 m below the vehicle)",
    )
    dvl_faults: bool = Field(
        False,
        description="with sensors: the DVL's random bottom-lock losses and outlier pings "
        "(the model file's sensors.dvl dropout_rate_per_s, dropout_mean_s, spike_rate_per_s, "
        "spike_mps; docs/sensing.md); false: the DVL fails only where its beams find no bottom",
    )
    failed_thrusters: tuple[str, ...] | dict[str, float] | tuple[dict[str, float | str], ...] = Field(
        (),
        description="thrusters that fail (names from the model file's actuation.thrusters; needs "
        "thrusters: true): a list of names (failed from the start), a mapping {name: t_fail} or a list of "
        "{name: ..., at_s: ...}; the allocation goes on without them (docs/scenario.md)",
    )
    strict_force: bool = Field(
        False,
        description="F_des above the strategy's feasible force at the goal is an error "
        "(default: a warning; uvms.experiments.feasibility)",
    )
    start_posture: tuple[float, ...] | None = Field(
        None,
        description="arm joint angles at t = 0, rad, one per joint of the model (default: the model "
        "file's scenario.stowed_posture, else the middle of every joint's range)",
    )
    working_posture: tuple[float, ...] | Literal["capacity"] | None = Field(
        None,
        description="the arm's null-space posture, rad, one per joint, or 'capacity': the posture holding "
        "F_des with the most actuator margin (uvms.control.coupled.capacity_posture). Default: coupled "
        "'capacity'; decoupled the model file's scenario.working_posture, else 'capacity'",
    )
    mismatch: Mismatch = Mismatch()
    gains: Gains = Gains()

    @classmethod
    def model_validate(cls, obj, *, strict: bool | None = None, **kwargs):
        """Validate strictly (docs/scenario.md): a number is a number, not ``true`` nor ``"50"``; a
        flag is ``true`` or ``false``, not ``"yes"``; lists are read as the tuples they hold."""
        return super().model_validate(_plain(obj), strict=True if strict is None else strict, **kwargs)

    @model_validator(mode="before")
    @classmethod
    def _model_defaults(cls, data):
        if isinstance(data, dict):
            _refuse_nonfinite(data)
            data = _merged(_plain(model_defaults(data.get("model", cls.model_fields["model"].default))), data)
        return data

    @field_validator("friction")
    @classmethod
    def _friction(cls, v):
        pair = (v, v) if isinstance(v, (int, float)) else tuple(v)
        if not all(math.isfinite(x) and x >= 0 for x in pair):
            raise ValueError(f"expected a coefficient or [mu_s, mu_k], finite and >= 0, got {v!r}")
        if pair[1] > pair[0]:
            raise ValueError(
                f"the kinetic coefficient mu_k = {pair[1]:g} exceeds the static mu_s = {pair[0]:g}; "
                f"expected mu_k <= mu_s"
            )
        return v

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        # frictionless (the default) is left out of the dump: the configuration files, run folders'
        # identities and cache keys of every frictionless run stay those written before the key existed
        # likewise the paper's trajectory (``cycloid``, the default)
        data = handler(self)
        if isinstance(data, dict) and not any(self.friction_pair):
            data.pop("friction", None)
        if isinstance(data, dict):  # the options at their defaults (off) left out, as friction 0
            if self.trajectory == "cycloid":
                data.pop("trajectory", None)
            if not self.dvl_faults:
                data.pop("dvl_faults", None)
            if not self.failed_thrusters:
                data.pop("failed_thrusters", None)
            if self.collisions == "off":
                data.pop("collisions", None)
        # the sea's keys at their defaults, likewise: still water under the default surface
        if isinstance(data, dict):
            for key in ("current_profile", "current_variation", "waves"):
                if getattr(self, key) is None:
                    data.pop(key, None)
            if self.surface_z == type(self).model_fields["surface_z"].default:
                data.pop("surface_z", None)
        return data

    @field_validator("failed_thrusters")
    @classmethod
    def _failed(cls, v):
        entries = v.items() if isinstance(v, dict) else [(e, 0.0) if isinstance(e, str) else e for e in v]
        seen = set()
        for e in entries:
            if isinstance(e, dict):
                if set(e) - {"name", "at_s"} or not isinstance(e.get("name"), str):
                    raise ValueError(f"expected a name, or {{name: ..., at_s: ...}}, got {dict(e)}")
                e = (e["name"], e.get("at_s", 0.0))
            name, t = e
            if isinstance(t, str) or not (math.isfinite(float(t)) and float(t) >= 0):
                raise ValueError(f"thruster {name!r}: expected a failure time >= 0 in s, got {t!r}")
            if name in seen:
                raise ValueError(f"thruster {name!r} is named twice")
            seen.add(name)
        return v

    @property
    def thruster_failures(self) -> tuple[tuple[str, float], ...]:
        """``failed_thrusters`` as (name, time of failure s), in the order given (0: from the start)."""
        f = self.failed_thrusters
        if isinstance(f, dict):
            return tuple((k, float(t)) for k, t in f.items())
        return tuple((e, 0.0) if isinstance(e, str) else (e["name"], float(e.get("at_s", 0.0))) for e in f)

    @field_validator("current_profile")
    @classmethod
    def _profile(cls, v):
        if v is None:
            return v
        if len(v) == 0 or any(len(r) != 2 for r in v):
            raise ValueError("expected rows [depth m, factor]")
        d = [r[0] for r in v]
        if any(b <= a for a, b in zip(d, d[1:])) or d[0] < 0:
            raise ValueError(f"expected depths >= 0 and increasing, got {d}")
        return v

    def sea(self):
        """The :class:`uvms.dynamics.sea.Sea` of the scenario's surface, waves and current, or
        None for still water under the default surface (the plant then stays the model as loaded)."""
        from uvms.dynamics.sea import GaussMarkov, Sea

        w, cv = self.waves, self.current_variation
        if (
            w is None
            and self.current_profile is None
            and cv is None
            and self.surface_z == type(self).model_fields["surface_z"].default
        ):
            return None
        depth = w.water_depth if w is not None and w.water_depth is not None else self.seabed_depth - self.surface_z
        if not depth > 0:
            raise ConfigError(
                f"key 'seabed_depth': the seabed (z = {self.seabed_depth:g} m) must lie below the "
                f"surface (surface_z = {self.surface_z:g} m) for waves; or give waves.water_depth"
            )
        kw = dict(
            surface_z=self.surface_z,
            water_depth=depth,
            current_profile=np.zeros((0, 2)) if self.current_profile is None else np.array(self.current_profile),
            current_variation=None if cv is None else GaussMarkov(cv.sigma, cv.time_constant, cv.seed),
        )
        if w is None:
            return Sea.still(**kw)
        if w.kind == "regular":
            return Sea.regular(w.height, w.period, w.direction, **kw)
        return Sea.jonswap(w.hs, w.tp, w.direction, gamma=w.gamma, seed=w.seed, components=w.components, **kw)

    @property
    def friction_pair(self) -> tuple[float, float]:
        """``friction`` as (mu_s, mu_k)."""
        f = self.friction
        return (float(f), float(f)) if isinstance(f, (int, float)) else (float(f[0]), float(f[1]))

    @field_validator("goal", "current_W")
    @classmethod
    def _finite(cls, v):
        if not all(math.isfinite(x) for x in v):
            raise ValueError(f"expected 3 finite numbers, got {list(v)}")
        return v


def model_defaults(model: str) -> dict:
    """The scenario keys the model changes when a scenario leaves them out: its model file's
    ``scenario.defaults`` (docs/model-files.md). A model that does not load has none here (its
    error is the scenario's, when it is built)."""
    try:
        block = load_model(model).scenario
    except Exception:  # noqa: BLE001 -- reported where the model is loaded for the run
        return {}
    return dict(block.defaults.value) if block is not None and block.defaults is not None else {}


def _plain(x):
    """Scenario data as strict validation reads it: lists as tuples, NumPy scalars as Python
    numbers, paths as strings; validated models unchanged."""
    import os

    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return tuple(_plain(v) for v in x)
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, os.PathLike):
        return os.fspath(x)
    return x


def _refuse_nonfinite(data, loc: str = "") -> None:
    """A NaN or infinite number anywhere in a scenario (a gain, a goal) is refused when it is
    validated, naming its key, not found later as a divergence."""
    items = data.items() if isinstance(data, dict) else enumerate(data) if isinstance(data, (list, tuple)) else ()
    for k, v in items:
        key = f"{loc}.{k}" if loc else str(k)
        if isinstance(v, float) and not math.isfinite(v):
            raise ValueError(f"key '{key}': expected a finite number, got {v}")
        _refuse_nonfinite(v, key)


def _merged(defaults: dict, data: dict) -> dict:
    """``data`` over ``defaults``, nested mappings key by key (a value that is not a mapping, such
    as a validated Gains, replaces the default whole)."""
    out = dict(defaults)
    for k, v in data.items():
        out[k] = _merged(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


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
        )
    except ValueError as exc:  # faults asked of a model file without the DVL's fault figures
        raise ConfigError(f"key 'dvl_faults': {exc}") from None


def _check_goal(cfg: ScenarioConfig, model) -> None:
    """A goal inside the vehicle's hull at t = 0 (the model file's ``scenario.hull``; the vehicle
    level at the start, so world and body axes agree) is a ConfigError."""
    hull = model.scenario_value("hull")
    p_WB0 = -model.arm_base_B
    if hull is not None and hull.contains(np.asarray(cfg.goal) - p_WB0):
        raise ConfigError(
            f"goal: {list(cfg.goal)} lies inside the vehicle's hull at t = 0 "
            f"({hull.describe()} around {list(np.round(p_WB0 + np.asarray(hull.center), 3))})"
        )


#: scenario keys only the sensors use (``sensors: nominal``), each with its default
SENSOR_KEYS = {
    "sensor_noise_scale": 1.0,
    "sensor_latency_s": None,
    "sensor_seed": 0,
    "sensor_joint_rates": "drives",
    "odometry_hold": True,
    "dvl_faults": False,
}
#: scenario keys only the built-in strategies' controllers use (not a user's ``--controller``)
BUILT_IN_KEYS = {"normal_priority": "force", "working_posture": None, "thrusters": False, "failed_thrusters": ()}


def unused_keys(cfg: ScenarioConfig, controller: bool = False, strategy: bool = True) -> list[tuple[str, str]]:
    """The keys of ``cfg`` set away from their defaults that its run would not use: ``(key, why)``
    each. The decoupled strategy's keys under another strategy or a user's controller
    (``controller``; :func:`uvms.experiments.feasibility.decoupled_only`), a threshold with the
    reachable decomposition, the built-in controllers' keys with a user's controller, the sensors'
    keys with the sensors off. ``uvms run`` refuses each (docs/scenario.md); a sweep the sensors'
    alone (``strategy=False``: a grid over the strategies shares the decoupled one's keys)."""
    from uvms.experiments.feasibility import DECOUPLED_ONLY, decoupled_only

    out = decoupled_only(cfg.strategy, {k: getattr(cfg, k) for k in DECOUPLED_ONLY}, controller) if strategy else []
    if strategy and cfg.decomposition == "reachable" and cfg.threshold is not None and not out:
        out.append(("threshold", "the reachable decomposition uses no threshold"))
    if controller:
        out += [
            (k, "only the built-in strategies' controllers use it; --controller runs your own controller")
            for k, unset in BUILT_IN_KEYS.items()
            if getattr(cfg, k) != unset
        ]
    if cfg.sensors == "off":
        out += [
            (
                k,
                "only the sensors use it, and the sensors are off (the controllers see the true state); "
                "set sensors: nominal (uvms run --sensors nominal)",
            )
            for k, unset in SENSOR_KEYS.items()
            if getattr(cfg, k) != unset
        ]
    return out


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


def parse_config(data: dict | ScenarioConfig) -> ScenarioConfig:
    """``data`` (a mapping of scenario keys, or a ``ScenarioConfig``) as a validated
    ``ScenarioConfig``; a bad key or value raises ``ConfigError`` naming it."""
    if isinstance(data, ScenarioConfig):
        return data
    try:
        return ScenarioConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error("scenario", exc)) from None


@dataclass
class ScenarioOutput:
    """A scenario's run: its configuration, the :class:`uvms.EpisodeResult` (``episode``), its
    summary (``episode.to_dict()``, the JSON of summary.json) and the log (``result``)."""

    config: ScenarioConfig
    summary: dict
    result: Result | None
    episode: EpisodeResult | None = None


def contact_task(cfg: ScenarioConfig) -> ContactTask:
    """The task as the controllers know it (goal, F_des, timing), from the scenario."""
    return ContactTask(
        goal_W=tuple(cfg.goal),
        force_des=cfg.force_des,
        trajectory_time=cfg.trajectory_time,
        force_start_radius=cfg.force_start_radius,
        arm_trajectory_time=cfg.arm_trajectory_time,
    )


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
    """Plant, estimated model, task (default :class:`PushTask` of the scenario) and physics of a
    scenario; a goal inside the hull or an infeasible F_des (with ``strict_force``) is a ConfigError."""
    cfg = parse_config(cfg)
    plant = load_model(cfg.model)
    _check_goal(cfg, plant)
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
    task = PushTask(cfg) if task is None else task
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
            whole_body=cfg.collisions != "off",
        )
    except ConfigError as exc:
        raise ConfigError(f"scenario: {exc}") from None
    return Setup(config=cfg, plant=plant, estimate=est, task=task, physics=physics)


def strategy_controller(s: Setup):
    """The scenario's built-in controller (its strategy) on the estimated model, through the
    thrusters with ``thrusters: true``."""
    cfg, plant, est = s.config, s.plant, s.estimate
    task = contact_task(cfg)
    period = 1.0 / cfg.control_rate
    _, working = postures(cfg, plant)
    if isinstance(working, str):  # "capacity"; with whole-body contact, every body's shapes kept clear
        working = capacity_posture(est, task, body_shapes=cfg.collisions != "off")
    try:
        if cfg.strategy == "coupled":
            ctrl = CoupledController(
                est,
                task,
                sized_gains(cfg.gains, est, period),
                period,
                normal_priority=cfg.normal_priority,
                posture=working,
                odometry_hold=cfg.odometry_hold,
                trajectory=cfg.trajectory,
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
    ctrl = strategy_controller(s)
    return s.plant, s.estimate, s.physics.simulator, ctrl, s.task.initial_q(s.plant)


def postures(cfg: ScenarioConfig, model) -> tuple[np.ndarray, np.ndarray | str]:
    """The start posture and the working posture (or "capacity") of a scenario, sized from the
    model (defaults: its model file's ``scenario.stowed_posture`` and, for the decoupled strategy,
    ``scenario.working_posture``); a posture of the wrong length or outside the joint limits is a
    ConfigError naming the key."""
    nj = model.nj
    start = cfg.start_posture if cfg.start_posture is not None else model.scenario_value("stowed_posture")
    start = model.joint_middle() if start is None else np.asarray(start, dtype=float)
    working = cfg.working_posture
    if working is None:
        working = (model.scenario_value("working_posture") or "capacity") if cfg.strategy == "decoupled" else "capacity"
    for key, v in (("start_posture", start), ("working_posture", working)):
        if isinstance(v, str):
            continue
        v = np.asarray(v, dtype=float)
        if v.shape != (nj,):
            raise ConfigError(
                f"scenario: key '{key}': expected {nj} joint angles for model {model.name} "
                f"({', '.join(model.joint_names)}), got {v.size}"
            )
        if not np.all(np.isfinite(v)) or np.any(v < model.lower - 1e-9) or np.any(v > model.upper + 1e-9):
            raise ConfigError(
                f"scenario: key '{key}': {np.round(v, 3).tolist()} is outside the joint limits "
                f"[{np.round(model.lower, 3).tolist()}, {np.round(model.upper, 3).tolist()}]"
            )
    return start, (working if isinstance(working, str) else np.asarray(working, dtype=float))


def run_episode(s: Setup, controller, progress: Callable[[float, float], None] | None = None) -> EpisodeResult:
    """The scenario's episode with ``controller``, for ``duration`` s: its :class:`uvms.EpisodeResult`."""
    return Episode(s.physics, s.task, controller).run(s.config.duration, progress=progress)


def run_scenario(cfg: ScenarioConfig | dict, progress: Callable[[float, float], None] | None = None) -> ScenarioOutput:
    """Run one scenario with its strategy's controller; a diverged run returns its partial log
    with ``summary['diverged']``."""
    s = setup(cfg)
    ep = run_episode(s, strategy_controller(s), progress)
    return ScenarioOutput(config=s.config, summary=ep.to_dict(), result=ep.result, episode=ep)


NO_REFERENCE = {"ref_x": float("nan"), "ref_y": float("nan"), "ref_z": float("nan")}


class PushTask(Task):
    """The paper's reach-and-push (Section 4) as a :class:`uvms.Task`, built from a
    :class:`ScenarioConfig`: the contact plane through the goal (normal ``contact_task.normal_W``,
    stiffness ``stiffness``, damping ``contact_damping``), the start posture (``initial_q``), the
    columns every run logs (``f_n``, ``force_active``, ``ref_x``, ``ref_y``, ``ref_z``: a
    controller that logs them keeps its own; for one that does not, the contact force along the
    normal, force control "active" while in contact, and no reference, NaN), the metrics of
    docs/scenario.md and the verdict with every reason (``criteria``, :class:`SuccessCriteria`).
    The episode ends early only when it diverges."""

    def __init__(self, config: ScenarioConfig | dict, criteria: SuccessCriteria = CRITERIA):
        super().__init__(parse_config(config))
        self.criteria = criteria
        self.contact_task = contact_task(self.config)
        n = np.asarray(self.contact_task.normal_W, dtype=float)
        self._n_W = n / np.linalg.norm(n)
        self._model = None

    def contacts(self, model) -> tuple:
        """The object: a plane through the goal with the scenario's normal, stiffness and damping."""
        cfg = self.config
        return (
            PlaneContact(
                tuple(cfg.goal),
                self.contact_task.normal_W,
                cfg.stiffness,
                cfg.contact_damping,
                friction=cfg.friction_pair,
            ),
        )

    def initial_q(self, model) -> np.ndarray:
        """The vehicle level and at rest with the arm base at the world origin, the arm at its
        start posture (:func:`postures`)."""
        start, _ = postures(self.config, model)
        q0 = model.neutral()
        q0[:3] = -model.arm_base_B
        q0[7:] = start
        return q0

    def initialize_episode(self, physics: Physics, rng) -> None:
        """Put the UVMS at rest at :meth:`initial_q` (``rng`` is not used: the start is
        deterministic)."""
        self._model = physics.model
        self._sensing = getattr(physics.simulator, "sensing", None)
        self._collisions = getattr(physics.simulator, "collisions", None)  # whole-body contact's record
        physics.reset(self.initial_q(physics.model))

    def log(self, physics: Physics) -> dict[str, float]:
        """The task's columns: the normal force ``f_n``, ``force_active`` (in contact) and no
        reference (NaN; a built-in controller logs its own)."""
        f_n = float(self._n_W @ physics.f_W)
        return {"f_n": f_n, "force_active": float(f_n > 0.0), **NO_REFERENCE}

    def metrics(self, result: EpisodeResult) -> dict:
        """The figures of docs/scenario.md (:func:`push_metrics`)."""
        sensing = getattr(self, "_sensing", None)
        out = push_metrics(
            self.config,
            self._model or load_model(self.config.model),
            result.result,
            self.criteria,
            navigation=sensing.navigation() if sensing is not None else None,
        )
        record = getattr(self, "_collisions", None)
        if record is not None and self.config.collisions != "off":
            out["collisions"] = record()
        return out

    def verdict(self, result: EpisodeResult) -> tuple[bool, list[str]]:
        """Every failed criterion (:func:`judge`), after the termination's (a divergence)."""
        reasons = list(result.termination) + judge(self.config, result.metrics, self.criteria)
        return not reasons, reasons

    def report(self, result: EpisodeResult) -> str:
        """The lines ``uvms run`` prints for ``result``: contact, force, errors, holding still, the
        verdict."""
        m = result.metrics

        def num(x, fmt):
            return "n/a" if x is None or x != x else format(x, fmt)

        from uvms.files import seconds

        verdict = "success" if result.success else f"FAILED: {result.reason or 'see summary.json'}"
        contact = f"contact at {seconds(m['contact_time_s'])}" if m.get("contact") else "no contact"
        return (
            f"{contact}, steady force {num(m['steady_force_n'], '.1f')} N "
            f"(F_des {m['force_des']:g} N), position GRMS {num(m['position_grms_m'], '.3f')} m, force GRMS "
            f"{num(m['force_grms_n'], '.2f')} N, joint limits hit: {', '.join(m['joint_limit_hits']) or 'none'}, "
            f"wall {seconds(result.wall_time_s)}; {verdict}"
        )


def grms(e: np.ndarray) -> float:
    """Generalised root-mean-square error, paper Eq. 22: sqrt(1/N sum |e_k|^2)."""
    e = np.asarray(e, dtype=float)
    if e.size == 0:
        return float("nan")
    if e.ndim == 1:
        return float(np.sqrt(np.mean(e**2)))
    return float(np.sqrt(np.mean(np.sum(e**2, axis=1))))


def push_metrics(
    cfg: ScenarioConfig,
    plant,
    result: Result | None,
    criteria: SuccessCriteria = CRITERIA,
    navigation: dict | None = None,
) -> dict:
    """Metrics of a run (keys documented in docs/scenario.md; the verdict is :func:`judge`'s).

    * position GRMS over the whole run, end-effector against its reference trajectory;
      relative to the distance from the start of the arm base (the world origin) to the goal,
      the normaliser that reproduces the paper's Table 1 (0.13 m / 2.83 m = 4.6%);
    * force GRMS over the contact phase (from the start of force control), F_des - F;
      relative to F_des.

    ``navigation``: the run's :meth:`uvms.sensing.Sensing.navigation` (with sensors), kept as the
    summary's ``navigation`` block.
    """
    goal = np.asarray(cfg.goal, dtype=float)
    out = {
        "strategy": cfg.strategy,
        "goal": list(cfg.goal),
        "stiffness": cfg.stiffness,
        "force_des": cfg.force_des,
        "duration_s": cfg.duration,
        "threshold_m": cfg.threshold if cfg.threshold is not None else plant.arm_length,
        "position_grms_m": float("nan"),
        "relative_position_error": float("nan"),
        "position_grms_free_m": float("nan"),
        "force_grms_n": float("nan"),
        "relative_force_error": float("nan"),
        "contact": False,
        "contact_time_s": None,
        "force_start_time_s": None,
        "steady_force_n": float("nan"),
        "joint_limit_hits": [],
        "max_roll_deg": float("nan"),
        "max_pitch_deg": float("nan"),
        "max_joint_speed": float("nan"),
        "max_vehicle_force_ratio": float("nan"),
        "switch_time_s": None,
        "tangential_p2p_m": float("nan"),
        "tangential_growth_per_s": float("nan"),
        "force_ripple_n": float("nan"),
        "saturated_fraction": float("nan"),
        "window_s": float("nan"),
        "max_tilt_deg": float("nan"),
        "pinned_joints": [],
        "max_feasible_force_n": float("nan"),
        "force_feasible": None,
        "samples": 0,
    }
    if cfg.failed_thrusters:  # the failed thrusters and when they failed (the feasible force is without them)
        out["failed_thrusters"] = {n: t for n, t in cfg.thruster_failures}
    if cfg.strategy in ("coupled", "decoupled"):
        cap = scenario_feasible_force(cfg)
        out["max_feasible_force_n"] = cap.force_n
        out["force_feasible"] = bool(cfg.force_des <= cap.force_n + 1e-6)
    if result is None or len(result.t) == 0:
        return out
    out["samples"] = len(result.t)
    # from the arrays (the columns of Result.to_pandas; no pandas import for a summary)
    t = np.asarray(result.t, dtype=float)
    ee = np.asarray(result.p_WE, dtype=float)
    ref = np.column_stack([result.extra[k] for k in ("ref_x", "ref_y", "ref_z")])
    out["position_grms_m"] = grms(ref - ee)
    out["relative_position_error"] = out["position_grms_m"] / float(np.linalg.norm(goal))
    f_n = np.asarray(result.extra["f_n"], dtype=float)  # what the controller measured: the truth without sensors
    if cfg.sensors != "off":  # the controller's f_n is the navigation's filtered estimate: judge the true force
        n_W = np.asarray(contact_task(cfg).normal_W, dtype=float)
        f_n = np.maximum(0.0, -(np.asarray(result.f_contact_W, dtype=float) @ (n_W / np.linalg.norm(n_W))))
    active = np.asarray(result.extra["force_active"]) > 0.5
    free = ~active if active.any() else np.ones_like(active)
    if active.any():
        free = np.arange(len(t)) < np.argmax(active)
    out["position_grms_free_m"] = grms((ref - ee)[free])
    if active.any():
        out["force_grms_n"] = grms(cfg.force_des - f_n[active])
        out["relative_force_error"] = out["force_grms_n"] / cfg.force_des
        out["force_start_time_s"] = float(t[np.argmax(active)])
    touched = f_n > 0.0
    out["contact"] = bool(touched.any())
    if touched.any():
        out["contact_time_s"] = float(t[np.argmax(touched)])
    last = t >= t[-1] - 10.0
    out["steady_force_n"] = float(np.mean(f_n[last]))
    q = result.q[:, 7:]
    tol = 0.01
    hits = [
        name
        for j, name in enumerate(plant.joint_names)
        if (q[:, j] >= plant.upper[j] - tol).any() or (q[:, j] <= plant.lower[j] + tol).any()
    ]
    out["joint_limit_hits"] = hits
    rpy = result.rpy()
    out["max_roll_deg"] = float(np.degrees(np.max(np.abs(rpy[:, 0]))))
    out["max_pitch_deg"] = float(np.degrees(np.max(np.abs(rpy[:, 1]))))
    out["max_joint_speed"] = float(np.max(np.abs(result.v[:, 6:])))
    lim = plant.vehicle_force_limits
    act = lim > 0
    out["max_vehicle_force_ratio"] = float(np.max(np.abs(result.tau[:, :6][:, act]) / lim[act]))
    if "phase" in result.extra and cfg.strategy == "decoupled":
        ph = np.asarray(result.extra["phase"])
        if (ph > 0.5).any():
            out["switch_time_s"] = float(t[np.argmax(ph > 0.5)])
    out.update(_hold_figures(plant, result, t, ee, f_n, active, criteria, contact_task(cfg).normal_W))
    if cfg.sensors != "off":  # the navigation's error RMS and NEES (docs/sensing.md)
        from uvms.sensing import nav_metrics

        out.update(nav_metrics(result))
    if navigation is not None:
        out["navigation"] = navigation
    return out


def _growth(t: np.ndarray, tang: np.ndarray, floor: float) -> float:
    """Growth rate (1/s) of the tangential motion's peak-to-peak from the first to the last third
    of the window, the largest of the contact plane's two axes (a growing sway hides under a
    decaying heave); an axis whose last third is below ``floor`` (round-off) counts 0."""
    third = (t[-1] - t[0]) / 3.0 if len(t) >= 6 else 0.0
    if third <= 0.0:
        return 0.0
    a0 = np.ptp(tang[t <= t[0] + third], axis=0)
    a1 = np.ptp(tang[t >= t[-1] - third], axis=0)
    rates = [math.log(b / max(a, 1e-300)) / (2.0 * third) for a, b in zip(a0, a1) if b > floor]
    return max(rates, default=0.0)


def hold_metrics(
    cfg: ScenarioConfig, plant, result: Result, t, ee, f_n, active, criteria: SuccessCriteria = CRITERIA
) -> dict:
    """Holding-still metrics over the last ``criteria.window_s`` of contact and the run's verdict.

    * ``tangential_p2p_m``: the largest peak-to-peak excursion of the end-effector along the two
      axes of the contact plane;
    * ``force_ripple_n``: peak-to-peak of the normal force;
    * ``saturated_fraction``: fraction of control ticks at which a vehicle axis or a joint
      command is at its limit (``criteria.saturation_ratio``);
    * ``success`` and ``reason`` (every failed criterion, "; "-separated; "" on success, :func:`judge`).
    The window starts at the later of (end - window_s) and the start of force control; a run whose
    contact phase is shorter than the window is judged over what there is and says so."""
    out = _hold_figures(plant, result, t, ee, f_n, active, criteria, contact_task(cfg).normal_W)
    touched = f_n > 0.0
    seen = {
        "samples": len(t),
        "contact": bool(touched.any()),
        "force_start_time_s": float(t[np.argmax(active)]) if active.any() else None,
        "steady_force_n": float(np.mean(f_n[t >= t[-1] - 10.0])),
    }
    reasons = judge(cfg, {**out, **seen}, criteria)
    out["success"] = not reasons
    out["reason"] = "; ".join(reasons)
    return out


def _hold_figures(plant, result: Result, t, ee, f_n, active, criteria: SuccessCriteria, normal_W) -> dict:
    """The window's figures of :func:`hold_metrics`, the whole run's tilt and the pinned joints;
    the tangential motion along the axes of the plane normal to the task's ``normal_W``."""
    c = criteria
    out = {}
    if active.any():
        t_on = float(t[np.argmax(active)])
        win = t >= max(t[-1] - c.window_s, t_on)
    else:
        win = t >= t[-1] - c.window_s
    out["window_s"] = float(t[win][-1] - t[win][0]) if win.any() else 0.0
    T = tangent_basis(normal_W)
    tang = ee[win] @ T.T
    out["tangential_p2p_m"] = float(np.max(np.ptp(tang, axis=0))) if win.any() else float("nan")
    out["tangential_growth_per_s"] = _growth(t[win], tang, c.growth_floor_m)
    out["force_ripple_n"] = float(np.ptp(f_n[win])) if win.any() else float("nan")
    lim = np.asarray(plant.vehicle_force_limits, dtype=float)
    act = lim > 0
    tau = result.tau[win]
    sat_v = np.abs(tau[:, :6][:, act]) >= c.saturation_ratio * lim[act]
    eff = np.asarray(plant.effort_limit, dtype=float)
    sat_j = np.abs(tau[:, 6:]) >= c.saturation_ratio * eff
    out["saturated_fraction"] = float(np.mean(sat_v.any(axis=1) | sat_j.any(axis=1))) if win.any() else float("nan")
    q = result.q[win, 7:]
    near = (q >= plant.upper - c.pinned_tolerance_rad) | (q <= plant.lower + c.pinned_tolerance_rad)
    out["pinned_joints"] = [name for j, name in enumerate(plant.joint_names) if near[:, j].mean() > c.pinned_fraction]
    out["max_tilt_deg"] = float(np.degrees(np.max(tilt_of(result.q[:, 3:7]))))
    return out


def judge(cfg: ScenarioConfig, m: dict, criteria: SuccessCriteria = CRITERIA) -> list[str]:
    """Every criterion of docs/scenario.md ("Success and holding still") that the metrics ``m``
    (:func:`push_metrics`) fail, in that order; empty on success."""
    c = criteria
    if not m.get("samples"):
        return ["no samples"]
    started = m["force_start_time_s"] is not None
    reasons = []
    nav = m.get("navigation") or {}
    if nav.get("degraded"):
        reasons.append(f"navigation degraded: {nav['degraded']}")
    if m.get("collisions") and cfg.collisions == "fail":
        reasons.append(collision_reason(m["collisions"]))
    if not started and not m["contact"]:
        reasons.append("no contact")
    elif not started:
        reasons.append("touched the object away from the goal (force control never started)")
    tilt = m["max_tilt_deg"]
    if tilt > c.max_tilt_deg:
        reasons.append(f"attitude beyond {c.max_tilt_deg:g} deg (the vehicle tilted {tilt:.0f} deg)")
    if m["pinned_joints"]:
        reasons.append("joints pinned at limits: " + ", ".join(m["pinned_joints"]))
    if started:
        steady = m["steady_force_n"]
        if abs(steady - cfg.force_des) > c.force_tolerance * cfg.force_des:
            reasons.append(f"force not held ({steady:.1f} N against F_des {cfg.force_des:g} N)")
        short = m["window_s"] < c.window_s - 1e-6
        not_still = []
        if m["tangential_p2p_m"] > c.tangential_p2p_m:
            not_still.append(
                f"tangential excursion {100 * m['tangential_p2p_m']:.1f} cm p2p > {100 * c.tangential_p2p_m:g} cm"
            )
        if m["force_ripple_n"] > c.ripple_ratio * cfg.force_des:
            not_still.append(f"force ripple {m['force_ripple_n']:.1f} N p2p > {100 * c.ripple_ratio:g}% F_des")
        g = m["tangential_growth_per_s"]
        if not short and g > math.log(c.growth_ratio) / (2.0 * c.window_s / 3.0):
            not_still.append(f"unstable: a tangential motion grows e-fold every {1.0 / g:.1f} s")
        if not_still:
            reasons.append("not holding still: " + ", ".join(not_still))
        if short:
            reasons.append(f"contact too short to judge holding still ({m['window_s']:.0f} s < {c.window_s:g} s)")
    return reasons
