"""Validated schema of a uvms model file (YAML), with pydantic.

Every physical value in a model file is written as ``{value: ..., source: "..."}`` so that the
origin of each number (the paper, the lab's published Nessie model, or ``estimate: <formula>``)
travels with it. Unknown keys are errors, not silently ignored.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar, Generic, Literal, TypeVar

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from uvms.validate import variant_keys

T = TypeVar("T")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Sourced(_Strict, Generic[T]):
    """A value together with the place it comes from."""

    value: T
    source: str = Field(min_length=1)


class Placement(_Strict):
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]


class Lift(_Strict):
    coefficient: float = Field(ge=0.0, description="c in F_lift = -c u_r [0, v_r, w_r], kg/m")
    center_of_pressure: tuple[float, float, float]


def _vec(n: int):
    def check(v: Any) -> Any:
        a = np.asarray(v.value if isinstance(v, Sourced) else v, dtype=float)
        if a.shape != (n,):
            raise ValueError(f"expected a list of {n} numbers, got shape {a.shape}")
        return v

    return check


class Ballast(_Strict):
    """A point mass and/or a point buoyancy fixed to a link: lead ballast, foam, a sensor."""

    name: str = Field(min_length=1)
    mass: float = Field(ge=0.0, description="kg")
    volume: float = Field(ge=0.0, description="displaced volume, m^3")
    xyz: tuple[float, float, float]


class LinkHydro(_Strict):
    volume: Sourced[float]
    center_of_buoyancy: Sourced[tuple[float, float, float]]
    hydro_frame: Sourced[Placement]
    added_mass: Sourced[list[float] | list[list[float]]]
    linear_damping: Sourced[tuple[float, float, float, float, float, float]]
    quadratic_damping: Sourced[tuple[float, float, float, float, float, float]]
    lift: Sourced[Lift]
    ballast: Sourced[list[Ballast]] | None = None

    @field_validator("volume")
    @classmethod
    def _volume(cls, v: Sourced[float]) -> Sourced[float]:
        if not v.value >= 0.0:
            raise ValueError(f"expected a volume >= 0 m^3, got {v.value}")
        return v

    @field_validator("added_mass")
    @classmethod
    def _added_mass(cls, v: Sourced) -> Sourced:
        a = np.asarray(v.value, dtype=float)
        if a.shape == (6,):
            a = np.diag(a)
        if a.shape != (6, 6):
            raise ValueError(f"expected 6 diagonal entries or a 6x6 matrix, got shape {a.shape}")
        if not np.allclose(a, a.T, atol=1e-12):
            raise ValueError("expected a symmetric 6x6 added-mass matrix")
        w = np.linalg.eigvalsh(a)
        if w.min() < 0.0:
            raise ValueError(
                f"expected a positive semi-definite added-mass matrix M_A = -[X_udot, ...], "
                f"smallest eigenvalue is {w.min():.4g}"
            )
        return v

    @field_validator("linear_damping", "quadratic_damping")
    @classmethod
    def _damping(cls, v: Sourced) -> Sourced:
        if min(v.value) < 0.0:
            raise ValueError(f"expected damping magnitudes >= 0 (force = -D nu), got {list(v.value)}")
        return v


class Environment(_Strict):
    gravity: Sourced[float]
    water_density: Sourced[float]
    current_W: Sourced[tuple[float, float, float]]

    @field_validator("gravity", "water_density")
    @classmethod
    def _positive(cls, v: Sourced[float]) -> Sourced[float]:
        if not v.value > 0.0:
            raise ValueError(f"expected a positive value, got {v.value}")
        return v


class Thruster(_Strict):
    """A thruster fixed to the vehicle: position and unit thrust direction in the body frame."""

    name: str = Field(min_length=1)
    xyz: tuple[float, float, float]
    direction: tuple[float, float, float]
    max_forward: float = Field(gt=0.0, description="N")
    max_reverse: float = Field(gt=0.0, description="N, magnitude")

    @field_validator("direction")
    @classmethod
    def _unit(cls, d):
        n = float(np.linalg.norm(d))
        if not n > 0.0:
            raise ValueError("expected a non-zero thrust direction")
        return tuple(float(x) / n for x in d)


class ThrusterResponse(_Strict):
    """How every thruster's thrust follows its command: a pure delay, then a first-order lag
    (docs/model-files.md, "Thruster response"). A model file without it: the thrusters give
    their command at once (no lag, no delay), the paper's actuators."""

    cutoff_hz: float | None = Field(
        description="corner frequency f_c of the first-order lag, Hz (time constant 1 / (2 pi f_c)); null: no lag"
    )
    delay_s: float = Field(
        0.0,
        ge=0.0,
        description="pure delay before the lag, s; the control loop "
        "applies it as a whole number of its periods, round(delay_s / T)",
    )

    @field_validator("cutoff_hz")
    @classmethod
    def _cutoff(cls, v):
        if v is not None and not (np.isfinite(v) and v > 0.0):
            raise ValueError(f"expected a positive finite frequency in Hz or null (no lag), got {v}")
        return v

    @field_validator("delay_s")
    @classmethod
    def _delay(cls, v):
        if not np.isfinite(v):
            raise ValueError(f"expected a finite delay in s, got {v}")
        return v


class Actuation(_Strict):
    vehicle_force_limits: Sourced[tuple[float, float, float, float, float, float]]
    thrusters: Sourced[list[Thruster]] | None = None
    thruster_response: Sourced[ThrusterResponse] | None = None
    joint_friction: Sourced[dict[str, float]]
    joint_stop_stiffness: Sourced[float]
    joint_stop_damping: Sourced[float]
    speed_governor_time_constant: Sourced[float]

    @field_validator("vehicle_force_limits", "joint_friction")
    @classmethod
    def _nonneg(cls, v: Sourced) -> Sourced:
        vals = list(v.value.values()) if isinstance(v.value, dict) else list(v.value)
        if min(vals, default=0.0) < 0.0:  # joint_friction is {} for a lone vehicle
            raise ValueError(f"expected values >= 0, got {vals}")
        return v

    @field_validator("joint_stop_stiffness", "joint_stop_damping", "speed_governor_time_constant")
    @classmethod
    def _pos(cls, v: Sourced[float]) -> Sourced[float]:
        if not v.value > 0.0:
            raise ValueError(f"expected a positive value, got {v.value}")
        return v


# ---------------------------------------------------------------------------------------------
# Robot descriptions as published (docs/model-files.md, "Descriptions as published"): xacro
# arguments, package search paths, arms attached to the vehicle, locked joints, inertials for
# links that have none.


class Attach(_Strict):
    """A description (an arm) mounted on a link of the model's URDF."""

    urdf: str = Field(min_length=1, description="URDF or xacro file, relative to the model file")
    parent: str = Field(min_length=1, description="link of the vehicle's description it is mounted on")
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    prefix: str = ""
    xacro_args: dict[str, str] = Field(default_factory=dict)


class Inertial(_Strict):
    """A link's inertial given in the model file: mass, centre of gravity and rotational inertia
    about it, in the link frame (URDF's <inertial> with an identity rotation)."""

    mass: float = Field(gt=0.0, description="kg")
    com: tuple[float, float, float] = Field(description="m, link frame")
    inertia: tuple[float, float, float, float, float, float] = Field(
        description="ixx, ixy, ixz, iyy, iyz, izz about the centre of gravity, kg m^2"
    )

    @field_validator("inertia")
    @classmethod
    def _psd(cls, v):
        I = np.array([[v[0], v[1], v[2]], [v[1], v[3], v[4]], [v[2], v[4], v[5]]])
        if np.linalg.eigvalsh(I).min() < 0.0:
            raise ValueError("expected a positive semi-definite inertia matrix")
        return v

    def matrix(self) -> np.ndarray:
        v = self.inertia
        return np.array([[v[0], v[1], v[2]], [v[1], v[3], v[4]], [v[2], v[4], v[5]]])


class DescriptionKeys(_Strict):
    package_paths: list[str] = Field(
        default_factory=list,
        description="folders searched for ROS packages (package://, $(find)), relative to the model file",
    )
    xacro_args: dict[str, str] = Field(default_factory=dict)
    attach: list[Attach] = Field(default_factory=list)
    locked_joints: dict[str, float] = Field(default_factory=dict, description="joint -> value, rad or m")
    inertials: dict[str, Sourced[Inertial]] = Field(default_factory=dict)
    root_frame: Literal["FRD", "FLU"] = Field(
        "FRD",
        description="axes of the URDF's root link: FRD (uvms's "
        "vehicle frame) or FLU (ROS, REP 103), given an FRD frame above it",
    )


# ---------------------------------------------------------------------- scenario block
# What a scenario needs to know of this robot beyond its physics (docs/model-files.md, "Scenario"):
# its postures, its hull for clearance and its defaults of the scenario keys. Kept apart from the
# blocks above: the generic scenario code (uvms.scenario) names no robot.


class Hull(_Strict):
    """The vehicle's clearance envelope in its body frame (FRD, m): a goal inside it at t = 0 is
    refused. ``cylinder``: ``radius`` and ``length`` along the body x axis; ``box``: full extents
    ``size`` along x, y, z. Both about ``center``."""

    shape: Literal["cylinder", "box"]
    center: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius: float | None = Field(None, gt=0.0)
    length: float | None = Field(None, gt=0.0)
    size: tuple[float, float, float] | None = None

    @model_validator(mode="after")
    def _shape(self):
        keys = {"cylinder": ("radius", "length"), "box": ("size",)}
        variant_keys(self, keys, self.shape, f"a {self.shape} hull takes", "shape")
        if self.size is not None and not min(self.size) > 0.0:
            raise ValueError(f"expected 3 positive extents (m), got {list(self.size)}")
        return self

    def contains(self, r_B) -> bool:
        """Whether the point ``r_B`` (body frame, m) lies inside the envelope."""
        r = np.asarray(r_B, dtype=float) - np.asarray(self.center, dtype=float)
        if self.shape == "cylinder":
            assert self.length is not None and self.radius is not None  # (a cylinder's, validated)
            return bool(abs(r[0]) <= self.length / 2 and float(np.hypot(r[1], r[2])) <= self.radius)
        assert self.size is not None  # (a box's, validated)
        return bool(np.all(np.abs(r) <= np.asarray(self.size) / 2))

    def ends_B(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """The envelope's nose and tail: the centres of its two faces across the body x axis
        (body frame, m), the points a feasibility check keeps behind the object's surface."""
        if self.shape == "cylinder":
            assert self.length is not None  # (a cylinder's, validated)
            half = self.length / 2
        else:
            assert self.size is not None  # (a box's, validated)
            half = self.size[0] / 2
        c = self.center
        return ((c[0] + half, c[1], c[2]), (c[0] - half, c[1], c[2]))

    def top_z(self, p_WB, R_WB) -> np.ndarray:
        """World NED z of the envelope's highest point with the vehicle at ``p_WB`` (m, (3,) or
        (n, 3)) and attitude ``R_WB`` ((3, 3) or (n, 3, 3)): exact for the tilted cylinder or box."""
        p = np.asarray(p_WB, dtype=float).reshape(-1, 3)
        R = np.asarray(R_WB, dtype=float).reshape(-1, 3, 3)
        c_z = p[:, 2] + R[:, 2, :] @ np.asarray(self.center, dtype=float)
        if self.shape == "cylinder":
            assert self.length is not None and self.radius is not None  # (a cylinder's, validated)
            a_z = np.abs(R[:, 2, 0])  # the axis' vertical component
            reach = self.length / 2 * a_z + self.radius * np.sqrt(np.clip(1.0 - a_z**2, 0.0, None))
        else:
            reach = np.abs(R[:, 2, :]) @ (np.asarray(self.size, dtype=float) / 2)
        return c_z - reach

    def describe(self) -> str:
        if self.shape == "cylinder":
            return f"cylinder r = {self.radius:g} m, L = {self.length:g} m"
        return f"box {' x '.join(f'{x:g}' for x in self.size or ())} m"


class ScenarioBlock(_Strict):
    """The model file's ``scenario:`` block (every entry optional, each with its source).

    ``stowed_posture``: the arm's joint angles at t = 0 (rad, the URDF's joint order; default:
    the middle of every joint's range); ``working_posture``: the decoupled strategy's null-space
    posture (default: the capacity posture); ``hull``: the clearance envelope (default: none, no
    goal is refused for it); ``defaults``: scenario keys this robot changes when a scenario leaves
    them out (validated with the scenario, ``uvms.scenario.ScenarioConfig``)."""

    stowed_posture: Sourced[tuple[float, ...]] | None = None
    working_posture: Sourced[tuple[float, ...]] | None = None
    hull: Sourced[Hull] | None = None
    defaults: Sourced[dict[str, Any]] | None = None


class ModelFile(DescriptionKeys):
    name: str = Field(min_length=1)
    urdf: str = Field(min_length=1)
    end_effector_frame: str = Field(min_length=1)
    environment: Environment
    links: dict[str, LinkHydro]
    actuation: Actuation
    scenario: ScenarioBlock | None = None
    sensors: Sensors | None = None  # the sensor suite (docs/sensing.md); none: the model has no sensor models
    recordings: Sourced[tuple[str, ...]] | None = Field(
        None,
        description="the recorded data sets this model describes the rig of (for example "
        "'hinsdale-2023'): `uvms replay` and `uvms identify` take it as their model for them by default",
    )


# ---------------------------------------------------------------------------------------------- sensors
# The ``sensors:`` block of a model file (docs/sensing.md): each sensor's rate, latency and noise,
# every value with its source. Noise figures are 1-sigma; a rate is the rate of the sensor's output
# (the time stamp of reading k is exactly k / rate_hz), a latency the time from the sample to its
# arrival at the controller.


class _Sensor(_Strict):
    """What every sensor has: its output rate (Hz) and its latency (s). Every figure is finite;
    those named in ``_POSITIVE`` are > 0, the others (noise figures, latencies) >= 0; a mount
    position (``xyz``) may have any sign."""

    _POSITIVE: ClassVar[tuple[str, ...]] = ("rate_hz",)
    rate_hz: Sourced[float]
    latency_s: Sourced[float]

    @model_validator(mode="after")
    def _figures(self):
        for name in type(self).model_fields:
            if getattr(self, name) is None:  # an optional figure left out
                continue
            v = getattr(self, name).value
            vals = np.atleast_1d(np.asarray(v, dtype=float))
            if not np.all(np.isfinite(vals)):
                raise ValueError(f"key '{name}': expected finite values, got {v}")
            if name in self._POSITIVE and not np.all(vals > 0.0):
                raise ValueError(f"key '{name}': expected a positive value, got {v}")
            if name not in self._POSITIVE and name != "xyz" and not np.all(vals >= 0.0):
                raise ValueError(f"key '{name}': expected a value >= 0, got {v}")
        return self


class ImuSensor(_Sensor):
    """Rate gyro and accelerometer at the vehicle frame's origin, body axes (FRD)."""

    gyro_noise_density: Sourced[float] = Field(description="angular random walk, rad/s/sqrt(Hz)")
    gyro_bias_random_walk: Sourced[float] = Field(description="rate random walk of the gyro bias, rad/s^2/sqrt(Hz)")
    gyro_bias_initial: Sourced[float] = Field(description="turn-on bias sigma per axis, rad/s")
    accel_noise_density: Sourced[float] = Field(description="velocity random walk, m/s^2/sqrt(Hz)")
    accel_bias_random_walk: Sourced[float] = Field(description="random walk of the accelerometer bias, m/s^3/sqrt(Hz)")
    accel_bias_initial: Sourced[float] = Field(description="turn-on bias sigma per axis, m/s^2")


class AhrsSensor(_Sensor):
    """The autopilot's fused attitude: roll and pitch with white noise, heading with white noise
    and a heading drift that grows linearly with time."""

    roll_pitch_noise_rad: Sourced[float]
    heading_noise_rad: Sourced[float]
    heading_drift_rad_per_s: Sourced[float]


class DepthSensor(_Sensor):
    """Pressure depth at the vehicle frame's origin, m (NED z)."""

    noise_m: Sourced[float]


class DvlSensor(_Sensor):
    """A four-beam Janus DVL (beams at +-45 deg azimuth around the body x axis, tilted from the
    body z axis by ``beam_angle_rad``): each beam measures the velocity of its mount along the
    beam with noise sigma = noise_floor_mps + noise_fraction |v|; a beam whose range to the seabed
    or the object is outside [min_range_m, max_range_m] is lost; with fewer than 3 beams there is
    no reading."""

    _POSITIVE: ClassVar[tuple[str, ...]] = ("rate_hz", "beam_angle_rad", "min_range_m", "max_range_m")
    xyz: Sourced[tuple[float, float, float]] = Field(description="mount in the vehicle frame, m")
    beam_angle_rad: Sourced[float]
    noise_floor_mps: Sourced[float]
    noise_fraction: Sourced[float]
    min_range_m: Sourced[float]
    max_range_m: Sourced[float]
    # faults (docs/sensing.md, "Faults"): used only when a scenario turns them on (``dvl_faults``)
    dropout_rate_per_s: Sourced[float] | None = Field(
        None, description="random bottom-lock losses per second of lock (a Poisson process)"
    )
    dropout_mean_s: Sourced[float] | None = Field(None, description="mean duration of a random loss (exponential), s")
    spike_rate_per_s: Sourced[float] | None = Field(
        None, description="outlier pings per second (each ping with probability rate / rate_hz)"
    )
    spike_mps: Sourced[float] | None = Field(None, description="an outlier's magnitude, m/s, along a random direction")


class PositionSensor(_Sensor):
    """An acoustic position fix (USBL / UGPS) of the vehicle frame's origin, world NED."""

    sigma_m: Sourced[float]


class EncoderSensor(_Sensor):
    """The arm's joint encoders: angles rounded to the resolution. Optionally the drives' own joint
    velocities in the same packet (same rate and latency): white noise, then rounded to their
    resolution. Without ``velocity_noise_rad_s`` the arm reports angles only and the navigation
    differentiates them (docs/sensing.md)."""

    resolution_rad: Sourced[float]
    velocity_noise_rad_s: Sourced[float] | None = Field(None, description="joint-velocity noise sigma, rad/s")
    velocity_resolution_rad_s: Sourced[float] | None = Field(None, description="joint-velocity resolution, rad/s")


class WrenchSensor(_Sensor):
    """The wrist force sensor (end-effector frame): a constant bias per axis (drawn once), white
    noise, then the sensor's own first-order low-pass."""

    _POSITIVE: ClassVar[tuple[str, ...]] = ("rate_hz", "cutoff_hz")
    force_noise_n: Sourced[float]
    force_bias_n: Sourced[float] = Field(description="bias sigma per axis, N")
    cutoff_hz: Sourced[float]


class NavigationBlock(_Strict):
    """The navigation filter's outlier gate and the bounds past which the controllers cannot use
    its estimate (docs/sensing.md, "Outlier gating" and "Degraded navigation")."""

    gate_probability: Sourced[float] = Field(
        description="a reading whose normalised innovation squared "
        "exceeds the chi-square quantile of this probability (its dof) is "
        "rejected; 1: no gate"
    )
    dvl_timeout_s: Sourced[float] = Field(
        description="no DVL velocity accepted for longer than this: the controllers fall back, the run is degraded, s"
    )
    max_position_std_m: Sourced[float] = Field(
        description="the map estimate's largest position standard deviation beyond which the run is degraded, m"
    )

    @model_validator(mode="after")
    def _figures(self):
        p = self.gate_probability.value
        if not (math.isfinite(p) and 0.0 < p <= 1.0):
            raise ValueError(f"key 'gate_probability': expected a probability in (0, 1], got {p}")
        for name in ("dvl_timeout_s", "max_position_std_m"):
            v = getattr(self, name).value
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"key '{name}': expected a positive value, got {v}")
        return self


class ContactAidBlock(_Strict):
    """The arm as a navigation sensor (docs/sensing.md, "Contact-aided navigation"): while the
    end-effector sticks to a fixed object, the encoders and the attitude give the vehicle's
    position relative to the contact point. The figures of the measurement's noise beyond the
    encoders' own resolution, and of the stick detector that enters and releases it from the
    wrist force and the end-effector's estimated speed. Used only with ``contact_navigation``."""

    kinematic_sigma_m: Sourced[float] = Field(
        description="the arm's forward kinematics' error per axis beyond the encoders' resolution "
        "(calibration, links bending under the push), m"
    )
    point_random_walk_m_sqrt_s: Sourced[float] = Field(
        description="random walk of the contact point while stuck (the tangential spring's deflection changing), m/sqrt(s)"
    )
    stick_force_n: Sourced[float] = Field(description="the normal force above which a contact may stick, N")
    release_force_n: Sourced[float] = Field(
        description="the normal force below which the contact is lost (lift-off), N"
    )
    stick_ratio: Sourced[float] = Field(description="tangential over normal force below which the contact may stick")
    slip_ratio: Sourced[float] = Field(description="tangential over normal force above which the contact slips")
    max_force_rate_n_s: Sourced[float] = Field(description="the normal force's rate above which it may not stick, N/s")
    max_speed_mps: Sourced[float] = Field(
        description="the end-effector's estimated speed above which it may not stick, m/s"
    )
    dwell_s: Sourced[float] = Field(description="how long every stick condition must hold before the aiding starts, s")
    slip_speed_mps: Sourced[float] = Field(
        description="the end-effector's tangential velocity by readings the aiding does not touch (DVL, gyro, "
        "drives), averaged over slip_window_s, above which a stuck contact slips, m/s"
    )
    slip_window_s: Sourced[float] = Field(description="the window of that average, s")
    release_rejections: Sourced[int] = Field(
        description="consecutive contact measurements the gate rejects before the contact is released as slipping"
    )

    @model_validator(mode="after")
    def _figures(self):
        for name in type(self).model_fields:
            v = getattr(self, name).value
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"key '{name}': expected a positive value, got {v}")
        if self.release_force_n.value > self.stick_force_n.value:
            raise ValueError("key 'release_force_n': expected at most stick_force_n")
        if self.stick_ratio.value > self.slip_ratio.value:
            raise ValueError("key 'stick_ratio': expected at most slip_ratio")
        return self


class Sensors(_Strict):
    imu: ImuSensor
    ahrs: AhrsSensor
    depth: DepthSensor
    dvl: DvlSensor
    position: PositionSensor
    encoders: EncoderSensor
    wrench: WrenchSensor
    navigation: NavigationBlock | None = None  # none: no gate, no degradation bounds (docs/sensing.md)
    contact: ContactAidBlock | None = None  # none: no contact-aided navigation (docs/sensing.md)


ModelFile.model_rebuild()
