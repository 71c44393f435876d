"""The tether (uvms.dynamics.tether): the catenary against its closed form, the force at the
vehicle, the drag's dissipation, the wrench in the dynamics against the reference RK4, the replay
with and without it, and the identification's gradient in its parameters."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.spatial.transform import Rotation

import uvms
from conftest import reference_prescribed
from uvms.dynamics.tether import EPS_TAUT, Tether, catenary, wrench_B
from uvms.errors import ConfigError
from uvms.experiments import identify as I
from uvms.experiments import replay as RP
from uvms.recordings import hinsdale as H

EXCERPT = Path(__file__).parent / "data" / "hinsdale" / "traj012-3"


def _forward_catenary(a, x0, h):
    """End height b, length L, and the slope at the far end of y = a cosh((x - x0) / a) on [0, h]
    (the forward problem: shape given, no root finding), and the length by quadrature."""
    y = lambda x: a * math.cosh((x - x0) / a)  # noqa: E731
    b = y(h) - y(0.0)
    L = quad(lambda x: math.cosh((x - x0) / a), 0.0, h)[0]
    return b, L, math.sinh((h - x0) / a)


@pytest.mark.parametrize(
    "a, x0, h",
    [(2.0, 1.5, 4.0), (0.7, 2.5, 3.0), (5.0, -1.0, 2.0), (1.0, 4.5, 4.0), (30.0, 10.0, 20.0), (0.2, 0.3, 0.5)],
)
@pytest.mark.parametrize("w", [0.3, -0.05])
def test_catenary_matches_the_closed_form(a, x0, h, w):
    """A catenary of parameter a with its lowest point at x0 (in or outside the span): the solver,
    given only the ends and the length, finds H = |w| a and a vertical force at E equal to the wet
    weight of the cable between the lowest point and E; the vertical forces at both ends add up to
    the cable's whole wet weight. A buoyant cable (w < 0) is the mirror image."""
    b, L, slope = _forward_catenary(a, x0, h)
    s = 1.0 if w > 0 else -1.0
    H, V = catenary(h, s * b, L, w)
    np.testing.assert_allclose(H, abs(w) * a, rtol=1e-9)
    s_E = a * math.sinh((h - x0) / a)  # signed arc length from the lowest point to E
    np.testing.assert_allclose(V, w * s_E, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(V, s * H * slope, rtol=1e-9, atol=1e-12)
    # the other end (A seen from E): its downward force plus E's is the weight w L
    H_A, V_A = catenary(h, -s * b, L, w)
    np.testing.assert_allclose(H_A, H, rtol=1e-9)
    np.testing.assert_allclose(V + V_A, w * L, rtol=1e-9)


def test_force_at_the_vehicle_in_still_water():
    """|F| at the vehicle: the horizontal tension towards the anchor and the suspended wet weight;
    the vertical cable (vehicle straight below the anchor) carries (L + b) / 2 of it; a weightless
    slack cable pulls nothing; a stretched one pulls along the chord, continuously at the limit."""
    a, x0, h = 1.5, 2.0, 3.0
    b, L, _ = _forward_catenary(a, x0, h)
    w = 0.2
    # A at the origin, E at horizontal distance h along +x (north) and b above A (NED: z = -b)
    t = Tether(anchor_W=(0.0, 0.0, 0.0), r_B=(0.0, 0.0, 0.0), length=L, weight=w, cd_normal=0.0, cd_tangential=0.0)
    F = t.force_W((h, 0.0, -b))
    H, V = w * a, w * a * math.sinh((h - x0) / a)
    np.testing.assert_allclose(F, [-H, 0.0, V], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(F), math.hypot(H, V), rtol=1e-9)
    # the same seen along another horizontal direction
    c, s = math.cos(0.7), math.sin(0.7)
    F2 = t.force_W((h * c, h * s, -b))
    np.testing.assert_allclose(F2, [-H * c, -H * s, V], rtol=1e-9, atol=1e-12)
    # straight below the anchor, 1 m down: no horizontal pull, (L - 1) / 2 of the cable on its side
    np.testing.assert_allclose(t.force_W((0.0, 0.0, 1.0)), [0.0, 0.0, w * (L - 1.0) / 2.0], atol=1e-12)
    # weightless and slack: nothing
    np.testing.assert_array_equal(replace(t, weight=0.0).force_W((h, 0.0, -b)), np.zeros(3))
    # stretched: continuous at the limit, then EA times the strain along the chord
    k = 2.0e4
    tt = replace(t, weight=0.0, axial_stiffness=k)
    d = L / (1.0 + EPS_TAUT)
    f_lim = tt.force_W((d, 0.0, 0.0))
    assert np.abs(f_lim).max() < 1e-9 * k
    f_over = tt.force_W((d * 1.01, 0.0, 0.0))
    np.testing.assert_allclose(f_over, [-k * (d * 1.01 * (1 + EPS_TAUT) - L) / L, 0.0, 0.0], rtol=1e-12)
    assert np.linalg.norm(t.force_W((d * 1.01, 0.0, 0.0))) > np.linalg.norm(t.force_W((d * 0.99, 0.0, 0.0)))


def test_drag_only_dissipates():
    """For any velocity of the attachment point, the drag part of the force does negative work:
    (F(u) - F(0)) . u = -(c_n |u_n|^3 + c_t |u_t|^3) <= 0, zero only at rest."""
    rng = np.random.default_rng(7)
    t = Tether(anchor_W=(3.0, -2.0, -1.0), r_B=(0.0, 0.0, 0.0), length=6.0, weight=0.1)
    T = t.kernel()
    for _ in range(50):
        p = rng.uniform(-1.0, 1.0, 3)
        u = rng.normal(0.0, 0.3, 3)
        dW = t.force_W(p, u) - t.force_W(p)
        e = (np.asarray(t.anchor_W) - p) / np.linalg.norm(np.asarray(t.anchor_W) - p)
        ut = u @ e
        un = np.linalg.norm(u - ut * e)
        np.testing.assert_allclose(dW @ u, -(T.drag_n * un**3 + T.drag_t * abs(ut) ** 3), rtol=1e-9)
        assert dW @ u < 0.0
    assert T.drag_n == pytest.approx(0.5 * 997.0 * 1.2 * 0.0076 * 6.0 / 4.0)


def test_wrench_is_the_force_at_the_attachment_point():
    """The body wrench: R_WB^T F at r_B and its moment r_B x f_B about the vehicle origin, F the
    force at the attachment point's world position and velocity (from scipy's rotations)."""
    rng = np.random.default_rng(3)
    t = Tether(anchor_W=(2.0, 1.0, -1.5), r_B=(-0.2, 0.05, -0.06), length=5.0, weight=0.15)
    for _ in range(10):
        R = Rotation.from_euler("xyz", rng.uniform(-0.5, 0.5, 3))
        q = np.r_[rng.uniform(-0.5, 0.5, 3), R.as_quat()]
        v = rng.normal(0.0, 0.2, 6)
        r = np.asarray(t.r_B)
        p_WE = q[:3] + R.apply(r)
        v_WE = R.apply(v[:3] + np.cross(v[3:], r))
        f_B = R.inv().apply(t.force_W(p_WE, v_WE))
        np.testing.assert_allclose(wrench_B(t, q, v), np.r_[f_B, np.cross(r, f_B)], rtol=1e-9, atol=1e-12)


@pytest.fixture(scope="module")
def rov():
    return uvms.load_model("bluerov2-alpha5")


def _arm(model, n, dt):
    t = 0.5 * dt * np.arange(2 * n + 1)[:, None]
    mid = 0.5 * (model.lower + model.upper)
    a, w = 0.4, 1.5
    return mid + a * np.sin(w * t), a * w * np.cos(w * t) + 0 * mid, -a * w**2 * np.sin(w * t) + 0 * mid


def test_compiled_tether_matches_the_reference(rov):
    """simulate_prescribed with a tether against the public-API RK4 with the same wrench held over
    each step (1e-8); the tether really moves the vehicle; one without force changes no bit."""
    d = rov.create_data()
    dt, n = 0.02, 200
    qj, qdj, qddj = _arm(rov, n, dt)
    q0 = np.concatenate([[0.0, 0.0, 0.5], Rotation.from_euler("xyz", [0.05, 0.1, 1.0]).as_quat(), qj[0]])
    v0 = np.concatenate([[0.02, 0.0, -0.01, 0.0, 0.03, 0.0], qdj[0]])
    t = Tether(anchor_W=(2.5, -1.0, -0.5), r_B=(-0.2, 0.0, -0.06), length=3.2, weight=0.4)
    qc, vc = uvms.simulate_prescribed(rov, d, q0, v0, dt, qj, qdj, qddj, tether=t)
    qr, vr = reference_prescribed(rov, d, q0, v0, dt, qj, qdj, qddj, wrench=lambda q, v: wrench_B(t, q, v))
    np.testing.assert_allclose(qc[:, :3], qr[:, :3], atol=1e-8)
    ang = (Rotation.from_quat(qc[:, 3:7]) * Rotation.from_quat(qr[:, 3:7]).inv()).magnitude()
    assert ang.max() < 1e-8
    np.testing.assert_allclose(vc, vr, atol=1e-7)
    q0f, _ = uvms.simulate_prescribed(rov, d, q0, v0, dt, qj, qdj, qddj)
    assert np.abs(qc[:, :3] - q0f[:, :3]).max() > 0.01
    # weightless, without drag and slack: its wrench is exactly zero, and so the motion is the free one
    idle = replace(t, weight=0.0, cd_normal=0.0, cd_tangential=0.0, length=50.0)
    qi, vi = uvms.simulate_prescribed(rov, d, q0, v0, dt, qj, qdj, qddj, tether=idle)
    np.testing.assert_array_equal(qi, q0f)
    with pytest.raises(TypeError, match="tether"):
        uvms.simulate_prescribed(rov, d, q0, v0, dt, qj, qdj, qddj, tether={"length": 3})


def test_replay_config_tether(rov):
    """The replay's tether: absent from the configuration's mapping when off (files as before),
    read back from it when on, one-line errors naming the key; the replay with an idle tether is
    bit for bit the one without."""
    assert "tether" not in RP.RIG.as_dict()
    cfg = replace(RP.RIG, tether=RP.TetherConfig(length=4.0, anchor=(2.0, -1.0, -0.8), weight=0.1))
    back = RP.ReplayConfig.from_dict(cfg.as_dict())
    assert back == cfg
    for bad, msg in [
        ({"anchor": [0, 0, 0]}, "missing key"),
        ({"length": -1, "anchor": [0, 0, 0]}, "'length'"),
        ({"length": 3, "anchor": [0, 0]}, "'anchor'"),
        ({"length": 3, "anchor": [0, 0, 0], "anchor_relative": "yes"}, "'anchor_relative'"),
        ({"length": 3, "anchor": [0, 0, 0], "colour": 1}, "unknown key"),
    ]:
        with pytest.raises(ConfigError, match=msg):
            RP.ReplayConfig.from_dict({**RP.RIG.as_dict(), "tether": bad})
    run = H.read_run(EXCERPT)
    free = RP.replay_run(run, rov, RP.RIG)
    idle = RP.TetherConfig(length=50.0, anchor=(2.0, -1.0, -0.8), cd_normal=0.0, cd_tangential=0.0)
    same = RP.replay_run(run, rov, replace(RP.RIG, tether=idle))
    np.testing.assert_array_equal(same.q_sim, free.q_sim)
    np.testing.assert_array_equal(same.p_WM, free.p_WM)


def test_identify_sees_the_tether():
    """The tether's parameters are addressable in a spec, and the residual of a run moves when
    they do (finite differences in the wet weight and the length, both non-zero)."""
    spec = I.parse_spec(
        {
            "parameters": {
                "weight": {"path": "replay.tether.weight", "bounds": [-0.5, 1.0]},
                "length": {"path": "replay.tether.length", "bounds": [0.5, 30.0]},
            }
        }
    )
    rd = replace(RP.RIG, tether=RP.TetherConfig(length=3.0, anchor=(1.5, -1.0, -0.6), weight=0.1)).as_dict()
    md = {"model": "unused"}
    theta0 = I.initial_values(spec, md, rd)
    np.testing.assert_array_equal(theta0, [0.1, 3.0])
    w = spec.weights.model_dump()

    def residual(theta):
        _, r = I.apply_parameters(spec, theta, md, rd)
        out = I.residual_task(str(EXCERPT), "bluerov2-alpha5", r, w, 10.0)
        assert out["status"] == "ok", out
        return out["residual"]

    r0 = residual(theta0)
    for j, h in enumerate([0.01, 0.05]):
        th = theta0.copy()
        th[j] += h
        g = (residual(th) - r0) / h
        assert np.isfinite(g).all() and np.abs(g).max() > 1e-3


@pytest.mark.parametrize(
    "tether, expect",
    [
        ("{length: 3, anchor: [0, 0]}", "key 'tether': key 'anchor'"),
        ("{length: 0, anchor: [0, 0, 0]}", "key 'tether': key 'length'"),
        ("[3]", "key 'tether': expected a mapping"),
    ],
)
def test_replay_cli_bad_tether_one_line(tmp_path, capsys, tether, expect):
    from uvms.cli import main

    cfg = tmp_path / "replay.yaml"
    cfg.write_text(f"tether: {tether}\n")
    rc = main(["replay", str(EXCERPT), "--no-progress", "--out", str(tmp_path / "o"), "--replay-config", str(cfg)])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and expect in err, err
