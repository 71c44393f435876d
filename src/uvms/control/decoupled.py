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
  base and its motion as a disturbance.
"""
from __future__ import annotations

import numpy as np

from uvms.control.estimate import ModelView, euler_rate_to_body
from uvms.control.sliding import ParallelSMC
from uvms.control.trajectory import Cycloid


class PILIM:
    """Proportional-Integral LIMited vehicle controller (paper Eq. 5), body frame, per axis."""

    def __init__(self, gains, limits, period: float):
        self.kpp = np.array(gains.kpp)
        self.kpv = np.array(gains.kpv)
        self.kiv = np.array(gains.kiv)
        self.vmax = np.array(gains.speed_limit)
        self.lim = np.asarray(limits, dtype=float)
        self.dt = period
        self.integral = np.zeros(6)

    def __call__(self, p_des_W, att_des, p_WB, R_WB, rpy, nu) -> np.ndarray:
        e = np.zeros(6)
        e[:3] = R_WB.T @ (np.asarray(p_des_W) - p_WB)  # J_v^+ (x_des - x), linear part
        d_att = np.array([0.0, att_des[1] - rpy[1], _wrap(att_des[2] - rpy[2])])  # roll not controlled
        e[3:] = euler_rate_to_body(rpy) @ d_att
        u = np.clip(self.kpp * e, -self.vmax, self.vmax)
        e_v = u - nu
        tau = self.kpv * e_v + self.kiv * self.integral
        sat = np.clip(tau, -self.lim, self.lim)
        # anti-windup: integrate only the axes that are not saturated further in the same direction
        free = (sat == tau) | (np.sign(e_v) != np.sign(tau))
        self.integral = self.integral + np.where(free, e_v * self.dt, 0.0)
        sat[3] = 0.0  # roll is not actuated
        return sat


class DecoupledController:
    """Decoupled UVMS controller. See module docstring.

    Parameters
    ----------
    est_model : the controller's own (estimated) model.
    task : :class:`uvms.control.task.ContactTask`.
    gains : :class:`uvms.control.gains.Gains`.
    period : control period, s.
    threshold : task-decomposition threshold L, m (default: the arm's length).
    posture : arm working posture for the null space of the arm's task (rad).
    """

    strategy = "decoupled"

    def __init__(self, est_model, task, gains, period: float, threshold: float | None = None,
                 normal_priority: str = "force", posture=None):
        self.view = ModelView(est_model)
        self.model = est_model
        self.task = task
        self.gains = gains
        self.period = period
        self.L = est_model.arm_length if threshold is None else float(threshold)
        k = tuple(np.array(gains.smc.k) * gains.arm.k_scale)
        self.smc = ParallelSMC(gains.smc.model_copy(update={"k": k}), period, task.normal_W, normal_priority)
        self.posture = None if posture is None else np.asarray(posture, dtype=float)
        self._log = {}

    def reset(self, meas):
        s = self.view.snapshot(meas.q, meas.v, meas.wrench_E)
        self.smc.reset()
        self.pilim = PILIM(self.gains.pilim, self.model.vehicle_force_limits, self.period)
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
        self.hold = None

    # ------------------------------------------------------------------ arm
    def _arm(self, meas, s, e, e_dot, a_ref, posture_ref, f_n):
        m = self.model
        n = np.asarray(self.task.normal_W, dtype=float)
        Jm = s.J[:, 6:]
        Mm = s.M[6:, 6:]
        # joint-weighted generalised inverse of the arm Jacobian (equal weights: the proximal joints,
        # with their long levers, carry the motion rather than the light wrist), and the task-space
        # inertia M(x) = J#^T M J# it implies (Eqs. 8, 17 for the arm alone)
        J_pinv = Jm.T @ np.linalg.inv(Jm @ Jm.T)
        Lam = J_pinv.T @ Mm @ J_pinv
        B = np.linalg.inv(Lam)
        u_p = self.smc.position(e, e_dot, B, np.eye(3))
        u_f = self.smc.force(self.task.force_des, f_n)
        # resolved-acceleration feedback linearisation with the arm's estimated model:
        # qdd = J# (a - Jdot qdot) + (I - J# J) qdd_0, tau = M qdd + b
        kp = np.asarray(self.gains.arm.posture_kp)
        g = self.gains.null
        q = meas.q[7:]
        qdd0 = -g.posture_kp_acc * (q - posture_ref) - g.posture_kd_acc * meas.v[6:]
        a_x = a_ref + u_p - s.Jdot_v
        qdd = J_pinv @ a_x + qdd0 - J_pinv @ (Jm @ qdd0)
        tau_m = Mm @ qdd + s.b[6:]
        if self.smc.force_on:
            m_n = float(n @ Lam @ n)
            T_f = self.task.force_des * n + m_n * u_f - m_n * self.gains.smc.force_damping * (n @ s.v_WE) * n
            tau_m += Jm.T @ T_f
        # joint limits: a repulsive torque inside the margin, projected off the task
        lo, hi = m.lower + g.limit_margin, m.upper - g.limit_margin
        tau0 = g.limit_kp * kp * (np.maximum(lo - q, 0.0) - np.maximum(q - hi, 0.0))
        tau_m += tau0 - Jm.T @ (J_pinv.T @ tau0)
        return np.clip(tau_m, -m.effort_limit, m.effort_limit)

    # ------------------------------------------------------------------ tick
    def __call__(self, meas) -> np.ndarray:
        m = self.model
        s = self.view.snapshot(meas.q, meas.v, meas.wrench_E)
        t = meas.t
        n = np.asarray(self.task.normal_W, dtype=float)
        goal = np.asarray(self.task.goal_W, dtype=float)
        f_n = max(0.0, -float(n @ s.f_W))
        d = float(np.linalg.norm(goal - s.p_WA))
        if self.phase == 0 and d < self.L:  # Algorithm 1, one-way
            self.phase = 1
            self.t_switch = t
            self.hold = meas.q[:3].copy()
            self.arm_traj = Cycloid(s.p_WE.copy(), goal, self.task.arm_trajectory_time, t)
            q_target = self.q_hold if self.posture is None else self.posture
            self.posture_traj = Cycloid(meas.q[7:].copy(), q_target, self.task.arm_trajectory_time, t)
        tau = np.zeros(m.nv)
        if self.phase == 0:
            p_ref_v, v_ref_v, _ = self.vehicle_traj(t)
            tau[:6] = self.pilim(p_ref_v, self.att_des, meas.q[:3], s.R_WB, s.rpy, meas.v[:6])
            # arm station keeping: hold the end-effector where it is in the vehicle frame
            r_BE = s.R_WB.T @ (s.p_WE - meas.q[:3])
            e = s.R_WB @ (self.r_BE_hold - r_BE)
            e_dot = -(s.J[:, 6:] @ meas.v[6:])
            tau[6:] = self._arm(meas, s, e, e_dot, np.zeros(3), self.q_hold, f_n)
            p_ref = p_ref_v + self.r_WE0
        else:
            tau[:6] = self.pilim(self.hold, self.att_des, meas.q[:3], s.R_WB, s.rpy, meas.v[:6])
            p_ref, v_ref, a_ref = self.arm_traj(t)
            if np.linalg.norm(s.p_WE - goal) <= self.task.force_start_radius:
                self.smc.start_force()
            q_ref, _, _ = self.posture_traj(t)
            tau[6:] = self._arm(meas, s, p_ref - s.p_WE, v_ref - s.v_WE, a_ref, q_ref, f_n)
        self._log = {
            "ref_x": p_ref[0], "ref_y": p_ref[1], "ref_z": p_ref[2],
            "f_n": f_n, "f_des": self.task.force_des if self.smc.force_on else 0.0,
            "force_active": float(self.smc.force_on), "phase": float(self.phase),
            "distance_to_goal": d,
        }
        return tau

    def log(self) -> dict[str, float]:
        return self._log


def _yaw(psi: float) -> np.ndarray:
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _wrap(a: float) -> float:
    return (a + np.pi) % (2 * np.pi) - np.pi
