"""Navigation (uvms.sensing.navigation): the error-state EKF is consistent (NEES within its
chi-square bounds) on a moving vehicle, its error RMS is reported, and with sensing on the
controller sees the estimate, never the plant, reproducibly."""

import math

import numpy as np
import pytest
from scipy.stats import chi2

import uvms
from uvms.model import load_model
from uvms.rotations import quat_from_matrix
from uvms.sensing import Sensing
from uvms.sensing.navigation import matrix_of_rpy, rpy_to_world_rates


def state(t):
    """A vehicle on a 2 m circle at 0.4 m/s, heaving, rolling, pitching and yawing."""
    w = 0.2
    p = np.array([2 * math.sin(w * t), 2 * (1 - math.cos(w * t)), 1 + 0.3 * math.sin(0.5 * w * t)])
    v_W = np.array([2 * w * math.cos(w * t), 2 * w * math.sin(w * t), 0.15 * w * math.cos(0.5 * w * t)])
    rpy = np.array([0.05 * math.sin(0.7 * t), 0.04 * math.sin(0.9 * t), 0.3 * math.sin(0.4 * t)])
    drpy = np.array([0.035 * math.cos(0.7 * t), 0.036 * math.cos(0.9 * t), 0.12 * math.cos(0.4 * t)])
    R = matrix_of_rpy(rpy)
    return p, v_W, R, rpy_to_world_rates(rpy) @ drpy


def drive(seed, duration, model="bluerov2-alpha5"):
    m = load_model(model)
    s = Sensing(m, m, seed=seed, seabed_depth_m=10.0)
    nees, err = [], []
    for k in range(int(duration * 10) + 1):
        t = k / 10
        p, v_W, R, w_W = state(t)
        q = np.concatenate([p, quat_from_matrix(R), np.zeros(m.nj)])
        v = np.concatenate([R.T @ v_W, R.T @ w_W, np.zeros(m.nj)])
        meas = s.measure(t, q, v, np.zeros(3), np.eye(3))
        nees.append(s.log()["nav_nees"])
        err.append(meas.q[:3] - p)
    return np.array(nees), np.array(err), s


def test_filter_is_consistent_nees_within_chi_square_bounds():
    """M seeded runs of 30 s: the run-averaged NEES (9 dof) has its mean inside the two-sided 95%
    bounds chi2(9M)/M and lies inside them at >= 70% of the ticks after the first 5 s, never above
    twice the upper bound (no overconfident episode); the NIS of each aiding sensor is near its
    dof. Measured: mean NEES 6.6 of 9, 71% of the ticks inside (a slightly conservative filter:
    docs/sensing.md)."""
    M = 3
    runs = [drive(seed, 30.0) for seed in range(M)]
    avg = np.mean([r[0] for r in runs], axis=0)[50:]
    lo, hi = chi2.ppf([0.025, 0.975], 9 * M) / M
    inside = np.mean((avg >= lo) & (avg <= hi))
    assert inside >= 0.7, (inside, avg.mean(), lo, hi)
    assert lo <= avg.mean() <= hi
    assert avg.max() < 2 * hi
    nis = {}
    for _, _, s in runs:
        for name, x, dof in s.nav.ekf.nis:
            nis.setdefault(name, []).append(x / dof)
    for name, xs in nis.items():  # the mean NIS per dof: 1 for a consistent filter
        assert 0.5 < np.mean(xs) < 1.5, (name, np.mean(xs))
    pos_rms = np.sqrt(np.mean(np.sum(runs[0][1][50:] ** 2, axis=1)))
    assert pos_rms < 0.1  # the acoustic fix alone: 0.25 m per axis


def test_controller_sees_the_estimate_and_reruns_are_bit_identical():
    """A short scenario run with sensors on: the Measurement the controller gets differs from the
    plant's state (estimate, not truth), carries time-stamped readings, and the log keeps the truth
    beside the estimate; two runs with the same seed are bit-identical, another seed is not."""
    from uvms.scenario import build, parse_config, run_scenario

    cfg = dict(
        strategy="coupled", goal=[2.0, 0.0, -2.0], stiffness=1e3, force_des=50.0, sensors="nominal", duration=3.0
    )
    plant, est, sim, ctrl, q0 = build(parse_config(cfg))
    seen = []

    class Spy:
        def reset(self, meas):
            ctrl.reset(meas)

        def __call__(self, meas):
            seen.append(meas)
            return ctrl(meas)

        def log(self):
            return ctrl.log()

    res = uvms.simulate(sim, Spy(), 3.0, q0=q0)
    assert len(seen) == len(res.t)
    dq = np.array([m.q[:3] for m in seen]) - res.q[:, :3]
    assert np.all(np.abs(dq).max(axis=1)[1:] > 0)  # never the plant's position
    assert np.allclose(dq[:, :3], np.column_stack([res.extra[f"nav_err_{c}"] for c in "xyz"]), atol=1e-12)
    assert all(r.arrival <= m.t + 1e-9 and r.stamp <= r.arrival for m in seen for r in m.readings)
    assert {r.sensor for m in seen for r in m.readings} == {
        "imu",
        "ahrs",
        "depth",
        "dvl",
        "position",
        "encoders",
        "wrench",
    }
    a = run_scenario(cfg).result
    b = run_scenario(cfg).result
    c = run_scenario({**cfg, "sensor_seed": 1}).result
    assert np.array_equal(a.q, b.q) and np.array_equal(a.tau, b.tau)
    assert not np.array_equal(a.tau, c.tau)
    s = run_scenario(cfg).summary
    for key in ("nav_position_rms_m", "nav_attitude_rms_deg", "nav_velocity_rms_mps", "nav_nees_mean"):
        assert np.isfinite(s[key]), key


def test_sensors_off_is_the_paper_loop():
    """Without sensing, the Measurement is the truth (the reproduction's loop, unchanged)."""
    from uvms.scenario import build, parse_config

    plant, est, sim, ctrl, q0 = build(
        parse_config(dict(strategy="coupled", goal=[2.0, 0.0, -2.0], stiffness=1e3, force_des=50.0))
    )
    assert sim.sensing is None
    v0 = np.zeros(plant.nv)
    m = sim.sense(0.0, q0, v0, np.zeros(3))
    assert np.array_equal(m.q, q0) and m.readings == ()
    with pytest.raises(Exception, match="sensors"):
        parse_config(dict(strategy="coupled", goal=[2.0, 0.0, -2.0], stiffness=1e3, force_des=50.0, sensors="on"))
