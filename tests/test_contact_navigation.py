"""Contact-aided navigation (docs/sensing.md, "Contact-aided navigation"): the stick detector on
the wrist force alone, the contact point's states in the filter, the estimate's drift in contact
with and without the aiding, a slip detected and the contact released."""

from __future__ import annotations

import numpy as np
import pytest

from uvms.dynamics import api
from uvms.model import load_model
from uvms.sensing import Sensing
from uvms.sensing.contact import ArmKinematics, ContactFigures, StickDetector
from uvms.sensing.navigation import NX

N_W = np.array([1.0, 0.0, 0.0])  # the push's direction into the object


@pytest.fixture(scope="module")
def nessie():
    return load_model("nessie-hdt")


@pytest.fixture(scope="module")
def figures(nessie):
    return ContactFigures.of(nessie.sensors.contact)


def push(f_n, f_t=0.0):
    """The object's force on the end-effector for a push f_n along N_W, f_t along world y."""
    return -f_n * N_W + np.array([0.0, f_t, 0.0])


def detect(fig, forces, speeds=None, dt=0.1):
    """The detector over a sequence of forces (and end-effector velocities): its state per tick."""
    det = StickDetector(N_W, fig)
    speeds = [np.zeros(3)] * len(forces) if speeds is None else speeds
    return det, [det.update(k * dt, f, v).stuck for k, (f, v) in enumerate(zip(forces, speeds))]


# ---------------------------------------------------------------------- entry and exit from F/T


def test_stick_is_entered_after_the_dwell_of_a_settled_push(figures):
    """A steady push well inside the cone: stuck from the first tick the dwell has passed, not
    before; the interval starts there."""
    det, stuck = detect(figures, [push(40.0, 4.0)] * 20)
    first = stuck.index(True)
    assert first == round(figures.dwell_s / 0.1)
    assert all(stuck[first:]) and not any(stuck[:first])
    assert det.intervals == [[pytest.approx(first * 0.1), None]]


@pytest.mark.parametrize(
    "forces, why",
    [
        ([push(3.0)] * 20, "below stick_force_n"),
        ([push(40.0, 0.9 * 0.5 * 40.0 + 2.0)] * 20, "tangential ratio above stick_ratio"),
        ([push(5.5 + 3.0 * k) for k in range(20)], "force rising at 30 N/s"),
    ],
)
def test_no_stick_without_a_settled_push_inside_the_cone(figures, forces, why):
    assert not any(detect(figures, forces)[1]), why


def test_no_stick_while_the_end_effector_moves(figures):
    _, stuck = detect(figures, [push(40.0)] * 20, [np.array([0.0, 0.03, 0.0])] * 20)
    assert not any(stuck)


@pytest.mark.parametrize(
    "after, why",
    [
        (push(1.0), "lift-off"),
        (push(40.0, 0.55 * 40.0), "tangential force"),
    ],
)
def test_a_stuck_contact_is_released_at_lift_off_or_beyond_the_slip_ratio(figures, after, why):
    det, stuck = detect(figures, [push(40.0)] * 10 + [after] * 3)
    assert stuck[9] and not stuck[10], why
    assert det.release_log == [why] and det.intervals[0][1] == pytest.approx(1.0)
    assert det.active_at(0.9) and not det.active_at(1.0) and not det.active_at(0.3)


def test_a_stuck_contact_is_released_by_a_tangential_drift_or_the_gate(figures):
    """The unaided tangential velocity's mean over slip_window_s beyond slip_speed_mps releases
    it (not before the window has filled; 3 cm/s from 2.5 s: the mean passes 1 cm/s at 3.2 s);
    so do release_rejections consecutive rejected measurements (one taken resets the count)."""
    slide = np.array([0.0, 0.03, 0.0])
    det = StickDetector(N_W, figures)
    stuck = [det.update(0.1 * k, push(40.0), np.zeros(3), slide if k >= 25 else np.zeros(3)).stuck for k in range(40)]
    assert stuck[24] and not stuck[-1] and det.release_log == ["tangential speed"]
    assert det.intervals[0][1] == pytest.approx(3.2)
    assert not any(
        det.update(4.0 + 0.1 * k, push(40.0), np.zeros(3), slide).stuck for k in range(20)
    )  # not while it slides
    det, stuck = detect(figures, [push(40.0)] * 10)
    n = figures.release_rejections
    for _ in range(n - 1):
        det.gated(False)
    det.gated(True)
    for _ in range(n - 1):
        det.gated(False)
    assert det.update(1.0, push(40.0), np.zeros(3)).stuck
    det.gated(False)
    assert not det.update(1.1, push(40.0), np.zeros(3)).stuck and det.release_log == ["gate"]


# ---------------------------------------------------------------------- the filter's states


def test_arm_kinematics_agree_with_the_model_at_any_vehicle_pose(nessie):
    """p_BE and J_BE of the detector's arm: R_WB^T (p_WE - p_WB) and R_WB^T J_WE[:, joints] of
    the model's own kinematics at a tilted, displaced vehicle (an independent evaluation)."""
    arm = ArmKinematics(nessie)
    rng = np.random.default_rng(1)
    qj = rng.uniform(-0.5, 0.5, nessie.nj)
    quat = rng.standard_normal(4)
    quat /= np.linalg.norm(quat)
    q = np.concatenate([[0.3, -0.2, 1.5], quat, qj])
    data = nessie.create_data()
    T = api.end_effector_pose(nessie, data, q)
    J = api.end_effector_jacobian(nessie, data, q)
    Tb = api.frame_pose(nessie, data, q, nessie.frame_names[0])
    R_WB = Tb[:3, :3]
    p_BE, J_BE, R_BE = arm.pose(qj)
    np.testing.assert_allclose(p_BE, R_WB.T @ (T[:3, 3] - q[:3]), atol=1e-12)
    np.testing.assert_allclose(J_BE, R_WB.T @ J[:3, 6:], atol=1e-12)
    np.testing.assert_allclose(R_BE, R_WB.T @ T[:3, :3], atol=1e-12)


def test_the_contact_states_enter_and_leave_the_covariance_consistently(nessie):
    """Entering: c = p + R r with the covariance of that sum (a Monte Carlo of the prior agrees);
    leaving: the vehicle's block is the marginal, grown by the slip bound on position and
    velocity only."""
    from uvms.sensing.navigation import VehicleEKF, matrix_of_rpy

    rng = np.random.default_rng(2)
    A = rng.standard_normal((NX, NX)) * 0.01
    P0 = A @ A.T + np.eye(NX) * 1e-4
    R = matrix_of_rpy([0.1, -0.2, 0.7])
    ekf = VehicleEKF(nessie.sensors, 9.81, (np.array([1.0, 2.0, 3.0]), np.zeros(3), R), P0, np.zeros(3))
    r_B, Rr = np.array([0.8, 0.1, 0.5]), np.eye(3) * 1e-6
    ekf.contact_enter(r_B, Rr, 1e-8)
    assert ekf.P.shape == (NX + 3, NX + 3)
    np.testing.assert_allclose(ekf.c, ekf.p + R @ r_B)
    # the same covariance by sampling the error state and the noise (tolerance: 5 standard errors of a
    # sample covariance of 40000, sqrt(var_i var_j / n) ~ 1.4e-5)
    L = np.linalg.cholesky(P0)
    dx = (L @ rng.standard_normal((NX, 40000))).T
    dr = rng.standard_normal((40000, 3)) * 1e-3
    c = np.array([(ekf.p + d[:3]) + _exp(d[6:9]) @ R @ (r_B + e) for d, e in zip(dx, dr)])
    np.testing.assert_allclose(np.cov(c.T), ekf.P[NX:, NX:], rtol=0, atol=7e-5)
    np.testing.assert_allclose(np.cov(np.hstack([dx[:, :3], c]).T)[:3, 3:], ekf.P[:3, NX:], rtol=0, atol=7e-5)
    before = ekf.P[:NX, :NX].copy()
    ekf.contact_release(0.02, 0.8)
    grown = ekf.P - before
    np.testing.assert_allclose(np.diag(grown)[:6], [0.016**2] * 3 + [0.02**2] * 3)
    assert ekf.c is None and ekf.P.shape == (NX, NX) and np.abs(grown[6:, 6:]).max() == 0.0


def _exp(w):
    from uvms.sensing.kernels import exp_so3

    return exp_so3(np.asarray(w, dtype=float))


# ---------------------------------------------------------------------- a scripted contact


def scripted(
    model,
    contact: bool,
    slip_at: float | None = None,
    duration: float = 60.0,
    slip_ratio: float = 0.1,
    slip_speed: float = 0.03,
):
    """Sensing on a scripted truth: the vehicle hovering level and still, the arm still,
    the end-effector pushed on a wall from 5 s (40 N, a 4 N tangential load); from ``slip_at`` on
    the vehicle and the end-effector slide along the wall at ``slip_speed`` (a kinetic friction of
    ``slip_ratio``). The estimate and the truth per tick, and the Sensing."""
    data = model.create_data()
    qj = np.array(model.scenario_value("working_posture"), dtype=float)
    s = Sensing(model, model, seed=3, contact_normal_W=N_W if contact else None)
    rows = []
    for k in range(int(duration * 10) + 1):
        t = 0.1 * k
        ts = 0.0 if slip_at is None else max(t - slip_at, 0.0)
        p = np.array([0.0, slip_speed * ts, -2.0])
        v = np.concatenate([[0.0, slip_speed if ts > 0 else 0.0, 0.0], np.zeros(3), np.zeros(model.nj)])
        q = np.concatenate([p, [0.0, 0.0, 0.0, 1.0], qj])
        f_n = 0.0 if t < 5.0 else min(40.0, 20.0 * (t - 5.0))
        f_W = push(f_n, (slip_ratio if ts > 0 else 0.1) * f_n)
        R_WE = api.end_effector_pose(model, data, q)[:3, :3]
        m = s.measure(t, q, v, f_W, R_WE)
        rows.append((t, m.q_odom[:3].copy(), p))
    return rows, s


def drift(rows, t0, t1):
    """The odometry's error in contact: its displacement since t0 less the truth's, largest norm."""
    base = next(r for r in rows if r[0] >= t0)
    return max(np.linalg.norm((o - base[1]) - (p - base[2])) for t, o, p in rows if t0 <= t <= t1)


def test_in_contact_the_estimate_stays_within_5_mm_and_drifts_without_the_aiding(nessie):
    """The vehicle held against a stuck contact for 50 s: with the aiding the odometry's position
    error since the stick is under 5 mm; without it the DVL's noise integrates to more (the same
    sensor seed)."""
    with_aid, s = scripted(nessie, True)
    without, _ = scripted(nessie, False)
    t_stick = s.nav.detector.intervals[0][0]
    assert 5.0 < t_stick < 8.0 and s.nav.detector.intervals[0][1] is None
    e_with, e_without = drift(with_aid, t_stick + 1.0, 60.0), drift(without, t_stick + 1.0, 60.0)
    assert e_with < 0.005 and e_without > 2.0 * e_with, (e_with, e_without)
    nav = s.navigation()
    assert nav["contact_aided_s"] == pytest.approx(60.0 - s.nav.horizon - t_stick, abs=0.1)
    assert nav["rejected"]["contact"] == 0 and nav["contact_entries"] == 1


@pytest.mark.parametrize(
    "speed, ratio, why",
    [(0.03, 0.1, "tangential speed"), (0.015, 0.1, "tangential speed"), (0.03, 0.6, "tangential force")],
)
def test_a_slip_is_detected_and_the_contact_released(nessie, speed, ratio, why):
    """At 20 s the end-effector starts sliding along the wall: on a low-friction wall (the force
    stays inside the cone, 0.1 of f_n: caught by the DVL's tangential velocity, which the aiding
    does not touch) and beyond the slip ratio (0.6: caught by the force). The contact is released
    within 2 s and not entered again while it slides, and the filter then takes the DVL's
    readings (none rejected)."""
    rows, s = scripted(nessie, True, slip_at=20.0, duration=30.0, slip_ratio=ratio, slip_speed=speed)
    det = s.nav.detector
    assert len(det.intervals) == 1 and det.intervals[0][1] is not None and 20.0 < det.intervals[0][1] < 22.0
    assert det.release_log == [why]
    assert s.nav.ekf.c is None and s.nav.odom.c is None
    nav = s.navigation()
    assert nav["rejected"]["dvl"] == 0 and nav["rejected_odometry"]["dvl"] == 0
    assert nav["contact_entries"] == 1 and nav["contact_releases"] == {why: 1}


# ---------------------------------------------------------------------- the scenario key


def test_the_key_is_refused_without_sensors_and_left_out_of_the_dump_when_off():
    from uvms.scenario import parse_config, unused_keys

    assert "contact_navigation" not in parse_config({}).model_dump()
    cfg = parse_config({"contact_navigation": True})
    assert [k for k, _ in unused_keys(cfg)] == ["contact_navigation"]
    assert not unused_keys(parse_config({"contact_navigation": True, "sensors": "nominal"}))


def test_a_model_without_the_contact_block_is_refused(nessie):
    with pytest.raises(ValueError, match="contact_normal_W: model 'nessie-hdt' has no sensors.contact"):
        Sensing(nessie, _Without(nessie), contact_normal_W=N_W)


def test_uvms_run_refuses_the_flag_with_the_sensors_off(capsys):
    from uvms.cli import main

    args = ["run", "--strategy", "coupled", "--goal", "2", "0", "-2", "--stiffness", "1e5", "--force", "50"]
    code = main([*args, "--contact-navigation", "--duration", "1"])
    err = capsys.readouterr().err.strip()
    assert (
        code == 2 and "\n" not in err and err.startswith("uvms: error: --contact-navigation: only the sensors use it")
    )


class _Without:
    """The estimate's model with its sensors block lacking the contact figures."""

    def __init__(self, model):
        self._m = model
        self.sensors = model.sensors.model_copy(update={"contact": None})

    def __getattr__(self, name):
        return getattr(self._m, name)


def test_the_contact_measurements_jacobian_is_that_of_its_prediction(nessie):
    """H of contact_model against central differences of r_B = R^T (c - p) over the error state
    injected as the filter injects it (p + dp, exp(dtheta) R, c + dc)."""
    from uvms.sensing.navigation import VehicleEKF, matrix_of_rpy

    R = matrix_of_rpy([0.2, -0.1, 1.0])
    ekf = VehicleEKF(nessie.sensors, 9.81, (np.array([1.0, 2.0, 3.0]), np.zeros(3), R), np.eye(NX) * 1e-4, np.zeros(3))
    ekf.contact_enter(np.array([0.7, -0.2, 0.4]), np.eye(3) * 1e-6, 0.0)
    pred, H = ekf.contact_model()
    np.testing.assert_allclose(pred, R.T @ (ekf.c - ekf.p), atol=1e-15)

    def h(dx):
        Rt = _exp(dx[6:9]) @ R
        return Rt.T @ ((ekf.c + dx[NX:]) - (ekf.p + dx[:3]))

    eps = 1e-6
    num = np.column_stack([(h(eps * e) - h(-eps * e)) / (2 * eps) for e in np.eye(NX + 3)])
    np.testing.assert_allclose(H, num, atol=1e-8)


@pytest.mark.parametrize(
    "change, message",
    [
        ({"dwell_s": 0.0}, "key 'dwell_s': expected a positive value"),
        ({"release_force_n": 6.0}, "key 'release_force_n': expected at most stick_force_n"),
        ({"stick_ratio": 0.6}, "key 'stick_ratio': expected at most slip_ratio"),
    ],
)
def test_the_model_files_contact_block_is_checked(nessie, change, message):
    from pydantic import ValidationError

    from uvms.model.schema import ContactAidBlock

    data = nessie.sensors.contact.model_dump()
    for k, v in change.items():
        data[k] = {**data[k], "value": v}
    with pytest.raises(ValidationError, match=message):
        ContactAidBlock.model_validate(data)
    assert ContactAidBlock.model_validate(nessie.sensors.contact.model_dump()) == nessie.sensors.contact


def test_contact_navigation_below_its_friction_cone_is_warned():
    """The aiding assumes the contact sticks up to sensors.contact.slip_ratio: a scenario with less
    static friction is warned at setup (it slides and re-enters over and over); at 0.5 it is not."""
    import warnings

    from uvms.scenario import setup

    base = dict(goal=(2.0, 0.0, -2.0), stiffness=1e5, sensors="nominal", contact_navigation=True, duration=1.0)
    with pytest.warns(UserWarning, match="contact_navigation: the contact's static friction 0 is below the 0.5"):
        setup({**base, "friction": 0.0})
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        setup({**base, "friction": 0.5})
