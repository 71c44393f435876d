"""Contact objects (uvms.sim.contact): plane, cylinder and sphere in the compiled plant.

Analytic penetration, normal and force of each shape; several objects at once; a push in a
short simulation against an independent NumPy implementation; energy through an undamped
bounce with the water off; one-line errors naming the argument.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import uvms
from uvms.dynamics import kernels as K
from uvms.errors import ConfigError
from uvms.sim.contact import CylinderContact, PlaneContact, SphereContact, contact_array

# The summary of `uvms run --strategy S --goal 2 0 -2 --stiffness 1e5 --force 50 --json` recorded
# before the contact objects replaced the kernel's single plane (commit 8002903).
PAPER_BEFORE = {
    "coupled": {
        "position_grms_m": 0.0016835578785741078,
        "position_grms_free_m": 0.0018700076357104007,
        "force_grms_n": 3.7156912021411475,
        "steady_force_n": 50.03019952408629,
        "contact_time_s": 55.6,
        "max_pitch_deg": 1.7827975765074,
        "max_joint_speed": 0.14658795877788286,
        "max_vehicle_force_ratio": 0.6537646898672602,
        "tangential_p2p_m": 1.3484556411924586e-05,
        "force_ripple_n": 0.06316923246707518,
    },
    "decoupled": {
        "position_grms_m": 0.023049503662230044,
        "position_grms_free_m": 0.03817604417888904,
        "force_grms_n": 5.514458086895954,
        "steady_force_n": 49.99906230213565,
        "contact_time_s": 55.0,
        "max_pitch_deg": 1.0642805397561088,
        "max_joint_speed": 0.4588279533276348,
        "max_vehicle_force_ratio": 0.674283758250386,
        "tangential_p2p_m": 1.9598214495708532e-06,
        "force_ripple_n": 0.0010142973127855726,
    },
}


def _unit(x):
    x = np.asarray(x, dtype=float)
    return x / np.linalg.norm(x)


def _perp(e, rng):
    """A random unit vector perpendicular to the unit vector e."""
    u = np.cross(e, rng.normal(size=3))
    return u / np.linalg.norm(u)


def _kernel(obj, p, v=(0.0, 0.0, 0.0)):
    f = np.zeros(3)
    d = K.contact_force(
        obj.array() if not isinstance(obj, np.ndarray) else obj, np.asarray(p, float), np.asarray(v, float), f
    )
    return f, d


def _check_point(obj, p, depth, u, tol):
    """Kernel and Python agree with the analytic penetration ``depth`` and outward normal u at p:
    F = Ke depth u inside, exactly zero outside. Returns whether p is inside."""
    f, d = _kernel(obj, p)
    assert d == pytest.approx(depth, abs=tol)
    assert obj.penetration(p) == pytest.approx(depth, abs=tol)
    np.testing.assert_allclose(obj.normal_at(p), -u, atol=tol)
    if depth > 0:
        np.testing.assert_allclose(f, obj.stiffness * depth * u, rtol=tol, atol=tol)
    else:
        assert np.array_equal(f, np.zeros(3))
    return depth > 0


# ---------------------------------------------------------------------- analytic, one object
def test_sphere_analytic():
    """d = R - |p - c|, F = Ke d (p - c)/|p - c| inside, exactly zero outside; normal_at points to the centre."""
    c, R, Ke = np.array([1.0, -0.5, 2.0]), 0.3, 2500.0
    s = SphereContact(tuple(c), R, stiffness=Ke)
    rng = np.random.default_rng(141)
    inside = 0
    for _ in range(200):
        u = _unit(rng.normal(size=3))
        rho = rng.uniform(0.01, 2.0 * R)
        p = c + rho * u
        inside += _check_point(s, p, R - rho, u, tol=1e-12)
    assert 60 < inside < 140
    # damping: Kd * penetration rate, never pulling
    sd = SphereContact(tuple(c), R, stiffness=Ke, damping=40.0)
    u = _unit([1.0, 2.0, -1.0])
    p = c + 0.25 * u
    f, _ = _kernel(sd, p, -0.1 * u)  # moving in: d_dot = +0.1
    np.testing.assert_allclose(f, (Ke * 0.05 + 40.0 * 0.1) * u, rtol=1e-12)
    f, _ = _kernel(sd, p, 10.0 * u)  # leaving fast: Ke d - Kd 10 < 0, clipped
    assert np.array_equal(f, np.zeros(3))


def test_infinite_cylinder_analytic():
    """Infinite cylinder: d = R - distance to the axis wherever along it, F radial outward."""
    a, e, R, Ke = np.array([0.0, 1.0, -1.0]), _unit([1.0, 1.0, 0.5]), 0.2, 4000.0
    cyl = CylinderContact(tuple(a), tuple(3.0 * e), R, stiffness=Ke)
    assert cyl.length is None and math.isinf(cyl.array()[0, K.C_HL])
    rng = np.random.default_rng(142)
    inside = 0
    for _ in range(200):
        u = _perp(e, rng)
        s, rho = rng.uniform(-50.0, 50.0), rng.uniform(0.005, 2.0 * R)
        p = a + s * e + rho * u
        inside += _check_point(cyl, p, R - rho, u, tol=1e-9)
    assert 60 < inside < 140


def test_finite_cylinder_caps_and_rim():
    """Finite cylinder: pushed out through the nearer surface (curved side or end cap); outside,
    -penetration is the distance to the solid (the rim beyond a cap)."""
    a, e, R, L, Ke = np.zeros(3), np.array([0.0, 0.0, 1.0]), 0.5, 2.0, 1000.0
    cyl = CylinderContact(tuple(a), tuple(e), R, stiffness=Ke, length=L)
    x = np.array([1.0, 0.0, 0.0])
    # near the +z cap, close to the axis: cap penetration 0.02 < radial 0.4
    p = np.array([0.1, 0.0, 0.98])
    f, d = _kernel(cyl, p)
    assert d == pytest.approx(0.02, abs=1e-14) and cyl.penetration(p) == pytest.approx(0.02, abs=1e-14)
    np.testing.assert_allclose(f, Ke * 0.02 * e, rtol=1e-12)
    np.testing.assert_allclose(cyl.normal_at(p), -e)
    # near the -z cap: pushed toward -z
    f, d = _kernel(cyl, -p)
    np.testing.assert_allclose(f, -Ke * 0.02 * e, rtol=1e-12)
    np.testing.assert_allclose(cyl.normal_at(-p), e)
    # mid-length near the side: radial
    p = np.array([0.47, 0.0, 0.3])
    f, d = _kernel(cyl, p)
    assert d == pytest.approx(0.03, abs=1e-14)
    np.testing.assert_allclose(f, Ke * 0.03 * x, rtol=1e-12)
    np.testing.assert_allclose(cyl.normal_at(p), -x)
    # outside beyond the cap, radially within: distance to the cap
    p = np.array([0.2, 0.0, 1.3])
    f, d = _kernel(cyl, p)
    assert np.array_equal(f, np.zeros(3)) and d == pytest.approx(-0.3, abs=1e-14)
    assert cyl.penetration(p) == pytest.approx(-0.3, abs=1e-14)
    # outside beyond cap and side: distance to the rim circle
    p = np.array([0.8, 0.0, 1.4])
    f, d = _kernel(cyl, p)
    assert np.array_equal(f, np.zeros(3)) and d == pytest.approx(-0.5, abs=1e-14)
    assert cyl.penetration(p) == pytest.approx(-0.5, abs=1e-14)
    np.testing.assert_allclose(cyl.normal_at(p), -_unit([0.3, 0.0, 0.4]), atol=1e-14)


def test_several_objects_sum():
    """Several objects: the force is the sum of each one's, the penetration the deepest; the
    rows of a contact array are independent (an empty row is no object)."""
    plane = PlaneContact((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), stiffness=1000.0, damping=5.0)
    sphere = SphereContact((0.05, 0.0, 0.0), 0.1, stiffness=3000.0, damping=2.0)
    cyl = CylinderContact((0.0, 0.05, 0.0), (0.0, 0.0, 1.0), 0.08, stiffness=2000.0, length=1.0)
    rng = np.random.default_rng(143)
    both = 0
    for _ in range(200):
        p = rng.uniform(-0.1, 0.1, 3)
        v = rng.normal(scale=0.2, size=3)
        parts = [_kernel(o, p, v) for o in (plane, sphere, cyl)]
        C = contact_array([plane, sphere, cyl], rows=5)
        f, d = _kernel(C, p, v)
        np.testing.assert_allclose(f, sum(fp for fp, _ in parts), rtol=1e-14, atol=1e-14)
        assert d == max(dp for _, dp in parts)
        both += sum(dp > 0 for _, dp in parts) >= 2
    assert both > 20
    f, d = _kernel(np.zeros((3, K.C_N)), np.zeros(3))
    assert np.array_equal(f, np.zeros(3)) and d == -math.inf


# ---------------------------------------------------------------------- in the plant
def _oracle_force(objs, p):
    """Independent NumPy contact force (no damping) by the closest-point construction: the point
    of each solid's surface nearest to p, the force Ke d along (p - nearest) / d."""
    f = np.zeros(3)
    for o in objs:
        if isinstance(o, SphereContact):
            w = p - np.asarray(o.center_W)
            d = o.radius - np.linalg.norm(w)
            if d > 0:
                f += o.stiffness * d * w / np.linalg.norm(w)
        elif isinstance(o, CylinderContact):
            e = _unit(o.axis_W)
            rel = p - np.asarray(o.point_W)
            s = rel @ e
            radial = rel - s * e
            h = math.inf if o.length is None else o.length / 2
            if np.linalg.norm(radial) < o.radius and abs(s) < h:
                side = p + (o.radius / np.linalg.norm(radial) - 1.0) * radial  # nearest point on the side
                cap = p + (np.sign(s) * h - s) * e  # nearest point on the nearer cap
                near = side if np.linalg.norm(side - p) <= np.linalg.norm(cap - p) else cap
                f += o.stiffness * (near - p)
        else:
            n = _unit(o.normal_W)
            d = (p - np.asarray(o.point_W)) @ n
            if d > 0:
                f -= o.stiffness * d * n
    return f


def test_push_in_simulation_matches_numpy(nessie):
    """A sphere and a pipe beside the tool: the plant applies their force as J^T f at the
    end-effector, and the logged force is the NumPy oracle's at the logged position."""
    model = nessie
    data = model.create_data()
    q0 = model.neutral()
    p_E = uvms.end_effector_pose(model, data, q0)[:3, 3]
    # the tool starts 2 cm inside a sphere whose centre is 13 cm ahead of it, and 1 cm inside a
    # horizontal pipe (axis along y) whose axis passes 9 cm below it (NED: +z is down)
    sphere = SphereContact(tuple(p_E + [0.13, 0.0, 0.0]), 0.15, stiffness=800.0)
    pipe = CylinderContact(tuple(p_E + [0.0, 0.3, 0.09]), (0.0, 1.0, 0.0), 0.1, stiffness=1500.0, length=2.0)
    objs = [sphere, pipe]
    sim = uvms.Simulator(model, contact=objs)
    dq, dv, fc = np.zeros(model.nq), np.zeros(model.nv), np.zeros(3)
    v0 = np.zeros(model.nv)
    K.plant_derivative(sim.data.P, sim.data.W, sim._C, (q0, v0), v0, (dq, dv), fc)
    f0 = _oracle_force(objs, p_E)
    np.testing.assert_allclose(fc, f0, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(f0, [-800.0 * 0.02, 0.0, -1500.0 * 0.01], rtol=1e-9)
    expected = uvms.forward_dynamics(model, data, q0, v0, v0, f_ee_W=f0)
    np.testing.assert_allclose(dv, expected, rtol=0, atol=1e-9)

    res = uvms.simulate(sim, uvms.ZeroController(model.nv), 3.0)
    oracle = np.array([_oracle_force(objs, p) for p in res.p_WE])
    np.testing.assert_allclose(res.f_contact_W, oracle, rtol=0, atol=1e-9)
    touching = np.linalg.norm(oracle, axis=1) > 0
    assert touching[0] and not touching.all(), "the run should push off into free motion"


def test_undamped_bounce_conserves_energy(single_body):
    """Water off (no added mass, damping, lift, restoring): a lone vehicle coasts into an
    undamped sphere and bounces off. The contact force is conservative (potential 1/2 Ke d^2),
    so 1/2 v^T M v + 1/2 Ke d^2 is constant wherever the force is smooth: between two samples
    both in contact or both free, to 1e-12 relative (round-off). RK4 loses its order across the
    kink of the force at touch and at release (the force is continuous, its slope is not):
    those two steps cost a few 1e-8 J (measured 2.2e-6 relative at dt = 1 ms, 6.5e-8 at
    0.25 ms), bounded here by 1e-5 relative overall."""
    model = single_body.rigid()
    data = model.create_data()
    q0 = model.neutral()
    p_E = uvms.end_effector_pose(model, data, q0)[:3, 3]
    Ke = 2000.0
    sphere = SphereContact(tuple(p_E + [0.52, 0.05, -0.03]), 0.5, stiffness=Ke)  # ~2 cm ahead of the tool
    v0 = np.zeros(model.nv)
    v0[0] = 0.05  # surge toward it
    res = uvms.simulate(uvms.Simulator(model, contact=sphere), uvms.ZeroController(model.nv), 2.0, q0=q0, v0=v0)

    def energy(q, v, p):
        return uvms.kinetic_energy(model, data, q, v) + 0.5 * Ke * max(sphere.penetration(p), 0.0) ** 2

    E = np.array([energy(q, v, p) for q, v, p in zip(res.q, res.v, res.p_WE)])
    touching = np.array([sphere.penetration(p) > 0 for p in res.p_WE])
    assert touching.any() and not touching[0] and not touching[-1], "it should touch and leave"
    R_WB = uvms.body_poses(model, data, res.q[-1])[0][0]
    assert (R_WB @ res.v[-1, :3])[0] < -0.01, "it should bounce back"
    np.testing.assert_allclose(E, E[0], rtol=1e-5)
    smooth = touching[1:] == touching[:-1]
    assert smooth.sum() >= 15
    np.testing.assert_allclose(E[1:][smooth], E[:-1][smooth], rtol=1e-12)


# ---------------------------------------------------------------------- errors
@pytest.mark.parametrize(
    "make, word",
    [
        (lambda: SphereContact((0, 0, 0), -1.0), "radius"),
        (lambda: SphereContact((0, 0), 1.0), "center_W"),
        (lambda: CylinderContact((0, 0, 0), (0, 0, 0), 0.1), "axis_W"),
        (lambda: CylinderContact((0, 0, 0), (1, 0, 0), 0.1, length=0.0), "length"),
        (lambda: CylinderContact((0, 0, 0), (1, 0, 0), 0.1, stiffness=float("nan")), "stiffness"),
        (lambda: PlaneContact((0, 0, 0), damping=-1.0), "damping"),
        (lambda: PlaneContact((0, 0, float("inf"))), "point_W"),
    ],
)
def test_contact_errors_name_the_argument(make, word):
    with pytest.raises(ConfigError, match=word) as exc:
        make()
    assert "\n" not in str(exc.value)


def test_simulator_contact_argument(nessie):
    plane = PlaneContact((2.0, 0.0, -2.0))
    with pytest.raises(ConfigError, match=r"^contact: "):
        uvms.Simulator(nessie, contact="plane")
    with pytest.raises(ConfigError, match=r"^contact\[1\]: "):
        uvms.Simulator(nessie, contact=[plane, 3.0])
    assert uvms.Simulator(nessie, contact=plane)._C.shape == (1, K.C_N)
    assert uvms.Simulator(nessie, contact=(plane, SphereContact((0, 0, 0), 1.0)))._C.shape == (2, K.C_N)
    assert uvms.Simulator(nessie)._C.shape == (0, K.C_N)
    assert uvms.PlaneContact is uvms.sim.PlaneContact is PlaneContact


@pytest.mark.parametrize("strategy", ["coupled", "decoupled"])
def test_paper_runs_unchanged(capsys, tmp_path, strategy):
    """The paper's stiff push on its plane, through the contact array: the summary of each
    strategy equals the one recorded with the former single-plane kernel to 1e-9 relative (the
    plane's arithmetic is the same; measured: identical to the last bit)."""
    from uvms.cli import main

    rc = main(
        [
            "run",
            "--strategy",
            strategy,
            "--goal",
            "2",
            "0",
            "-2",
            "--stiffness",
            "1e5",
            "--force",
            "50",
            "--json",
            "--out",
            str(tmp_path / "run"),
            "--no-animation",
        ]
    )
    out = capsys.readouterr().out
    assert rc == 0
    got = json.loads(out)
    assert got["success"] is True and got["contact"] is True
    for key, value in PAPER_BEFORE[strategy].items():
        assert got[key] == pytest.approx(value, rel=1e-9, abs=1e-15), key
