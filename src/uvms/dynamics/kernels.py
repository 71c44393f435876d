"""Compiled (numba) kernels of the UVMS dynamics: kinematics, RNEA, CRBA, ABA, hydrodynamics, RK4.

Spatial algebra in body coordinates, Pinocchio's layout: a motion vector is ``[v (3); w (3)]``
and a force vector ``[f (3); n (3)]``; a transform from a parent frame P to a child frame C is
stored as ``(R_PC, p_PC)``. Every kernel here is checked against Pinocchio in ``tests/``.

The argument ``P`` is the named tuple :class:`uvms.dynamics.params.KernelModel` of a model
(``model.kernel``), ``W`` the named tuple :class:`uvms.dynamics.params.Workspace` of a
:class:`uvms.dynamics.data.Data`. Nothing here allocates on the hot path.

Topology: body 0 is the vehicle (free-flyer root); body i >= 1 hangs from ``P.parent[i] < i``
by one joint, revolute or prismatic (``P.jtype``), whose coordinate is ``q[6 + i]`` and rate
``v[5 + i]`` (Pinocchio's order for the URDF: depth first, so any tree, branches included).
Fixed joints were merged into their parent body when the model was loaded. The joint's motion
subspace is ``S_i = [0; axis_i]`` (revolute) or ``[axis_i; 0]`` (prismatic) in body i's frame.
A mimic follower (``P.mimic``) has no coordinate of its own: body i moves with
``q_i = coord_scale[i] q[coord[i] + 1] + coord_offset[i]`` (``_joint_q``, ``_joint_v``), and the
algorithms work on the reduced coordinates: Jacobian columns and joint forces of followers add
into their leader's (J G, G^T tau), the CRBA gives M_r = G^T M G, and the forward dynamics
solve M_r by Cholesky instead of the ABA (``_fd_mimic``). Without mimics every path is the one
it always was (the same operations: bit-identical results).

Per body ``i`` the Newton-Euler force balance is (Fossen 2011, Eq. 6.3, applied link by link):

    f_i = (I_i + M_A,i) a_i + v_i x* (I_i v_i) + v_r,i x* (M_A,i v_r,i) - M_A,i a_c,i
          + D_l,i v_r,i + D_q,i |v_r,i| v_r,i + lift_i - g_i(q) - f_ext,i

with ``v_r = v - v_c`` the velocity relative to a uniform current ``v_c`` and ``a_c`` the rate of
change of the current's body-frame components. In moving water (waves, a current profile or
variation: ``_sea_flow``, ``_body_bias_sea``; docs/sea.md) ``v_c`` is the water's velocity at
each body's origin, ``a_c`` adds its acceleration, and the Froude-Krylov force ``rho V a_w``
acts at the centre of buoyancy; that code is compiled only for a model of the sea's kernel
class (``has_sea``). Added mass therefore sits inside the inertia
``I + M_A`` (``IM6`` in ``P``) that the CRBA composes into ``M`` and the ABA articulates, and is
solved implicitly. Everything but the first term is the body's *bias force*
(:func:`_body_bias`), shared by the RNEA and the ABA.

The plant (``rk4_steps`` -> ``plant_derivative`` -> ``_aba``) solves the forward dynamics with
the articulated-body algorithm, O(n), without forming M; ``crba`` + ``cholesky_solve`` give the
same accelerations (the tests check one against the other and both against Pinocchio).

Implementation notes (speed, measured): the kernels are compiled without NRT reference
counting (``_RC`` below); they work on scalars and tuples of scalars, which LLVM keeps in
registers, and index the arrays element by element (no ``Rl[i]`` views). Helpers that take
arrays are ``inline='always'`` (inlined by numba: no argument marshalling); helpers on scalars
and tuples are inlined by LLVM where it pays. Inlining ``_aba`` itself made it slower.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange
from numba.extending import overload

from uvms.compilation import pause_gc_while_compiling
from uvms.dynamics.fastcall import NO_REFCOUNT
from uvms.dynamics.tether import tether_wrench

pause_gc_while_compiling()  # the garbage collector rests while a kernel here compiles

# indices into the scalar array P[-1]
S_G, S_RHO, S_ADDED, S_DAMP, S_LIFT, S_REST, S_JFRIC, S_CX, S_CY, S_CZ = range(10)
S_STOPK, S_STOPD, S_SURF, S_FLOW, S_NWAVE, S_NPROF, S_NSCAL = 10, 11, 12, 13, 14, 15, 16
# The sea's array P.sea (W_N columns): rows 0..nb-1 per body the displaced mass rho V (kg) and the
# centre of buoyancy (body frame, m); then S_NWAVE rows of wave components (columns below;
# uvms.dynamics.sea.Sea.kernel_arrays); then S_NPROF rows of the current's profile: depth (m),
# factor on current_W. One array, not three: every array in P is one more argument to pass.
W_A, W_AW, W_AW2, W_KX, W_KY, W_CB, W_SB, W_OM, W_PH, W_K, W_E2H, W_INV, W_N = range(13)
# the water's state, row F_ROW of the workspace's scratch W.scr: the time at the start of an
# rk4_steps call, the time of the current RK4 stage (s), the current's slow variation (world NED, m/s, 3)
F_ROW = 3
F_T0, F_T, F_GX, F_GY, F_GZ = range(5)
# columns of the contact array C (n_objects, C_N), one row per object (``_contacts``):
# type code, point (plane: a point of it; cylinder: the middle of its axis; sphere: centre),
# direction (plane: unit normal into the object; cylinder: unit axis), stiffness Ke (N/m),
# damping Kd (N s/m), radius (m), half length (m; inf for an infinite cylinder), then friction:
# the static and kinetic coefficients mu_s >= mu_k (0: frictionless) and the contact's state,
# written by the plant (``_friction``): the anchor point (world, m) and the mode (C_MODE: FM_*)
C_TYPE, C_PX, C_PY, C_PZ, C_NX, C_NY, C_NZ, C_KE, C_KD, C_R, C_HL = range(11)
C_MUS, C_MUK, C_AX, C_AY, C_AZ, C_MODE, C_N = range(11, 18)
# friction modes of column C_MODE: not touching (no anchor), sticking, slipping
FM_FREE, FM_STICK, FM_SLIP = 0.0, 1.0, 2.0
# contact type codes of column C_TYPE (a row of zeros is no object)
CT_NONE, CT_PLANE, CT_CYLINDER, CT_SPHERE = 0, 1, 2, 3
# joint types of ``P.jtype`` (a continuous joint is a revolute one without limits)
J_REVOLUTE, J_PRISMATIC = 0, 1

_CACHE = True
# Fused multiply-add only (LLVM's "contract"): a*b + c in one rounding. Measured on the RK4 step
# of the default model: 5.2 -> 4.6 us. No other fast-math flag: "nnan"/"ninf" would let LLVM drop the
# NaN checks, "reassoc" would reorder sums (and gained nothing more). Results stay deterministic
# on a given CPU; they differ from the unfused ones at round-off level (~1e-16 relative).
_FAST = {"contract"}
# No NRT reference counting in the kernels (uvms.dynamics.fastcall.NO_REFCOUNT: the one module
# that touches numba's internals says why).
_RC = NO_REFCOUNT
#: the flags of every compiled kernel, for the packages that compile their own beside these
FASTMATH = _FAST
JIT_FLAGS = _RC


# ============================================================================ scalar helpers
# 3x3 matrices are 9-tuples in row-major order, vectors are tuples. Symmetric 3x3 blocks are
# 6-tuples of their upper triangle (00, 01, 02, 11, 12, 22).


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _quat_R(qx, qy, qz, qw):
    """Rotation matrix (9-tuple) of the quaternion (x, y, z, w), normalised first."""
    n = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    qx /= n
    qy /= n
    qz /= n
    qw /= n
    return (
        1 - 2 * (qy * qy + qz * qz),
        2 * (qx * qy - qz * qw),
        2 * (qx * qz + qy * qw),
        2 * (qx * qy + qz * qw),
        1 - 2 * (qx * qx + qz * qz),
        2 * (qy * qz - qx * qw),
        2 * (qx * qz - qy * qw),
        2 * (qy * qz + qx * qw),
        1 - 2 * (qx * qx + qy * qy),
    )


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _axis_angle(x, y, z, ang):
    """Rotation matrix (9-tuple) of the angle ``ang`` about the unit axis (x, y, z)."""
    c = math.cos(ang)
    s = math.sin(ang)
    t = 1.0 - c
    return (
        t * x * x + c,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        t * y * y + c,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        t * z * z + c,
    )


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _mul3(A, B):
    """A B for 3x3 9-tuples."""
    a00, a01, a02, a10, a11, a12, a20, a21, a22 = A
    b00, b01, b02, b10, b11, b12, b20, b21, b22 = B
    return (
        a00 * b00 + a01 * b10 + a02 * b20,
        a00 * b01 + a01 * b11 + a02 * b21,
        a00 * b02 + a01 * b12 + a02 * b22,
        a10 * b00 + a11 * b10 + a12 * b20,
        a10 * b01 + a11 * b11 + a12 * b21,
        a10 * b02 + a11 * b12 + a12 * b22,
        a20 * b00 + a21 * b10 + a22 * b20,
        a20 * b01 + a21 * b11 + a22 * b21,
        a20 * b02 + a21 * b12 + a22 * b22,
    )


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _mulT3(R, x, y, z):
    """R^T (x, y, z): a parent-frame vector in the child frame."""
    return (R[0] * x + R[3] * y + R[6] * z, R[1] * x + R[4] * y + R[7] * z, R[2] * x + R[5] * y + R[8] * z)


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _motion_to_child(R, p, m):
    """X m: motion vector m (6-tuple) of the parent in the child frame (R, p) -> 6-tuple."""
    vx = m[0] + m[4] * p[2] - m[5] * p[1]
    vy = m[1] + m[5] * p[0] - m[3] * p[2]
    vz = m[2] + m[3] * p[1] - m[4] * p[0]
    return (
        R[0] * vx + R[3] * vy + R[6] * vz,
        R[1] * vx + R[4] * vy + R[7] * vz,
        R[2] * vx + R[5] * vy + R[8] * vz,
        R[0] * m[3] + R[3] * m[4] + R[6] * m[5],
        R[1] * m[3] + R[4] * m[4] + R[7] * m[5],
        R[2] * m[3] + R[5] * m[4] + R[8] * m[5],
    )


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _force_to_parent(R, p, f):
    """X^T f: force f (6-tuple) of the child frame (R, p) in the parent frame -> 6-tuple."""
    fx = R[0] * f[0] + R[1] * f[1] + R[2] * f[2]
    fy = R[3] * f[0] + R[4] * f[1] + R[5] * f[2]
    fz = R[6] * f[0] + R[7] * f[1] + R[8] * f[2]
    nx = R[0] * f[3] + R[1] * f[4] + R[2] * f[5]
    ny = R[3] * f[3] + R[4] * f[4] + R[5] * f[5]
    nz = R[6] * f[3] + R[7] * f[4] + R[8] * f[5]
    return (fx, fy, fz, nx + p[1] * fz - p[2] * fy, ny + p[2] * fx - p[0] * fz, nz + p[0] * fy - p[1] * fx)


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _cross_force(v, f):
    """v x* f (spatial force cross product) of 6-tuples."""
    vx, vy, vz, wx, wy, wz = v
    return (
        wy * f[2] - wz * f[1],
        wz * f[0] - wx * f[2],
        wx * f[1] - wy * f[0],
        vy * f[2] - vz * f[1] + wy * f[5] - wz * f[4],
        vz * f[0] - vx * f[2] + wz * f[3] - wx * f[5],
        vx * f[1] - vy * f[0] + wx * f[4] - wy * f[3],
    )


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _add6(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3], a[4] + b[4], a[5] + b[5])


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _sym_blocks_mv(A, B, D, x):
    """[[A, B], [B^T, D]] x for symmetric A, D (6-tuples) and B (9-tuple); x a 6-tuple."""
    a00, a01, a02, a11, a12, a22 = A
    b00, b01, b02, b10, b11, b12, b20, b21, b22 = B
    d00, d01, d02, d11, d12, d22 = D
    x0, x1, x2, x3, x4, x5 = x
    return (
        a00 * x0 + a01 * x1 + a02 * x2 + b00 * x3 + b01 * x4 + b02 * x5,
        a01 * x0 + a11 * x1 + a12 * x2 + b10 * x3 + b11 * x4 + b12 * x5,
        a02 * x0 + a12 * x1 + a22 * x2 + b20 * x3 + b21 * x4 + b22 * x5,
        b00 * x0 + b10 * x1 + b20 * x2 + d00 * x3 + d01 * x4 + d02 * x5,
        b01 * x0 + b11 * x1 + b21 * x2 + d01 * x3 + d11 * x4 + d12 * x5,
        b02 * x0 + b12 * x1 + b22 * x2 + d02 * x3 + d12 * x4 + d22 * x5,
    )


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _rot_sym(R, A):
    """R A R^T for a symmetric A (6-tuple, upper triangle) -> 6-tuple."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R
    a00, a01, a02, a11, a12, a22 = A
    # T = A R^T
    t00 = a00 * r00 + a01 * r01 + a02 * r02
    t01 = a00 * r10 + a01 * r11 + a02 * r12
    t02 = a00 * r20 + a01 * r21 + a02 * r22
    t10 = a01 * r00 + a11 * r01 + a12 * r02
    t11 = a01 * r10 + a11 * r11 + a12 * r12
    t12 = a01 * r20 + a11 * r21 + a12 * r22
    t20 = a02 * r00 + a12 * r01 + a22 * r02
    t21 = a02 * r10 + a12 * r11 + a22 * r12
    t22 = a02 * r20 + a12 * r21 + a22 * r22
    # R T, upper triangle only
    return (
        r00 * t00 + r01 * t10 + r02 * t20,
        r00 * t01 + r01 * t11 + r02 * t21,
        r00 * t02 + r01 * t12 + r02 * t22,
        r10 * t01 + r11 * t11 + r12 * t21,
        r10 * t02 + r11 * t12 + r12 * t22,
        r20 * t02 + r21 * t12 + r22 * t22,
    )


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _rot_gen(R, B):
    """R B R^T for a general 3x3 B (9-tuple) -> 9-tuple."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R
    b00, b01, b02, b10, b11, b12, b20, b21, b22 = B
    # T = B R^T
    t00 = b00 * r00 + b01 * r01 + b02 * r02
    t01 = b00 * r10 + b01 * r11 + b02 * r12
    t02 = b00 * r20 + b01 * r21 + b02 * r22
    t10 = b10 * r00 + b11 * r01 + b12 * r02
    t11 = b10 * r10 + b11 * r11 + b12 * r12
    t12 = b10 * r20 + b11 * r21 + b12 * r22
    t20 = b20 * r00 + b21 * r01 + b22 * r02
    t21 = b20 * r10 + b21 * r11 + b22 * r12
    t22 = b20 * r20 + b21 * r21 + b22 * r22
    return (
        r00 * t00 + r01 * t10 + r02 * t20,
        r00 * t01 + r01 * t11 + r02 * t21,
        r00 * t02 + r01 * t12 + r02 * t22,
        r10 * t00 + r11 * t10 + r12 * t20,
        r10 * t01 + r11 * t11 + r12 * t21,
        r10 * t02 + r11 * t12 + r12 * t22,
        r20 * t00 + r21 * t10 + r22 * t20,
        r20 * t01 + r21 * t11 + r22 * t21,
        r20 * t02 + r21 * t12 + r22 * t22,
    )


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _inertia_to_parent(R, p, A, B, D):
    """X^T I X for a symmetric 6x6 I = [[A, B], [B^T, D]] of the child frame (R, p).

    With A', B', D' the blocks rotated into the parent (R . R^T) and P = [p]x:
    X^T I X = [[A', B' - A' P], [., D' + P B' - B'^T P - P A' P]] (symmetric), where
    A' P has rows a'_r x p, P B' columns p x b'_c, B'^T P = -(P B')^T and P A' P = P (A' P).
    Returns (A'' 6-tuple, top-right block 9-tuple, D'' 6-tuple).
    """
    px, py, pz = p
    a00, a01, a02, a11, a12, a22 = _rot_sym(R, A)
    b00, b01, b02, b10, b11, b12, b20, b21, b22 = _rot_gen(R, B)
    d00, d01, d02, d11, d12, d22 = _rot_sym(R, D)
    # C = A' P, row r = a'_r x p
    c00 = a01 * pz - a02 * py
    c01 = a02 * px - a00 * pz
    c02 = a00 * py - a01 * px
    c10 = a11 * pz - a12 * py
    c11 = a12 * px - a01 * pz
    c12 = a01 * py - a11 * px
    c20 = a12 * pz - a22 * py
    c21 = a22 * px - a02 * pz
    c22 = a02 * py - a12 * px
    # E = P B', column c = p x b'_c
    e00 = py * b20 - pz * b10
    e10 = pz * b00 - px * b20
    e20 = px * b10 - py * b00
    e01 = py * b21 - pz * b11
    e11 = pz * b01 - px * b21
    e21 = px * b11 - py * b01
    e02 = py * b22 - pz * b12
    e12 = pz * b02 - px * b22
    e22 = px * b12 - py * b02
    # F = P C (upper triangle; symmetric), column c = p x c_c
    f00 = py * c20 - pz * c10
    f01 = py * c21 - pz * c11
    f02 = py * c22 - pz * c12
    f11 = pz * c01 - px * c21
    f12 = pz * c02 - px * c22
    f22 = px * c12 - py * c02
    top = (b00 - c00, b01 - c01, b02 - c02, b10 - c10, b11 - c11, b12 - c12, b20 - c20, b21 - c21, b22 - c22)
    bot = (
        d00 + 2.0 * e00 - f00,
        d01 + e01 + e10 - f01,
        d02 + e02 + e20 - f02,
        d11 + 2.0 * e11 - f11,
        d12 + e12 + e21 - f12,
        d22 + 2.0 * e22 - f22,
    )
    return (a00, a01, a02, a11, a12, a22), top, bot


# ============================================================================ array helpers
# (inline='always': numba inlines them, so the arrays are never passed as arguments)


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _get3x3(X, i):
    return (X[i, 0, 0], X[i, 0, 1], X[i, 0, 2], X[i, 1, 0], X[i, 1, 1], X[i, 1, 2], X[i, 2, 0], X[i, 2, 1], X[i, 2, 2])


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _set3x3(X, i, R):
    X[i, 0, 0] = R[0]
    X[i, 0, 1] = R[1]
    X[i, 0, 2] = R[2]
    X[i, 1, 0] = R[3]
    X[i, 1, 1] = R[4]
    X[i, 1, 2] = R[5]
    X[i, 2, 0] = R[6]
    X[i, 2, 1] = R[7]
    X[i, 2, 2] = R[8]


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _get6(X, i):
    return (X[i, 0], X[i, 1], X[i, 2], X[i, 3], X[i, 4], X[i, 5])


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _set6(X, i, f):
    X[i, 0] = f[0]
    X[i, 1] = f[1]
    X[i, 2] = f[2]
    X[i, 3] = f[3]
    X[i, 4] = f[4]
    X[i, 5] = f[5]


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _add_to6(X, i, f):
    X[i, 0] += f[0]
    X[i, 1] += f[1]
    X[i, 2] += f[2]
    X[i, 3] += f[3]
    X[i, 4] += f[4]
    X[i, 5] += f[5]


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _get_inertia(X, i):
    """Blocks (A, B, D) of the symmetric 6x6 X[i], read from its upper triangle."""
    A = (X[i, 0, 0], X[i, 0, 1], X[i, 0, 2], X[i, 1, 1], X[i, 1, 2], X[i, 2, 2])
    B = (X[i, 0, 3], X[i, 0, 4], X[i, 0, 5], X[i, 1, 3], X[i, 1, 4], X[i, 1, 5], X[i, 2, 3], X[i, 2, 4], X[i, 2, 5])
    D = (X[i, 3, 3], X[i, 3, 4], X[i, 3, 5], X[i, 4, 4], X[i, 4, 5], X[i, 5, 5])
    return A, B, D


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _copy_inertia(src, dst, i):
    """dst[i] = src[i] on the upper triangle (the part the kernels read)."""
    A, B, D = _get_inertia(src, i)
    dst[i, 0, 0] = A[0]
    dst[i, 0, 1] = A[1]
    dst[i, 0, 2] = A[2]
    dst[i, 1, 1] = A[3]
    dst[i, 1, 2] = A[4]
    dst[i, 2, 2] = A[5]
    dst[i, 0, 3] = B[0]
    dst[i, 0, 4] = B[1]
    dst[i, 0, 5] = B[2]
    dst[i, 1, 3] = B[3]
    dst[i, 1, 4] = B[4]
    dst[i, 1, 5] = B[5]
    dst[i, 2, 3] = B[6]
    dst[i, 2, 4] = B[7]
    dst[i, 2, 5] = B[8]
    dst[i, 3, 3] = D[0]
    dst[i, 3, 4] = D[1]
    dst[i, 3, 5] = D[2]
    dst[i, 4, 4] = D[3]
    dst[i, 4, 5] = D[4]
    dst[i, 5, 5] = D[5]


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _add_inertia(X, i, A, B, D):
    """Upper triangle of X[i] += [[A, B], [B^T, D]]."""
    X[i, 0, 0] += A[0]
    X[i, 0, 1] += A[1]
    X[i, 0, 2] += A[2]
    X[i, 1, 1] += A[3]
    X[i, 1, 2] += A[4]
    X[i, 2, 2] += A[5]
    X[i, 0, 3] += B[0]
    X[i, 0, 4] += B[1]
    X[i, 0, 5] += B[2]
    X[i, 1, 3] += B[3]
    X[i, 1, 4] += B[4]
    X[i, 1, 5] += B[5]
    X[i, 2, 3] += B[6]
    X[i, 2, 4] += B[7]
    X[i, 2, 5] += B[8]
    X[i, 3, 3] += D[0]
    X[i, 3, 4] += D[1]
    X[i, 3, 5] += D[2]
    X[i, 4, 4] += D[3]
    X[i, 4, 5] += D[4]
    X[i, 5, 5] += D[5]


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _sym_mv(X, i, x):
    """X[i] x for the symmetric 6x6 X[i] (upper triangle read)."""
    A, B, D = _get_inertia(X, i)
    return _sym_blocks_mv(A, B, D, x)


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _cross_motion(V, m):
    """V x m (spatial motion cross product) of 6-tuples: [w x m_v + v x m_w; w x m_w]."""
    vx, vy, vz, wx, wy, wz = V
    return (
        wy * m[2] - wz * m[1] + vy * m[5] - vz * m[4],
        wz * m[0] - wx * m[2] + vz * m[3] - vx * m[5],
        wx * m[1] - wy * m[0] + vx * m[4] - vy * m[3],
        wy * m[5] - wz * m[4],
        wz * m[3] - wx * m[5],
        wx * m[4] - wy * m[3],
    )


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _motion_subspace(P, i):
    """S_i (6-tuple) of the joint of body i: [0; axis] revolute, [axis; 0] prismatic."""
    a0, a1, a2 = P.axis[i, 0], P.axis[i, 1], P.axis[i, 2]
    if P.jtype[i] == J_PRISMATIC:
        return (a0, a1, a2, 0.0, 0.0, 0.0)
    return (0.0, 0.0, 0.0, a0, a1, a2)


def _mimic_type(P) -> bool:
    """Whether the numba type of a kernel model ``P`` is that of a model with mimic joints
    (:class:`uvms.dynamics.params.MimicKernelModel`, marked ``HAS_MIMIC``)."""
    return bool(getattr(getattr(P, "instance_class", None), "HAS_MIMIC", False))


def has_mimic(P) -> bool:
    """``P.mimic``; compiled, a constant of ``P``'s type. A model with mimic joints has a kernel
    model of its own class (uvms.dynamics.params.MimicKernelModel), so each kernel compiles once
    for models without mimics, with none of the mimic paths in its code (~5 s less of the
    dynamics' ~25 s to compile), and once more for the first model with mimics."""
    return bool(P.mimic)


@overload(has_mimic, inline="always")
def _has_mimic_compiled(P):
    flag = _mimic_type(P)
    return lambda P: flag


def _sea_type(P) -> bool:
    """Whether the numba type of a kernel model ``P`` is that of a model in moving water
    (``uvms.dynamics.params.SeaKernelModel``, marked ``HAS_SEA``)."""
    return bool(getattr(getattr(P, "instance_class", None), "HAS_SEA", False))


def has_sea(P) -> bool:
    """Whether the water moves unevenly (waves, a current profile or variation: ``_sea_flow``);
    compiled, a constant of ``P``'s type, as ``has_mimic``: still water compiles none of the
    sea's code into the plant's step (measured: the run-time switch alone made it ~1.3x slower)."""
    return bool(P.scalars[S_FLOW] > 0.5)


@overload(has_sea, inline="always")
def _has_sea_compiled(P):
    flag = _sea_type(P)
    return lambda P: flag


def _bodies_type(P) -> bool:
    """Whether the numba type of a kernel model ``P`` is that of a step with whole-body contact
    (``uvms.dynamics.params.BodyKernelModel`` and its kin, marked ``HAS_BODIES``)."""
    return bool(getattr(getattr(P, "instance_class", None), "HAS_BODIES", False))


def has_bodies(P) -> bool:
    """Whether every link's collision shapes touch the objects (``uvms.dynamics.params.with_bodies``);
    compiled, a constant of ``P``'s type, as ``has_sea``."""
    return bool(getattr(type(P), "HAS_BODIES", False))


@overload(has_bodies, inline="always")
def _has_bodies_compiled(P):
    flag = _bodies_type(P)
    return lambda P: flag


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _joint_q(P, q, i):
    """Joint coordinate of body i: q[6 + i], or for a mimic follower m q_leader + offset."""
    x = q[P.coord[i] + 1]
    if has_mimic(P):
        x = P.coord_scale[i] * x + P.coord_offset[i]
    return x


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _joint_v(P, v, i):
    """Joint rate (or acceleration, from a v-layout vector) of body i: v[5 + i], or m v_leader."""
    x = v[P.coord[i]]
    if has_mimic(P):
        x = P.coord_scale[i] * x
    return x


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _local(P, i, x):
    """Pose (R 9-tuple, p 3-tuple) of body i in its parent at joint coordinate ``x``."""
    Rp = _get3x3(P.R_parent, i)
    a0, a1, a2 = P.axis[i, 0], P.axis[i, 1], P.axis[i, 2]
    px, py, pz = P.p_parent[i, 0], P.p_parent[i, 1], P.p_parent[i, 2]
    if P.jtype[i] == J_PRISMATIC:
        tx, ty, tz = a0 * x, a1 * x, a2 * x
        return Rp, (
            px + Rp[0] * tx + Rp[1] * ty + Rp[2] * tz,
            py + Rp[3] * tx + Rp[4] * ty + Rp[5] * tz,
            pz + Rp[6] * tx + Rp[7] * ty + Rp[8] * tz,
        )
    return _mul3(Rp, _axis_angle(a0, a1, a2, x)), (px, py, pz)


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _dot6(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4] + a[5] * b[5]


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _axpy6(s, x, y):
    """s x + y for 6-tuples."""
    return (s * x[0] + y[0], s * x[1] + y[1], s * x[2] + y[2], s * x[3] + y[3], s * x[4] + y[4], s * x[5] + y[5])


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _bias_current(P, i, V, cb, added):
    """Inertial bias of body i in a current: v x* (I v) - M_A a_c + v_r x* (M_A v_r)."""
    f = _cross_force(V, _sym_mv(P.I6, i, V))
    if added:
        # a_c = [-w x v_cB; 0], the rate of change of the current's body-frame components
        wx, wy, wz = V[3], V[4], V[5]
        ac = (wy * cb[2] - wz * cb[1], wz * cb[0] - wx * cb[2], wx * cb[1] - wy * cb[0], 0.0, 0.0, 0.0)
        Vr = (V[0] - cb[0], V[1] - cb[1], V[2] - cb[2], V[3], V[4], V[5])
        f = _add6(f, _sym_mv(P.MA6, i, ac))
        f = _add6(f, _cross_force(Vr, _sym_mv(P.MA6, i, Vr)))
    return f


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _element_wrench(P, e, Vr, damp, lift_on):
    """Damping and lift wrench of hydrodynamic element e on its body (body frame, applied)."""
    Rhe = _get3x3(P.R_hydro, e)
    phe = (P.p_hydro[e, 0], P.p_hydro[e, 1], P.p_hydro[e, 2])
    vh = _motion_to_child(Rhe, phe, Vr)
    fh0 = 0.0
    fh1 = 0.0
    fh2 = 0.0
    fh3 = 0.0
    fh4 = 0.0
    fh5 = 0.0
    if damp:
        Dl = P.linear_damping
        Dq = P.quadratic_damping
        fh0 = -(Dl[e, 0] + Dq[e, 0] * abs(vh[0])) * vh[0]
        fh1 = -(Dl[e, 1] + Dq[e, 1] * abs(vh[1])) * vh[1]
        fh2 = -(Dl[e, 2] + Dq[e, 2] * abs(vh[2])) * vh[2]
        fh3 = -(Dl[e, 3] + Dq[e, 3] * abs(vh[3])) * vh[3]
        fh4 = -(Dl[e, 4] + Dq[e, 4] * abs(vh[4])) * vh[4]
        fh5 = -(Dl[e, 5] + Dq[e, 5] * abs(vh[5])) * vh[5]
    c = P.lift_coefficient[e]
    if lift_on and c != 0.0:
        cpx, cpy, cpz = P.center_of_pressure[e, 0], P.center_of_pressure[e, 1], P.center_of_pressure[e, 2]
        ly = -c * vh[0] * vh[1]
        lz = -c * vh[0] * vh[2]
        fh1 += ly
        fh2 += lz
        # moment of the lift about the hydro origin: r_cp x [0, ly, lz]
        fh3 += cpy * lz - cpz * ly
        fh4 += -cpx * lz
        fh5 += cpx * ly
    return _force_to_parent(Rhe, phe, (fh0, fh1, fh2, fh3, fh4, fh5))


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _body_bias(P, i, V, cb, z, flags):
    """Bias force of body i, body frame: every term of f_i but (I + M_A) a_i (module docstring).

    ``V`` body velocity (6-tuple), ``cb`` the current's velocity in the body frame, ``z`` the
    world z axis (down) in the body frame; ``flags`` the model's switches (``_flags``: ``cur``, a
    non-zero current). Damping and lift sum over the body's hydrodynamic elements (one per
    URDF link with hydrodynamics merged into the body).
    """
    cur, added, rest_on, damp, lift_on = flags
    # no current: v x* (I v) + v x* (M_A v) = v x* ((I + M_A) v), IM6 = I6 + MA6
    Vr = V
    if cur:
        # rigid part on v, added mass on the velocity relative to the water v_r = v - v_c
        f = _bias_current(P, i, V, cb, added)
        Vr = (V[0] - cb[0], V[1] - cb[1], V[2] - cb[2], V[3], V[4], V[5])
    else:
        f = _cross_force(V, _sym_mv(P.IM6, i, V))
    # applied hydrostatic, damping and lift wrench (body frame), subtracted from f
    e0 = 0.0
    e1 = 0.0
    e2 = 0.0
    e3 = 0.0
    e4 = 0.0
    e5 = 0.0
    if rest_on:
        # weight - buoyancy along z, moments r_g x (wg z) - r_b x (wb z); rest = [wg - wb, r_g wg - r_b wb]
        w = P.rest[i, 0]
        gx, gy, gz = P.rest[i, 1], P.rest[i, 2], P.rest[i, 3]
        zx, zy, zz = z
        e0 = w * zx
        e1 = w * zy
        e2 = w * zz
        e3 = gy * zz - gz * zy
        e4 = gz * zx - gx * zz
        e5 = gx * zy - gy * zx
    if damp or lift_on:
        for e in range(P.elem_start[i], P.elem_start[i + 1]):
            h = _element_wrench(P, e, Vr, damp, lift_on)
            e0 += h[0]
            e1 += h[1]
            e2 += h[2]
            e3 += h[3]
            e4 += h[4]
            e5 += h[5]
    return (f[0] - e0, f[1] - e1, f[2] - e2, f[3] - e3, f[4] - e4, f[5] - e5)


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _sea_flow(P, W, px, py, pz):
    """Velocity and acceleration of the water (world NED, m/s and m/s^2) at the point (px, py,
    pz) at the time of the current RK4 stage (``W.scr[F_ROW, F_T]``): the constant current times the
    profile's factor at the point's depth, plus the current's variation (``W.scr[F_ROW]``), plus the
    linear waves' orbital velocity and its time derivative (``uvms.dynamics.sea``). Above the
    surface (depth < 0) the water is taken at the surface."""
    sc = P.scalars
    d = pz - sc[S_SURF]
    if d < 0.0:
        d = 0.0
    X = P.sea
    nb = P.parent.shape[0]
    nw = int(sc[S_NWAVE])
    r0 = nb + nw  # the profile's first row
    m = int(sc[S_NPROF])
    f = 1.0
    if m > 0:
        if d <= X[r0, 0]:
            f = X[r0, 1]
        elif d >= X[r0 + m - 1, 0]:
            f = X[r0 + m - 1, 1]
        else:
            for j in range(r0 + 1, r0 + m):
                if d <= X[j, 0]:
                    s = (d - X[j - 1, 0]) / (X[j, 0] - X[j - 1, 0])
                    f = X[j - 1, 1] + s * (X[j, 1] - X[j - 1, 1])
                    break
    scr = W.scr
    ux = f * sc[S_CX] + scr[F_ROW, F_GX]
    uy = f * sc[S_CY] + scr[F_ROW, F_GY]
    uz = f * sc[S_CZ] + scr[F_ROW, F_GZ]
    ax = 0.0
    ay = 0.0
    az = 0.0
    t = scr[F_ROW, F_T]
    for j in range(nb, nb + nw):
        # cosh(k (h - d)) / sinh(k h) and sinh(k (h - d)) / sinh(k h) from exp(-k d), exp(-2 k h)
        ed = math.exp(-X[j, W_K] * d)
        e2 = X[j, W_E2H]
        es = e2 / ed if e2 != 0.0 else 0.0  # exp(-k (2 h - d)); e2 != 0 means k h < 373: ed > 0
        ch = (ed + es) * X[j, W_INV]
        sh = (ed - es) * X[j, W_INV]
        th = X[j, W_KX] * px + X[j, W_KY] * py - X[j, W_OM] * t + X[j, W_PH]
        c = math.cos(th)
        s = math.sin(th)
        uh = X[j, W_AW] * ch * c
        ah = X[j, W_AW2] * ch * s
        ux += uh * X[j, W_CB]
        uy += uh * X[j, W_SB]
        uz -= X[j, W_AW] * sh * s
        ax += ah * X[j, W_CB]
        ay += ah * X[j, W_SB]
        az += X[j, W_AW2] * sh * c
    return ux, uy, uz, ax, ay, az


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _body_bias_sea(P, i, V, cb, afb, z, flags):
    """``_body_bias`` in water that moves unevenly (waves, a current profile or variation):
    ``cb`` the water's velocity at the body, ``afb`` its acceleration (both body frame). The
    added mass acts on the acceleration relative to the water, and the pressure gradient that
    accelerates the water pushes the displaced volume (Froude-Krylov, at the centre of
    buoyancy): with a_w the water's acceleration,

        f_i = (I + M_A) a + v x* (I v) + v_r x* (M_A v_r) - M_A (a_w - w x v_w) - rho V a_w + ...

    (the body-frame rate of the water's velocity is a_w - w x v_w). Restoring, damping and
    lift on v_r as in still water (``flags`` as there; the current's own is not read)."""
    _cur, added, rest_on, damp, lift_on = flags
    f = _body_bias(P, i, V, cb, z, (True, False, rest_on, damp, lift_on))
    wx, wy, wz = V[3], V[4], V[5]
    if added:
        ac = (
            wy * cb[2] - wz * cb[1] - afb[0],
            wz * cb[0] - wx * cb[2] - afb[1],
            wx * cb[1] - wy * cb[0] - afb[2],
            0.0,
            0.0,
            0.0,
        )
        Vr = (V[0] - cb[0], V[1] - cb[1], V[2] - cb[2], V[3], V[4], V[5])
        f = _add6(f, _sym_mv(P.MA6, i, ac))
        f = _add6(f, _cross_force(Vr, _sym_mv(P.MA6, i, Vr)))
    rv = P.sea[i, 0]
    if rv != 0.0:
        bx, by, bz = P.sea[i, 1], P.sea[i, 2], P.sea[i, 3]
        gx, gy, gz = rv * afb[0], rv * afb[1], rv * afb[2]
        f = (
            f[0] - gx,
            f[1] - gy,
            f[2] - gz,
            f[3] - (by * gz - bz * gy),
            f[4] - (bz * gx - bx * gz),
            f[5] - (bx * gy - by * gx),
        )
    return f


def _sea_bias(P, W, i, V, z, fl):
    """Body i's bias force in water that moves unevenly (``_body_bias_sea``): the water's
    velocity and acceleration at the body's origin (``_sea_flow``, at W's world pose of body i),
    in the body frame. Compiled for a sea model's type (``has_sea``) only; for any other, a
    function of zeros that is never called, so that still water compiles none of the sea's code
    (a branch on ``has_sea`` is typed whichever way it goes)."""
    return _sea_bias_moving(P, W, i, V, z, fl)


def _sea_bias_moving(P, W, i, V, z, fl):
    Rwi = _get3x3(W.Rw, i)
    ux, uy, uz, ax, ay, az = _sea_flow(P, W, W.pw[i, 0], W.pw[i, 1], W.pw[i, 2])
    return _body_bias_sea(P, i, V, _mulT3(Rwi, ux, uy, uz), _mulT3(Rwi, ax, ay, az), z, fl)


@overload(_sea_bias)
def _sea_bias_compiled(P, W, i, V, z, fl):
    if _sea_type(P):
        return _sea_bias_moving
    return lambda P, W, i, V, z, fl: (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _flags(sc):
    """(current non-zero, added mass, restoring, damping, lift) switches of the model: the
    ``flags`` of ``_body_bias``."""
    cur = sc[S_CX] != 0.0 or sc[S_CY] != 0.0 or sc[S_CZ] != 0.0
    return cur, sc[S_ADDED] > 0.5, sc[S_REST] > 0.5, sc[S_DAMP] > 0.5, sc[S_LIFT] > 0.5


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _plane_contact(C, r, p, v):
    """Contact force (3) and signed penetration of the point (p, v) on the plane of row r of C.

    Penetration d = (p - p0) . n along the normal n into the object; F = -(Ke d + Kd d_dot) n
    for d > 0, never pulling (paper Eq. 3 plus optional damping). ``p``, ``v``: 3-tuples."""
    px, py, pz = p
    vx, vy, vz = v
    d = (px - C[r, C_PX]) * C[r, C_NX] + (py - C[r, C_PY]) * C[r, C_NY] + (pz - C[r, C_PZ]) * C[r, C_NZ]
    if d <= 0.0:
        return 0.0, 0.0, 0.0, d
    dd = vx * C[r, C_NX] + vy * C[r, C_NY] + vz * C[r, C_NZ]
    mag = C[r, C_KE] * d + C[r, C_KD] * dd
    if mag < 0.0:
        mag = 0.0
    return -mag * C[r, C_NX], -mag * C[r, C_NY], -mag * C[r, C_NZ], d


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _push_out(C, r, d, u, v):
    """Force (3) along the outward unit normal u for a penetration d > 0 at the velocity v
    (3-tuples): (Ke d + Kd d_dot) u with d_dot = -v . u, never pulling."""
    ux, uy, uz = u
    vx, vy, vz = v
    mag = C[r, C_KE] * d - C[r, C_KD] * (vx * ux + vy * uy + vz * uz)
    if mag < 0.0:
        mag = 0.0
    return mag * ux, mag * uy, mag * uz


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _sphere_contact(C, r, p, v):
    """Force (3) and signed penetration d = radius - |p - c| on the sphere of row r (outside
    surface; -d is the distance outside). At the centre itself, where the normal is undefined,
    the point is pushed up (world -z, NED)."""
    px, py, pz = p
    wx = px - C[r, C_PX]
    wy = py - C[r, C_PY]
    wz = pz - C[r, C_PZ]
    rho = math.sqrt(wx * wx + wy * wy + wz * wz)
    d = C[r, C_R] - rho
    if d <= 0.0:
        return 0.0, 0.0, 0.0, d
    if rho > 0.0:
        ux, uy, uz = wx / rho, wy / rho, wz / rho
    else:
        ux, uy, uz = 0.0, 0.0, -1.0
    fx, fy, fz = _push_out(C, r, d, (ux, uy, uz), v)
    return fx, fy, fz, d


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _perp(ex, ey, ez):
    """A unit vector perpendicular to the unit e: e x (the world axis least aligned with e)."""
    if abs(ex) <= abs(ey) and abs(ex) <= abs(ez):
        ux, uy, uz = 0.0, ez, -ey
    elif abs(ey) <= abs(ez):
        ux, uy, uz = -ez, 0.0, ex
    else:
        ux, uy, uz = ey, -ex, 0.0
    nu = math.sqrt(ux * ux + uy * uy + uz * uz)
    return ux / nu, uy / nu, uz / nu


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _cylinder_contact(C, r, p, v):
    """Force (3) and signed penetration on the solid cylinder of row r (a pipe or a hull).

    With s the coordinate along the unit axis e from the middle point and rho the distance
    from the axis: radial penetration d_r = radius - rho, through an end cap d_c = half length
    - |s| (inf for an infinite cylinder). Inside (both > 0) the point is pushed out through the
    nearer surface: d = min(d_r, d_c), normal radial or +-e. Outside, -d is the distance to the
    cylinder. On the axis itself (radial normal undefined) the radial push is along a fixed
    direction perpendicular to e."""
    px, py, pz = p
    ax = px - C[r, C_PX]
    ay = py - C[r, C_PY]
    az = pz - C[r, C_PZ]
    ex, ey, ez = C[r, C_NX], C[r, C_NY], C[r, C_NZ]
    s = ax * ex + ay * ey + az * ez
    wx = ax - s * ex
    wy = ay - s * ey
    wz = az - s * ez
    rho = math.sqrt(wx * wx + wy * wy + wz * wz)
    dr = C[r, C_R] - rho
    dc = C[r, C_HL] - abs(s)
    if dr <= 0.0 or dc <= 0.0:
        if dc > 0.0:
            return 0.0, 0.0, 0.0, dr
        if dr > 0.0:
            return 0.0, 0.0, 0.0, dc
        return 0.0, 0.0, 0.0, -math.sqrt(dr * dr + dc * dc)
    if dr <= dc:
        d = dr
        if rho > 0.0:
            ux, uy, uz = wx / rho, wy / rho, wz / rho
        else:  # e x (the world axis least aligned with e), normalised
            ux, uy, uz = _perp(ex, ey, ez)
    else:
        d = dc
        sg = 1.0 if s >= 0.0 else -1.0
        ux, uy, uz = sg * ex, sg * ey, sg * ez
    fx, fy, fz = _push_out(C, r, d, (ux, uy, uz), v)
    return fx, fy, fz, d


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _friction(C, r, p, v, g, update, store):
    """Coulomb friction force (3) of row r on the point p (velocity v) pressed with the normal
    force g (zero: not touching; 3-tuples): ``_bristle`` with the row's own state."""
    return _bristle(C, r, r, p, v, g, update, store)


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _bristle(C, r, m, p, v, g, update, store):
    """Coulomb friction force (3) of the object of row r of C on the point p (velocity v, both
    3-tuples) pressed with the normal force g (zero: not touching), by an anchored tangential
    spring (a bristle, Gonthier et al. 2004), with the contact's state in row m (r itself for the
    end-effector point; a pair row of whole-body contact): F_t = -Ke s - Kd v_t, with s the
    tangential part of p - anchor and v_t that of v, while |F_t| <= mu f_n (mu = mu_s sticking,
    mu_k slipping); beyond it mu_k f_n along F_t (sliding).

    The anchor and the mode (C_AX..C_MODE) are held while they are read (``update`` False: the
    RK4 stages after the first). With ``update`` they are first brought to this point, as once
    per step at its first stage (and written back with ``store``): set at p on first touch,
    cleared when the normal force is zero, kept while |F_t| <= mu f_n (stick; a slip that
    slows to |F_t| <= mu_k f_n sticks again), and on a slip dragged toward p until the spring
    alone pulls with mu_k f_n."""
    px, py, pz = p
    vx, vy, vz = v
    gx, gy, gz = g
    fn = math.sqrt(gx * gx + gy * gy + gz * gz)
    mode = C[m, C_MODE]
    if fn <= 0.0:
        if store:
            C[m, C_MODE] = FM_FREE
        return 0.0, 0.0, 0.0
    ux, uy, uz = gx / fn, gy / fn, gz / fn  # outward normal (the force on the point is along it)
    ke = C[r, C_KE]
    kd = C[r, C_KD]
    muk = C[r, C_MUK] * fn
    ax, ay, az = C[m, C_AX], C[m, C_AY], C[m, C_AZ]
    un = vx * ux + vy * uy + vz * uz
    tx, ty, tz = vx - un * ux, vy - un * uy, vz - un * uz  # tangential velocity
    if mode == FM_FREE:
        if not update:
            return 0.0, 0.0, 0.0
        ax, ay, az = px, py, pz  # first touch: the anchor where the point is
        mode = FM_STICK
        sx, sy, sz = 0.0, 0.0, 0.0
    else:
        wx, wy, wz = px - ax, py - ay, pz - az
        wn = wx * ux + wy * uy + wz * uz
        sx, sy, sz = wx - wn * ux, wy - wn * uy, wz - wn * uz  # tangential deflection
        if update:
            fx, fy, fz = -ke * sx - kd * tx, -ke * sy - kd * ty, -ke * sz - kd * tz
            lim = C[r, C_MUS] * fn if mode == FM_STICK else muk
            if fx * fx + fy * fy + fz * fz > lim * lim:
                mode = FM_SLIP
                sn = math.sqrt(sx * sx + sy * sy + sz * sz)
                if ke * sn > muk:  # drag the anchor: the spring alone pulls with mu_k f_n
                    k = muk / (ke * sn)
                    sx, sy, sz = k * sx, k * sy, k * sz
                    ax, ay, az = px - sx, py - sy, pz - sz
            else:
                mode = FM_STICK
    if store:
        C[m, C_AX] = ax
        C[m, C_AY] = ay
        C[m, C_AZ] = az
        C[m, C_MODE] = mode
    fx, fy, fz = -ke * sx - kd * tx, -ke * sy - kd * ty, -ke * sz - kd * tz
    lim = C[r, C_MUS] * fn if mode == FM_STICK else muk
    f2 = fx * fx + fy * fy + fz * fz
    if f2 > lim * lim:
        k = muk / math.sqrt(f2)
        return k * fx, k * fy, k * fz
    return fx, fy, fz


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _contacts(C, p, v, update, store):
    """Total contact force (3) on the point p (velocity v; 3-tuples) from every object of C (one row each, see
    ``C_TYPE``) and the deepest signed penetration (-inf without an object). Compliant; each
    object's normal force is along its surface normal and never pulls; an object with friction
    (C_MUS > 0) adds its tangential force (``_friction``: ``update``, ``store`` as there)."""
    fx = 0.0
    fy = 0.0
    fz = 0.0
    dmax = -math.inf
    for r in range(C.shape[0]):
        t = C[r, C_TYPE]
        if t == CT_PLANE:
            gx, gy, gz, d = _plane_contact(C, r, p, v)
        elif t == CT_SPHERE:
            gx, gy, gz, d = _sphere_contact(C, r, p, v)
        elif t == CT_CYLINDER:
            gx, gy, gz, d = _cylinder_contact(C, r, p, v)
        else:
            continue
        if C[r, C_MUS] > 0.0:
            hx, hy, hz = _friction(C, r, p, v, (gx, gy, gz), update, store)
            gx += hx
            gy += hy
            gz += hz
        fx += gx
        fy += gy
        fz += gz
        if d > dmax:
            dmax = d
    return fx, fy, fz, dmax


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _ee_point(P, W):
    """World position of the end-effector point (from W's world poses)."""
    ie = P.ee_body
    Re = _get3x3(W.Rw, ie)
    pee = P.p_ee
    return (
        W.pw[ie, 0] + Re[0] * pee[0] + Re[1] * pee[1] + Re[2] * pee[2],
        W.pw[ie, 1] + Re[3] * pee[0] + Re[4] * pee[1] + Re[5] * pee[2],
        W.pw[ie, 2] + Re[6] * pee[0] + Re[7] * pee[1] + Re[8] * pee[2],
    )


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _ee_velocity(P, W):
    """World-frame linear velocity of the end-effector point (needs W's vb and Rw)."""
    ie = P.ee_body
    return _point_velocity(W, ie, _get3x3(W.Rw, ie), P.p_ee)


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _apply_ee_force(P, W, fx, fy, fz):
    """fb[ee] -= wrench of a world-frame force applied at the end-effector point."""
    ie = P.ee_body
    _subtract_wrench(W, ie, _get3x3(W.Rw, ie), P.p_ee, (fx, fy, fz))


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _point_velocity(W, b, Rb, r):
    """World velocity of the point r (body frame) of body b (world rotation Rb): its twist there."""
    vb = W.vb
    lx = vb[b, 0] + vb[b, 4] * r[2] - vb[b, 5] * r[1]
    ly = vb[b, 1] + vb[b, 5] * r[0] - vb[b, 3] * r[2]
    lz = vb[b, 2] + vb[b, 3] * r[1] - vb[b, 4] * r[0]
    return (
        Rb[0] * lx + Rb[1] * ly + Rb[2] * lz,
        Rb[3] * lx + Rb[4] * ly + Rb[5] * lz,
        Rb[6] * lx + Rb[7] * ly + Rb[8] * lz,
    )


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _subtract_wrench(W, b, Rb, r, f):
    """fb[b] -= the wrench (body frame, about its origin) of the world force f at its point r."""
    fb = W.fb
    bx, by, bz = _mulT3(Rb, f[0], f[1], f[2])
    fb[b, 0] -= bx
    fb[b, 1] -= by
    fb[b, 2] -= bz
    fb[b, 3] -= r[1] * bz - r[2] * by
    fb[b, 4] -= r[2] * bx - r[0] * bz
    fb[b, 5] -= r[0] * by - r[1] * bx


# ============================================================================ whole-body contact
# Every link's collision shape (P.shapes, one row per shape, columns SH_*: its body, its kind, its
# pose in the body frame, its size) against every object of the contact array. A contact array
# with whole-body contact has, after its n object rows, n * ns pair rows (type CT_PAIR), row
# n + s n + o for shape s and object o: the pair's friction state in C_AX..C_MODE, as an object
# row's, with the body-frame point its bristle holds in C_NX..C_NZ, and its record, written by
# the plant at the first stage of every RK4 step: C_PEAK the
# largest contact force (N), C_T1 the time of the first contact (s), C_HIT 1 once touched.
SH_BODY, SH_KIND, SH_R, SH_P, SH_A, SH_H, SH_X, SH_Y, SH_Z, SH_N = 0, 1, 2, 11, 14, 15, 16, 17, 18, 19
# shape kinds of column SH_KIND: a sphere (radius SH_A), a capsule and a cylinder (radius SH_A,
# half length SH_H along the shape frame's z axis), a box (half extents SH_X, SH_Y, SH_Z)
SK_SPHERE, SK_CAPSULE, SK_CYLINDER, SK_BOX = 1, 2, 3, 4
CT_PAIR = 4
C_PEAK, C_T1, C_HIT = C_PX, C_PY, C_PZ
_BISECT = 60  # bisections of a segment: 2^-60 = 1e-18 of its length, below round-off
_TIE = 1e-9  # a face or an edge square to a plane's normal within this cosine: its middle (``_support``)


def _whole_body(P, W, C, update, gen):
    """``_body_contacts`` in a step with whole-body contact (a kernel model of a ``has_bodies``
    type, ``uvms.dynamics.params.with_bodies``); compiled for any other type, nothing, so that
    the collision shapes' code is not compiled into its step."""
    if has_bodies(P):
        _body_contacts(P, W, C, update, gen)


@overload(_whole_body)
def _whole_body_compiled(P, W, C, update, gen):
    if _bodies_type(P):
        return lambda P, W, C, update, gen: _body_contacts(P, W, C, update, gen)
    return lambda P, W, C, update, gen: None


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def pair_layout(C, ns):
    """(object rows n, whether C has the n * ns pair rows of whole-body contact)."""
    m = C.shape[0]
    if ns == 0 or m == 0 or C[m - 1, C_TYPE] != CT_PAIR:
        return m, False
    return m // (1 + ns), True


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _cyl_closest(c, e, rad, hl, p):
    """The point p against the solid cylinder of middle c, unit axis e, radius rad, half length hl
    (inf: infinite): (sd, m, q) with sd the signed distance (negative inside), m the unit outward
    normal at the nearest surface point q (3-tuples). Inside, the nearer of the curved side and a
    cap (a tie: the side); on the axis, the side's normal is ``_perp(e)``."""
    ax, ay, az = p[0] - c[0], p[1] - c[1], p[2] - c[2]
    s = ax * e[0] + ay * e[1] + az * e[2]
    wx, wy, wz = ax - s * e[0], ay - s * e[1], az - s * e[2]
    rho = math.sqrt(wx * wx + wy * wy + wz * wz)
    if rho > 0.0:
        rx, ry, rz = wx / rho, wy / rho, wz / rho
    else:
        rx, ry, rz = _perp(e[0], e[1], e[2])
    sg = 1.0 if s >= 0.0 else -1.0
    dr = rho - rad
    dc = abs(s) - hl
    mx, my, mz = rx, ry, rz
    if dr <= 0.0 and dc <= 0.0:
        side = dr >= dc
        sd = dr if side else dc
    elif dc <= 0.0:
        side = True
        sd = dr
    elif dr <= 0.0:
        side = False
        sd = dc
    else:  # beyond a cap and outside the side: the rim
        qx = c[0] + sg * hl * e[0] + rad * rx
        qy = c[1] + sg * hl * e[1] + rad * ry
        qz = c[2] + sg * hl * e[2] + rad * rz
        vx, vy, vz = p[0] - qx, p[1] - qy, p[2] - qz
        sd = math.sqrt(vx * vx + vy * vy + vz * vz)
        return sd, (vx / sd, vy / sd, vz / sd), (qx, qy, qz)
    if not side:
        mx, my, mz = sg * e[0], sg * e[1], sg * e[2]
    return sd, (mx, my, mz), (p[0] - sd * mx, p[1] - sd * my, p[2] - sd * mz)


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _shape_world(P, W, s):
    """World pose (R 9-tuple, centre 3-tuple) of collision shape s (``kinematics`` done)."""
    S = P.shapes
    b = int(S[s, SH_BODY])
    Rb = _get3x3(W.Rw, b)
    Rs = (
        S[s, SH_R],
        S[s, SH_R + 1],
        S[s, SH_R + 2],
        S[s, SH_R + 3],
        S[s, SH_R + 4],
        S[s, SH_R + 5],
        S[s, SH_R + 6],
        S[s, SH_R + 7],
        S[s, SH_R + 8],
    )
    px, py, pz = S[s, SH_P], S[s, SH_P + 1], S[s, SH_P + 2]
    c = (
        W.pw[b, 0] + Rb[0] * px + Rb[1] * py + Rb[2] * pz,
        W.pw[b, 1] + Rb[3] * px + Rb[4] * py + Rb[5] * pz,
        W.pw[b, 2] + Rb[6] * px + Rb[7] * py + Rb[8] * pz,
    )
    return _mul3(Rb, Rs), c


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _tie(x, h):
    """The support's coordinate h sign(x) along an axis at the cosine x with the normal; within
    _TIE of a tie (a face or an edge square to the normal), the middle: 0."""
    if x > _TIE:
        return h
    if x < -_TIE:
        return -h
    return 0.0


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _support(S, s, R, c, n):
    """The point of shape s (world pose R, c) farthest along the unit n. Where a face or an edge
    is square to n within _TIE (every point of it as deep), the middle of it: a box face on a
    plane, or a cylinder's cap, pushes through its centre, not a corner picked by round-off."""
    k = S[s, SH_KIND]
    if k == SK_BOX:
        sx = _tie(R[0] * n[0] + R[3] * n[1] + R[6] * n[2], S[s, SH_X])
        sy = _tie(R[1] * n[0] + R[4] * n[1] + R[7] * n[2], S[s, SH_Y])
        sz = _tie(R[2] * n[0] + R[5] * n[1] + R[8] * n[2], S[s, SH_Z])
        return (
            c[0] + R[0] * sx + R[1] * sy + R[2] * sz,
            c[1] + R[3] * sx + R[4] * sy + R[5] * sz,
            c[2] + R[6] * sx + R[7] * sy + R[8] * sz,
        )
    a = S[s, SH_A]
    if k == SK_SPHERE:
        return c[0] + a * n[0], c[1] + a * n[1], c[2] + a * n[2]
    ex, ey, ez = R[2], R[5], R[8]  # the shape frame's z axis
    en = ex * n[0] + ey * n[1] + ez * n[2]
    h = _tie(en, S[s, SH_H])
    ox, oy, oz = c[0] + h * ex, c[1] + h * ey, c[2] + h * ez
    if k == SK_CAPSULE:
        return ox + a * n[0], oy + a * n[1], oz + a * n[2]
    tx, ty, tz = n[0] - en * ex, n[1] - en * ey, n[2] - en * ez  # the rim: n across the axis
    tn = math.sqrt(tx * tx + ty * ty + tz * tz)
    if tn > _TIE:
        return ox + a * tx / tn, oy + a * ty / tn, oz + a * tz / tn
    return ox, oy, oz  # n along the axis: the cap's centre


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def support_point(S, s, R, c, n):
    """``_support``, for the modules that keep the shapes clear of a plane (uvms.control.clearance)."""
    return _support(S, s, R, c, n)


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _shape_closest(S, s, R, c, p):
    """The point p against shape s (world pose R, c): (sd, m, q) as ``_cyl_closest``."""
    k = S[s, SH_KIND]
    a = S[s, SH_A]
    if k == SK_CYLINDER:
        return _cyl_closest(c, (R[2], R[5], R[8]), a, S[s, SH_H], p)
    if k == SK_BOX:
        vx, vy, vz = p[0] - c[0], p[1] - c[1], p[2] - c[2]
        l0, l1, l2 = _mulT3(R, vx, vy, vz)
        h0, h1, h2 = S[s, SH_X], S[s, SH_Y], S[s, SH_Z]
        if abs(l0) <= h0 and abs(l1) <= h1 and abs(l2) <= h2:  # inside: out through the nearest face
            g0, g1, g2 = h0 - abs(l0), h1 - abs(l1), h2 - abs(l2)
            m0, m1, m2 = 0.0, 0.0, 0.0
            if g0 <= g1 and g0 <= g2:
                sd = -g0
                m0 = 1.0 if l0 >= 0.0 else -1.0
            elif g1 <= g2:
                sd = -g1
                m1 = 1.0 if l1 >= 0.0 else -1.0
            else:
                sd = -g2
                m2 = 1.0 if l2 >= 0.0 else -1.0
        else:
            q0, q1, q2 = min(max(l0, -h0), h0), min(max(l1, -h1), h1), min(max(l2, -h2), h2)
            d0, d1, d2 = l0 - q0, l1 - q1, l2 - q2
            sd = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            m0, m1, m2 = d0 / sd, d1 / sd, d2 / sd
        mx = R[0] * m0 + R[1] * m1 + R[2] * m2
        my = R[3] * m0 + R[4] * m1 + R[5] * m2
        mz = R[6] * m0 + R[7] * m1 + R[8] * m2
        return sd, (mx, my, mz), (p[0] - sd * mx, p[1] - sd * my, p[2] - sd * mz)
    ox, oy, oz = c
    if k == SK_CAPSULE:
        ex, ey, ez = R[2], R[5], R[8]
        t = (p[0] - ox) * ex + (p[1] - oy) * ey + (p[2] - oz) * ez
        h = S[s, SH_H]
        t = min(max(t, -h), h)
        ox, oy, oz = ox + t * ex, oy + t * ey, oz + t * ez
    vx, vy, vz = p[0] - ox, p[1] - oy, p[2] - oz
    rho = math.sqrt(vx * vx + vy * vy + vz * vz)
    if rho > 0.0:
        mx, my, mz = vx / rho, vy / rho, vz / rho
    else:
        mx, my, mz = 0.0, 0.0, -1.0
    return rho - a, (mx, my, mz), (ox + a * mx, oy + a * my, oz + a * mz)


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _obj_cyl(C, r, p):
    """``_cyl_closest`` of the point p against the cylinder object of row r of C."""
    return _cyl_closest(
        (C[r, C_PX], C[r, C_PY], C[r, C_PZ]), (C[r, C_NX], C[r, C_NY], C[r, C_NZ]), C[r, C_R], C[r, C_HL], p
    )


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _segment_cylinder(C, r, A, B):
    """The point q of the segment A-B deepest in (or nearest to) the cylinder object of row r:
    (sd, m, q), sd the signed distance of q, m the object's outward normal there. An infinite
    cylinder: closed form (the segment's point nearest the axis line). A finite one: the signed
    distance is convex along the segment: its slope (the outward normal m . the segment's
    direction) rises through zero at the minimum, found by bisection on its sign (a minimum's
    position from the function's values alone is good to sqrt(eps) only)."""
    Dx, Dy, Dz = B[0] - A[0], B[1] - A[1], B[2] - A[2]
    if math.isinf(C[r, C_HL]):
        ex, ey, ez = C[r, C_NX], C[r, C_NY], C[r, C_NZ]
        wx, wy, wz = A[0] - C[r, C_PX], A[1] - C[r, C_PY], A[2] - C[r, C_PZ]
        we = wx * ex + wy * ey + wz * ez
        de = Dx * ex + Dy * ey + Dz * ez
        wx, wy, wz = wx - we * ex, wy - we * ey, wz - we * ez
        Dx2, Dy2, Dz2 = Dx - de * ex, Dy - de * ey, Dz - de * ez
        dd = Dx2 * Dx2 + Dy2 * Dy2 + Dz2 * Dz2
        lam = 0.5
        if dd > 0.0:
            lam = min(max(-(wx * Dx2 + wy * Dy2 + wz * Dz2) / dd, 0.0), 1.0)
    else:  # the signed distance's slope along the segment, m . D, rises: bisect on its sign
        lam = 0.0
        ma = _obj_cyl(C, r, A)[1]
        if ma[0] * Dx + ma[1] * Dy + ma[2] * Dz < 0.0:
            lam = 1.0
            mb = _obj_cyl(C, r, B)[1]
            if mb[0] * Dx + mb[1] * Dy + mb[2] * Dz > 0.0:
                lo, hi = 0.0, 1.0
                for _ in range(_BISECT):
                    mid = 0.5 * (lo + hi)
                    mm = _obj_cyl(C, r, (A[0] + mid * Dx, A[1] + mid * Dy, A[2] + mid * Dz))[1]
                    if mm[0] * Dx + mm[1] * Dy + mm[2] * Dz < 0.0:
                        lo = mid
                    else:
                        hi = mid
                lam = 0.5 * (lo + hi)
    q = (A[0] + lam * Dx, A[1] + lam * Dy, A[2] + lam * Dz)
    sd, m, _ = _obj_cyl(C, r, q)
    return sd, m, q


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _shape_vs_cylinder(C, r, S, s, R, c):
    """(d, u, w) of shape s (world pose R, c) against the cylinder object of row r: a sphere and
    a capsule by their core (centre, axis segment) exactly; a cylinder as its capsule (its flat
    ends rounded); a box by the deepest of its 12 edges."""
    k = S[s, SH_KIND]
    a = S[s, SH_A]
    if k == SK_BOX:
        best = math.inf
        bm = (0.0, 0.0, 0.0)
        bq = c
        for i in range(3):
            j = (i + 1) % 3
            l = (i + 2) % 3
            hi, hj, hl = S[s, SH_X + i], S[s, SH_X + j], S[s, SH_X + l]
            for sj in (-1.0, 1.0):
                for sl in (-1.0, 1.0):
                    ox = c[0] + sj * hj * R[j] + sl * hl * R[l]
                    oy = c[1] + sj * hj * R[3 + j] + sl * hl * R[3 + l]
                    oz = c[2] + sj * hj * R[6 + j] + sl * hl * R[6 + l]
                    A = (ox - hi * R[i], oy - hi * R[3 + i], oz - hi * R[6 + i])
                    B = (ox + hi * R[i], oy + hi * R[3 + i], oz + hi * R[6 + i])
                    sd, m, q = _segment_cylinder(C, r, A, B)
                    if sd < best:
                        best, bm, bq = sd, m, q
        return -best, bm, bq
    if k == SK_SPHERE:
        sd, m, _ = _obj_cyl(C, r, c)
        q = c
    else:
        h = S[s, SH_H]
        ex, ey, ez = R[2], R[5], R[8]
        sd, m, q = _segment_cylinder(
            C, r, (c[0] - h * ex, c[1] - h * ey, c[2] - h * ez), (c[0] + h * ex, c[1] + h * ey, c[2] + h * ez)
        )
    return a - sd, m, (q[0] - a * m[0], q[1] - a * m[1], q[2] - a * m[2])


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def shape_object(C, r, S, s, R, c):
    """Shape s of ``S`` (world pose R 9-tuple, centre c) against the object of row r of C:
    (d, u, w) with d the penetration (negative: minus the distance), u the object's outward
    unit normal (the direction of its push on the shape) and w the shape's witness point (the
    deepest point inside the object, the nearest outside). The object's witness is w + d u.

    A plane: the shape's support point along the plane's normal (exact for every shape). A
    sphere: the shape's point nearest the centre (exact). A cylinder: ``_shape_vs_cylinder``."""
    t = C[r, C_TYPE]
    if t == CT_PLANE:
        n = (C[r, C_NX], C[r, C_NY], C[r, C_NZ])
        w = _support(S, s, R, c, n)
        d = (w[0] - C[r, C_PX]) * n[0] + (w[1] - C[r, C_PY]) * n[1] + (w[2] - C[r, C_PZ]) * n[2]
        return d, (-n[0], -n[1], -n[2]), w
    if t == CT_SPHERE:
        sd, m, q = _shape_closest(S, s, R, c, (C[r, C_PX], C[r, C_PY], C[r, C_PZ]))
        return C[r, C_R] - sd, (-m[0], -m[1], -m[2]), q
    return _shape_vs_cylinder(C, r, S, s, R, c)


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _body_contacts(P, W, C, update, gen):
    """Whole-body contact: every collision shape against every object of C (``pair_layout``),
    with the end-effector point's law, the compliant normal force (``_push_out``) and the
    friction of its pair row (``_bristle``), each applied at the shape's witness point. Without
    mimics the wrench goes into its body's bias force (``W.fb``, the ABA's pass 1 done); with them
    J^T f adds into ``gen`` (nv). ``update``: the pair's friction state and record are brought
    to this state and stored (the first stage of a step, at time ``W.scr[F_ROW, F_T]``)."""
    S = P.shapes
    ns = S.shape[0]
    nobj, pairs = pair_layout(C, ns)
    if not pairs:
        return
    Rw, pw = W.Rw, W.pw
    for s in range(ns):
        R, c = _shape_world(P, W, s)
        b = int(S[s, SH_BODY])
        for o in range(nobj):
            if C[o, C_TYPE] == CT_NONE:
                continue
            d, u, w = shape_object(C, o, S, s, R, c)
            row = nobj + s * nobj + o
            if d <= 0.0 and C[row, C_MODE] == FM_FREE:
                continue
            Rb = _get3x3(Rw, b)
            r = _mulT3(Rb, w[0] - pw[b, 0], w[1] - pw[b, 1], w[2] - pw[b, 2])  # the witness in the body
            vw = _point_velocity(W, b, Rb, r)
            gx, gy, gz = 0.0, 0.0, 0.0
            if d > 0.0:
                gx, gy, gz = _push_out(C, o, d, u, vw)
            hx, hy, hz = 0.0, 0.0, 0.0
            if C[o, C_MUS] > 0.0:
                # the bristle holds a material point of the body (C_NX..C_NZ, body frame), set where the
                # witness is at first touch: a witness that moves over the shape (a face tilting onto
                # its edge) does not stretch the spring
                free = C[row, C_MODE] == FM_FREE
                rm = r if free else (C[row, C_NX], C[row, C_NY], C[row, C_NZ])
                pm = (
                    pw[b, 0] + Rb[0] * rm[0] + Rb[1] * rm[1] + Rb[2] * rm[2],
                    pw[b, 1] + Rb[3] * rm[0] + Rb[4] * rm[1] + Rb[5] * rm[2],
                    pw[b, 2] + Rb[6] * rm[0] + Rb[7] * rm[1] + Rb[8] * rm[2],
                )
                hx, hy, hz = _bristle(C, o, row, pm, _point_velocity(W, b, Rb, rm), (gx, gy, gz), update, update)
                if update and free and C[row, C_MODE] != FM_FREE:
                    C[row, C_NX] = rm[0]
                    C[row, C_NY] = rm[1]
                    C[row, C_NZ] = rm[2]
                if hx != 0.0 or hy != 0.0 or hz != 0.0:
                    _apply_body_force(P, W, b, Rb, rm, (hx, hy, hz), gen)
            if update:
                fm = math.sqrt((gx + hx) ** 2 + (gy + hy) ** 2 + (gz + hz) ** 2)
                if fm > 0.0 and C[row, C_HIT] == 0.0:
                    C[row, C_HIT] = 1.0
                    C[row, C_T1] = W.scr[F_ROW, F_T]
                if fm > C[row, C_PEAK]:
                    C[row, C_PEAK] = fm
            if gx != 0.0 or gy != 0.0 or gz != 0.0:
                _apply_body_force(P, W, b, Rb, r, (gx, gy, gz), gen)


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _apply_body_force(P, W, b, Rb, r, f, gen):
    """A world force f at the point r (body frame) of body b: without mimics, its wrench out of
    b's bias force (``W.fb``, as ``_apply_ee_force``); with them J^T f into ``gen``."""
    if has_mimic(P):
        point_jacobian(P, W, b, r[0], r[1], r[2], W.J)
        for k in range(gen.shape[0]):
            gen[k] += W.J[0, k] * f[0] + W.J[1, k] * f[1] + W.J[2, k] * f[2]
        return
    _subtract_wrench(W, b, Rb, r, f)


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def shape_depths(P, W, C, out):
    """The penetration (``shape_object``'s d; negative: minus the distance) of every collision
    shape s in every object o of C into ``out[s, o]`` (-inf for an empty row), at W's world
    poses (``kinematics``)."""
    S = P.shapes
    for s in range(S.shape[0]):
        R, c = _shape_world(P, W, s)
        for o in range(out.shape[1]):
            if C[o, C_TYPE] == CT_NONE or C[o, C_TYPE] == CT_PAIR:
                out[s, o] = -math.inf
            else:
                out[s, o] = shape_object(C, o, S, s, R, c)[0]


# ============================================================================ public kernels
@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def kinematics(P, W, q):
    """Poses of every body: local transform (R_l, p_l) in its parent and world pose (R_w, p_w)."""
    Rl, pl, Rw, pw = W.Rl, W.pl, W.Rw, W.pw
    nb = P.parent.shape[0]
    R0 = _quat_R(q[3], q[4], q[5], q[6])
    _set3x3(Rl, 0, R0)
    _set3x3(Rw, 0, R0)
    for k in range(3):
        pw[0, k] = q[k]
        pl[0, k] = q[k]
    for i in range(1, nb):
        pi = P.parent[i]
        R, p = _local(P, i, _joint_q(P, q, i))
        _set3x3(Rl, i, R)
        x, y, z = p
        pl[i, 0] = x
        pl[i, 1] = y
        pl[i, 2] = z
        Rpw = _get3x3(Rw, pi)
        _set3x3(Rw, i, _mul3(Rpw, R))
        pw[i, 0] = pw[pi, 0] + Rpw[0] * x + Rpw[1] * y + Rpw[2] * z
        pw[i, 1] = pw[pi, 1] + Rpw[3] * x + Rpw[4] * y + Rpw[5] * z
        pw[i, 2] = pw[pi, 2] + Rpw[6] * x + Rpw[7] * y + Rpw[8] * z


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def rnea(P, W, q, v, a, fext_ee, tau):
    """Inverse dynamics tau = M(q) a + b(q, v) - J_ee^T fext_ee, all enabled terms included.

    ``fext_ee`` is a force applied on the end-effector's body at the end-effector point,
    expressed in the world frame (the first three entries are used). Call ``kinematics`` first.
    """
    Rl, pl, Rw, vb, ab, fb = W.Rl, W.pl, W.Rw, W.vb, W.ab, W.fb
    nb = P.parent.shape[0]
    nj = P.joint_friction.shape[0]
    sc = P.scalars
    cx, cy, cz = sc[S_CX], sc[S_CY], sc[S_CZ]
    fl = _flags(sc)
    sea = has_sea(P)  # (its code compiles only for a sea model's type: _sea_bias)
    for i in range(nb):
        if i == 0:
            V = (v[0], v[1], v[2], v[3], v[4], v[5])
            Ac = (a[0], a[1], a[2], a[3], a[4], a[5])
        else:
            pi = P.parent[i]
            R = _get3x3(Rl, i)
            p = (pl[i, 0], pl[i, 1], pl[i, 2])
            S = _motion_subspace(P, i)
            qd = _joint_v(P, v, i)
            Sqd = (S[0] * qd, S[1] * qd, S[2] * qd, S[3] * qd, S[4] * qd, S[5] * qd)
            V = _add6(_motion_to_child(R, p, _get6(vb, pi)), Sqd)
            # a = X a_p + S qdd + v x (S qd)
            Ac = _add6(_axpy6(_joint_v(P, a, i), S, _motion_to_child(R, p, _get6(ab, pi))), _cross_motion(V, Sqd))
        _set6(vb, i, V)
        _set6(ab, i, Ac)
        Rwi = _get3x3(Rw, i)
        z = (Rwi[6], Rwi[7], Rwi[8])  # world z in the body frame: third row of R_WB
        if sea:
            fi = _sea_bias(P, W, i, V, z, fl)
        else:
            cb = _mulT3(Rwi, cx, cy, cz)
            fi = _body_bias(P, i, V, cb, z, fl)
        _set6(fb, i, _add6(_sym_mv(P.IM6, i, Ac), fi))
    if fext_ee[0] != 0.0 or fext_ee[1] != 0.0 or fext_ee[2] != 0.0:
        _apply_ee_force(P, W, fext_ee[0], fext_ee[1], fext_ee[2])
    # backward pass; a mimic follower's joint force adds into its leader's (tau_r = G^T tau)
    if has_mimic(P):
        for k in range(6, tau.shape[0]):
            tau[k] = 0.0
    for i in range(nb - 1, 0, -1):
        t = _dot6(_motion_subspace(P, i), _get6(fb, i))
        if has_mimic(P):
            tau[P.coord[i]] += P.coord_scale[i] * t
        else:
            tau[5 + i] = t
        p = (pl[i, 0], pl[i, 1], pl[i, 2])
        _add_to6(fb, P.parent[i], _force_to_parent(_get3x3(Rl, i), p, _get6(fb, i)))
    for k in range(6):
        tau[k] = fb[0, k]
    if sc[S_JFRIC] > 0.5:
        for j in range(nj):
            tau[6 + j] += P.joint_friction[j] * v[6 + j]


def _mimic_crba_columns(P, W):
    """``_crba_mimic_columns`` for a model with mimic joints; nothing compiled for one without
    (as ``_mimic_forward``)."""
    _crba_mimic_columns(P, W)


@overload(_mimic_crba_columns)
def _mimic_crba_columns_compiled(P, W):
    if _mimic_type(P):
        return lambda P, W: _crba_mimic_columns(P, W)
    return lambda P, W: None


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def crba(P, W):
    """Joint-space inertia M (rigid + added mass when on) into W's M. Call ``kinematics`` first."""
    Rl, pl, Ic, M = W.Rl, W.pl, W.Ic, W.M
    parent = P.parent
    nb = parent.shape[0]
    # composite inertias (upper triangles): Ic_parent += X^T Ic_i X
    for i in range(nb):
        _copy_inertia(P.IM6, Ic, i)
    for i in range(nb - 1, 0, -1):
        A, B, D = _get_inertia(Ic, i)
        p = (pl[i, 0], pl[i, 1], pl[i, 2])
        A2, B2, D2 = _inertia_to_parent(_get3x3(Rl, i), p, A, B, D)
        _add_inertia(Ic, parent[i], A2, B2, D2)
    for r in range(6):
        for c in range(r, 6):
            M[r, c] = Ic[0, r, c]
            M[c, r] = Ic[0, r, c]
    if has_mimic(P):
        _mimic_crba_columns(P, W)
        return
    # columns: F = Ic_i S_i, carried to the root through the ancestors
    for i in range(nb - 1, 0, -1):
        S = _motion_subspace(P, i)
        A, B, D = _get_inertia(Ic, i)
        F = _sym_blocks_mv(A, B, D, S)
        ci = 5 + i
        M[ci, ci] = _dot6(S, F)
        # zero the entries of the bodies that are not ancestors (branches)
        for k in range(6, ci):
            M[k, ci] = 0.0
            M[ci, k] = 0.0
        j = i
        while parent[j] > 0:
            F = _force_to_parent(_get3x3(Rl, j), (pl[j, 0], pl[j, 1], pl[j, 2]), F)
            j = parent[j]
            s = _dot6(_motion_subspace(P, j), F)
            M[5 + j, ci] = s
            M[ci, 5 + j] = s
        # to the vehicle (S = identity)
        F = _force_to_parent(_get3x3(Rl, j), (pl[j, 0], pl[j, 1], pl[j, 2]), F)
        for r in range(6):
            M[r, ci] = F[r]
            M[ci, r] = F[r]


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _crba_mimic_columns(P, W):
    """The joint columns of M_r = G^T M G for a model with mimic joints (``crba``, composite
    inertias done): body i's column of the full M, scaled by its multiplier, adds into its
    coordinate's column, and each entry into its mirror (a follower below its leader meets its
    own coordinate twice, as G^T M G does)."""
    Rl, pl, Ic, M = W.Rl, W.pl, W.Ic, W.M
    parent = P.parent
    nv = M.shape[0]
    for r in range(nv):
        for c in range(6, nv):
            M[r, c] = 0.0
            M[c, r] = 0.0
    for i in range(parent.shape[0] - 1, 0, -1):
        S = _motion_subspace(P, i)
        A, B, D = _get_inertia(Ic, i)
        mi = P.coord_scale[i]
        F = _sym_blocks_mv(A, B, D, (mi * S[0], mi * S[1], mi * S[2], mi * S[3], mi * S[4], mi * S[5]))
        ci = P.coord[i]
        M[ci, ci] += mi * _dot6(S, F)
        j = i
        while parent[j] > 0:
            F = _force_to_parent(_get3x3(Rl, j), (pl[j, 0], pl[j, 1], pl[j, 2]), F)
            j = parent[j]
            s = P.coord_scale[j] * _dot6(_motion_subspace(P, j), F)
            cj = P.coord[j]
            M[cj, ci] += s
            M[ci, cj] += s
        F = _force_to_parent(_get3x3(Rl, j), (pl[j, 0], pl[j, 1], pl[j, 2]), F)
        for r in range(6):
            M[r, ci] += F[r]
            M[ci, r] += F[r]


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def cholesky_solve(M, L, rhs, out):
    """Solve M x = rhs for symmetric positive-definite M; L is scratch. Returns False if not PD."""
    return _cholesky_n(M, L, rhs, out, M.shape[0])


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _cholesky_n(M, L, rhs, out, n):
    """``cholesky_solve`` on the leading n x n block of M (and the first n entries of rhs, out)."""
    for j in range(n):
        s = M[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if s <= 0.0:
            return False
        d = math.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            s = M[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / d
    for i in range(n):
        s = rhs[i]
        for k in range(i):
            s -= L[i, k] * out[k]
        out[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = out[i]
        for k in range(i + 1, n):
            s -= L[k, i] * out[k]
        out[i] = s / L[i, i]
    return True


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def ee_state(P, W, v, p_out, v_out):
    """World position of the end-effector point and its world-frame linear velocity.

    Needs W's world poses (``kinematics``) and body velocities (``velocities`` or ``rnea``).
    """
    p = _ee_point(P, W)
    u = _ee_velocity(P, W)
    for r in range(3):
        p_out[r] = p[r]
        v_out[r] = u[r]


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def velocities(P, W, v):
    """Body velocities only (the first half of the RNEA forward pass)."""
    vb, Rl, pl = W.vb, W.Rl, W.pl
    for k in range(6):
        vb[0, k] = v[k]
    for i in range(1, P.parent.shape[0]):
        p = (pl[i, 0], pl[i, 1], pl[i, 2])
        m = _motion_to_child(_get3x3(Rl, i), p, _get6(vb, P.parent[i]))
        _set6(vb, i, _axpy6(_joint_v(P, v, i), _motion_subspace(P, i), m))


def reset_friction(C) -> None:
    """Clear the friction state (anchor, mode) of every row of a contact array (NumPy, any
    leading shape), and the record of its pair rows (whole-body contact): no object touched yet."""
    C[..., C_AX : C_MODE + 1] = 0.0
    pair = C[..., C_TYPE] == CT_PAIR
    if pair.any():
        C[pair, C_PEAK : C_HIT + 1] = 0.0
        C[pair, C_NX : C_NZ + 1] = 0.0


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def contact_force(C, p_ee, v_ee, f_out):
    """Compliant contact (paper Eq. 3, for every object of ``C``): the total force on the
    end-effector point (world frame) into ``f_out``.

    ``C`` is the contact array (n_objects, C_N), one row per object: a plane, a cylinder or a
    sphere (``C_TYPE``). Each object pushes with (Ke d + Kd d_dot) along its outward surface
    normal for a penetration d > 0, never pulling (no adhesion), plus its friction
    (``_friction``) from the state in C brought to this point (C itself is not changed).
    Returns the deepest signed penetration d (m; negative: clear of every object; -inf without
    an object).
    """
    on = p_ee.shape[0] > 0  # True, but not a literal (see _aba's note on call sites)
    # the friction state brought to this point but not stored: the force the next RK4 step
    # starts with (rk4_steps stores it at that step's first stage)
    fx, fy, fz, d = _contacts(C, (p_ee[0], p_ee[1], p_ee[2]), (v_ee[0], v_ee[1], v_ee[2]), on, not on)
    f_out[0] = fx
    f_out[1] = fy
    f_out[2] = fz
    return d


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def actuator_torque(P, v, tau_cmd, tau_out):
    """Generalised force the actuators deliver for the command ``tau_cmd``.

    Vehicle: as commanded (limits are the controller's job and are checked on the command).
    Arm joints: a drive at its speed limit cannot push further: above the limit, a command
    that would speed the joint up is replaced by a braking torque -b (qd - qd_max sign qd).
    Joint end stops add a stiff spring-damper beyond the position limits (needs q: see
    ``joint_stop_torque``).
    """
    nj = P.velocity_limit.shape[0]
    vlim = P.velocity_limit
    for k in range(6):
        tau_out[k] = tau_cmd[k]
    for j in range(nj):
        qd = v[6 + j]
        t = tau_cmd[6 + j]
        if abs(qd) > vlim[j] and t * qd > 0.0:
            sgn = 1.0 if qd > 0 else -1.0
            t = -P.governor_gain[j] * (qd - vlim[j] * sgn)
        tau_out[6 + j] = t


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def joint_stop_torque(P, q, v, tau):
    """tau += end-stop spring-damper torques (forces) for joints beyond their position limits."""
    nj = P.lower.shape[0]
    K = P.scalars[S_STOPK]
    D = P.scalars[S_STOPD]
    lower, upper = P.lower, P.upper
    for j in range(nj):
        x = q[7 + j]
        if x > upper[j]:
            t = -K * (x - upper[j]) - D * v[6 + j]
            tau[6 + j] += t if t < 0.0 else 0.0
        elif x < lower[j]:
            t = -K * (x - lower[j]) - D * v[6 + j]
            tau[6 + j] += t if t > 0.0 else 0.0


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _ee_contact(P, W, C, f_contact, update):
    """Contact force (world frame) of the objects of C on the end-effector point, into
    ``f_contact`` and returned; needs W's world poses and body velocities. ``update``: the
    friction state is brought to this point and stored first (``_friction``)."""
    gx, gy, gz, d = _contacts(C, _ee_point(P, W), _ee_velocity(P, W), update, update)
    f_contact[0] = gx
    f_contact[1] = gy
    f_contact[2] = gz
    return gx, gy, gz


class ContactIO(NamedTuple):
    """The end-effector's load in ``_aba`` (and ``_fd_mimic``): a given force plus, with
    ``contact``, the contact force of the objects of ``C``."""

    fx: float  # given force at the end-effector point, world frame, N
    fy: float
    fz: float
    C: np.ndarray  # contact array (n, C_N), ``_contacts``; unread without ``contact``
    contact: bool  # run-time booleans, never constants (``_aba``'s note on call sites)
    update: bool  # the friction state brought to this state and stored first (``_friction``)
    f_contact: np.ndarray  # (3,) out: the contact force on the end-effector point


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _fd_mimic(P, W, state, tau, io, prescribed, qdd_p, dv):
    """``_aba``'s forward dynamics for a model with mimic joints (the same arguments and
    results): M_r dv = tau - b_r + J_r^T f with M_r = G^T M G (``crba``), b_r = G^T b
    (``rnea``), solved by Cholesky; ``prescribed``: the joints' accelerations are given and
    only the vehicle's 6 x 6 block is solved. Leaves W's kinematics (all of it) valid."""
    q, v = state
    fx, fy, fz, C, contact, update, f_contact = io
    nv = v.shape[0]
    a, b, rhs, fe = W.fd[0], W.fd[1], W.fd[2], W.fe
    kinematics(P, W, q)
    if contact:
        velocities(P, W, v)
        gx, gy, gz = _ee_contact(P, W, C, f_contact, update)
        fx += gx
        fy += gy
        fz += gz
    fe[0] = fx
    fe[1] = fy
    fe[2] = fz
    n = 6 if prescribed else nv
    for k in range(nv):
        a[k] = qdd_p[k - 6] if (prescribed and k >= 6) else 0.0
    rnea(P, W, q, v, a, fe, b)  # b + M a - J^T f
    crba(P, W)
    for k in range(n):
        rhs[k] = tau[k] - b[k]
    if contact:  # every link's collision shapes: J^T f into the right-hand side
        _whole_body(P, W, C, update, rhs)
    if not _cholesky_n(W.M, W.L, rhs, dv, n):
        return False
    for k in range(n, nv):
        dv[k] = qdd_p[k - 6]
    return True


def _mimic_forward(P, W, state, tau, io, prescribed, qdd_p, dv):
    """``_fd_mimic`` for a model with mimic joints; compiled for one without, nothing (``_aba``
    never calls it then), so that its code is not compiled into theirs."""
    return _fd_mimic(P, W, state, tau, io, prescribed, qdd_p, dv)


@overload(_mimic_forward)
def _mimic_forward_compiled(P, W, state, tau, io, prescribed, qdd_p, dv):
    if _mimic_type(P):
        return lambda P, W, state, tau, io, prescribed, qdd_p, dv: _fd_mimic(
            P, W, state, tau, io, prescribed, qdd_p, dv
        )
    return lambda P, W, state, tau, io, prescribed, qdd_p, dv: False


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def _aba(P, W, state, tau, io, prescribed, qdd_p, dv):
    """Forward dynamics by the articulated-body algorithm (Featherstone 2008, Table 7.1).

    dv = M^{-1} (tau - b(q, v) + J^T f) at ``state = (q, v)``, with f = (fx, fy, fz) + the
    contact force of the objects of ``C`` (``_contacts``) when ``contact`` (``io``,
    :class:`ContactIO`; world frame, at the end-effector point; the contact force goes to
    ``f_contact``). The same M and b as ``crba`` and ``rnea``: the ABA eliminates the joints
    from the tip to the vehicle, which is a block LDL^T factorisation of M, so M is positive
    definite exactly when every joint pivot D_i and the vehicle's articulated inertia are.
    Returns False when one is not.

    ``prescribed``: the joints follow the accelerations ``qdd_p`` (nj) instead of ``tau``
    (hybrid dynamics, Featherstone 2008 Sec. 9.2): a prescribed joint passes its whole
    articulated inertia to its parent, and only the vehicle's acceleration is solved for;
    ``tau``'s vehicle part is still applied. Fills W's Rl, pl (local poses, Rl[0] = R_WB)
    and vb (body velocities); the world poses Rw, pw only when an end-effector force or
    contact needs them.

    Call sites pass ``contact`` and ``prescribed`` as run-time booleans, never as the constants
    True / False: numba types a constant as a literal, and each literal pattern would compile
    this function once more (~6 s each).

    A model with mimic joints (``P.mimic``) has coupled joints the ABA cannot eliminate one by
    one: it goes to ``_fd_mimic`` (CRBA, RNEA and a Cholesky factorisation of M_r).
    """
    if has_mimic(P):
        return _mimic_forward(P, W, state, tau, io, prescribed, qdd_p, dv)
    q, v = state
    fx, fy, fz, C, contact, update, f_contact = io
    Rl, pl, Rw, pw, vb, ab, fb, Ic, L, zc, Ub, Du = (
        W.Rl,
        W.pl,
        W.Rw,
        W.pw,
        W.vb,
        W.ab,
        W.fb,
        W.Ic,
        W.L,
        W.zc,
        W.Ub,
        W.Du,
    )
    parent = P.parent
    nb = parent.shape[0]
    sc = P.scalars
    cx, cy, cz = sc[S_CX], sc[S_CY], sc[S_CZ]
    fl = _flags(sc)
    sea = has_sea(P)  # the water moves unevenly: its flow at every body's origin (_sea_flow)
    world = contact or fx != 0.0 or fy != 0.0 or fz != 0.0 or sea
    # ---- pass 1, root to tip: poses, velocities v_i, velocity-product accelerations
    # c_i = v_i x S_i qd_i (in ab), bias forces p_i (in fb), articulated inertias = I + M_A (in Ic).
    # zc[i] = world z axis (gravity, down) and current velocity in the body frame.
    for i in range(nb):
        if i == 0:
            R = _quat_R(q[3], q[4], q[5], q[6])
            z = (R[6], R[7], R[8])
            cb = _mulT3(R, cx, cy, cz)
            V = (v[0], v[1], v[2], v[3], v[4], v[5])
            c = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
            if world:
                _set3x3(Rw, 0, R)
                pw[0, 0] = q[0]
                pw[0, 1] = q[1]
                pw[0, 2] = q[2]
        else:
            pi = parent[i]
            R, p = _local(P, i, q[6 + i])
            z = _mulT3(R, zc[pi, 0], zc[pi, 1], zc[pi, 2])
            cb = _mulT3(R, zc[pi, 3], zc[pi, 4], zc[pi, 5])
            S = _motion_subspace(P, i)
            qd = v[5 + i]
            Sqd = (S[0] * qd, S[1] * qd, S[2] * qd, S[3] * qd, S[4] * qd, S[5] * qd)
            V = _add6(_motion_to_child(R, p, _get6(vb, pi)), Sqd)
            c = _cross_motion(V, Sqd)
            if prescribed:
                c = _axpy6(qdd_p[i - 1], S, c)
            pl[i, 0] = p[0]
            pl[i, 1] = p[1]
            pl[i, 2] = p[2]
            if world:
                Rpw = _get3x3(Rw, pi)
                _set3x3(Rw, i, _mul3(Rpw, R))
                pw[i, 0] = pw[pi, 0] + Rpw[0] * p[0] + Rpw[1] * p[1] + Rpw[2] * p[2]
                pw[i, 1] = pw[pi, 1] + Rpw[3] * p[0] + Rpw[4] * p[1] + Rpw[5] * p[2]
                pw[i, 2] = pw[pi, 2] + Rpw[6] * p[0] + Rpw[7] * p[1] + Rpw[8] * p[2]
        _set3x3(Rl, i, R)
        zc[i, 0] = z[0]
        zc[i, 1] = z[1]
        zc[i, 2] = z[2]
        zc[i, 3] = cb[0]
        zc[i, 4] = cb[1]
        zc[i, 5] = cb[2]
        _set6(vb, i, V)
        _set6(ab, i, c)
        if sea:
            _set6(fb, i, _sea_bias(P, W, i, V, z, fl))
        else:
            _set6(fb, i, _body_bias(P, i, V, cb, z, fl))
        _copy_inertia(P.IM6, Ic, i)
    # ---- end-effector force: contact (needs the end-effector state) plus the given force
    if world:
        if contact:
            gx, gy, gz = _ee_contact(P, W, C, f_contact, update)
            fx += gx
            fy += gy
            fz += gz
        if fx != 0.0 or fy != 0.0 or fz != 0.0:
            _apply_ee_force(P, W, fx, fy, fz)
        if contact:  # every link's collision shapes (a contact array with pair rows)
            _whole_body(P, W, C, update, dv)
    # ---- pass 2, tip to root: articulated inertias IA_i (Ic) and bias forces pA_i (fb)
    jf = sc[S_JFRIC] > 0.5
    for i in range(nb - 1, 0, -1):
        pi = parent[i]
        A, B, D = _get_inertia(Ic, i)
        if prescribed:
            # known acceleration: pa = pA + IA c (c includes S qdd), Ia = IA
            g = _sym_blocks_mv(A, B, D, _get6(ab, i))
            pa = _add6(_get6(fb, i), g)
        else:
            S = _motion_subspace(P, i)
            # U = IA S, pivot D_i = S^T U, u_i = tau_i - S^T pA_i
            u0, u1, u2, u3, u4, u5 = _sym_blocks_mv(A, B, D, S)
            dj = S[0] * u0 + S[1] * u1 + S[2] * u2 + S[3] * u3 + S[4] * u4 + S[5] * u5
            if dj <= 0.0:
                return False
            dinv = 1.0 / dj
            uj = tau[5 + i] - _dot6(S, _get6(fb, i))
            if jf:
                uj -= P.joint_friction[i - 1] * v[5 + i]
            Ub[i, 0] = u0
            Ub[i, 1] = u1
            Ub[i, 2] = u2
            Ub[i, 3] = u3
            Ub[i, 4] = u4
            Ub[i, 5] = u5
            Du[i, 0] = dinv
            Du[i, 1] = uj
            # Ia = IA - U U^T / D_i
            k0, k1, k2, k3, k4, k5 = u0 * dinv, u1 * dinv, u2 * dinv, u3 * dinv, u4 * dinv, u5 * dinv
            A = (A[0] - k0 * u0, A[1] - k0 * u1, A[2] - k0 * u2, A[3] - k1 * u1, A[4] - k1 * u2, A[5] - k2 * u2)
            B = (
                B[0] - k0 * u3,
                B[1] - k0 * u4,
                B[2] - k0 * u5,
                B[3] - k1 * u3,
                B[4] - k1 * u4,
                B[5] - k1 * u5,
                B[6] - k2 * u3,
                B[7] - k2 * u4,
                B[8] - k2 * u5,
            )
            D = (D[0] - k3 * u3, D[1] - k3 * u4, D[2] - k3 * u5, D[3] - k4 * u4, D[4] - k4 * u5, D[5] - k5 * u5)
            # pa = pA + Ia c + U u / D_i
            g = _sym_blocks_mv(A, B, D, _get6(ab, i))
            ud = uj * dinv
            pa = (
                fb[i, 0] + g[0] + u0 * ud,
                fb[i, 1] + g[1] + u1 * ud,
                fb[i, 2] + g[2] + u2 * ud,
                fb[i, 3] + g[3] + u3 * ud,
                fb[i, 4] + g[4] + u4 * ud,
                fb[i, 5] + g[5] + u5 * ud,
            )
        # into the parent: IA_p += X^T Ia X, pA_p += X^T pa
        R = _get3x3(Rl, i)
        p = (pl[i, 0], pl[i, 1], pl[i, 2])
        A2, B2, D2 = _inertia_to_parent(R, p, A, B, D)
        _add_inertia(Ic, pi, A2, B2, D2)
        _add_to6(fb, pi, _force_to_parent(R, p, pa))
    # ---- vehicle: IA_0 a_0 = tau_0 - pA_0 (6x6 Cholesky, L lower, on Ic[0]'s upper triangle)
    for j in range(6):
        s = Ic[0, j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if s <= 0.0:
            return False
        d = math.sqrt(s)
        L[j, j] = d
        for r in range(j + 1, 6):
            s = Ic[0, j, r]
            for k in range(j):
                s -= L[r, k] * L[j, k]
            L[r, j] = s / d
    for r in range(6):
        s = tau[r] - fb[0, r]
        for k in range(r):
            s -= L[r, k] * dv[k]
        dv[r] = s / L[r, r]
    for r in range(5, -1, -1):
        s = dv[r]
        for k in range(r + 1, 6):
            s -= L[k, r] * dv[k]
        dv[r] = s / L[r, r]
    for k in range(6):
        ab[0, k] = dv[k]
    # ---- pass 3, root to tip: a_i = X a_p + c_i, qdd_i = (u_i - U_i^T a_i) / D_i, a_i += S qdd_i
    for i in range(1, nb):
        p = (pl[i, 0], pl[i, 1], pl[i, 2])
        m = _add6(_motion_to_child(_get3x3(Rl, i), p, _get6(ab, parent[i])), _get6(ab, i))
        if prescribed:
            dv[5 + i] = qdd_p[i - 1]
            _set6(ab, i, m)
        else:
            qdd = (Du[i, 1] - _dot6(_get6(Ub, i), m)) * Du[i, 0]
            dv[5 + i] = qdd
            _set6(ab, i, _axpy6(qdd, _motion_subspace(P, i), m))
    return True


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def forward_dynamics(P, W, q, v, tau, fext_ee, dv):
    """dv = M^{-1} (tau - b(q, v) + J^T fext_ee). Returns False when M is not positive definite.

    By the ABA (``_aba``); W's world poses are left valid only for a non-zero ``fext_ee``
    (call ``kinematics`` for them).
    """
    off = dv.shape[0] < 0  # False, but not a literal: see _aba's note on call sites
    # contact off: W.scr stands in for the (unread) 2-D contact array, so that _aba compiles once
    return _aba(
        P, W, (q, v), tau, ContactIO(fext_ee[0], fext_ee[1], fext_ee[2], W.scr, off, off, fext_ee), off, fext_ee, dv
    )


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _config_rates(W, q, v, dq):
    """dq = [p_W dot = R_WB v_B, quaternion dot = 1/2 q (x) [w, 0], joint rates] (W.Rl[0] = R_WB)."""
    Rl = W.Rl
    for r in range(3):
        dq[r] = Rl[0, r, 0] * v[0] + Rl[0, r, 1] * v[1] + Rl[0, r, 2] * v[2]
    qx, qy, qz, qw = q[3], q[4], q[5], q[6]
    wx, wy, wz = v[3], v[4], v[5]
    dq[3] = 0.5 * (qw * wx + qy * wz - qz * wy)
    dq[4] = 0.5 * (qw * wy + qz * wx - qx * wz)
    dq[5] = 0.5 * (qw * wz + qx * wy - qy * wx)
    dq[6] = 0.5 * (-qx * wx - qy * wy - qz * wz)
    for j in range(v.shape[0] - 6):
        dq[7 + j] = v[6 + j]


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def plant_derivative(P, W, C, state, tau_cmd, rates, f_contact):
    """State derivative of the simulated plant: actuators, end stops, contact, dynamics.

    ``state = (q, v)``; ``rates = (dq, dv)`` receive the derivative, ``dq`` [p_W dot (3),
    quaternion dot (4), joint rates]. Returns False on a
    non-positive-definite mass matrix. Forward dynamics by ``_aba`` (see there for what it
    leaves in W). The contacts' friction state is read, not changed (``_stage_derivative``).
    """
    return _stage_derivative(P, W, C, state, tau_cmd, rates, f_contact, rates[1].shape[0] < 0)


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _stage_derivative(P, W, C, state, tau_cmd, rates, f_contact, update):
    """``plant_derivative``; ``update``: the contacts' friction state (anchor, mode) is brought
    to this state and stored first, as ``rk4_steps`` does at the first stage of every step.
    ``inline='always'``: ``rk4_steps`` calls it from one site; as a separate function it
    measured ~0.6 us slower per stage.
    """
    q, v = state
    dq, dv = rates
    tq = W.tq
    actuator_torque(P, v, tau_cmd, tq)
    joint_stop_torque(P, q, v, tq)
    contact = C.shape[0] > 0
    if not contact:
        f_contact[0] = 0.0
        f_contact[1] = 0.0
        f_contact[2] = 0.0
    ok = _aba(P, W, state, tq, ContactIO(0.0, 0.0, 0.0, C, contact, update, f_contact), dv.shape[0] < 0, tq, dv)
    _config_rates(W, q, v, dq)
    return ok


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def speed_limit_impulse(P, W, q, v):
    """Bring arm joints above their speed limit back to it with internal joint impulses.

    A geared drive at its speed limit does not let its joint go faster, whatever drives it
    (the governor in ``actuator_torque`` only stops the motor from pushing). For each joint over
    its limit, an impulse lambda acts between the joint's two bodies: dv = M^-1 e_j lambda with
    lambda chosen so the joint rate lands on the limit. Momentum of the whole UVMS is kept; the
    impulse only removes kinetic energy. Two Gauss-Seidel sweeps over the joints.
    """
    M, L, rkv = W.M, W.L, W.rkv
    vlim = P.velocity_limit
    nv = v.shape[0]
    nj = nv - 6
    kinematics(P, W, q)
    crba(P, W)
    rhs = rkv[3]
    x = rkv[4]
    for _sweep in range(2):
        for j in range(nj):
            qd = v[6 + j]
            if abs(qd) <= vlim[j]:
                continue
            target = vlim[j] if qd > 0 else -vlim[j]
            for k in range(nv):
                rhs[k] = 0.0
            rhs[6 + j] = 1.0
            if not cholesky_solve(M, L, rhs, x):
                return False
            lam = (target - qd) / x[6 + j]
            for k in range(nv):
                v[k] += lam * x[k]
    return True


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _renormalise_and_check(q, v, max_speed):
    """Renormalise the quaternion; True when the state is non-finite or too fast."""
    n = math.sqrt(q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6])
    bad = not (n > 0.0 and n < 1e300)
    if not bad:
        for k in range(3, 7):
            q[k] /= n
    for k in range(q.shape[0]):
        if not math.isfinite(q[k]):
            bad = True
    for k in range(v.shape[0]):
        if not (abs(v[k]) <= max_speed):
            bad = True
    return bad


class RK4Step(NamedTuple):
    """What ``rk4_steps`` integrates: ``nsteps`` RK4 steps of ``dt``, and the speed bound of its check."""

    dt: float  # s
    nsteps: int
    max_speed: float  # any entry of v beyond it in magnitude: the state is rejected (m/s, rad/s)


@njit(fastmath=_FAST, cache=_CACHE, nogil=True, **_RC)
def rk4_steps(P, W, C, state, tau_cmd, steps, f_contact_out):
    """Advance ``state = (q, v)`` in place by ``steps.nsteps`` RK4 steps of ``steps.dt``
    (:class:`RK4Step`) with a constant command.

    Releases the interpreter lock (``nogil``): it touches only the arrays it is given, so other
    Python threads (a user's, Dask's threaded scheduler) run meanwhile.

    The quaternion is integrated in R^4 and renormalised after every step (the error of the
    renormalisation is O(dt^5), so the scheme keeps its fourth order on the unit sphere).
    Returns 0 on success, 1 + k if the state became non-finite or exceeded ``max_speed`` at
    step k, -(1 + k) if the mass matrix stopped being positive definite at step k.
    ``f_contact_out`` receives the contact force (world frame) at the end of the last step;
    W holds the kinematics (``kinematics``) of the final state.

    Friction (rows of C with C_MUS > 0): the contact's state in C (anchor, mode; ``_friction``)
    is updated once per step, at its first stage, from the step's start state, and held over
    the four stages; ``f_contact_out`` is the force the next step starts with. Zero the state
    columns (``reset_friction``) for a new run.
    """
    q, v = state
    dt, nsteps, max_speed = steps
    rkq, rkv, scr = W.rkq, W.rkv, W.scr
    nq = q.shape[0]
    nv = v.shape[0]
    vlim = P.velocity_limit
    kq = rkq[0]  # sum of the weighted stage derivatives
    kv = rkv[0]
    dq = rkq[1]  # derivative of the current stage
    dvs = rkv[1]
    qs = rkq[2]  # state of the current stage
    vs = rkv[2]
    fc = scr[2]
    h2 = 0.5 * dt
    s6 = dt / 6.0
    t_start = scr[F_ROW, F_T0]
    for step in range(nsteps):
        ok = True
        for k in range(nq):
            qs[k] = q[k]
        for k in range(nv):
            vs[k] = v[k]
        t_step = t_start + step * dt
        # the four stages share one call site, so the inlined derivative is compiled once
        for stage in range(4):
            if has_sea(P) or stage == 0:  # (the first stage's: whole-body contact's record)
                scr[F_ROW, F_T] = t_step + (0.0 if stage == 0 else (h2 if stage < 3 else dt))
            ok &= _stage_derivative(P, W, C, (qs, vs), tau_cmd, (dq, dvs), fc, stage == 0)
            w = 1.0 if (stage == 0 or stage == 3) else 2.0
            if stage == 0:
                for k in range(nq):
                    kq[k] = dq[k]
                for k in range(nv):
                    kv[k] = dvs[k]
            else:
                for k in range(nq):
                    kq[k] += w * dq[k]
                for k in range(nv):
                    kv[k] += w * dvs[k]
            if stage < 3:
                h = h2 if stage < 2 else dt
                for k in range(nq):
                    qs[k] = q[k] + h * dq[k]
                for k in range(nv):
                    vs[k] = v[k] + h * dvs[k]
        if not ok:
            return -(1 + step)
        for k in range(nq):
            q[k] += s6 * kq[k]
        for k in range(nv):
            v[k] += s6 * kv[k]
        over = False
        for j in range(nv - 6):
            if abs(v[6 + j]) > vlim[j]:
                over = True
        if over and not speed_limit_impulse(P, W, q, v):
            return -(1 + step)
        if _renormalise_and_check(q, v, max_speed):
            return 1 + step
    if has_sea(P):
        scr[F_ROW, F_T0] = t_start + nsteps * dt
        scr[F_ROW, F_T] = t_start + nsteps * dt
    # kinematics, velocities and contact force at the final state, for the force sensor
    pe = scr[0]
    ve = scr[1]
    kinematics(P, W, q)
    velocities(P, W, v)
    ee_state(P, W, v, pe, ve)
    contact_force(C, pe, ve, f_contact_out)
    return 0


@njit(cache=_CACHE, parallel=True, nogil=True)
def rk4_batch(P, Ws, C, state, tau_cmd, steps, f_contact_out, rc_out):
    """``rk4_steps`` on N environments of one model in one call, in parallel (``prange``, the
    interpreter lock released).

    Environment i has its own workspace ``Ws[i]`` (a typed list of Workspaces), contact array
    ``C[i]`` (N, rows, C_N; empty rows are no object), state ``q[i]``, ``v[i]`` of ``state = (q,
    v)`` (advanced in place), held command ``tau_cmd[i]``, ``steps`` (:class:`RK4Step`) shared; ``f_contact_out[i]`` receives its contact force (zero
    if it failed) and ``rc_out[i]`` the return code of ``rk4_steps``. Each environment runs the
    very ``rk4_steps`` a single simulation runs, so row i equals ``Simulator.step`` bit for bit.
    Kept in this module: numba's cache would run a stale ``rk4_steps`` from another module's
    kernel after this file changes.
    """
    q, v = state
    n = q.shape[0]
    for k in prange(n):
        i = np.int64(k)  # prange's index is unsigned; the typed list takes a signed one
        f = f_contact_out[i]
        f[0] = 0.0
        f[1] = 0.0
        f[2] = 0.0
        rc_out[i] = rk4_steps(P, Ws[i], C[i], (q[i], v[i]), tau_cmd[i], steps, f)


class PrescribedJoints(NamedTuple):
    """The joints' positions, rates and accelerations, (2 nsteps + 1, nj) each, every dt / 2."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def rk4_prescribed(P, W, state, joints, out, tether, dt, max_speed):
    """Vehicle motion with prescribed joints: RK4 on the vehicle's state, joints from samples.

    ``joints`` (:class:`PrescribedJoints`) samples the joints' positions, rates and
    accelerations every dt / 2, so that the RK4 stages of step k read rows 2k, 2k + 1, 2k + 2.
    The vehicle is unactuated (no thrust) and moves under the coupled dynamics (``_aba`` with
    ``prescribed``). ``state = (q, v)`` holds the initial state (their joint entries are overwritten
    from row 0); ``out = (q_out, v_out)``, (nsteps + 1, nq) and (nsteps + 1, nv), receive the states
    every dt. ``tether`` (:class:`uvms.dynamics.tether.TetherKernel`; ``enabled`` 0: none) adds its
    wrench to the vehicle's generalised force, computed at the start of each step and held over
    its four stages. Returns 0, or as ``rk4_steps`` 1 + k / -(1 + k) for a failure at step k.
    """
    q, v = state
    qj, qdj, qddj = joints
    q_out, v_out = out
    nsteps = q_out.shape[0] - 1
    rkq, rkv, scr = W.rkq, W.rkv, W.scr
    nq = q.shape[0]
    nv = v.shape[0]
    nj = nv - 6
    kq = rkq[0]
    kv = rkv[0]
    dq = rkq[1]
    dvs = rkv[1]
    qs = rkq[2]
    vs = rkv[2]
    tau0 = rkv[3]
    for k in range(nv):
        tau0[k] = 0.0
    h2 = 0.5 * dt
    s6 = dt / 6.0
    for j in range(nj):
        q[7 + j] = qj[0, j]
        v[6 + j] = qdj[0, j]
    for k in range(nq):
        q_out[0, k] = q[k]
    for k in range(nv):
        v_out[0, k] = v[k]
    for step in range(nsteps):
        ok = True
        tether_wrench(tether, q, v, tau0)  # zero-order hold over the step
        for k in range(7):
            qs[k] = q[k]
        for k in range(6):
            vs[k] = v[k]
        for stage in range(4):
            g = 2 * step + (0 if stage == 0 else (1 if stage < 3 else 2))
            for j in range(nj):
                qs[7 + j] = qj[g, j]
                vs[6 + j] = qdj[g, j]
            off = nsteps < 0  # False, but not a literal (``_aba``'s note on call sites)
            io = ContactIO(0.0, 0.0, 0.0, scr, off, off, scr[1])
            ok &= _aba(P, W, (qs, vs), tau0, io, nsteps >= 0, qddj[g], dvs)
            _config_rates(W, qs, vs, dq)
            w = 1.0 if (stage == 0 or stage == 3) else 2.0
            for k in range(7):
                kq[k] = dq[k] if stage == 0 else kq[k] + w * dq[k]
            for k in range(6):
                kv[k] = dvs[k] if stage == 0 else kv[k] + w * dvs[k]
            if stage < 3:
                h = h2 if stage < 2 else dt
                for k in range(7):
                    qs[k] = q[k] + h * dq[k]
                for k in range(6):
                    vs[k] = v[k] + h * dvs[k]
        if not ok:
            return -(1 + step)
        for k in range(7):
            q[k] += s6 * kq[k]
        for k in range(6):
            v[k] += s6 * kv[k]
        g = 2 * step + 2
        for j in range(nj):
            q[7 + j] = qj[g, j]
            v[6 + j] = qdj[g, j]
        if _renormalise_and_check(q, v, max_speed):
            return 1 + step
        for k in range(nq):
            q_out[step + 1, k] = q[k]
        for k in range(nv):
            v_out[step + 1, k] = v[k]
    return 0


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def point_jacobian(P, W, body, px, py, pz, J):
    """6 x nv Jacobian of the point (px, py, pz) of ``body`` (body frame), world-aligned,
    [linear; angular]. Columns of joints that do not carry the body are zero.

    Call ``kinematics`` first.
    """
    Rw, pw = W.Rw, W.pw
    nv = J.shape[1]
    Rb = _get3x3(Rw, body)
    e0 = pw[body, 0] + Rb[0] * px + Rb[1] * py + Rb[2] * pz
    e1 = pw[body, 1] + Rb[3] * px + Rb[4] * py + Rb[5] * pz
    e2 = pw[body, 2] + Rb[6] * px + Rb[7] * py + Rb[8] * pz
    for r in range(6):
        for c in range(nv):
            J[r, c] = 0.0
    # vehicle: world linear = R0 v_B; angular (body) -> world w = R0 w, point term w_W x (pe - p0)
    d0 = e0 - pw[0, 0]
    d1 = e1 - pw[0, 1]
    d2 = e2 - pw[0, 2]
    for c in range(3):
        wx, wy, wz = Rw[0, 0, c], Rw[0, 1, c], Rw[0, 2, c]
        for r in range(3):
            J[r, c] = Rw[0, r, c]
            J[3 + r, 3 + c] = Rw[0, r, c]
        J[0, 3 + c] = wy * d2 - wz * d1
        J[1, 3 + c] = wz * d0 - wx * d2
        J[2, 3 + c] = wx * d1 - wy * d0
    i = body
    while i > 0:
        S = _motion_subspace(P, i)
        R = _get3x3(Rw, i)
        lx = R[0] * S[0] + R[1] * S[1] + R[2] * S[2]
        ly = R[3] * S[0] + R[4] * S[1] + R[5] * S[2]
        lz = R[6] * S[0] + R[7] * S[1] + R[8] * S[2]
        sx = R[0] * S[3] + R[1] * S[4] + R[2] * S[5]
        sy = R[3] * S[3] + R[4] * S[4] + R[5] * S[5]
        sz = R[6] * S[3] + R[7] * S[4] + R[8] * S[5]
        d0 = e0 - pw[i, 0]
        d1 = e1 - pw[i, 1]
        d2 = e2 - pw[i, 2]
        if has_mimic(P):  # a follower's column adds into its leader's (J_r = J G)
            c = P.coord[i]
            m = P.coord_scale[i]
            J[0, c] += m * (lx + sy * d2 - sz * d1)
            J[1, c] += m * (ly + sz * d0 - sx * d2)
            J[2, c] += m * (lz + sx * d1 - sy * d0)
            J[3, c] += m * sx
            J[4, c] += m * sy
            J[5, c] += m * sz
        else:
            c = 5 + i
            J[0, c] = lx + sy * d2 - sz * d1
            J[1, c] = ly + sz * d0 - sx * d2
            J[2, c] = lz + sx * d1 - sy * d0
            J[3, c] = sx
            J[4, c] = sy
            J[5, c] = sz
        i = P.parent[i]


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def ee_jacobian(P, W, J):
    """6 x nv Jacobian of the end-effector point, world-aligned, [linear; angular].

    Call ``kinematics`` first.
    """
    point_jacobian(P, W, P.ee_body, P.p_ee[0], P.p_ee[1], P.p_ee[2], J)


# ============================================================================ Python API entries
# One compiled call per public function of uvms.dynamics.api: the inputs' finiteness and the
# quaternion's norm are checked here (a few flops) instead of by NumPy calls, and the work is one
# dispatch (each call from Python unboxes P and W: its fixed cost is about the kernel's). Return
# codes: 0 ok, 1 an input is non-finite or the quaternion is zero (the caller diagnoses which,
# with its full NumPy checks), 2 the mass matrix is not positive definite, 3 the inputs were
# finite and the result is not (float64 overflowed: the caller names the largest input).


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _finite(x):
    for k in range(x.shape[0]):
        if not math.isfinite(x[k]):
            return False
    return True


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _finite2(x):
    for r in range(x.shape[0]):
        for c in range(x.shape[1]):
            if not math.isfinite(x[r, c]):
                return False
    return True


@njit(fastmath=_FAST, cache=_CACHE, inline="always", **_RC)
def _q_ok(q):
    """q finite with a non-zero quaternion (the kinematics normalise it)."""
    return _finite(q) and q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6] > 0.0


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def api_forward_dynamics(P, W, q, v, tau, fext_ee, dv):
    """Checked ``forward_dynamics`` (codes above)."""
    if not (_q_ok(q) and _finite(v) and _finite(tau) and _finite(fext_ee)):
        return 1
    if not forward_dynamics(P, W, q, v, tau, fext_ee, dv):
        return 2
    return 0 if _finite(dv) else 3


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def api_mass_matrix(P, W, q, M_out):
    """Checked ``kinematics`` + ``crba``; M_out (nv, nv) receives M."""
    if not _q_ok(q):
        return 1
    kinematics(P, W, q)
    crba(P, W)
    n = M_out.shape[0]
    for r in range(n):
        for c in range(n):
            M_out[r, c] = W.M[r, c]
    return 0 if _finite2(M_out) else 3


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def api_inverse_dynamics(P, W, q, v, a, fext_ee, tau):
    """Checked ``kinematics`` + ``rnea``."""
    if not (_q_ok(q) and _finite(v) and _finite(a)):
        return 1
    kinematics(P, W, q)
    rnea(P, W, q, v, a, fext_ee, tau)
    return 0 if _finite(tau) else 3


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def api_kinematics(P, W, q):
    """Checked ``kinematics``."""
    if not _q_ok(q):
        return 1
    kinematics(P, W, q)
    return 0 if _finite2(W.pw) else 3


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def api_frame_jacobian(P, W, q, body, px, py, pz, J):
    """Checked ``kinematics`` + ``point_jacobian`` of the point (px, py, pz) of ``body``."""
    if not _q_ok(q):
        return 1
    kinematics(P, W, q)
    point_jacobian(P, W, body, px, py, pz, J)
    return 0 if _finite2(J) else 3


class TaskScratch(NamedTuple):
    """The scratch arrays of :func:`task_state`."""

    qh: np.ndarray  # (nq,) the configuration q (+) h v
    zero_v: np.ndarray  # (nv,) zeros
    zero6: np.ndarray  # (6,) zeros
    J6: np.ndarray  # (6, nv)


@njit(fastmath=_FAST, cache=_CACHE, **_RC)
def task_state(P, W, q, v, scratch, out):
    """Everything a controller's estimated model gives at one tick, in one call, into the named
    tuple ``out`` (uvms.control.kernels.TaskState: its fields J, Jn, M, b, g and the step h).

    Fills the end-effector's 3 x nv linear Jacobian ``out.J`` at q and ``out.Jn`` at q (+) h v
    (first order on the configuration manifold, in ``scratch.qh``; ``(Jn - J) v / h`` is the
    controller's J_dot v), the mass matrix ``out.M``, the bias forces ``out.b`` = C v + D v + g
    and the restoring forces ``out.g`` = the bias at rest. Leaves the kinematics at q (``W.Rw``,
    ``W.pw``). ``scratch`` is a TaskScratch (its zero arrays stay zero)."""
    h, J, Jn, M, b, g = out.h, out.J, out.Jn, out.M, out.b, out.g
    qh, zero_v, zero6, J6 = scratch.qh, scratch.zero_v, scratch.zero6, scratch.J6
    nv = v.shape[0]
    # qh = q (+) h v: the position by the body velocity in the world, the quaternion by its
    # first-order rate, renormalised, the joints by their rates
    R = _quat_R(q[3], q[4], q[5], q[6])
    for k in range(3):
        qh[k] = q[k] + h * (R[3 * k] * v[0] + R[3 * k + 1] * v[1] + R[3 * k + 2] * v[2])
    qx, qy, qz, qw = q[3], q[4], q[5], q[6]
    wx, wy, wz = v[3], v[4], v[5]
    hh = 0.5 * h
    qh[3] = qx + hh * (qw * wx + qy * wz - qz * wy)
    qh[4] = qy + hh * (qw * wy + qz * wx - qx * wz)
    qh[5] = qz + hh * (qw * wz + qx * wy - qy * wx)
    qh[6] = qw + hh * (-qx * wx - qy * wy - qz * wz)
    nrm = math.sqrt(qh[3] ** 2 + qh[4] ** 2 + qh[5] ** 2 + qh[6] ** 2)
    for k in range(3, 7):
        qh[k] /= nrm
    for k in range(7, q.shape[0]):
        qh[k] = q[k] + h * v[k - 1]
    kinematics(P, W, qh)
    ee_jacobian(P, W, J6)
    for r in range(3):
        for c in range(nv):
            Jn[r, c] = J6[r, c]
    kinematics(P, W, q)
    ee_jacobian(P, W, J6)
    for r in range(3):
        for c in range(nv):
            J[r, c] = J6[r, c]
    crba(P, W)
    for r in range(nv):
        for c in range(nv):
            M[r, c] = W.M[r, c]
    rnea(P, W, q, v, zero_v, zero6, b)
    rnea(P, W, q, zero_v, zero_v, zero6, g)
