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

Friction priority in the tangent plane (``tangent_priority="friction"``, ours, off by default):
once force control is on, sigma keeps nothing in the tangent plane (no e_t, no e_dot_t, no
integral, s_t = 0): the static friction holds the sticking end-effector, and the contact's own
``tangent_damping`` is all the arm adds there. With the law as it is, the end-effector sticks a
few millimetres off its reference; the integral and the auxiliary term read that as a
disturbance and wind up until the tangential force reaches the friction cone and the contact
slips; the proportional term turns the estimate's drift in contact (1-2 cm) into tangential
force; and the damping of e_dot_t, from the vehicle's fresh velocity and the joints' older
rates, pushes on a phantom end-effector velocity (docs/control.md).

Anti-windup, the one mechanism of both strategies (``smc_account``): each tick the controller
tells the law what the actuators really applied, as the task acceleration its model predicts on
top of p_ddot_des after its limits (thrust, joint speed and position, approach bound), and any
task acceleration it added on purpose beyond u1 + u2 (the force law's u_f, contact damping).
Otherwise a command that falls short would be read by s as a disturbance and u2 would wind up to
rho1 for tens of seconds after the limit is released. So z is integrated with what was applied,
z_dot = -(u_applied - u2) + c1 e_dot + c2 e, and s only sees the model's mismatch; and the
integral of e is not integrated, along an axis, while the command falls short in the direction
the error asks (conditional integration). The force law's integral stops while its sigmoid is
saturated the same way.

The law is compiled (``uvms.control.kernels``: ``smc_position``, ``smc_force``, ``smc_account``);
this module builds its parameters.
"""

from __future__ import annotations

import numpy as np

from uvms.control import kernels as CK
from uvms.dynamics.params import c_array


def smc_params(
    gains, dt: float, normal=(1.0, 0.0, 0.0), normal_priority: str = "force", *, tangent_priority: str = "position"
) -> CK.SMCParams:
    """The law's parameters for the compiled ticks (uvms.control.kernels) from ``SMCGains``."""
    if normal_priority not in ("force", "position"):
        raise ValueError(f"normal_priority: expected 'force' or 'position', got {normal_priority!r}")
    if tangent_priority not in ("position", "friction"):
        raise ValueError(f"tangent_priority: expected 'position' or 'friction', got {tangent_priority!r}")
    n = np.asarray(normal, dtype=float)
    v3 = c_array
    return CK.SMCParams(
        k=v3(gains.k),
        c1=v3(gains.c1),
        c2=v3(gains.c2),
        rho1=v3(gains.rho1),
        phi_s=float(gains.phi_s),
        rho2=float(gains.rho2),
        c3=float(gains.c3),
        phi_f=float(gains.phi_f),
        n=v3(n / np.linalg.norm(n)),
        yield_normal=normal_priority == "force",
        dt=float(dt),
        yield_tangent=tangent_priority == "friction",
    )
