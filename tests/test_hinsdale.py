"""The Hinsdale pool-recording reader: conventions converted once, faults cleaned and counted,
bad files named in one line."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

from uvms.errors import ConfigError
from uvms.recordings import hinsdale as H

EXCERPT = Path(__file__).parent / "data" / "hinsdale" / "traj012-3"


def _copy(tmp_path: Path, name: str = "traj012-3") -> Path:
    for f in EXCERPT.parent.glob("traj012-3_*.csv"):
        shutil.copy(f, tmp_path / f.name.replace("traj012-3", name))
    shutil.copy(EXCERPT.parent / "metadata_012-3.yml", tmp_path / f"metadata_{name[4:]}.yml")
    return tmp_path / name


def test_reads_excerpt_in_uvms_conventions():
    run = H.read_run(EXCERPT)
    raw = pd.read_csv(f"{EXCERPT}_mocap.csv")
    assert run.start_time == pytest.approx(0.55)
    assert len(run.t) == len(raw) and run.valid.all() and run.touched <= 5
    # world z-down: the recorded z_pose (up) becomes -z; FRD: pitch and yaw change sign, roll does not
    np.testing.assert_allclose(run.p_WM[:, 2], -raw.z_pose.to_numpy())
    np.testing.assert_allclose(run.p_WM[:, 1], -raw.y_pose.to_numpy())
    rpy = H.euler_zyx_deg(run.quat_WM)
    np.testing.assert_allclose(rpy[:, 0], np.degrees(raw.roll.to_numpy()), atol=1e-6)
    np.testing.assert_allclose(rpy[:, 1], -np.degrees(raw.pitch.to_numpy()), atol=1e-6)
    # the conversion is a proper rotation and its own inverse
    p, q = H.to_mocap(run.p_WM, run.quat_WM)
    np.testing.assert_allclose(p, raw[["x_pose", "y_pose", "z_pose"]].to_numpy())
    R0 = Rotation.from_quat(raw[["x_ori", "y_ori", "z_ori", "w_ori"]].to_numpy()).as_matrix()
    np.testing.assert_allclose(Rotation.from_quat(q).as_matrix(), R0, atol=1e-12)
    # IMU: at rest the accelerometer reads -g on the FRD z axis (z down)
    assert np.median(run.acc_I[:, 2]) == pytest.approx(-9.8, abs=0.3)
    assert set(run.joints) == {j for j, _ in H.JOINT_COLUMNS}


def test_faults_cleaned_and_counted(tmp_path):
    prefix = _copy(tmp_path)
    m = pd.read_csv(f"{prefix}_mocap.csv")
    n = len(m)
    q = m[["x_ori", "y_ori", "z_ori", "w_ori"]].to_numpy()
    truth = q.copy()
    # a zero quaternion, a 0.2 s wrong lock (170 deg about z, 15 cm away), sign flips, a repeated stamp
    m.loc[40, ["x_ori", "y_ori", "z_ori", "w_ori"]] = 0.0
    lock = (m.time_secs > 2.0) & (m.time_secs < 2.2)
    wrong = (Rotation.from_euler("z", 170, degrees=True) * Rotation.from_quat(q[lock.to_numpy()])).as_quat()
    m.loc[lock, ["x_ori", "y_ori", "z_ori", "w_ori"]] = wrong
    m.loc[lock, "x_pose"] += 0.15
    m.loc[300:320, ["x_ori", "y_ori", "z_ori", "w_ori"]] *= -1.0
    m = pd.concat([m, m.iloc[[100]]]).sort_index(kind="stable")
    m.to_csv(f"{prefix}_mocap.csv", index=False)
    run = H.read_run(prefix)
    c = run.cleaning
    assert c["mocap_zero_or_nan_pose"] == 1
    assert c["mocap_bad_or_repeated_time"] == 1
    assert c["mocap_tracking_jumps"] == int(lock.sum())
    assert len(run.t) == n - 1
    bad = ~run.valid
    np.testing.assert_array_equal(run.t[bad], m.time_secs[lock].to_numpy())
    # the filled attitude is within a degree of the truth (the vehicle turns slowly)
    keep = np.flatnonzero(m.drop_duplicates("time_secs").index != 40)
    tq = Rotation.from_quat(H.from_mocap(np.zeros((n, 3)), truth)[1][keep])
    err = np.degrees((Rotation.from_quat(run.quat_WM) * tq.inv()).magnitude())
    assert err.max() < 1.0
    # quaternion signs are continuous (no sample on the opposite hemisphere of its predecessor)
    assert np.all(np.sum(run.quat_WM[1:] * run.quat_WM[:-1], axis=1) > 0)


def test_persistent_small_step_is_kept_and_late_sensor_counted(tmp_path):
    prefix = _copy(tmp_path)
    m = pd.read_csv(f"{prefix}_mocap.csv")
    later = m.time_secs > 3.0  # a 6-degree re-solve of the marker set that lasts 3 s: biased, not wrong
    q = m.loc[later, ["x_ori", "y_ori", "z_ori", "w_ori"]].to_numpy()
    m.loc[later, ["x_ori", "y_ori", "z_ori", "w_ori"]] = (
        Rotation.from_euler("x", 6, degrees=True) * Rotation.from_quat(q)
    ).as_quat()
    m.to_csv(f"{prefix}_mocap.csv", index=False)
    j = pd.read_csv(f"{prefix}_joint_states.csv")
    j[j.time_secs > 0.5].to_csv(f"{prefix}_joint_states.csv", index=False)  # joints start late
    run = H.read_run(prefix)
    assert run.valid.all()
    assert run.cleaning["mocap_before_joint_start"] == int((m.time_secs < j.time_secs[j.time_secs > 0.5].iloc[0]).sum())


@pytest.mark.parametrize(
    "damage, expect",
    [
        (lambda p: Path(f"{p}_imu.csv").unlink(), "_imu.csv: no such file"),
        (
            lambda p: pd.read_csv(f"{p}_mocap.csv").drop(columns="w_ori").to_csv(f"{p}_mocap.csv", index=False),
            "_mocap.csv: missing column(s) w_ori",
        ),
        (
            lambda p: pd.read_csv(f"{p}_joint_states.csv").head(10).to_csv(f"{p}_joint_states.csv", index=False),
            "_joint_states.csv: too little data",
        ),
        (lambda p: Path(f"{p}_mocap.csv").write_bytes(b"\x00\xff\xfe garbage"), "_mocap.csv:"),
        (lambda p: Path(f"{p.parent}/metadata_012-3.yml").write_text("start_time: [1, 2]\n"), "metadata_012-3.yml:"),
    ],
)
def test_bad_files_named_in_one_line(tmp_path, damage, expect):
    prefix = _copy(tmp_path)
    damage(prefix)
    with pytest.raises(ConfigError) as exc:
        H.read_run(prefix)
    msg = str(exc.value)
    assert expect in msg and "\n" not in msg and str(tmp_path) in msg


def test_find_runs_and_names(tmp_path):
    _copy(tmp_path, "traj_alt_001-0")
    assert [p.name for p in H.find_runs(tmp_path)] == ["traj_alt_001-0"]
    assert H.read_run(tmp_path / "traj_alt_001-0").start_time == pytest.approx(0.55)  # metadata__alt_001-0.yml
    with pytest.raises(ConfigError, match="no such folder"):
        H.find_runs(tmp_path / "nope")


def test_shipped_urdf_is_the_rigs_kinematics_in_frd():
    """Pinocchio, built independently from the source's URDF and from ours: with the raw joint
    readings in ours and the source's offsets applied in theirs, every arm frame agrees once the
    vehicle frame is turned FLU -> FRD (pi about x); masses are the actual ones."""
    from importlib import resources

    import pinocchio as pin

    ours = pin.buildModelFromUrdf(
        str(resources.files("uvms.model") / "data" / "bluerov2_alpha5.urdf"), pin.JointModelFreeFlyer()
    )
    src = pin.buildModelFromUrdf(str(EXCERPT.parent / "blue_rov_hardware_fixedjaw.urdf"), pin.JointModelFreeFlyer())
    offsets = {"r5m_joint5": 3.07, "r5m_joint2": 2.879}
    names = [ours.names[i] for i in range(2, ours.njoints)]
    assert (
        names
        == [src.names[i] for i in range(2, src.njoints)]
        == ["r5m_joint5", "r5m_joint4", "r5m_joint3", "r5m_joint2"]
    )
    do, ds = ours.createData(), src.createData()
    C = H.C_FLU_FRD
    rng = np.random.default_rng(7)
    for _ in range(5):
        raw = rng.uniform(0.0, 3.0, 4)
        qo, qs = pin.neutral(ours), pin.neutral(src)
        qo[7:] = raw
        qs[7:] = [r - offsets.get(n, 0.0) for r, n in zip(raw, names)]
        pin.framesForwardKinematics(ours, do, qo)
        pin.framesForwardKinematics(src, ds, qs)
        for f in ("r5m_base_link", "r5m_upper_arm_link", "r5m_wrist_link", "r5m_jaw", "r5m_jaw1"):
            To, Ts = do.oMf[ours.getFrameId(f)], ds.oMf[src.getFrameId(f)]
            np.testing.assert_allclose(To.translation, C @ Ts.translation, atol=1e-12)
            np.testing.assert_allclose(To.rotation, C @ Ts.rotation, atol=1e-12)
    arm = sum(ours.inertias[i].mass for i in range(2, ours.njoints))
    assert arm + 0.341 == pytest.approx(0.341 + 0.194 + 0.429 + 0.115 + 0.333 + 0.05)  # base merged into the vehicle
