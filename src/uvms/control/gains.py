"""Controller gains, as validated configuration with the paper's values as defaults.

Appendix B of the paper gives the sliding-mode gains per operational-space axis
(x, y, z, roll, pitch, yaw); only the translational axes are controlled here, as in the paper's
Section 4 ("the translational degrees-of-freedom x, y and z of the end-effector are under
control"). The paper gives no gains for PILIM: ours are documented in docs/control.md.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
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
    force_damping: float = Field(
        3.0,
        ge=0,
        description="damping along the contact normal once force control is on, "
        "1/s (decoupled: a force M_n c v_n; coupled: an acceleration -c v_n); ours, see docs/control.md",
    )
    tangent_damping: float = Field(
        1.0,
        ge=0,
        description="damping along the contact plane once force control is "
        "on, an acceleration -c v_t of the end-effector, 1/s, both strategies (ours: "
        "the Appendix B law's own damping k M(x)^-1 is 0.5-0.7 1/s; without it the "
        "decoupled strategy's lateral mode at (2, 0, -2) grows; see docs/control.md)",
    )
    force_rise_time: float = Field(
        1.0,
        ge=0,
        description="coupled: the force feed-forward F_des rises over this time "
        "from the start of force control, s (0: a step)",
    )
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

    kpp: Vec6 = Field((1.0, 1.0, 1.0, 1.0, 1.0, 1.0), description="position loop, 1/s")
    kpv: Vec6 = Field(
        (400.0, 700.0, 700.0, 34.0, 250.0, 220.0),
        description="velocity loop P, N s/m, N m s "
        "(roll: used only where the model has roll authority, vehicle_force_limits K > 0; "
        "Nessie has none, and the paper's Eq. 5 leaves roll out)",
    )
    kiv: Vec6 = Field((400.0, 700.0, 700.0, 34.0, 250.0, 220.0), description="velocity loop I, N/m, N m")
    speed_limit: Vec6 = Field((1.0, 1.0, 1.0, 0.5, 0.5, 0.5), description="nominal speeds (paper Sec. 4)")
    stop_decel: float = Field(
        0.03,
        ge=0,
        description="at the switch the vehicle's reference brakes to rest at "
        "this deceleration, m/s^2 (0: an immediate hold, Algorithm 1 literally)",
    )
    design_inertia: Vec6 = Field(
        (86.0, 181.0, 172.0, 7.5, 48.7, 44.4),
        description="the vehicle inertia per "
        "axis the gains above are set for, kg, kg m^2: the paper's vehicle's, Nessie VII's (rigid + added mass + "
        "the stowed arm, diagonal of the estimated M); see sized_pilim",
    )
    inertia_band: float | None = Field(
        1.5,
        ge=1,
        description="sized_pilim: kpv and kiv are kept while the model's "
        "inertia is within this factor of design_inertia and scaled with it beyond "
        "(None: never scaled)",
    )


def band_scale(r, band: float):
    """The factor a gain designed for one plant gets on a plant ``r`` times as heavy: 1 while r is
    within ``band`` of 1 (the design's margins cover it: the controller's estimate of the design
    plant itself, 3% heavy by default, keeps its gains exactly), r / band above, r band below
    (continuous)."""
    r = np.asarray(r, dtype=float)
    return np.where(r > band, r / band, np.where(r < 1.0 / band, r * band, 1.0))


def sized_pilim(g: PILIMGains, inertia) -> PILIMGains:
    """PILIM gains sized for a vehicle of diagonal inertia ``inertia`` (6: the estimated model's
    M[:6, :6] diagonal at the start, rigid + added mass + arm; kg, kg m^2).

    The rule: a sampled velocity loop's behaviour is set by its gain per sample, kpv T / M (and
    the integral's zero kiv / kpv), not by kpv itself. The defaults put kpv T / M at 0.4-0.5
    for ``design_inertia`` (Nessie, PILIMGains). For another vehicle, kpv and kiv are scaled per
    axis by the inertia ratio r = M / design_inertia beyond the band ``inertia_band`` (b,
    :func:`band_scale`), so kpv T / M stays within a factor b of the design's per-sample gain:
    Nessie's estimate (within a few % of the design) keeps its gains exactly; the BlueROV2 Heavy (21-28 kg in translation, 0.6-0.8 kg m^2 in pitch
    and yaw: r = 0.013-0.24) gets gains 6 to 50 times smaller, where the design's would give
    kpv T / M of 2-37 (unstable at 10 Hz). kpp (1/s), the speed limits and stop_decel are rates
    and stay; the saturation limits are the model's own."""
    if g.inertia_band is None:
        return g
    f = band_scale(np.asarray(inertia, dtype=float) / np.asarray(g.design_inertia, dtype=float), g.inertia_band)
    if np.all(f == 1.0):
        return g
    return g.model_copy(
        update={
            "kpv": tuple(float(x) for x in np.array(g.kpv) * f),
            "kiv": tuple(float(x) for x in np.array(g.kiv) * f),
        }
    )


def sized_m_min(g: DecoupledArmGains, arm_mass: float) -> float:
    """The bound m_min of the decoupled arm's gain law k M(x)^-1 for an arm of ``arm_mass`` kg
    (every body but the vehicle, in the estimated model).

    The rule: an arm's operational-space inertia M(x) = J#^T M J# scales with its mass at a given
    geometry, and m_min is the M(x) of the folded postures where the law would exceed the loop's
    1 / T (DecoupledArmGains), so it scales with the arm's mass: m_min (arm_mass / design_arm_mass),
    beyond the band ``mass_band`` (:func:`band_scale`: the paper's HDT arm, 9.27 kg estimated, keeps
    6 kg exactly). On the Reach Alpha 5 (1.12 kg, 1.15 kg estimated; M(x) 0.33-0.85 kg along the
    contact normal) the unscaled 6 kg bound held k M(x)^-1 at 4-11 1/s in every posture, the
    arm stalled short of the goal (no contact); scaled to 1.15 kg it reaches and holds still
    (tests/test_bluerov_control.py; 0.94 and 2.4 kg did as well, 6 kg did not)."""
    if g.design_arm_mass is None:
        return g.m_min
    return g.m_min * float(band_scale(float(arm_mass) / g.design_arm_mass, g.mass_band))


class NullSpaceGains(_Strict):
    """Secondary tasks of the redundant controllers, in the null space of the 3-DOF task."""

    attitude_kp: float = Field(
        4.0,
        ge=0,
        description="vehicle pitch levelling and yaw hold, 1/s^2 (coupled: roll "
        "is left to its restoring moment, see uvms.control.kernels.coupled_tick)",
    )
    attitude_kd: float = Field(4.0, ge=0, description="vehicle angular rate damping, 1/s")
    design_inertia: float = Field(
        46.5,
        gt=0,
        description="the vehicle's pitch and yaw inertia the attitude gains "
        "are set for, kg m^2 (the paper's vehicle's, mean of the two; see sized_gains)",
    )
    attitude_bound: float = Field(
        0.4,
        gt=0,
        description="sized_gains: sqrt(attitude_kp) T is kept at or below this (0.4 at 10 Hz: attitude_kp <= 16 1/s^2)",
    )
    vehicle_kp: float = Field(
        0.3,
        ge=0,
        description="coupled: vehicle pulled to where the arm at its posture reaches the end-effector reference, 1/s^2",
    )
    vehicle_kd: float = Field(1.0, ge=0, description="coupled: vehicle velocity to the end-effector reference's, 1/s")
    vehicle_ki: float = Field(0.03, ge=0, description="coupled: integral of that vehicle position error, 1/s^3")
    posture_kp: float | tuple[float, ...] = Field(
        2.0,
        description="arm posture stiffness, N m/rad: one value for every "
        "joint or one per joint (a model file sets its arm's own in scenario.defaults: "
        "a joint that holds the pushed arm against folding needs about F x its "
        "distance to the tip, see uvms.control.kernels.coupled_tick)",
    )
    posture_contact_scale: float = Field(
        1.0,
        ge=0,
        description="posture stiffness factor once in contact (coupled: "
        "kept, it holds the pushed arm against folding, see uvms.control.kernels.coupled_tick)",
    )
    posture_kd: float | tuple[float, ...] = Field(
        3.0,
        description="joint damping, N m s/rad, one value or one per "
        "joint: the drives' friction, which feedback linearisation cancels, put back",
    )
    limit_margin: float = Field(0.15, ge=0, description="distance to a joint limit where the repulsion starts, rad")
    limit_kp: float = Field(3.0, ge=0, description="joint-limit repulsion, in units of the posture stiffness")
    stop_margin: float = Field(
        0.03, ge=0, description="coupled: the joints are stopped this far from their limits, rad"
    )
    stop_rate: float = Field(
        1.0,
        gt=0,
        description="coupled: a joint approaches that stop no faster than stop_rate x its distance to it, 1/s",
    )
    speed_ratio: float = Field(
        0.9, gt=0, le=1, description="coupled: joint rates kept within this fraction of the drives' speed limit"
    )


class CoupledWeights(_Strict):
    """Weights W of the coupled strategy's weighted Jacobian (Eq. 18): a degree of freedom with a
    larger weight moves less. Vehicle DOFs are cheap so the vehicle carries the gross motion.

    They define the M(x) = J#^T M J# of the gain law k M(x)^-1 sigma (the whole UVMS's inertia
    along the task, for which Appendix B's k was designed). The acceleration-level inverse itself
    uses ``metric``: the inertia (default; the arm takes the fast corrections and the vehicle
    follows slowly, see uvms.control.kernels._coupled_solve) or these weights (the vehicle carries the
    task; saturates the thrusters as soon as the unactuated roll moves)."""

    vehicle_linear_weight: float = Field(1.0, gt=0, description="surge, sway, heave")
    vehicle_angular_weight: float = Field(
        50.0, gt=0, description="roll, pitch, yaw: expensive, so the end-effector is not steered by tilting the vehicle"
    )
    joint_weight: float = Field(200.0, gt=0, description="arm joints")
    metric: Literal["inertia", "weights"] = Field(
        "inertia",
        description="metric of the acceleration-level "
        "inverse: the inertia (dynamically consistent) or the weights above",
    )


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
    m_min: float = Field(
        6.0,
        ge=0,
        description="lower bound of the arm's M(x) in the gain law k M(x)^-1, kg, for "
        "an arm of design_arm_mass (scaled with the arm's mass, sized_m_min)",
    )
    design_arm_mass: float | None = Field(
        9.0,
        gt=0,
        description="the arm mass m_min is set for, kg (the paper's HDT arm); None: m_min as given on every arm",
    )
    mass_band: float = Field(
        1.5,
        ge=1,
        description="sized_m_min: m_min is kept for an arm within this factor "
        "of design_arm_mass and scaled with its mass beyond",
    )
    rho1_scale: float = Field(1.0, gt=0, description="factor on Appendix B's rho1 for the arm")
    phi_s: float | None = Field(None, gt=0, description="sigmoid width of s for the arm (None: SMCGains.phi_s)")
    speed_ratio: float = Field(
        0.9, gt=0, le=1, description="commanded joint rates within this fraction of the drives' limit"
    )
    limit_rate: float = Field(2.0, gt=0, description="joint-limit velocity damper, qdot >= -k (q - q_min), 1/s")
    approach_margin: float = Field(
        0.03,
        ge=0,
        description="the end-effector keeps this distance from the object's "
        "surface until it is within approach_radius of the goal, m (0: off)",
    )
    approach_radius: float = Field(
        0.15,
        gt=0,
        description="distance to the goal along the surface below which the end-effector may approach the surface, m",
    )
    approach_rate: float = Field(1.0, gt=0, description="approach velocity bound per metre from the margin, 1/s")
    stall_error: float = Field(0.3, gt=0, description="end-effector error beyond which the arm is not following, m")
    stall_time: float = Field(
        10.0, ge=0, description="the arm holds (task failed) after this long beyond stall_error, s (0: never)"
    )
    force_ramp: float = Field(3.0, ge=0, description="the force reference ramps up to F_des over this time, s")
    dls_sigma: float = Field(
        0.05, gt=0, description="smallest singular value of the arm Jacobian below which the inverse is damped, m/rad"
    )
    dls_lambda: float = Field(0.05, ge=0, description="damping of the inverse at a singularity, m/rad")


class Gains(_Strict):
    """Every gain of the two strategies, one block per law: ``smc`` the sliding-mode position and
    force laws, ``coupled`` the coupled strategy's Jacobian weights, ``arm`` the decoupled arm,
    ``pilim`` the decoupled vehicle, ``null`` the null-space tasks."""

    smc: SMCGains = SMCGains()
    coupled: CoupledWeights = CoupledWeights()
    arm: DecoupledArmGains = DecoupledArmGains()
    pilim: PILIMGains = PILIMGains()
    null: NullSpaceGains = NullSpaceGains()


def sized_gains(gains: Gains, model, period: float) -> Gains:
    """``gains`` sized for ``model`` (the controller's estimated model) at the control ``period``:
    the coupled strategy's null-space attitude law (the decoupled strategy sizes its own PILIM
    and arm bound at reset, :func:`sized_pilim`, :func:`sized_m_min`).

    The attitude law is an acceleration, kp (att error) + kd (rate), through the vehicle's
    inertia I, so its stiffness kp I (N m/rad) falls with I while the disturbances it must hold
    (the restoring and arm moments) fall less: on the BlueROV2 Heavy (I = 0.45-0.6 kg m^2 in
    pitch and yaw, about 100 times less than Nessie's 54) 4 1/s^2 is 2 N m/rad, and the vehicle pitched 22 deg while the
    arm unfolded. The rule: kp is scaled by 1 / band_scale(I / design_inertia, 1.5) (1 for
    Nessie's estimate), up to the sampled loop's bound sqrt(kp) T <= attitude_bound; kd keeps the
    damping ratio (kd scales with sqrt(kp))."""
    from uvms.control.cache import neutral_mass_diagonal

    g = gains.null
    r = float(np.mean(neutral_mass_diagonal(model)[4:6])) / g.design_inertia
    f = float(1.0 / band_scale(r, 1.5))
    if f == 1.0 or g.attitude_kp <= 0.0:
        return gains
    kp = min(g.attitude_kp * f, max(g.attitude_kp, (g.attitude_bound / period) ** 2))
    kd = g.attitude_kd * float(np.sqrt(kp / g.attitude_kp))
    return gains.model_copy(update={"null": g.model_copy(update={"attitude_kp": kp, "attitude_kd": kd})})
