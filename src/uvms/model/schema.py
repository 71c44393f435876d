"""Validated schema of a uvms model file (YAML), with pydantic.

Every physical value in a model file is written as ``{value: ..., source: "..."}`` so that the
origin of each number (the paper, the lab's published Nessie model, or ``estimate: <formula>``)
travels with it. Unknown keys are errors, not silently ignored.
"""
from __future__ import annotations

from typing import Any, Generic, Literal, TypeVar

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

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
            raise ValueError(
                f"expected damping magnitudes >= 0 (force = -D nu), got {list(v.value)}"
            )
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

    cutoff_hz: float | None = Field(description="corner frequency f_c of the first-order lag, Hz "
                                    "(time constant 1 / (2 pi f_c)); null: no lag")
    delay_s: float = Field(0.0, ge=0.0, description="pure delay before the lag, s; the control loop "
                           "applies it as a whole number of its periods, round(delay_s / T)")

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


# ---------------------------------------------------------------------- scenario block
# What a scenario needs to know of this robot beyond its physics (docs/model-files.md, "Scenario"):
# its postures, its hull for clearance and its defaults of the scenario keys. Kept apart from the
# blocks above: the generic scenario code (uvms.experiments.scenario) names no robot.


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
        need = {"cylinder": ("radius", "length"), "box": ("size",)}[self.shape]
        other = {"cylinder": ("size",), "box": ("radius", "length")}[self.shape]
        missing = [k for k in need if getattr(self, k) is None]
        extra = [k for k in other if getattr(self, k) is not None]
        if missing or extra:
            raise ValueError(f"a {self.shape} hull takes {' and '.join(need)}"
                             + (f"; missing {', '.join(missing)}" if missing else "")
                             + (f"; {', '.join(extra)} belongs to the other shape" if extra else ""))
        if self.size is not None and not min(self.size) > 0.0:
            raise ValueError(f"expected 3 positive extents (m), got {list(self.size)}")
        return self

    def contains(self, r_B) -> bool:
        """Whether the point ``r_B`` (body frame, m) lies inside the envelope."""
        r = np.asarray(r_B, dtype=float) - np.asarray(self.center, dtype=float)
        if self.shape == "cylinder":
            return bool(abs(r[0]) <= self.length / 2 and float(np.hypot(r[1], r[2])) <= self.radius)
        return bool(np.all(np.abs(r) <= np.asarray(self.size) / 2))

    def describe(self) -> str:
        if self.shape == "cylinder":
            return f"cylinder r = {self.radius:g} m, L = {self.length:g} m"
        return f"box {' x '.join(f'{x:g}' for x in self.size)} m"


class ScenarioBlock(_Strict):
    """The model file's ``scenario:`` block (every entry optional, each with its source).

    ``stowed_posture``: the arm's joint angles at t = 0 (rad, the URDF's joint order; default:
    the middle of every joint's range); ``working_posture``: the decoupled strategy's null-space
    posture (default: the capacity posture); ``hull``: the clearance envelope (default: none, no
    goal is refused for it); ``defaults``: scenario keys this robot changes when a scenario leaves
    them out (validated with the scenario, ``uvms.experiments.scenario.ScenarioConfig``)."""

    stowed_posture: Sourced[tuple[float, ...]] | None = None
    working_posture: Sourced[tuple[float, ...]] | None = None
    hull: Sourced[Hull] | None = None
    defaults: Sourced[dict[str, Any]] | None = None


class ModelFile(_Strict):
    name: str = Field(min_length=1)
    urdf: str = Field(min_length=1)
    end_effector_frame: str = Field(min_length=1)
    environment: Environment
    links: dict[str, LinkHydro]
    actuation: Actuation
    scenario: ScenarioBlock | None = None
