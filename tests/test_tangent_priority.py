"""Friction priority in the contact's tangent plane (``tangent_priority: friction``; docs/control.md,
uvms.control.sliding): the position law leaves the tangent plane to the static friction once
force control is on. The law's own properties on the compiled kernel, and the stiff case of the
contact-aided navigation's targets (docs/design/2026-12-25-hold-in-contact.md), shortened to
95 s (contact at 55-58 s, the 30 s window after the force ramp)."""

from __future__ import annotations

import numpy as np
import pytest

from uvms.control import kernels as CK
from uvms.control.gains import SMCGains
from uvms.control.sliding import smc_params
from uvms.scenario import CRITERIA, parse_config, run_scenario
from uvms.scenario.config import unused_keys

N_W = np.array([1.0, 0.0, 0.0])
STIFF = dict(goal=(2.0, 0.0, -2.0), stiffness=1e5, friction=0.5, duration=95.0)


# the kernels' Python source, run as such: a direct call of a compiled kernel would add a signature
# that tests/test_control_kernels.py's warm-up check does not expect of a run
_position, _account, _start = (getattr(f, "py_func", f) for f in (CK.smc_position, CK.smc_account, CK.smc_start_force))


def _law(priority, force_on=True):
    G = smc_params(SMCGains(), 0.1, N_W, "force", tangent_priority=priority)
    S = CK.new_smc_state()
    if force_on:
        _start(S)
    return G, S


def _tick(G, S, e, e_dot, B):
    u = _position(G, S, np.asarray(e, float), np.asarray(e_dot, float), B)
    _account(G, S, u, np.zeros(3))  # applied as commanded: the end-effector does not follow (stuck)
    return u


def test_in_contact_the_tangent_plane_neither_winds_up_nor_sees_the_tangential_error():
    """A stuck end-effector 3 mm off its reference along the plane, still: with the law as it is,
    the integral and the auxiliary term wind up (the tangential command grows tick after tick
    toward rho1 + k B c2 int e); with friction priority the command has no tangential part that
    depends on the tangential error, its rate, or the states' history."""
    rng = np.random.default_rng(3)
    A = rng.normal(size=(3, 3))
    B = A @ A.T / 3.0 + 0.2 * np.eye(3)  # an inverse inertia, symmetric positive definite
    e = np.array([0.0, 0.003, -0.002])  # along the plane
    G, S = _law("position")
    u_first = _tick(G, S, e, np.zeros(3), B)
    for _ in range(600):
        u_last = _tick(G, S, e, np.zeros(3), B)
    t = np.array([0.0, 1.0, 1.0])
    assert np.linalg.norm(u_last * t) > 3.0 * np.linalg.norm(u_first * t)  # wound up
    G, S = _law("friction")
    u = [_tick(G, S, e, np.zeros(3), B) for _ in range(600)]
    np.testing.assert_allclose(u, 0.0, atol=0.0)  # no normal error: no command at all
    assert not np.any(S.int_e)
    # the normal damping is the law's, whatever the tangential error, its rate and the history
    e_dot_n = np.array([-0.01, 0.0, 0.0])
    for e_t, e_dot_t in ((np.zeros(3), np.zeros(3)), (e, np.array([0.0, 0.02, -0.05]))):
        G, S = _law("friction")
        for _ in range(50):
            _tick(G, S, rng.normal(size=3) * 0.01 * t, rng.normal(size=3) * 0.01 * t, B)
        u_f = _tick(G, S, e_t, e_dot_n + e_dot_t, B)
        np.testing.assert_allclose(u_f, G.k * (B @ e_dot_n), rtol=1e-12, atol=1e-15)


def test_before_force_control_the_law_is_the_same_bit_for_bit():
    rng = np.random.default_rng(5)
    B = np.diag([0.3, 0.2, 0.1])
    (Gp, Sp), (Gf, Sf) = _law("position", force_on=False), _law("friction", force_on=False)
    for _ in range(100):
        e, e_dot = rng.normal(size=3) * 0.05, rng.normal(size=3) * 0.05
        assert np.array_equal(_tick(Gp, Sp, e, e_dot, B), _tick(Gf, Sf, e, e_dot, B))
    assert np.array_equal(Sp.z, Sf.z) and np.array_equal(Sp.int_e, Sf.int_e)


def test_the_key_is_checked_left_out_of_the_dump_at_its_default_and_refused_with_a_users_controller():
    with pytest.raises(ValueError, match="tangent_priority"):
        smc_params(SMCGains(), 0.1, N_W, tangent_priority="stick")
    assert "tangent_priority" not in parse_config({}).model_dump()
    cfg = parse_config(dict(tangent_priority="friction"))
    assert cfg.model_dump()["tangent_priority"] == "friction"
    assert [k for k, _ in unused_keys(cfg, controller=True)] == ["tangent_priority"]


def test_nessie_decoupled_on_the_true_state_holds_the_force_without_the_friction_cone():
    """The law as it is holds 54.7 N against 50 (150 s): the tangent plane's integrators wind up
    against the static friction to 27 N of tangential force, 0.49 of the normal one, at the cone."""
    out = run_scenario(dict(strategy="decoupled", force_des=50.0, tangent_priority="friction", **STIFF))
    s, ts = out.summary, out.result.to_pandas()
    assert s["success"], s["reason"]
    assert abs(s["steady_force_n"] - 50.0) <= 0.01 * 50.0
    last = ts[ts.t >= ts.t.iloc[-1] - 30.0]
    ratio = np.hypot(last.fy, last.fz) / last.f_n
    assert ratio.max() < 0.2


@pytest.mark.parametrize(
    "model,strategy",
    [
        ("nessie-hdt", "coupled"),
        ("nessie-hdt", "decoupled"),
        ("bluerov2-alpha5", "coupled"),
        ("bluerov2-alpha5", "decoupled"),
    ],
)
def test_both_strategies_hold_still_under_nominal_sensing_with_the_contact_aiding(model, strategy):
    """The targets: tangential excursion under 1 cm and force ripple under 5% of F_des, in the
    stiff case at nominal sensing with the model files' latencies, friction 0.5; bluerov2-alpha5
    through its thrusters at 20 N. With the law as it is three of the four miss (150 s: ripple
    14.7 N, 9.8 N, 7.6 N)."""
    extra = dict(thrusters=True, force_des=20.0) if model == "bluerov2-alpha5" else dict(force_des=50.0)
    cfg = dict(
        model=model,
        strategy=strategy,
        sensors="nominal",
        contact_navigation=True,
        tangent_priority="friction",
        **STIFF,
        **extra,
    )
    s = run_scenario(cfg).summary
    f_des = extra["force_des"]
    assert s["success"], s["reason"]
    assert s["tangential_p2p_m"] < 0.01
    assert s["force_ripple_n"] < 0.05 * f_des
    assert abs(s["steady_force_n"] - f_des) <= CRITERIA.force_tolerance * f_des
    assert s["max_tilt_deg"] < 20.0


def test_uvms_run_takes_the_flag_and_refuses_it_on_a_frictionless_contact_or_with_a_users_controller(tmp_path, capsys):
    """Frictionless, nothing would hold the end-effector along the plane: the coupled strategy on
    the true state slid 3.6 m and turned over (173 deg) in the stiff case."""
    import json

    from uvms.cli import main

    args = ["run", "--strategy", "decoupled", "--goal", "2", "0", "-2", "--stiffness", "1e5", "--force", "50"]
    out = tmp_path / "run"
    flag = ["--tangent-priority", "friction", "--duration", "1", "--no-animation", "--out", str(out)]
    code = main([*args, *flag])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "\n" not in err and "key 'tangent_priority'" in err and "frictionless" in err
    assert not out.exists()
    code = main([*args, *flag, "--friction", "0.5"])
    assert code == 1  # it ran, and failed its criteria: no contact in 1 s
    assert json.loads((out / "config.json").read_text())["tangent_priority"] == "friction"
    capsys.readouterr()
    code = main([*args[:1], *args[3:], "--controller", "uvms.policies:Coupled", "--tangent-priority", "friction"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "\n" not in err and "--tangent-priority" in err
