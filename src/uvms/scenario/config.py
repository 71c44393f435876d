"""The configuration of a scenario: every key of a run, validated (``ScenarioConfig``), and
the keys a run would not use."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_serializer, model_validator

from uvms.control.gains import Gains
from uvms.control.task import ContactGoal
from uvms.errors import ConfigError, format_validation_error
from uvms.model import DEFAULT_MODEL, load_model
from uvms.validate import variant_keys

Vec3 = tuple[float, float, float]


Vec6 = tuple[float, float, float, float, float, float]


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
    tangent_priority: Literal["position", "friction"] = Field(
        "position",
        description="'friction' (ours): once force control is on, the position law leaves the contact's tangent "
        "plane to the static friction (no proportional, damping, integral or auxiliary term there; "
        "uvms.control.sliding, docs/control.md); 'position' (default, the paper's): the law as it is",
    )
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
    contact_navigation: bool = Field(
        False,
        description="with sensors: the arm as a navigation sensor while the end-effector sticks to the object "
        "(entered and released from the wrist force; the model file's sensors.contact; docs/sensing.md)",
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
        "(default: a warning; uvms.scenario.feasibility)",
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
            if not self.contact_navigation:
                data.pop("contact_navigation", None)
            if self.tangent_priority == "position":
                data.pop("tangent_priority", None)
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
        return tuple((e, 0.0) if isinstance(e, str) else (str(e["name"]), float(e.get("at_s", 0.0))) for e in f)

    @field_validator("collisions", mode="before")
    @classmethod
    def _collisions(cls, v):
        # YAML 1.1 reads an unquoted off as false (and on/yes as true): off is what it meant
        if v is False:
            return "off"
        if v is True:
            raise ValueError("expected 'fail', 'allow' or 'off' (got true: YAML reads on/yes as true; quote the word)")
        return v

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
    def whole_body(self) -> bool:
        """Whole-body contact is on (``collisions`` is not ``'off'``): every link's collision
        shapes touch the object."""
        return self.collisions != "off"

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


#: scenario keys only the sensors use (``sensors: nominal``), each with its default
SENSOR_KEYS = {
    "sensor_noise_scale": 1.0,
    "sensor_latency_s": None,
    "sensor_seed": 0,
    "sensor_joint_rates": "drives",
    "odometry_hold": True,
    "dvl_faults": False,
    "contact_navigation": False,
}


#: scenario keys only the built-in strategies' controllers use (not a user's ``--controller``)
BUILT_IN_KEYS = {
    "normal_priority": "force",
    "tangent_priority": "position",
    "working_posture": None,
    "thrusters": False,
    "failed_thrusters": (),
}


def unused_keys(cfg: ScenarioConfig, controller: bool = False, strategy: bool = True) -> list[tuple[str, str]]:
    """The keys of ``cfg`` set away from their defaults that its run would not use: ``(key, why)``
    each. The decoupled strategy's keys under another strategy or a user's controller
    (``controller``; :func:`uvms.scenario.feasibility.decoupled_only`), a threshold with the
    reachable decomposition, the built-in controllers' keys with a user's controller, the sensors'
    keys with the sensors off. ``uvms run`` refuses each (docs/scenario.md); a sweep the sensors'
    alone (``strategy=False``: a grid over the strategies shares the decoupled one's keys)."""
    from uvms.scenario.feasibility import DECOUPLED_ONLY, decoupled_only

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


def parse_config(data: dict | ScenarioConfig) -> ScenarioConfig:
    """``data`` (a mapping of scenario keys, or a ``ScenarioConfig``) as a validated
    ``ScenarioConfig``; a bad key or value raises ``ConfigError`` naming it."""
    if isinstance(data, ScenarioConfig):
        return data
    if not isinstance(data, Mapping):
        raise TypeError(f"scenario: expected a ScenarioConfig or a mapping of scenario keys, got {type(data).__name__}")
    try:
        return ScenarioConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error("scenario", exc)) from None


def contact_goal(cfg: ScenarioConfig | dict) -> ContactGoal:
    """The task as the controllers know it (goal, F_des, timing), from the scenario ``cfg`` (a
    ``ScenarioConfig`` or a mapping of its keys)."""
    cfg = parse_config(cfg)
    return ContactGoal(
        goal_W=cfg.goal,
        force_des=cfg.force_des,
        trajectory_time=cfg.trajectory_time,
        force_start_radius=cfg.force_start_radius,
        arm_trajectory_time=cfg.arm_trajectory_time,
    )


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
