"""The NumPy implementation of the built-in controllers, as it was before their ticks were
compiled (uvms 0.x, git history of src/uvms/control/{sliding,coupled,decoupled}.py; docstrings
left out, see those modules). tests/test_control_kernels.py feeds the same measurements to these
and to the compiled controllers and checks that they command the same forces: an independent
implementation of the same laws (NumPy linear algebra on whole arrays against numba loops).

The coupled reference subclasses the shipped controller for its construction and overrides its
tick; the decoupled one is whole (its phase logic, Algorithm 1's switch, stall detection and
the references, is compiled in the shipped one too).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import lsq_linear

from uvms.control import coupled, decoupled
from uvms.control.gains import sized_pilim
from uvms.control.posture import PostureLaw
from uvms.control.reach import arm_ik
from uvms.control.task import tangent_basis
from uvms.control.trajectory import Cycloid
from uvms.dynamics import kernels as K


def _restoring(view, q):
    g = np.zeros(view.model.nv)
    K.kinematics(view.data.P, view.data.W, q)
    K.rnea(view.data.P, view.data.W, q, np.zeros(view.model.nv), np.zeros(view.model.nv), np.zeros(6), g)
    return g


def euler_rate_to_body(rpy: np.ndarray) -> np.ndarray:
    phi, theta = (rpy[0], rpy[1])
    cf, sf, ct, st = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta))
    return np.array([[1.0, 0.0, -st], [0.0, cf, ct * sf], [0.0, -sf, ct * cf]])


def sigmoid(x, width):
    return np.tanh(np.asarray(x) / width)


class ParallelSMC:
    def __init__(self, gains, dt: float, normal=(1.0, 0.0, 0.0), normal_priority: str = "force"):
        if normal_priority not in ("force", "position"):
            raise ValueError(f"normal_priority: expected 'force' or 'position', got {normal_priority!r}")
        self.g = gains
        self.dt = dt
        self.n = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
        self.normal_priority = normal_priority
        self.k = np.array(gains.k)
        self.c1 = np.array(gains.c1)
        self.c2 = np.array(gains.c2)
        self.rho1 = np.array(gains.rho1)
        self.reset()

    def reset(self):
        self.int_e = np.zeros(3)
        self.z = None
        self.int_ef = 0.0
        self.force_on = False
        self.last = {}
        self._step = None

    def start_force(self):
        if not self.force_on:
            self.force_on = True
            self.int_ef = 0.0

    def position(self, e, e_dot, B, G) -> np.ndarray:
        e = np.array(e, dtype=float)
        e_dot = np.array(e_dot, dtype=float)
        n = self.n
        yield_normal = self.force_on and self.normal_priority == "force"
        if yield_normal:
            e = e - n * (n @ e)
            self.int_e = self.int_e - n * (n @ self.int_e)
        sigma = e_dot + self.c1 * e + self.c2 * self.int_e
        u1 = self.k * (B @ sigma)
        if self.z is None:
            self.z = sigma.copy()
        s = sigma - self.z
        u2 = self.rho1 * sigmoid(s, self.g.phi_s)
        if yield_normal:
            u2 = u2 - n * (n @ u2)
            s = s - n * (n @ s)
        self.int_e = self.int_e + e * self.dt
        z_dot = -(G @ u1) + self.c1 * e_dot + self.c2 * e
        self.z = self.z + z_dot * self.dt
        if yield_normal:
            self.z = self.z - n * (n @ (self.z - sigma))
        self.last = {"sigma": sigma, "s": s}
        self._step = dict(e=e, u=u1 + u2, sigma=sigma, yield_normal=yield_normal)
        return u1 + u2

    def account(self, u_applied, u_known=None):
        st = self._step
        if st is None or self.z is None:
            return
        u_applied = np.asarray(u_applied, dtype=float)
        known = np.zeros(3) if u_known is None else np.asarray(u_known, dtype=float)
        self.z = self.z - (u_applied - st["u"]) * self.dt
        short = st["u"] + known - u_applied
        if st["yield_normal"]:
            n = self.n
            short = short - n * (n @ short)
            self.z = self.z - n * (n @ (self.z - st["sigma"]))
        step = st["e"] * self.dt
        self.int_e = self.int_e - np.where((short * step > 0.0) & (np.abs(short) > 1e-09), step, 0.0)
        self._step = None

    def force(self, f_des: float, f_meas: float) -> np.ndarray:
        if not self.force_on:
            return np.zeros(3)
        e_f = f_des - f_meas
        delta = self.g.c3 * e_f + self.int_ef
        sat = float(sigmoid(delta, self.g.phi_f))
        if not (abs(sat) > 0.99 and np.sign(e_f) == np.sign(sat)):
            self.int_ef += e_f * self.dt
        self.last["delta"] = delta
        return self.g.rho2 * sat * self.n


class CoupledController(coupled.CoupledController):
    def __init__(self, est_model, task, gains, period: float, normal_priority: str = "force", posture=None):
        super().__init__(est_model, task, gains, period, normal_priority=normal_priority, posture=posture)
        self.smc = ParallelSMC(gains.smc, period, task.normal_W, normal_priority)
        self.weights = self.params.weights
        self.friction = self.params.friction
        self._joint_idx = 6 + np.arange(est_model.nj)
        self.posture_law = PostureLaw(est_model, gains.null)
        self.passive = [int(i) for i in self.params.passive]
        self.attitude_axes = [int(i) for i in self.params.attitude_axes]

    def reset(self, meas):
        s = self.view.snapshot(meas.q, meas.v, meas.wrench_E)
        self.smc.reset()
        self.t0 = meas.t
        self.traj = Cycloid(s.p_WE.copy(), np.asarray(self.task.goal_W, dtype=float), self.task.trajectory_time, meas.t)
        self.yaw0 = s.rpy[2]
        self.int_ev = np.zeros(3)
        self._t_force = None
        self._integrate = True
        q_arm0 = meas.q[7:].copy()
        target = q_arm0 if self.posture is None else self.posture
        self.posture_traj = Cycloid(q_arm0, target, self.task.arm_trajectory_time, meas.t)

    def _zoh_inertia(self, M: np.ndarray) -> np.ndarray:
        h = self.period
        Mh = M.copy()
        idx = self._joint_idx
        I = M[idx, idx]
        bh = self.friction * h
        x = bh / I
        Mh[idx, idx] = np.where(x > 1e-09, bh / -np.expm1(-np.maximum(x, 1e-300)), I)
        return Mh

    def _secondary(self, meas, s, ref, M) -> np.ndarray:
        g = self.gains.null
        m = self.model
        v = meas.v
        p_ref, v_ref, a_ref = ref
        acc = np.zeros(m.nv)
        q_ref, qd_ref, _ = self.posture_traj(meas.t)
        J_a = s.J[:, 6:]
        e_E = p_ref - s.p_WE
        if self.smc.force_on:
            n = self.smc.n
            e_E = e_E - n * (n @ e_E)
        e_v = e_E - J_a @ (q_ref - meas.q[7:])
        e_v_dot = v_ref - J_a @ qd_ref - s.R_WB @ v[:3]
        if self._integrate:
            self.int_ev = self.int_ev + e_v * self.period
        acc[:3] = s.R_WB.T @ (a_ref + g.vehicle_kp * e_v + g.vehicle_kd * e_v_dot + g.vehicle_ki * self.int_ev)
        err = np.array([s.rpy[0] if 3 not in self.passive else 0.0, s.rpy[1], _wrap(s.rpy[2] - self.yaw0)])
        acc[3:6] = -g.attitude_kp * (euler_rate_to_body(s.rpy) @ err) - g.attitude_kd * v[3:6]
        acc[6:] = self._posture_acc(meas, M)
        return acc

    def _posture_acc(self, meas, M) -> np.ndarray:
        g = self.gains.null
        q_ref, qd_ref, qdd_ref = self.posture_traj(meas.t)
        tau = self.posture_law(
            meas.q[7:], meas.v[6:], q_ref, qd_ref, g.posture_contact_scale if self.smc.force_on else 1.0
        )
        return qdd_ref + tau / np.diag(M)[6:]

    def __call__(self, meas) -> np.ndarray:
        m = self.model
        s = self.view.snapshot(meas.q, meas.v, meas.wrench_E)
        n = np.asarray(self.task.normal_W, dtype=float)
        p_ref, v_ref, a_ref = self.traj(meas.t)
        f_n = max(0.0, -float(n @ s.f_W))
        if np.linalg.norm(s.p_WE - self.task.goal_W) <= self.task.force_start_radius:
            self.smc.start_force()
        M = self._zoh_inertia(s.M)
        self._Minv = np.linalg.inv(M)
        Winv = 1.0 / self.weights
        JWJ = s.J * Winv @ s.J.T
        J_pinv = Winv[:, None] * s.J.T @ np.linalg.inv(JWJ)
        M_x = J_pinv.T @ M @ J_pinv
        B = np.linalg.inv(M_x)
        u_p = self.smc.position(p_ref - s.p_WE, v_ref - s.v_WE, B, np.eye(3))
        u_f = self.smc.force(self.task.force_des, f_n)
        a_x = a_ref + u_p + u_f
        m_n = float(n @ M_x @ n)
        if self.smc.force_on:
            a_x = a_x - self.gains.smc.force_damping * (n @ s.v_WE) * n
            v_t = s.v_WE - n * (n @ s.v_WE)
            a_x = a_x - self.gains.smc.tangent_damping * v_t
            T_f = self.task.force_des * self._rise(meas.t) * n
        else:
            T_f = np.zeros(3)
        JtF = s.J.T @ T_f
        P = self.passive
        A = np.vstack([s.J, M[P, :]])
        c = np.concatenate([a_x - s.Jdot_v, -s.b[P] - JtF[P]])
        a0 = self._secondary(meas, s, (p_ref, v_ref, a_ref), M)
        a0[P] = 0.0
        if len(P) == 1:
            a0[P[0]] = (c[3] - M[P[0]] @ a0) / M[P[0], P[0]]
        elif P:
            a0[P] = np.linalg.solve(M[np.ix_(P, P)], c[3:] - M[P] @ a0)
        nu_dot = self._solve(A, c, a0, M, Winv, meas)
        bias = s.b + JtF
        tau = M @ nu_dot + bias
        tau[P] = 0.0
        g_q = _restoring(self.view, meas.q)
        a_att = np.zeros(m.nv)
        a_att[self.attitude_axes] = a0[self.attitude_axes]
        tau_att = M @ self._project(a_att)
        tau, scale, scale_att = self._limit(tau, g_q + JtF, tau_att)
        self._integrate = scale >= 1.0
        nu_dot_app = self._Minv @ (tau - bias)
        a_app = s.J @ nu_dot_app + s.Jdot_v
        self.smc.account(a_app - a_ref, u_known=a_x - a_ref - u_p)
        self._log = {
            "ref_x": p_ref[0],
            "ref_y": p_ref[1],
            "ref_z": p_ref[2],
            "f_n": f_n,
            "f_des": self.task.force_des if self.smc.force_on else 0.0,
            "force_active": float(self.smc.force_on),
            "phase": 2.0,
            "delta": float(self.smc.last.get("delta", 0.0)),
            "m_x_n": m_n,
            "cmd_scale": scale,
            "cmd_scale_attitude": scale_att,
            "limited_joints": float(self._limited_joints),
        }
        return tau

    def _solve(self, A, c, a0, M, Winv, meas) -> np.ndarray:
        g = self.gains.null
        m = self.model
        h = self.period
        q, qd = (meas.q[7:], meas.v[6:])
        vmax = g.speed_ratio * np.asarray(m.velocity_limit, dtype=float)
        lo, hi = (m.lower + g.stop_margin, m.upper - g.stop_margin)
        up = np.minimum(vmax, np.maximum(g.stop_rate * (hi - q), 0.0))
        dn = np.maximum(-vmax, np.minimum(g.stop_rate * (lo - q), 0.0))
        rows, vals = ([], [])
        for _ in range(4):
            AA = np.vstack([A] + [np.eye(m.nv)[6 + j][None] for j in rows]) if rows else A
            cc = np.concatenate([c, vals]) if rows else c
            if self.gains.coupled.metric == "inertia":
                Winv_At = self._Minv @ AA.T
            else:
                Winv_At = Winv[:, None] * AA.T
            S = AA @ Winv_At
            try:
                G = np.linalg.inv(S)
                if not np.all(np.isfinite(G)) or np.linalg.norm(G, 1) * np.linalg.norm(S, 1) > 10000000000.0:
                    raise np.linalg.LinAlgError
            except np.linalg.LinAlgError:
                G = np.linalg.pinv(S, rcond=1e-10)
            nu_dot = a0 + Winv_At @ (G @ (cc - AA @ a0))
            qd_next = qd + h * nu_dot[6:]
            new = [
                j
                for j in range(m.nv - 6)
                if j not in rows and (qd_next[j] > up[j] + 1e-09 or qd_next[j] < dn[j] - 1e-09)
            ]
            if not new:
                break
            for j in new:
                rows.append(j)
                vals.append(((up[j] if qd_next[j] > up[j] else dn[j]) - qd[j]) / h)
        self._limited_joints = len(rows)
        self._proj = (AA, Winv_At, G)
        return nu_dot

    def _project(self, a: np.ndarray) -> np.ndarray:
        AA, Winv_At, G = self._proj
        return a - Winv_At @ (G @ (AA @ a))

    def _rise(self, t: float) -> float:
        if self._t_force is None:
            self._t_force = t
        T = self.gains.smc.force_rise_time
        x = (t - self._t_force) / T if T > 0 else 1.0
        return 1.0 if x >= 1.0 else x - math.sin(2.0 * math.pi * x) / (2.0 * math.pi)

    def _limit(self, tau: np.ndarray, static: np.ndarray, attitude: np.ndarray) -> tuple[np.ndarray, float, float]:
        m = self.model
        lim = np.asarray(m.vehicle_force_limits, dtype=float)
        rest = tau - static - attitude
        s = _fit(static[:6] + attitude[:6], rest[:6], lim)
        s_att = 1.0
        if s <= 0.0:
            s_att = _fit(static[:6], attitude[:6], lim)
        if s < 1.0 or s_att < 1.0:
            tau = static + s_att * attitude + s * rest
            tau[self.passive] = 0.0
        tau[:6] = np.clip(tau[:6], -lim, lim)
        tau[6:] = np.clip(tau[6:], -m.effort_limit, m.effort_limit)
        return (tau, s, s_att)


def _fit(base: np.ndarray, d: np.ndarray, lim: np.ndarray) -> float:
    s = 1.0
    for i in range(len(lim)):
        if lim[i] <= 0.0 or d[i] == 0.0:
            continue
        room = (lim[i] if d[i] > 0 else -lim[i]) - base[i]
        s = min(s, max(room / d[i], 0.0))
    return s


def _wrap(a: float) -> float:
    return (a + np.pi) % (2 * np.pi) - np.pi


class PILIM(decoupled.PILIM):
    """The shipped PILIM's gains (sized, thruster-bounded), its NumPy tick."""

    def __call__(self, p_des_W, att_des, p_WB, R_WB, rpy, nu, v_ff_W=None) -> np.ndarray:
        e = np.zeros(6)
        e[:3] = R_WB.T @ (np.asarray(p_des_W) - p_WB)
        d_roll = att_des[0] - rpy[0] if self.lim[3] > 0.0 else 0.0
        d_att = np.array([d_roll, att_des[1] - rpy[1], _wrap(att_des[2] - rpy[2])])
        e[3:] = euler_rate_to_body(rpy) @ d_att
        u = self.kpp * e
        if v_ff_W is not None:
            u[:3] += R_WB.T @ np.asarray(v_ff_W)
        u = np.clip(u, -self.vmax, self.vmax)
        e_v = u - nu
        tau = self.kpv * e_v + self.kiv * self.integral
        sat = np.clip(tau, -self.lim, self.lim)
        free = (sat == tau) | (np.sign(e_v) != np.sign(tau))
        step = np.where(free, e_v * self.dt, 0.0)
        self.integral = self.integral + step
        sat[self.lim <= 0.0] = 0.0
        self._last = (sat.copy(), step)
        return sat

    def account(self, tau_applied) -> None:
        last = getattr(self, "_last", None)
        if last is None:
            return
        sat, step = last
        short = sat - np.asarray(tau_applied, dtype=float)
        self.integral = self.integral - np.where((short * step > 0.0) & (np.abs(short) > 1e-06), step, 0.0)
        self._last = None


class DecoupledController(decoupled.DecoupledController):
    phase = 0  # a plain attribute here (the shipped one reads its compiled state)

    def __init__(
        self,
        est_model,
        task,
        gains,
        period: float,
        *,
        threshold: float | None = None,
        normal_priority: str = "force",
        posture=None,
        decomposition: str = "distance",
        arm_path: str = "cartesian",
    ):
        super().__init__(
            est_model,
            task,
            gains,
            period,
            threshold=threshold,
            normal_priority=normal_priority,
            posture=posture,
            decomposition=decomposition,
            arm_path=arm_path,
        )
        ga = gains.arm
        upd = {"k": tuple(np.array(gains.smc.k) * ga.k_scale), "rho1": tuple(np.array(gains.smc.rho1) * ga.rho1_scale)}
        if ga.phi_s is not None:
            upd["phi_s"] = ga.phi_s
        self.smc = ParallelSMC(gains.smc.model_copy(update=upd), period, task.normal_W, normal_priority)
        self.posture_law = PostureLaw(est_model, gains.null)

    def reset(self, meas):
        s = self.view.snapshot(meas.q, meas.v, meas.wrench_E)
        self.smc.reset()
        M_v = np.diag(s.M)[:6].copy()
        self.pilim = PILIM(sized_pilim(self.gains.pilim, M_v), self.model.vehicle_force_limits, self.period, M_v)
        if getattr(self, "_thrusters", None) is not None:
            self.pilim.use_thrusters(*self._thrusters)
        self.phase = 0
        self.t_switch = None
        goal = np.asarray(self.task.goal_W, dtype=float)
        p_WB0 = meas.q[:3].copy()
        self.att_des = np.array([0.0, 0.0, s.rpy[2]])
        R_des = _yaw(s.rpy[2])
        p_WB_goal = goal - R_des @ self.model.arm_base_B
        self.vehicle_traj = Cycloid(p_WB0, p_WB_goal, self.task.trajectory_time, meas.t)
        self.r_WE0 = s.p_WE - p_WB0
        self.r_BE_hold = s.R_WB.T @ (s.p_WE - p_WB0)
        self.q_hold = meas.q[7:].copy()
        self.arm_traj = None
        self.joint_traj = None
        self.q_ik = None
        self.hold = None
        self.v_stop = np.zeros(3)
        self.t_force = None
        self.stall = None
        self.t_stall = None

    def _vehicle_ref(self, t):
        if self.phase == 0:
            return self.vehicle_traj(t)
        a = self.gains.pilim.stop_decel
        speed = float(np.linalg.norm(self.v_stop))
        if a <= 0.0 or speed == 0.0:
            return (self.hold, np.zeros(3), np.zeros(3))
        u = self.v_stop / speed
        t_stop = speed / a
        tau = min(t - self.t_switch, t_stop)
        p = self.hold + u * (speed * tau - 0.5 * a * tau**2)
        if tau >= t_stop:
            return (p, np.zeros(3), np.zeros(3))
        return (p, u * (speed - a * tau), -u * a)

    def _check_stall(self, t, meas, s, p_ref):
        ga = self.gains.arm
        if self.stall is not None or ga.stall_time <= 0.0:
            return
        if np.linalg.norm(p_ref - s.p_WE) <= ga.stall_error:
            self.t_stall = None
            return
        if self.t_stall is None:
            self.t_stall = t
        elif t - self.t_stall >= ga.stall_time:
            self.stall = (s.p_WE.copy(), meas.q[7:].copy())
            self.smc.reset()

    def _force_ref(self, t):
        if not self.smc.force_on:
            return 0.0
        T = self.gains.arm.force_ramp
        x = 1.0 if T <= 0.0 else min(1.0, (t - self.t_force) / T)
        return self.task.force_des * x

    def _stop_displacement(self):
        a = self.gains.pilim.stop_decel
        speed = float(np.linalg.norm(self.v_stop))
        return np.zeros(3) if a <= 0.0 or speed == 0.0 else self.v_stop * speed / (2.0 * a)

    def _arm(self, meas, s, e, e_dot, a_ref, q_ref, f_n, approach=False):
        m = self.model
        ga = self.gains.arm
        T = self.period
        n = np.asarray(self.task.normal_W, dtype=float)
        Jm = s.J[:, 6:]
        Mm = s.M[6:, 6:]
        q, qd = (meas.q[7:], meas.v[6:])
        U, sv, Vt = np.linalg.svd(Jm, full_matrices=False)
        smin = sv[-1]
        lam2 = ga.dls_lambda**2 * max(0.0, 1.0 - (smin / ga.dls_sigma) ** 2)
        J_pinv = Vt.T @ np.diag(sv / (sv**2 + lam2)) @ U.T
        Lam = J_pinv.T @ Mm @ J_pinv
        w, V = np.linalg.eigh(Lam)
        B = V / np.maximum(w, self.m_min) @ V.T
        u_p = self.smc.position(e, e_dot, B, np.eye(3))
        f_ref = self._force_ref(meas.t)
        u_f = self.smc.force(f_ref, f_n)
        M_T = self._discrete_inertia(Mm)
        qdd0 = self.posture_law(q, qd, q_ref, np.zeros_like(q)) / np.diag(M_T)
        a_x = a_ref + u_p - s.Jdot_v
        if self.smc.force_on and self.gains.smc.tangent_damping > 0.0:
            n = np.asarray(self.task.normal_W, dtype=float)
            a_x = a_x - self.gains.smc.tangent_damping * (s.v_WE - n * (n @ s.v_WE))
        qdd = J_pinv @ a_x + qdd0 - J_pinv @ (Jm @ qdd0)
        v_cmd = self._limit_rates(s, Jm, q, qd, qd + T * qdd, approach)
        qdd_lim = (v_cmd - qd) / T
        self.smc.account(u_p - Jm @ (qdd - qdd_lim))
        qdd = qdd_lim
        tau_m = s.b[6:] + M_T @ qdd
        if self.smc.force_on:
            m_n = float(n @ Lam @ n)
            T_f = f_ref * n + m_n * u_f - m_n * self.gains.smc.force_damping * (n @ s.v_WE) * n
            tau_m += Jm.T @ T_f
        self._arm_log = {
            "sigma_min": smin,
            "m_x_n": float(n @ Lam @ n),
            "delta": float(self.smc.last.get("delta", 0.0)),
        }
        return np.clip(tau_m, -m.effort_limit, m.effort_limit)

    def _limit_rates(self, s, Jm, q, qd, v_cmd, approach):
        m = self.model
        ga = self.gains.arm
        vmax = ga.speed_ratio * m.velocity_limit
        r = float(np.max(np.abs(v_cmd) / vmax))
        if r > 1.0:
            v_cmd = v_cmd / r
        lo = np.maximum(ga.limit_rate * (m.lower - q), -vmax)
        hi = np.minimum(ga.limit_rate * (m.upper - q), vmax)
        lo = np.minimum(lo, hi)
        v = np.clip(v_cmd, lo, hi)
        if not (approach and ga.approach_margin > 0.0):
            return v
        n = np.asarray(self.task.normal_W, dtype=float)
        r_goal = np.asarray(self.task.goal_W, dtype=float) - s.p_WE
        d = float(n @ r_goal)
        if np.linalg.norm(r_goal - n * d) <= ga.approach_radius:
            return v
        v_vehicle = float(n @ (s.v_WE - Jm @ qd))
        bound = ga.approach_rate * (d - ga.approach_margin) - v_vehicle
        excess = float(n @ (Jm @ v)) - bound
        if excess <= 0.0:
            return v
        Tb = tangent_basis(n)
        A = np.vstack([(n @ Jm)[None, :], 0.1 * (Tb @ Jm), 0.01 * np.eye(m.nj)])
        rhs = np.concatenate([[-excess], np.zeros(2), np.zeros(m.nj)])
        lb, ub = (lo - v, hi - v)
        res = lsq_linear(A, rhs, bounds=(np.minimum(lb, 0.0), np.maximum(ub, 0.0)), method="bvls")
        return np.clip(v + res.x, lo, hi)

    def _discrete_inertia(self, Mm):
        T = self.period
        f = np.sqrt(np.asarray(self.model.joint_friction, dtype=float))
        S = f[:, None] * np.linalg.inv(Mm) * f[None, :]
        lam, V = np.linalg.eigh(0.5 * (S + S.T))
        x = np.maximum(lam, 0.0) * T
        g = np.where(x > 1e-06, x / -np.expm1(-np.maximum(x, 1e-12)), 1.0 + 0.5 * x)
        TPhi_inv = (1.0 / f)[:, None] * (V * g @ V.T) * f[None, :]
        return Mm @ TPhi_inv

    def _switch(self, meas, d: float, goal, t: float) -> bool:
        if self.decomposition == "distance":
            return d < self.L
        m = self.model
        if d > m.arm_length + 0.3 or d > 0.95 * m.arm_length or t - self._reach_checked < 0.5:
            return False
        self._reach_checked = t
        reached, _, _ = arm_ik(self.view, meas.q, goal, margin=0.15)
        return reached

    def __call__(self, meas) -> np.ndarray:
        m = self.model
        s = self.view.snapshot(meas.q, meas.v, meas.wrench_E)
        t = meas.t
        n = np.asarray(self.task.normal_W, dtype=float)
        goal = np.asarray(self.task.goal_W, dtype=float)
        f_n = max(0.0, -float(n @ s.f_W))
        d = float(np.linalg.norm(goal - s.p_WA))
        if self.phase == 0 and self._switch(meas, d, goal, t):
            self.phase = 1
            self.t_switch = t
            self.hold = meas.q[:3].copy()
            self.v_stop = self.vehicle_traj(t)[1]
            d_stop = self._stop_displacement()
            self.arm_traj = Cycloid(s.p_WE.copy(), goal - d_stop, self.task.arm_trajectory_time, t)
            self.smc.reset()
            q_target = self.q_hold if self.posture is None else self.posture
            self.posture_traj = Cycloid(meas.q[7:].copy(), q_target, self.task.arm_trajectory_time, t)
            self.joint_traj = None
            if self.arm_path == "joint":
                self._plan_joint_path(meas, goal - d_stop, t)
        tau = np.zeros(m.nv)
        p_ref_v, v_ref_v, a_ref_v = self._vehicle_ref(t)
        tau[:6] = self.pilim(p_ref_v, self.att_des, meas.q[:3], s.R_WB, s.rpy, meas.v[:6], v_ref_v)
        if self.phase == 0:
            r_BE = s.R_WB.T @ (s.p_WE - meas.q[:3])
            e = s.R_WB @ (self.r_BE_hold - r_BE)
            e_dot = -(s.J[:, 6:] @ meas.v[6:])
            tau[6:] = self._arm(meas, s, e, e_dot, np.zeros(3), self.q_hold, f_n)
            p_ref = p_ref_v + self.r_WE0
        else:
            if self.joint_traj is not None:
                p_ref, v_ref, a_ref, q_ref = self._joint_ref(t)
            else:
                p_ref, v_ref, a_ref = self.arm_traj(t)
                q_ref, _, _ = self.posture_traj(t)
            p_ref, v_ref, a_ref = (p_ref + (p_ref_v - self.hold), v_ref + v_ref_v, a_ref + a_ref_v)
            if np.linalg.norm(s.p_WE - goal) <= self.task.force_start_radius:
                if not self.smc.force_on:
                    self.t_force = t
                self.smc.start_force()
            if not self.smc.force_on:
                self._check_stall(t, meas, s, p_ref)
            if self.stall is not None:
                p_arm, q_ref = self.stall
                v_arm, a_arm = (np.zeros(3), np.zeros(3))
            else:
                p_arm, v_arm, a_arm = (p_ref, v_ref, a_ref)
            tau[6:] = self._arm(
                meas, s, p_arm - s.p_WE, v_arm - s.v_WE, a_arm, q_ref, f_n, approach=not self.smc.force_on
            )
        self._log = {
            "ref_x": p_ref[0],
            "ref_y": p_ref[1],
            "ref_z": p_ref[2],
            "f_n": f_n,
            "f_des": self._force_ref(t) if self.smc.force_on else 0.0,
            "force_active": float(self.smc.force_on),
            "phase": float(self.phase),
            "distance_to_goal": d,
            "arm_stalled": float(self.stall is not None),
            **self._arm_log,
        }
        return tau

    def log(self) -> dict[str, float]:
        return self._log

    def use_thrusters(self, thrusters, cutoff_hz: float | None = None) -> None:
        self._thrusters = (thrusters, cutoff_hz)
        if getattr(self, "pilim", None) is not None:
            self.pilim.use_thrusters(thrusters, cutoff_hz)

    def account_actuation(self, tau_v_applied) -> None:
        self.pilim.account(tau_v_applied)


def _yaw(psi: float) -> np.ndarray:
    c, s = (np.cos(psi), np.sin(psi))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
