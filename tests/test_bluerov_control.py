"""Both strategies on the BlueROV2 Heavy + Reach Alpha 5 rig (a 15 kg vehicle, a 1.1 kg 4-joint arm),
out of the box: gains sized from the model (uvms.control.gains), the rig's scenario defaults
(its model file's scenario.defaults: 20 N, 0.5 ms physics step)."""

from __future__ import annotations

import numpy as np
import pytest

import uvms
from uvms.control.gains import Gains, PILIMGains, band_scale, sized_gains, sized_m_min, sized_pilim
from uvms.scenario import CRITERIA, parse_config, postures, run_scenario


@pytest.mark.parametrize("strategy", ["coupled", "decoupled"])
def test_both_strategies_reach_and_hold_still_on_the_bluerov(strategy):
    # contact at 55-58 s with the default 60 s trajectory; 95 s leaves the 30 s window after the ramp
    out = run_scenario(
        dict(model="bluerov2-alpha5", strategy=strategy, goal=(2.0, 0.0, -2.0), stiffness=1e4, duration=95.0)
    )
    s = out.summary
    assert out.config.force_des == 20.0  # the rig's default, below what it can hold here:
    assert s["max_feasible_force_n"] >= 1.5 * out.config.force_des
    assert s["success"], s["reason"]
    assert s["contact"] and not s["diverged"]
    assert s["tangential_p2p_m"] <= 0.01 and s["force_ripple_n"] <= 0.05 * 20.0
    assert abs(s["steady_force_n"] - 20.0) <= CRITERIA.force_tolerance * 20.0


def test_an_explicit_force_overrides_the_rigs_default():
    assert parse_config(dict(model="bluerov2-alpha5", force_des=30.0)).force_des == 30.0
    assert parse_config(dict(model="bluerov2-alpha5")).dt == 5e-4
    assert parse_config(dict()).force_des == 50.0  # nessie-hdt's


def test_gain_sizing_keeps_nessie_and_scales_the_bluerov():
    """The rules (gains.band_scale): Nessie's estimated model keeps every default gain exactly (so
    the paper's reproduction is unchanged); the BlueROV's vehicle loops keep their gain per sample
    kpv T / M within the band (1.5) of the design's, and its arm bound follows its mass."""
    g = PILIMGains()
    for name, scale in (("nessie-hdt", 1.03), ("bluerov2-alpha5", 1.03)):
        est = uvms.load_model(name).perturbed(mass_scale=scale)
        q = est.neutral()
        q[7:] = postures(parse_config(dict(model=name)), est)[0]  # the scenarios' start posture
        M = np.diag(uvms.mass_matrix(est, est.create_data(), q))[:6]
        sized = sized_pilim(g, M)
        per_sample = np.array(sized.kpv) * 0.1 / M
        design = np.array(g.kpv) * 0.1 / np.array(g.design_inertia)
        if name == "nessie-hdt":
            assert sized == g and sized_gains(Gains(), est, 0.1) == Gains()
            assert sized_m_min(Gains().arm, float(np.sum(est.mass[1:]))) == Gains().arm.m_min
        else:
            ok = np.array(g.kpv) > 0
            ratio = per_sample[ok] / design[ok]
            assert np.all(ratio <= 1.5 + 1e-9) and np.all(ratio >= 1 / 1.5 - 1e-9)
            assert sized_m_min(Gains().arm, float(np.sum(est.mass[1:]))) < 0.3 * Gains().arm.m_min
            null = sized_gains(Gains(), est, 0.1).null
            assert null.attitude_kp == pytest.approx(16.0) and null.attitude_kd == pytest.approx(8.0)
    # band_scale is continuous at the band's edges
    assert band_scale(1.5, 1.5) == 1.0 and band_scale(1.5 + 1e-12, 1.5) == pytest.approx(1.0)
    assert band_scale(1 / 1.5, 1.5) == 1.0 and band_scale(0.1, 1.5) == pytest.approx(0.15)
