"""Smoke tests of ``uvms bench`` and ``uvms demo``. No timing assertions: benchmarks print."""

from __future__ import annotations

import argparse
import math

import numpy as np
import pytest

import uvms
from uvms import bench, demo
from uvms.cli import bench as bench_cli
from uvms.cli import demo as demo_cli


def _sub():
    p = argparse.ArgumentParser(prog="uvms")
    return p, p.add_subparsers(dest="command", required=True)


def test_mujoco_model_matches_the_uvms_tree():
    mujoco = pytest.importorskip("mujoco")
    model = uvms.load_model("nessie-hdt")
    mjm = bench.mujoco_model(model)
    assert mjm.nq == 13 and mjm.nv == 12  # 7 free + 6 hinge; 6 + 6
    assert mjm.body_mass.sum() == pytest.approx(model.mass.sum(), abs=1e-9)
    check = bench.check_mujoco_model(model, mjm)
    assert check["ok"] and check["per_body_masses_match"]
    assert check["fluid_ellipsoid_geoms"] == model.nb
    assert mjm.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert mjm.opt.timestep == pytest.approx(1e-3)
    assert mjm.opt.density == pytest.approx(1025.0)
    # geoms must not carry contacts
    assert np.all(mjm.geom_contype == 0) and np.all(mjm.geom_conaffinity == 0)


def test_mujoco_model_steps_from_the_bench_state():
    mujoco = pytest.importorskip("mujoco")
    model = uvms.load_model("nessie-hdt")
    mjm = bench.mujoco_model(model)
    d = mujoco.MjData(mjm)
    q, v, tau = bench.bench_state(model)
    bench._mj_set_state(mujoco, mjm, d, q, v, tau)
    np.testing.assert_allclose(d.qpos[7:], model.rest_posture())
    mujoco.mj_step(mjm, d, nstep=50)
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))


def test_two_thread_probe_splits_the_same_steps_between_two_threads():
    """The reference of the batch targets: the same environments advanced in two threads end in
    the very states of one thread (each thread has its own workspaces), and they moved."""
    model = uvms.load_model("nessie-hdt")
    probe = bench.two_thread_probe(model, 4, periods=1)
    one, two, (q1, v1), (q2, v2) = probe()
    assert one > 0 and two > 0
    np.testing.assert_array_equal(q1, q2)
    np.testing.assert_array_equal(v1, v2)
    q0, v0, _ = bench.bench_state(model)
    assert np.all(np.abs(v1 - v0).max(axis=1) > 0)  # every environment was stepped
    _, _, (q3, _), _ = probe()  # a second call starts again from the same states
    np.testing.assert_array_equal(q3, q1)
    with pytest.raises(ValueError, match="^n: "):
        bench.two_thread_probe(model, 3)


def test_bench_parser_defaults():
    p, sub = _sub()
    bench_cli.add_parser(sub)
    a = p.parse_args(["bench"])
    assert (a.model, a.repeats, a.json) == ("nessie-hdt", 5, False)
    a = p.parse_args(["bench", "--repeats", "2", "--json", "--model", "x.yaml"])
    assert (a.model, a.repeats, a.json) == ("x.yaml", 2, True)


def test_scenario_hook_returns_a_realtime_factor():
    r = bench.scenario_realtime_factor(repeats=1, duration=0.5)
    assert set(r) >= {"label", "duration_s", "wall_s", "rtf"}
    assert r["duration_s"] == 0.5 and math.isfinite(r["rtf"]) and r["rtf"] > 0


def test_demo_parser_defaults():
    p, sub = _sub()
    demo_cli.add_parser(sub)
    a = p.parse_args(["demo"])
    assert (a.out, a.duration) == ("out/settle", 30.0)


def test_settle_writes_csv_and_png(tmp_path):
    import pandas as pd

    out = tmp_path / "demo"
    s = demo.settle(out, 2.0, progress=False, verbose=False)
    csv, png = out / demo.CSV_NAME, out / demo.PNG_NAME
    assert s["csv"] == str(csv) and s["png"] == str(png)
    df = pd.read_csv(csv)
    assert len(df) == 21  # 10 Hz log, t = 0 .. 2 s
    assert df["t"].iloc[-1] == pytest.approx(2.0)
    np.testing.assert_allclose(
        df.loc[0, [f"q_{n}" for n in s["result"].joint_names]], uvms.load_model(demo.MODEL).rest_posture()
    )
    assert np.all(np.isfinite(df.to_numpy(dtype=float)))
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for k in ("depth_change_m", "roll_deg", "pitch_deg", "wall_s", "realtime_factor"):
        assert math.isfinite(s[k])
