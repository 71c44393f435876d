"""Coulomb friction at the contact objects (uvms.sim.contact, ``friction=(mu_s, mu_k)``).

A lone vehicle with the water off (the fixture ``single_body``, rigid: nothing but its inertia)
holds its tool point on a plane with a force applied at that point: the analytic stick (the
point stays within the tangential spring's deflection F_t / Ke, no drift over 30 s) and slip
(it slides against mu_k f_n exactly), the stick/slip threshold at mu_s f_n (1%), energy that
friction only takes away, the wrist F/T wrench against an independent computation, and the
API: errors naming the argument, the scenario key and the CLI flag, friction 0 the frictionless
code path.
"""

from __future__ import annotations

import numpy as np
import pytest

import uvms
from uvms.dynamics import kernels as K
from uvms.errors import ConfigError
from uvms.sim.contact import CylinderContact, PlaneContact, SphereContact

FN = 50.0  # N, the normal push
KE = 1e4  # N/m
KD = 500.0  # N s/m (the normal and tangential damping; critical on 50 kg: 1414)
MU_S, MU_K = 0.5, 0.3


class _Push:
    """A lone vehicle pressing its tool point on the plane x = x_E (normal +x) with the world force
    (FN, Fy(t), 0) applied at that point, its attitude held by a PD (a torque only)."""

    def __init__(self, model, friction=(MU_S, MU_K), damping=KD, control_rate=100.0):
        self.model = model
        self.data = model.create_data()
        self.q = model.neutral()
        self.v = np.zeros(model.nv)
        self.p0 = uvms.end_effector_pose(model, self.data, self.q)[:3, 3].copy()
        self.plane = PlaneContact(tuple(self.p0), (1.0, 0.0, 0.0), stiffness=KE, damping=damping, friction=friction)
        self.sim = uvms.Simulator(model, dt=1e-3, control_rate=control_rate, contact=self.plane)
        self.f_W = self.sim.initial_contact(self.q, self.v)
        self.period = 1.0 / control_rate

    def tau(self, Fy: float) -> np.ndarray:
        q, v = self.q, self.v
        R = uvms.body_poses(self.model, self.data, q)[0][0]
        s = 1.0 if q[6] >= 0 else -1.0
        F_B = R.T @ np.array([FN, Fy, 0.0])
        tau = np.zeros(self.model.nv)
        tau[:3] = F_B
        tau[3:6] = np.cross(self.model.p_ee, F_B) - 4000.0 * s * q[3:6] - 500.0 * v[3:6]
        return tau

    def run(self, duration: float, Fy_of):
        """Step for ``duration`` s; per period: time at its end, tool point, contact force, mode,
        the applied Fy."""
        out = {"t": [], "p": [], "f": [], "mode": [], "Fy": []}
        for k in range(int(round(duration / self.period))):
            t = k * self.period
            Fy = Fy_of(t)
            self.f_W = self.sim.step(self.q, self.v, self.tau(Fy), t)
            out["t"].append(t + self.period)
            out["p"].append(uvms.end_effector_pose(self.model, self.data, self.q)[:3, 3].copy())
            out["f"].append(self.f_W.copy())
            out["mode"].append(self.sim._C[0, K.C_MODE])
            out["Fy"].append(Fy)
        return {k: np.array(v) for k, v in out.items()}


@pytest.fixture
def rigid(single_body):
    return single_body.rigid()


def _tangential(f):
    return np.hypot(f[:, 1], f[:, 2])


# ---------------------------------------------------------------------- stick and slip
def test_stick_holds_within_the_spring_deflection_without_drift(rigid):
    """A tangential load of 0.8 mu_s f_n, ramped in over 5 s and held 35 s: the contact sticks
    throughout, the tool point sits at the spring's deflection F_t / Ke from where it touched
    (1%), and does not creep: it moves less than 1e-9 m over the 30 s (a velocity-regularised
    law would creep at its stiction tolerance) from 10 s on."""
    Ft = 0.8 * MU_S * FN
    push = _Push(rigid)
    y0 = push.p0[1]
    r = push.run(40.0, lambda t: Ft * min(t / 5.0, 1.0))
    assert np.all(r["mode"] == K.FM_STICK)
    hold = r["t"] >= 5.0 + 1e-9
    deflection = r["p"][hold, 1] - y0
    assert np.max(np.abs(deflection)) <= 1.01 * Ft / KE
    settled = r["t"] >= 10.0 - 1e-9
    assert abs(r["p"][settled, 1][-1] - y0 - Ft / KE) < 0.01 * Ft / KE
    assert np.ptp(r["p"][settled, 1]) < 1e-9, "stuck: no drift over the hold"
    np.testing.assert_allclose(_tangential(r["f"][settled]), Ft, rtol=1e-6)
    assert r["t"][-1] - r["t"][settled][0] >= 30.0 - 1e-9


def test_slip_slides_against_the_kinetic_force(rigid):
    """A tangential load of 1.2 mu_s f_n: the point slides (metres, not the spring's
    millimetres) and, while it slips, the tangential force is mu_k f_n to round-off."""
    Ft = 1.2 * MU_S * FN
    push = _Push(rigid)
    r = push.run(6.0, lambda t: Ft * min(t / 2.0, 1.0))
    slip = r["mode"] == K.FM_SLIP
    assert slip.sum() > 100
    np.testing.assert_allclose(_tangential(r["f"][slip]) / np.abs(r["f"][slip, 0]), MU_K, rtol=1e-12)
    assert r["p"][-1, 1] - push.p0[1] > 100 * Ft / KE
    assert np.all(np.diff(r["p"][slip, 1]) > 0), "it slides one way, with the load"


def test_stick_slip_threshold_at_mu_s_fn(rigid):
    """A slow tangential ramp (0.5 N/s, sampled at 100 Hz): the contact slips first when the load
    reaches mu_s f_n, within 1%; until then the friction force follows the load and stays at or
    below mu_s f_n."""
    push = _Push(rigid)
    rate = 0.5
    r = push.run(60.0, lambda t: rate * t)
    slip = r["mode"] == K.FM_SLIP
    assert slip.any() and not slip[0]
    k = int(np.argmax(slip))
    threshold = MU_S * FN
    assert abs(r["Fy"][k] - threshold) <= 0.01 * threshold
    ratio = _tangential(r["f"][:k]) / np.abs(r["f"][:k, 0])
    assert ratio.max() <= MU_S * (1 + 1e-12)
    assert ratio.max() >= 0.99 * MU_S


# ---------------------------------------------------------------------- energy
@pytest.mark.parametrize("friction", [(0.6, 0.4), (0.3, 0.3)])
def test_friction_only_dissipates_energy(rigid, friction):
    """Water off, current zero, the contact undamped: the vehicle coasts obliquely into the plane,
    is caught by friction, and bounces off. Its energy, 1/2 v^T M v + 1/2 Ke d^2 + 1/2 Ke |s|^2
    (the tangential spring's deflection s from its anchor, its force capped at mu f_n as the
    slip's drag caps it), never rises in a period by more than the RK4 error at the force's
    kinks (1e-5 of the start, the frictionless test's bound) and friction takes a share of it."""
    model = rigid
    data = model.create_data()
    q0 = model.neutral()
    p_E = uvms.end_effector_pose(model, data, q0)[:3, 3]
    plane = PlaneContact(tuple(p_E + [0.01, 0.0, 0.0]), (1.0, 0.0, 0.0), stiffness=2000.0, friction=friction)
    v0 = np.zeros(model.nv)
    v0[0], v0[1] = 0.05, 0.1  # surge into the plane, sway along it
    sim = uvms.Simulator(model, dt=1e-3, control_rate=100.0, contact=plane)
    q, v = q0.copy(), v0.copy()
    sim.initial_contact(q, v)

    def energy():
        p = uvms.end_effector_pose(model, data, q)[:3, 3]
        d = max(plane.penetration(p), 0.0)
        E = uvms.kinetic_energy(model, data, q, v) + 0.5 * plane.stiffness * d * d
        mode = sim._C[0, K.C_MODE]
        if mode != K.FM_FREE and d > 0:  # the spring's energy as the step ahead starts it (_friction):
            w = p - sim._C[0, K.C_AX : K.C_AZ + 1]  # beyond mu f_n it slips, dragged to mu_k f_n
            s = w - (w @ plane._n()) * plane._n()
            fn, ft = plane.stiffness * d, plane.stiffness * np.linalg.norm(s)
            ft = friction[1] * fn if ft > (friction[0] if mode == K.FM_STICK else friction[1]) * fn else ft
            E += 0.5 * ft * ft / plane.stiffness
        return E

    E = [energy()]
    modes = []
    for k in range(300):
        sim.step(q, v, np.zeros(model.nv), k * 0.01)
        E.append(energy())
        modes.append(sim._C[0, K.C_MODE])
    E = np.array(E)
    assert K.FM_STICK in modes or K.FM_SLIP in modes
    assert modes[-1] == K.FM_FREE, "it should leave the plane"
    assert np.all(np.diff(E) <= 1e-5 * E[0])
    assert E[-1] < 0.99 * E[0], "friction should take some energy"


# ---------------------------------------------------------------------- the wrist F/T
def test_ft_reads_the_contact_wrench(rigid):
    """Stuck with a tangential load: the F/T reading is the contact force (normal and friction)
    in E's axes and its torque about the sensor's origin (the end-effector body's origin; here the
    vehicle's), computed independently from the frame poses; at rest that force balances the
    applied one."""
    Ft = 0.6 * MU_S * FN
    push = _Push(rigid)
    push.run(12.0, lambda t: Ft * min(t / 5.0, 1.0))
    model, data = push.model, push.data
    meas = push.sim.sense(12.0, push.q, push.v, push.f_W)
    T_WE = uvms.end_effector_pose(model, data, push.q)
    R_WS, p_WS = (
        uvms.body_poses(model, data, push.q)[0][model.ee_body],
        uvms.body_poses(model, data, push.q)[1][model.ee_body],
    )
    f_W = push.f_W
    np.testing.assert_allclose(f_W, [-FN, -Ft, 0.0], atol=1e-6)  # statics: it balances the load
    np.testing.assert_allclose(meas.wrench_E[:3], T_WE[:3, :3].T @ f_W, rtol=0, atol=1e-12)
    n_W = np.cross(T_WE[:3, 3] - p_WS, f_W)
    np.testing.assert_allclose(meas.wrench_E[3:], T_WE[:3, :3].T @ n_W, rtol=0, atol=1e-12)
    assert np.linalg.norm(meas.wrench_E[3:]) > 0.4 * Ft  # the friction's lever arm, 0.5 m
    assert R_WS.shape == (3, 3)


# ---------------------------------------------------------------------- the batch
def test_batch_carries_the_friction_state_as_the_simulator(rigid):
    """BatchPhysics (rk4_batch) and Simulator.step carry the anchor the same way: several periods
    of a slipping and sticking push agree bit for bit."""
    from uvms.sim.batch import BatchPhysics

    push = _Push(rigid)
    batch = BatchPhysics(rigid, 2, dt=1e-3, substeps=10, contacts=[push.plane, push.plane])
    q = np.tile(push.q, (2, 1))
    v = np.zeros((2, rigid.nv))
    seen = set()
    for k in range(400):
        Fy = 30.0 if k < 150 else 0.0  # slips, then comes to rest and sticks
        tau = push.tau(Fy)
        f_sim = push.sim.step(push.q, push.v, tau, 0.01 * k)
        f_b, rc = batch.step(q, v, np.tile(tau, (2, 1)))
        assert np.all(rc == 0)
        assert q[0].tobytes() == push.q.tobytes() and q[1].tobytes() == push.q.tobytes()
        assert f_b[0].tobytes() == f_sim.tobytes()
        assert batch.contact_state(0).tobytes() == push.sim._C[:, K.C_AX : K.C_MODE + 1].tobytes()
        seen.add(float(push.sim._C[0, K.C_MODE]))
    assert seen == {K.FM_STICK, K.FM_SLIP}


# ---------------------------------------------------------------------- API
@pytest.mark.parametrize("bad", [-0.1, float("nan"), float("inf"), (0.3, 0.5), (0.1, 0.1, 0.1), "0.5", True, None])
@pytest.mark.parametrize(
    "make",
    [
        lambda f: PlaneContact((0, 0, 0), friction=f),
        lambda f: SphereContact((0, 0, 0), 1.0, friction=f),
        lambda f: CylinderContact((0, 0, 0), (0, 0, 1), 0.1, friction=f),
    ],
)
def test_friction_errors_name_the_argument(make, bad):
    with pytest.raises(ConfigError, match="friction") as exc:
        make(bad)
    assert "\n" not in str(exc.value)


def test_friction_values_and_rows():
    """One number means both coefficients; the pair goes to the kernel's row; 0 is the
    frictionless row, the same as leaving the argument out."""
    assert PlaneContact((0, 0, 0), friction=0.4).friction == (0.4, 0.4)
    assert SphereContact((0, 0, 0), 1.0, friction=(0.5, 0.2)).friction == (0.5, 0.2)
    row = CylinderContact((0, 0, 0), (0, 0, 1), 0.1, friction=[0.5, 0.2]).array()[0]
    assert (row[K.C_MUS], row[K.C_MUK]) == (0.5, 0.2)
    assert PlaneContact((1, 2, 3), friction=0).array().tobytes() == PlaneContact((1, 2, 3)).array().tobytes()


def test_scenario_friction_key():
    """``friction`` is a number or [mu_s, mu_k]; the plane gets it; a bad one is a one-line
    error naming the key; the frictionless default is left out of the configuration's dump
    (config.json, run folders' identities and cache keys stay those written before the key)."""
    from uvms.scenario import ReachAndPush, ScenarioConfig, parse_config

    assert ReachAndPush(parse_config({"friction": [0.5, 0.3]})).contacts(None)[0].friction == (0.5, 0.3)
    assert ReachAndPush(parse_config({"friction": 0.4})).contacts(None)[0].friction == (0.4, 0.4)
    assert ReachAndPush(parse_config({})).contacts(None)[0].friction == (0.0, 0.0)
    for bad in ([0.3, 0.5], -1.0, [0.1, 0.1, 0.1], "x"):
        with pytest.raises(ConfigError, match="friction") as exc:
            parse_config({"friction": bad})
        assert "\n" not in str(exc.value)
    base = ScenarioConfig.model_validate({})
    assert "friction" not in base.model_dump() and "friction" not in base.model_dump_json()
    assert ScenarioConfig.model_validate({"friction": 0}).model_dump() == base.model_dump()
    assert ScenarioConfig.model_validate({"friction": 0.5}).model_dump()["friction"] == 0.5


@pytest.mark.parametrize(
    "argv, word",
    [
        (["--friction", "0.3", "0.5"], "mu_k"),
        (["--friction", "0.3", "0.2", "0.1"], "--friction"),
        (["--friction", "-1"], "--friction"),
    ],
)
def test_cli_friction_errors(capsys, tmp_path, argv, word):
    from uvms.cli import main

    try:
        rc = main(
            [
                "run",
                "--strategy",
                "coupled",
                "--goal",
                "2",
                "0",
                "-2",
                "--stiffness",
                "1e5",
                "--force",
                "50",
                "--out",
                str(tmp_path / "run"),
                *argv,
            ]
        )
    except SystemExit as exc:  # argparse's own (one line, status 2)
        rc = exc.code
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert err.startswith("uvms") and "error:" in err and "\n" not in err and word in err


def test_friction_zero_is_the_frictionless_path(nessie):
    """The scenario's plane with friction 0 runs the frictionless code: a contact-rich stretch of
    the paper's push, friction 0 against no friction key, bit for bit."""
    from uvms.scenario import ReachAndPush, parse_config

    def run(extra):
        task = ReachAndPush(parse_config({"stiffness": 1e5, **extra}))
        (plane,) = task.contacts(nessie)
        sim = uvms.Simulator(nessie, contact=plane)
        q = nessie.neutral()
        q[:3] = np.asarray(plane.point_W) - (uvms.end_effector_pose(nessie, nessie.create_data(), q)[:3, 3] - q[:3])
        q[0] += 0.002  # the tool 2 mm into the plane
        return uvms.simulate(sim, uvms.ZeroController(nessie.nv), 2.0, q0=q)

    a, b = run({}), run({"friction": [0.0, 0.0]})
    assert np.abs(a.f_contact_W).max() > 10.0
    assert a.q.tobytes() == b.q.tobytes() and a.f_contact_W.tobytes() == b.f_contact_W.tobytes()


def test_batched_vector_env_with_friction_equals_single_envs():
    """The vector environment's batched step carries each environment's friction state (anchor,
    stick or slip) as its own simulator does, and leaves it in that simulator (which integrates a
    period the batch could not): a push that touches, sticks and slips, the same observations
    and rewards as the single environments, bit for bit."""
    from uvms.envs import make_env
    from uvms.envs.vector import UVMSVectorEnv

    opts = dict(
        model="nessie-hdt",
        duration=3.0,
        goal=(0.19, 0.0, 0.72),
        stiffness=1e4,
        friction=(0.5, 0.4),
        randomize=dict(joint_noise_rad=0.05),
    )
    n, steps = 2, 30
    ve = UVMSVectorEnv("Push", n, **opts)
    assert ve.batched and ve.batch.has_friction
    actions = np.random.default_rng(0).uniform(-0.5, 0.5, (steps, n, ve.single_action_space.shape[0]))
    obs, _ = ve.reset(seed=5)
    vo, vr, modes = [obs], [], set()
    for a in actions:
        obs, r, te, tr, _ = ve.step(a)
        vo.append(obs)
        vr.append(r)
        modes |= {float(ve.batch.contact_state(i)[0, -1]) for i in range(n)}  # (the last column: the mode)
        for i, env in enumerate(ve.envs):  # each simulator holds the state its next own step would start from
            assert env.physics.contact_state.tobytes() == ve.batch.contact_state(i).tobytes()
    assert modes >= {K.FM_STICK, K.FM_SLIP}
    for i in range(n):
        env = make_env("Push", **opts)
        o, _ = env.reset(seed=5 + i)
        so, sr = [o], []
        for a in actions:
            o, r, te, tr, _ = env.step(a[i])
            so.append(o)
            sr.append(r)
            assert not (te or tr)
        assert np.array_equal(np.array(vo)[:, i], np.array(so)) and np.array_equal(np.array(vr)[:, i], np.array(sr))
    ve.close()


@pytest.mark.parametrize("argv, expected", [(["0.5", "0.4"], [0.5, 0.4]), (["0.3"], 0.3)])
def test_cli_friction_reaches_the_configuration(capsys, tmp_path, argv, expected):
    import json

    from uvms.cli import main

    out = tmp_path / "run"
    main(
        [
            "run",
            "--strategy",
            "coupled",
            "--goal",
            "2",
            "0",
            "-2",
            "--stiffness",
            "1e5",
            "--force",
            "50",
            "--duration",
            "1",
            "--no-animation",
            "--out",
            str(out),
            "--friction",
            *argv,
        ]
    )
    capsys.readouterr()
    assert json.loads((out / "config.json").read_text())["friction"] == expected
