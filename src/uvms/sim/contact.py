"""Contact objects in the water: a plane, a cylinder (a pipe or a hull) and a sphere.

Each object is compliant (paper Eq. 3): for a penetration ``d > 0`` of the end-effector point it
pushes with ``Ke d + Kd d_dot`` along its surface normal and never pulls. ``friction=(mu_s, mu_k)``
adds Coulomb friction by an anchored tangential spring (docs/contact.md); the default 0 is the
paper's frictionless contact.
The compiled plant (``uvms.dynamics.kernels._contacts``) computes the force of every object in
one contact array, one row per object (:func:`contact_array`); the wrist force is their sum.

``normal_at(p_W)`` is the unit normal *into* the object at the surface nearest to ``p_W`` (the
direction in which the end-effector pushes; the force on the end-effector is along its
opposite). ``penetration(p_W)`` is the signed penetration depth: positive inside the object,
minus the distance to it outside. Both are NumPy, for tasks and metrics; the force itself is
the kernel's.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uvms.dynamics import kernels as K
from uvms.errors import ConfigError, plain
from uvms.rotations import unit_vector


def _vec3(name: str, x, nonzero: bool = False) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        a = None
    if a is None or a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ConfigError(f"contact {name}: expected 3 finite numbers, got {plain(x)}")
    if nonzero and not np.any(a):
        raise ConfigError(f"contact {name}: expected a non-zero 3-vector, got {plain(x)}")
    return a


def _positive(name: str, x, unit: str) -> None:
    if not (isinstance(x, (int, float, np.floating, np.integer)) and np.isfinite(x) and x > 0):
        raise ConfigError(f"contact {name}: expected a positive value in {unit}, got {plain(x)}")


def _compliance(stiffness, damping) -> None:
    _positive("stiffness", stiffness, "N/m")
    if not (isinstance(damping, (int, float, np.floating, np.integer)) and np.isfinite(damping) and damping >= 0):
        raise ConfigError(f"contact damping: expected a value >= 0 in N s/m, got {plain(damping)}")


def _friction(x) -> tuple[float, float]:
    """``friction`` as (mu_s, mu_k): one number means both; both finite and >= 0, mu_k <= mu_s."""

    def num(v):
        return isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, (bool, np.bool_))

    pair = (x, x) if num(x) else tuple(x) if isinstance(x, (tuple, list, np.ndarray)) else None
    if pair is None or len(pair) != 2 or not all(num(v) and math.isfinite(v) and v >= 0 for v in pair):
        raise ConfigError(
            f"contact friction: expected a coefficient >= 0 or (mu_s, mu_k), both finite and >= 0, got {x!r}"
        )
    mu_s, mu_k = float(pair[0]), float(pair[1])
    if mu_k > mu_s:
        raise ConfigError(
            f"contact friction: the kinetic coefficient mu_k = {mu_k:g} exceeds the static "
            f"mu_s = {mu_s:g}; expected mu_k <= mu_s"
        )
    return mu_s, mu_k


class _Friction:
    """``friction`` checked and stored as the pair (mu_s, mu_k) (a frozen dataclass's field)."""

    friction: float | tuple[float, float]

    def _check_friction(self) -> None:
        object.__setattr__(self, "friction", _friction(self.friction))


def _row(
    kind: int, point, direction, stiffness, damping, radius=0.0, half_length=0.0, friction=(0.0, 0.0)
) -> np.ndarray:
    C = np.zeros((1, K.C_N))
    C[0, K.C_TYPE] = kind
    C[0, K.C_PX : K.C_PZ + 1] = point
    C[0, K.C_NX : K.C_NZ + 1] = direction
    C[0, K.C_KE] = stiffness
    C[0, K.C_KD] = damping
    C[0, K.C_R] = radius
    C[0, K.C_HL] = half_length
    C[0, K.C_MUS], C[0, K.C_MUK] = friction
    return C


@dataclass(frozen=True)
class PlaneContact(_Friction):
    """A compliant plane: F = Ke * penetration along the normal (paper Eq. 3).

    ``normal_W`` points into the object, the direction in which the end-effector pushes.
    ``damping`` (N s/m) is optional contact damping; the force never pulls. ``friction``:
    Coulomb's static and kinetic coefficients ``(mu_s, mu_k)`` (one number: both; default 0,
    frictionless), held as that pair.
    """

    point_W: tuple[float, float, float]
    normal_W: tuple[float, float, float] = (1.0, 0.0, 0.0)
    stiffness: float = 1e3
    damping: float = 0.0
    friction: tuple[float, float] | float = (0.0, 0.0)

    def __post_init__(self):
        _vec3("point_W", self.point_W)
        _vec3("normal_W", self.normal_W, nonzero=True)
        _compliance(self.stiffness, self.damping)
        self._check_friction()

    def _n(self) -> np.ndarray:
        return unit_vector(self.normal_W, "normal_W")

    def array(self) -> np.ndarray:
        """The kernels' contact array of this object alone, (1, K.C_N)."""
        return _row(K.CT_PLANE, self.point_W, self._n(), self.stiffness, self.damping, friction=self.friction)

    def normal_at(self, p_W) -> np.ndarray:
        """The unit normal into the object (the plane's, everywhere)."""
        _vec3("p_W", p_W)
        return self._n()

    def penetration(self, p_W) -> float:
        """How far the point ``p_W`` is inside the object along the normal, m (negative: outside)."""
        return float((_vec3("p_W", p_W) - np.asarray(self.point_W, dtype=float)) @ self._n())


@dataclass(frozen=True)
class SphereContact(_Friction):
    """A compliant sphere of ``radius`` (m) about ``center_W``; the end-effector pushes on its
    outside surface. Penetration: radius - |p - center|. ``friction`` as PlaneContact's."""

    center_W: tuple[float, float, float]
    radius: float
    stiffness: float = 1e3
    damping: float = 0.0
    friction: tuple[float, float] | float = (0.0, 0.0)

    def __post_init__(self):
        _vec3("center_W", self.center_W)
        _positive("radius", self.radius, "m")
        _compliance(self.stiffness, self.damping)
        self._check_friction()

    def array(self) -> np.ndarray:
        """The kernels' contact array of this object alone, (1, K.C_N)."""
        return _row(
            K.CT_SPHERE,
            self.center_W,
            (0.0, 0.0, 0.0),
            self.stiffness,
            self.damping,
            self.radius,
            friction=self.friction,
        )

    def normal_at(self, p_W) -> np.ndarray:
        """Into the sphere, toward its centre (at the centre itself: world +z, down, as the kernel)."""
        w = _vec3("p_W", p_W) - np.asarray(self.center_W, dtype=float)
        rho = np.linalg.norm(w)
        return -w / rho if rho > 0 else np.array([0.0, 0.0, 1.0])

    def penetration(self, p_W) -> float:
        """How far the point ``p_W`` is inside the sphere, m (negative: outside)."""
        return float(self.radius - np.linalg.norm(_vec3("p_W", p_W) - np.asarray(self.center_W, dtype=float)))


@dataclass(frozen=True)
class CylinderContact(_Friction):
    """A compliant solid cylinder (a pipe, a hull): the end-effector pushes on its outside
    surface.

    ``point_W`` is the middle of its axis, ``axis_W`` the axis direction (normalised here),
    ``radius`` (m), ``length`` (m) the full length between the two flat end caps, ``None`` for
    an infinite cylinder. Inside, the point is pushed out through the nearer surface (the
    curved one or an end cap). ``friction`` as PlaneContact's.
    """

    point_W: tuple[float, float, float]
    axis_W: tuple[float, float, float]
    radius: float
    stiffness: float = 1e3
    damping: float = 0.0
    length: float | None = None
    friction: tuple[float, float] | float = (0.0, 0.0)

    def __post_init__(self):
        _vec3("point_W", self.point_W)
        _vec3("axis_W", self.axis_W, nonzero=True)
        _positive("radius", self.radius, "m")
        if self.length is not None:
            _positive("length", self.length, "m (or None for an infinite cylinder)")
        _compliance(self.stiffness, self.damping)
        self._check_friction()

    def _e(self) -> np.ndarray:
        return unit_vector(self.axis_W, "axis_W")

    @property
    def half_length(self) -> float:
        return math.inf if self.length is None else 0.5 * float(self.length)

    def array(self) -> np.ndarray:
        """The kernels' contact array of this object alone, (1, K.C_N)."""
        return _row(
            K.CT_CYLINDER,
            self.point_W,
            self._e(),
            self.stiffness,
            self.damping,
            self.radius,
            self.half_length,
            self.friction,
        )

    def _parts(self, p_W):
        a = _vec3("p_W", p_W) - np.asarray(self.point_W, dtype=float)
        e = self._e()
        s = float(a @ e)
        w = a - s * e
        rho = float(np.linalg.norm(w))
        return e, s, w, rho, self.radius - rho, self.half_length - abs(s)

    def penetration(self, p_W) -> float:
        """How far the point ``p_W`` is inside the cylinder, m: the smaller of its depth below the
        curved surface and below the nearer cap (negative: outside, the distance to the surface)."""
        _, _, _, _, dr, dc = self._parts(p_W)
        if dr > 0 and dc > 0:
            return float(min(dr, dc))
        if dc > 0:
            return float(dr)
        if dr > 0:
            return float(dc)
        return -math.hypot(dr, dc)

    def normal_at(self, p_W) -> np.ndarray:
        """Into the cylinder at the nearest surface: -radial on the curved one, -+axis at a cap."""
        e, s, w, rho, dr, dc = self._parts(p_W)
        sg = 1.0 if s >= 0 else -1.0
        if dr <= 0 and dc <= 0:  # outside, beyond a cap: toward the nearest point of its rim
            u = -dr * w / rho - dc * sg * e
            return -u / np.linalg.norm(u)
        if (dc < dr) if (dr > 0 and dc > 0) else dr > 0:
            return -sg * e
        if rho > 0:
            return -w / rho
        u = np.cross(e, np.eye(3)[int(np.argmin(np.abs(e)))])  # on the axis: as the kernel
        return -u / np.linalg.norm(u)


CONTACT_TYPES = (PlaneContact, CylinderContact, SphereContact)


def as_contacts(contact, name: str = "contact") -> tuple:
    """``contact`` (None, one object or a sequence of them) as a tuple of contact objects; anything
    else is a ConfigError naming the argument (and the index in a sequence)."""
    if contact is None:
        return ()
    if isinstance(contact, CONTACT_TYPES):
        return (contact,)
    if isinstance(contact, (str, bytes)) or not isinstance(contact, Sequence):
        raise ConfigError(
            f"{name}: expected None, a contact object (PlaneContact, CylinderContact, SphereContact) "
            f"or a sequence of them, got {type(contact).__name__}"
        )
    out = tuple(contact)
    for i, c in enumerate(out):
        if not isinstance(c, CONTACT_TYPES):
            raise ConfigError(
                f"{name}[{i}]: expected a PlaneContact, CylinderContact or SphereContact, got {type(c).__name__}"
            )
    return out


def contact_array(contacts, rows: int | None = None, name: str = "contact", *, shapes: int = 0) -> np.ndarray:
    """The kernels' contact array (rows, K.C_N) of ``contacts`` (see :func:`as_contacts`), one row
    per object; ``rows`` pads it with empty rows (no object) to a fixed height. ``shapes``: the
    model's number of collision shapes, for whole-body contact: ``rows * shapes`` pair rows
    (``K.CT_PAIR``: each shape's friction state and record against each object) follow."""
    objs = as_contacts(contacts, name)
    n = len(objs) if rows is None else rows
    if n < len(objs):
        raise ConfigError(f"{name}: {len(objs)} objects do not fit in {rows} rows")
    C = np.zeros((n * (1 + shapes), K.C_N))
    for i, c in enumerate(objs):
        C[i] = c.array()[0]
    C[n:, K.C_TYPE] = K.CT_PAIR
    return C
