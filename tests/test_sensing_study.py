"""The sensing study's grid and its outputs (uvms.experiments.sensing_study): both strategies,
both cases, both models, noise x0-x5 at the sensors' latencies and latency 0-0.2 s at x1, every
configuration a valid scenario; the tables from a table of runs."""

from uvms.experiments.sensing_study import COLUMNS, sensing_configs, study_markdown, study_table
from uvms.scenario import parse_config


def test_grid_is_the_issues_study():
    specs = sensing_configs()
    assert len(specs) == 2 * 2 * 2 * (4 + 4)
    for s in specs:
        cfg = parse_config(s["config"])
        assert cfg.sensors == "nominal" and cfg.thrusters == (cfg.model == "bluerov2-alpha5")
    noise = {
        (s["config"]["model"], s["case"], s["config"]["strategy"], s["config"]["sensor_noise_scale"])
        for s in specs
        if s["experiment"] == "sensing_noise"
    }
    assert len(noise) == 32 and {k[3] for k in noise} == {0.0, 1.0, 2.0, 5.0}
    lat = {s["config"]["sensor_latency_s"] for s in specs if s["experiment"] == "sensing_latency"}
    assert lat == {0.0, 0.05, 0.1, 0.2}
    assert all("sensor_noise_scale" not in s["config"] for s in specs if s["experiment"] == "sensing_latency")


def test_tables_from_runs():
    rows = []
    for k, s in enumerate(sensing_configs(models=("nessie-hdt",), cases=("stiff",))):
        rows.append(
            {
                "model": "nessie-hdt",
                "sensor_noise_scale": 1.0,
                "sensor_latency_s": float("nan"),
                **s["config"],
                "experiment": s["experiment"],
                "case": s["case"],
                "position_grms_m": 0.01 * (k + 1),
                "force_grms_n": 1.0 + k,
                "tangential_p2p_m": 0.001 * (k + 1),
                "force_ripple_n": 0.5,
                "max_tilt_deg": 2.0,
                "success": k % 2 == 0,
                "reason": "" if k % 2 == 0 else "not holding still",
            }
        )
    df = study_table(rows)
    assert list(df.columns[: len(COLUMNS)]) == COLUMNS and len(df) == 16
    md = study_markdown(df)
    assert md.count("### nessie-hdt, stiff case") == 2 and "not holding still" in md


def test_sea_grid_holds_the_new_factors():
    """Friction 0 and 0.5 by waves off and on (a seeded JONSWAP sea, Hs 0.5 m, Tp 6 s) on every
    model, case and strategy at x1, and at x0 on the default model; its frictionless still-water
    runs are the sensing study's own configurations."""
    from uvms.experiments.sensing_study import WAVES, sea_configs
    from uvms.model import DEFAULT_MODEL

    specs = sea_configs()
    assert len(specs) == 2 * 2 * 2 * 4 + 2 * 2 * 4  # x1 everywhere, x0 on the default model
    cells = set()
    for s in specs:
        cfg = parse_config(s["config"])
        assert cfg.friction_pair == (s["friction"], s["friction"])
        assert (cfg.waves is None) == (s["waves"] == "off")
        if cfg.waves is not None:
            assert (cfg.waves.kind, cfg.waves.hs, cfg.waves.tp, cfg.waves.seed) == ("jonswap", 0.5, 6.0, 0)
        assert cfg.sensor_noise_scale == 1.0 or cfg.model == DEFAULT_MODEL
        cells.add((cfg.model, s["case"], cfg.strategy, cfg.sensor_noise_scale, s["friction"], s["waves"]))
    assert len(cells) == len(specs)
    assert {(c[4], c[5]) for c in cells} == {(m, w) for m in (0.0, 0.5) for w in WAVES}
    old = [s["config"] for s in sensing_configs()]
    still = [s["config"] for s in specs if s["friction"] == 0 and s["waves"] == "off"]
    assert len(still) == 12 and all(c in old for c in still)


def test_hull_top_against_its_sampled_surface():
    """Hull.top_z, the envelope's highest point at a pose, against the smallest z of points
    sampled over the tilted cylinder's and box's surfaces (and exact when level)."""
    import numpy as np

    from uvms.model.schema import Hull
    from uvms.rotations import matrix_from_rpy

    cyl = Hull(shape="cylinder", center=(0.1, 0.0, -0.05), radius=0.15, length=1.6)
    box = Hull(shape="box", center=(0.0, 0.02, -0.1), size=(0.46, 0.58, 0.25))
    p = np.array([1.0, -2.0, -3.0])
    assert cyl.top_z(p, np.eye(3))[0] == -3.0 - 0.05 - 0.15
    assert np.isclose(box.top_z(p, np.eye(3))[0], -3.0 - 0.1 - 0.125)
    rng = np.random.default_rng(3)
    a, phi = np.meshgrid(np.linspace(-0.8, 0.8, 161), np.linspace(0, 2 * np.pi, 721))
    rim = np.stack([a.ravel(), 0.15 * np.cos(phi.ravel()), 0.15 * np.sin(phi.ravel())], 1) + cyl.center
    u = np.linspace(-0.5, 0.5, 41)
    corners = np.array([[x, y, z] for x in u for y in u for z in u])
    shell = corners[np.abs(corners).max(axis=1) == 0.5] * np.array(box.size) + box.center
    for rpy in rng.uniform(-0.6, 0.6, (5, 3)):
        R = matrix_from_rpy(rpy)
        for hull, pts in ((cyl, rim), (box, shell)):
            sampled = float(np.min(p[2] + pts @ R[2]))
            assert hull.top_z(p, R)[0] <= sampled + 1e-12 and sampled - hull.top_z(p, R)[0] < 2e-3


def test_sea_study_short_run(tmp_path):
    """A shortened study at sea (20 s runs, in contact from ~12 s; the stiff case of the default model, coupled, x1) through
    the sweep engine: its frictionless still-water cell is the sensing study's cell bit for bit, the
    ripple panel's data is the summaries' ripple over their F_des, the vehicle stays over 1 m deep,
    and the same command twice gives the same table."""
    import json

    import numpy as np
    import pandas as pd

    from uvms.experiments.sensing_study import SEA_COLUMNS, ripple_fraction, run_sea_study, run_study, sea_configs
    from uvms.experiments.sweep import run_key

    def short(specs):
        return [{**s, "config": {**s["config"], "duration": 20.0, "trajectory_time": 12.0}} for s in specs]

    grid = dict(models=("nessie-hdt",), cases=("stiff",), strategies=("coupled",))
    sea = short(sea_configs(**grid, noise_scales=(1.0,)))
    old = short(sensing_configs(**grid, noise_scales=(1.0,), latencies=()))
    df = run_sea_study(tmp_path / "sea", sea, workers=1, progress=False)
    ref = run_study(tmp_path / "old", old, workers=1, progress=False)
    assert len(df) == 4 and len(ref) == 1
    still = df[(df["friction"] == 0) & (df["waves"] == "off")]
    common = [c for c in COLUMNS if c in SEA_COLUMNS and c not in ("model", "case", "strategy", "success", "reason")]
    assert np.array_equal(still[common].to_numpy(float), ref[common].to_numpy(float), equal_nan=True)  # bit for bit
    assert still["reason"].iloc[0] == ref["reason"].iloc[0]
    (cell,) = [s["config"] for s in sea if s["friction"] == 0 and s["waves"] == "off"]
    assert cell == old[0]["config"]
    a = pd.read_parquet(tmp_path / "sea" / "sweep" / "runs" / run_key(cell) / "timeseries.parquet")
    b = pd.read_parquet(tmp_path / "old" / "sweep" / "runs" / run_key(old[0]["config"]) / "timeseries.parquet")
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    summaries = [
        json.loads((tmp_path / "sea" / "sweep" / "runs" / run_key(s["config"]) / "summary.json").read_text())
        for s in sea
    ]
    assert np.array_equal(
        ripple_fraction(df).to_numpy(), np.array([m["force_ripple_n"] / m["force_des"] for m in summaries])
    )
    assert (
        all(m["contact"] for m in summaries) and len({m["force_ripple_n"] for m in summaries}) == 4
    )  # the factors act
    assert (df["min_depth_m"] > 1.0).all()
    assert (tmp_path / "sea" / "sea.png").stat().st_size > 0 and "### nessie-hdt, stiff case" in (
        tmp_path / "sea" / "sea.md"
    ).read_text()
    again = run_sea_study(tmp_path / "sea", sea, workers=1, progress=False)  # cached: the same table
    pd.testing.assert_frame_equal(again, df, check_exact=True)


def test_sea_without_sensing_is_refused(capsys):
    from uvms.cli import main

    rc = main(["reproduce", "--sea", "--out", "never"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "--sea" in err[0] and "--sensing" in err[0]
