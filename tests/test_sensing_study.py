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
