"""``uvms benchmark``: the held-out cases are used by nothing else, a shortened protocol's table is
reproducible bit for bit and matches the committed table's runs, and the command's errors are one
line with exit status 2."""

from __future__ import annotations

import csv
import dataclasses
import json
import re
from pathlib import Path

import pytest
import yaml

from uvms import benchmark as B
from uvms.cli import main

ROOT = Path(__file__).resolve().parents[1]
COMMITTED = ROOT / "docs" / "results" / "benchmark" / "results.csv"


def _walk(x, key=None):
    """Every (key, value) pair of a nested YAML/JSON value, lists' elements under their list's key."""
    if isinstance(x, dict):
        for k, v in x.items():
            yield k, v
            yield from _walk(v, k)
    elif isinstance(x, (list, tuple)):
        for v in x:
            yield from _walk(v, key)


def _used(data) -> tuple[set, set]:
    """The goals (3-vectors under a key naming a goal) and the seeds (whole numbers under a key
    naming a seed) of a configuration."""
    goals, seeds = set(), set()
    for k, v in _walk(data):
        if isinstance(k, str) and "goal" in k and isinstance(v, (list, tuple)) and len(v) == 3:
            goals.add(tuple(float(x) for x in v))
        if isinstance(k, str) and "seed" in k and isinstance(v, int) and not isinstance(v, bool):
            seeds.add(v)
    return goals, seeds


def _yaml_blocks(text: str) -> list:
    return [yaml.safe_load(b) for b in re.findall(r"```yaml\n(.*?)```", text, re.S)]


def test_held_out_cases_are_used_by_no_example_or_tuning_default():
    """No example (examples/*.yaml, the scripts' text), no tuning default (the scenario's and the
    tuning specification's defaults, the specifications of docs/tuning.md and uvms.experiments.tune's
    docstring) uses a held-out goal, sensor seed, Reach offset or recording."""
    from uvms.experiments import tune
    from uvms.scenario import ScenarioConfig

    held_goals = {tuple(map(float, g)) for g in B.HELD_OUT_GOALS}
    held_seeds = set(B.HELD_OUT_SENSOR_SEEDS) | {B.SEA_STATE["seed"]}
    sources = [yaml.safe_load(p.read_text()) for p in sorted((ROOT / "examples").glob("*.yaml"))]
    assert len(sources) >= 4  # the scenario, the sweep and both tuning examples
    sources += _yaml_blocks((ROOT / "docs" / "tuning.md").read_text())
    block = (tune.__doc__ or "").split("::", 1)[1].split("\n\n")[1]  # the indented specification
    sources.append(yaml.safe_load(block))
    assert sources[-1]["name"]
    sources.append(ScenarioConfig().model_dump(mode="json"))
    sources.append({k: f.default for k, f in tune.TuneSpec.model_fields.items() if not f.is_required()})
    for data in sources:
        goals, seeds = _used(data)
        assert not goals & held_goals, goals & held_goals
        assert not seeds & held_seeds, seeds & held_seeds
    cfg = ScenarioConfig()
    assert tuple(cfg.goal) not in held_goals and cfg.sensor_seed not in held_seeds
    # the scripts (the CMA-ES and PPO examples train on their own recordings and seeds)
    for p in sorted((ROOT / "examples").glob("*.py")):
        text = p.read_text()
        for r in B.HELD_OUT_RECORDINGS:
            assert r not in text, (p.name, r)
        for s in held_seeds:
            assert not re.search(rf"\b{s}\b", text), (p.name, s)
    from uvms.envs.tasks import Reach

    assert tuple(Reach().offset) not in {tuple(o) for o in B.HELD_OUT_REACH_OFFSETS}
    # the committed PPO policy: trained on Reach's default offset with drawn goals, evaluated on
    # seeds of its own
    trained = json.loads((ROOT / B.PPO_POLICY).read_text())
    assert "offset" not in trained["task"] and "goal_W" not in trained["task"]
    assert not set(trained["eval_seeds"]) & held_seeds and trained["seed"] not in held_seeds


def test_ppo_baseline_runs_the_committed_policy():
    """The ``ppo (example)`` row: the committed policy on the quick Reach case (nessie-hdt, 30 s),
    its actions within the action space, the run's metrics and sha256."""
    protocol, entries, configs = _tiny(("ppo (example)",))
    assert [(c["task"], c["kind"]) for c in configs] == [("reach", "policy")]
    summary, ts = B.run_case(configs[0])
    assert len(summary["sha256"]) == 64 and summary["final_distance_m"] >= 0 and len(ts) > 10
    assert summary == B.run_case(configs[0])[0]  # numpy's policy: the same run again
    missing = [e for e in B.baseline_entries(root=ROOT / "no-checkout") if e.name == "ppo (example)"]
    assert missing[0].unavailable.startswith("not available")


def _tiny(entries=("coupled",)):
    protocol = dataclasses.replace(B.QUICK, name="quick", tasks=("reach",))
    chosen = [e for e in B.baseline_entries() if e.name in entries]
    return protocol, chosen, B.case_configs(protocol, chosen, None)


def test_shortened_protocol_is_bit_reproducible_and_matches_the_committed_table():
    """The Reach case of the quick protocol, run twice: the same run sha256 and the same
    results.csv bytes; and the sha256 the committed table records for that row."""
    protocol, entries, configs = _tiny()
    assert [c["task"] for c in configs] == ["reach"]
    tables = []
    for _ in range(2):
        summary, ts = B.run_case(configs[0])
        assert ts is not None and len(ts) > 10  # (Reach ends at its success)
        rec = {**summary, "status": "ok", "wall_time_s": 1.0}
        rows, timing = B.results_table(protocol, entries, configs, [rec], None)
        assert timing[0]["budget_s"] == B.TASKS["reach"].budget_s
        tables.append((summary["sha256"], rows))
    assert tables[0] == tables[1]
    sha, rows = tables[0]
    assert len(sha) == 64 and rows[0]["sha256"] == sha and rows[0]["success"] in ("0/1", "1/1")
    if not COMMITTED.exists():
        pytest.fail(f"{COMMITTED} is missing: regenerate it (docs/benchmark.md)")
    committed = {(r["task"], r["track"], r["entry"]): r for r in csv.DictReader(COMMITTED.open())}
    row = committed[("reach", "nominal", "coupled")]
    assert row["sha256"] == sha
    assert row["success"] == rows[0]["success"]
    assert float(row["final_distance_m"]) == pytest.approx(rows[0]["final_distance_m"], rel=1e-5)


def test_unavailable_baselines_are_rows_that_say_why():
    """A baseline that cannot run is a row with its reason (tuned gains without a best.yaml,
    contact-aided navigation before the scenario accepts its key), never left out."""
    protocol, entries, configs = _tiny(("coupled tuned", "coupled contact-nav"))
    rows, _ = B.results_table(protocol, entries, configs, [None] * len(configs), None)
    by = {r["entry"]: r["status"] for r in rows}
    assert by["coupled tuned"].startswith("not available")
    assert by["coupled contact-nav"].startswith("not available") != B.contact_navigation_available()


def cli(capsys, *args):
    rc = main([str(a) for a in args])
    return rc, capsys.readouterr()


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--entry", "no_such_module_xyz:Ctrl"], "--entry no_such_module_xyz:Ctrl: cannot import"),
        (["--entry", "missing/file.py:Ctrl"], "no such file"),
        (["--entry", "missing.yaml"], "no such model file"),
        (["--entry", "uvms:no_such_name"], "has no attribute"),
        (["--data", "no/such/folder"], "--data no/such/folder: not a folder"),
        (["--no-baselines"], "give at least one --entry"),
    ],
)
def test_errors_are_one_line_exit_2(capsys, tmp_path, args, needle):
    rc, out = cli(capsys, "benchmark", "--quick", "--out", tmp_path / "out", *args)
    assert rc == 2
    err = out.err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("uvms: error:") and needle in err[0], out.err
    assert not (tmp_path / "out").exists()


def test_output_folder_rules(capsys, tmp_path):
    """An output that is an input (the --data folder, an --entry's file) and a folder that is not
    uvms's are refused before any work."""
    data = tmp_path / "data"
    data.mkdir()
    rc, out = cli(capsys, "benchmark", "--quick", "--data", data, "--out", data)
    assert rc == 2 and "an output never replaces an input" in out.err and len(out.err.strip().splitlines()) == 1
    entry = tmp_path / "mine.py"
    entry.write_text("def ctrl(meas):\n    return None\n")
    rc, out = cli(capsys, "benchmark", "--quick", "--no-baselines", "--entry", f"{entry}:ctrl", "--out", entry)
    assert rc == 2 and out.err.startswith("uvms: error:") and len(out.err.strip().splitlines()) == 1
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    rc, out = cli(capsys, "benchmark", "--quick", "--out", foreign)
    assert rc == 2 and len(out.err.strip().splitlines()) == 1
    assert sorted(p.name for p in foreign.iterdir()) == ["notes.txt"]


def test_an_output_folder_of_other_entries_is_refused_without_overwrite(capsys, tmp_path):
    """A benchmark folder is reused by the same command, refused (one line, exit 2, untouched) for
    other entries, replaced with --overwrite. (Model-file entries without --data: no run.)"""
    from uvms.model import DEFAULT_MODEL, builtin_models

    model_dir = Path(B.__file__).parent / "model" / "data"
    files = [model_dir / f for f in builtin_models().values()]
    out = tmp_path / "bench"
    first = ["benchmark", "--quick", "--no-baselines", "--entry", files[0], "--out", out]
    rc, res = cli(capsys, *first)
    assert rc == 0, res.err
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert {r["task"] for r in rows} == set(B.QUICK.tasks) and all(r["runs"] == "0" for r in rows)
    assert any("not available" in r["status"] for r in rows if r["task"] == "replay")
    assert "--data" in (out / "results.md").read_text()
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file() and p.name != ".uvms.lock"}
    assert cli(capsys, *first)[0] == 0  # the same command: a rerun
    other = ["benchmark", "--quick", "--no-baselines", "--entry", files[-1], "--out", out]
    rc, res = cli(capsys, *other)
    assert rc == 2 and len(res.err.strip().splitlines()) == 1 and "--overwrite" in res.err, res.err
    after = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file() and p.name != ".uvms.lock"}
    assert after == before
    assert cli(capsys, *other, "--overwrite")[0] == 0
    assert DEFAULT_MODEL in builtin_models()


def test_a_controller_and_a_policy_entry_run_on_the_episode_and_the_environment(tmp_path):
    """Your entries: a function f(meas) -> tau on the scenario's episode (nominal sensing), a policy
    NAME(env) on the task's environment; each run has its metrics and its time series' sha256."""
    mod = tmp_path / "entries.py"
    mod.write_text(
        "import numpy as np\n\n"
        "def still(meas):\n    return np.zeros(len(meas.v))\n\n"
        "def zero_policy(env):\n    return lambda obs: np.zeros(env.action_space.shape)\n"
    )
    entries = [B.user_entry(f"{mod}:still"), B.user_entry(f"{mod}:zero_policy")]
    assert [e.kind for e in entries] == ["controller", "policy"]
    protocol = dataclasses.replace(B.QUICK, tasks=("reach", "push-hull"))
    configs = B.case_configs(protocol, entries, None)
    assert [(c["task"], c["entry"]) for c in configs] == [
        ("reach", "still"),
        ("reach", "zero_policy"),
        ("push-hull", "still"),
    ]
    shas = []
    for c in configs[:2]:
        summary, ts = B.run_case(c)
        assert summary["success"] is False and summary["final_distance_m"] > 0.05  # nothing moves toward the goal
        assert len(ts) >= 300 and len(summary["sha256"]) == 64  # 30 s at 10 Hz
        shas.append(summary["sha256"])
    assert shas[0] != shas[1]  # the episode sees the sensors' estimate, the environment the truth
    rows, _ = B.results_table(protocol, entries, configs, [None] * 3, None)
    status = {(r["task"], r["entry"]): r["status"] for r in rows}
    assert status[("push-hull", "zero_policy")].startswith("n/a")
    assert status[("reach", "still")].startswith("error")  # no record of the run: the row says so


def test_quick_command_on_one_entry_is_bit_reproducible(capsys, tmp_path):
    """``uvms benchmark --quick`` through the sweep engine on a shortened protocol (one entry
    limited to Reach by its ``benchmark_tasks``), into two folders: the same results.csv and
    results.md bytes; the same command again into a folder it wrote is a rerun, the same table."""
    mod = tmp_path / "still.py"
    mod.write_text(
        "import numpy as np\n\n"
        "def still(meas):\n    return np.zeros(len(meas.v))\n\n"
        "still.benchmark_tasks = ('reach',)\n"
    )
    outs = [tmp_path / "a", tmp_path / "b"]
    for out in outs:
        args = ["benchmark", "--quick", "--no-baselines", "--entry", f"{mod}:still", "--out", out, "--no-progress"]
        rc, res = cli(capsys, *args, "--workers", "1")
        assert rc == 0, res.err
        assert "1 run," in res.out
    a, b = ([(o / f).read_bytes() for f in ("results.csv", "results.md")] for o in outs)
    assert a == b
    rows = {(r["task"], r["entry"]): r for r in csv.DictReader((outs[0] / "results.csv").open())}
    row = rows[("reach", "still")]
    assert row["status"] == "ok" and row["success"] == "0/1" and len(row["sha256"]) == 64
    assert row["seeds"] == str(B.HELD_OUT_SENSOR_SEEDS[0])
    assert rows[("push-stiff", "still")]["status"] == "n/a: the entry is for reach"
    timing = list(csv.DictReader((outs[0] / "timing.csv").open()))
    assert [t["over_budget"] for t in timing] == ["False"]
    rc, res = cli(capsys, *args, "--workers", "1")  # the same command again, into b
    assert rc == 0 and (outs[1] / "results.csv").read_bytes() == a[0]
