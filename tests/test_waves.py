"""The sea: the surface, linear (Airy) waves, the current's profile and slow variation (docs/sea.md)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import uvms
from uvms.cli import main
from uvms.dynamics import kernels as K
from uvms.dynamics.api import bias_forces
from uvms.dynamics.params import KernelModel, SeaKernelModel
from uvms.dynamics.sea import GaussMarkov, Sea, jonswap, wavenumber
from uvms.sim import Simulator

G = 9.81


def neutral_sphere(single_body):
    """The single-body fixture made a neutrally buoyant sphere: centres of gravity and buoyancy
    at its origin, the added mass of a sphere (half the displaced mass) on every axis, no lift."""
    ma = 0.5 * single_body.water_density * float(single_body.volume[0])
    A = np.zeros((1, 6, 6))
    A[0, :3, :3] = ma * np.eye(3)
    A[0, 3:, 3:] = 0.1 * np.eye(3)
    return single_body.replace(com=np.zeros((1, 3)), cob=np.zeros((1, 3)), added_mass_h=A, lift_coefficient=np.zeros(1))


def cli(capsys, *args):
    try:
        rc = main([str(a) for a in args])
    except SystemExit as exc:
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err


def one_line_error(rc, err, *words):
    assert rc == 2, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("uvms: error:"), err
    for w in words:
        assert w in lines[0], (w, lines[0])


# ---------------------------------------------------------------------- linear theory
@pytest.mark.parametrize("depth", [1.0, 5.0, 10.0, 50.0, math.inf])
def test_wavenumber_solves_the_dispersion_relation(depth):
    for period in (1.5, 4.0, 6.0, 12.0, 20.0):
        w = 2 * math.pi / period
        k = wavenumber(w, depth)
        t = 1.0 if math.isinf(depth) else math.tanh(k * depth)
        assert abs(w * w - G * k * t) <= 1e-12 * w * w
    # the limits: deep water k = w^2 / g, shallow water k = w / sqrt(g h)
    assert wavenumber(2.0, 1e4) == pytest.approx(4.0 / G, rel=1e-12)
    assert wavenumber(0.01, 1.0) == pytest.approx(0.01 / math.sqrt(G), rel=1e-4)


@pytest.mark.parametrize("depth", [8.0, math.inf])
def test_compiled_flow_equals_linear_theory(depth):
    """The plant's water velocity and acceleration (kernels._sea_flow, exponential forms) equal the
    NumPy evaluation of linear theory (Sea.orbital, cosh and sinh) at random points and times."""
    rng = np.random.default_rng(3)
    sea = Sea.jonswap(1.5, 7.0, 40.0, seed=2, components=24, surface_z=-3.0, water_depth=depth)
    m = uvms.load_model("nessie-hdt").with_sea(sea)
    P, W = m.kernel, m.create_data().W
    assert type(P) is SeaKernelModel
    for _ in range(20):
        p = rng.uniform([-30, -30, -3.0], [30, 30, -3.0 + min(depth, 20.0)])
        t = rng.uniform(0, 100)
        W.scr[K.F_ROW, K.F_T] = t
        got = np.array(K._sea_flow(P, W, *p))
        u, a = sea.orbital(t, p)
        np.testing.assert_allclose(got, np.r_[u, a], rtol=0, atol=1e-12)


def test_regular_wave_is_airy_at_the_surface():
    """At the still surface in deep water, a regular wave's vertical velocity is the elevation's
    rate, and its orbit is a circle of the wave's amplitude (speed a w)."""
    sea = Sea.regular(2.0, 8.0, 90.0, surface_z=0.0)
    w = 2 * math.pi / 8.0
    for t in np.linspace(0, 8, 17):
        u, _ = sea.orbital(t, (0.0, 0.0, 0.0))
        deta = (sea.elevation(t + 1e-6) - sea.elevation(t - 1e-6)) / 2e-6
        assert -u[2] == pytest.approx(deta, abs=1e-6)  # NED z down: up is -z
        assert math.hypot(u[1], u[2]) == pytest.approx(1.0 * w, rel=1e-12)  # travels east: u along y
        assert abs(u[0]) < 1e-15


@pytest.mark.parametrize("gamma", [1.0, 3.3, 7.0])
def test_jonswap_draw_holds_hs_squared_over_16(gamma):
    """The seeded JONSWAP sea's m0 (the sum of its components' a^2 / 2) is Hs^2 / 16 within 3%
    (the spectrum is normalised by DNV's A_gamma, not rescaled), and the elevation's variance over
    a long record at a point is the same within 10%."""
    hs, tp = 2.0, 8.0
    sea = Sea.jonswap(hs, tp, 0.0, gamma=gamma, seed=7, components=200)
    m0 = float(np.sum(sea.components[:, 0] ** 2) / 2)
    assert m0 == pytest.approx(hs * hs / 16, rel=0.03)
    eta = sea.elevation(np.arange(0.0, 3600.0, 0.5))
    assert float(np.var(eta)) == pytest.approx(hs * hs / 16, rel=0.10)
    # the spectrum peaks at the peak period
    w = np.linspace(0.2, 3.0, 2001)
    assert w[np.argmax(jonswap(w, hs, tp, gamma))] == pytest.approx(2 * math.pi / tp, abs=2e-3)


def test_jonswap_draw_is_seeded():
    a = Sea.jonswap(1.0, 6.0, 10.0, seed=5).components
    b = Sea.jonswap(1.0, 6.0, 10.0, seed=5).components
    c = Sea.jonswap(1.0, 6.0, 10.0, seed=6).components
    assert a.tobytes() == b.tobytes() and a.tobytes() != c.tobytes()


# ---------------------------------------------------------------------- the plant in waves
def _sphere_velocity_amplitude(sphere, sea, depth, periods=3):
    """Half the peak-to-peak of a free neutral sphere's velocity (NED, 3) at ``depth`` below the
    surface, started at the water's velocity there."""
    T = 2 * math.pi / sea.components[0, 1]
    sim = Simulator(sphere.with_sea(sea), dt=0.01, control_rate=10.0)
    q = sphere.neutral()
    q[2] = sea.surface_z + depth
    v = np.zeros(6)
    v[:3] = sea.orbital(0.0, q[:3])[0]
    vs = []
    zero = np.zeros(6)
    for k in range(int(round(periods * T * 10))):
        sim.step(q, v, zero, 0.1 * k)
        vs.append(v[:3].copy())
    vs = np.array(vs)
    return 0.5 * (vs.max(axis=0) - vs.min(axis=0))


def test_neutral_sphere_follows_the_orbital_velocity_decaying_as_exp_minus_kd(single_body):
    """A neutrally buoyant sphere in a deep-water regular wave moves with the water: its velocity
    amplitude at depth d is a w exp(-k d), horizontally and vertically, within 5% at every depth
    (the rest is the orbit's second-order drift), and so falls off as exp(-k d) between depths."""
    sphere = neutral_sphere(single_body)
    sea = Sea.regular(0.5, 6.0, 30.0, surface_z=-5.0)
    a, w = 0.25, 2 * math.pi / 6.0
    k = wavenumber(w)
    amps = {}
    for d in (1.0, 3.0, 6.0, 10.0):
        amp = _sphere_velocity_amplitude(sphere, sea, d)
        theory = a * w * math.exp(-k * d)
        assert math.hypot(amp[0], amp[1]) == pytest.approx(theory, rel=0.05), d
        assert amp[2] == pytest.approx(theory, rel=0.05), d
        assert amp[1] / amp[0] == pytest.approx(math.tan(math.radians(30.0)), rel=0.02)  # along its direction
        amps[d] = amp[2]
    assert amps[10.0] / amps[1.0] == pytest.approx(math.exp(-9.0 * k), rel=0.05)


@pytest.mark.parametrize("period", [4.0, 7.0])
def test_vehicle_surge_and_heave_respond_at_the_wave_period(nessie, period):
    """The vehicle holding its still-water restoring force (arm at rest) in a regular wave surges
    and heaves at the wave's period: the peak of both velocity spectra."""
    sim = Simulator(nessie.with_sea(Sea.regular(0.5, period, 0.0, surface_z=-5.0, water_depth=10.0)))
    q = nessie.neutral()
    q[7:] = nessie.rest_posture()
    q[2] = -2.0
    v = np.zeros(nessie.nv)
    hold = bias_forces(nessie, nessie.create_data(), q, np.zeros(nessie.nv))
    n = int(round(6 * period * 10))
    vs = np.empty((n, 3))
    for k in range(n):
        sim.step(q, v, hold, 0.1 * k)
        vs[k] = v[:3]
    f = np.fft.rfftfreq(n, 0.1)
    for axis in (0, 2):  # surge, heave
        x = vs[:, axis] - vs[:, axis].mean()
        spectrum = np.abs(np.fft.rfft(x * np.hanning(n)))
        assert f[1 + np.argmax(spectrum[1:])] == pytest.approx(1.0 / period, abs=0.5 / (n * 0.1))
        assert np.ptp(x) > 0.05  # a real response, not round-off


def test_uniform_flow_path_equals_the_constant_current(nessie):
    """The moving-water path (a profile of factor 1, zero-amplitude waves) gives the constant
    current's trajectory to round-off: the same physics, evaluated per body."""
    current = nessie.with_current((0.2, -0.1, 0.05))
    sea = Sea(surface_z=-5.0, components=np.array([[0.0, 1.0, 0.0, 0.0]]), current_profile=np.array([[0.0, 1.0]]))
    moving = current.with_sea(sea)
    assert type(current.kernel) is KernelModel and type(moving.kernel) is SeaKernelModel
    rng = np.random.default_rng(0)
    q0 = nessie.neutral()
    q0[7:] = nessie.rest_posture()
    tau = rng.normal(0, 5, nessie.nv)
    out = []
    for m in (current, moving):
        q, v = q0.copy(), np.zeros(nessie.nv)
        sim = Simulator(m)
        for k in range(20):
            sim.step(q, v, tau, 0.1 * k)
        out.append(np.r_[q, v])
    np.testing.assert_allclose(out[1], out[0], rtol=0, atol=1e-10)


def test_still_sea_keeps_the_compiled_still_water_path(nessie):
    """A surface alone (no waves, profile or variation) moves no water: the kernel model keeps the
    still-water class, and a run is bit-identical to one without a sea."""
    still = nessie.with_sea(Sea.still(surface_z=-12.0))
    assert type(still.kernel) is KernelModel and still.surface_z == -12.0
    q0 = nessie.neutral()
    q0[7:] = nessie.rest_posture()
    tau = np.random.default_rng(1).normal(0, 5, nessie.nv)
    out = []
    for m in (nessie, still):
        q, v = q0.copy(), np.zeros(nessie.nv)
        sim = Simulator(m)
        for k in range(10):
            sim.step(q, v, tau, 0.1 * k)
        out.append(np.r_[q, v].tobytes())
    assert out[0] == out[1]


def test_current_profile_scales_the_current_with_depth(nessie):
    """The profile's factor, linear between rows and held beyond them, multiplies current_W."""
    m = nessie.with_current((0.4, 0.0, 0.0)).with_sea(
        Sea(surface_z=-5.0, current_profile=np.array([[1.0, 1.0], [5.0, 0.5], [9.0, 0.0]]))
    )
    P, W = m.kernel, m.create_data().W
    for d, f in ((0.0, 1.0), (1.0, 1.0), (3.0, 0.75), (5.0, 0.5), (8.0, 0.125), (20.0, 0.0)):
        assert K._sea_flow(P, W, 0.0, 0.0, -5.0 + d)[0] == pytest.approx(0.4 * f, abs=1e-15)


def test_gauss_markov_current_is_stationary_and_seeded():
    """Per axis: standard deviation sigma and lag-one correlation exp(-T / tau) (first-order
    Gauss-Markov), the same values for the same seed whatever is asked first."""
    gm = GaussMarkov((0.1, 0.05, 0.0), time_constant=20.0, seed=4)
    p = gm.process()
    x = np.array([p.value(k, 0.1) for k in range(200000)])
    assert np.std(x[:, 0]) == pytest.approx(0.1, rel=0.1) and np.std(x[:, 1]) == pytest.approx(0.05, rel=0.1)
    assert np.all(x[:, 2] == 0.0)
    r = np.corrcoef(x[1:, 0], x[:-1, 0])[0, 1]
    assert r == pytest.approx(math.exp(-0.1 / 20.0), abs=1e-3)
    q = gm.process()
    assert q.value(5000, 0.1).tobytes() == x[5000].tobytes()


# ---------------------------------------------------------------------- scenario keys and the CLI
def test_scenario_waves_block_and_keys_are_validated():
    from uvms.errors import ConfigError
    from uvms.scenario import parse_config

    base = dict(strategy="coupled", goal=[2.0, 0.0, -2.0], stiffness=1e3)
    cfg = parse_config({**base, "waves": {"kind": "jonswap", "hs": 0.5, "tp": 6.0, "seed": 3}})
    sea = cfg.sea()
    assert len(sea.components) == 32 and sea.water_depth == 10.0 and sea.surface_z == -5.0
    assert parse_config(base).sea() is None and "waves" not in parse_config(base).model_dump()
    for bad, words in (
        ({"kind": "regular", "hs": 1.0}, ["waves", "height"]),
        ({"kind": "regular", "height": 1.0, "period": 0.0}, ["period"]),
        ({"kind": "jonswap", "hs": 1.0, "tp": 6.0, "colour": 1}, ["colour"]),
        ({"kind": "swell", "height": 1.0, "period": 5.0}, ["kind"]),
    ):
        with pytest.raises(ConfigError) as exc:
            parse_config({**base, "waves": bad})
        assert "\n" not in str(exc.value) and all(w in str(exc.value) for w in words), str(exc.value)
    with pytest.raises(ConfigError, match="current_profile"):
        parse_config({**base, "current_profile": [[2.0, 1.0], [1.0, 0.5]]})


def test_cli_waves_run_and_errors(capsys, tmp_path):
    run = [
        "run",
        "--strategy",
        "coupled",
        "--goal",
        "2",
        "0",
        "-2",
        "--stiffness",
        "1e3",
        "--force",
        "50",
        "--duration",
        "1",
        "--no-animation",
    ]
    rc, _, err = cli(capsys, *run, "--waves", "0.5", "6", "90", "--out", tmp_path / "w")
    assert rc in (0, 1), err
    c = json.loads((tmp_path / "w" / "config.json").read_text())
    assert c["waves"]["kind"] == "regular" and (
        c["waves"]["height"],
        c["waves"]["period"],
        c["waves"]["direction"],
    ) == (0.5, 6.0, 90.0)
    rc, _, err = cli(capsys, *run, "--waves", "-1", "6", "0", "--out", tmp_path / "x")
    one_line_error(rc, err, "waves", "height")
    rc, _, err = cli(capsys, *run, "--surface-z", "0.5", "--out", tmp_path / "y")
    one_line_error(rc, err, "surface_z", "above the surface")


def test_inverse_dynamics_in_waves_inverts_the_forward_dynamics(nessie):
    """In waves, the RNEA (inverse dynamics; the route of models with mimic joints) and the ABA
    (forward dynamics) hold the same water forces: tau -> a -> tau to round-off, at random states
    and wave times."""
    m = nessie.with_sea(Sea.jonswap(1.0, 6.0, 20.0, seed=1, components=8, surface_z=-5.0, water_depth=10.0))
    data = m.create_data()
    rng = np.random.default_rng(2)
    for _ in range(5):
        q = m.neutral()
        q[:3] = rng.uniform(-2, 2, 3)
        q[3:7] = rng.normal(size=4)
        q[3:7] /= np.linalg.norm(q[3:7])
        q[7:] = rng.uniform(m.lower, m.upper)
        v = rng.normal(0, 0.3, m.nv)
        tau = rng.normal(0, 10, m.nv)
        data.W.scr[K.F_ROW, K.F_T] = rng.uniform(0, 60)
        a = uvms.forward_dynamics(m, data, q, v, tau)
        np.testing.assert_allclose(uvms.inverse_dynamics(m, data, q, v, a), tau, rtol=0, atol=1e-9)
    # and the water's forces are there: the same state in still water accelerates differently
    still = uvms.forward_dynamics(nessie, nessie.create_data(), q, v, tau)
    assert np.max(np.abs(still - a)) > 1e-3
