"""The coupled strategy (paper Sec. 3.2): one operational-space controller for the whole UVMS.

Per control tick, with the controller's estimated model (tilde quantities in the paper):

1. The parallel sliding-mode law (``ParallelSMC``, Appendix B gains) gives the task
   acceleration ``a_x = p_ddot_des + u_p + u_f`` (Eqs. 15, 16, 13, 19), with the gain law's
   M(x) the whole UVMS's inertia along the task (weights ``CoupledWeights``), as before. In
   contact the desired force is fed forward as a pure end-effector force ``J^T F_des n``.
2. Feedback linearisation (Eq. 17) and the generalised inverse (Eqs. 18, 19) are done together
   at acceleration level: find the generalised acceleration ``nu_dot`` that
   (a) gives the end-effector acceleration ``J nu_dot + J_dot nu = a_x``,
   (b) needs no roll moment from the vehicle, which has no roll actuation
       (row 3 of ``M nu_dot + b + J^T T_f`` is zero),
   (c) keeps the joints off their limits and within their speed limits (active set),
   and is the closest, in the metric of the inertia M, to a secondary acceleration
   ``nu_dot_0``. Then ``tau = M nu_dot + b + J^T T_f``. This is the dynamically consistent
   inverse ``J_bar = M^-1 J^T Lambda``: the task part equals ``J^T [Lambda (a_x - J_dot nu) +
   alpha]`` of Eq. 19 and the light arm takes the task's fast corrections.
3. ``nu_dot_0`` moves the heavy vehicle slowly: it follows the end-effector's reference to where
   the arm, at its working posture, reaches it (PID on that point). Pitch is levelled, yaw held,
   roll left to its own restoring moment, and the arm held at its posture by a joint stiffness.
4. The vehicle's generalised force is kept inside the thrust limits by priorities (``_limit``:
   restoring forces and force feed-forward, then attitude, then position), and the integral
   sliding mode is told what was really applied (``ParallelSMC.account``, the anti-windup both
   strategies share).

Choices needed at 10 Hz on the mismatched plant, each explained where it is coded: the
zero-order-hold inertia of the friction-damped joints (``_zoh_inertia``), the inertia metric
and the joint limits (``_solve``), the vehicle's reference-following and passive roll
(``_secondary``), the posture stiffness (``_posture_acc``), the force and tangential damping and the
feed-forward rise (``__call__``), the prioritised command scaling (``_limit``) and the ISM
anti-windup (``ParallelSMC.account``).
"""
from __future__ import annotations

import math

import numpy as np

from uvms.control.capacity import cached_max_contact_force
from uvms.control.estimate import ModelView, euler_rate_to_body
from uvms.control.posture import PostureLaw, require_translation
from uvms.control.sliding import ParallelSMC
from uvms.control.trajectory import Cycloid


class CoupledController:
    """Coupled UVMS force/position controller. See module docstring.

    Parameters
    ----------
    est_model : the controller's own (estimated) model.
    task : :class:`uvms.control.task.ContactTask` (goal, normal, F_des, trajectory time).
    gains : :class:`uvms.control.gains.Gains`.
    period : control period, s.
    """

    strategy = "coupled"

    def __init__(self, est_model, task, gains, period: float, normal_priority: str = "force",
                 posture=None):
        self.view = ModelView(est_model)
        self.model = est_model
        self.task = task
        self.gains = gains
        self.period = period
        self.smc = ParallelSMC(gains.smc, period, task.normal_W, normal_priority)
        if isinstance(posture, str):
            if posture != "capacity":
                raise ValueError(f"posture: expected joint angles, None or 'capacity', got {posture!r}")
            posture = capacity_posture(est_model, task)
        self.posture = None if posture is None else np.asarray(posture, dtype=float)
        nv = est_model.nv
        w = gains.coupled
        self.weights = np.array([*(w.vehicle_linear_weight,) * 3, *(w.vehicle_angular_weight,) * 3,
                                 *(w.joint_weight,) * (nv - 6)])
        self.friction = np.asarray(est_model.joint_friction, dtype=float)
        self._joint_idx = 6 + np.arange(est_model.nj)
        self.posture_law = PostureLaw(est_model, gains.null)
        require_translation(est_model, "coupled")
        lim = np.asarray(est_model.vehicle_force_limits, dtype=float)
        # vehicle axes without actuation (Nessie: roll): a constraint row each, left to their own
        # restoring moments (see _secondary)
        self.passive = [i for i in range(6) if not lim[i] > 0.0]
        self.attitude_axes = [i for i in (3, 4, 5) if lim[i] > 0.0]
        self._log = {}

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
        # move the arm to its working posture smoothly, over the task's arm trajectory time
        self.posture_traj = Cycloid(q_arm0, target, self.task.arm_trajectory_time, meas.t)

    def _zoh_inertia(self, M: np.ndarray) -> np.ndarray:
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
        h = self.period
        Mh = M.copy()
        idx = self._joint_idx
        I = M[idx, idx]
        bh = self.friction * h
        x = bh / I
        Mh[idx, idx] = np.where(x > 1e-9, bh / -np.expm1(-np.maximum(x, 1e-300)), I)
        return Mh

    def _secondary(self, meas, s, ref, M) -> np.ndarray:
        """nu_dot_0: the vehicle follows the end-effector's reference with the arm at its posture,
        pitch levelled, yaw held, the arm pulled to its posture and away from its joint limits."""
        g = self.gains.null
        m = self.model
        v = meas.v
        p_ref, v_ref, a_ref = ref
        acc = np.zeros(m.nv)
        q_ref, qd_ref, _ = self.posture_traj(meas.t)
        J_a = s.J[:, 6:]
        # where the vehicle must be for the arm, at its posture, to put the end-effector on its
        # reference: p_v* - p_v = (p_ref - p_E) - J_a (q_ref - q), to first order
        e_E = p_ref - s.p_WE
        if self.smc.force_on:
            # force priority along the normal (as in ParallelSMC): where the end-effector stops
            # against the object is the force loop's business, not an error for the vehicle
            n = self.smc.n
            e_E = e_E - n * (n @ e_E)
        e_v = e_E - J_a @ (q_ref - meas.q[7:])
        e_v_dot = v_ref - J_a @ qd_ref - s.R_WB @ v[:3]
        # integral: the arm takes the fast corrections (the metric, below), so without it the
        # buoyancy error (~13 N) would be held by a deflected arm (0.3 m, 0.9 rad of elbow)
        if self._integrate:
            self.int_ev = self.int_ev + e_v * self.period
        acc[:3] = s.R_WB.T @ (a_ref + g.vehicle_kp * e_v + g.vehicle_kd * e_v_dot + g.vehicle_ki * self.int_ev)
        err = np.array([s.rpy[0] if 3 not in self.passive else 0.0, s.rpy[1], _wrap(s.rpy[2] - self.yaw0)])
        acc[3:6] = -g.attitude_kp * (euler_rate_to_body(s.rpy) @ err) - g.attitude_kd * v[3:6]
        # Roll is not actuated and is left to its own restoring moment and damping: acc[3] is set
        # by the caller to the roll acceleration the other accelerations produce (row 3 of the
        # dynamics with no roll moment). With the inertia metric this is automatic (the roll
        # row's correction M^-1 M[:, 3] moves the roll acceleration only); with the weights it
        # keeps the projection from levelling roll with sway accelerations of ~1 m/s^2 (the
        # vehicle is a pendulum with 0.02 m metacentric height), far beyond the thrusters.
        acc[6:] = self._posture_acc(meas, M)
        return acc

    def _posture_acc(self, meas, M) -> np.ndarray:
        """Arm posture (cycloid to the working posture) and joint-limit repulsion, rad/s^2.

        A joint-space impedance (posture_kp in N m/rad, posture_kd in N m s/rad) turned into an
        acceleration through the (zero-order-hold) joint inertia, so that the projection keeps
        the end-effector task and the roll constraint exact. It must be a stiffness, not an
        acceleration gain: pushing on the object with F compresses the arm and gives its
        self-motion a negative stiffness of about F x (wrist-to-tip distance), ~10 N m/rad at
        the wrist; an acceleration gain of 0.5 1/s^2 on the wrist's 0.2 kg m^2 is 0.1 N m/rad
        and the wrist folds to and fro in contact (+-1 rad every 10 s). posture_kd stands for
        the drives' friction, which feedback linearisation cancels."""
        g = self.gains.null
        q_ref, qd_ref, qdd_ref = self.posture_traj(meas.t)
        tau = self.posture_law(meas.q[7:], meas.v[6:], q_ref, qd_ref,
                               g.posture_contact_scale if self.smc.force_on else 1.0)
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
        self._Minv = np.linalg.inv(M)  # once per tick: the inverse metric and the applied acceleration
        # weighted generalised inverse of the task Jacobian and the task-space inertia it implies:
        # M(x) of the gain law k M(x)^-1 sigma, the whole UVMS's (~80-200 kg), for which Appendix B's
        # k gives poles of 0.3-0.7 1/s (the arm's own Lambda, 2-20 kg, would give 12-120 rad/s)
        Winv = 1.0 / self.weights
        JWJ = (s.J * Winv) @ s.J.T
        J_pinv = (Winv[:, None] * s.J.T) @ np.linalg.inv(JWJ)  # J# = W^-1 J^T (J W^-1 J^T)^-1
        M_x = J_pinv.T @ M @ J_pinv  # M(x) of Eqs. 8, 17: inertia seen along the task directions
        B = np.linalg.inv(M_x)
        u_p = self.smc.position(p_ref - s.p_WE, v_ref - s.v_WE, B, np.eye(3))
        u_f = self.smc.force(self.task.force_des, f_n)
        # Eq. 19: the position and force laws are both task accelerations, resolved together
        # (u_f inside M(x)[...]); the desired force itself is applied as a pure end-effector force
        # J^T F_des n (feed-forward: what holds the push against the object in steady state)
        a_x = a_ref + u_p + u_f
        m_n = float(n @ M_x @ n)  # the gain law's task inertia along the normal (log)
        if self.smc.force_on:
            # damping of the contact along the normal, as an acceleration (1/s): applied as a
            # force m_n c v_n through J^T, it acted on the light arm (the metric gives it the
            # fast corrections) with c h m_n / Lambda_n > 2 and the force oscillated at 5 Hz
            a_x = a_x - self.gains.smc.force_damping * (n @ s.v_WE) * n
            v_t = s.v_WE - n * (n @ s.v_WE)
            a_x = a_x - self.gains.smc.tangent_damping * v_t
            # the feed-forward rises along a cycloid step over force_rise_time: applied at once,
            # 50 N on the light arm throws the end-effector at the object and the elbow reaches
            # the drives' speed limit (0.75 rad/s against Ke = 1e3; 0.42 rad/s with a 1 s rise)
            T_f = self.task.force_des * self._rise(meas.t) * n
        else:
            T_f = np.zeros(3)
        JtF = s.J.T @ T_f
        P = self.passive
        A = np.vstack([s.J, M[P, :]])
        c = np.concatenate([a_x - s.Jdot_v, -s.b[P] - JtF[P]])
        a0 = self._secondary(meas, s, (p_ref, v_ref, a_ref), M)
        a0[P] = 0.0
        if len(P) == 1:  # passive axis (Nessie's roll, see _secondary)
            a0[P[0]] = (c[3] - M[P[0]] @ a0) / M[P[0], P[0]]
        elif P:
            a0[P] = np.linalg.solve(M[np.ix_(P, P)], c[3:] - M[P] @ a0)
        nu_dot = self._solve(A, c, a0, M, Winv, meas)
        bias = s.b + JtF
        tau = M @ nu_dot + bias
        tau[P] = 0.0  # no actuation there (the constraint rows make this ~0 already)
        # saturation-aware priorities (_limit): the restoring forces (weight, buoyancy) and the
        # force feed-forward first, then the vehicle's attitude, then the rest (the end-effector's
        # position and the vehicle's reference following)
        g_q = self.view.restoring(meas.q)
        a_att = np.zeros(m.nv)
        a_att[self.attitude_axes] = a0[self.attitude_axes]
        tau_att = M @ self._project(a_att)
        tau, scale, scale_att = self._limit(tau, g_q + JtF, tau_att)
        self._integrate = scale >= 1.0  # conditional integration of the vehicle's integral
        # anti-windup (ParallelSMC.account): what the model says the command achieves at the
        # end-effector, beyond p_ddot_des; u_f and the contact damping are asked on purpose
        nu_dot_app = self._Minv @ (tau - bias)
        a_app = s.J @ nu_dot_app + s.Jdot_v
        self.smc.account(a_app - a_ref, u_known=a_x - a_ref - u_p)
        self._log = {
            "ref_x": p_ref[0], "ref_y": p_ref[1], "ref_z": p_ref[2],
            "f_n": f_n, "f_des": self.task.force_des if self.smc.force_on else 0.0,
            "force_active": float(self.smc.force_on), "phase": 2.0,
            "delta": float(self.smc.last.get("delta", 0.0)), "m_x_n": m_n, "cmd_scale": scale, "cmd_scale_attitude": scale_att,
            "limited_joints": float(self._limited_joints),
        }
        return tau

    def _solve(self, A, c, a0, M, Winv, meas) -> np.ndarray:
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
        speed limit, gets an extra row fixing its acceleration to that bound."""
        g = self.gains.null
        m = self.model
        h = self.period
        q, qd = meas.q[7:], meas.v[6:]
        vmax = g.speed_ratio * np.asarray(m.velocity_limit, dtype=float)
        lo, hi = m.lower + g.stop_margin, m.upper - g.stop_margin
        up = np.minimum(vmax, np.maximum(g.stop_rate * (hi - q), 0.0))   # qd <= up
        dn = np.maximum(-vmax, np.minimum(g.stop_rate * (lo - q), 0.0))  # qd >= dn
        rows, vals = [], []
        for _ in range(4):
            AA = np.vstack([A] + [np.eye(m.nv)[6 + j][None] for j in rows]) if rows else A
            cc = np.concatenate([c, vals]) if rows else c
            if self.gains.coupled.metric == "inertia":
                Winv_At = self._Minv @ AA.T
            else:
                Winv_At = Winv[:, None] * AA.T
            S = AA @ Winv_At
            try:  # symmetric positive definite unless rows are dependent: then the pseudo-inverse
                G = np.linalg.inv(S)
                if not np.all(np.isfinite(G)) or np.linalg.norm(G, 1) * np.linalg.norm(S, 1) > 1e10:
                    raise np.linalg.LinAlgError
            except np.linalg.LinAlgError:
                G = np.linalg.pinv(S, rcond=1e-10)
            nu_dot = a0 + Winv_At @ (G @ (cc - AA @ a0))
            qd_next = qd + h * nu_dot[6:]
            new = [j for j in range(m.nv - 6) if j not in rows and (qd_next[j] > up[j] + 1e-9 or qd_next[j] < dn[j] - 1e-9)]
            if not new:
                break
            for j in new:
                rows.append(j)
                vals.append(((up[j] if qd_next[j] > up[j] else dn[j]) - qd[j]) / h)
        self._limited_joints = len(rows)
        self._proj = (AA, Winv_At, G)
        return nu_dot

    def _project(self, a: np.ndarray) -> np.ndarray:
        """The part of nu_dot that a secondary acceleration a contributes through the last solve
        (its projection onto the task's, the roll row's and the active joint rows' null space)."""
        AA, Winv_At, G = self._proj
        return a - Winv_At @ (G @ (AA @ a))

    def _rise(self, t: float) -> float:
        """0 -> 1 along a cycloid over force_rise_time from the start of force control."""
        if self._t_force is None:
            self._t_force = t
        T = self.gains.smc.force_rise_time
        x = (t - self._t_force) / T if T > 0 else 1.0
        return 1.0 if x >= 1.0 else x - math.sin(2.0 * math.pi * x) / (2.0 * math.pi)

    def _limit(self, tau: np.ndarray, static: np.ndarray, attitude: np.ndarray) -> tuple[np.ndarray, float, float]:
        """Keep the vehicle's generalised force inside the thrust limits, by priority.

        Clipping each axis separately breaks the feedback linearisation (a clipped heave with an
        unclipped pitch moment tilts the vehicle, the arm then swings, ...). Instead the command
        is split into parts that are scaled as a whole, the lowest priority first:

        1. ``static``: restoring forces and the force feed-forward J^T F_des n, never scaled
           (what holds the push and the vehicle's weight; the feasible force, uvms feasible,
           keeps it inside the limits with a reserve);
        2. ``attitude``: the vehicle's pitch levelling and yaw hold, projected through the task
           (M times its share of nu_dot), scaled by ``s_att`` only if 3 alone does not fit;
        3. the rest: the end-effector's task (position, force correction, damping), the
           vehicle's reference following, the arm's posture and the velocity terms, scaled by
           ``s``, which keeps the direction of that whole-body acceleration: the task, the roll
           constraint and the null space stay consistent, only slower.
        Whatever still exceeds the limits is clipped. Returns (tau, s, s_att)."""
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
        return tau, s, s_att

    def log(self) -> dict[str, float]:
        return self._log


def capacity_posture(est_model, task) -> np.ndarray:
    """The arm posture that holds the task's F_des at its goal with the most actuator margin
    (uvms.control.capacity, on the controller's estimate; vehicle level, yaw 0, roll free): the
    line of force passes as close to the vehicle's centre as the arm allows, so the force's pitch
    and yaw moments, and the joint torques, are small. The coupled strategy's null space holds the
    arm there (``posture="capacity"``) instead of at a fixed working posture. ``dexterity`` keeps
    the arm off its stretched, singular posture (with 0 the margin optimum is an almost straight
    arm, which cannot take the fast corrections along the normal: at 70.6 N the end-effector then
    swung 1.2-1.7 cm along the plane). Above the feasible force, the posture that holds the most.
    The optimum is kept in the per-user cache (uvms.control.cache), bit-identical."""
    lim = np.asarray(est_model.vehicle_force_limits, dtype=float)
    passive = tuple(a for a, i in zip(("roll", "pitch", "yaw"), (3, 4, 5)) if not lim[i] > 0.0)
    kw = dict(free_attitude=passive, dexterity=0.1)
    cap = cached_max_contact_force(est_model, task.goal_W, task.normal_W, force=task.force_des, **kw)
    if not cap.force_n > 0.0:  # F_des beyond the feasible force: the posture that holds the most
        cap = cached_max_contact_force(est_model, task.goal_W, task.normal_W, reserve=0.0, **kw)
    if not cap.force_n > 0.0:
        raise ValueError(f"posture: no posture holds any force at the goal {list(task.goal_W)} "
                         f"({'; '.join(cap.binding)})")
    return cap.posture


def _fit(base: np.ndarray, d: np.ndarray, lim: np.ndarray) -> float:
    """Largest s in [0, 1] with |base + s d| <= lim on every actuated axis (lim > 0); 0 where the
    base alone is beyond a limit in the direction d pushes."""
    s = 1.0
    for i in range(len(lim)):
        if lim[i] <= 0.0 or d[i] == 0.0:
            continue
        room = (lim[i] if d[i] > 0 else -lim[i]) - base[i]
        s = min(s, max(room / d[i], 0.0))
    return s


def _wrap(a: float) -> float:
    return (a + np.pi) % (2 * np.pi) - np.pi
