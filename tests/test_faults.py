"""Faults and outliers (docs/sensing.md, "Faults", "Outlier gating", "Degraded navigation"):
the DVL's random bottom-lock loss and outlier pings, the navigation's chi-square gate, the
summary's ``navigation`` block, the strategies' fallback without the DVL and a failed thruster."""

import math

import numpy as np
import pytest
from scipy.stats import chi2

from uvms.errors import ConfigError
from uvms.model import load_model
from uvms.model.schema import Sourced
from uvms.sensing import Reading, Sensing, SensorSuite, Truth, VehicleEKF
from uvms.sensing.navigation import NX
from uvms.sensing.sensors import LossProcess

G = 9.81


@pytest.fixture(scope="module")
def nessie():
    return load_model("nessie-hdt")


def dvl_with(spec, **vals):
    """The sensors block with some of the DVL's figures replaced."""
    d = spec.dvl
    return spec.model_copy(
        update={"dvl": d.model_copy(update={k: Sourced[float](value=v, source="test") for k, v in vals.items()})}
    )


def at_rest(t):
    return Truth(
        t,
        np.array([0.0, 0.0, 1.0]),
        np.array([0.0, 0.0, 0.0, 1.0]),
        np.zeros(3),
        np.zeros(3),
        np.zeros(6),
        np.zeros(3),
        np.zeros(3),
        np.zeros(6),
    )


def test_random_loss_process_matches_the_model_files_rate_and_duration(nessie):
    """Over 2e5 s the process's losses come at the model file's rate per second of lock and last
    its mean duration, and the 8 Hz pings it takes are the lost fraction mean / (mean + 1 / rate):
    each within 10% (about 2000 losses: 1 sigma of either estimate is 2.3%)."""
    d = nessie.sensors.dvl
    rate, mean = float(d.dropout_rate_per_s.value), float(d.dropout_mean_s.value)
    p = LossProcess(rate, mean, np.random.default_rng(12))
    T, hz = 2.0e5, float(d.rate_hz.value)
    lost = sum(p.lost(k / hz) for k in range(int(T * hz)))
    iv = np.array([(a, min(b, T)) for a, b in p.intervals if a < T])
    down = float(np.sum(iv[:, 1] - iv[:, 0]))
    assert len(iv) / (T - down) == pytest.approx(rate, rel=0.1)
    assert float(np.mean(iv[:-1, 1] - iv[:-1, 0])) == pytest.approx(mean, rel=0.1)
    assert lost / (T * hz) == pytest.approx(mean / (mean + 1.0 / rate), rel=0.1)


def test_faults_leave_the_other_pings_as_they_were(nessie):
    """With the faults on, every DVL reading that still arrives is the faults-off reading of the
    same ping (the faults draw from their own stream), but for the outliers, off by exactly the
    spike's magnitude; the lost pings are counted."""
    spec = dvl_with(nessie.sensors, dropout_rate_per_s=0.1, spike_rate_per_s=1.0)
    runs = []
    for faults in (False, True):
        s = SensorSuite(spec, G, seed=4, seabed_depth_m=6.0, enabled=("dvl",), faults=faults)
        rs = [r for k in range(301) for r in s.tick(at_rest(k * 1.0))]
        runs.append((s, {r.stamp: r.value for r in rs}))
    (_, off), (s, on) = runs
    assert s.dvl_random_losses > 10 and len(s.dvl_spike_stamps) > 100
    assert len(off) - len(on) == s.dvl_random_losses
    spikes = set(s.dvl_spike_stamps)
    for t, v in on.items():
        if t in spikes:
            assert np.linalg.norm(v - off[t]) == pytest.approx(float(spec.dvl.spike_mps.value), rel=1e-9)
        else:
            assert np.array_equal(v, off[t])


def test_gate_accepts_consistent_readings_at_its_false_alarm_rate(nessie):
    """Readings drawn from the filter's own innovation distribution N(0, S) are rejected at
    1 - gate_probability (here 1%, 20000 readings each of a 3-dof fix and a 1-dof depth):
    within 4 binomial sigmas (0.28 percentage points); the model file's gate is the chi-square
    quantile of its probability."""
    rng = np.random.default_rng(5)
    P0 = np.diag(np.full(NX, 0.05**2))
    ekf = VehicleEKF(nessie.sensors, G, (np.zeros(3), np.zeros(3), np.eye(3)), P0, np.zeros(3), gate_probability=0.99)
    n, sig = 20000, 0.25
    for name, dof in (("position", 3), ("depth", 1)):
        S = (0.05**2 + sig**2) * np.eye(dof)
        L = np.linalg.cholesky(S)
        for _ in range(n):
            ekf.P, ekf.p = P0.copy(), np.zeros(3)
            y = L @ rng.standard_normal(dof)
            value = y if dof == 3 else y + ekf.p[2]
            ekf.update(Reading(name, 0.0, 0.0, np.asarray(value, dtype=float)), sig)
        tol = 4.0 * math.sqrt(0.01 * 0.99 / n)
        assert ekf.rejected[name] / n == pytest.approx(0.01, abs=tol), name
        assert ekf.gate(dof) == pytest.approx(chi2.ppf(0.99, dof), rel=1e-12)
    gate = float(nessie.sensors.navigation.gate_probability.value)
    assert VehicleEKF(
        nessie.sensors, G, (np.zeros(3), np.zeros(3), np.eye(3)), P0, np.zeros(3), gate_probability=gate
    ).gate(3) == pytest.approx(chi2.ppf(gate, 3), rel=1e-12)


def test_gate_rejects_every_injected_outlier_and_counts_it(nessie):
    """A vehicle at rest for 60 s (no random losses) with an outlier ping every 2 s on average (0.5 m/s, 100 times the
    DVL's noise floor): the map and odometry filters reject exactly the outlier pings (the gate's
    false alarms at 1e-6 expect 5e-4 of the 480 others), the summary counts them, and the velocity
    estimate is not thrown by them (within 2 cm/s)."""
    import dataclasses

    m = nessie
    plant = dataclasses.replace(m, sensors=dvl_with(m.sensors, spike_rate_per_s=0.5, dropout_rate_per_s=0.0))
    s = Sensing(plant, m, seed=3, seabed_depth_m=6.0, faults=True)
    q = np.concatenate([[0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], np.zeros(m.nj)])
    v = np.zeros(m.nv)
    worst = 0.0
    for k in range(601):
        meas = s.measure(k / 10, q, v, np.zeros(3), np.eye(3))
        if k > 20:
            worst = max(worst, float(np.max(np.abs(meas.v[:3]))))
    spikes = s.suite.dvl_spike_stamps
    assert len(spikes) > 15
    arrived = [t for t in spikes if t + s.nav.horizon <= 60.0 - 0.1]  # taken by the filter by the end
    for f in (s.nav.ekf, s.nav.odom):
        rejected = [t for name, t in f.rejected_log if name == "dvl"]
        assert rejected == pytest.approx(arrived, abs=1e-9)
    nav = s.navigation()
    assert nav["dvl_spikes"] == len(spikes) and nav["rejected"]["dvl"] == len(arrived)
    assert nav["rejected"]["position"] == nav["rejected"]["depth"] == nav["rejected"]["ahrs"] == 0
    assert worst < 0.02
    assert nav["degraded"] is None


def fallback_run(strategy, duration):
    from uvms.scenario import run_scenario

    return run_scenario(
        dict(
            strategy=strategy,
            goal=(2.0, 0.0, -2.0),
            stiffness=1e5,
            force_des=50.0,
            sensors="nominal",
            seabed_depth=60.0,
            duration=duration,
        )
    )


@pytest.mark.parametrize("strategy", ["coupled", "decoupled"])
def test_without_dvl_the_vehicle_holds_where_it_lost_it_and_stays_level(strategy, nessie):
    """seabed_depth 60: the DVL's beams never find the bottom. The navigation is degraded from
    the model file's dvl_timeout_s on; from then the vehicle stays within 1 m of where it was
    for 30 s and within 10 deg of level, and the run says why it failed."""
    from uvms.rotations import tilt

    timeout = float(nessie.sensors.navigation.dvl_timeout_s.value)
    out = fallback_run(strategy, duration=timeout + 31.0)
    m = out.summary["metrics"] if "metrics" in out.summary else out.summary
    nav = m["navigation"]
    t_f = nav["degraded_at_s"]
    assert timeout < t_f <= timeout + 0.2  # the first control tick past the timeout
    r = out.result
    t = np.asarray(r.t)
    win = (t >= t_f - 1e-9) & (t <= t_f + 30.0 + 1e-9)
    assert t[win][-1] == pytest.approx(t_f + 30.0, abs=1e-6)
    p = np.asarray(r.q[:, :3])
    drift = np.linalg.norm(p[win] - p[win][0], axis=1)
    assert drift.max() < 1.0, drift.max()
    assert np.degrees(tilt(np.asarray(r.q[win, 3:7]))).max() < 10.0
    assert nav["dvl_lost_s"] == pytest.approx(t[-1], abs=0.2)
    assert f"navigation degraded: no DVL for {nav['dvl_longest_gap_s']:.0f} s" in out.summary["reason"]


def test_summary_navigation_block_of_a_nominal_run():
    """A nominal sensing run: the summary's navigation block has every figure, the DVL never
    missing for long, nothing rejected, the position std positive and within the bound, not
    degraded; without sensors there is no block."""
    from uvms.scenario import parse_config, push_metrics, run_scenario

    out = run_scenario(
        dict(
            strategy="decoupled", goal=(2.0, 0.0, -2.0), stiffness=1e5, force_des=50.0, sensors="nominal", duration=8.0
        )
    )
    m = out.summary["metrics"] if "metrics" in out.summary else out.summary
    nav = m["navigation"]
    assert set(nav) == {
        "dvl_lost_s",
        "dvl_longest_gap_s",
        "dvl_random_losses",
        "dvl_spikes",
        "rejected",
        "rejected_odometry",
        "max_position_std_m",
        "degraded_at_s",
        "degraded",
    }
    assert nav["dvl_lost_s"] == 0.0 and nav["dvl_longest_gap_s"] < 0.5
    assert not any(nav["rejected"].values()) and not any(nav["rejected_odometry"].values())
    assert 0.0 < nav["max_position_std_m"] < 0.5
    assert nav["degraded"] is None and nav["degraded_at_s"] is None
    off = push_metrics(parse_config({"duration": 8.0}), load_model("nessie-hdt"), None)
    assert "navigation" not in off


def test_fault_keys_at_their_defaults_leave_a_scenario_as_it_was():
    """dvl_faults off and no failed thrusters are left out of a scenario's dump (run folders' and
    caches' identities unchanged); a mapping and a list of {name, at_s} give the same failures."""
    from uvms.scenario import parse_config

    dump = parse_config({}).model_dump()
    assert "dvl_faults" not in dump and "failed_thrusters" not in dump
    a = parse_config({"thrusters": True, "failed_thrusters": {"T1": 3.0}}).thruster_failures
    b = parse_config({"thrusters": True, "failed_thrusters": [{"name": "T1", "at_s": 3.0}]}).thruster_failures
    assert a == b == (("T1", 3.0),)
    assert parse_config({"failed_thrusters": ["T1"]}).thruster_failures == (("T1", 0.0),)


class Constant:
    """A controller commanding one generalised force."""

    def __init__(self, tau):
        self.tau = np.asarray(tau, dtype=float)

    def reset(self, meas):
        pass

    def __call__(self, meas):
        return self.tau.copy()

    def log(self):
        return {}


def test_a_failed_thruster_is_never_commanded_and_the_others_take_its_share(nessie):
    """From its failure time on a thruster's command and thrust are 0 (its lag and delay line
    emptied), and the others meet a command inside their polytope exactly; the allocation of the
    set without it never uses it."""
    from types import SimpleNamespace

    from uvms.control.allocation import ThrusterActuation, thruster_set

    ts = thruster_set(nessie)
    name = ts.names[0]
    rest = ts.without([name])
    tau = np.zeros(nessie.nv)
    tau[:6] = rest.matrix @ (0.2 * rest.max_thrust * np.array([1.0, -1.0, 0.5, 1.0, -0.5]))  # inside their polytope
    act = ThrusterActuation(Constant(tau), ts, 0.1, failures=[(name, 1.0)])
    act.reset(SimpleNamespace(t=0.0))
    k_fail = ts.names.index(name)
    for k in range(60):
        out = act(SimpleNamespace(t=k * 0.1))
        if k * 0.1 >= 1.0 - 1e-9:
            assert act.u[k_fail] == 0.0 and act.log()[f"thrust_{name}"] == 0.0
            assert np.allclose(out[:6], ts.matrix @ act.u)
    assert act.failed_at == {name: pytest.approx(1.0)}
    alloc = rest.allocate(tau[:6])
    assert name not in rest.names and rest.n == ts.n - 1 and alloc.exact
    assert np.allclose(out[:6], tau[:6], atol=1e-3)  # settled through the lag onto the command
    with pytest.raises(ConfigError, match="failed_thrusters: unknown thruster"):
        ts.without(["nope"])


def test_feasible_force_with_a_failed_thruster_does_not_rise(nessie):
    """The feasibility check knows a failed thruster: the coupled strategy's feasible force at the
    paper's goal with one thruster out is at most the one with all of them; with one of Nessie's
    two surge thrusters out (half the surge authority) it is lower."""
    from uvms.control.allocation import thruster_set
    from uvms.scenario.feasibility import feasible_force

    name = thruster_set(nessie).names[0]
    full = feasible_force(nessie, (2.0, 0.0, -2.0), thrusters=True)
    less = feasible_force(nessie, (2.0, 0.0, -2.0), thrusters=True, failed_thrusters=(name,))
    assert less.force_n <= full.force_n + 1e-6
    assert name == "fwd-port" and less.force_n < full.force_n - 1.0
    assert less.thrust is not None and len(less.thrust) == len(full.thrust) - 1
    with pytest.raises(ConfigError, match="needs the thrusters"):
        feasible_force(nessie, (2.0, 0.0, -2.0), failed_thrusters=(name,))


def test_no_gate_without_noise():
    """Exact readings (noise scale 0) are never rejected: the covariance is only its floor there,
    so a gate would reject consistent readings for the model's own small errors (it rejected
    hundreds of AHRS and DVL readings a run before); the filters' gate is off, as NEES is null."""
    from uvms.scenario import run_scenario

    out = run_scenario(
        dict(
            strategy="coupled",
            goal=(2.0, 0.0, -2.0),
            stiffness=1e5,
            force_des=50.0,
            sensors="nominal",
            sensor_noise_scale=0.0,
            duration=8.0,
        )
    )
    nav = out.summary["navigation"]
    assert not any(nav["rejected"].values()) and not any(nav["rejected_odometry"].values()), nav
