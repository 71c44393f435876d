"""A tether from a fixed point to the vehicle: a quasi-static catenary with lumped drag.

The cable (length ``L``, wet weight ``w`` per metre: weight minus buoyancy, N/m, > 0 sinks) hangs
in the vertical plane through its fixed end A (``anchor_W``, world NED) and its attachment point
E on the vehicle (``r_B``, vehicle frame FRD). Quasi-static: at every instant the cable has the
shape of a still, inextensible catenary through A and E (Irvine 1981, "Cable Structures", Ch. 1),
its own inertia neglected (a 7.6 mm cable of ~0.05 kg/m beside a 14 kg vehicle). With ``h`` the
horizontal distance A-E, ``b`` the height of E above A and ``u`` the root of
``sinh(u) / u = sqrt(L^2 - b^2) / h``, the catenary parameter is ``a = h / (2 u)``, the
horizontal tension ``H = w a``, and the cable's slope at E is ``sinh(u + atanh(b / L))``: the
force on the vehicle is ``H`` horizontally towards A and ``H sinh(u + atanh(b / L))`` down, the
wet weight of the cable between its lowest point and E. A buoyant cable (``w < 0``) is the
mirror image (its highest point instead of its lowest). Limits: ``h -> 0`` (the cable folded
straight down), the vertical force ``w (L + b) / 2``; a weightless cable exerts no static force.

A cable stretched to its length or beyond (chord ``c >= L / (1 + EPS_TAUT)``) keeps the catenary of
a length ``c (1 + EPS_TAUT)`` and adds an axial spring, ``EA (c (1 + EPS_TAUT) - L) / L``, along
the chord: continuous at the transition, stiff beyond it (a stated choice: the Fathom tether's
Kevlar strength member is far stiffer than anything the fit needs).

Drag, lumped at E: the velocity ``u_E`` of E splits into ``u_n`` across the chord A-E and ``u_t``
along it. An inextensible cable pivoting about A moves across the chord at ``(s / L) u_n`` at
arc length ``s``, so the normal drag per metre ``1/2 rho C_n d |u| u`` has about A the moment of
a force ``1/2 rho C_n d L |u_n| u_n / 4`` at E; along the chord every element moves with ``u_t``:
``1/2 rho C_t pi d L |u_t| u_t``. Both oppose ``u_E``: the drag only dissipates
(``F . u_E <= 0``). The current is not felt by the cable (still water).

In the dynamics (:func:`uvms.dynamics.simulate_prescribed`) the wrench at E (force, and its
moment ``r_B x f_B`` about the vehicle origin) enters the vehicle's generalised force, held
over each RK4 step (zero-order hold: computed from the state at the step's start; the cable's
force changes over seconds, a step is 20 ms).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from uvms.dynamics.fastcall import NO_REFCOUNT

EPS_TAUT = 1.0e-3  # relative slack below which the cable counts as stretched (see the module docstring)


class TetherKernel(NamedTuple):
    """The tether's parameters as the compiled kernels take them (``enabled`` 0: no tether)."""

    enabled: int
    anchor_W: np.ndarray  # (3,) m, world NED
    r_B: np.ndarray  # (3,) m, attachment point in the vehicle frame (FRD)
    length: float  # m
    weight: float  # N/m, wet weight per metre (> 0 sinks)
    drag_n: float  # kg/m, 1/2 rho C_n d L / 4: the lumped normal drag coefficient
    drag_t: float  # kg/m, 1/2 rho C_t pi d L: the lumped tangential drag coefficient
    axial_stiffness: float  # N, EA


NO_TETHER = TetherKernel(0, np.zeros(3), np.zeros(3), 1.0, 0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Tether:
    """A tether's physical parameters (SI; frames as the module docstring)."""

    anchor_W: tuple[float, float, float]
    r_B: tuple[float, float, float]
    length: float
    weight: float = 0.0  # N/m
    diameter: float = 0.0076  # m
    cd_normal: float = 1.2
    cd_tangential: float = 0.01
    axial_stiffness: float = 1.0e5  # N
    water_density: float = 997.0  # kg/m^3

    def __post_init__(self):
        for k in ("anchor_W", "r_B"):
            v = getattr(self, k)
            if len(v) != 3 or not all(math.isfinite(float(x)) for x in v):
                raise ValueError(f"{k}: expected 3 finite numbers, got {v!r}")
        if not (math.isfinite(self.length) and self.length > 0):
            raise ValueError(f"length: expected a positive length in m, got {self.length!r}")
        if not math.isfinite(self.weight):
            raise ValueError(f"weight: expected a finite wet weight per metre in N/m, got {self.weight!r}")
        for k in ("diameter", "cd_normal", "cd_tangential", "axial_stiffness", "water_density"):
            x = getattr(self, k)
            if not (math.isfinite(x) and x >= 0):
                raise ValueError(f"{k}: expected a finite number >= 0, got {x!r}")

    def kernel(self) -> TetherKernel:
        rho, d, L = self.water_density, self.diameter, self.length
        return TetherKernel(
            1,
            np.array(self.anchor_W, dtype=float),
            np.array(self.r_B, dtype=float),
            float(L),
            float(self.weight),
            0.5 * rho * self.cd_normal * d * L / 4.0,
            0.5 * rho * self.cd_tangential * math.pi * d * L,
            float(self.axial_stiffness),
        )

    def force_W(self, p_WE, v_WE=(0.0, 0.0, 0.0)) -> np.ndarray:
        """The force (3, world) on the vehicle at the attachment point at ``p_WE`` moving with ``v_WE``."""
        T = self.kernel()
        p = np.asarray(p_WE, dtype=float)
        u = np.asarray(v_WE, dtype=float)
        fx, fy, fz = _force_W(T, p[0], p[1], p[2], u[0], u[1], u[2])
        return np.array([fx, fy, fz])


@njit(cache=True)
def catenary(h, b, L, w):
    """(H, V): the horizontal tension and the downward force at the end E of an inextensible
    catenary of length ``L`` and weight ``w`` per metre from A to E, E at horizontal distance
    ``h >= 0`` from A and height ``b`` above it (``L > sqrt(h^2 + b^2)``). ``H >= 0`` pulls E
    towards A; ``V`` > 0 pulls it down. ``w < 0``: the mirror image of ``-w`` (a buoyant cable)."""
    if w == 0.0:
        return 0.0, 0.0
    s = 1.0 if w > 0.0 else -1.0
    wa = abs(w)
    bb = s * b
    chord2 = L * L - bb * bb
    if chord2 <= 0.0:
        return 0.0, s * wa * L
    beta = math.atanh(bb / L)
    r2 = math.sqrt(chord2)
    if h <= 1e-9 * L:  # folded straight down: no horizontal tension, half the cable plus b on E's side
        return 0.0, s * wa * 0.5 * (L + bb)
    r = r2 / h
    if r <= 1.0 + 1e-12:
        r = 1.0 + 1e-12
    # sinh(u) / u = r: convex, Newton from sqrt(6 (r - 1)) >= the root converges from the right
    u = math.sqrt(6.0 * (r - 1.0))
    if r > 10.0:  # sinh(u) / u > e^u / (2u) (1 - e^-2u): the root is below log(2 r u) for u >= 1
        u = min(u, 2.0 * math.log(2.0 * r) + 1.0)
    for _ in range(100):
        f = math.sinh(u) - r * u
        fp = math.cosh(u) - r
        if fp <= 0.0:
            u *= 1.5
            continue
        du = f / fp
        u -= du
        if abs(du) <= 1e-14 * (1.0 + u):
            break
    a = h / (2.0 * u)
    H = wa * a
    return H, s * H * math.sinh(u + beta)


@njit(cache=True, **NO_REFCOUNT)
def _force_W(T, ex, ey, ez, ux, uy, uz):
    """Force (world) on the vehicle at E = (ex, ey, ez) moving with (ux, uy, uz)."""
    dx = T.anchor_W[0] - ex
    dy = T.anchor_W[1] - ey
    dz = T.anchor_W[2] - ez
    h = math.sqrt(dx * dx + dy * dy)
    b = dz  # E's height above A (NED: z down)
    c = math.sqrt(h * h + b * b)
    L = T.length
    Lc = L
    stretch = 0.0
    if c * (1.0 + EPS_TAUT) >= L:
        Lc = c * (1.0 + EPS_TAUT)
        stretch = T.axial_stiffness * (Lc - L) / L
    H, V = catenary(h, b, Lc, T.weight)
    fx, fy, fz = 0.0, 0.0, V
    if h > 0.0:
        fx = H * dx / h
        fy = H * dy / h
    if c > 0.0:
        nx, ny, nz = dx / c, dy / c, dz / c  # E -> A
        fx += stretch * nx
        fy += stretch * ny
        fz += stretch * nz
        ut = ux * nx + uy * ny + uz * nz
        vx, vy, vz = ux - ut * nx, uy - ut * ny, uz - ut * nz
        un = math.sqrt(vx * vx + vy * vy + vz * vz)
        fx -= T.drag_n * un * vx + T.drag_t * abs(ut) * ut * nx
        fy -= T.drag_n * un * vy + T.drag_t * abs(ut) * ut * ny
        fz -= T.drag_n * un * vz + T.drag_t * abs(ut) * ut * nz
    return fx, fy, fz


@njit(cache=True, **NO_REFCOUNT)
def tether_wrench(T, q, v, tau):
    """The tether's wrench on the vehicle into ``tau[0:6]`` (body force and moment about the
    vehicle origin, FRD) at the vehicle state ``q[0:7]`` (p_WB, quaternion x, y, z, w) and
    ``v[0:6]`` (v_B, omega_B). ``T.enabled`` 0: ``tau`` is left as it is."""
    if T.enabled == 0:
        return
    x, y, z, w = q[3], q[4], q[5], q[6]
    # R_WB from the unit quaternion
    r00 = 1.0 - 2.0 * (y * y + z * z)
    r01 = 2.0 * (x * y - z * w)
    r02 = 2.0 * (x * z + y * w)
    r10 = 2.0 * (x * y + z * w)
    r11 = 1.0 - 2.0 * (x * x + z * z)
    r12 = 2.0 * (y * z - x * w)
    r20 = 2.0 * (x * z - y * w)
    r21 = 2.0 * (y * z + x * w)
    r22 = 1.0 - 2.0 * (x * x + y * y)
    rx, ry, rz = T.r_B[0], T.r_B[1], T.r_B[2]
    ex = q[0] + r00 * rx + r01 * ry + r02 * rz
    ey = q[1] + r10 * rx + r11 * ry + r12 * rz
    ez = q[2] + r20 * rx + r21 * ry + r22 * rz
    # velocity of E in the body frame: v_B + omega_B x r_B, then to the world
    wx, wy, wz = v[3], v[4], v[5]
    bx = v[0] + wy * rz - wz * ry
    by = v[1] + wz * rx - wx * rz
    bz = v[2] + wx * ry - wy * rx
    ux = r00 * bx + r01 * by + r02 * bz
    uy = r10 * bx + r11 * by + r12 * bz
    uz = r20 * bx + r21 * by + r22 * bz
    fx, fy, fz = _force_W(T, ex, ey, ez, ux, uy, uz)
    # to the body frame (R_WB^T f)
    gx = r00 * fx + r10 * fy + r20 * fz
    gy = r01 * fx + r11 * fy + r21 * fz
    gz = r02 * fx + r12 * fy + r22 * fz
    tau[0] = gx
    tau[1] = gy
    tau[2] = gz
    tau[3] = ry * gz - rz * gy
    tau[4] = rz * gx - rx * gz
    tau[5] = rx * gy - ry * gx


def wrench_B(tether: Tether, q, v) -> np.ndarray:
    """The tether's wrench (6, body: force, moment about the vehicle origin) at ``q``, ``v``."""
    tau = np.zeros(6)
    tether_wrench(tether.kernel(), np.ascontiguousarray(q, dtype=float), np.ascontiguousarray(v, dtype=float), tau)
    return tau
