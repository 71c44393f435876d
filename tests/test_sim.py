"""Simulation: energy and momentum invariants of the integrated plant, analytic single-body
motions, contact, determinism and divergence errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

import uvms
from uvms.dynamics import kernels as K


class ConstantController:
    """Holds one generalised command for the whole run."""

    def __init__(self, tau):
        self.tau = np.asarray(tau, dtype=float)

    def reset(self, meas):
        pass

    def __call__(self, meas):
        return self.tau.copy()

    def log(self):
        return {}


def mid_posture(model) -> np.ndarray:
    """Vehicle at the origin, level; joints at the middle of their ranges."""
    q = model.neutral()
    q[7:] = 0.5 * (model.lower + model.upper)
    return q


def world_momentum(model, data, q, v) -> np.ndarray:
    """Total spatial momentum (rigid bodies + entrained fluid) about the world origin, world axes.

    The first six rows of M v are the composite momentum in the vehicle frame (the vehicle's
    motion subspace is the identity); move it to the world frame with the vehicle pose.
    """
    h = uvms.mass_matrix(model, data, q)[:6] @ v
    R, p = uvms.body_poses(model, data, q)
    lin = R[0] @ h[:3]
    ang = R[0] @ h[3:] + np.cross(p[0], lin)
    return np.r_[lin, ang]


def integrate(model, q, v, dt, n_samples, steps_per_sample):
    """RK4 with no command and no contact, straight through the kernel; returns the samples."""
    data = model.create_data()
    C = np.zeros((0, K.C_N))  # contact off
    tau = np.zeros(model.nv)
    f = np.zeros(3)
    qs, vs = [q.copy()], [v.copy()]
    for _ in range(n_samples):
        rc = K.rk4_steps(data.P, data.W, C, (q, v), tau, K.RK4Step(dt, steps_per_sample, 100.0), f)
        assert rc == 0
        qs.append(q.copy())
        vs.append(v.copy())
    return data, np.array(qs), np.array(vs)


def v_free(model, scale: float = 1.0) -> np.ndarray:
    """0.2 m/s, ~0.2 rad/s on the vehicle and 0.3 rad/s on every joint, times ``scale``."""
    v = np.zeros(model.nv)
    v[:6] = [0.2, 0.1, -0.1, 0.2, -0.15, 0.1]
    v[6:] = 0.3 * np.array([1, -1, 1, 1, -1, 1])
    return scale * v


def ideal_fluid(model):
    """Added mass only: no damping, lift, restoring or joint friction (a conservative plant)."""
    return model.with_hydrodynamics(damping=False, lift=False, restoring=False, joint_friction=False)


# ---------------------------------------------------------------------- 6. energy
def test_free_motion_conserves_energy_and_momentum(nessie):
    """Ideal fluid (added mass only, no damping, lift, restoring, friction): 1/2 v^T M v and the
    Kirchhoff impulse (world spatial momentum of bodies + fluid) are invariants of the motion."""
    model = ideal_fluid(nessie)
    assert model.flags.added_mass
    # With no potential and no dissipation, scaling v0 by s only runs the same path s times
    # slower. At s = 1 the light wrist is whipped into its stops within ~2 s; at s = 0.15 the
    # 10 s run covers the first 1.5 s of that path, well inside the joint limits.
    q0, v0 = mid_posture(model), v_free(model, scale=0.15)
    data, qs, vs = integrate(model, q0.copy(), v0.copy(), dt=1e-3, n_samples=500, steps_per_sample=20)  # 10 s
    # plant stayed in the smooth regime: no end stop, no speed governor (none acts anyway with a
    # zero command, but the invariants below only hold if the stops never touched)
    assert np.all(qs[:, 7:] > model.lower) and np.all(qs[:, 7:] < model.upper)
    assert np.abs(vs[:, 6:]).max() < model.velocity_limit.min()
    E = np.array([uvms.kinetic_energy(model, data, q, v) for q, v in zip(qs, vs)])
    # RK4's local error at dt = 1 ms on motions of ~1 rad/s is ~1e-15 per step, ~1e-11 over
    # 10^4 steps; 1e-6 relative leaves room for the quaternion renormalisation and rounding
    # while any spurious power (a missing Coriolis term) would show at the 1e-2 level
    assert np.abs(E - E[0]).max() < 1e-6 * E[0], (E.min(), E.max())
    h = np.array([world_momentum(model, data, q, v) for q, v in zip(qs, vs)])
    assert np.abs(h - h[0]).max() < 1e-6 * np.linalg.norm(h[0])
    # the motion is not trivial: the arm moved a lot
    assert np.abs(qs[:, 7:] - qs[0, 7:]).max() > 0.5


@pytest.mark.parametrize("j", range(6))
def test_joint_end_stops_are_passive(nessie, j):
    """A joint driven into its end stop comes back with at most the kinetic energy it had.

    In the ideal fluid E_kin + 1/2 K x^2 can only decrease while the (clamped) spring-damper
    stop acts, and E_kin is conserved elsewhere; so E_kin(t) <= E_kin(0) at every sample. An
    end-stop damping too stiff for the explicit RK4 step violates this (the tool-roll joint,
    I = 1.3e-3 kg m^2, used to rebound with 28 x its energy at D = 20 N m s/rad, dt = 1 ms)."""
    model = ideal_fluid(nessie)
    data = model.create_data()
    for side in (+1, -1):
        q0 = mid_posture(model)
        q0[7 + j] = model.upper[j] if side > 0 else model.lower[j]
        v0 = np.zeros(model.nv)
        v0[6 + j] = 0.5 * side  # into the stop, below the 0.75 rad/s speed limit
        res = uvms.simulate(uvms.Simulator(model, control_rate=100.0), uvms.ZeroController(model.nv), 0.5, q0=q0, v0=v0)
        E = np.array([uvms.kinetic_energy(model, data, q, v) for q, v in zip(res.q, res.v)])
        # away from the stop RK4 conserves E to ~1e-12; inside it its error is dissipative
        assert E.max() <= E[0] * (1 + 1e-6), f"joint {j} side {side}: E_max / E_0 = {E.max() / E[0]:.3f}"
        assert res.v[-1, 6 + j] * side < 0, "the stop must push the joint back"
        assert np.all(res.q[-1, 7:] > model.lower) and np.all(res.q[-1, 7:] < model.upper)


def test_damped_motion_never_gains_energy(nessie):
    """With damping and joint friction on (restoring off; lift off because lift is not
    dissipative), kinetic energy is non-increasing."""
    model = nessie.with_hydrodynamics(restoring=False, lift=False)
    q0, v0 = mid_posture(model), v_free(model)
    data, qs, vs = integrate(model, q0, v0, dt=1e-3, n_samples=200, steps_per_sample=25)  # 5 s
    assert np.abs(vs[:, 6:]).max() < model.velocity_limit.min()
    E = np.array([uvms.kinetic_energy(model, data, q, v) for q, v in zip(qs, vs)])
    # each sample may be above the previous by rounding only (1e-9 relative)
    assert np.all(np.diff(E) <= 1e-9 * E[:-1]), np.diff(E).max()
    assert E[-1] < 0.5 * E[0]  # and it really dissipated


# ---------------------------------------------------------------------- 7. single body, analytic
def test_single_body_surge_acceleration(single_body):
    """A lone body at rest pushed by F along x: u_dot = F / (m + M_A[0, 0]) = F / (m - X_udot)."""
    F = 40.0
    m, ma = single_body.mass[0], single_body.added_mass_h[0, 0, 0]
    for model in (single_body, single_body.with_hydrodynamics(restoring=False)):
        dv = uvms.forward_dynamics(model, model.create_data(), model.neutral(), np.zeros(6), [F, 0, 0, 0, 0, 0])
        # exact up to the rounding of a 6x6 Cholesky solve
        np.testing.assert_allclose(dv, [F / (m + ma), 0, 0, 0, 0, 0], rtol=0, atol=1e-12)


def test_single_body_terminal_surge_speed(single_body):
    """Under a constant surge force the speed tends to the root of F = D_l u + D_q u^2."""
    F = 50.0
    dl, dq = single_body.linear_damping[0, 0], single_body.quadratic_damping[0, 0]
    u_inf = (-dl + math.sqrt(dl * dl + 4 * dq * F)) / (2 * dq)
    model = single_body.with_hydrodynamics(restoring=False)
    res = uvms.simulate(uvms.Simulator(model), ConstantController([F, 0, 0, 0, 0, 0]), 60.0)
    # linearised time constant (m + M_A) / (D_l + 2 D_q u) = 0.8 s: after 60 s the transient is
    # e^-75 and the RK4 error is ~1e-12, so 1e-6 relative (tighter than the 1 % asked) holds
    assert res.v[-1, 0] == pytest.approx(u_inf, rel=1e-6)
    assert u_inf > 1.0
    assert np.abs(res.v[:, 1:]).max() < 1e-12  # pure surge: no coupling into other axes
    assert np.all(np.diff(res.q[:, 0]) > 0)


def test_single_body_buoyant_rises(single_body):
    """20 % extra displacement: it accelerates upward (NED: z decreases) at
    (m - rho V) g / (m + M_A[2, 2]) and reaches the heave speed with (rho V - m) g = D_l w + D_q w^2."""
    model = single_body.perturbed(volume_scale=1.2)
    m, rho, g = model.mass[0], model.water_density, model.gravity
    net = (rho * model.volume[0] - m) * g  # 98.1 N of upward net force
    assert net > 0
    dv = uvms.forward_dynamics(model, model.create_data(), model.neutral(), np.zeros(6), np.zeros(6))
    np.testing.assert_allclose(dv, [0, 0, -net / (m + model.added_mass_h[0, 2, 2]), 0, 0, 0], rtol=0, atol=1e-12)
    res = uvms.simulate(uvms.Simulator(model), uvms.ZeroController(6), 20.0)
    z = res.q[:, 2]
    assert np.all(np.diff(z) < 0), "a positively buoyant body must rise monotonically"
    dl, dq = model.linear_damping[0, 2], model.quadratic_damping[0, 2]
    w_inf = (-dl + math.sqrt(dl * dl + 4 * dq * net)) / (2 * dq)
    # time constant (m + M_A) / (D_l + 2 D_q w) ~ 0.45 s, 20 s >> that: 1e-6 relative
    assert -res.v[-1, 2] == pytest.approx(w_inf, rel=1e-6)
    np.testing.assert_allclose(res.q[-1, 3:7], [0, 0, 0, 1], atol=1e-12)  # no moment: stays level


def test_single_body_rights_itself(single_body):
    """CoB 5 cm above the CoG: started at 0.3 rad roll, the body returns to level.

    Initial roll acceleration -BG W sin(phi) / (I_xx + K_pdot), then a damped oscillation."""
    model = single_body
    phi0 = 0.3
    q0 = model.neutral()
    q0[3:7] = [math.sin(phi0 / 2), 0.0, 0.0, math.cos(phi0 / 2)]
    W = model.mass[0] * model.gravity
    BG = model.com[0, 2] - model.cob[0, 2]
    assert BG == pytest.approx(0.05)
    Ixx = model.inertia_com[0, 0, 0] + model.added_mass_h[0, 3, 3]
    dv = uvms.forward_dynamics(model, model.create_data(), q0, np.zeros(6), np.zeros(6))
    np.testing.assert_allclose(dv, [0, 0, 0, -BG * W * math.sin(phi0) / Ixx, 0, 0], rtol=0, atol=1e-12)
    res = uvms.simulate(uvms.Simulator(model), uvms.ZeroController(6), 30.0, q0=q0)
    roll = res.rpy()[:, 0]
    assert roll[0] == pytest.approx(phi0, abs=1e-12)
    assert roll[1] < phi0  # heads back toward level
    # omega_n = sqrt(BG W / Ixx) = 3.1 rad/s, damping ratio ~0.2 from K_p = 3 N m s:
    # envelope 0.3 e^{-0.6 t}; after 30 s it is ~1e-9, so |roll| < 1e-4 is safe
    assert np.abs(roll[-50:]).max() < 1e-4
    assert roll.min() < -0.01  # it overshoots: the test sees the restoring oscillation
    np.testing.assert_allclose(res.q[-1, :3], 0.0, atol=1e-9)  # W = B: no drift


# ---------------------------------------------------------------------- 8. contact
def test_contact_force_kernel():
    """F = -Ke d n for penetration d > 0, exactly zero out of contact; damping never pulls."""
    plane = uvms.PlaneContact(point_W=(1.0, 0.5, -0.2), normal_W=(2.0, 0.0, 1.0), stiffness=1500.0)
    C = plane.array()
    n = np.array([2.0, 0.0, 1.0]) / math.sqrt(5.0)
    rng = np.random.default_rng(81)
    f = np.zeros(3)
    inside = outside = 0
    for _ in range(200):
        p = np.array(plane.point_W) + rng.uniform(-0.1, 0.1, 3)
        vel = rng.normal(size=3)
        d_true = (p - np.array(plane.point_W)) @ n
        d = K.contact_force(C, p, vel, f)
        assert d == pytest.approx(d_true, abs=1e-15)
        if d_true > 0:
            inside += 1
            np.testing.assert_allclose(f, -1500.0 * d_true * n, rtol=1e-14, atol=1e-14)
        else:
            outside += 1
            assert np.array_equal(f, np.zeros(3))
    assert inside > 20 and outside > 20
    # damping adds Kd d_dot along the normal but the force is clipped at zero (no adhesion)
    Cd = uvms.PlaneContact(point_W=(0, 0, 0), normal_W=(1, 0, 0), stiffness=1000.0, damping=50.0).array()
    K.contact_force(Cd, np.array([0.01, 0, 0]), np.array([0.1, 0, 0]), f)
    np.testing.assert_allclose(f, [-(1000.0 * 0.01 + 50.0 * 0.1), 0, 0], rtol=1e-14)
    K.contact_force(Cd, np.array([0.01, 0, 0]), np.array([-1.0, 0, 0]), f)
    assert np.array_equal(f, np.zeros(3))
    # off: no force anywhere
    K.contact_force(np.zeros((0, K.C_N)), np.array([5.0, 0, 0]), np.zeros(3), f)
    assert np.array_equal(f, np.zeros(3))


def test_contact_in_simulation(nessie):
    """End-effector started 2 cm into a wall: the logged force is Ke x penetration at every
    sample, zero once the UVMS bounces off, and the plant applies it as J^T f."""
    model = nessie
    data = model.create_data()
    q0 = model.neutral()
    p_E = uvms.end_effector_pose(model, data, q0)[:3, 3]
    n = np.array([1.0, 0.0, 0.0])
    Ke, d0 = 1000.0, 0.02
    plane = uvms.PlaneContact(point_W=tuple(p_E - d0 * n), normal_W=tuple(n), stiffness=Ke)
    sim = uvms.Simulator(model, contact=plane)
    # the plant derivative applies the contact force as an end-effector force
    dq, dv, fc = np.zeros(model.nq), np.zeros(model.nv), np.zeros(3)
    K.plant_derivative(
        sim.data.P, sim.data.W, plane.array(), (q0, np.zeros(model.nv)), np.zeros(model.nv), (dq, dv), fc
    )
    np.testing.assert_allclose(fc, -Ke * d0 * n, rtol=1e-12)
    expected = uvms.forward_dynamics(model, data, q0, np.zeros(model.nv), np.zeros(model.nv), f_ee_W=fc)
    np.testing.assert_allclose(dv, expected, rtol=0, atol=1e-12)

    # the wrist sensor reads the same force in the end-effector frame, no torque (point contact)
    meas = sim.sense(0.0, q0, np.zeros(model.nv), fc)
    R_WE = uvms.end_effector_pose(model, data, q0)[:3, :3]
    np.testing.assert_allclose(meas.wrench_E, np.r_[R_WE.T @ fc, 0, 0, 0], rtol=0, atol=1e-12)

    res = uvms.simulate(sim, uvms.ZeroController(model.nv), 3.0)
    np.testing.assert_allclose(res.f_contact_W[0], -Ke * d0 * n, rtol=1e-12)
    pen = (res.p_WE - np.array(plane.point_W)) @ n
    expected_f = -Ke * np.maximum(pen, 0.0)[:, None] * n
    # same state, same formula: agreement to rounding of Ke * d (1e3 * 1e-16 ~ 1e-13 N)
    np.testing.assert_allclose(res.f_contact_W, expected_f, rtol=0, atol=1e-9)
    out = pen <= 0
    assert out.any() and (~out).any(), "the run should visit both contact and free motion"
    assert np.array_equal(res.f_contact_W[out], np.zeros((out.sum(), 3)))


# ---------------------------------------------------------------------- 9. determinism
def test_runs_are_bit_identical(nessie):
    model = nessie.with_current([0.2, 0.05, 0.0])
    p_E = uvms.end_effector_pose(model, model.create_data(), model.neutral())[:3, 3]
    # the UVMS is slightly heavy and sinks: a "seabed" 5 cm below the tool, normal down (NED +z)
    plane = uvms.PlaneContact(
        point_W=tuple(p_E + [0, 0, 0.05]), normal_W=(0.0, 0.0, 1.0), stiffness=2000.0, damping=20.0
    )

    def run():
        return (
            uvms.simulate(uvms.Simulator(model, contact=plane), uvms.ZeroController(model.nv), 5.0)
            .to_pandas()
            .to_numpy()
        )

    a, b = run(), run()
    assert a.shape == (51, b.shape[1])
    assert np.array_equal(a, b)
    res = uvms.simulate(uvms.Simulator(model, contact=plane), uvms.ZeroController(model.nv), 5.0)
    assert np.abs(res.f_contact_W).max() > 0  # the contact path was exercised


# ---------------------------------------------------------------------- 11. divergence
class NaNAfter:
    def __init__(self, nv, t_bad, j):
        self.nv, self.t_bad, self.j = nv, t_bad, j

    def reset(self, meas):
        pass

    def __call__(self, meas):
        tau = np.zeros(self.nv)
        if meas.t >= self.t_bad - 1e-12:
            tau[self.j] = np.nan
        return tau

    def log(self):
        return {}


def test_nan_command_raises_simulation_error(nessie):
    sim = uvms.Simulator(nessie)
    with pytest.raises(uvms.SimulationError) as ei:
        uvms.simulate(sim, NaNAfter(nessie.nv, 0.5, 7), 2.0)
    msg = str(ei.value)
    assert "t = 0.500 s" in msg and "tau[7]" in msg and "nan" in msg
    assert ei.value.time_s == pytest.approx(0.5)
    assert ei.value.what == "command tau[7]"


def test_blow_up_raises_simulation_error(nessie):
    """1e7 N of surge on a 70 kg vehicle exceeds max_speed (100 m/s) within the first
    control period; the error says when and which velocity diverged."""
    sim = uvms.Simulator(nessie)
    tau = np.zeros(nessie.nv)
    tau[0] = 1e7
    with pytest.raises(uvms.SimulationError) as ei:
        uvms.simulate(sim, ConstantController(tau), 1.0)
    err = ei.value
    msg = str(err)
    assert 0 < err.time_s <= 0.1
    assert f"t = {err.time_s:.3f} s" in msg
    assert "v[0]" in msg and "blow-up" in msg
    assert err.what.startswith("state v[0]")


def test_speed_limit_impulse_keeps_momentum_and_removes_energy():
    """A joint driven above its 0.75 rad/s limit is brought back to it by an internal impulse:
    the system's momentum (the vehicle rows of M v, at fixed q) is unchanged, kinetic energy drops."""
    from uvms.dynamics import kernels as K

    model = uvms.load_model("nessie-hdt")
    data = model.create_data()
    rng = np.random.default_rng(11)
    q = model.neutral()
    q[7:] = [0.2, -0.6, 1.1, 0.3, -0.5, 0.1]
    v = rng.normal(scale=0.1, size=model.nv)
    v[8] = 2.0  # elbow well above its limit
    v[10] = -1.5  # wrist pitch too
    M = uvms.mass_matrix(model, data, q)
    h0, e0 = (M @ v)[:6].copy(), 0.5 * v @ M @ v
    assert K.speed_limit_impulse(data.P, data.W, q, v)
    # two Gauss-Seidel sweeps: the coupling between the two joints leaves a residual ~1e-3 rad/s
    assert np.all(np.abs(v[6:]) <= model.velocity_limit + 2e-3)
    np.testing.assert_allclose((M @ v)[:6], h0, rtol=0, atol=1e-10)  # internal impulses only
    assert 0.5 * v @ M @ v < e0


class _ConstSurge:
    def __init__(self, nv, force):
        self.tau = np.zeros(nv)
        self.tau[0] = force

    def reset(self, meas):
        pass

    def __call__(self, meas):
        return self.tau

    def log(self):
        return {}


def test_thruster_lag_delays_and_filters_the_vehicle_force():
    """With a one-sample delay nothing moves in the first period; in the second, the surge impulse
    is (1 - a) F T with a = exp(-2 pi f_c T) (first-order hold of the filter, per period)."""
    import math

    model = uvms.load_model("nessie-hdt").with_hydrodynamics(
        added_mass=True, damping=False, lift=False, restoring=False, joint_friction=False
    )
    F, T = 40.0, 0.1
    sim = uvms.Simulator(model, thrusters=uvms.ThrusterLag(cutoff_hz=0.55, delay_ticks=1))
    r = uvms.simulate(sim, _ConstSurge(model.nv, F), 0.2)
    assert np.all(r.v[1] == 0.0)  # t = 0.1 s: the command has not arrived
    a = math.exp(-2 * math.pi * 0.55 * T)
    Minv = np.linalg.inv(uvms.mass_matrix(model, model.create_data(), model.neutral()))
    expected = Minv[0, 0] * (1 - a) * F * T  # at rest, from the neutral pose: M is constant to O(v)
    assert r.v[2, 0] == pytest.approx(expected, rel=1e-3)
    with pytest.raises(uvms.ConfigError, match="cutoff_hz"):
        uvms.ThrusterLag(cutoff_hz=-1.0)
