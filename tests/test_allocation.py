"""Thrusters as the vehicle's actuators (issue 8): geometry, allocation by constrained least squares,
the polytope against the lab's box, and the option in a scenario."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import uvms
from uvms.control.allocation import ThrusterActuation, thruster_set
from uvms.scenario import build, parse_config, run_scenario

# the BlueROV2 Heavy's configuration matrix as published (edxmorgan/diff_uv usage/blue_rov.py, via
# ../shared/reference/BLUEROV2-ALPHA5.md), rows Fx, Fy, Fz, Mx, My, Mz, columns thrusters 1-8
BLUEROV2_TAM = np.array(
    [
        [0.707, 0.707, -0.707, -0.707, 0, 0, 0, 0],
        [-0.707, 0.707, -0.707, 0.707, 0, 0, 0, 0],
        [0, 0, 0, 0, -1, 1, 1, -1],
        [0.06, -0.06, 0.06, -0.06, -0.218, -0.218, 0.218, 0.218],
        [0.06, 0.06, -0.06, -0.06, 0.12, -0.12, 0.12, -0.12],
        [-0.1888, 0.1888, 0.1888, -0.1888, 0, 0, 0, 0],
    ]
)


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
    assert tau[0] == pytest.approx(78.48 * (1 - a_**2))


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
        build(
            parse_config(
                dict(thrusters=True, model=str(__import__("pathlib").Path(__file__).parent / "data" / "arm4.yaml"))
            )
        )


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
    out = run_scenario(
        dict(strategy="decoupled", goal=(2.0, 0.0, -2.0), stiffness=1e5, force_des=50.0, duration=95.0, thrusters=True)
    )
    s = out.summary
    assert s["success"], s["reason"]
    assert s["tangential_p2p_m"] <= 0.01 and s["force_ripple_n"] <= 0.05 * 50.0
    df = out.result.to_pandas()
    last = df[df.t >= df.t.iloc[-1] - 30.0]
    assert last["alloc_exact"].min() == 1.0, last["alloc_residual"].max()


# ---------------------------------------------------------------- the thrusters' response, per model


def _model_file_without(tmp_path, key, **response):
    """A copy of nessie-hdt's model file without ``actuation.<key>`` (or with ``response`` as its
    thruster_response value), its URDF by absolute path."""
    import pathlib

    import yaml

    data = pathlib.Path(uvms.__file__).parent / "model" / "data"
    y = yaml.safe_load((data / "nessie_hdt.yaml").read_text())
    y["urdf"] = str(data / "nessie_hdt.urdf")
    if response:
        y["actuation"]["thruster_response"]["value"].update(response)
    else:
        del y["actuation"][key]
    path = tmp_path / "model.yaml"
    path.write_text(yaml.safe_dump(y))
    return path


class _Hold:
    """A controller that commands one generalised vehicle force and records use_thrusters."""

    def __init__(self, tau_v):
        self.tau_v, self.hooked = np.asarray(tau_v, dtype=float), None

    def reset(self, meas):
        pass

    def __call__(self, meas):
        return np.concatenate([self.tau_v, np.zeros(6)])

    def log(self):
        return {}

    def use_thrusters(self, thrusters, cutoff_hz):
        self.hooked = (thrusters, cutoff_hz)


def test_thruster_response_is_read_from_the_model_file(tmp_path):
    """Nessie's 0.55 Hz after one 10 Hz sample (vehicle_core), the T200s' 3.98 Hz without delay,
    each with its source; a model file without the key: thrusters that give their command at once."""
    n, b = uvms.load_model("nessie-hdt"), uvms.load_model("bluerov2-alpha5")
    assert (n.thruster_response.cutoff_hz, n.thruster_response.delay_s) == (0.55, 0.1)
    assert (b.thruster_response.cutoff_hz, b.thruster_response.delay_s) == (3.98, 0.0)
    assert "vehicle_core" in n.sources["actuation"]["thruster_response"]
    assert "T200" in b.sources["actuation"]["thruster_response"]
    ts = thruster_set(b)
    assert (ts.cutoff_hz, ts.delay_s, ts.delay_ticks(0.1)) == (3.98, 0.0, 0)
    assert thruster_set(n).delay_ticks(0.1) == 1 and thruster_set(n).delay_ticks(0.05) == 2  # 0.1 s in periods

    bare = uvms.load_model(str(_model_file_without(tmp_path, "thruster_response")))
    assert bare.thruster_response is None and "thruster_response" not in bare.sources["actuation"]
    ts = thruster_set(bare)
    assert ts.cutoff_hz is None and ts.delay_s == 0.0
    u0 = 0.5 * ts.max_thrust * np.array([1, -1, 1, -1, 1, -1])
    act = ThrusterActuation(_Hold(ts.matrix @ u0), ts, 0.1)
    act.reset(None)
    tau = act(None)  # no lag, no delay: the allocated thrusts at the first tick
    assert np.allclose(tau[:6], ts.matrix @ u0, atol=1e-8)

    with pytest.raises(uvms.ModelError, match="thruster_response.value.cutoff_hz.*positive"):
        uvms.load_model(str(_model_file_without(tmp_path, "", cutoff_hz=-1.0)))
    with pytest.raises(uvms.ModelError, match="thruster_response.value.delay_s"):
        uvms.load_model(str(_model_file_without(tmp_path, "", delay_s=-0.1)))


@pytest.mark.parametrize("model,period", [("bluerov2-alpha5", 0.1), ("bluerov2-alpha5", 0.02), ("nessie-hdt", 0.1)])
def test_thrust_follows_the_analytic_first_order_step(model, period):
    """A step of generalised force inside the polytope: every thrust at tick k is the continuous
    first-order lag's step response u0 (1 - exp(-2 pi f_c t)) at t = (k + 1 - d) T (the command
    held over each period, d the delay in periods), zero before; after five time constants
    within 1% of the command."""
    ts = thruster_set(uvms.load_model(model))
    tau_v = ts.matrix @ (0.6 * ts.max_thrust * np.where(np.arange(ts.n) % 2, -1.0, 1.0))
    u0 = ts.allocate(tau_v).u  # the thrust command of the step (B has a null space on the BlueROV2)
    act = ThrusterActuation(_Hold(tau_v), ts, period)
    act.reset(None)
    d, fc = ts.delay_ticks(period), ts.cutoff_hz
    n = d + int(np.ceil(5.0 / (2 * np.pi * fc * period))) + 1
    for k in range(n):
        tau = act(None)
        u = np.array([act.log()[f"thrust_{name}"] for name in ts.names])
        t = (k + 1 - d) * period
        expect = u0 * (1.0 - np.exp(-2.0 * np.pi * fc * t)) if t > 0 else np.zeros(ts.n)
        assert np.allclose(u, expect, rtol=1e-9, atol=1e-9), (k, u, expect)
        assert np.allclose(tau[:6], ts.matrix @ u, atol=1e-9)  # the plant gets B u
    assert np.allclose(u, u0, rtol=0.01)


def test_the_controller_sees_its_estimate_and_the_plant_lags_with_its_own():
    """ThrusterActuation: the controller's use_thrusters hook gets the ESTIMATED thrusters and
    their cut-off (PILIM bounds its loop with it), the thrusts lag with the plant's."""
    import dataclasses

    plant = thruster_set(uvms.load_model("bluerov2-alpha5"))
    est = dataclasses.replace(plant, cutoff_hz=1.0)
    ctrl = _Hold(np.zeros(6))
    act = ThrusterActuation(ctrl, plant, 0.1, estimate=est)
    assert ctrl.hooked[0] is est and ctrl.hooked[1] == 1.0
    assert act.a == pytest.approx(np.exp(-2 * np.pi * 3.98 * 0.1))
    with pytest.raises(uvms.ConfigError, match="thruster estimate: 6 thrusters, the plant has 8"):
        ThrusterActuation(ctrl, plant, 0.1, estimate=thruster_set(uvms.load_model("nessie-hdt")))
    with pytest.raises(uvms.ConfigError, match="thruster delay_s"):
        dataclasses.replace(plant, delay_s=float("nan"))


BLUEROV_RIG = dict(model="bluerov2-alpha5", goal=(2.0, 0.0, -2.0), stiffness=1e4, force_des=20.0, thrusters=True)


def _holds_within_the_polytope(out):
    s = out.summary
    assert s["success"], s["reason"]
    df = out.result.to_pandas()
    ts = thruster_set(uvms.load_model("bluerov2-alpha5"))
    u = df[[f"thrust_{n}" for n in ts.names]].to_numpy()
    assert np.all(np.abs(u) <= ts.max_thrust + 1e-9)
    last = df[df.t >= df.t.iloc[-1] - 30.0]
    assert last["alloc_exact"].min() == 1.0, last["alloc_residual"].max()


def test_bluerov2_decoupled_holds_still_through_its_t200s():
    """The rig's default case (goal (2, 0, -2), Ke 1e4, 20 N) with the BlueROV2 Heavy's thrusters
    and their T200 response: success (holding still) and every command of the last 30 s inside
    the polytope. With Nessie's 0.55 Hz after one sample, hard-wired for every model before, the
    vehicle tilted 24 deg and held 4.5 N."""
    _holds_within_the_polytope(run_scenario(dict(strategy="decoupled", **BLUEROV_RIG)))


def test_bluerov2_coupled_holds_still_through_its_t200s():
    """The same case, coupled, with the rig's defaults (gains.smc.tangent_damping 3 1/s,
    the model file's scenario.defaults): holding still through the T200s, every command
    inside the polytope."""
    _holds_within_the_polytope(run_scenario(dict(strategy="coupled", **BLUEROV_RIG)))


def test_bluerov2_coupled_limit_cycles_with_nessies_tangential_damping():
    """Why the rig's default: with Nessie's 1 1/s, its lightly damped 0.88 Hz yaw/sway mode in
    contact limit-cycles through the T200s' 0.04 s lag (docs/control.md, 'The BlueROV2 Heavy
    through its T200s'); the summary says so."""
    s = run_scenario(dict(strategy="coupled", gains={"smc": {"tangent_damping": 1.0}}, **BLUEROV_RIG)).summary
    assert not s["success"] and "not holding still" in s["reason"], s["reason"]
    assert s["tangential_p2p_m"] > 0.05


def test_model_defaults_merge_key_by_key():
    """A user's gains keep the rig's tangential damping unless they set it; the rest of the
    defaults stay."""
    from uvms.scenario import parse_config

    c = parse_config(dict(model="bluerov2-alpha5", gains={"smc": {"k": [1.0, 2.0, 3.0]}}))
    assert c.gains.smc.tangent_damping == 3.0 and c.gains.smc.k == (1.0, 2.0, 3.0) and c.force_des == 20.0
    assert (
        parse_config(dict(model="bluerov2-alpha5", gains={"smc": {"tangent_damping": 1.5}})).gains.smc.tangent_damping
        == 1.5
    )
    assert parse_config(dict(model="nessie-hdt")).gains.smc.tangent_damping == 1.0


def test_thruster_lag_takes_the_models_response():
    """``thruster_lag: true`` lags the vehicle's force with the plant model's own response:
    Nessie's 0.55 Hz after one 10 Hz sample (the reproduction's), the T200s' 3.98 Hz without
    delay; a model without one is a one-line error naming the key."""
    from uvms.errors import ConfigError

    sim = build(parse_config(dict(strategy="coupled", thruster_lag=True)))[2]
    assert (sim.thrusters.cutoff_hz, sim.thrusters.delay_ticks) == (0.55, 1)
    rig = {**BLUEROV_RIG, "thrusters": False, "thruster_lag": True}
    sim = build(parse_config(dict(strategy="coupled", **rig)))[2]
    assert sim.thrusters.cutoff_hz == pytest.approx(3.98, abs=0.01) and sim.thrusters.delay_ticks == 0
    with pytest.raises(ConfigError, match="thruster_lag: model .* actuation.thruster_response"):
        uvms.ThrusterLag.of_model(uvms.load_model(Path(__file__).parent / "data" / "tree.urdf"), 10.0)
