"""Controller gains, as validated configuration with the paper's values as defaults.

Appendix B of the paper gives the sliding-mode gains per operational-space axis
(x, y, z, roll, pitch, yaw); only the translational axes are controlled here, as in the paper's
Section 4 ("the translational degrees-of-freedom x, y and z of the end-effector are under
control"). The paper gives no gains for PILIM: ours are documented in docs/control.md.
"""
from __future__ import annotations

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
                                 "1/s (scaled by the task inertia); ours, see docs/control.md")
    phi_s: float = Field(1.0, gt=0, description="sigmoid width of the position sliding variable s (m/s)")
    phi_f: float = Field(200.0, gt=0, description="sigmoid width of the force sliding variable delta (N s)")


class PILIMGains(_Strict):
    """Vehicle PILIM controller (paper Eq. 5), per body axis [X, Y, Z, K, M, N]."""

    kpp: Vec6 = Field((0.3, 0.3, 0.3, 0.0, 0.6, 0.6), description="position loop, 1/s")
    kpv: Vec6 = Field((120.0, 250.0, 250.0, 0.0, 60.0, 60.0), description="velocity loop P, N s/m, N m s")
    kiv: Vec6 = Field((24.0, 50.0, 50.0, 0.0, 12.0, 12.0), description="velocity loop I, N/m, N m")
    speed_limit: Vec6 = Field((1.0, 1.0, 1.0, 0.5, 0.5, 0.5), description="nominal speeds (paper Sec. 4)")


class NullSpaceGains(_Strict):
    """Secondary tasks of the redundant controllers, in the null space of the 3-DOF task."""

    attitude_kp: float = Field(4.0, ge=0, description="vehicle roll/pitch/yaw levelling, 1/s^2")
    attitude_kd: float = Field(4.0, ge=0, description="vehicle angular rate damping, 1/s")
    vehicle_kd: float = Field(0.5, ge=0, description="vehicle linear velocity damping, 1/s")
    posture_kp: tuple[float, ...] = Field((40.0, 40.0, 30.0, 10.0, 10.0, 5.0), description="arm posture stiffness per joint, N m/rad")
    posture_kp_acc: float = Field(0.5, ge=0, description="decoupled arm: null-space posture, 1/s^2")
    posture_kd_acc: float = Field(1.0, ge=0, description="decoupled arm: null-space joint damping, 1/s")
    posture_contact_scale: float = Field(0.0, ge=0, description="posture stiffness factor once in contact; "
                                         "the drives' friction alone damps the null space there (docs/control.md)")
    posture_kd: tuple[float, ...] = Field((0.0, 0.0, 0.0, 0.0, 0.0, 0.0), description="added joint damping, N m s/rad (the drives' friction already damps)")
    limit_margin: float = Field(0.15, ge=0, description="distance to a joint limit where the repulsion starts, rad")
    limit_kp: float = Field(3.0, ge=0, description="joint-limit repulsion, in units of the posture stiffness")


class CoupledWeights(_Strict):
    """Weights W of the coupled strategy's weighted Jacobian (Eq. 18): a degree of freedom with a
    larger weight moves less. Vehicle DOFs are cheap so the vehicle carries the gross motion."""

    vehicle_linear_weight: float = Field(1.0, gt=0, description="surge, sway, heave")
    vehicle_angular_weight: float = Field(50.0, gt=0, description="roll, pitch, yaw: expensive, so the "
                                          "end-effector is not steered by tilting the vehicle")
    joint_weight: float = Field(200.0, gt=0, description="arm joints")


class DecoupledArmGains(_Strict):
    """Decoupled strategy, manipulator side. The arm alone has an operational-space inertia of
    1-7 kg, 10 to 100 times less than the whole UVMS that Appendix B's k was designed with; with
    k unchanged, k M(x)^-1 would place the arm's poles at 12-120 rad/s, beyond a 10 Hz loop.
    ``k_scale`` scales Appendix B's k for the arm (docs/control.md)."""

    k_scale: float = Field(0.05, gt=0)
    posture_kp: tuple[float, ...] = Field((10.0, 10.0, 8.0, 3.0, 3.0, 2.0), description="joint-limit repulsion scale, N m/rad")


class Gains(_Strict):
    smc: SMCGains = SMCGains()
    coupled: CoupledWeights = CoupledWeights()
    arm: DecoupledArmGains = DecoupledArmGains()
    pilim: PILIMGains = PILIMGains()
    null: NullSpaceGains = NullSpaceGains()
