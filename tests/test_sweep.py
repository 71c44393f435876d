"""Sweep machinery: spec validation, expansion, run keys, local pool / Dask execution, resume.

Every run here is a real (short) simulation with ``settle_runner``; failures and dying workers
use its ``fail`` testing aid.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas as pd
import pytest

import uvms
from uvms.experiments import sweep
from uvms.experiments.sweep import expand, load_spec, run_key, run_sweep


def write_spec(tmp_path: Path, text: str, name: str = "spec.yaml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def comparable(table: pd.DataFrame) -> pd.DataFrame:
    return table.drop(columns=[c for c in table.columns if "wall_time" in c]).reset_index(drop=True)


def read_parquets(out: Path, keys) -> dict:
    return {k: pd.read_parquet(out / "runs" / k / "timeseries.parquet") for k in keys}


# A small real sweep: 3 durations x 2 currents, one run that raises.
SETTLE_CONFIGS = [
    {"duration": d, "current_W": c} for d in (1.0, 1.5, 2.0) for c in ([0.0, 0.0, 0.0], [0.2, -0.1, 0.0])
] + [{"duration": 1.0, "fail": "raise"}]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The small sweep run in-process (workers=1): the reference every backend must reproduce."""
    out = tmp_path_factory.mktemp("ref")
    table = run_sweep(SETTLE_CONFIGS, out, runner="settle", workers=1, progress=False)
    return out, table


# ---------------------------------------------------------------------------- keys, expansion
def test_run_key_is_canonical():
    a = {"goal": [1.0, 0.0, 0.5], "gains": {"c1": 1, "c2": 2.0}, "duration": 3.0}
    b = {"duration": 3.0, "gains": {"c2": 2.0, "c1": 1}, "goal": (1.0, 0.0, 0.5)}
    assert run_key(a) == run_key(b)
    assert len(run_key(a)) == 16 and int(run_key(a), 16) >= 0
    assert run_key(a) != run_key({**a, "duration": 3.5})
    with pytest.raises(uvms.ConfigError, match="JSON"):
        run_key({"x": object()})


def test_expand_grid_dotted_paths(tmp_path):
    path = write_spec(
        tmp_path,
        """
        name: t
        base:
          strategy: hybrid
          goal: [1.0, 0.0, 0.5]
          gains: {c1: 1.0}
        grid:
          gains.c2: [0.5, 2.0]
          goal.0: [0.8, 1.2]
          mismatch.damping_scale: [1e-1]
    """,
    )
    configs = expand(load_spec(path), validate=False)
    assert len(configs) == 4
    # cartesian product in the order written, the last key fastest
    assert [(c["gains"]["c2"], c["goal"][0]) for c in configs] == [(0.5, 0.8), (0.5, 1.2), (2.0, 0.8), (2.0, 1.2)]
    for c in configs:
        assert c["gains"]["c1"] == 1.0 and c["goal"][1:] == [0.0, 0.5] and c["strategy"] == "hybrid"
        assert c["mismatch"] == {"damping_scale": 0.1}  # missing mapping created; 1e-1 read as a float
    # whole list; the base is never mutated, configurations do not share objects
    spec = sweep.parse_spec(
        {"name": "t", "base": {"goal": [0, 0, 0]}, "grid": {"goal": [[1, 2, 3], [4, 5, 6]]}}, source="inline"
    )
    configs = expand(spec, validate=False)
    assert [c["goal"] for c in configs] == [[1, 2, 3], [4, 5, 6]]
    assert spec.base == {"goal": [0, 0, 0]}
    configs[0]["goal"][0] = 99
    assert spec.grid["goal"][0] == [1, 2, 3]
    # no grid, no random: the base alone
    assert expand(sweep.parse_spec({"name": "t", "base": {"a": 1}}), validate=False) == [{"a": 1}]


def test_expand_random_reproducible(tmp_path):
    def spec(samples, seed=7):
        return sweep.parse_spec(
            {
                "name": "mc",
                "base": {"goal": [1.0, 0.0, 0.5]},
                "grid": {"strategy": ["hybrid", "impedance"]},
                "random": {
                    "samples": samples,
                    "seed": seed,
                    "parameters": {
                        "mismatch.damping_scale": {"uniform": [0.7, 1.3]},
                        "goal.2": {"normal": [0.5, 0.01]},
                        "threshold": {"loguniform": [0.1, 10.0]},
                        "model": {"choice": ["a", "b", "c"]},
                    },
                },
            }
        )

    a, b = expand(spec(5), validate=False), expand(spec(5), validate=False)
    assert a == b and len(a) == 10
    assert json.dumps(a) == json.dumps(b)
    assert expand(spec(5, seed=8), validate=False) != a
    # grid-major; every grid point gets the same draws (common random numbers)
    assert [c["strategy"] for c in a] == ["hybrid"] * 5 + ["impedance"] * 5
    assert [{k: v for k, v in c.items() if k != "strategy"} for c in a[:5]] == [
        {k: v for k, v in c.items() if k != "strategy"} for c in a[5:]
    ]
    # more samples extend the sequence without changing the first ones
    assert expand(spec(8), validate=False)[:5] == a[:5]
    for c in a:
        assert 0.7 <= c["mismatch"]["damping_scale"] <= 1.3
        assert 0.1 <= c["threshold"] <= 10.0
        assert c["model"] in ("a", "b", "c")
        assert abs(c["goal"][2] - 0.5) < 0.1 and c["goal"][:2] == [1.0, 0.0]
        assert all(type(v) is float for v in (c["threshold"], c["goal"][2], c["mismatch"]["damping_scale"]))
    # the documented draw order: sample by sample, sorted parameter paths
    import numpy as np

    rng = np.random.default_rng(7)
    first = [rng.normal(0.5, 0.01), rng.uniform(0.7, 1.3)]  # goal.2 < mismatch... < model < threshold
    assert a[0]["goal"][2] == first[0] and a[0]["mismatch"]["damping_scale"] == first[1]


def test_flatten_config():
    flat = sweep.flatten_config(
        {
            "goal": [1.0, 0.0, 0.5],
            "gains": {"c2": 2.0, "inner": {"x": 1}},
            "strategy": "hybrid",
            "pair": [1, 2],
            "current_W": [0, 0, 0.1],
        }
    )
    assert flat == {
        "goal_x": 1.0,
        "goal_y": 0.0,
        "goal_z": 0.5,
        "gains.c2": 2.0,
        "gains.inner.x": 1,
        "strategy": "hybrid",
        "pair.0": 1,
        "pair.1": 2,
        "current_W_x": 0,
        "current_W_y": 0,
        "current_W_z": 0.1,
    }


# ---------------------------------------------------------------------------- bad specs
BAD_SPECS = [
    ("name: t\nbase: {}\ngird: {a: [1]}\n", ["gird", "unknown key"]),
    ("base: {duration: 1}\n", ["name", "missing"]),
    ("name: t\ngrid: {duration: 1.0}\n", ["grid['duration']", "list"]),
    ("name: t\ngrid: {duration: []}\n", ["grid['duration']", "non-empty"]),
    ("name: t\ngrid: [1, 2]\n", ["grid", "mapping"]),
    ("name: t\nbase: [1]\n", ["base", "mapping"]),
    (
        "name: t\nrandom: {samples: 0, seed: 1, parameters: {a: {uniform: [0, 1]}}}\n",
        ["random.samples", "greater than or equal to 1"],
    ),
    ("name: t\nrandom: {samples: '3', seed: 1, parameters: {a: {uniform: [0, 1]}}}\n", ["random.samples", "integer"]),
    ("name: t\nrandom: {samples: 3, parameters: {a: {uniform: [0, 1]}}}\n", ["random.seed", "missing"]),
    (
        "name: t\nrandom: {samples: 3, seed: 1, parameters: {a: {gauss: [0, 1]}}}\n",
        ["random.parameters['a']", "unknown distribution 'gauss'", "uniform"],
    ),
    (
        "name: t\nrandom: {samples: 3, seed: 1, parameters: {a: {uniform: [1, 0]}}}\n",
        ["random.parameters['a']", "lo <= hi"],
    ),
    (
        "name: t\nrandom: {samples: 3, seed: 1, parameters: {a: {loguniform: [0, 1]}}}\n",
        ["random.parameters['a']", "0 < lo"],
    ),
    ("name: t\nrandom: {samples: 3, seed: 1, parameters: {a: {normal: [0]}}}\n", ["random.parameters['a']", "normal"]),
    (
        "name: t\nrandom: {samples: 3, seed: 1, parameters: {a: {choice: []}}}\n",
        ["random.parameters['a']", "non-empty"],
    ),
    ("name: t\nrandom: {samples: 3, seed: 1, parametres: {a: {choice: [1]}}}\n", ["random.parametres", "unknown key"]),
    ("name: t\ngrid: {goal: [[1, 2, 3]], goal.0: [1]}\n", ["'goal'", "'goal.0'", "overlap"]),
    ("name: t\ngrid: {a: [1]}\nrandom: {samples: 1, seed: 1, parameters: {a: {choice: [1]}}}\n", ["'a'", "both"]),
    ("name: t\ngrid: {'gains..c2': [1]}\n", ["gains..c2", "dotted"]),
    ("name: t\nrunner: magic\n", ["runner", "unknown runner 'magic'", "settle"]),
    ("name: t\nname: u\n", ["duplicate key 'name'"]),
    ("name: t\ngrid: {a: [1, 2\n", ["not valid YAML"]),
    ("- just\n- a list\n", ["top level"]),
    # expansion errors: the path does not fit the base scenario
    ("name: t\nbase: {goal: [1, 2, 3]}\ngrid: {goal.5: [1]}\n", ["goal.5", "index 0..2"]),
    ("name: t\nbase: {duration: 1.0}\ngrid: {duration.x: [1]}\n", ["duration.x", "not a mapping"]),
    # validation of every expanded configuration against the runner's configuration model
    (
        "name: t\nrunner: settle\nbase: {duration: 1.0}\ngrid: {durtion: [1.0, 2.0]}\n",
        ["run 0", "unknown parameter 'durtion'"],
    ),
    (
        "name: t\nrunner: settle\nbase: {duration: 1.0}\ngrid: {dt: [1e-3, -1.0]}\n",
        ["run 1", "parameter 'dt'", "greater than 0"],
    ),
    ("name: t\nrunner: settle\nbase: {dt: 1e-3}\n", ["run 0", "parameter 'duration' is missing"]),
]


@pytest.mark.parametrize("text,expected", BAD_SPECS, ids=[f"bad{i}" for i in range(len(BAD_SPECS))])
def test_bad_spec_names_file_and_key(tmp_path, text, expected):
    path = write_spec(tmp_path, text, name="bad_sweep.yaml")
    with pytest.raises(uvms.ConfigError) as info:
        expand(load_spec(path))
    msg = str(info.value)
    assert str(path) in msg
    for part in expected:
        assert part in msg, f"{part!r} not in {msg!r}"


def test_missing_spec_file(tmp_path):
    with pytest.raises(uvms.ConfigError, match="nope.yaml"):
        load_spec(tmp_path / "nope.yaml")


def test_run_sweep_validates_before_running(tmp_path):
    with pytest.raises(uvms.ConfigError, match="run 1: unknown parameter 'gains'"):
        run_sweep(
            [{"duration": 1.0}, {"duration": 1.0, "gains": {"c2": 1}}],
            tmp_path,
            runner="settle",
            workers=1,
            progress=False,
        )
    assert not (tmp_path / "runs").exists()
    with pytest.raises(uvms.ConfigError, match="workers"):
        run_sweep([{"duration": 1.0}], tmp_path, runner="settle", workers=0, progress=False)
    with pytest.raises(uvms.ConfigError, match="runner 'nope'"):
        run_sweep([{"duration": 1.0}], tmp_path, runner="nope", progress=False)


def test_scenario_runner_validation():
    if not sweep._scenario_available():
        with pytest.raises(uvms.ConfigError, match="uvms.scenario"):
            run_sweep([{"duration": 1.0}], "unused", runner=None, progress=False)
        pytest.skip("uvms.scenario is not there yet")
    spec = sweep.parse_spec({"name": "t", "base": {}, "grid": {"gains.not_a_gain": [1.0]}}, source="s.yaml")
    with pytest.raises(uvms.ConfigError, match=r"s.yaml: run 0: .*unknown parameter 'gains.not_a_gain'"):
        expand(spec)


# ---------------------------------------------------------------------------- execution
def test_duplicate_configs_run_once(tmp_path, monkeypatch):
    log = tmp_path / "exec.log"
    monkeypatch.setenv(sweep.EXECUTION_LOG_ENV, str(log))
    configs = [{"duration": 1.0}, {"duration": 1.0}]
    table = run_sweep(configs, tmp_path / "out", runner="settle", workers=1, progress=False)
    assert list(table["run_index"]) == [0, 1] and table["run_key"].nunique() == 1
    assert (table["status"] == "ok").all()
    assert len(_executions(log)) == 1


def test_layout_and_failed_run_recorded(reference, tmp_path, monkeypatch):
    out, table = reference
    keys = [run_key(c) for c in SETTLE_CONFIGS]
    assert list(table["run_key"]) == keys and list(table["run_index"]) == list(range(len(keys)))
    assert list(table["status"]) == ["ok"] * 6 + ["error"]
    bad = table.iloc[-1]
    assert bad["error"] == "requested failure" and bad["error_type"] == "RuntimeError"
    for key, cfg in zip(keys, SETTLE_CONFIGS):
        d = out / "runs" / key
        assert json.loads((d / "config.json").read_text()) == cfg
        rec = json.loads((d / "summary.json").read_text())
        assert rec["run_key"] == key
        if cfg.get("fail"):
            assert rec["status"] == "error" and rec["error"] == "requested failure"
            assert not (d / "timeseries.parquet").exists()
        else:
            assert rec["status"] == "ok" and rec["error"] is None and rec["wall_time_s"] > 0
            ts = pd.read_parquet(d / "timeseries.parquet")
            assert len(ts) == rec["n_samples"] == int(round(cfg["duration"] * 10)) + 1
            assert ts["z"].iloc[-1] == pytest.approx(rec["final_depth_m"])
    # summary.csv: flattened config columns, the runner's summary, error columns last
    csv = pd.read_csv(out / "summary.csv")
    assert list(csv.columns[:3]) == ["run_index", "run_key", "status"]
    assert {
        "duration",
        "current_W_x",
        "current_W_y",
        "current_W_z",
        "fail",
        "final_depth_m",
        "final_roll_rad",
        "final_pitch_rad",
    } <= set(csv.columns)
    assert list(csv.columns[-3:]) == ["error", "error_type", "wall_time_s"]
    assert list(csv["run_key"]) == keys
    # rerun: nothing is executed again, failed runs are not retried ...
    log = tmp_path / "exec.log"
    monkeypatch.setenv(sweep.EXECUTION_LOG_ENV, str(log))
    again = run_sweep(SETTLE_CONFIGS, out, runner="settle", workers=1, progress=False)
    assert not log.exists()
    pd.testing.assert_frame_equal(again, table)
    # ... unless asked
    run_sweep(SETTLE_CONFIGS, out, runner="settle", workers=1, progress=False, retry_failed=True)
    assert log.read_text().split()[0::2] == [keys[-1]]


def test_dying_worker_costs_only_its_run(reference, tmp_path):
    _, ref = reference
    configs = SETTLE_CONFIGS[:4] + [{"duration": 1.0, "fail": "exit"}] + SETTLE_CONFIGS[4:]
    table = run_sweep(configs, tmp_path, runner="settle", workers=2, progress=False)
    died = table.iloc[4]
    assert died["status"] == "error" and died["error_type"] == "WorkerDied"
    assert died["error"].startswith("worker died")
    others = table.drop(index=4).reset_index(drop=True)
    assert list(others["status"]) == ["ok"] * 6 + ["error"]
    assert others.iloc[-1]["error"] == "requested failure"
    rows = comparable(others.drop(columns=["run_index"]))
    pd.testing.assert_frame_equal(rows, comparable(ref.drop(columns=["run_index"])), check_dtype=False)


def test_results_independent_of_worker_count(reference, tmp_path):
    out1, t1 = reference
    t2 = run_sweep(SETTLE_CONFIGS, tmp_path, runner=sweep.settle_runner, workers=2, progress=False)
    pd.testing.assert_frame_equal(comparable(t1), comparable(t2))
    c1, c2 = pd.read_csv(out1 / "summary.csv"), pd.read_csv(tmp_path / "summary.csv")
    pd.testing.assert_frame_equal(comparable(c1), comparable(c2))
    ok = list(t1.loc[t1["status"] == "ok", "run_key"])
    p1, p2 = read_parquets(out1, ok), read_parquets(tmp_path, ok)
    for k in ok:
        pd.testing.assert_frame_equal(p1[k], p2[k], check_exact=True)


@pytest.mark.parametrize("processes", [False, True], ids=["threads", "processes"])
def test_dask_local_cluster_matches_local_pool(reference, tmp_path, processes):
    distributed = pytest.importorskip("distributed")
    out1, t1 = reference
    with distributed.LocalCluster(
        n_workers=2, processes=processes, threads_per_worker=1, dashboard_address=None
    ) as cluster:
        with distributed.Client(cluster) as client:
            t2 = run_sweep(SETTLE_CONFIGS, tmp_path, runner="settle", scheduler=client, progress=False)
    pd.testing.assert_frame_equal(comparable(t1), comparable(t2))
    ok = list(t1.loc[t1["status"] == "ok", "run_key"])
    p1, p2 = read_parquets(out1, ok), read_parquets(tmp_path, ok)
    for k in ok:
        pd.testing.assert_frame_equal(p1[k], p2[k], check_exact=True)


def test_dask_dying_worker_recorded(tmp_path):
    dask = pytest.importorskip("dask")
    distributed = pytest.importorskip("distributed")
    configs = [{"duration": 1.0}, {"duration": 1.0, "fail": "exit"}, {"duration": 1.5}]
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        with distributed.LocalCluster(
            n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None, silence_logs=50
        ) as cluster:
            table = run_sweep(configs, tmp_path, runner="settle", scheduler=cluster, progress=False)
    assert list(table["status"]) == ["ok", "error", "ok"]
    assert table.iloc[1]["error"].startswith("worker died") and table.iloc[1]["error_type"] == "WorkerDied"


# ---------------------------------------------------------------------------- CLI and resume
RESUME_SPEC = """
    name: resume
    runner: settle
    base: {dt: 1e-3}
    grid:
      duration: [1.5, 2.0, 2.5, 3.0]
      current_W: [[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0.2, 0, 0.1], [-0.1, 0.1, 0]]
"""


def _done_keys(out: Path) -> set:
    done = set()
    for d in (out / "runs").glob("*"):
        f = d / "summary.json"
        if f.exists():
            rec = json.loads(f.read_text())  # never half-written
            assert rec["status"] == "ok"
            done.add(d.name)
    return done


def _sweep_cmd(spec: Path, out: Path) -> list[str]:
    return [sys.executable, "-m", "uvms", "sweep", str(spec), "--out", str(out), "--workers", "2", "--no-progress"]


def _executions(log: Path) -> list[str]:
    return log.read_text().split()[0::2] if log.exists() else []


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT], ids=["SIGKILL", "SIGINT"])
def test_resume_after_kill_runs_nothing_twice(tmp_path, sig):
    spec = write_spec(tmp_path, RESUME_SPEC)
    out = tmp_path / "out"
    keys = [run_key(c) for c in expand(load_spec(spec))]
    assert len(set(keys)) == 20
    log1, log2 = tmp_path / "exec1.log", tmp_path / "exec2.log"

    env = {**os.environ, sweep.EXECUTION_LOG_ENV: str(log1)}
    proc = subprocess.Popen(
        _sweep_cmd(spec, out), env=env, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    try:
        deadline = time.monotonic() + 60
        while len(_done_keys(out) if (out / "runs").exists() else ()) < 2:
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "the sweep made no progress"
            time.sleep(0.005)
        if sig == signal.SIGKILL:
            os.kill(proc.pid, signal.SIGKILL)  # the sweep process only: its workers must notice
        else:
            os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C reaches the whole foreground group
        _, err = proc.communicate(timeout=30)
        assert proc.returncode == (-signal.SIGKILL if sig == signal.SIGKILL else 130), err
        if sig == signal.SIGINT:
            assert b"resume" in err
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # whatever is left of the group we started
        except ProcessLookupError:
            pass
    done_at_kill = _done_keys(out)
    assert 2 <= len(done_at_kill) < len(keys), "the sweep finished before it could be interrupted"
    assert not (out / "summary.csv").exists()
    first = _executions(log1)
    assert len(first) == len(set(first)) and set(first) >= done_at_kill

    env = {**os.environ, sweep.EXECUTION_LOG_ENV: str(log2)}
    res = subprocess.run(_sweep_cmd(spec, out), env=env, capture_output=True, timeout=120)
    assert res.returncode == 0, res.stderr.decode()
    second = _executions(log2)
    assert len(second) == len(set(second))
    assert set(second) == set(keys) - done_at_kill  # finished runs were not executed again
    assert _done_keys(out) == set(keys)
    table = pd.read_csv(out / "summary.csv")
    assert list(table["run_key"]) == keys and (table["status"] == "ok").all()
    for k in keys:
        pd.read_parquet(out / "runs" / k / "timeseries.parquet")


def test_cli_exit_codes_and_parser(tmp_path, capsys):
    from uvms.cli import build_parser, main

    good = write_spec(tmp_path, "name: ok\nrunner: settle\nbase: {duration: 1.0}\ngrid: {dt: [1e-3, 2e-3]}\n")
    failing = write_spec(
        tmp_path, "name: f\nrunner: settle\nbase: {duration: 1.0}\ngrid: {fail: [null, raise]}\n", name="f.yaml"
    )
    bad = write_spec(tmp_path, "name: b\nrunner: settle\nbase: {duration: 1.0}\nextra: 1\n", name="b.yaml")

    assert main(["sweep", str(good), "--out", str(tmp_path / "g"), "--workers", "1", "--no-progress"]) == 0
    assert len(pd.read_csv(tmp_path / "g" / "summary.csv")) == 2
    assert (tmp_path / "g" / "spec.yaml").read_text() == good.read_text()
    assert json.loads((tmp_path / "g" / "sweep.json").read_text())["runs"] == [
        run_key(c) for c in expand(load_spec(good))
    ]
    assert main(["sweep", str(failing), "--out", str(tmp_path / "f"), "--workers", "1", "--no-progress"]) == 1
    assert main(["sweep", str(bad), "--out", str(tmp_path / "b"), "--no-progress"]) == 2
    assert "b.yaml" in capsys.readouterr().err

    parser = build_parser()
    args = parser.parse_args(
        [
            "sweep",
            str(good),
            "--out",
            str(tmp_path / "g"),
            "--workers",
            "2",
            "--scheduler",
            "tcp://127.0.0.1:1",
            "--no-progress",
            "--retry-failed",
        ]
    )
    assert (args.spec, args.workers, args.scheduler, args.no_progress, args.retry_failed, args.force) == (
        str(good),
        2,
        "tcp://127.0.0.1:1",
        True,
        True,
        False,
    )
    args = parser.parse_args(["sweep", str(good), "--out", str(tmp_path / "g"), "--no-progress"])
    assert args.func(args) == 0  # everything already done: resumes to completion instantly
    with pytest.raises(SystemExit):
        parser.parse_args(["sweep", str(good), "--workers", "0"])


def test_shipped_example_spec_expands():
    """examples/sweep_stiffness.yaml is valid against ScenarioConfig and expands to 2 x 3 x 2 runs."""
    from pathlib import Path

    spec = load_spec(Path(__file__).parent.parent / "examples" / "sweep_stiffness.yaml")
    configs = expand(spec)
    assert len(configs) == 12
    assert {c["strategy"] for c in configs} == {"coupled", "decoupled"}


# ---------------------------------------------------------------------------- issue 9: cache, folders, paths
SMALL = [{"duration": 0.5}, {"duration": 0.6}]


def test_cache_is_used_only_when_every_file_verifies(tmp_path, capsys, monkeypatch):
    """A corrupt parquet, a deleted config.json and another package version are run again and
    reported; an intact run is not run again (its timeseries file is the same file)."""
    out = tmp_path / "s"
    run_sweep(SMALL, out, runner="settle", workers=1, progress=False)
    k0, k1 = (run_key(c) for c in SMALL)
    intact = (out / "runs" / k1 / "timeseries.parquet").stat().st_mtime_ns
    p = out / "runs" / k0 / "timeseries.parquet"
    p.write_bytes(p.read_bytes()[:100])  # truncated: not a parquet any more
    capsys.readouterr()
    table = run_sweep(SMALL, out, runner="settle", workers=1, progress=False)
    err = capsys.readouterr().err
    assert f"1 timeseries.parquet does not match its recorded sha256 ({k0})" in err and k1 not in err
    assert (table["status"] == "ok").all()
    pd.read_parquet(p)  # recomputed: readable again
    assert (out / "runs" / k1 / "timeseries.parquet").stat().st_mtime_ns == intact

    (out / "runs" / k1 / "config.json").unlink()
    run_sweep(SMALL, out, runner="settle", workers=1, progress=False)
    assert f"1 config.json is missing ({k1})" in capsys.readouterr().err
    assert json.loads((out / "runs" / k1 / "config.json").read_text()) == SMALL[1]

    from uvms.experiments import sweep as S

    made_by = S._version()
    assert made_by.startswith(uvms.__version__ + "+src.")  # the code's digest, not the version alone
    monkeypatch.setattr(uvms, "__version__", "999.0")
    S._version.cache_clear()
    try:
        run_sweep(SMALL, out, runner="settle", workers=1, progress=False)
        now = S._version()
    finally:
        S._version.cache_clear()  # the next caller sees the restored version
    err = capsys.readouterr().err
    assert "2 cached runs do not verify" in err and f"2 made by uvms {made_by}" in err
    assert len(err.splitlines()) == 1 or all(len(ln) < 400 for ln in err.splitlines())  # one reason, said once
    assert now.startswith("999.0+src.")
    assert json.loads((out / "runs" / k0 / "run.json").read_text())["uvms_version"] == now


def test_another_sweep_into_the_same_folder_needs_force(tmp_path, capsys):
    out = tmp_path / "s"
    run_sweep(SMALL, out, runner="settle", workers=1, progress=False, name="first")
    before = (out / "sweep.json").read_text()
    other = [SMALL[1], {"duration": 0.7}]
    with pytest.raises(uvms.ConfigError, match="holds sweep 'first' .*--force"):
        run_sweep(other, out, runner="settle", workers=1, progress=False, name="second")
    assert (out / "sweep.json").read_text() == before  # nothing touched
    run_sweep(SMALL, out, runner="settle", workers=1, progress=False, name="first")  # the same: a resume
    shared = (out / "runs" / run_key(SMALL[1]) / "timeseries.parquet").stat().st_mtime_ns
    table = run_sweep(other, out, runner="settle", workers=1, progress=False, name="second", force=True)
    assert sorted(d.name for d in (out / "runs").iterdir()) == sorted(run_key(c) for c in other)  # no orphans
    assert (out / "runs" / run_key(SMALL[1]) / "timeseries.parquet").stat().st_mtime_ns == shared  # kept
    assert list(table["run_key"]) == [run_key(c) for c in other]
    assert "removed 1 runs" in capsys.readouterr().err


def test_a_shared_store_keeps_the_runs_of_every_call(tmp_path):
    """shared=True (uvms tune's store): calls with other run keys add to the store and remove
    nothing, a run of an earlier call is reused (not run again), sweep.json lists every run the
    store holds; an ordinary sweep's folder is still refused."""
    out = tmp_path / "s"
    run_sweep(SMALL[:1], out, runner="settle", workers=1, progress=False, name="tune", shared=True)
    first = (out / "runs" / run_key(SMALL[0]) / "summary.json").stat().st_mtime_ns
    table = run_sweep(SMALL, out, runner="settle", workers=1, progress=False, name="tune", shared=True)
    assert list(table["run_key"]) == [run_key(c) for c in SMALL] and set(table["status"]) == {"ok"}
    assert (out / "runs" / run_key(SMALL[0]) / "summary.json").stat().st_mtime_ns == first  # reused
    other = [{"duration": 0.7}]
    run_sweep(other, out, runner="settle", workers=1, progress=False, name="tune", shared=True)
    keys = sorted(run_key(c) for c in SMALL + other)
    assert sorted(d.name for d in (out / "runs").iterdir()) == keys
    doc = json.loads((out / "sweep.json").read_text())
    assert doc["shared"] is True and doc["runs"] == keys and not (out / "summary.csv").exists()
    plain = tmp_path / "plain"
    run_sweep(SMALL, plain, runner="settle", workers=1, progress=False, name="first")
    with pytest.raises(uvms.ConfigError, match="holds sweep 'first'"):
        run_sweep(other, plain, runner="settle", workers=1, progress=False, name="tune", shared=True)


@pytest.mark.parametrize(
    "make, word",
    [
        (lambda p: p.write_text("x"), "is a file"),
        (lambda p: (p.mkdir(), (p / "notes.txt").write_text("mine")), "not a sweep folder"),
    ],
)
def test_bad_output_folders_are_refused_before_any_run(tmp_path, make, word):
    out = tmp_path / "out"
    make(out)
    log = tmp_path / "exec.log"
    os.environ[sweep.EXECUTION_LOG_ENV] = str(log)
    try:
        with pytest.raises(uvms.ConfigError, match=word):
            run_sweep(SMALL, out, runner="settle", workers=1, progress=False)
    finally:
        del os.environ[sweep.EXECUTION_LOG_ENV]
    assert not log.exists()  # nothing ran


def test_summary_json_is_strict_json(tmp_path):
    out = tmp_path / "s"
    run_sweep([{"x": 1}], out, runner=_nan_runner, workers=1, progress=False)
    text = (out / "runs" / run_key({"x": 1}) / "summary.json").read_text()
    rec = json.loads(text, parse_constant=lambda c: pytest.fail(f"bare {c} in summary.json"))
    assert rec["nan"] is None and rec["inf"] is None and rec["vec"] == [1.0, None]


def _nan_runner(config):
    import numpy as np

    return {"nan": float("nan"), "inf": np.float64("inf"), "vec": np.array([1.0, np.nan])}, None


def test_list_element_paths_start_from_the_defaults(tmp_path):
    from uvms.scenario import ScenarioConfig

    spec = write_spec(
        tmp_path, "name: e\nbase: {duration: 1.0}\ngrid:\n  gains.smc.c2.0: [0.25, 1.0]\n  current_W.1: [0.1]\n"
    )
    configs = expand(load_spec(spec))
    c2 = ScenarioConfig().gains.smc.c2
    assert [c["gains"]["smc"]["c2"] for c in configs] == [[0.25, *c2[1:]], [1.0, *c2[1:]]]
    assert configs[0]["current_W"] == [0.0, 0.1, 0.0]
    scalar = write_spec(tmp_path, "name: s\ngrid: {gains.smc.c2: [0.5]}\n", name="s.yaml")
    with pytest.raises(uvms.ConfigError, match=r"parameter 'gains\.smc\.c2'.*expected a list"):
        expand(load_spec(scalar))


def test_docs_sweep_example_is_true(tmp_path):
    """The YAML block of the sweeps guide (docs/sweeps.md), literally."""
    import re

    import yaml

    from uvms.experiments.sweep import parse_spec, yaml_loader

    guide = (Path(__file__).parent.parent / "docs" / "sweeps.md").read_text()
    blocks = re.findall(r"```yaml\n(.*?)```", guide, re.S)
    assert blocks, "docs/sweeps.md has no yaml block"
    for text in blocks:
        spec = parse_spec(yaml.load(text, Loader=yaml_loader()), source="docs/sweeps.md")
        configs = expand(spec)
        paths = list(spec.grid) + (list(spec.random.parameters) if spec.random else [])
        assert any(p.count(".") >= 3 for p in paths), "the example shows a list element path"
        n = 1
        for v in spec.grid.values():
            n *= len(v)
        assert len(configs) == n * (spec.random.samples if spec.random else 1)


def test_scheduler_without_dask_names_the_extra(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if uvms[dask] were not installed
    with pytest.raises(uvms.UVMSError, match=r"--scheduler: install uvms\[dask\] \(distributed is not installed\)"):
        run_sweep(SMALL, tmp_path / "s", runner="settle", scheduler="tcp://127.0.0.1:1", progress=False)


def test_recomputed_runs_are_one_short_line_per_reason():
    """An upgrade invalidates every cached run for the same reason: the line says how many and
    shows a few keys, not one entry per run (a full reproduction has 132)."""
    from uvms.experiments.sweep import _recomputed_line

    runs = [(f"{k:016x}", "made by uvms 0.1+src.a, this is 0.1+src.b") for k in range(132)] + [
        ("ff" * 8, "config.json is missing")
    ]
    line = _recomputed_line(runs)
    assert line.count("made by uvms") == 1 and "133 cached runs" in line and "132 made by" in line
    assert "..." in line and len(line) < 300 and "1 config.json is missing (ffffffffffffffff)" in line
