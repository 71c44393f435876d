"""The decoupled strategy (paper Sec. 3.1): task decomposition, PILIM vehicle control and a
parallel force/position sliding-mode controller for the arm alone.

* Task decomposition (Algorithm 1). While the distance from the vehicle to the goal is at least
  the threshold L, the vehicle moves toward the goal and the arm holds its station; once it is
  below L, the vehicle holds its station and the arm moves to the goal and pushes. The vehicle
  point whose distance is measured is the arm's base (the point the paper's world frame and
  trajectories are referred to), and the switch is one-way (docs/control.md).
* PILIM (Eq. 5): a position loop in the body frame, a PI velocity loop, saturation at the
  thrusters' generalised force limits, no roll actuation. Eq. 5 writes the velocity error as
  ``x_dot - u``; with positive gains that is positive feedback, so ``u - x_dot`` is used.
* The arm (Eqs. 6-14): the same integral sliding-mode position law and sliding-mode force law
  as the coupled strategy, in operational space with the arm's own estimated operational-space
  inertia and feedback linearisation (Appendix B: "designed ... assuming a decoupled system as a
  consequence of using a feedback-linearisation technique"); the vehicle is treated as a fixed
  base and its motion as a disturbance: nothing of the arm's reaction is fed to the vehicle
  controller, and nothing of the vehicle's motion but what the arm's sensors see is fed to the arm.

Ours, each explained where it is done: PILIM feeds the reference velocity forward and, at the
switch, brakes to rest instead of stopping dead (_vehicle_ref); the arm's feedback
linearisation is exact over the 0.1 s hold of the command, with the drives' friction
(_discrete_inertia); its gains are scaled to the arm's own inertia (DecoupledArmGains); its joint
rates are kept within the drives' speed limit, the joint limits and, until force control, off
the object away from the goal (_limit_rates), with anti-windup of the sliding-mode integrators
(ParallelSMC.account); the force reference ramps up (_force_ref); an arm that cannot follow its reference
holds where it is (_check_stall). Optionally (``arm_path="joint"``) the arm's reference after
the switch is a joint-space cycloid to an inverse-kinematics solution for the goal rather than
a straight Cartesian line (_plan_joint_path, _joint_ref).
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import lsq_linear

from uvms.control.estimate import ModelView, euler_rate_to_body
from uvms.control.gains import sized_m_min, sized_pilim
from uvms.control.posture import PostureLaw, require_translation
from uvms.control.reach import arm_ik
from uvms.control.sliding import ParallelSMC
from uvms.control.task import tangent_basis
from uvms.control.trajectory import Cycloid


class PILIM:
    """Proportional-Integral LIMited vehicle controller (paper Eq. 5), body frame, per axis.

    ``v_ff_W`` (optional) is the reference velocity of the vehicle, world frame: it is added to
    the position loop's output u (a velocity demand), so that the vehicle tracks a moving
    reference without a lag of v / kpp (ours; Eq. 5 has a set point only)."""

    def __init__(self, gains, limits, period: float, inertia=None):
        self.kpp = np.array(gains.kpp)
        self.kpv = np.array(gains.kpv)
        self.kiv = np.array(gains.kiv)
        self.vmax = np.array(gains.speed_limit)
        self.lim = np.asarray(limits, dtype=float)
        self.dt = period
        self.integral = np.zeros(6)
        self.inertia = None if inertia is None else np.asarray(inertia, dtype=float)

    def use_thrusters(self, thrusters, cutoff_hz: float | None = None) -> None:
        """The vehicle's actuators are ``thrusters`` (a ``uvms.control.allocation.ThrusterSet``)
        that follow their command through a first-order lag at ``cutoff_hz``: the velocity loop's
        crossover kpv / M is bounded at half the lag's corner 2 pi f_c, per axis, and the
        integral's zero kiv / kpv comes down by the same factor (kiv by its square), so that it
        stays as far below the crossover as in the design. The box-actuator gains put the
        crossover at 4-5 1/s, beyond Nessie's 3.5 rad/s corner: the lagged loop rang, the
        vertical pair saturated on heave and pitch together and the stiff case rolled 30-37 deg
        (docs/control.md, "Thrusters as the actuators"). What the thrusters fall short of is
        accounted by :meth:`account`."""
        if cutoff_hz is not None and self.inertia is not None:
            kpv = np.minimum(self.kpv, 0.5 * 2.0 * np.pi * cutoff_hz * self.inertia)
            ratio = np.divide(kpv, self.kpv, out=np.ones(6), where=self.kpv > 0)
            self.kpv, self.kiv = kpv, self.kiv * ratio ** 2

    def __call__(self, p_des_W, att_des, p_WB, R_WB, rpy, nu, v_ff_W=None) -> np.ndarray:
        e = np.zeros(6)
        e[:3] = R_WB.T @ (np.asarray(p_des_W) - p_WB)  # J_v^+ (x_des - x), linear part
        # roll levelled only where the vehicle has roll authority (Eq. 5 leaves it out: Nessie has none)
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
        # anti-windup: integrate only the axes that are not saturated further in the same direction
        free = (sat == tau) | (np.sign(e_v) != np.sign(tau))
        step = np.where(free, e_v * self.dt, 0.0)
        self.integral = self.integral + step
        sat[self.lim <= 0.0] = 0.0  # axes without actuation (Nessie: roll)
        self._last = (sat.copy(), step)
        return sat

    def account(self, tau_applied) -> None:
        """Anti-windup against the real actuators (thrusters: their polytope, not the box): the
        integral step of an axis is taken back when the applied force falls short of the command
        in the direction the integral was growing. Without this call, only the box counts."""
        last = getattr(self, "_last", None)
        if last is None:
            return
        sat, step = last
        short = sat - np.asarray(tau_applied, dtype=float)
        self.integral = self.integral - np.where((short * step > 0.0) & (np.abs(short) > 1e-6), step, 0.0)
        self._last = None


class DecoupledController:
    """Decoupled UVMS controller. See module docstring.

    Parameters
    ----------
    est_model : the controller's own (estimated) model.
    task : :class:`uvms.control.task.ContactTask`.
    gains : :class:`uvms.control.gains.Gains`.
    period : control period, s.
    threshold : task-decomposition threshold L, m (default: the arm's length).
    decomposition : ``"distance"`` (Algorithm 1: distance to the goal below L) or ``"reachable"``
        (ours: the arm can reach the goal from where the vehicle is, see ``uvms.control.reach``).
    posture : arm working posture for the null space of the arm's task (rad).
    arm_path : the arm's reference after the switch: ``"cartesian"`` (a straight cycloid of the
        end-effector to the goal) or ``"joint"`` (ours: a cycloid in joint space to an inverse
        kinematics solution for the goal, see _joint_ref; falls back to ``"cartesian"`` when the
        inverse kinematics fails).
    """

    strategy = "decoupled"

    def __init__(self, est_model, task, gains, period: float, threshold: float | None = None,
                 normal_priority: str = "force", posture=None, decomposition: str = "distance",
                 arm_path: str = "cartesian"):
        if arm_path not in ("cartesian", "joint"):
            raise ValueError(f"arm_path: expected 'cartesian' or 'joint', got {arm_path!r}")
        self.arm_path = arm_path
        if decomposition not in ("distance", "reachable"):
            raise ValueError(f"decomposition: expected 'distance' or 'reachable', got {decomposition!r}")
        self.decomposition = decomposition
        self._reach_checked = -np.inf
        self.view = ModelView(est_model)
        self.model = est_model
        self.task = task
        self.gains = gains
        self.period = period
        self.L = est_model.arm_length if threshold is None else float(threshold)
        ga = gains.arm
        # the arm's own sliding-mode gains: Appendix B's k and rho1 scaled to the arm alone
        # (DecoupledArmGains); c1, c2, rho2, c3 are Appendix B's
        upd = {"k": tuple(np.array(gains.smc.k) * ga.k_scale),
               "rho1": tuple(np.array(gains.smc.rho1) * ga.rho1_scale)}
        if ga.phi_s is not None:
            upd["phi_s"] = ga.phi_s
        self.smc = ParallelSMC(gains.smc.model_copy(update=upd), period, task.normal_W, normal_priority)
        self.posture = None if posture is None else np.asarray(posture, dtype=float)
        self.posture_law = PostureLaw(est_model, gains.null)
        self.m_min = sized_m_min(ga, float(np.sum(est_model.mass[1:])))  # every body but the vehicle
        require_translation(est_model, "decoupled")
        self._log = {}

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
        # the vehicle is sent so that its arm base reaches the goal (Algorithm 1: x_des_v = p_des)
        p_WB_goal = goal - R_des @ self.model.arm_base_B
        self.vehicle_traj = Cycloid(p_WB0, p_WB_goal, self.task.trajectory_time, meas.t)
        self.r_WE0 = s.p_WE - p_WB0  # end-effector offset carried rigidly by the vehicle
        self.r_BE_hold = s.R_WB.T @ (s.p_WE - p_WB0)  # arm station: end-effector in the vehicle frame
        self.q_hold = meas.q[7:].copy()
        self.arm_traj = None
        self.joint_traj = None
        self.q_ik = None
        self.hold = None
        self.v_stop = np.zeros(3)
        self.t_force = None
        self.stall = None
        self.t_stall = None

    # ------------------------------------------------------------------ vehicle
    def _vehicle_ref(self, t):
        """Vehicle reference: the cycloid in phase 0; in phase 1 the station-keeping point.

        At the switch the vehicle is still moving along its cycloid (at up to 2 |Delta| / t_f).
        Rather than a step of the reference to the position at the switch (a hard stop that the
        thrusters cannot follow and that rocks the vehicle while the arm starts), the reference
        brakes to rest along its current direction at the constant deceleration
        ``pilim.stop_decel``: the short overlap after the switch. It also brings the arm base
        v^2 / (2 a) closer to the goal than the switch point, which at L = arm length is the
        arm's full reach (ours; stop_decel = 0 is the literal Algorithm 1, x_des_v = x_v at the
        switch)."""
        if self.phase == 0:
            return self.vehicle_traj(t)
        a = self.gains.pilim.stop_decel
        speed = float(np.linalg.norm(self.v_stop))
        if a <= 0.0 or speed == 0.0:
            return self.hold, np.zeros(3), np.zeros(3)
        u = self.v_stop / speed
        t_stop = speed / a
        tau = min(t - self.t_switch, t_stop)
        p = self.hold + u * (speed * tau - 0.5 * a * tau ** 2)
        if tau >= t_stop:
            return p, np.zeros(3), np.zeros(3)
        return p, u * (speed - a * tau), -u * a

    def _check_stall(self, t, meas, s, p_ref):
        """Stall detection (ours): when the end-effector has been farther than stall_error from
        its reference for stall_time, the arm cannot follow it (its joints are at their limits,
        or the approach bound holds it: a threshold L too small for the goal, paper Sec. 5,
        Figs. 13-14). The arm then holds where it is, joints and end-effector, and the task has
        failed. Without this, an arm held at its limits with a large error sits on an unstable
        equilibrium: after tens of seconds it swings out sideways on the shoulder yaw, at a time
        set by round-off."""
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
        """Force reference: F_des, reached along a ramp of force_ramp s from the start of force
        control. A step of F_des on the arm's joints would spring the arm into the object, and
        its reaction push the vehicle back faster than PILIM's integral can build up the
        thrust; the arm, following the receding vehicle, would then exceed its joint-speed limit
        on soft objects (ours)."""
        if not self.smc.force_on:
            return 0.0
        T = self.gains.arm.force_ramp
        x = 1.0 if T <= 0.0 else min(1.0, (t - self.t_force) / T)
        return self.task.force_des * x

    def _stop_displacement(self):
        a = self.gains.pilim.stop_decel
        speed = float(np.linalg.norm(self.v_stop))
        return np.zeros(3) if a <= 0.0 or speed == 0.0 else self.v_stop * speed / (2.0 * a)

    # ------------------------------------------------------------------ arm
    def _arm(self, meas, s, e, e_dot, a_ref, q_ref, f_n, approach=False):
        m = self.model
        ga = self.gains.arm
        T = self.period
        n = np.asarray(self.task.normal_W, dtype=float)
        Jm = s.J[:, 6:]
        Mm = s.M[6:, 6:]
        q, qd = meas.q[7:], meas.v[6:]
        # damped least-squares inverse of the arm Jacobian (equal joint weights): close to the
        # fully stretched arm, the goal of a threshold L = arm length, the plain pseudo-inverse
        # would ask for unbounded joint rates (Nakamura-Hanafusa damping, ramped in below
        # sigma_min = dls_sigma up to dls_lambda)
        U, sv, Vt = np.linalg.svd(Jm, full_matrices=False)
        smin = sv[-1]
        lam2 = ga.dls_lambda ** 2 * max(0.0, 1.0 - (smin / ga.dls_sigma) ** 2)
        J_pinv = Vt.T @ np.diag(sv / (sv ** 2 + lam2)) @ U.T
        # the task-space inertia M(x) = J#^T M J# it implies (Eqs. 8, 17 for the arm alone)
        Lam = J_pinv.T @ Mm @ J_pinv
        # the inertia the gain law k M(x)^-1 sees, bounded below by m_min (sized to the arm's mass,
        # gains.sized_m_min): nessie-hdt's arm's M(x) falls to
        # 2 kg in the folded postures, where k M^-1 would exceed the sampled loop's 1/T
        w, V = np.linalg.eigh(Lam)
        B = (V / np.maximum(w, self.m_min)) @ V.T
        u_p = self.smc.position(e, e_dot, B, np.eye(3))
        f_ref = self._force_ref(meas.t)
        u_f = self.smc.force(f_ref, f_n)
        # resolved acceleration: qdd = J# (a - Jdot qdot) + (I - J# J) qdd_0, the null space held at
        # the working posture by a joint stiffness and damping, and pushed off the joint limits
        # (uvms.control.posture: a stiffness, since the push makes the self-motion buckle), through
        # the inertia that the rate-exact linearisation below uses
        M_T = self._discrete_inertia(Mm)
        qdd0 = self.posture_law(q, qd, q_ref, np.zeros_like(q)) / np.diag(M_T)
        a_x = a_ref + u_p - s.Jdot_v
        qdd = J_pinv @ a_x + qdd0 - J_pinv @ (Jm @ qdd0)
        # the joint rates this asks for at the next tick, within the arm's rate limits
        v_cmd = self._limit_rates(s, Jm, q, qd, qd + T * qdd, approach)
        qdd_lim = (v_cmd - qd) / T
        self.smc.account(u_p - Jm @ (qdd - qdd_lim))  # anti-windup: what of u_p the limits left
        qdd = qdd_lim
        # feedback linearisation with the arm's estimated model, exact over the control period:
        # the drives' viscous friction F (part of the estimate) makes the wrist a first-order
        # system with a 1-3 ms time constant, so that tau = M qdd + b held for 0.1 s would give
        # the wrist a rate change M qdd / F instead of T qdd. With M qdot' + F qdot = tau - b_0
        # and tau held, qdot(T) = qdot + Phi M^-1 (tau - b), Phi = int_0^T exp(-M^-1 F s) ds, so
        # tau = b + M (T Phi^-1) qdd gives qdot(T) = qdot + T qdd (-> M qdd + b without friction)
        tau_m = s.b[6:] + M_T @ qdd
        if self.smc.force_on:
            m_n = float(n @ Lam @ n)
            T_f = f_ref * n + m_n * u_f - m_n * self.gains.smc.force_damping * (n @ s.v_WE) * n
            tau_m += Jm.T @ T_f
        self._arm_log = {"sigma_min": smin, "m_x_n": float(n @ Lam @ n),
                         "delta": float(self.smc.last.get("delta", 0.0))}
        return np.clip(tau_m, -m.effort_limit, m.effort_limit)

    def _limit_rates(self, s, Jm, q, qd, v_cmd, approach):
        """Joint rates for the next tick within the arm's limits:

        * the drives' speed limit: the rates are scaled as a whole (the end-effector keeps its
          direction) to within speed_ratio of it, so that the drives' governor never acts;
        * the joint limits: a velocity damper, qdot >= -k (q - q_min), qdot <= k (q_max - q), so
          that a joint may come to rest at its limit but never hits the stop;
        * until force control is on (``approach``), the object: away from the goal (farther than
          approach_radius along the object's surface) the end-effector's velocity toward the
          surface is bounded, n . v <= k_a (d - approach_margin), d its distance to the surface:
          the arm touches the object at the goal only. On a reach the arm cannot follow (joints
          at their limits), the end-effector would otherwise slide along the object (ours).
        The last two are enforced together: the normal-velocity excess is removed by the
        smallest change of the rates, within the joints' bounds, that moves the end-effector as
        little as possible along the surface (a bounded least-squares problem)."""
        m = self.model
        ga = self.gains.arm
        vmax = ga.speed_ratio * m.velocity_limit
        r = float(np.max(np.abs(v_cmd) / vmax))
        if r > 1.0:
            v_cmd = v_cmd / r
        lo = np.maximum(ga.limit_rate * (m.lower - q), -vmax)
        hi = np.minimum(ga.limit_rate * (m.upper - q), vmax)
        lo = np.minimum(lo, hi)  # beyond a limit: back at most at the limit rate
        v = np.clip(v_cmd, lo, hi)
        if not (approach and ga.approach_margin > 0.0):
            return v
        n = np.asarray(self.task.normal_W, dtype=float)
        r_goal = np.asarray(self.task.goal_W, dtype=float) - s.p_WE
        d = float(n @ r_goal)
        if np.linalg.norm(r_goal - n * d) <= ga.approach_radius:
            return v
        v_vehicle = float(n @ (s.v_WE - Jm @ qd))  # the vehicle's part of the end-effector's velocity
        bound = ga.approach_rate * (d - ga.approach_margin) - v_vehicle
        excess = float(n @ (Jm @ v)) - bound
        if excess <= 0.0:
            return v
        # the correction dv, within the joints' bounds, that best removes the excess along n while
        # moving the end-effector as little as possible along the surface (which would let it
        # creep around the object) and the joints as little as possible: a bounded least-squares
        # problem, the normal row weighted above the tangential ones
        Tb = tangent_basis(n)
        A = np.vstack([(n @ Jm)[None, :], 0.1 * (Tb @ Jm), 0.01 * np.eye(m.nj)])
        rhs = np.concatenate([[-excess], np.zeros(2), np.zeros(m.nj)])
        lb, ub = lo - v, hi - v
        res = lsq_linear(A, rhs, bounds=(np.minimum(lb, 0.0), np.maximum(ub, 0.0)), method="bvls")
        return np.clip(v + res.x, lo, hi)

    def _discrete_inertia(self, Mm):
        """M (T Phi^-1) for the arm's joint-space model M qdd + F qdot (see _arm)."""
        T = self.period
        f = np.sqrt(np.asarray(self.model.joint_friction, dtype=float))
        S = f[:, None] * np.linalg.inv(Mm) * f[None, :]  # F^1/2 M^-1 F^1/2, symmetric
        lam, V = np.linalg.eigh(0.5 * (S + S.T))
        x = np.maximum(lam, 0.0) * T
        g = np.where(x > 1e-6, x / -np.expm1(-np.maximum(x, 1e-12)), 1.0 + 0.5 * x)  # x / (1 - e^-x)
        TPhi_inv = (1.0 / f)[:, None] * ((V * g) @ V.T) * f[None, :]
        return Mm @ TPhi_inv

    def _switch(self, meas, d: float, goal, t: float) -> bool:
        """Algorithm 1's test, or (``decomposition="reachable"``) a reachability test: inverse
        kinematics of the arm alone from the vehicle's current pose, inside the joint limits with
        a margin, and the goal no farther than 95% of the arm's length (away from the stretched,
        singular arm). Checked twice a second once the goal is within the arm's length + 0.3 m."""
        if self.decomposition == "distance":
            return d < self.L
        m = self.model
        if d > m.arm_length + 0.3 or d > 0.95 * m.arm_length or t - self._reach_checked < 0.5:
            return False
        self._reach_checked = t
        reached, _, _ = arm_ik(self.view, meas.q, goal, margin=0.15)
        return reached

    # ------------------------------------------------------------------ joint-space path
    def _plan_joint_path(self, meas, target, t):
        """``arm_path="joint"`` (ours; the paper's future work, trajectory generation). From the
        stowed posture, the straight Cartesian line to the goal passes through the arm's
        unreachable inner region, and the shoulder pitch touches its lower stop on the way.
        Instead: inverse kinematics of the arm alone for ``target`` (the goal less the vehicle's
        braking displacement, as for the Cartesian cycloid) from the vehicle's pose at the switch,
        within the joint limits less 0.15 rad, and a cycloid in joint space from the measured
        posture to that solution. Both ends are inside the (convex) joint box, so is the whole
        path. If the inverse kinematics fails, the Cartesian cycloid is kept."""
        ok, q_goal, _ = arm_ik(self.view, meas.q, target, margin=0.15)
        if not ok:
            return
        self.q_ik = q_goal
        self.q_vehicle_switch = meas.q[:7].copy()
        self.joint_traj = Cycloid(meas.q[7:].copy(), q_goal, self.task.arm_trajectory_time, t)

    def _joint_ref(self, t):
        """End-effector reference of the joint-space path: the forward kinematics of the joint
        reference q_r with the vehicle held at its pose at the switch, p = FK(q_r),
        v = J q_r', a = J q_r'' + Jdot q_r' (Jdot q_r' by a forward difference along q_r');
        and q_r itself, the null-space posture target. The vehicle reference's displacement since
        the switch is added by the caller, as for the Cartesian cycloid."""
        q_r, qd_r, qdd_r = self.joint_traj(t)
        m = self.model
        q = np.concatenate([self.q_vehicle_switch, q_r])
        h = 1e-4
        q_next = q.copy()
        q_next[7:] += h * qd_r
        J_next = self.view._jac(q_next)[:, 6:]
        J = self.view._jac(q)[:, 6:]  # leaves the kinematics at q
        W = self.view.data.W
        ie = m.ee_body
        p = W.pw[ie] + W.Rw[ie] @ m.p_ee
        v = J @ qd_r
        a = J @ qdd_r + (J_next - J) @ qd_r / h
        return p, v, a, q_r

    # ------------------------------------------------------------------ tick
    def __call__(self, meas) -> np.ndarray:
        m = self.model
        s = self.view.snapshot(meas.q, meas.v, meas.wrench_E)
        t = meas.t
        n = np.asarray(self.task.normal_W, dtype=float)
        goal = np.asarray(self.task.goal_W, dtype=float)
        f_n = max(0.0, -float(n @ s.f_W))
        d = float(np.linalg.norm(goal - s.p_WA))
        if self.phase == 0 and self._switch(meas, d, goal, t):  # Algorithm 1, one-way
            self.phase = 1
            self.t_switch = t
            self.hold = meas.q[:3].copy()
            self.v_stop = self.vehicle_traj(t)[1]
            # the arm's reference: its own cycloid to the goal, on top of the end-effector being
            # carried by the vehicle's reference while it comes to rest (_vehicle_ref): it starts
            # with the end-effector's position and velocity at the switch, so the arm is not asked
            # to brake the vehicle's motion (a step in e_dot), and it ends at the goal
            d_stop = self._stop_displacement()
            self.arm_traj = Cycloid(s.p_WE.copy(), goal - d_stop, self.task.arm_trajectory_time, t)
            # a new task for the arm: its sliding-mode states restart (z(0) = sigma(0))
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
            # arm station keeping: hold the end-effector where it is in the vehicle frame
            r_BE = s.R_WB.T @ (s.p_WE - meas.q[:3])
            e = s.R_WB @ (self.r_BE_hold - r_BE)
            e_dot = -(s.J[:, 6:] @ meas.v[6:])
            tau[6:] = self._arm(meas, s, e, e_dot, np.zeros(3), self.q_hold, f_n)
            p_ref = p_ref_v + self.r_WE0
        else:
            # the arm's cycloid plus the vehicle reference's displacement since the switch
            if self.joint_traj is not None:
                p_ref, v_ref, a_ref, q_ref = self._joint_ref(t)
            else:
                p_ref, v_ref, a_ref = self.arm_traj(t)
                q_ref, _, _ = self.posture_traj(t)
            p_ref, v_ref, a_ref = p_ref + (p_ref_v - self.hold), v_ref + v_ref_v, a_ref + a_ref_v
            if np.linalg.norm(s.p_WE - goal) <= self.task.force_start_radius:
                if not self.smc.force_on:
                    self.t_force = t
                self.smc.start_force()
            if not self.smc.force_on:
                self._check_stall(t, meas, s, p_ref)
            if self.stall is not None:  # the arm cannot reach: it holds where it got stuck
                p_arm, q_ref = self.stall
                v_arm, a_arm = np.zeros(3), np.zeros(3)
            else:
                p_arm, v_arm, a_arm = p_ref, v_ref, a_ref
            tau[6:] = self._arm(meas, s, p_arm - s.p_WE, v_arm - s.v_WE, a_arm, q_ref, f_n,
                                approach=not self.smc.force_on)
        self._log = {
            "ref_x": p_ref[0], "ref_y": p_ref[1], "ref_z": p_ref[2],
            "f_n": f_n, "f_des": self._force_ref(t) if self.smc.force_on else 0.0,
            "force_active": float(self.smc.force_on), "phase": float(self.phase),
            "distance_to_goal": d, "arm_stalled": float(self.stall is not None), **self._arm_log,
        }
        return tau

    def log(self) -> dict[str, float]:
        return self._log

    def use_thrusters(self, thrusters, cutoff_hz: float | None = None) -> None:
        """The vehicle's actuators are these thrusters (uvms.control.allocation.ThrusterActuation):
        PILIM bounds its velocity loop below their lag (PILIM.use_thrusters)."""
        self._thrusters = (thrusters, cutoff_hz)
        if getattr(self, "pilim", None) is not None:
            self.pilim.use_thrusters(thrusters, cutoff_hz)

    def account_actuation(self, tau_v_applied) -> None:
        """What the vehicle's actuators really gave (uvms.control.allocation.ThrusterActuation)."""
        self.pilim.account(tau_v_applied)


def _yaw(psi: float) -> np.ndarray:
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _wrap(a: float) -> float:
    return (a + np.pi) % (2 * np.pi) - np.pi
