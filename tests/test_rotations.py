"""uvms.rotations against independent implementations: Pinocchio's rpy and elementary rotations
composed by hand; TimeSeries.rpy and the model loader use this module, so they are checked by
round trips."""

from __future__ import annotations

import numpy as np
import pytest

from uvms import rotations as Rt


def _elementary(r, p, y):
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


@pytest.fixture
def rpys():
    rng = np.random.default_rng(7)
    return np.column_stack([rng.uniform(-np.pi, np.pi, 50), rng.uniform(-1.5, 1.5, 50), rng.uniform(-np.pi, np.pi, 50)])


def test_matrix_from_rpy_is_rz_ry_rx(rpys):
    Rs = Rt.matrix_from_rpy(rpys)
    for a, R in zip(rpys, Rs):
        np.testing.assert_allclose(R, _elementary(*a), atol=1e-12)
    np.testing.assert_allclose(Rt.rpy_from_matrix(Rs), rpys, atol=1e-10)
    np.testing.assert_allclose(Rt.matrix_from_rpy(rpys[0]), Rs[0])  # one attitude in, one out


def test_quaternion_round_trips_and_result_rpy(rpys):
    from uvms.sim.result import TimeSeries

    q = Rt.quat_from_rpy(rpys)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(Rt.rpy_from_quat(q), rpys, atol=1e-10)
    np.testing.assert_allclose(Rt.matrix_from_quat(q), Rt.matrix_from_rpy(rpys), atol=1e-12)
    qq = np.zeros((len(q), 13))
    qq[:, 3:7] = q
    res = TimeSeries(
        model_name="m",
        joint_names=[],
        t=np.zeros(len(q)),
        q=qq,
        v=np.zeros((len(q), 12)),
        tau=np.zeros((len(q), 12)),
        f_contact_W=np.zeros((len(q), 3)),
        p_WE=np.zeros((len(q), 3)),
        extra={},
        dt=1e-3,
        control_rate=10.0,
    )
    np.testing.assert_allclose(res.rpy(), rpys, atol=1e-10)  # the simulator's closed form agrees


def test_against_pinocchio(rpys):
    pin = pytest.importorskip("pinocchio")
    for a in rpys[:10]:
        np.testing.assert_allclose(Rt.matrix_from_rpy(a), pin.rpy.rpyToMatrix(*a), atol=1e-12)
        np.testing.assert_allclose(
            Rt.rpy_from_matrix(pin.rpy.rpyToMatrix(*a)), pin.rpy.matrixToRpy(pin.rpy.rpyToMatrix(*a)), atol=1e-10
        )


def test_tilt():
    assert Rt.tilt(Rt.quat_from_rpy([0.3, 0.0, 1.0])) == pytest.approx(0.3)
    assert Rt.tilt(Rt.quat_from_rpy([0.0, -0.2, -2.0])) == pytest.approx(0.2)


def test_bad_quaternions_name_the_argument():
    for bad in ([0, 0, 0, 0], [np.nan, 0, 0, 1], [[0, 0, 0, 1], [np.inf, 0, 0, 1]]):
        with pytest.raises(ValueError, match="quat: row"):
            Rt.rpy_from_quat(bad)
        with pytest.raises(ValueError, match="quat: row"):
            Rt.tilt(bad)
    with pytest.raises(ValueError, match="quat: expected shape"):
        Rt.matrix_from_quat([1.0, 2.0, 3.0])


def test_rpy_at_gimbal_lock_gives_the_matrix_back_without_a_warning():
    """At pitch +-90 deg (the published BlueROV2's thruster joints, rpy -1.571 1.571 ...,
    within 1e-3 of it; here exactly) the angles reproduce R to round-off, and SciPy's gimbal
    lock warning is not passed on (export-urdf printed it)."""
    import warnings

    for rpy in ([-np.pi / 2, np.pi / 2, -np.pi / 4], [0.3, -np.pi / 2, 1.1]):
        R = Rt.matrix_from_rpy(rpy)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            back = Rt.rpy_from_matrix(R)
        np.testing.assert_allclose(Rt.matrix_from_rpy(back), R, atol=1e-14)


def test_cross3_is_numpys_cross_bit_for_bit():
    """uvms.rotations.cross3 (the wrist torque, the DVL's lever arm) gives np.cross's numbers to
    the last bit, over random vectors of every magnitude and signed zeros."""
    from uvms.rotations import cross3

    rng = np.random.default_rng(5)
    for _ in range(20000):
        a = rng.standard_normal(3) * 10.0 ** rng.integers(-150, 150, 3)
        b = rng.standard_normal(3) * 10.0 ** rng.integers(-150, 150, 3)
        assert cross3(a, b).tobytes() == np.cross(a, b).tobytes()
    z = np.array([0.0, -0.0, 1.0])
    assert cross3(z, -z).tobytes() == np.cross(z, -z).tobytes()
    assert cross3([1.0, 2.0, 3.0], (4.0, 5.0, 6.0)).tolist() == np.cross([1.0, 2.0, 3.0], [4.0, 5.0, 6.0]).tolist()
