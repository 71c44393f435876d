"""Compiled (numba) ticks of the built-in controllers.

One control tick of each strategy is one call here, on the quantities its estimated model gives
at the measured state (``uvms.dynamics.kernels.task_state``: J, J at q (+) h v, M, b, g) and its
own state. The laws are those documented in ``uvms.control.sliding`` (the parallel sliding-mode
law), ``uvms.control.coupled`` and ``uvms.control.decoupled``; the NumPy reference
implementation they were written from lives in ``tests/reference_control.py``, and
``tests/test_control_kernels.py`` checks both give the same commands tick by tick.

Every kernel takes named structures, never more than a few positional arguments: parameters are
named tuples built once per controller (``SMCParams``, ``CoupledParams``, ...); what a tick reads
of the measurement (``TickMeasurement``) and of the estimated model at it (``TaskState``, the
buffers of ``uvms.control.estimate.ModelView.task_state``) are named tuples of arrays; states are
named tuples of small arrays the kernels update in place, a scalar of a state being an array of
one element (``S.force_on[0]``): numba's named tuples are immutable, their arrays are not, and
unlike a jitclass or a structref they cost no compilation of their own and are cached like any
other argument type. Nothing here calls a kernel of
another module: numba's cache checks a function's own source file only, so a compiled caller of
``uvms.dynamics.kernels`` would keep running a stale copy of it after that file changes.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from uvms.compilation import pause_gc_while_compiling

pause_gc_while_compiling()  # the garbage collector rests while a kernel here compiles

_CACHE = True


def _one(x: float = 0.0) -> np.ndarray:
    """A state's scalar: an array of one element the kernels write in place."""
    return np.full(1, float(x))


class TickMeasurement(NamedTuple):
    """What a controller tick measures (uvms.sim.Measurement, after the controller's own holds)."""

    t: float  # s
    q: np.ndarray  # (nq,) configuration (the vehicle's position, unit quaternion, joint angles)
    v: np.ndarray  # (nv,) body-frame twist and joint rates
    wrench_E: np.ndarray  # (6,) the wrist's force-torque reading, end-effector frame


class TaskState(NamedTuple):
    """The estimated model at the measured state (uvms.control.estimate.ModelView.task_state: its
    buffers, overwritten at every call, and the kinematics it leaves at q)."""

    J: np.ndarray  # 3 x nv linear end-effector Jacobian at q
    Jn: np.ndarray  # the same at q (+) h v
    M: np.ndarray  # nv x nv
    b: np.ndarray  # nv bias forces C v + D v + g
    g: np.ndarray  # nv restoring forces (the bias at rest)
    h: float  # finite-difference step of J_dot v = (Jn - J) v / h, s
    R_ee: np.ndarray  # end-effector frame in its body
    p_ee: np.ndarray
    Rw: np.ndarray  # (nb, 3, 3) world rotations of the bodies at q
    pw: np.ndarray  # (nb, 3) world positions
    ee_body: int  # the end-effector's body


class EndEffector(NamedTuple):
    """What ``ee_quantities`` derives from a TaskState (uvms.control.estimate.Snapshot holds it)."""

    p_WE: np.ndarray  # (3,) end-effector position
    v_WE: np.ndarray  # (3,) its linear velocity
    Jdot_v: np.ndarray  # (3,) dJ/dt v
    R_WB: np.ndarray  # (3, 3) the vehicle's attitude
    rpy: np.ndarray  # (3,) its roll, pitch, yaw
    f_W: np.ndarray  # (3,) the contact force on the end-effector, world frame


class CycloidPath(NamedTuple):
    """A cycloid (``cycloid``) from p0 to p1 over T from t0, as a state holds it."""

    p0: np.ndarray  # (n,)
    p1: np.ndarray  # (n,)
    T: np.ndarray  # (1,) duration, s
    t0: np.ndarray  # (1,) start time, s


def new_path(p0, p1, T: float, t0: float) -> CycloidPath:
    """A CycloidPath of copies of p0, p1 (float64)."""
    return CycloidPath(np.array(p0, dtype=float), np.array(p1, dtype=float), _one(T), _one(t0))


class SMCParams(NamedTuple):
    """The parallel sliding-mode law's gains (uvms.control.sliding), per operational axis."""

    k: np.ndarray  # (3,)
    c1: np.ndarray
    c2: np.ndarray
    rho1: np.ndarray
    phi_s: float
    rho2: float
    c3: float
    phi_f: float
    n: np.ndarray  # (3,) unit contact normal
    yield_normal: bool  # force priority along n ("force"), or the paper's literal law ("position")
    dt: float
    yield_tangent: bool = False  # friction priority in the tangent plane ("friction"), or the law as it is ("position")


class SMCState(NamedTuple):
    int_e: np.ndarray  # (3,) integral of the position error
    z: np.ndarray  # (3,) auxiliary variable of the integral sliding mode
    st_e: np.ndarray  # (3,) what ``smc_position`` used this tick, for ``smc_account``
    st_u: np.ndarray
    st_sigma: np.ndarray
    z_set: np.ndarray  # (1,) 1: z holds sigma's start (z(0) = sigma(0) is set at the first tick)
    int_ef: np.ndarray  # (1,) integral of the force error
    force_on: np.ndarray  # (1,) 1: force control is on
    delta: np.ndarray  # (1,) the force law's argument this tick (log)
    step_valid: np.ndarray  # (1,) 1: st_* hold this tick's values, not yet accounted
    step_yield: np.ndarray  # (1,) 1: this tick yielded the normal to the force law


def new_smc_state() -> SMCState:
    return SMCState(
        np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), _one(), _one(), _one(), _one(), _one(), _one()
    )


# ============================================================================ helpers


@njit(cache=_CACHE)
def _put(dst, src):
    """``dst[...] = src`` element by element, for arrays of one shape. numba's own slice assignment
    from an array compiles a formatted shape-mismatch message (string joins and reprs: ~2 s of
    every cold compilation of these kernels, in each process that compiles them); this has the
    check without the formatting, and copies the same values."""
    if dst.shape != src.shape:
        raise ValueError("control kernel: assignment between arrays of different shapes")
    for idx in np.ndindex(dst.shape):
        dst[idx] = src[idx]


@njit(cache=_CACHE)
def cycloid(p0, p1, T, t0, t, p, v, a):
    """The paper's cycloid (Eq. 21, uvms.control.trajectory.Cycloid) at t into p, v, a."""
    tau = t - t0
    for i in range(p0.shape[0]):
        d = p1[i] - p0[i]
        if tau <= 0.0:
            p[i], v[i], a[i] = p0[i], 0.0, 0.0
        elif tau >= T:
            p[i], v[i], a[i] = p0[i] + d, 0.0, 0.0
        else:
            w = 2.0 * math.pi / T
            p[i] = p0[i] + d / (2.0 * math.pi) * (w * tau - math.sin(w * tau))
            v[i] = d / T * (1.0 - math.cos(w * tau))
            a[i] = d / T * w * math.sin(w * tau)


@njit(cache=_CACHE)
def _remove_normal(n, x):
    """x - n (n . x)."""
    d = n[0] * x[0] + n[1] * x[1] + n[2] * x[2]
    return x - n * d


@njit(cache=_CACHE)
def rpy_from_R(R):
    """ZYX Euler angles (roll, pitch, yaw) of R_WB, rad (pitch in [-pi/2, pi/2])."""
    out = np.empty(3)
    out[1] = -math.asin(max(-1.0, min(1.0, R[2, 0])))
    out[0] = math.atan2(R[2, 1], R[2, 2])
    out[2] = math.atan2(R[1, 0], R[0, 0])
    return out


@njit(cache=_CACHE)
def euler_rate_to_body(rpy):
    """T^{-1}(Theta) of Fossen 2011, Eq. 2.29: body angular velocity = T^{-1} d(rpy)/dt."""
    cf, sf, ct, st = math.cos(rpy[0]), math.sin(rpy[0]), math.cos(rpy[1]), math.sin(rpy[1])
    T = np.zeros((3, 3))
    T[0, 0], T[0, 2] = 1.0, -st
    T[1, 1], T[1, 2] = cf, ct * sf
    T[2, 1], T[2, 2] = -sf, ct * cf
    return T


@njit(cache=_CACHE)
def wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


@njit(cache=_CACHE)
def ee_quantities(ts, v, wrench_E):
    """The EndEffector quantities (what uvms.control.estimate.Snapshot holds) of the TaskState
    ``ts`` at the twist v and the wrist reading wrench_E."""
    Rw, pw, ee_body = ts.Rw, ts.pw, ts.ee_body
    R_WB = Rw[0].copy()
    R_WE = Rw[ee_body] @ ts.R_ee
    p_WE = pw[ee_body] + Rw[ee_body] @ ts.p_ee
    v_WE = ts.J @ v
    Jdot_v = (ts.Jn - ts.J) @ v / ts.h
    f_W = R_WE @ wrench_E[:3].copy()
    return EndEffector(p_WE, v_WE, Jdot_v, R_WB, rpy_from_R(R_WB), f_W)


# ============================================================================ sliding mode
@njit(cache=_CACHE)
def smc_reset(S):
    S.int_e[:] = 0.0
    S.z[:] = 0.0
    S.z_set[0] = 0.0
    S.int_ef[0] = 0.0
    S.force_on[0] = 0.0
    S.delta[0] = 0.0
    S.step_valid[0] = 0.0
    S.step_yield[0] = 0.0


@njit(cache=_CACHE)
def smc_start_force(S):
    """Switch force control on (the end-effector reached the object)."""
    if S.force_on[0] == 0.0:
        S.force_on[0] = 1.0
        S.int_ef[0] = 0.0


@njit(cache=_CACHE)
def smc_position(G, S, e, e_dot, B):
    """u_p for position error e, its rate e_dot and inverse inertia B (uvms.control.sliding);
    the acceleration map of the law is the identity in both strategies."""
    n = G.n
    e = e.copy()
    yield_normal = S.force_on[0] != 0.0 and G.yield_normal
    if yield_normal:  # along n the position loop keeps only damping: drop e_n and the integral along n
        e = _remove_normal(n, e)
        _put(S.int_e, _remove_normal(n, S.int_e))
    yield_tangent = S.force_on[0] != 0.0 and G.yield_tangent
    if yield_tangent:  # nothing of sigma in the tangent plane: the static friction holds the end-effector there
        e = n * (n @ e)
        e_dot = n * (n @ e_dot)
        _put(S.int_e, n * (n @ S.int_e))
    sigma = e_dot + G.c1 * e + G.c2 * S.int_e
    u1 = G.k * (B @ sigma)
    if S.z_set[0] == 0.0:
        _put(S.z, sigma)
        S.z_set[0] = 1.0
    if yield_tangent:  # nor the auxiliary term: s_t = 0 (uvms.control.sliding, "Friction priority")
        _put(S.z, sigma - n * (n @ (sigma - S.z)))
    s = sigma - S.z
    u2 = G.rho1 * np.tanh(s / G.phi_s)
    if yield_normal:
        u2 = _remove_normal(n, u2)
    _put(S.int_e, S.int_e + e * G.dt)
    z_dot = -u1 + G.c1 * e_dot + G.c2 * e
    _put(S.z, S.z + z_dot * G.dt)
    if yield_normal:  # keep s_n = 0 so nothing accumulates along n
        _put(S.z, S.z - n * (n @ (S.z - sigma)))
    u = u1 + u2
    _put(S.st_e, e)
    _put(S.st_u, u)
    _put(S.st_sigma, sigma)
    S.step_valid[0] = 1.0
    S.step_yield[0] = 1.0 if yield_normal else 0.0
    S.delta[0] = 0.0
    return u


@njit(cache=_CACHE)
def smc_account(G, S, u_applied, u_known):
    """The anti-windup both strategies share (uvms.control.sliding, "Anti-windup")."""
    if S.step_valid[0] == 0.0 or S.z_set[0] == 0.0:
        return
    _put(S.z, S.z - (u_applied - S.st_u) * G.dt)
    short = S.st_u + u_known - u_applied
    if S.step_yield[0] != 0.0:
        n = G.n
        short = _remove_normal(n, short)
        _put(S.z, S.z - n * (n @ (S.z - S.st_sigma)))
    for i in range(3):
        step = S.st_e[i] * G.dt
        if short[i] * step > 0.0 and abs(short[i]) > 1e-9:
            S.int_e[i] -= step
    S.step_valid[0] = 0.0


@njit(cache=_CACHE)
def smc_force(G, S, f_des, f_meas):
    """u_f along the normal; zero until force control is on."""
    if S.force_on[0] == 0.0:
        return np.zeros(3)
    e_f = f_des - f_meas
    delta = G.c3 * e_f + S.int_ef[0]
    sat = math.tanh(delta / G.phi_f)
    # conditional integration (anti-windup): stop integrating when saturated the same way
    if not (abs(sat) > 0.99 and np.sign(e_f) == np.sign(sat)):
        S.int_ef[0] += e_f * G.dt
    S.delta[0] = delta
    return G.rho2 * sat * G.n


# ============================================================================ coupled
class CoupledParams(NamedTuple):
    """Everything a coupled tick needs that does not change during a run (uvms.control.coupled)."""

    smc: SMCParams
    n_task: np.ndarray  # (3,) the task's normal as given
    goal: np.ndarray  # (3,)
    force_des: float
    force_start_radius: float
    period: float
    weights: np.ndarray  # (nv,) CoupledWeights
    inertia_metric: bool
    friction: np.ndarray  # (nj,) joint friction of the estimate
    force_damping: float
    tangent_damping: float
    force_rise_time: float
    vehicle_kp: float
    vehicle_kd: float
    vehicle_ki: float
    attitude_kp: float
    attitude_kd: float
    posture_contact_scale: float
    speed_ratio: float
    stop_margin: float
    stop_rate: float
    posture_kp: np.ndarray  # (nj,) PostureLaw
    posture_kd: np.ndarray
    posture_lo: np.ndarray
    posture_hi: np.ndarray
    limit_kp: float
    lower: np.ndarray  # (nj,) joint limits of the estimate
    upper: np.ndarray
    velocity_limit: np.ndarray
    effort_limit: np.ndarray
    force_limits: np.ndarray  # (6,) vehicle_force_limits
    passive: np.ndarray  # (n_p,) int64 vehicle axes without actuation
    attitude_axes: np.ndarray  # (n_a,) int64 actuated attitude axes
    roll_passive: bool


class CoupledState(NamedTuple):
    ee_path: CycloidPath  # the end-effector's cycloid to the goal
    posture_path: CycloidPath  # the arm's cycloid to its working posture
    int_ev: np.ndarray  # (3,) integral of the vehicle's reference-following error
    yaw0: np.ndarray  # (1,) the yaw held, rad
    t_force: np.ndarray  # (1,) when the force feed-forward started to rise, s (nan: not yet)
    integrate: np.ndarray  # (1,) 1: the vehicle's integral integrates this tick (the command was not scaled)
    planned: np.ndarray  # (1,) 1: the references are the caller's planned ones, in ext
    ext: np.ndarray  # (9 + 3 nj,) planned references: p, v, a of the end-effector, q, qd, qdd of the arm


@njit(cache=_CACHE)
def _zoh_inertia(M, friction, h):
    """M plus the extra inertia a friction-damped joint shows to a command held for a period.

    The joint drives' viscous friction b (est. model) is part of b(q, v), so feedback
    linearisation cancels it with the velocity of the tick. But the wrist joints have
    I / b of 1-5 ms, far below the 100 ms control period: under a held torque their rate
    settles on (tau - g) / b within a few ms instead of accelerating for the whole period, and
    cancelling b v with a stale v turns each such joint into a pure integrator (the null space
    then oscillates and the vehicle thrusters saturate chasing it). For one joint of inertia
    I and friction b, a torque held over h gives the mean acceleration a when
    tau - g - b v0 = b h / (1 - exp(-b h / I)) a, i.e. an inertia I_h = b h / (1 - e^(-bh/I)):
    ~I + b h / 2 for a heavy joint, ~b h for a friction-dominated one. Using I_h on the
    diagonal makes the acceleration-level inverse consistent with what a 10 Hz zero-order
    hold actually achieves."""
    Mh = M.copy()
    for j in range(friction.shape[0]):
        i = 6 + j
        I = M[i, i]
        bh = friction[j] * h
        x = bh / I
        Mh[i, i] = bh / -math.expm1(-max(x, 1e-300)) if x > 1e-9 else I
    return Mh


@njit(cache=_CACHE)
def _fit(base, d, lim):
    """Largest s in [0, 1] with |base + s d| <= lim on every actuated axis (lim > 0)."""
    s = 1.0
    for i in range(lim.shape[0]):
        if lim[i] <= 0.0 or d[i] == 0.0:
            continue
        room = (lim[i] if d[i] > 0 else -lim[i]) - base[i]
        s = min(s, max(room / d[i], 0.0))
    return s


@njit(cache=_CACHE)
def _norm1(X):
    """Matrix 1-norm (largest column sum of magnitudes)."""
    best = 0.0
    for c in range(X.shape[1]):
        s = 0.0
        for r in range(X.shape[0]):
            s += abs(X[r, c])
        best = max(best, s)
    return best


@njit(cache=_CACHE)
def _spd_inverse(S):
    """inv(S), or its pseudo-inverse where S is singular or ill-conditioned (dependent rows)."""
    ok = True
    G = np.empty_like(S)
    try:
        _put(G, np.linalg.inv(S))
    except Exception:  # noqa: BLE001 - numba raises LinAlgError as a plain exception
        ok = False
    if ok:
        if not np.all(np.isfinite(G)) or _norm1(G) * _norm1(S) > 1e10:
            ok = False
    if not ok:
        _put(G, np.linalg.pinv(S, rcond=1e-10))
    return G


@njit(cache=_CACHE)
def _coupled_solve(C, A, c, a0, M, Minv, Winv, m):
    """nu_dot closest to a0 in the metric with A nu_dot = c, and the joints kept off their
    limits and within their speed limits.

    The metric is the inertia M by default (the dynamically consistent inverse): the
    light arm takes the task's fast corrections and the heavy vehicle keeps the slow
    acceleration of nu_dot_0, which moves it after the end-effector's reference and brings
    the arm back to its posture. With the weights instead (the vehicle carrying the task),
    a roll of 0.05 rad already asks 46 N of sway (the vehicle must follow the end-effector's
    roll motion, ~1 m below the centre of buoyancy) and the thrusters saturate.

    Joint limits (active set, at most a few passes): a joint that would end the period
    faster than qd_max = k (q - q_stop) toward its stop, or faster than its drive's
    speed limit, gets an extra row fixing its acceleration to that bound.

    ``m`` is the tick's TickMeasurement (its joint angles and rates). Returns (nu_dot, AA, Winv_At,
    G, number of limited joints)."""
    q_arm = m.q[7:]
    qd = m.v[6:]
    h = C.period
    nj = q_arm.shape[0]
    nv = M.shape[0]
    vmax = C.speed_ratio * C.velocity_limit
    lo = C.lower + C.stop_margin
    hi = C.upper - C.stop_margin
    up = np.minimum(vmax, np.maximum(C.stop_rate * (hi - q_arm), 0.0))
    dn = np.maximum(-vmax, np.minimum(C.stop_rate * (lo - q_arm), 0.0))
    rows = np.zeros(nj, dtype=np.int64)
    vals = np.zeros(nj)
    nr = 0
    m0 = A.shape[0]
    AA = A
    Winv_At = np.zeros((nv, m0))
    G = np.zeros((m0, m0))
    nu_dot = a0.copy()
    for _ in range(4):
        AA = np.zeros((m0 + nr, nv))
        _put(AA[:m0], A)
        cc = np.zeros(m0 + nr)
        _put(cc[:m0], c)
        for r in range(nr):
            AA[m0 + r, 6 + rows[r]] = 1.0
            cc[m0 + r] = vals[r]
        if C.inertia_metric:
            Winv_At = Minv @ AA.T
        else:
            Winv_At = np.ascontiguousarray((AA * Winv).T)
        S = AA @ Winv_At
        G = _spd_inverse(S)
        nu_dot = a0 + Winv_At @ (G @ (cc - AA @ a0))
        n_new = 0
        nr0 = nr
        for j in range(nj):
            taken = False
            for r in range(nr0):
                if rows[r] == j:
                    taken = True
            if taken:
                continue
            qn = qd[j] + h * nu_dot[6 + j]
            if qn > up[j] + 1e-9 or qn < dn[j] - 1e-9:
                rows[nr] = j
                vals[nr] = ((up[j] if qn > up[j] else dn[j]) - qd[j]) / h
                nr += 1
                n_new += 1
        if n_new == 0:
            break
    return nu_dot, AA, Winv_At, G, nr


@njit(cache=_CACHE)
def coupled_tick(C, S, smc, m, ts, log):
    """One tick of CoupledController (see uvms.control.coupled) on the TickMeasurement ``m`` and
    the estimated model's TaskState ``ts`` at it. Returns tau (nv); fills ``log`` with ref_x,
    ref_y, ref_z, f_n, f_des, force_active, delta, m_x_n, cmd_scale, cmd_scale_attitude,
    limited_joints (uvms.control.coupled.LOG_KEYS)."""
    t, q, v = m.t, m.q, m.v
    J, M_est, b = ts.J, ts.M, ts.b
    nv = v.shape[0]
    nj = nv - 6
    p_WE, v_WE, Jdot_v, R_WB, rpy, f_W = ee_quantities(ts, v, m.wrench_E)
    n = C.n_task
    p_ref, v_ref, a_ref = np.zeros(3), np.zeros(3), np.zeros(3)
    planned = S.planned[0] != 0.0  # the caller's planned references (uvms.control.planner) in S.ext
    if planned:
        _put(p_ref, S.ext[0:3])
        _put(v_ref, S.ext[3:6])
        _put(a_ref, S.ext[6:9])
    else:
        E = S.ee_path
        cycloid(E.p0, E.p1, E.T[0], E.t0[0], t, p_ref, v_ref, a_ref)
    f_n = max(0.0, -(n @ f_W))
    if np.linalg.norm(p_WE - C.goal) <= C.force_start_radius:
        smc_start_force(smc)
    force_on = smc.force_on[0] != 0.0
    M = _zoh_inertia(M_est, C.friction, C.period)
    Minv = np.linalg.inv(M)  # once per tick: the inverse metric and the applied acceleration
    # weighted generalised inverse of the task Jacobian and the task-space inertia it implies:
    # M(x) of the gain law k M(x)^-1 sigma, the whole UVMS's (~80-200 kg), for which Appendix B's
    # k gives poles of 0.3-0.7 1/s (the arm's own Lambda, 2-20 kg, would give 12-120 rad/s)
    Winv = 1.0 / C.weights
    JWJ = (J * Winv) @ J.T  # J# = W^-1 J^T (J W^-1 J^T)^-1
    J_pinv = np.ascontiguousarray((J * Winv).T) @ np.linalg.inv(JWJ)
    M_x = J_pinv.T @ M @ J_pinv
    B = np.linalg.inv(M_x)
    u_p = smc_position(C.smc, smc, p_ref - p_WE, v_ref - v_WE, B)
    u_f = smc_force(C.smc, smc, C.force_des, f_n)
    # Eq. 19: the position and force laws are both task accelerations, resolved together
    # (u_f inside M(x)[...]); the desired force itself is applied as a pure end-effector force
    # J^T F_des n (feed-forward: what holds the push against the object in steady state)
    a_x = a_ref + u_p + u_f
    m_n = (n @ M_x) @ n  # the gain law's task inertia along the normal (log)
    T_f = np.zeros(3)
    if force_on:
        # damping of the contact along the normal, as an acceleration (1/s): applied as a
        # force m_n c v_n through J^T, it acted on the light arm (the metric gives it the
        # fast corrections) with c h m_n / Lambda_n > 2 and the force oscillated at 5 Hz
        a_x = a_x - C.force_damping * (n @ v_WE) * n
        v_t = v_WE - n * (n @ v_WE)
        a_x = a_x - C.tangent_damping * v_t
        # the feed-forward rises along a cycloid step over force_rise_time: applied at once,
        # 50 N on the light arm throws the end-effector at the object and the elbow reaches
        # the drives' speed limit (0.75 rad/s against Ke = 1e3; 0.42 rad/s with a 1 s rise)
        if math.isnan(S.t_force[0]):
            S.t_force[0] = t
        T = C.force_rise_time
        x = (t - S.t_force[0]) / T if T > 0 else 1.0
        rise = 1.0 if x >= 1.0 else x - math.sin(2.0 * math.pi * x) / (2.0 * math.pi)
        T_f = C.force_des * rise * n
    JtF = J.T @ T_f
    Pa = C.passive
    n_p = Pa.shape[0]
    A = np.zeros((3 + n_p, nv))
    _put(A[:3], J)
    cvec = np.zeros(3 + n_p)
    _put(cvec[:3], a_x - Jdot_v)
    for r in range(n_p):
        _put(A[3 + r], M[Pa[r]])
        cvec[3 + r] = -b[Pa[r]] - JtF[Pa[r]]
    # nu_dot_0: the vehicle follows the end-effector's reference with the arm at its posture,
    # pitch levelled, yaw held, the arm pulled to its posture and away from its joint limits.
    #
    # Arm posture (cycloid to the working posture) and joint-limit repulsion, rad/s^2.
    #
    # A joint-space impedance (posture_kp in N m/rad, posture_kd in N m s/rad) turned into an
    # acceleration through the (zero-order-hold) joint inertia, so that the projection keeps
    # the end-effector task and the roll constraint exact. It must be a stiffness, not an
    # acceleration gain: pushing on the object with F compresses the arm and gives its
    # self-motion a negative stiffness of about F x (wrist-to-tip distance), ~10 N m/rad at
    # the wrist; an acceleration gain of 0.5 1/s^2 on the wrist's 0.2 kg m^2 is 0.1 N m/rad
    # and the wrist folds to and fro in contact (+-1 rad every 10 s). posture_kd stands for
    # the drives' friction, which feedback linearisation cancels.
    #
    # Roll is not actuated and is left to its own restoring moment and damping: acc[3] is set to the
    # roll acceleration the other accelerations produce (row 3 of the dynamics with no roll moment).
    # With the inertia metric this is automatic (the roll row's correction M^-1 M[:, 3] moves the roll
    # acceleration only); with the weights it keeps the projection from levelling roll with sway
    # accelerations of ~1 m/s^2 (the vehicle is a pendulum with 0.02 m metacentric height), far beyond
    # the thrusters. The integral of the vehicle's error: the arm takes the fast corrections (the
    # metric), so without it the buoyancy error (~13 N) would be held by a deflected arm (0.3 m, 0.9
    # rad of elbow); it is held while the command is scaled down (conditional integration).
    acc = np.zeros(nv)
    q_arm = q[7:]
    qd = v[6:]
    q_ref, qd_ref, qdd_ref = np.zeros(nj), np.zeros(nj), np.zeros(nj)
    if planned:
        _put(q_ref, S.ext[9 : 9 + nj])
        _put(qd_ref, S.ext[9 + nj : 9 + 2 * nj])
        _put(qdd_ref, S.ext[9 + 2 * nj : 9 + 3 * nj])
    else:
        P = S.posture_path
        cycloid(P.p0, P.p1, P.T[0], P.t0[0], t, q_ref, qd_ref, qdd_ref)
    J_a = np.ascontiguousarray(J[:, 6:])
    e_E = p_ref - p_WE
    if force_on:
        e_E = _remove_normal(C.smc.n, e_E)
    e_v = e_E - J_a @ (q_ref - q_arm)
    e_v_dot = v_ref - J_a @ qd_ref - R_WB @ v[:3].copy()
    if S.integrate[0] != 0.0:
        _put(S.int_ev, S.int_ev + e_v * C.period)
    _put(acc[:3], R_WB.T @ (a_ref + C.vehicle_kp * e_v + C.vehicle_kd * e_v_dot + C.vehicle_ki * S.int_ev))
    err = np.zeros(3)
    err[0] = 0.0 if C.roll_passive else rpy[0]
    err[1] = rpy[1]
    err[2] = wrap(rpy[2] - S.yaw0[0])
    _put(acc[3:6], -C.attitude_kp * (euler_rate_to_body(rpy) @ err) - C.attitude_kd * v[3:6])
    scale = C.posture_contact_scale if force_on else 1.0
    tau0 = -scale * C.posture_kp * (q_arm - q_ref) - C.posture_kd * (qd - qd_ref)
    tau0 += C.limit_kp * C.posture_kp * (np.maximum(C.posture_lo - q_arm, 0.0) - np.maximum(q_arm - C.posture_hi, 0.0))
    for j in range(nj):
        acc[6 + j] = qdd_ref[j] + tau0[j] / M[6 + j, 6 + j]
    a0 = acc
    for r in range(n_p):
        a0[Pa[r]] = 0.0
    if n_p == 1:  # passive axis (Nessie's roll, see _secondary)
        a0[Pa[0]] = (cvec[3] - M[Pa[0]] @ a0) / M[Pa[0], Pa[0]]
    elif n_p > 1:
        Mpp = np.zeros((n_p, n_p))
        rhs = np.zeros(n_p)
        for r in range(n_p):
            rhs[r] = cvec[3 + r] - M[Pa[r]] @ a0
            for c2 in range(n_p):
                Mpp[r, c2] = M[Pa[r], Pa[c2]]
        sol = np.linalg.inv(Mpp) @ rhs  # (at most 6x6, SPD) inv is compiled for this tick already; solve would
        # add its own ~2 s to every cold compilation, for a path only models with 2+ passive axes take
        for r in range(n_p):
            a0[Pa[r]] = sol[r]
    nu_dot, AA, Winv_At, G, n_lim = _coupled_solve(C, A, cvec, a0, M, Minv, Winv, m)
    bias = b + JtF
    tau = M @ nu_dot + bias
    for r in range(n_p):
        tau[Pa[r]] = 0.0
    # Keep the vehicle's generalised force inside the thrust limits, by priority.
    #
    # Clipping each axis separately breaks the feedback linearisation (a clipped heave with an
    # unclipped pitch moment tilts the vehicle, the arm then swings, ...). Instead the command
    # is split into parts that are scaled as a whole, the lowest priority first:
    #
    # 1. ``static``: restoring forces and the force feed-forward J^T F_des n, never scaled
    #    (what holds the push and the vehicle's weight; the feasible force, uvms feasible,
    #    keeps it inside the limits with a reserve);
    # 2. ``attitude``: the vehicle's pitch levelling and yaw hold, projected through the task
    #    (M times its share of nu_dot), scaled by ``s_att`` only if 3 alone does not fit;
    # 3. the rest: the end-effector's task (position, force correction, damping), the
    #    vehicle's reference following, the arm's posture and the velocity terms, scaled by
    #    ``s``, which keeps the direction of that whole-body acceleration: the task, the roll
    #    constraint and the null space stay consistent, only slower.
    # Whatever still exceeds the limits is clipped.
    a_att = np.zeros(nv)
    for r in range(C.attitude_axes.shape[0]):
        a_att[C.attitude_axes[r]] = a0[C.attitude_axes[r]]
    tau_att = M @ (a_att - Winv_At @ (G @ (AA @ a_att)))
    static = ts.g + JtF
    lim = C.force_limits
    rest = tau - static - tau_att
    s = _fit(static[:6] + tau_att[:6], rest[:6], lim)
    s_att = 1.0
    if s <= 0.0:
        s_att = _fit(static[:6], tau_att[:6], lim)
    if s < 1.0 or s_att < 1.0:
        tau = static + s_att * tau_att + s * rest
        for r in range(n_p):
            tau[Pa[r]] = 0.0
    for i in range(6):
        tau[i] = min(max(tau[i], -lim[i]), lim[i])
    for j in range(nj):
        tau[6 + j] = min(max(tau[6 + j], -C.effort_limit[j]), C.effort_limit[j])
    S.integrate[0] = 1.0 if s >= 1.0 else 0.0  # conditional integration of the vehicle's integral
    # anti-windup: what the model says the command achieves at the end-effector
    nu_dot_app = Minv @ (tau - bias)
    a_app = J @ nu_dot_app + Jdot_v
    smc_account(C.smc, smc, a_app - a_ref, a_x - a_ref - u_p)
    log[0], log[1], log[2] = p_ref[0], p_ref[1], p_ref[2]
    log[3] = f_n
    log[4] = C.force_des if force_on else 0.0
    log[5] = 1.0 if force_on else 0.0
    log[6] = smc.delta[0]
    log[7] = m_n
    log[8] = s
    log[9] = s_att
    log[10] = float(n_lim)
    return tau


# ============================================================================ decoupled
class PILIMParams(NamedTuple):
    """PILIM's gains per body axis (uvms.control.decoupled.PILIM)."""

    kpp: np.ndarray  # (6,)
    kpv: np.ndarray
    kiv: np.ndarray
    vmax: np.ndarray
    lim: np.ndarray  # vehicle_force_limits
    dt: float


class PILIMState(NamedTuple):
    """PILIM's state (uvms.control.decoupled.PILIM owns the arrays)."""

    integral: np.ndarray  # (6,) the velocity loop's integral
    sat: np.ndarray  # (6,) the last command
    step: np.ndarray  # (6,) the last integral step (PILIM.account may take it back)


class VehicleReference(NamedTuple):
    """What PILIM follows: a position, an attitude and a velocity fed forward (world frame)."""

    p_W: np.ndarray  # (3,) position, m
    rpy: np.ndarray  # (3,) roll, pitch, yaw, rad
    v_W: np.ndarray  # (3,) velocity, m/s


class VehiclePose(NamedTuple):
    """The vehicle's measured pose and twist as PILIM reads them."""

    p_WB: np.ndarray  # (3,)
    R_WB: np.ndarray  # (3, 3)
    rpy: np.ndarray  # (3,)
    nu: np.ndarray  # (6,) body-frame twist


@njit(cache=_CACHE)
def pilim_tick(G, P, ref, pose):
    """PILIM (paper Eq. 5, uvms.control.decoupled.PILIM): the vehicle's generalised force toward
    the VehicleReference ``ref`` from the VehiclePose ``pose``. Updates the PILIMState ``P``: its
    integral, this tick's command and integral step (for account)."""
    integral, last_sat, last_step = P.integral, P.sat, P.step
    p_des_W, att_des, v_ff_W = ref.p_W, ref.rpy, ref.v_W
    p_WB, R_WB, rpy, nu = pose.p_WB, pose.R_WB, pose.rpy, pose.nu
    e = np.zeros(6)
    _put(e[:3], R_WB.T @ (p_des_W - p_WB))
    d_att = np.zeros(3)
    d_att[0] = att_des[0] - rpy[0] if G.lim[3] > 0.0 else 0.0
    d_att[1] = att_des[1] - rpy[1]
    d_att[2] = wrap(att_des[2] - rpy[2])
    _put(e[3:], euler_rate_to_body(rpy) @ d_att)
    u = G.kpp * e
    u_ff = R_WB.T @ v_ff_W
    for k in range(3):
        u[k] += u_ff[k]
    u = np.minimum(np.maximum(u, -G.vmax), G.vmax)
    e_v = u - nu
    tau = G.kpv * e_v + G.kiv * integral
    sat = np.minimum(np.maximum(tau, -G.lim), G.lim)
    for i in range(6):
        free = sat[i] == tau[i] or np.sign(e_v[i]) != np.sign(tau[i])
        last_step[i] = e_v[i] * G.dt if free else 0.0
        integral[i] += last_step[i]
        if G.lim[i] <= 0.0:
            sat[i] = 0.0
    _put(last_sat, sat)
    return sat


class ArmParams(NamedTuple):
    """The decoupled strategy's arm controller (uvms.control.decoupled.DecoupledController._arm)."""

    smc: SMCParams
    n_task: np.ndarray  # (3,) the task's normal as given
    goal: np.ndarray
    period: float
    m_min: float
    dls_sigma: float
    dls_lambda: float
    friction: np.ndarray  # (nj,)
    posture_kp: np.ndarray  # (nj,) PostureLaw
    posture_kd: np.ndarray
    posture_lo: np.ndarray
    posture_hi: np.ndarray
    limit_kp: float
    speed_ratio: float
    limit_rate: float
    approach_margin: float
    approach_radius: float
    approach_rate: float
    force_damping: float
    lower: np.ndarray
    upper: np.ndarray
    velocity_limit: np.ndarray
    effort_limit: np.ndarray
    tangent_damping: float  # in contact: an acceleration -c v_t along the contact plane, 1/s


@njit(cache=_CACHE)
def discrete_inertia(Mm, friction, T):
    """M (T Phi^-1) of the arm's joint-space model M qdd + F qdot held over T (the decoupled
    strategy's feedback linearisation, exact over the control period: see
    DecoupledController._arm)."""
    # the symmetrising scale F^1/2; a joint without friction (a bare URDF, a model file that
    # names none) gets a floor, 1e-9 N m s/rad, far below any drive's, instead of dividing by 0
    # below: the map x / (1 - exp(-x)) is smooth at 0, so the result is that of F = 0 to round-off
    # (the scale's ratios f_c / f_r stay below ~1e5). Positive frictions are used as they are.
    n = friction.shape[0]
    f = np.empty(n)
    for i in range(n):
        f[i] = math.sqrt(max(friction[i], 1e-9))
    Minv = np.linalg.inv(Mm)
    S = np.empty((n, n))
    for r in range(n):
        for c in range(n):
            S[r, c] = f[r] * Minv[r, c] * f[c]
    lam, V = np.linalg.eigh(0.5 * (S + S.T))
    g = np.empty(n)
    for i in range(n):
        x = max(lam[i], 0.0) * T
        g[i] = x / -math.expm1(-max(x, 1e-12)) if x > 1e-6 else 1.0 + 0.5 * x
    X = (V * g) @ V.T
    for r in range(n):
        for c in range(n):
            X[r, c] = (1.0 / f[r]) * X[r, c] * f[c]
    return Mm @ X


class ArmInput(NamedTuple):
    """What the arm's tick follows: the end-effector's error, its rate and the reference's
    acceleration (world, 3,), the null-space posture (nj,), the force reference and the measured
    normal force, N, and whether the approach bound applies."""

    e: np.ndarray
    e_dot: np.ndarray
    a_ref: np.ndarray
    q_ref: np.ndarray
    f_ref: float
    f_n: float
    approach: bool


class ArmRates(NamedTuple):
    """What ``arm_rates`` leaves for ``arm_torque``: the joint rates for the next tick and their
    bounds, the joint acceleration, the sliding-mode commands, the task-space inertia and the
    discrete joint inertia (DecoupledState.rates keeps them while the caller corrects v)."""

    v: np.ndarray  # (nj,)
    lo: np.ndarray  # (nj,)
    hi: np.ndarray  # (nj,)
    qdd: np.ndarray  # (nj,)
    u_p: np.ndarray  # (3,)
    u_f: np.ndarray  # (3,)
    Lam: np.ndarray  # (3, 3)
    M_T: np.ndarray  # (nj, nj)


@njit(cache=_CACHE)
def arm_rates(A, S, q, v, J, M, ee, inp):
    """First half of the arm's tick: the sliding-mode task acceleration of the ArmInput ``inp``
    resolved in joint space with the null-space posture, and the joint rates for the next tick
    within the drives' speed limit and the joint limits, at (q, v) with the estimated J and M
    and the EndEffector ``ee``. (The arrays a kernel uses, not the whole TaskState: each array
    of a structure passed on is one more argument of the compiled call.) Returns
    (ArmRates, excess, smin): ``excess`` > 0 is the end-effector's approach velocity toward the
    object beyond its bound (its correction is a bounded least-squares problem, solved by the
    caller with SciPy); smin the arm Jacobian's smallest singular value."""
    p_WE, v_WE, Jdot_v = ee.p_WE, ee.v_WE, ee.Jdot_v
    e, e_dot, a_ref, q_ref, f_ref, f_n, approach = (
        inp.e,
        inp.e_dot,
        inp.a_ref,
        inp.q_ref,
        inp.f_ref,
        inp.f_n,
        inp.approach,
    )
    Jm = np.ascontiguousarray(J[:, 6:])
    Mm = np.ascontiguousarray(M[6:, 6:])
    qa = q[7:]
    qd = v[6:]
    U, sv, Vt = np.linalg.svd(Jm, full_matrices=False)
    smin = sv[-1]
    lam2 = A.dls_lambda**2 * max(0.0, 1.0 - (smin / A.dls_sigma) ** 2)
    J_pinv = np.ascontiguousarray(Vt.T) @ np.diag(sv / (sv**2 + lam2)) @ np.ascontiguousarray(U.T)
    Lam = np.ascontiguousarray(J_pinv.T) @ Mm @ J_pinv
    w, V = np.linalg.eigh(Lam)
    B = (V / np.maximum(w, A.m_min)) @ np.ascontiguousarray(V.T)
    u_p = smc_position(A.smc, S, e, e_dot, B)
    u_f = smc_force(A.smc, S, f_ref, f_n)
    M_T = discrete_inertia(Mm, A.friction, A.period)
    tau0 = -1.0 * A.posture_kp * (qa - q_ref) - A.posture_kd * (qd - 0.0)
    tau0 += A.limit_kp * A.posture_kp * (np.maximum(A.posture_lo - qa, 0.0) - np.maximum(qa - A.posture_hi, 0.0))
    qdd0 = tau0 / np.diag(M_T)
    a_x = a_ref + u_p - Jdot_v
    if S.force_on[0] != 0.0 and A.tangent_damping > 0.0:
        n = A.n_task
        a_x = a_x - A.tangent_damping * (v_WE - n * (n @ v_WE))
    qdd = J_pinv @ a_x + qdd0 - J_pinv @ (Jm @ qdd0)
    v_cmd = qd + A.period * qdd
    # the drives' speed limit (scaled as a whole), then the joint limits' velocity damper
    vmax = A.speed_ratio * A.velocity_limit
    r = np.max(np.abs(v_cmd) / vmax)
    if r > 1.0:
        v_cmd = v_cmd / r
    lo = np.maximum(A.limit_rate * (A.lower - qa), -vmax)
    hi = np.minimum(A.limit_rate * (A.upper - qa), vmax)
    lo = np.minimum(lo, hi)
    vn = np.minimum(np.maximum(v_cmd, lo), hi)
    excess = 0.0
    if approach and A.approach_margin > 0.0:
        n = A.n_task
        r_goal = A.goal - p_WE
        d = n @ r_goal
        if np.linalg.norm(r_goal - n * d) > A.approach_radius:
            v_vehicle = n @ (v_WE - Jm @ qd)
            bound = A.approach_rate * (d - A.approach_margin) - v_vehicle
            excess = n @ (Jm @ vn) - bound
    return ArmRates(vn, lo, hi, qdd, u_p, u_f, Lam, M_T), excess, smin


@njit(cache=_CACHE)
def arm_torque(A, S, v, J, b, v_WE, rates, f_ref):
    """Second half of the arm's tick, from its ArmRates ``rates`` (``rates.v`` the joint rates to
    reach): anti-windup for what the rate limits left of u_p, and the joint torques of the
    feedback linearisation exact over the control period (with the force feed-forward f_ref and
    the contact damping once force control is on)."""
    v_next, qdd, u_p, u_f, Lam, M_T = rates.v, rates.qdd, rates.u_p, rates.u_f, rates.Lam, rates.M_T
    Jm = np.ascontiguousarray(J[:, 6:])
    qd = v[6:]
    qdd_lim = (v_next - qd) / A.period
    smc_account(A.smc, S, u_p - Jm @ (qdd - qdd_lim), np.zeros(3))
    tau_m = b[6:] + M_T @ qdd_lim
    n = A.n_task
    m_n = (n @ Lam) @ n
    if S.force_on[0] != 0.0:
        T_f = f_ref * n + m_n * u_f - m_n * A.force_damping * (n @ v_WE) * n
        tau_m += np.ascontiguousarray(Jm.T) @ T_f
    return np.minimum(np.maximum(tau_m, -A.effort_limit), A.effort_limit), m_n


# ============================================================================ decoupled tick
# what decoupled_tick returns
TICK_DONE, TICK_SWITCH, TICK_REACH, TICK_APPROACH = range(4)


class DecoupledParams(NamedTuple):
    """Everything a decoupled tick needs that does not change during a run (uvms.control.decoupled)."""

    arm: ArmParams
    pilim: PILIMParams
    threshold: float  # Algorithm 1's L
    reachable: bool  # decomposition "reachable" (the caller runs the inverse kinematics)
    arm_length: float
    force_start_radius: float
    force_des: float
    force_ramp: float
    stall_time: float
    stall_error: float
    stop_decel: float
    p_BA: np.ndarray  # (3,) the arm's base point in the vehicle frame


class DecoupledState(NamedTuple):
    phase: np.ndarray  # (1,) Algorithm 1's phase: 0 the vehicle moves, 1 the arm has the task
    t_switch: np.ndarray  # (1,) when it switched, s (nan: not yet)
    t_force: np.ndarray  # (1,) when force control started, s (nan: not yet)
    stalled: np.ndarray  # (1,) 1: the arm got stuck and holds where it is
    t_stall: np.ndarray  # (1,) since when the end-effector is off its reference, s (nan: it is not)
    t_reach: np.ndarray  # (1,) the last reachability test, s (decomposition "reachable")
    use_ext: np.ndarray  # (1,) 1: the arm follows the external reference in ext
    planned: np.ndarray  # (1,) 1: both references are the caller's planned ones (ext, veh_ext)
    excess: np.ndarray  # (1,) TICK_APPROACH: the approach velocity beyond its bound, m/s
    f_ref: np.ndarray  # (1,) TICK_APPROACH: this tick's force reference, N
    finish: np.ndarray  # (1,) 1: the next call only finishes the arm's torques from ``rates``
    att_des: np.ndarray  # (3,) vehicle attitude reference
    vehicle_path: CycloidPath  # the vehicle's cycloid
    hold: np.ndarray  # (3,) the vehicle's position at the switch
    v_stop: np.ndarray  # (3,) its reference velocity then
    r_WE0: np.ndarray  # (3,) end-effector offset carried by the vehicle (phase 0)
    r_BE_hold: np.ndarray  # (3,) the arm's station in the vehicle frame (phase 0)
    q_hold: np.ndarray  # (nj,)
    ee_path: CycloidPath  # the end-effector's cycloid after the switch
    posture_path: CycloidPath  # the null-space posture's cycloid after the switch
    stall_p: np.ndarray  # (3,) where the arm got stuck
    stall_q: np.ndarray  # (nj,)
    pilim: PILIMState
    ext: np.ndarray  # (9 + nj,) p, v, a, q of an external arm reference (the joint-space path, the planned one)
    veh_ext: np.ndarray  # (9,) p, v, a of the vehicle's planned reference (world; ``planned``)
    p_WE: np.ndarray  # (3,) the end-effector at this tick (for the caller's switch)
    rates: ArmRates  # arm_rates' result, for TICK_APPROACH


@njit(cache=_CACHE)
def _force_ref(D, t_force, force_on, t):
    """Force reference: F_des, reached along a ramp of force_ramp s from the start of force
    control. A step of F_des on the arm's joints would spring the arm into the object, and
    its reaction push the vehicle back faster than PILIM's integral can build up the
    thrust; the arm, following the receding vehicle, would then exceed its joint-speed limit
    on soft objects (ours)."""
    if force_on == 0.0:
        return 0.0
    T = D.force_ramp
    x = 1.0 if T <= 0.0 else min(1.0, (t - t_force) / T)
    return D.force_des * x


@njit(cache=_CACHE)
def decoupled_tick(D, S, smc, m, ts, tau, log):
    """One tick of DecoupledController (see uvms.control.decoupled) on the TickMeasurement ``m``
    and the estimated model's TaskState ``ts`` at it, into ``tau``; ``log`` gets
    ref_x, ref_y, ref_z, f_n, f_des, force_active, phase, distance_to_goal, arm_stalled,
    sigma_min, m_x_n, delta (uvms.control.decoupled.LOG_KEYS). Returns TICK_DONE, or what the
    caller must do first (nothing is changed then but ``S.p_WE``): TICK_SWITCH (Algorithm 1's
    switch), TICK_REACH (the reachability test is due), or TICK_APPROACH (the approach bound
    binds: the vehicle's command is in ``tau``, the arm's rates in ``S.rates`` for the
    caller's bounded least-squares correction, which it writes into ``S.rates.v``, sets
    ``S.finish[0]`` and calls the tick again with the same arguments: that call only finishes
    the arm's torques, arm_torque from ``S.rates``, and returns TICK_DONE. Finishing here
    rather than through arm_torque's own entry point spares the run loading that entry from the
    cache when the bound first binds, mid-run (~25-40 ms))."""
    A = D.arm
    t, q, v, J = m.t, m.q, m.v, ts.J
    nj = v.shape[0] - 6
    ee = ee_quantities(ts, v, m.wrench_E)
    p_WE, v_WE, R_WB, rpy, f_W = ee.p_WE, ee.v_WE, ee.R_WB, ee.rpy, ee.f_W
    if S.finish[0] != 0.0:  # the second call of a TICK_APPROACH: the arm's torques from the corrected rates
        S.finish[0] = 0.0
        tau_m, m_n = arm_torque(A, smc, v, J, ts.b, v_WE, S.rates, S.f_ref[0])
        log[10] = m_n
        _put(tau[6:], tau_m)
        return TICK_DONE
    _put(S.p_WE, p_WE)
    n, goal = A.n_task, A.goal
    f_n = max(0.0, -(n @ f_W))
    p_WA = ts.pw[0] + R_WB @ D.p_BA
    d = np.linalg.norm(goal - p_WA)
    phase = S.phase[0]
    if phase == 0.0:  # Algorithm 1, one-way (or the reachability test, twice a second in range)
        if not D.reachable:
            if d < D.threshold:
                return TICK_SWITCH
        elif not (d > D.arm_length + 0.3 or d > 0.95 * D.arm_length or t - S.t_reach[0] < 0.5):
            return TICK_REACH
    # Vehicle reference: the cycloid in phase 0; in phase 1 the station-keeping point.
    #
    # At the switch the vehicle is still moving along its cycloid (at up to 2 |Delta| / t_f).
    # Rather than a step of the reference to the position at the switch (a hard stop that the
    # thrusters cannot follow and that rocks the vehicle while the arm starts), the reference
    # brakes to rest along its current direction at the constant deceleration
    # ``pilim.stop_decel``: the short overlap after the switch. It also brings the arm base
    # v^2 / (2 a) closer to the goal than the switch point, which at L = arm length is the
    # arm's full reach (ours; stop_decel = 0 is the literal Algorithm 1, x_des_v = x_v at the
    # switch).
    p_ref_v, v_ref_v, a_ref_v = np.zeros(3), np.zeros(3), np.zeros(3)
    planned = S.planned[0] != 0.0  # (uvms.control.planner: one phase, both references planned)
    if phase == 0.0:
        V = S.vehicle_path
        cycloid(V.p0, V.p1, V.T[0], V.t0[0], t, p_ref_v, v_ref_v, a_ref_v)
    elif planned:
        _put(p_ref_v, S.veh_ext[0:3])
        _put(v_ref_v, S.veh_ext[3:6])
        _put(a_ref_v, S.veh_ext[6:9])
    else:
        a = D.stop_decel
        speed = np.linalg.norm(S.v_stop)
        if a <= 0.0 or speed == 0.0:
            _put(p_ref_v, S.hold)
        else:
            u = S.v_stop / speed
            t_stop = speed / a
            tau_s = min(t - S.t_switch[0], t_stop)
            _put(p_ref_v, S.hold + u * (speed * tau_s - 0.5 * a * tau_s**2))
            if tau_s < t_stop:
                _put(v_ref_v, u * (speed - a * tau_s))
                _put(a_ref_v, -u * a)
    _put(
        tau[:6],
        pilim_tick(
            D.pilim,
            S.pilim,
            VehicleReference(p_ref_v, S.att_des, v_ref_v),
            VehiclePose(q[:3].copy(), R_WB, rpy, v[:6].copy()),
        ),
    )
    qa = q[7:]
    if phase == 0.0:
        # arm station keeping: hold the end-effector where it is in the vehicle frame
        r_BE = R_WB.T @ (p_WE - q[:3])
        e = R_WB @ (S.r_BE_hold - r_BE)
        e_dot = -(np.ascontiguousarray(J[:, 6:]) @ v[6:].copy())
        a_arm = np.zeros(3)
        q_ref = S.q_hold.copy()
        p_ref = p_ref_v + S.r_WE0
        approach = False
    else:
        # the arm's cycloid (or the caller's joint-space path) plus the vehicle reference's
        # displacement since the switch
        p_ref, v_ref, a_ref = np.zeros(3), np.zeros(3), np.zeros(3)
        q_ref = np.zeros(nj)
        if S.use_ext[0] != 0.0:
            _put(p_ref, S.ext[0:3])
            _put(v_ref, S.ext[3:6])
            _put(a_ref, S.ext[6:9])
            _put(q_ref, S.ext[9:])
        else:
            E = S.ee_path
            cycloid(E.p0, E.p1, E.T[0], E.t0[0], t, p_ref, v_ref, a_ref)
            qd_ref, qdd_ref = np.zeros(nj), np.zeros(nj)
            P = S.posture_path
            cycloid(P.p0, P.p1, P.T[0], P.t0[0], t, q_ref, qd_ref, qdd_ref)
        if not planned:  # (the planned end-effector reference is the whole UVMS's already)
            p_ref = p_ref + (p_ref_v - S.hold)
            v_ref = v_ref + v_ref_v
            a_ref = a_ref + a_ref_v
        if np.linalg.norm(p_WE - goal) <= D.force_start_radius:
            if smc.force_on[0] == 0.0:
                S.t_force[0] = t
            smc_start_force(smc)
        if smc.force_on[0] == 0.0 and S.stalled[0] == 0.0 and D.stall_time > 0.0:
            # Stall detection (ours): when the end-effector has been farther than stall_error from
            # its reference for stall_time, the arm cannot follow it (its joints are at their limits,
            # or the approach bound holds it: a threshold L too small for the goal, paper Sec. 5,
            # Figs. 13-14). The arm then holds where it is, joints and end-effector, and the task has
            # failed. Without this, an arm held at its limits with a large error sits on an unstable
            # equilibrium: after tens of seconds it swings out sideways on the shoulder yaw, at a time
            # set by round-off.
            if np.linalg.norm(p_ref - p_WE) <= D.stall_error:
                S.t_stall[0] = np.nan
            elif math.isnan(S.t_stall[0]):
                S.t_stall[0] = t
            elif t - S.t_stall[0] >= D.stall_time:
                S.stalled[0] = 1.0
                _put(S.stall_p, p_WE)
                _put(S.stall_q, qa)
                smc_reset(smc)
        if S.stalled[0] != 0.0:  # the arm cannot reach: it holds where it got stuck
            e = S.stall_p - p_WE
            e_dot = -v_WE
            a_arm = np.zeros(3)
            q_ref = S.stall_q.copy()
        else:
            e = p_ref - p_WE
            e_dot = v_ref - v_WE
            a_arm = a_ref
        approach = smc.force_on[0] == 0.0
    f_ref = _force_ref(D, S.t_force[0], smc.force_on[0], t)
    # the arm: its rates, then (unless the approach bound binds: the caller corrects them first)
    # its torques
    rates, excess, smin = arm_rates(A, smc, q, v, J, ts.M, ee, ArmInput(e, e_dot, a_arm, q_ref, f_ref, f_n, approach))
    done = not excess > 0.0
    tau_m, m_n = tau[6:], 0.0
    if done:
        tau_m, m_n = arm_torque(A, smc, v, J, ts.b, v_WE, rates, f_ref)
    force_on = smc.force_on[0] != 0.0
    log[0], log[1], log[2] = p_ref[0], p_ref[1], p_ref[2]
    log[3] = f_n
    log[4] = f_ref if force_on else 0.0
    log[5] = 1.0 if force_on else 0.0
    log[6] = phase
    log[7] = d
    log[8] = S.stalled[0]
    log[9] = smin
    log[11] = smc.delta[0]
    if not done:
        R = S.rates
        _put(R.v, rates.v)
        _put(R.lo, rates.lo)
        _put(R.hi, rates.hi)
        _put(R.qdd, rates.qdd)
        _put(R.u_p, rates.u_p)
        _put(R.u_f, rates.u_f)
        _put(R.Lam, rates.Lam)
        _put(R.M_T, rates.M_T)
        S.excess[0] = excess
        S.f_ref[0] = f_ref
        return TICK_APPROACH
    log[10] = m_n
    _put(tau[6:], tau_m)
    return TICK_DONE


# ============================================================================ warm-up
def _z(*shape, dtype=float):
    return np.zeros(shape, dtype=dtype)


def example_args(strategy: str, nv: int = 12, nb: int = 7) -> dict:
    """Arguments of the types the controllers pass to their kernels (``{kernel name: args}``): the
    ones they call from Python, and the large ones these call (compiled first, in parallel:
    WARM_STAGES), for compiling them without a model (``warm``): shapes do not matter to numba, types do, and
    tests/test_control_kernels.py checks these are the types of a real run."""
    nj = nv - 6
    smc = SMCParams(
        k=_z(3),
        c1=_z(3),
        c2=_z(3),
        rho1=_z(3),
        phi_s=1.0,
        rho2=1.0,
        c3=1.0,
        phi_f=1.0,
        n=_z(3),
        yield_normal=True,
        dt=0.1,
    )
    S = new_smc_state()
    q, v, J, M = _z(nv + 1), _z(nv), _z(3, nv), _z(nv, nv)
    m = TickMeasurement(t=0.0, q=q, v=v, wrench_E=_z(6))
    ts = TaskState(
        J=J, Jn=J, M=M, b=v, g=v, h=1e-4, R_ee=_z(3, 3), p_ee=_z(3), Rw=_z(nb, 3, 3), pw=_z(nb, 3), ee_body=1
    )
    out: dict[str, tuple[object, ...]] = {}  # kernel name -> its arguments
    if strategy == "coupled":
        C = CoupledParams(
            smc=smc,
            n_task=_z(3),
            goal=_z(3),
            force_des=1.0,
            force_start_radius=1.0,
            period=0.1,
            weights=_z(nv),
            inertia_metric=True,
            friction=_z(nj),
            force_damping=1.0,
            tangent_damping=1.0,
            force_rise_time=1.0,
            vehicle_kp=1.0,
            vehicle_kd=1.0,
            vehicle_ki=1.0,
            attitude_kp=1.0,
            attitude_kd=1.0,
            posture_contact_scale=1.0,
            speed_ratio=1.0,
            stop_margin=1.0,
            stop_rate=1.0,
            posture_kp=_z(nj),
            posture_kd=_z(nj),
            posture_lo=_z(nj),
            posture_hi=_z(nj),
            limit_kp=1.0,
            lower=_z(nj),
            upper=_z(nj),
            velocity_limit=_z(nj),
            effort_limit=_z(nj),
            force_limits=_z(6),
            passive=_z(1, dtype=np.int64),
            attitude_axes=_z(2, dtype=np.int64),
            roll_passive=True,
        )
        st = CoupledState(
            ee_path=new_path(_z(3), _z(3), 1.0, 0.0),
            posture_path=new_path(_z(nj), _z(nj), 1.0, 0.0),
            int_ev=_z(3),
            yaw0=_one(),
            t_force=_one(),
            integrate=_one(),
            planned=_one(),
            ext=_z(9 + 3 * nj),
        )
        F = np.asfortranarray(_z(3, 3))  # numba's np.linalg.inv gives Fortran order
        x3, xj = _z(3), _z(nj)
        out.update(
            _coupled_solve=(C, _z(4, nv), _z(4), v, M, np.asfortranarray(M), v, m),
            smc_position=(smc, S, x3, x3, F),
            smc_force=(smc, S, 1.0, 1.0),
            smc_account=(smc, S, x3, x3),
            ee_quantities=(ts, v, _z(6)),
        )
        out["coupled_tick"] = (C, st, S, m, ts, _z(11))
    elif strategy == "decoupled":
        G = PILIMParams(kpp=_z(6), kpv=_z(6), kiv=_z(6), vmax=_z(6), lim=_z(6), dt=0.1)
        A = ArmParams(
            smc=smc,
            n_task=_z(3),
            goal=_z(3),
            period=0.1,
            m_min=1.0,
            dls_sigma=1.0,
            dls_lambda=1.0,
            friction=_z(nj),
            posture_kp=_z(nj),
            posture_kd=_z(nj),
            posture_lo=_z(nj),
            posture_hi=_z(nj),
            limit_kp=1.0,
            speed_ratio=1.0,
            limit_rate=1.0,
            approach_margin=1.0,
            approach_radius=1.0,
            approach_rate=1.0,
            force_damping=1.0,
            lower=_z(nj),
            upper=_z(nj),
            velocity_limit=_z(nj),
            effort_limit=_z(nj),
            tangent_damping=1.0,
        )
        x3, xj = _z(3), _z(nj)
        out.update(
            smc_reset=(S,),
            smc_start_force=(S,),
            ee_quantities=(ts, v, _z(6)),
            cycloid=(x3, x3, 1.0, 1.0, 1.0, x3, x3, x3),
            pilim_tick=(
                G,
                PILIMState(_z(6), _z(6), _z(6)),
                VehicleReference(x3, x3, x3),
                VehiclePose(x3, _z(3, 3), x3, _z(6)),
            ),
        )
        D = DecoupledParams(
            arm=A,
            pilim=G,
            threshold=1.0,
            reachable=False,
            arm_length=1.0,
            force_start_radius=1.0,
            force_des=1.0,
            force_ramp=1.0,
            stall_time=1.0,
            stall_error=1.0,
            stop_decel=1.0,
            p_BA=x3,
        )
        rates = ArmRates(v=xj, lo=xj, hi=xj, qdd=xj, u_p=x3, u_f=x3, Lam=_z(3, 3), M_T=_z(nj, nj))
        St = DecoupledState(
            phase=_one(),
            t_switch=_one(),
            t_force=_one(),
            stalled=_one(),
            t_stall=_one(),
            t_reach=_one(),
            use_ext=_one(),
            planned=_one(),
            excess=_one(),
            f_ref=_one(),
            finish=_one(),
            att_des=x3,
            vehicle_path=new_path(x3, x3, 1.0, 0.0),
            hold=x3,
            v_stop=x3,
            r_WE0=x3,
            r_BE_hold=x3,
            q_hold=xj,
            ee_path=new_path(x3, x3, 1.0, 0.0),
            posture_path=new_path(xj, xj, 1.0, 0.0),
            stall_p=x3,
            stall_q=xj,
            pilim=PILIMState(_z(6), _z(6), _z(6)),
            ext=_z(9 + nj),
            veh_ext=_z(9),
            p_WE=x3,
            rates=rates,
        )
        ee = EndEffector(p_WE=x3, v_WE=x3, Jdot_v=x3, R_WB=_z(3, 3), rpy=x3, f_W=x3)
        out["arm_torque"] = (A, S, v, J, v, x3, rates, 1.0)
        inp = ArmInput(e=x3, e_dot=x3, a_ref=x3, q_ref=xj, f_ref=1.0, f_n=1.0, approach=True)
        out["arm_rates"] = (A, S, q, v, J, M, ee, inp)
        out["decoupled_tick"] = (D, St, S, m, ts, v, _z(12))
    else:
        raise ValueError(f"strategy: expected 'coupled' or 'decoupled', got {strategy!r}")
    return out


# the order a parallel warm-up compiles a strategy's kernels in (uvms.cli.common.compile_notice): the
# groups of a stage in processes of their own at once, the next stage once they are all cached
# (a caller loads its callees from the cache, then compiles only its own code). CPU seconds of
# each on a quiet 2-core machine: coupled 3.5 + 2, then 7; decoupled 8 + 1, then 4.
WARM_STAGES = {
    "coupled": (
        (("_coupled_solve",), ("smc_position", "smc_force", "smc_account", "ee_quantities")),
        (("coupled_tick",),),
    ),
    "decoupled": (
        (("arm_torque", "arm_rates"), ("pilim_tick", "cycloid", "ee_quantities", "smc_reset", "smc_start_force")),
        (("decoupled_tick",),),
    ),
}
# Below 4 cores each strategy compiles in one process, in this order: the kernels both strategies
# call with the same types (smc_account, smc_force, ee_quantities and their helpers) first in the
# coupled process, in the order the decoupled one needs them, and late in the decoupled one, after
# what only it calls, so that it loads them from the cache the coupled one has written by then
# instead of compiling them a second time. (smc_position is not shared: the strategies pass it
# matrices of different layouts.) Measured, a first command's layout: with smc_account third in the
# coupled process, the decoupled one reached it first and compiled it too.
WARM_ORDER_FEW_CORES = {
    "coupled": ("smc_account", "smc_force", "ee_quantities", "smc_position", "_coupled_solve", "coupled_tick"),
    "decoupled": (
        "pilim_tick",
        "cycloid",
        "smc_reset",
        "smc_start_force",
        "arm_rates",
        "arm_torque",
        "ee_quantities",
        "decoupled_tick",
    ),
}


def warm(strategy: str, names=None) -> list[str]:
    """Compile (or load) the kernels ``names`` of a built-in ``strategy`` (default: all of them, in
    WARM_STAGES order) by their argument types alone (no model, no dynamics kernel): what a
    parallel warm-up runs in processes of its own while another compiles the dynamics. Returns
    the kernels' names."""
    from numba import typeof

    args = example_args(strategy)
    if names is None:
        names = [n for stage in WARM_STAGES[strategy] for group in stage for n in group]
    done = []
    for name in names:
        globals()[name].compile(tuple(typeof(a) for a in args[name]))
        done.append(name)
    return done
