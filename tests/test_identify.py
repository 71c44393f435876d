"""uvms identify: a synthetic round trip (simulate with known parameters, identify them back
within 2%), parameter paths, folds over trajectories, one-line errors for bad specs and paths."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from uvms.cli import main
from uvms.cli.identify import model_document
from uvms.errors import ConfigError
from uvms.experiments import identify as I
from uvms.experiments import replay as RP
from uvms.recordings import hinsdale as H

EXCERPT = Path(__file__).parent / "data" / "hinsdale" / "traj012-3"

SPEC = {
    "parameters": {
        "cob_z": {"path": "links.vehicle_frame.center_of_buoyancy.2", "bounds": [-0.06, 0.0]},
        "arm_volume": {"scale": "links.r5m_*.volume", "bounds": [0.5, 2.0]},
        "mocap_z": {"path": "replay.p_BM.2", "bounds": [-0.3, 0.3]},
    },
    "folds": 0,
    "max_iterations": 40,
}


@pytest.fixture(scope="module")
def doc():
    return model_document("bluerov2-alpha5")[0]


def _synthetic_run(tmp: Path, model_doc, replay_doc) -> Path:
    """The excerpt's joints and IMU with a mocap file written from a replay under known
    parameters, the vehicle starting at rest at the excerpt's first pose."""
    for f in EXCERPT.parent.glob("traj012-3_*.csv"):
        shutil.copy(f, tmp / f.name)
    shutil.copy(EXCERPT.parent / "metadata_012-3.yml", tmp)
    m = pd.read_csv(tmp / "traj012-3_mocap.csv")
    cols = list(H.MOCAP_COLUMNS[1:])
    m[cols] = m[cols].iloc[0].to_numpy()  # at rest: the replay starts with zero velocity
    m.to_csv(tmp / "traj012-3_mocap.csv", index=False)
    res = RP.replay_run(H.read_run(tmp / "traj012-3"), RP.model_from(model_doc), RP.ReplayConfig.from_dict(replay_doc))
    RP.mocap_csv_frame(res).to_csv(tmp / "traj012-3_mocap.csv", index=False)
    return tmp / "traj012-3"


def test_synthetic_round_trip_within_2_percent(tmp_path, doc):
    spec = I.parse_spec(SPEC)
    replay0 = {**RP.ReplayConfig(velocity_window=0.05).as_dict()}
    truth = np.array([-0.028, 1.4, 0.12])
    md, rd = I.apply_parameters(spec, truth, doc, replay0)
    prefix = _synthetic_run(tmp_path, md, rd)
    x0 = I.initial_values(spec, doc, replay0)
    assert np.all(np.abs(x0 - truth) > 0.25 * np.abs(truth))  # the start is far from the truth
    with I.Pool(1) as pool:
        f = I.fit(spec, doc, replay0, [prefix], pool)
    np.testing.assert_allclose(f.theta, truth, rtol=0.02)
    assert f.metrics[0]["rmse_roll_deg"] < 0.05 and np.all(np.isfinite(f.sigma))


def test_parameter_paths(doc):
    spec = I.parse_spec(
        {
            "parameters": {
                "arm": {"scale": "links.r5m_*.volume", "bounds": [0.5, 2]},
                "heave": {"scale": "links.vehicle_frame.[lq]*_damping.2", "bounds": [0.1, 10]},
                "foam": {"path": "links.vehicle_frame.ballast.foam_port.xyz.2", "bounds": [-0.1, 0.1]},
                "clock": {"path": "replay.clock_offset", "bounds": [-1, 1]},
            }
        }
    )
    rd0 = RP.ReplayConfig().as_dict()
    x0 = I.initial_values(spec, doc, rd0)
    np.testing.assert_allclose(x0, [1.0, 1.0, -0.027, 0.0])
    md, rd = I.apply_parameters(spec, [2.0, 0.5, 0.01, 0.2], doc, rd0)
    L0, L = doc["links"], md["links"]
    assert L["r5m_wrist_link"]["volume"]["value"] == pytest.approx(2 * L0["r5m_wrist_link"]["volume"]["value"])
    assert L["vehicle_frame"]["volume"]["value"] == L0["vehicle_frame"]["volume"]["value"]  # not an r5m_ link
    V0, V = L0["vehicle_frame"], L["vehicle_frame"]
    assert V["linear_damping"]["value"][2] == pytest.approx(0.5 * V0["linear_damping"]["value"][2])
    assert V["quadratic_damping"]["value"][2] == pytest.approx(0.5 * V0["quadratic_damping"]["value"][2])
    assert V["quadratic_damping"]["value"][1] == V0["quadratic_damping"]["value"][1]
    foam = [b for b in V["ballast"]["value"] if b["name"] == "foam_port"][0]
    assert foam["xyz"][2] == 0.01 and rd["clock_offset"] == 0.2
    assert V0["linear_damping"]["value"][2] != V["linear_damping"]["value"][2]  # the original is untouched


def test_folds_keep_trajectories_together():
    names = [
        "traj003-0",
        "traj003-0-test",
        "traj003-1",
        "traj005-0",
        "traj005-1",
        "traj_alt_001-0",
        "traj_alt_001-1",
        "baseline1",
        "traj006-2",
    ]
    assert I.run_groups(names)[:3] == ["traj003"] * 3 and I.run_groups(names)[5] == "traj_alt_001"
    folds = I.make_folds(names, 3)
    assert len({folds[0], folds[1], folds[2]}) == 1 and folds[3] == folds[4] and folds[5] == folds[6]
    assert sorted(set(folds)) == [0, 1, 2]
    with pytest.raises(ConfigError, match="folds: 9 folds need at least 9 trajectories"):
        I.make_folds(names, 9)


@pytest.mark.parametrize(
    "spec, expect",
    [
        (
            {"parameters": {"a": {"path": "links.vehicle_frame.volume", "bounds": [0.01, 0.02]}}, "extra": 1},
            "unknown key 'extra'",
        ),
        ({"parameters": {"a": {"path": "links.vehicle_frame.volume"}}}, "missing key 'parameters.a.bounds'"),
        ({"parameters": {"a": {"path": "links.nope.volume", "bounds": [0, 1]}}}, "no key matching 'nope'"),
        (
            {"parameters": {"a": {"path": "links.vehicle_frame.added_mass", "bounds": [0, 1]}}},
            "does not address a single number",
        ),
        ({"parameters": {"a": {"path": "links.vehicle_frame.volume", "bounds": [0.02, 0.03]}}}, "outside the bounds"),
        ({"parameters": {"a": {"path": "x", "scale": "y", "bounds": [0, 1]}}}, "exactly one of 'path'"),
        ({"parameters": {"a": {"path": "replay.nope", "bounds": [0, 1]}}}, "no key matching 'nope'"),
        ({"parameters": {}}, "'parameters'"),
    ],
)
def test_bad_specs_one_line(tmp_path, capsys, spec, expect):
    p = tmp_path / "spec.yaml"
    p.write_text(yaml.safe_dump(spec))
    rc = main(
        ["identify", str(EXCERPT), "--params", str(p), "--out", str(tmp_path / "o"), "--no-progress", "--workers", "1"]
    )
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and expect in err, err
    assert not (tmp_path / "o").exists()


def test_bad_paths_one_line(tmp_path, capsys):
    p = tmp_path / "spec.yaml"
    p.write_text(yaml.safe_dump(SPEC))
    for args, expect in (
        (["--params", str(tmp_path / "none.yaml")], "--params"),
        (["--params", str(p), "--model", str(tmp_path)], "--model"),
        (["--params", str(p)], "missing_mocap.csv: no such file"),
    ):
        rc = main(
            [
                "identify",
                str(tmp_path / "missing"),
                *args,
                "--out",
                str(tmp_path / "o"),
                "--no-progress",
                "--workers",
                "1",
            ]
        )
        err = capsys.readouterr().err.strip()
        assert rc == 2 and len(err.splitlines()) == 1 and expect in err, err


def test_dask_scheduler_gives_the_same_residuals(doc):
    """--scheduler: the same residuals from a Dask cluster (in-process, threads) as in this process."""
    distributed = pytest.importorskip("distributed")
    spec = I.parse_spec(SPEC)
    rd = RP.ReplayConfig().as_dict()
    x0 = I.initial_values(spec, doc, rd)
    with I.Pool(1) as pool:
        ref = I._Evaluator(spec, doc, rd, [EXCERPT], pool).evaluate([x0, x0 * 1.1])
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cl:
        with I.Pool(scheduler=cl.scheduler_address) as pool:
            got = I._Evaluator(spec, doc, rd, [EXCERPT], pool).evaluate([x0, x0 * 1.1])
    for a, b in zip(ref, got):
        np.testing.assert_array_equal(a[0]["residual"], b[0]["residual"])
    assert not np.array_equal(ref[0][0]["residual"], ref[1][0]["residual"])


def test_unreachable_scheduler_is_one_line():
    with pytest.raises(ConfigError, match="--scheduler tcp://127.0.0.1:9: cannot connect"):
        I.Pool(scheduler="tcp://127.0.0.1:9")


def test_a_run_the_fit_cannot_replay_exits_1_and_keeps_the_results(tmp_path, capsys, monkeypatch):
    """Exit status 1 (docs/conventions.md) when the final fit's replay of a run fails, with the run
    named in one line and the results still written; the published values' replay succeeded."""
    real_fit = I.fit

    def fit_whose_replay_fails(*a, **k):
        f = real_fit(*a, **k)
        f.metrics[0] = {"run": f.metrics[0]["run"], "status": "error", "error": "simulation diverged at t = 1.2 s"}
        return f

    monkeypatch.setattr(I, "fit", fit_whose_replay_fails)
    p = tmp_path / "spec.yaml"
    p.write_text(
        yaml.safe_dump({"parameters": {"cob_z": SPEC["parameters"]["cob_z"]}, "folds": 0, "max_iterations": 2})
    )
    rc = main(
        ["identify", str(EXCERPT), "--params", str(p), "--out", str(tmp_path / "o"), "--no-progress", "--workers", "1"]
    )
    out = capsys.readouterr().out
    assert rc == 1, out
    assert "FAILED: 1 of 1 runs could not be replayed with the fitted parameters: traj012-3" in out
    summary = pd.read_csv(tmp_path / "o" / "summary.csv")
    assert len(summary) == 1 and (tmp_path / "o" / "report.html").exists()
