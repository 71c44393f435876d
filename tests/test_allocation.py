"""Thrusters as the vehicle's actuators (issue 8): geometry, allocation by constrained least squares,
the polytope against the lab's box, and the option in a scenario."""
from __future__ import annotations

import numpy as np
import pytest

import uvms
from uvms.control.allocation import ThrusterActuation, thruster_set
from uvms.experiments.scenario import build, parse_config, run_scenario

# the BlueROV2 Heavy's configuration matrix as published (edxmorgan/diff_uv usage/blue_rov.py, via
# ../shared/reference/BLUEROV2-ALPHA5.md), rows Fx, Fy, Fz, Mx, My, Mz, columns thrusters 1-8
BLUEROV2_TAM = np.array([
    [.707, .707, -.707, -.707, 0, 0, 0, 0],
    [-.707, .707, -.707, .707, 0, 0, 0, 0],
    [0, 0, 0, 0, -1, 1, 1, -1],
    [.06, -.06, .06, -.06, -.218, -.218, .218, .218],
    [.06, .06, -.06, -.06, .12, -.12, .12, -.12],
    [-.1888, .1888, .1888, -.1888, 0, 0, 0, 0],
])


def test_bluerov2_matrix_matches_the_published_one():
    B = thruster_set(uvms.load_model("bluerov2-alpha5")).matrix
    assert np.allclose(B, BLUEROV2_TAM, atol=6e-4)  # the published entries have 3-4 digits


@pytest.mark.parametrize("model", ["nessie-hdt", "bluerov2-alpha5"])
def test_a_wrench_inside_the_polytope_is_met_exactly(model):
    ts = thruster_set(uvms.load_model(model))
    rng = np.random.default_rng(8)
    for _ in range(20):
        u = rng.uniform(-0.9, 0.9, ts.n) * ts.max_thrust
        tau = ts.matrix @ u
        a = ts.allocate(tau)
        assert a.exact and np.max(np.abs(a.residual)) < 1e-8, a.residual
        assert np.all(np.abs(a.u) <= ts.max_thrust + 1e-12)
        assert np.allclose(ts.matrix @ a.u, tau, atol=1e-8)


def test_outside_the_polytope_the_result_and_residual_are_logged():
    ts = thruster_set(uvms.load_model("nessie-hdt"))
    a = ts.allocate([100.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # surge beyond the two forward thrusters' 78.48 N
    assert not a.exact
    assert a.u[:2] == pytest.approx([39.24, 39.24])  # both at their limit
    assert a.residual[0] == pytest.approx(100.0 - 78.48) and np.allclose(a.residual[1:], 0.0, atol=1e-6)

    class Push:
        def reset(self, meas):
            pass

        def __call__(self, meas):
            return np.array([100.0, 0, 0, 0, 0, 0] + [0.0] * 6)

        def log(self):
            return {}

    act = ThrusterActuation(Push(), ts, 0.1)
    act.reset(None)
    for _ in range(3):
        tau = act(None)
    log = act.log()
    assert log["alloc_exact"] == 0.0 and log["alloc_residual"] == pytest.approx(100.0 - 78.48)
    assert log["cmd_X"] == 100.0 and log["thrust_fwd-port"] <= 39.24
    # one sample of delay, then the 0.55 Hz lag: after 3 ticks u = (1 - a^2) u_max
    a_ = np.exp(-2 * np.pi * 0.55 * 0.1)
    assert tau[0] == pytest.approx(78.48 * (1 - a_ ** 2))


def test_nessie_polytope_against_the_box_by_hand():
    """Pure surge: the forward pair, 2 x 39.24 = 78.48 N, the lab's X limit. Pure pitch: the vertical
    pair at x = -0.625 and +0.435 m, 30.665 x (0.625 + 0.435) = 32.5 N m, below the lab's 41.4."""
    box = thruster_set(uvms.load_model("nessie-hdt")).box()
    assert box[0] == pytest.approx(78.48, rel=1e-6)
    assert box[4] == pytest.approx(30.665 * (0.625 + 0.435), rel=1e-6)


def test_scenario_option_drives_the_plant_through_the_thrusters():
    out = run_scenario(dict(strategy="coupled", goal=(2.0, 0.0, -2.0), stiffness=1e4, duration=20.0, thrusters=True))
    df = out.result.to_pandas()
    ts = thruster_set(uvms.load_model("nessie-hdt"))
    u = df[[f"thrust_{n}" for n in ts.names]].to_numpy()
    assert np.all(np.abs(u) <= ts.max_thrust + 1e-9)
    # what the plant received is B u (the log's tau is the applied command)
    assert np.allclose(out.result.tau[:, :6], u @ ts.matrix.T, atol=1e-9)
    assert "alloc_residual" in df and "cmd_X" in df


def test_thruster_option_errors_name_the_problem(tmp_path):
    with pytest.raises(uvms.ConfigError, match="thrusters.*thruster_lag"):
        build(parse_config(dict(thrusters=True, thruster_lag=True)))
    with pytest.raises(uvms.ConfigError, match="model 'arm4-test' has no thrusters.*actuation.thrusters"):
        build(parse_config(dict(thrusters=True, model=str(__import__("pathlib").Path(__file__).parent
                                                          / "data" / "arm4.yaml"))))


def test_pilim_integral_stops_when_the_thrusters_fall_short():
    """PILIM.account: an axis whose applied force falls short of the command (the polytope, not the
    box) keeps its integral; an axis that got what it asked integrates as before."""
    from uvms.control.decoupled import PILIM
    from uvms.control.gains import PILIMGains

    lim = np.array([78.48, 63.21, 61.33, 0.0, 41.40, 51.97])
    a, b = PILIM(PILIMGains(), lim, 0.1), PILIM(PILIMGains(), lim, 0.1)
    args = (np.array([0.01, 0.0, 0.0]), np.array([0.0, 0.0, 0.1]), np.zeros(3), np.eye(3), np.zeros(3), np.zeros(6))
    tau = a(*args)
    b(*args)
    applied = tau.copy()
    applied[5] *= 0.2  # yaw: the thrusters give a fifth of it
    a.account(applied)
    b.account(tau)  # everything applied: nothing changes
    assert a.integral[5] == 0.0 and b.integral[5] != 0.0
    assert a.integral[0] == b.integral[0] != 0.0


def test_decoupled_holds_still_with_thrusters_at_the_stiff_case():
    """With the thrusters as actuators, PILIM's velocity loop is bounded below their 0.55 Hz lag
    (PILIM.use_thrusters): the paper's stiff case (Ke 1e5) at 50 N holds still and every command
    of the last 30 s lies inside the polytope (before: 0.42 m of excursion, 30 deg of roll)."""
    out = run_scenario(dict(strategy="decoupled", goal=(2.0, 0.0, -2.0), stiffness=1e5, force_des=50.0,
                            duration=95.0, thrusters=True))
    s = out.summary
    assert s["success"], s["reason"]
    assert s["tangential_p2p_m"] <= 0.01 and s["force_ripple_n"] <= 0.05 * 50.0
    df = out.result.to_pandas()
    last = df[df.t >= df.t.iloc[-1] - 30.0]
    assert last["alloc_exact"].min() == 1.0, last["alloc_residual"].max()
