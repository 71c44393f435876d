"""The coupled strategy (paper Sec. 3.2): one operational-space controller for the whole UVMS.

Per control tick, with the controller's estimated model (tilde quantities in the paper):

1. The parallel sliding-mode law gives the task acceleration
   ``a_x = p_ddot_des + u_p + u_f`` (Eqs. 15, 16, 13).
2. Feedback linearisation (Eq. 17) and the weighted-Jacobian mapping (Eqs. 18, 19) are done
   together at acceleration level: find the generalised acceleration ``nu_dot`` that
   (a) gives the end-effector acceleration ``J nu_dot + J_dot nu = a_x`` and
   (b) needs no roll moment from the vehicle, which has no roll actuation
       (row 3 of ``M nu_dot + b`` is zero),
   and is the closest, in the metric ``W``, to a secondary acceleration ``nu_dot_0``. Then
   ``tau = M nu_dot + b``. With ``W = M`` this is the dynamically consistent inverse
   ``J_bar = M^-1 J^T Lambda`` and the task part equals ``J^T [Lambda (a_x - J_dot nu) + alpha]``
   of Eq. 19, Lambda = M(x) the operational-space inertia of the whole UVMS.
3. ``nu_dot_0`` uses the 9 redundant degrees of freedom: the vehicle is levelled (roll and pitch
   to zero, yaw held at its initial value), its drift damped, and the arm pulled toward a
   nominal posture and pushed away from its joint limits.
"""
from __future__ import annotations

import numpy as np

from uvms.control.estimate import ModelView, euler_rate_to_body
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
        self.posture = None if posture is None else np.asarray(posture, dtype=float)
        nv = est_model.nv
        w = gains.coupled
        self.weights = np.array([*(w.vehicle_linear_weight,) * 3, *(w.vehicle_angular_weight,) * 3,
                                 *(w.joint_weight,) * (nv - 6)])
        import os
        if os.environ.get('ROLLW'): self.weights[3] = float(os.environ['ROLLW'])
        self._log = {}

    def reset(self, meas):
        s = self.view.snapshot(meas.q, meas.v, meas.wrench_E)
        self.smc.reset()
        self.t0 = meas.t
        self.traj = Cycloid(s.p_WE.copy(), np.asarray(self.task.goal_W, dtype=float), self.task.trajectory_time, meas.t)
        self.yaw0 = s.rpy[2]
        q_arm0 = meas.q[7:].copy()
        target = q_arm0 if self.posture is None else self.posture
        # move the arm to its working posture smoothly, over the task's arm trajectory time
        self.posture_traj = Cycloid(q_arm0, target, self.task.arm_trajectory_time, meas.t)

    def _secondary(self, meas, s) -> np.ndarray:
        """nu_dot_0: attitude levelling, vehicle drift damping, arm posture and limit avoidance."""
        g = self.gains.null
        m = self.model
        v = meas.v
        acc = np.zeros(m.nv)
        acc[:3] = -g.vehicle_kd * v[:3]
        err = np.array([s.rpy[0], s.rpy[1], _wrap(s.rpy[2] - self.yaw0)])
        acc[3:6] = -g.attitude_kp * (euler_rate_to_body(s.rpy) @ err) - g.attitude_kd * v[3:6]
        return acc

    def _posture_torque(self, meas, contact: bool = False) -> np.ndarray:
        """Arm posture and joint-limit avoidance as a joint-space impedance (N m), before projection.

        It is a torque, not an acceleration: an acceleration would be scaled by the tiny inertia of
        the wrist and give it no stiffness against a pushed contact between two control ticks."""
        g = self.gains.null
        m = self.model
        q = meas.q[7:]
        q_ref, qd_ref, _ = self.posture_traj(meas.t)
        kp = np.asarray(g.posture_kp) * (g.posture_contact_scale if contact else 1.0)
        tau = np.zeros(m.nv)
        tau[6:] = -kp * (q - q_ref) - np.asarray(g.posture_kd) * (meas.v[6:] - qd_ref)
        lo, hi = m.lower + g.limit_margin, m.upper - g.limit_margin
        tau[6:] += g.limit_kp * kp * (np.maximum(lo - q, 0.0) - np.maximum(q - hi, 0.0))
        return tau

    def __call__(self, meas) -> np.ndarray:
        m = self.model
        s = self.view.snapshot(meas.q, meas.v, meas.wrench_E)
        n = np.asarray(self.task.normal_W, dtype=float)
        p_ref, v_ref, a_ref = self.traj(meas.t)
        f_n = max(0.0, -float(n @ s.f_W))
        if np.linalg.norm(s.p_WE - self.task.goal_W) <= self.task.force_start_radius:
            self.smc.start_force()
        # weighted generalised inverse of the task Jacobian and the task-space inertia it implies
        Winv = 1.0 / self.weights
        JWJ = (s.J * Winv) @ s.J.T
        J_pinv = (Winv[:, None] * s.J.T) @ np.linalg.inv(JWJ)  # J# = W^-1 J^T (J W^-1 J^T)^-1
        M_x = J_pinv.T @ s.M @ J_pinv  # M(x) of Eqs. 8, 17: inertia seen along the task directions
        B = np.linalg.inv(M_x)
        u_p = self.smc.position(p_ref - s.p_WE, v_ref - s.v_WE, B, np.eye(3))
        u_f = self.smc.force(self.task.force_des, f_n)
        # motion part, resolved at acceleration level (Eqs. 17-19) with the roll constraint;
        # force part, applied as a pure end-effector force J^T T_f so that pushing on the
        # object does not leak into null-space motion while the end-effector is constrained
        a_x = a_ref + u_p
        f_ff = self.task.force_des * n if self.smc.force_on else np.zeros(3)
        m_n = float(n @ M_x @ n)  # task inertia along the normal
        T_f = f_ff + m_n * u_f
        if self.smc.force_on:  # damping of the contact resonance along the normal
            T_f -= m_n * self.gains.smc.force_damping * (n @ s.v_WE) * n
        JtF = s.J.T @ T_f
        if self.smc.force_on:
            # in contact the normal direction is force-controlled: keep only the two tangent
            # rows in the motion task, so that no motion is planned against the object
            Tb = _tangent_basis(n)
            A = np.vstack([Tb @ s.J, s.M[3:4, :]])
            c = np.concatenate([Tb @ (a_x - s.Jdot_v), [-s.b[3] - JtF[3]]])
        else:
            A = np.vstack([s.J, s.M[3:4, :]])
            c = np.concatenate([a_x - s.Jdot_v, [-s.b[3] - JtF[3]]])
        a0 = self._secondary(meas, s)
        Winv_At = Winv[:, None] * A.T
        lam = np.linalg.solve(A @ Winv_At, c - A @ a0)
        nu_dot = a0 + Winv_At @ lam
        # posture torque projected so that it exerts no force at the end-effector:
        # N^T = I - J^T J#^T  (J#^T J^T = I)
        tau_post = self._posture_torque(meas, contact=self.smc.force_on)
        tau_post = tau_post - s.J.T @ (J_pinv.T @ tau_post)
        tau = s.M @ nu_dot + s.b + JtF + tau_post
        tau[3] = 0.0  # no roll actuation (the constraint makes this ~0 already)
        lim = m.vehicle_force_limits
        tau[:6] = np.clip(tau[:6], -lim, lim)
        tau[6:] = np.clip(tau[6:], -m.effort_limit, m.effort_limit)
        self._log = {
            "ref_x": p_ref[0], "ref_y": p_ref[1], "ref_z": p_ref[2],
            "f_n": f_n, "f_des": self.task.force_des if self.smc.force_on else 0.0,
            "force_active": float(self.smc.force_on), "phase": 2.0,
            "delta": float(self.smc.last.get("delta", 0.0)), "m_x_n": float(n @ M_x @ n),
        }
        return tau

    def log(self) -> dict[str, float]:
        return self._log


def _tangent_basis(n: np.ndarray) -> np.ndarray:
    """2 x 3 orthonormal basis of the plane normal to n."""
    n = n / np.linalg.norm(n)
    a = np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    t1 = np.cross(n, a)
    t1 /= np.linalg.norm(t1)
    return np.vstack([t1, np.cross(n, t1)])


def _wrap(a: float) -> float:
    return (a + np.pi) % (2 * np.pi) - np.pi
