"""The two fixes that let the paper's strategies work on real sensing (docs/sensing.md,
docs/results/sensing/sensing.md): joint rates from the arm's drives instead of differentiated
encoder angles, and the odometry frame (no acoustic fixes) the controllers hold still in once in
contact; and the hold-still metrics judge the true force, not the filtered estimate."""

import math

import numpy as np
import pytest

from uvms.control.estimate import OdometryHold
from uvms.model import load_model
from uvms.sensing import NavTuning, Sensing
from uvms.sim.simulator import Measurement

F_HZ, AMP = 0.3, 0.2  # a joint swinging at 0.3 Hz, 0.2 rad


def joint_rate_errors(tuning, duration=12.0):
    """RMS error of the navigation's joint rates at the 10 Hz ticks, the vehicle at rest and every
    joint swinging (after the first 2 s)."""
    m = load_model("nessie-hdt")
    s = Sensing(m, m, seed=2, tuning=tuning)
    err = []
    for k in range(int(duration * 10) + 1):
        t = k / 10
        w = 2 * math.pi * F_HZ
        qj, qdj = np.full(m.nj, AMP * math.sin(w * t)), np.full(m.nj, AMP * w * math.cos(w * t))
        q = np.concatenate([[0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], qj])
        v = np.concatenate([np.zeros(6), qdj])
        meas = s.measure(t, q, v, np.zeros(3), np.eye(3))
        if t >= 2.0:
            err.append(meas.v[6:] - qdj)
    return float(np.sqrt(np.mean(np.square(err))))


def test_joint_rates_from_the_drives_do_not_lag():
    """The drives' velocities (nessie-hdt's encoders carry them): the rate error at a tick is what
    the newest reading's age (50 ms at 20 Hz, 10 ms latency) explains, AMP w^2 0.05 / sqrt(2) =
    0.025 rad/s RMS, plus the 0.002 rad/s noise. Differentiating the 1.5 mrad, 20 Hz angles
    instead (the g-h filter, ``joint_rates=False``) lags and is noisier: over 3x the error.
    Measured: 0.025 and 0.085 rad/s."""
    drives = joint_rate_errors(NavTuning())
    differentiated = joint_rate_errors(NavTuning(joint_rates=False))
    age = AMP * (2 * math.pi * F_HZ) ** 2 * 0.05 / math.sqrt(2)
    assert drives < 1.3 * age + 0.004, drives
    assert differentiated > 3 * drives, (differentiated, drives)


def test_odometry_takes_no_acoustic_fixes():
    """A vehicle at rest: an acoustic fix 5 m off (an outlier) pulls the map estimate toward it;
    the odometry (IMU, DVL, depth, attitude) does not take it and does not move; its attitude and
    joints are the map's (the same readings). The outlier gate is off here (no ``navigation`` block):
    with it, the map would reject a fix 5 m off (tests/test_faults.py)."""
    import dataclasses

    from uvms.sensing import Reading

    m = load_model("nessie-hdt")
    m = dataclasses.replace(m, sensors=m.sensors.model_copy(update={"navigation": None}))
    s = Sensing(m, m, seed=5, seabed_depth_m=6.0)
    q = np.concatenate([[0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], np.zeros(m.nj)])
    v = np.zeros(m.nv)
    for k in range(51):
        before = s.measure(k / 10, q, v, np.zeros(3), np.eye(3))
    t = 5.1
    outlier = Reading("position", t - 0.35, t, q[:3] + np.array([5.0, 0.0, 0.0]))
    s.suite.tick(s._truth(t, q, v, np.zeros(3)))  # the other readings of this tick are dropped: at rest, no loss
    after = s.nav.step(t, [outlier])
    assert after.p_WB[0] - before.q[0] > 0.02  # the map moved toward the outlier
    assert abs(after.p_OB[0] - before.q_odom[0]) < 0.005  # the odometry did not
    assert "position" in {n for n, *_ in s.nav.ekf.nis} and "position" not in {n for n, *_ in s.nav.odom.nis}
    assert np.allclose(before.q_odom[3:], before.q[3:], atol=0.01)


def test_odometry_hold_freezes_the_map_offset_at_contact():
    """Before contact the controller sees the map estimate; from the first tick in contact it sees
    the odometry shifted by the map-odom offset of that tick (the same pose then), so the map's
    later jumps do not reach it; reset starts over."""
    hold = OdometryHold()
    q_odom = np.array([1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0, 0.5])

    def meas(p_map, p_odom):
        q, qo = q_odom.copy(), q_odom.copy()
        q[:3], qo[:3] = p_map, p_odom
        return Measurement(t=0.0, q=q, v=np.arange(7.0), wrench_E=np.zeros(6), q_odom=qo, v_odom=np.ones(7))

    m0 = meas([1.0, 2.0, 3.0], [1.1, 2.1, 3.0])
    assert hold(m0, in_contact=False) is m0
    first = hold(meas([1.0, 2.0, 3.0], [1.1, 2.1, 3.0]), in_contact=True)
    assert np.allclose(first.q, m0.q) and np.allclose(first.v, 1.0)
    later = hold(meas([1.3, 1.8, 3.0], [1.12, 2.1, 3.0]), in_contact=False)  # a fix moved the map by 0.3 m
    assert np.allclose(later.q[:3], [1.02, 2.0, 3.0]) and hold.active
    hold.reset()
    assert hold(m0, in_contact=False) is m0
    off = OdometryHold(enabled=False)
    assert off(m0, in_contact=True) is m0
    truth_only = Measurement(t=0.0, q=q_odom, v=np.zeros(7), wrench_E=np.zeros(6))
    assert hold(truth_only, in_contact=True) is truth_only  # sensors off: the truth, untouched


@pytest.mark.parametrize("sensors", ["off", "nominal"])
def test_hold_metrics_judge_the_true_force(sensors):
    """With sensing the controller's logged f_n is the filtered estimate: force GRMS, ripple and
    the steady force are computed from the true contact force; without, from the log (the
    paper's loop, unchanged)."""
    from uvms.scenario import parse_config, push_metrics
    from uvms.sim.result import TimeSeries

    cfg = parse_config(
        dict(strategy="coupled", goal=[2.0, 0.0, -2.0], stiffness=1e5, force_des=50.0, sensors=sensors, duration=60.0)
    )
    plant = load_model("nessie-hdt")
    n = 601
    t = np.arange(n) / 10
    q = np.tile(plant.neutral(), (n, 1))
    active = (t >= 10.0).astype(float)
    f_true = 50.0 + 3.0 * np.sin(2 * math.pi * 0.7 * t)  # a 6 N p2p ripple
    f_est = np.full(n, 50.0)  # what a filter would make of it
    extra = {
        "ref_x": np.full(n, 2.0),
        "ref_y": np.zeros(n),
        "ref_z": np.full(n, -2.0),
        "f_n": f_est * active,
        "force_active": active,
    }
    res = TimeSeries(
        model_name=plant.name,
        joint_names=plant.joint_names,
        t=t,
        q=q,
        v=np.zeros((n, plant.nv)),
        tau=np.zeros((n, plant.nv)),
        f_contact_W=np.column_stack([-f_true * active, np.zeros(n), np.zeros(n)]),
        p_WE=np.tile([2.0, 0.0, -2.0], (n, 1)),
        extra=extra,
    )
    m = push_metrics(cfg, plant, res)
    if sensors == "off":
        assert m["force_ripple_n"] == pytest.approx(0.0) and m["force_grms_n"] == pytest.approx(0.0)
    else:
        assert m["force_ripple_n"] == pytest.approx(6.0, rel=0.01)
        assert m["force_grms_n"] == pytest.approx(3.0 / math.sqrt(2), rel=0.02)
