"""The parallel force/position sliding-mode law shared by both strategies (paper Eqs. 7-16).

Position (integral sliding mode, Eqs. 7-11), per operational axis::

    sigma = e_dot + c1 e + c2 int(e)
    u1    = k * (B sigma)                 B = M(x)^-1, the operational-space inverse inertia
    s     = sigma - z,   z(0) = sigma(0)
    z_dot = -G u1 + c1 e_dot + c2 e       (the nominal sigma_dot; G maps u to x_ddot)
    u2    = rho1 sigmoid(s / phi_s)
    u_p   = u1 + u2

Force (Eqs. 12-13), along the contact normal n::

    delta = c3 e_f + int(e_f),  e_f = F_des - F
    u_f   = rho2 sigmoid(delta / phi_f) n

The auxiliary variable follows Utkin's integral sliding mode: z integrates the nominal rate of
sigma, so s stays at zero under the nominal model and u2 only rejects the mismatch. The paper
writes z_dot = M(x) u1 (Eq. 9) and z_dot = M(x) u2 (Eq. 20); both are dimensionally
inconsistent with Eq. 7 and are read here as the nominal sigma_dot (docs/control.md).

Force priority along the normal (docs/control.md): once force control is on, the position loop
keeps only its damping term along n (e_n = 0, no integral, no auxiliary term). The paper lets
both integrators act along n; they then fight and the force never settles at F_des. The
paper's literal behaviour is available as ``normal_priority="position"``.
"""
from __future__ import annotations

import numpy as np

from uvms.control.estimate import sigmoid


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
        """Switch force control on (the end-effector reached the object)."""
        if not self.force_on:
            self.force_on = True
            self.int_ef = 0.0

    def position(self, e, e_dot, B, G) -> np.ndarray:
        """u_p for position error e, its rate e_dot, inverse inertia B, accel map G (3x3 each)."""
        e = np.array(e, dtype=float)
        e_dot = np.array(e_dot, dtype=float)
        n = self.n
        yield_normal = self.force_on and self.normal_priority == "force"
        if yield_normal:
            # along n the position loop keeps only damping: drop e_n and the integral along n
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
        # integrate the states (explicit Euler over the control period)
        self.int_e = self.int_e + e * self.dt
        z_dot = -(G @ u1) + self.c1 * e_dot + self.c2 * e
        self.z = self.z + z_dot * self.dt
        if yield_normal:  # keep s_n = 0 so nothing accumulates along n
            self.z = self.z - n * (n @ (self.z - sigma))
        self.last = {"sigma": sigma, "s": s}
        self._step = dict(e=e, u=u1 + u2, sigma=sigma, yield_normal=yield_normal)
        return u1 + u2

    def account(self, u_applied, u_known=None):
        """Anti-windup, the one mechanism of both strategies: tell the law what the actuators
        really applied this tick.

        ``u_applied`` is the task acceleration applied on top of p_ddot_des as the controller's
        model predicts it (after its limits: thrust, joint speed and position, approach bound),
        ``u_known`` any task acceleration the controller added on purpose beyond u1 + u2 (the
        force law's u_f, contact damping). ``position`` integrated z with the nominal rate of sigma
        under u1 + u2; a command that falls short would otherwise be read by s as a disturbance
        and u2 would wind up to rho1 for tens of seconds after the limit is released. So

        * z is integrated with what was applied: z_dot = -(u_applied - u2) + c1 e_dot + c2 e, and s
          only sees the model's mismatch;
        * the integral of e is not integrated, along an axis, while the command falls short in the
          direction the error asks (conditional integration): a UVMS held at a limit would
          otherwise push ever harder.

        Without this call the law is Utkin's ISM unchanged."""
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
        self.int_e = self.int_e - np.where((short * step > 0.0) & (np.abs(short) > 1e-9), step, 0.0)
        self._step = None

    def force(self, f_des: float, f_meas: float) -> np.ndarray:
        """u_f along the normal; zero until force control is on."""
        if not self.force_on:
            return np.zeros(3)
        e_f = f_des - f_meas
        delta = self.g.c3 * e_f + self.int_ef
        sat = float(sigmoid(delta, self.g.phi_f))
        # conditional integration (anti-windup): stop integrating when saturated the same way
        if not (abs(sat) > 0.99 and np.sign(e_f) == np.sign(sat)):
            self.int_ef += e_f * self.dt
        self.last["delta"] = delta
        return self.g.rho2 * sat * self.n
