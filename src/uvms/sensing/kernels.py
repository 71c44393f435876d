"""Compiled pieces of the navigation's per-sample work (numba; docs/sensing.md, "Speed").

The navigation runs at every IMU sample: the nominal state's strapdown step, and, at every
control tick, the prediction from the filter's delayed state to the tick over the buffered IMU
readings. In Python those were most of a sensing run's time; here they are the same arithmetic,
compiled (results equal to round-off). The filter itself (covariance prediction, updates) is
NumPy (:mod:`uvms.sensing.filters`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb

from uvms.compilation import pause_gc_while_compiling

pause_gc_while_compiling()  # the garbage collector rests while a kernel here compiles
import numpy as np  # noqa: E402 -- (the pause first: it is the module's first statement)


@nb.njit(cache=True)
def exp_so3(phi):
    """Rotation matrix of the rotation vector ``phi`` (Rodrigues)."""
    th = math.sqrt(phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2])
    R = np.eye(3)
    if th < 1e-12:
        R[0, 1], R[0, 2], R[1, 2] = -phi[2], phi[1], -phi[0]
        R[1, 0], R[2, 0], R[2, 1] = phi[2], -phi[1], phi[0]
        return R
    x, y, z = phi[0] / th, phi[1] / th, phi[2] / th
    s, c = math.sin(th), 1.0 - math.cos(th)
    # I + sin K + (1 - cos) K^2, K = skew(axis)
    R[0, 0] += c * (-(y * y + z * z))
    R[1, 1] += c * (-(x * x + z * z))
    R[2, 2] += c * (-(x * x + y * y))
    R[0, 1] += -s * z + c * x * y
    R[1, 0] += s * z + c * x * y
    R[0, 2] += s * y + c * x * z
    R[2, 0] += -s * y + c * x * z
    R[1, 2] += -s * x + c * y * z
    R[2, 1] += s * x + c * y * z
    return R


@nb.njit(cache=True)
def nominal_step(p, v, R, imu, b_g, b_a, g_W, dt):
    """One strapdown step of (p_W, v_W, R_WB) over ``dt`` on the IMU reading ``imu`` [omega_B, f_B]
    less the biases: a_W = R (f - b_a) + g, p += v dt + a dt^2 / 2, v += a dt, R = R exp((w - b_g) dt)."""
    a_W = R @ (imu[3:] - b_a) + g_W
    return p + v * dt + 0.5 * a_W * dt * dt, v + a_W * dt, R @ exp_so3((imu[:3] - b_g) * dt)


@nb.njit(cache=True)
def midpoint_input(t0, t1, held, held_t, nxt_value, nxt_stamp, has_next):
    """The IMU reading at the middle of [t0, t1], linear between the held reading and the next."""
    if not has_next or nxt_stamp <= held_t:
        return held
    a = (0.5 * (t0 + t1) - held_t) / (nxt_stamp - held_t)
    return held + a * (nxt_value - held)


class NominalStart(NamedTuple):
    """The navigation's nominal state at time ``s`` and what its strapdown step takes."""

    p: np.ndarray  # (3,) p_W
    v: np.ndarray  # (3,) v_W
    R: np.ndarray  # (3, 3) R_WB
    b_g: np.ndarray  # (3,) gyro bias
    b_a: np.ndarray  # (3,) accelerometer bias
    g_W: np.ndarray  # (3,) gravity, world
    s: float  # s


class ImuHistory(NamedTuple):
    """The IMU readings a propagation runs on: the one held from ``held_t`` (if ``has_held``),
    then ``values`` (n x 6) stamped ``stamps`` (n,)."""

    held: np.ndarray
    held_t: float
    has_held: bool
    stamps: np.ndarray
    values: np.ndarray


@nb.njit(cache=True)
def nominal_path(start, imu, t):
    """(p_W, v_W, R_WB) from the NominalStart ``start`` at its time ``s`` to ``t`` on the
    ImuHistory ``imu``: midpoint input between consecutive readings, the last one held to ``t``."""
    p, v, R, b_g, b_a, g_W, s = start.p, start.v, start.R, start.b_g, start.b_a, start.g_W, start.s
    held, held_t, has_held, stamps, values = imu.held, imu.held_t, imu.has_held, imu.stamps, imu.values
    for k in range(stamps.shape[0]):
        if has_held and stamps[k] > s:
            u = midpoint_input(s, stamps[k], held, held_t, values[k], stamps[k], True)
            p, v, R = nominal_step(p, v, R, u, b_g, b_a, g_W, stamps[k] - s)
            s = stamps[k]
        held, held_t, has_held = values[k], stamps[k], True
    if has_held and t > s:
        p, v, R = nominal_step(p, v, R, held, b_g, b_a, g_W, t - s)
    return p, v, R


@nb.njit(cache=True)
def quat_of_matrix(R):
    """Unit quaternion (x, y, z, w) of the rotation matrix ``R`` (Shepperd: the largest of the
    four squared components first, for accuracy), w >= 0."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    q = np.empty(4)
    if tr >= R[0, 0] and tr >= R[1, 1] and tr >= R[2, 2]:
        w = 0.5 * math.sqrt(max(1.0 + tr, 0.0))
        q[0], q[1], q[2], q[3] = (
            (R[2, 1] - R[1, 2]) / (4 * w),
            (R[0, 2] - R[2, 0]) / (4 * w),
            (R[1, 0] - R[0, 1]) / (4 * w),
            w,
        )
    elif R[0, 0] >= R[1, 1] and R[0, 0] >= R[2, 2]:
        x = 0.5 * math.sqrt(max(1.0 + R[0, 0] - R[1, 1] - R[2, 2], 0.0))
        q[0], q[1], q[2], q[3] = (
            x,
            (R[0, 1] + R[1, 0]) / (4 * x),
            (R[0, 2] + R[2, 0]) / (4 * x),
            (R[2, 1] - R[1, 2]) / (4 * x),
        )
    elif R[1, 1] >= R[2, 2]:
        y = 0.5 * math.sqrt(max(1.0 - R[0, 0] + R[1, 1] - R[2, 2], 0.0))
        q[0], q[1], q[2], q[3] = (
            (R[0, 1] + R[1, 0]) / (4 * y),
            y,
            (R[1, 2] + R[2, 1]) / (4 * y),
            (R[0, 2] - R[2, 0]) / (4 * y),
        )
    else:
        z = 0.5 * math.sqrt(max(1.0 - R[0, 0] - R[1, 1] + R[2, 2], 0.0))
        q[0], q[1], q[2], q[3] = (
            (R[0, 2] + R[2, 0]) / (4 * z),
            (R[1, 2] + R[2, 1]) / (4 * z),
            z,
            (R[1, 0] - R[0, 1]) / (4 * z),
        )
    if q[3] < 0.0:
        q = -q
    return q / math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
