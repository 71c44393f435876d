"""Compiled (numba) pieces of the environments' tasks, one call per control period each.

* :func:`pose_errors`: StationKeep's position and attitude errors. The arithmetic is that of
  ``scipy.spatial.transform.Rotation`` for one rotation (its quaternion backend: normalise the
  quaternions, rotate by the transposed matrix, invert, compose, normalise again, the rotation
  vector of the canonical quaternion), in its order of operations, so that the numbers are
  Rotation's bit for bit (tests/test_envs.py checks it over seeded random poses).
* :func:`joint_servo`: StationKeep's joint servo, the arithmetic of ``StationKeep.before_step``
  as NumPy did it, element by element.
* :func:`station_state` and :func:`reach_state`: each task's quantities of one state (errors,
  their norms, the tilt) in one call.
* :func:`actuate`: a ``"generalized"`` action's check and scaling (uvms.envs.actions).
* :func:`sweep_at`: the generic joint sweep of StationKeep at one time (``math.sin`` and
  ``math.cos`` are the C library's, as NumPy's ``sin`` and ``cos`` of float64 here: the test
  checks the two bit for bit).
* :func:`effort` and :func:`effort_rows`: the tasks' effort term (uvms.envs.tasks.Effort), its
  sum in the order of NumPy's pairwise summation (``np.add.reduce`` of a contiguous vector:
  in order below 8 terms, else eight running sums then the rest; tests/test_envs.py checks it
  against NumPy for every length up to 40).
* :func:`ee_frames`: the end-effector frames of a vector of environments' states in one call
  (uvms.envs.vector), with the dynamics kernels' flags, as :func:`ee_motion`.

No fast-math flag: no fused multiply-add and no reordering, so each operation rounds as
NumPy's and SciPy's do; NumPy's error model (a division by zero is an infinity or a NaN, as in
NumPy, not an exception). A norm is ``sqrt(x.x)`` with the squares added in order, the sum NumPy's
``x.dot(x)`` gives for these short vectors (tests/test_envs.py checks both bit for bit against
the NumPy expressions they replace: ``uvms.envs.tasks.norm``, ``tilt_deg``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from uvms.compilation import pause_gc_while_compiling

pause_gc_while_compiling()  # the garbage collector rests while a kernel here compiles

from uvms.dynamics import kernels as K  # noqa: E402 -- its kernels load (or compile) with the pause on


@njit(cache=True, error_model="numpy")
def _normalized(x, y, z, w):
    """The quaternion divided by its norm, and the norm, as SciPy normalises one."""
    n = math.sqrt(x * x + y * y + z * z + w * w)
    return x / n, y / n, z / n, w / n, n


@njit(cache=True, error_model="numpy")
def pose_errors(q, p0, quat0, e_p, e_R):
    """StationKeep's errors at ``q`` from the pose (``p0``, quaternion ``quat0``, x, y, z, w):
    ``e_p = R_WB^T (p0 - p_WB)`` (body frame, m) and ``e_R`` the rotation vector of
    ``R_WB^-1 R_0`` (rad), written into ``e_p`` and ``e_R``. Returns 1 when a quaternion has zero
    or NaN norm (SciPy refuses those), else 0."""
    x, y, z, w, n = _normalized(q[3], q[4], q[5], q[6])
    x0, y0, z0, w0, n0 = _normalized(quat0[0], quat0[1], quat0[2], quat0[3])
    if not (n != 0.0 and n0 != 0.0 and n == n and n0 == n0):
        return 1
    # R_WB from the unit quaternion, then R_WB^T applied to the world-frame offset
    x2, y2, z2, w2 = x * x, y * y, z * z, w * w
    xy, zw, xz, yw, yz, xw = x * y, z * w, x * z, y * w, y * z, x * w
    r00, r10, r20 = x2 - y2 - z2 + w2, 2.0 * (xy + zw), 2.0 * (xz - yw)
    r01, r11, r21 = 2.0 * (xy - zw), -x2 + y2 - z2 + w2, 2.0 * (yz + xw)
    r02, r12, r22 = 2.0 * (xz + yw), 2.0 * (yz - xw), -x2 - y2 + z2 + w2
    d0, d1, d2 = p0[0] - q[0], p0[1] - q[1], p0[2] - q[2]
    e_p[0] = r00 * d0 + r10 * d1 + r20 * d2
    e_p[1] = r01 * d0 + r11 * d1 + r21 * d2
    e_p[2] = r02 * d0 + r12 * d1 + r22 * d2
    # the inverse (conjugate) composed with the start attitude: p * q, p = (-x, -y, -z, w)
    px, py, pz, pw = -x, -y, -z, w
    cx, cy, cz = py * z0 - pz * y0, pz * x0 - px * z0, px * y0 - py * x0
    rx, ry, rz, rw, n = _normalized(
        pw * x0 + w0 * px + cx, pw * y0 + w0 * py + cy, pw * z0 + w0 * pz + cz, pw * w0 - px * x0 - py * y0 - pz * z0
    )
    if not (n != 0.0 and n == n):
        return 1
    # the canonical quaternion (w >= 0, then the first non-zero of x, y, z positive)
    if rw < 0.0 or (rw == 0.0 and (rx < 0.0 or (rx == 0.0 and (ry < 0.0 or (ry == 0.0 and rz < 0.0))))):
        rx, ry, rz, rw = -rx, -ry, -rz, -rw
    angle = 2.0 * math.atan2(math.sqrt(rx * rx + ry * ry + rz * rz), rw)
    if angle <= 1e-3:  # the small-angle series of angle / sin(angle / 2)
        a2 = angle * angle
        scale = 2.0 + a2 / 12.0 + 7.0 * a2 * a2 / 2880.0
    else:
        scale = angle / math.sin(angle / 2.0)
    e_R[0], e_R[1], e_R[2] = scale * rx, scale * ry, scale * rz
    return 0


class JointServo(NamedTuple):
    """StationKeep's joint servo: gains per joint (nj,) and its times, s."""

    b: np.ndarray  # the joints' viscous friction, N m s/rad
    low: np.ndarray  # the clip of each joint's torque
    high: np.ndarray
    period: float  # the control period
    Ts: float  # the servo's time constant
    TsTi: float  # Ts times its integral time


@njit(cache=True, error_model="numpy")
def joint_servo(action, q, q_ref, qd_ref, integral, servo, tau):
    """StationKeep's command: ``tau`` the action with, on each joint j, the JointServo ``servo``
    ``b_j (qdot_ref + e / Ts + integral / TsTi)`` added and the sum clipped to [low, high];
    ``e = q_ref - q_j``, ``integral += e period`` (updated in place)."""
    b, low, high, period, Ts, TsTi = servo.b, servo.low, servo.high, servo.period, servo.Ts, servo.TsTi
    nj = integral.shape[0]
    nb = tau.shape[0] - nj
    for i in range(nb):
        tau[i] = action[i]
    for j in range(nj):
        e = q_ref[j] - q[nb + 1 + j]
        integral[j] += e * period
        x = action[nb + j] + b[j] * (qd_ref[j] + e / Ts + integral[j] / TsTi)
        if not x >= low[j]:  # np.maximum: a NaN stays NaN
            x = low[j] if x == x else x
        if not x <= high[j]:  # np.minimum
            x = high[j] if x == x else x
        tau[nb + j] = x
    return tau


@njit(cache=True, error_model="numpy")
def _tilt_deg(x, y, z, w):
    """uvms.envs.tasks.tilt_deg of the quaternion (x, y, z, w): acos(1 - 2 (x^2 + y^2) / |q|^2)
    in degrees, clamped as Python's min(1, max(-1, .)) (a NaN gives 0)."""
    c = 1.0 - 2.0 * (x * x + y * y) / (x * x + y * y + z * z + w * w)
    c = c if c < 1.0 else 1.0
    c = c if c > -1.0 else -1.0
    return math.degrees(math.acos(c))


@njit(cache=True, error_model="numpy")
def station_state(q, v, p0, quat0, q_ref, e_p, e_R):
    """StationKeep's quantities of one state: :func:`pose_errors` into ``e_p`` and ``e_R``, and
    (|e_p|, |e_R|, |v[:6]|, tilt (deg), max_j |q_ref_j - q_j|, status) with status that of
    :func:`pose_errors` (the rest NaN when it is not 0)."""
    rc = pose_errors(q, p0, quat0, e_p, e_R)
    if rc != 0:
        return math.nan, math.nan, math.nan, math.nan, math.nan, rc
    n_p = math.sqrt(e_p[0] * e_p[0] + e_p[1] * e_p[1] + e_p[2] * e_p[2])
    n_R = math.sqrt(e_R[0] * e_R[0] + e_R[1] * e_R[1] + e_R[2] * e_R[2])
    s = 0.0
    for i in range(6):
        s += v[i] * v[i]
    arm = abs(q_ref[0] - q[7])
    for j in range(1, q_ref.shape[0]):
        a = abs(q_ref[j] - q[7 + j])
        if a > arm or a != a:  # np.max: a NaN is the maximum
            arm = a if arm == arm else arm
    return n_p, n_R, math.sqrt(s), _tilt_deg(q[3], q[4], q[5], q[6]), arm, 0


@njit(cache=True, error_model="numpy")
def reach_state(q, p, v, goal, error):
    """Reach's quantities of one state: ``error = goal - p`` (written), and (|error|, |v|, tilt (deg))."""
    for i in range(3):
        error[i] = goal[i] - p[i]
    d = math.sqrt(error[0] * error[0] + error[1] * error[1] + error[2] * error[2])
    return d, math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]), _tilt_deg(q[3], q[4], q[5], q[6])


@njit(cache=True, error_model="numpy")
def actuate(a, low, high, scale, tau):
    """``tau = min(max(a, low), high) * scale`` element by element (np.clip's numbers where no
    bound is a zero: a tie between signed zeros is the only case np.maximum may settle
    differently); returns False, with ``tau`` incomplete, at the first non-finite ``a``."""
    for i in range(a.shape[0]):
        x = a[i]
        if not math.isfinite(x):
            return False
        if x < low[i]:
            x = low[i]
        if x > high[i]:
            x = high[i]
        tau[i] = x * scale[i]
    return True


PAIRWISE_MAX = 128  # NumPy's pairwise block: up to this many terms it sums in one block (no recursion)


@njit(cache=True, error_model="numpy")
def _pairwise_sum(a, n):
    """NumPy's pairwise sum of ``a[:n]``, n <= PAIRWISE_MAX (its order of additions, hence its
    rounding; a longer one recurses in NumPy, which a cached numba function should not)."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[i]
        return res
    r0, r1, r2, r3, r4, r5, r6, r7 = a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]
    i = 8
    while i < n - n % 8:
        r0 += a[i]
        r1 += a[i + 1]
        r2 += a[i + 2]
        r3 += a[i + 3]
        r4 += a[i + 4]
        r5 += a[i + 5]
        r6 += a[i + 6]
        r7 += a[i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[i]
        i += 1
    return res


@njit(cache=True, error_model="numpy")
def effort(tau, index, limits, work):
    """mean((tau[index] / limits)^2), the squares in ``work`` (len(index) <= PAIRWISE_MAX), summed
    as NumPy does."""
    n = index.shape[0]
    for j in range(n):
        x = tau[index[j]] / limits[j]
        work[j] = x * x
    return _pairwise_sum(work, n) / n


@njit(cache=True, error_model="numpy")
def effort_rows(taus, index, limits, work, out):
    """:func:`effort` of each row of ``taus`` (N, nv) into ``out`` (N)."""
    n = index.shape[0]
    for r in range(taus.shape[0]):
        for j in range(n):
            x = taus[r, index[j]] / limits[j]
            work[j] = x * x
        out[r] = _pairwise_sum(work, n) / n
    return out


class Sweep(NamedTuple):
    """JointReference.sweep's constants: its rate w (rad/s) and, per joint (nj,), the phase, its
    sine, the amplitude, the middle and the amplitude times w."""

    w: float
    phase: np.ndarray
    sin_phase: np.ndarray
    amp: np.ndarray
    mid: np.ndarray
    amp_w: np.ndarray


@njit(cache=True, error_model="numpy")
def sweep_at(t, sweep, q, qd):
    """JointReference.sweep (the Sweep ``sweep``) at time ``t`` into ``q`` and ``qd``: ``mid +
    amp (sin(w t + phase) - sin(phase))`` and ``(amp w) cos(w t + phase)``, the operations of its
    array form."""
    w, phase, sin_phase, amp, mid, amp_w = sweep.w, sweep.phase, sweep.sin_phase, sweep.amp, sweep.mid, sweep.amp_w
    wt = w * t
    for j in range(q.shape[0]):
        arg = wt + phase[j]
        q[j] = mid[j] + amp[j] * (math.sin(arg) - sin_phase[j])
        qd[j] = amp_w[j] * math.cos(arg)


@njit(fastmath=K.FASTMATH, cache=True, **K.JIT_FLAGS)
def ee_motion(P, W, v, p, u):
    """``kernels.velocities`` then ``kernels.ee_state`` in one call (their flags: one call's
    argument unpacking instead of two, the same numbers: tests/test_envs.py)."""
    K.velocities(P, W, v)
    K.ee_state(P, W, v, p, u)


@njit(fastmath=K.FASTMATH, cache=True, **K.JIT_FLAGS)
def ee_frames(P, W, q, v, ee, out):
    """The end-effector frames of N states (rows of ``q`` (N, nq) and ``v`` (N, nv)) on one
    workspace, in one call. ``out = (p, R, pw, u)``: per row ``kernels.kinematics`` then
    ``kernels.ee_state``'s position into ``p[i]`` (what ``uvms.envs.tasks.physics_ee_state``
    gives, bit for bit; ``u`` (3,) takes its velocity, unused), and body ``ee``'s world rotation
    and origin into ``R[i]`` (3, 3) and ``pw[i]`` (3,) (what the sensor's and the log's NumPy
    expressions read from the workspace). W then holds the last row's kinematics."""
    p_out, R_out, pw_out, u = out
    for i in range(q.shape[0]):
        K.kinematics(P, W, q[i])
        K.ee_state(P, W, v[i], p_out[i], u)
        for r in range(3):
            pw_out[i, r] = W.pw[ee, r]
            for c in range(3):
                R_out[i, r, c] = W.Rw[ee, r, c]
