"""Controller gains, as validated configuration with the paper's values as defaults.

Appendix B of the paper gives the sliding-mode gains per operational-space axis
(x, y, z, roll, pitch, yaw); only the translational axes are controlled here, as in the paper's
Section 4 ("the translational degrees-of-freedom x, y and z of the end-effector are under
control"). The paper gives no gains for PILIM: ours are documented in docs/control.md.
"""
from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

Vec3 = tuple[float, float, float]
Vec6 = tuple[float, float, float, float, float, float]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class SMCGains(_Strict):
    """Parallel force/position sliding-mode gains (paper Eqs. 7-13, Appendix B)."""

    rho1: Vec3 = Field((6.6, 1.0, 1.6), description="auxiliary sliding gain, position (Appendix B)")
    k: Vec3 = Field((50.0, 50.0, 130.0), description="primary sliding gain k, position (Appendix B)")
    c1: Vec3 = Field((11.3, 17.2, 8.2), description="proportional weight in sigma (Appendix B)")
    c2: Vec3 = Field((0.5, 0.1, 0.6), description="integral weight in sigma (Appendix B)")
    rho2: float = Field(1.4, gt=0, description="force sliding gain (Appendix B, x axis)")
    c3: float = Field(0.9, gt=0, description="force sliding weight, s (Appendix B)")
    force_damping: float = Field(3.0, ge=0, description="damping along the contact normal once force control is on, "
                                 "1/s (decoupled: a force M_n c v_n; coupled: an acceleration -c v_n); ours, see docs/control.md")
    tangent_damping: float = Field(1.0, ge=0, description="damping along the contact plane once force control is "
                                   "on, an acceleration -c v_t, 1/s (ours, issue 8: the Appendix B law's own damping "
                                   "k M(x)^-1 is 0.5-0.7 1/s, see docs/control.md)")
    force_rise_time: float = Field(1.0, ge=0, description="coupled: the force feed-forward F_des rises over this time "
                                   "from the start of force control, s (0: a step)")
    phi_s: float = Field(1.0, gt=0, description="sigmoid width of the position sliding variable s (m/s)")
    phi_f: float = Field(200.0, gt=0, description="sigmoid width of the force sliding variable delta (N s)")


class PILIMGains(_Strict):
    """Vehicle PILIM controller (paper Eq. 5), per body axis [X, Y, Z, K, M, N].

    The paper gives no PILIM gains. Ours are set from the vehicle's inertia (rigid + added mass:
    about 80 kg in surge, 190 kg in sway and heave, 55 kg m^2 in pitch and yaw) and the 10 Hz
    loop. The decoupled strategy has no model of the arm's reaction, so the vehicle must reject
    it (and the contact force) as a disturbance, as stiffly as the sampled loop allows: the
    velocity loop's gain per sample kpv T / m is 0.4-0.5; its integral, zero at kiv / kpv = 1 1/s,
    also acts as an integral on position (int(u - nu) = kpp int(e) - delta x), which removes the
    offsets of the buoyancy error and of the 50 N push; the position loop, at kpp = 1 1/s, is
    several times slower than the velocity loop. Equivalent position PID in surge: P = kpv kpp +
    kiv = 800 N/m, D = 400 N s/m, I = 400 N/(m s): 50 N moves the vehicle by a few cm only.
    With Eq. 5's P on position alone (a set point), the vehicle lags a moving reference by
    v / kpp; the reference velocity is fed forward (PILIM.v_ff_W, ours)."""

    kpp: Vec6 = Field((1.0, 1.0, 1.0, 0.0, 1.0, 1.0), description="position loop, 1/s")
    kpv: Vec6 = Field((400.0, 700.0, 700.0, 0.0, 250.0, 220.0), description="velocity loop P, N s/m, N m s")
    kiv: Vec6 = Field((400.0, 700.0, 700.0, 0.0, 250.0, 220.0), description="velocity loop I, N/m, N m")
    speed_limit: Vec6 = Field((1.0, 1.0, 1.0, 0.5, 0.5, 0.5), description="nominal speeds (paper Sec. 4)")
    stop_decel: float = Field(0.03, ge=0, description="at the switch the vehicle's reference brakes to rest at "
                              "this deceleration, m/s^2 (0: an immediate hold, Algorithm 1 literally)")


class NullSpaceGains(_Strict):
    """Secondary tasks of the redundant controllers, in the null space of the 3-DOF task."""

    attitude_kp: float = Field(4.0, ge=0, description="vehicle pitch levelling and yaw hold, 1/s^2 (coupled: roll "
                               "is left to its restoring moment, see CoupledController._secondary)")
    attitude_kd: float = Field(4.0, ge=0, description="vehicle angular rate damping, 1/s")
    vehicle_kp: float = Field(0.3, ge=0, description="coupled: vehicle pulled to where the arm at its posture "
                              "reaches the end-effector reference, 1/s^2")
    vehicle_kd: float = Field(1.0, ge=0, description="coupled: vehicle velocity to the end-effector reference's, 1/s")
    vehicle_ki: float = Field(0.03, ge=0, description="coupled: integral of that vehicle position error, 1/s^3")
    posture_kp: float | tuple[float, ...] = Field((2.0, 2.0, 2.0, 2.0, 10.0, 2.0), description="arm posture stiffness per joint, "
                                          "N m/rad (coupled: the wrist pitch holds the pushed arm against folding, "
                                          "F x 0.15 m ~ 8 N m/rad; the others stay soft, see CoupledController._posture_acc)")
    posture_contact_scale: float = Field(1.0, ge=0, description="posture stiffness factor once in contact (coupled: "
                                         "kept, it holds the pushed arm against folding, see CoupledController._posture_acc)")
    posture_kd: float | tuple[float, ...] = Field((5.0, 5.0, 4.0, 2.0, 2.0, 1.0), description="joint damping, N m s/rad: the "
                                          "drives' friction, which feedback linearisation cancels, put back")
    limit_margin: float = Field(0.15, ge=0, description="distance to a joint limit where the repulsion starts, rad")
    limit_kp: float = Field(3.0, ge=0, description="joint-limit repulsion, in units of the posture stiffness")
    stop_margin: float = Field(0.03, ge=0, description="coupled: the joints are stopped this far from their limits, rad")
    stop_rate: float = Field(1.0, gt=0, description="coupled: a joint approaches that stop no faster than "
                             "stop_rate x its distance to it, 1/s")
    speed_ratio: float = Field(0.9, gt=0, le=1, description="coupled: joint rates kept within this fraction of "
                               "the drives' speed limit")


class CoupledWeights(_Strict):
    """Weights W of the coupled strategy's weighted Jacobian (Eq. 18): a degree of freedom with a
    larger weight moves less. Vehicle DOFs are cheap so the vehicle carries the gross motion.

    They define the M(x) = J#^T M J# of the gain law k M(x)^-1 sigma (the whole UVMS's inertia
    along the task, for which Appendix B's k was designed). The acceleration-level inverse itself
    uses ``metric``: the inertia (default; the arm takes the fast corrections and the vehicle
    follows slowly, see CoupledController._solve) or these weights (the vehicle carries the
    task; saturates the thrusters as soon as the unactuated roll moves)."""

    vehicle_linear_weight: float = Field(1.0, gt=0, description="surge, sway, heave")
    vehicle_angular_weight: float = Field(50.0, gt=0, description="roll, pitch, yaw: expensive, so the "
                                          "end-effector is not steered by tilting the vehicle")
    joint_weight: float = Field(200.0, gt=0, description="arm joints")
    metric: Literal["inertia", "weights"] = Field("inertia", description="metric of the acceleration-level "
                                                  "inverse: the inertia (dynamically consistent) or the weights above")


class DecoupledArmGains(_Strict):
    """Decoupled strategy, manipulator side (ours: the paper gives one set of gains, Appendix B).

    The arm alone has an operational-space inertia M(x) of 2-20 kg, 10 to 100 times less than the
    whole UVMS's that Appendix B's k was set for: with k unchanged, the law k M(x)^-1 sigma would
    place the arm's poles at 12-120 rad/s, beyond the 10 Hz loop. ``k_scale`` scales Appendix B's
    k, and ``m_min`` bounds the M(x) the law sees from below, so that k M(x)^-1 stays within
    about 1 / T (10 1/s) in the folded postures where M(x) is smallest; in between it is 2-10
    1/s, which with Appendix B's c1 (8-17 1/s) gives well-damped sampled loops (with the
    rate-exact feedback linearisation of DecoupledController._arm, the arm's rates follow the
    command within one period). With k M(x)^-1 well below 1 / T (k_scale 0.05) the arm's
    position loops are underdamped (damping ratio 0.1-0.2) and the contact in the tangent plane
    limit-cycles."""

    k_scale: float = Field(0.5, gt=0, description="factor on Appendix B's k: k M(x)^-1 of 1-5 1/s for the arm")
    m_min: float = Field(6.0, ge=0, description="lower bound of the arm's M(x) in the gain law k M(x)^-1, kg")
    rho1_scale: float = Field(1.0, gt=0, description="factor on Appendix B's rho1 for the arm")
    phi_s: float | None = Field(None, gt=0, description="sigmoid width of s for the arm (None: SMCGains.phi_s)")
    speed_ratio: float = Field(0.9, gt=0, le=1, description="commanded joint rates within this fraction of the drives' limit")
    limit_rate: float = Field(2.0, gt=0, description="joint-limit velocity damper, qdot >= -k (q - q_min), 1/s")
    approach_margin: float = Field(0.03, ge=0, description="the end-effector keeps this distance from the object's "
                                   "surface until it is within approach_radius of the goal, m (0: off)")
    approach_radius: float = Field(0.15, gt=0, description="distance to the goal along the surface below which "
                                   "the end-effector may approach the surface, m")
    approach_rate: float = Field(1.0, gt=0, description="approach velocity bound per metre from the margin, 1/s")
    stall_error: float = Field(0.3, gt=0, description="end-effector error beyond which the arm is not following, m")
    stall_time: float = Field(10.0, ge=0, description="the arm holds (task failed) after this long beyond stall_error, s (0: never)")
    force_ramp: float = Field(3.0, ge=0, description="the force reference ramps up to F_des over this time, s")
    dls_sigma: float = Field(0.05, gt=0, description="smallest singular value of the arm Jacobian below which the "
                             "inverse is damped, m/rad")
    dls_lambda: float = Field(0.05, ge=0, description="damping of the inverse at a singularity, m/rad")


class Gains(_Strict):
    smc: SMCGains = SMCGains()
    coupled: CoupledWeights = CoupledWeights()
    arm: DecoupledArmGains = DecoupledArmGains()
    pilim: PILIMGains = PILIMGains()
    null: NullSpaceGains = NullSpaceGains()
