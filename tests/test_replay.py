"""uvms replay: prescribed-arm dynamics (momentum invariants, compiled kernel against the
reference), the recorded joint angles reproduced, outputs in the mocap's conventions, one-line
errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

import uvms
import uvms.dynamics
from conftest import reference_prescribed
from uvms.cli import main
from uvms.experiments import replay as RP
from uvms.recordings import hinsdale as H

HERE = Path(__file__).parent / "data" / "hinsdale"
EXCERPT = HERE / "traj012-3"


@pytest.fixture(scope="module")
def rov_ref():
    return "bluerov2-alpha5"


@pytest.fixture(scope="module")
def rov(rov_ref):
    """The shipped bluerov2-alpha5."""
    return uvms.load_model(rov_ref)


def _arm_motion(model, n, dt, seed=0):
    """A smooth joint motion sampled every dt/2: (2n+1, nj) arrays."""
    rng = np.random.default_rng(seed)
    t = 0.5 * dt * np.arange(2 * n + 1)[:, None]
    a, w, ph = rng.uniform(0.3, 0.8, model.nj), rng.uniform(1.0, 3.0, model.nj), rng.uniform(0, 6, model.nj)
    mid = 0.5 * (model.lower + model.upper)
    return mid + a * np.sin(w * t + ph), a * w * np.cos(w * t + ph), -a * w**2 * np.sin(w * t + ph)


def _momenta(model, data, q, v):
    """World-frame linear impulse and angular impulse about the world origin (body + fluid)."""
    M = uvms.mass_matrix(model, data, q)
    h = M @ v
    R = Rotation.from_quat(q[3:7]).as_matrix()
    lin = R @ h[:3]
    return lin, R @ h[3:6] + np.cross(q[:3], lin)


@pytest.mark.parametrize("added_mass", [False, True])
def test_free_floating_impulse_conserved(rov, added_mass):
    """No gravity, buoyancy, damping or lift: whatever the arm does, the total impulse of body and
    fluid (Kirchhoff) is constant. RK4 at 5 ms over 2 s of a fast arm motion: 1e-7 relative."""
    m = rov.with_hydrodynamics(added_mass=added_mass, damping=False, lift=False, restoring=False, joint_friction=False)
    d = m.create_data()
    dt, n = 0.005, 400
    qj, qdj, qddj = _arm_motion(m, n, dt)
    q0 = np.concatenate([[0.1, -0.2, 0.3], Rotation.from_euler("xyz", [0.1, -0.2, 0.5]).as_quat(), qj[0]])
    v0 = np.concatenate([[0.05, -0.02, 0.01, 0.1, -0.05, 0.02], qdj[0]])
    q, v = uvms.simulate_prescribed(m, d, q0, v0, dt, qj, qdj, qddj)
    l0, a0 = _momenta(m, d, q[0], v[0])
    scale = np.linalg.norm(uvms.mass_matrix(m, d, q[0]) @ np.abs(v[0]))
    assert np.ptp(v[:, 3:6], axis=0).max() > 0.05  # the arm really shakes the vehicle
    for k in range(0, n + 1, 50):
        lk, ak = _momenta(m, d, q[k], v[k])
        np.testing.assert_allclose(lk, l0, atol=1e-7 * scale)
        np.testing.assert_allclose(ak, a0, atol=1e-7 * scale)
    np.testing.assert_array_equal(q[:, 7:], qj[::2])


def test_compiled_kernel_matches_reference(rov):
    d = rov.create_data()
    dt, n = 0.01, 300
    qj, qdj, qddj = _arm_motion(rov, n, dt, seed=3)
    q0 = np.concatenate([[0.0, 0.0, 0.5], Rotation.from_euler("xyz", [0.05, 0.1, 1.0]).as_quat(), qj[0]])
    v0 = np.concatenate([[0.02, 0.0, -0.01, 0.0, 0.03, 0.0], qdj[0]])
    qr, vr = reference_prescribed(rov, d, q0, v0, dt, qj, qdj, qddj)
    qc, vc = uvms.dynamics.simulate_prescribed(rov, d, q0, v0, dt, qj, qdj, qddj)
    np.testing.assert_allclose(qc[:, :3], qr[:, :3], atol=1e-8)
    ang = (Rotation.from_quat(qc[:, 3:7]) * Rotation.from_quat(qr[:, 3:7]).inv()).magnitude()
    assert ang.max() < 1e-8
    np.testing.assert_allclose(vc, vr, atol=1e-7)


def test_replay_reproduces_joints_and_starts_at_mocap(rov):
    run = H.read_run(EXCERPT)
    cfg = RP.ReplayConfig(p_BM=(0.1, -0.05, -0.2), rpy_BM=(0.02, -0.03, 0.1))
    res = RP.replay_run(run, rov, cfg)
    # the prescribed joint angles at the recorder's time stamps against the recording
    rec = run.joint_matrix(rov.joint_names)
    inside = (run.t_joint >= res.t_sim[0]) & (run.t_joint <= res.t_sim[-1])
    sim = np.column_stack([np.interp(run.t_joint[inside], res.t_sim, res.q_sim[:, 7 + k]) for k in range(rov.nj)])
    rms = np.degrees(np.sqrt(np.mean((sim - rec[inside]) ** 2, axis=0)))
    assert rms.max() <= RP.JOINT_FIT_LIMIT_DEG and np.ptp(rec, axis=0).max() > 0.3  # and the arm moved
    assert res.joint_fit_rms_deg.max() <= RP.JOINT_FIT_TARGET_DEG + 1e-9  # at the recorder's stamps
    np.testing.assert_allclose(res.joint_fit_rms_deg, rms, atol=0.15)  # + linear interpolation between 20 ms steps
    # the tracked body starts where the mocap saw it (straight-line fit over 0.5 s of noisy mocap)
    assert np.linalg.norm(res.p_WM[0] - run.p_WM[0]) < 0.005
    assert np.degrees((Rotation.from_quat(res.quat_WM[0]) * Rotation.from_quat(run.quat_WM[0]).inv()).magnitude()) < 0.3
    # the vehicle moved, and the metrics compare like with like
    m = res.metrics
    assert m["status"] == "ok" and m["rmse_roll_deg"] < m["still_rmse_roll_deg"] + 5.0
    assert np.ptp(res.q_sim[:, 2]) > 1e-3


def test_replay_cli_outputs(tmp_path, rov_ref, capsys):
    out = tmp_path / "out"
    rc = main(
        [
            "replay",
            str(EXCERPT),
            str(tmp_path / "missing"),
            "--model",
            rov_ref,
            "--out",
            str(out),
            "--workers",
            "1",
            "--no-progress",
        ]
    )
    err = capsys.readouterr().err
    assert rc == 1 and "missing_mocap.csv: no such file" in err  # the failed run says so, the other goes on
    df = pd.read_csv(out / "traj012-3.csv")
    raw = pd.read_csv(f"{EXCERPT}_mocap.csv")
    assert list(df.columns) == list(H.MOCAP_COLUMNS)
    np.testing.assert_array_equal(df.time_secs.to_numpy(), raw.time_secs.to_numpy())
    # the mocap's conventions: z up, as the recording (starts within 5 mm of it), unit quaternions
    assert abs(df.z_pose[0] - raw.z_pose[0]) < 0.005
    np.testing.assert_allclose(
        np.linalg.norm(df[["x_ori", "y_ori", "z_ori", "w_ori"]].to_numpy(), axis=1), 1.0, atol=1e-9
    )
    s = pd.read_csv(out / "summary.csv")
    assert list(s.status) == ["ok", "error"]
    for f in ("report.md", "report.html", "figures/traj012-3.png", "figures/summary.png", "run.json"):
        assert (out / f).is_file()
    _check_run_folder_and_view(out, rov_ref)


def _check_run_folder_and_view(out, rov_ref):
    """DIR/runs/RUN holds the simulated UVMS (the replay's own q, exactly) and the recorded vehicle
    pose; report.html embeds the view, whose ghost puts the tracked body where the mocap saw it."""
    import json
    import re

    rov = uvms.load_model(rov_ref)
    run = H.read_run(EXCERPT)
    res = RP.replay_run(run, rov, RP.RIG)
    d = out / "runs" / "traj012-3"
    ts = pd.read_csv(d / "timeseries.csv")
    assert list(ts.columns) == ["t", "x", "y", "z", "qx", "qy", "qz", "qw"] + [f"q_{j}" for j in rov.joint_names]
    np.testing.assert_allclose(ts.t.to_numpy(), res.t_sim, rtol=1e-9, atol=0)
    np.testing.assert_allclose(ts.iloc[:, 1:].to_numpy(), res.q_sim, rtol=1e-9, atol=1e-12)  # written to 10 digits
    assert json.loads((d / "config.json").read_text())["model"] == rov_ref
    g = pd.read_csv(d / "ghost.csv")
    np.testing.assert_allclose(g.t.to_numpy(), run.t, rtol=1e-9, atol=0)
    html = (out / "report.html").read_text()
    m = re.search(r'<script type="application/json" id="replay-view-data">(.*?)</script>', html, re.S)
    assert m is not None and html.count("UVMS.view(document") == 1 and "<script src" not in html  # one view, inlined
    data = json.loads(m.group(1).replace("<\\/", "</"))
    assert data["ghost"] is not None and data["ghost"]["bodies"] == [0]  # the vehicle, recorded
    t = _f32(data["t"])
    assert np.all(np.diff(t) >= 1 / 30 - 1e-6)  # at most 30 frames per second
    P = _f32(data["ghost"]["poses"]).reshape(len(t), 7).astype(float)
    ok = np.isfinite(P).all(axis=1) & (t <= run.t[-1])
    assert ok.sum() > 0.9 * len(t)
    p_WM = P[ok, :3] + Rotation.from_quat(P[ok, 3:]).apply(RP.RIG.T_BM[:3, 3])  # the tracked body ...
    rec = np.column_stack([np.interp(t[ok], run.t, run.p_WM[:, i]) for i in range(3)])
    np.testing.assert_allclose(p_WM, rec, atol=2e-5)  # ... where the mocap saw it (float32 on ~1 m)
    # the simulated vehicle drawn solid, the recorded one as the ghost: they start together, then part
    S = _f32(data["poses"]).reshape(len(t), -1, 7)[:, 0, :3]
    gap = np.linalg.norm(S[ok] - P[ok, :3], axis=1)
    assert gap[0] < 0.005 and gap.max() > gap[0]


def _f32(b64: str) -> np.ndarray:
    import base64

    return np.frombuffer(base64.b64decode(b64), dtype="<f4")


@pytest.mark.parametrize(
    "args, expect",
    [
        (["--out", "FILE"], "is a file, expected a folder"),
        (["--replay-config", "NOFILE"], "--replay-config NOFILE"),
        (["--model", "no-such-model"], "--model"),
        (["--dt", "nan"], "--dt"),
        (["--workers", "0"], "--workers"),
        (["--animate-run", "traj999-9"], "--animate-run traj999-9: not one of the runs given"),
    ],
)
def test_replay_cli_bad_arguments_one_line(tmp_path, capsys, args, expect):
    (tmp_path / "FILE").write_text("x")
    args = [a.replace("FILE", str(tmp_path / "FILE")).replace("NOFILE", str(tmp_path / "nofile.yaml")) for a in args]
    with pytest.raises(SystemExit) if "--dt" in args or "--workers" in args else _nothing():
        rc = main(
            ["replay", str(EXCERPT), "--no-progress"]
            + ([] if "--out" in args else ["--out", str(tmp_path / "o")])
            + args
        )
        assert rc == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and expect.replace("NOFILE", "") in err


class _nothing:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def test_replay_of_nothing_is_one_line_and_writes_nothing(tmp_path):
    """Only wrong paths: an argument error (exit 2, one line), no report folder."""
    import subprocess
    import sys

    out = tmp_path / "r"
    p = subprocess.run(
        [sys.executable, "-m", "uvms", "replay", str(tmp_path / "no_such_run"), "--out", str(out)],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1 and "no_such_run_mocap.csv" in p.stderr
    assert not out.exists()
