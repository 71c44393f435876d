"""``uvms tune``: the study is stored and resumes, its specification errors are one line, its
best gains are a scenario file, the pruner stops a trial at its first failed scenario."""

from __future__ import annotations

import json
import sys

import pytest

pytest.importorskip("optuna")

from uvms.cli import main  # noqa: E402

# 2 gains, 2 scenarios, very short runs (a fraction of a second each): nothing here is judged
# on its control quality, only on what the study stores
TINY = """\
name: tiny
seed: 3
strategy: coupled
base: {duration: 12.0, trajectory_time: 5.0}
gains:
  gains.smc.c2.0: {low: 0.05, high: 5.0, log: true}
  gains.smc.c1.0: {low: 3.0, high: 40.0}
training:
  - {goal: [2.0, 0.0, -2.0], stiffness: 1.0e5}
  - {goal: [2.0, 0.0, -1.5], stiffness: 1.0e4}
held_out:
  - {goal: [2.5, 0.0, -2.0], stiffness: 1.0e5}
trials: 6
startup_trials: 3
prune: PRUNE
sensitivity: {factors: [0.5, 2.0]}
"""


def cli(capsys, *args):
    try:
        rc = main([str(a) for a in args])
    except SystemExit as exc:  # argparse
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err


def one_line_error(rc, err, *words):
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2, err
    assert len(lines) == 1 and lines[0].startswith("uvms: error: "), err
    for w in words:
        assert w in lines[0], (w, lines[0])


def spec_file(tmp_path, prune="diverged", name="tiny.yaml", text=None):
    p = tmp_path / name
    p.write_text(text if text is not None else TINY.replace("PRUNE", prune))
    return p


def stored_trials(out):
    """The trials of the study in ``out/study`` as the journal holds them."""
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    from uvms.experiments.tune import JOURNAL, STUDY_DIR

    storage = JournalStorage(JournalFileBackend(str(out / STUDY_DIR / JOURNAL)))
    return optuna.load_study(study_name="uvms-tune", storage=storage).get_trials()


def fingerprint(t):
    return (t.number, t.state.name, dict(t.params), t.value, t.datetime_start, t.datetime_complete)


def test_tune_stores_its_trials_and_a_rerun_with_more_trials_continues(tmp_path, capsys):
    """3 trials, then the same command with --trials 6: the study holds 6 complete trials, the
    first 3 exactly as the first call stored them (not re-run: same start and end times), and
    the 6 are the trials of one uninterrupted call (same specification, same trials)."""
    spec = spec_file(tmp_path)
    out = tmp_path / "out"
    rc, _, err = cli(capsys, "tune", spec, "--out", out, "--trials", 3, "--no-progress")
    assert rc == 0, err
    first = [fingerprint(t) for t in stored_trials(out)]
    assert [f[1] for f in first] == ["COMPLETE"] * 3
    assert first[0][2] == {"gains.smc.c2.0": 0.5, "gains.smc.c1.0": 11.3}  # trial 0: the paper's gains

    rc, _, err = cli(capsys, "tune", spec, "--out", out, "--trials", 6, "--no-progress")
    assert rc == 0, err
    trials = stored_trials(out)
    assert [t.state.name for t in trials] == ["COMPLETE"] * 6
    assert [fingerprint(t) for t in trials[:3]] == first
    assert all(t.datetime_start > trials[2].datetime_complete for t in trials[3:])

    one = tmp_path / "one"
    rc, _, err = cli(capsys, "tune", spec, "--out", one, "--no-progress")  # the spec's trials: 6
    assert rc == 0, err
    assert [(t.params, t.value) for t in stored_trials(one)] == [(t.params, t.value) for t in trials]

    import pandas as pd

    table = pd.read_csv(out / "trials.csv")
    assert list(table["number"]) == list(range(6)) and set(table["state"]) == {"COMPLETE"}
    assert table["objective"].tolist() == pytest.approx([t.value for t in trials], rel=1e-12)
    assert table["gains.smc.c2.0"].tolist() == pytest.approx([t.params["gains.smc.c2.0"] for t in trials])
    best = min(trials, key=lambda t: t.value)
    assert table.loc[table["best"], "number"].tolist() == [best.number]
    report = (out / "report.md").read_text()
    for fig in ("history", "importances", "sensitivity"):
        assert f"figures/{fig}.png" in report and (out / "figures" / f"{fig}.png").stat().st_size > 1000
    manifest = json.loads((out / "run.json").read_text())
    assert {"trials.csv", "best.yaml", "report.md", "spec.yaml"} <= set(manifest["files"])
    assert not any(f.startswith("study/") for f in manifest["files"])  # the study is the cache, kept apart

    from uvms.experiments.sweep import run_key
    from uvms.experiments.tune import load_tune_spec, paper_configs, scenario_configs

    # the report's paper rows are trial 0's runs (cached, not run twice)
    tuned = load_tune_spec(spec)
    assert [run_key(c) for c in paper_configs(tuned)] == [run_key(c) for c in scenario_configs(tuned, trials[0].params)]


def test_an_interrupted_trial_is_run_again_on_resume(tmp_path, capsys):
    """A trial a killed process left running is marked failed, and the resumed study runs its
    gains again: the complete trials are those of an uninterrupted study."""
    from uvms.experiments.tune import STUDY_DIR, _distributions, load_tune_spec, open_study

    spec_path = spec_file(tmp_path)
    spec = load_tune_spec(spec_path)
    out = tmp_path / "out"
    assert cli(capsys, "tune", spec_path, "--out", out, "--trials", 2, "--no-progress")[0] == 0
    from uvms.experiments.tune import trial_sampler
    from uvms.files import read_manifest

    # what a process killed in trial 2 leaves: the trial asked, running, never told

    identity = read_manifest(out)["identity"]
    study = open_study(out / STUDY_DIR, spec, "tpe", identity)
    study.sampler = trial_sampler(spec, "tpe", 2)
    left = study.ask(_distributions(spec))
    assert study.get_trials()[-1].state.name == "RUNNING"

    assert cli(capsys, "tune", spec_path, "--out", out, "--trials", 4, "--no-progress")[0] == 0
    trials = stored_trials(out)
    assert [t.state.name for t in trials] == ["COMPLETE", "COMPLETE", "FAIL", "COMPLETE", "COMPLETE"]
    assert trials[3].params == left.params  # the interrupted trial's gains, run again

    rc, _, err = cli(capsys, "tune", spec_path, "--out", tmp_path / "one", "--trials", 4, "--no-progress")
    assert rc == 0, err
    done = [t for t in trials if t.state.name == "COMPLETE"]
    assert [t.params for t in stored_trials(tmp_path / "one")] == [t.params for t in done]


def test_ctrl_c_keeps_the_study_and_the_same_command_resumes(tmp_path, capsys):
    """Ctrl-C during trial 2 of a `uvms tune` process: exit 130, the finished trials kept (the
    interrupted one failed, or left running when the Ctrl-C fell as it was asked); the same
    command then ends with the complete trials of an uninterrupted study."""
    import os
    import signal
    import subprocess

    spec = spec_file(tmp_path, text=TINY.replace("PRUNE", "diverged").replace("duration: 12.0", "duration: 30.0"))
    out = tmp_path / "out"
    p = subprocess.Popen(
        [sys.executable, "-m", "uvms", "tune", str(spec), "--out", str(out)],
        stderr=subprocess.PIPE,
        text=True,
        env=os.environ.copy(),
    )
    try:
        for line in p.stderr:
            if line.startswith("uvms tune: trial 1 "):  # trial 2 has started: interrupt it
                p.send_signal(signal.SIGINT)
                break
        err = p.stderr.read()
        p.wait(timeout=120)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130 and "rerun the same command to resume" in err, err
    assert not (out / "run.json").exists() and not (out / "trials.csv").exists()
    states = [t.state.name for t in stored_trials(out)]
    assert states[:2] == ["COMPLETE", "COMPLETE"] and set(states[2:]) <= {"COMPLETE", "FAIL", "WAITING", "RUNNING"}, (
        states
    )

    assert cli(capsys, "tune", spec, "--out", out, "--no-progress")[0] == 0
    done = [t.params for t in stored_trials(out) if t.state.name == "COMPLETE"]
    assert cli(capsys, "tune", spec, "--out", tmp_path / "one", "--no-progress")[0] == 0
    assert done == [t.params for t in stored_trials(tmp_path / "one")]


def test_a_trial_is_pruned_at_its_first_failed_scenario(tmp_path, capsys):
    """prune: failed: the 12 s runs fail their criteria (contact too short to judge), so each
    trial stops after its first scenario: one intermediate value, and the second scenario
    never ran (its run is not in the store)."""
    from uvms.experiments.sweep import run_key
    from uvms.experiments.tune import STORE, STUDY_DIR, load_tune_spec, scenario_configs

    spec_path = spec_file(tmp_path, prune="failed")
    out = tmp_path / "out"
    rc, _, err = cli(capsys, "tune", spec_path, "--out", out, "--trials", 3, "--no-progress")
    assert rc == 0, err
    spec = load_tune_spec(spec_path)
    trials = stored_trials(out)
    assert [t.state.name for t in trials] == ["PRUNED"] * 3
    runs = out / STUDY_DIR / STORE / "runs"
    for t in trials:
        assert list(t.intermediate_values) == [0]
        first, second = scenario_configs(spec, t.params, "training")
        assert t.user_attrs["scenario_0"]["failed"] is True
        assert (runs / run_key(first) / "summary.json").is_file()
        if t.number > 0:  # trial 0's (the paper's) second scenario runs for the report
            assert not (runs / run_key(second)).exists()
    assert not (out / "best.yaml").exists()
    assert "No trial completed" in (out / "report.md").read_text()


def test_best_yaml_is_a_scenario_file_uvms_run_takes(tmp_path, capsys):
    """best.yaml loads as a scenario (the reader of uvms run --config) with the best trial's
    gains, and uvms run --config best.yaml runs it."""
    from uvms.experiments.sweep import load_yaml_mapping
    from uvms.scenario import parse_config

    spec_path = spec_file(tmp_path)
    out = tmp_path / "out"
    assert cli(capsys, "tune", spec_path, "--out", out, "--trials", 2, "--no-progress")[0] == 0
    best = min((t for t in stored_trials(out) if t.state.name == "COMPLETE"), key=lambda t: t.value)
    cfg = parse_config(load_yaml_mapping(out / "best.yaml", "--config"))
    assert cfg.strategy == "coupled" and cfg.duration == 12.0
    assert cfg.gains.smc.c2[0] == best.params["gains.smc.c2.0"]
    assert cfg.gains.smc.c1[0] == best.params["gains.smc.c1.0"]
    assert cfg.gains.smc.c2[1:] == (0.1, 0.6)  # the untuned components: the paper's
    rc, _, err = cli(
        capsys, "run", "--config", out / "best.yaml", "--duration", 0.5, "--out", tmp_path / "run", "--no-animation"
    )
    assert rc in (0, 1), err
    ran = json.loads((tmp_path / "run" / "config.json").read_text())
    assert ran["gains"]["smc"]["c2"][0] == best.params["gains.smc.c2.0"]


BAD = [
    ("seed: 3\n", "seed", "unknown key"),  # repeated below as an extra key
    ("colour: red\n", "colour", "unknown key"),
    ("gains:\n  smc.c2.0: {low: 0.1, high: 1.0}\n", "smc.c2.0", "path into the scenario's gains"),
    ("gains:\n  gains.smc.c2.0: {low: 1.0, high: 0.1}\n", "gains['gains.smc.c2.0']", "low < high"),
    ("gains:\n  gains.smc.c2.0: {low: 0.0, high: 1.0, log: true}\n", "gains['gains.smc.c2.0']", "0 < low"),
    ("gains:\n  gains.smc.c2.0: {low: '0.1', high: 1.0}\n", "low", "finite number"),
    ("gains:\n  gains.smc.nope: {low: 0.1, high: 1.0}\n", "gains.smc.nope", "unknown parameter"),
    ("gains:\n  gains.smc.c2.0: {low: 1.0, high: 2.0}\n", "gains['gains.smc.c2.0']", "start_from_paper"),
    ("training: []\n", "training", "non-empty list"),
    ("training:\n  - {stiffness: true}\n", "stiffness", "expected a number"),
    ("training:\n  - {strategy: decoupled}\n", "training", "top-level key 'strategy'"),
    ("objective: {force: -1.0}\n", "objective.force", "greater than or equal to 0"),
    ("prune: sometimes\n", "prune", "failed"),
]


@pytest.mark.parametrize("change,key,words", BAD, ids=[b[1] + ":" + b[2] for b in BAD])
def test_specification_errors_are_one_line(tmp_path, capsys, change, key, words):
    """A mistake in the specification: exit 2, one line naming the file and the key, and no
    output folder made."""
    import yaml

    data = yaml.safe_load(TINY.replace("PRUNE", "diverged"))
    if change == "seed: 3\n":
        data["seeds"] = 3
        key, words = "seeds", "unknown key"
    else:
        data.update(yaml.safe_load(change))
    text = yaml.safe_dump(data)
    spec = spec_file(tmp_path, text=text)
    rc, _, err = cli(capsys, "tune", spec, "--out", tmp_path / "out")
    one_line_error(rc, err, str(spec), key, words)
    assert not (tmp_path / "out").exists()


def test_another_specification_in_the_folder_is_refused_without_overwrite(tmp_path, capsys):
    """Another seed is another study: refused, or replaced with --overwrite. Another held-out set
    decides no trial: the study is kept and the report rescored."""
    spec = spec_file(tmp_path)
    out = tmp_path / "out"
    assert cli(capsys, "tune", spec, "--out", out, "--trials", 1, "--no-progress")[0] == 0
    before = [fingerprint(t) for t in stored_trials(out)]
    held = spec_file(
        tmp_path,
        name="held.yaml",
        text=TINY.replace("PRUNE", "diverged").replace("goal: [2.5, 0.0, -2.0]", "goal: [2.5, 0.5, -2.0]"),
    )
    rc, out_text, err = cli(capsys, "tune", held, "--out", out, "--trials", 1, "--no-progress")
    assert rc == 0, err
    assert [fingerprint(t) for t in stored_trials(out)] == before and "(0 run now)" in out_text
    assert "goal [2.5, 0.5, -2.0]" in (out / "report.md").read_text()
    other = spec_file(tmp_path, name="other.yaml", text=TINY.replace("PRUNE", "diverged").replace("seed: 3", "seed: 4"))
    rc, _, err = cli(capsys, "tune", other, "--out", out, "--trials", 1, "--no-progress")
    one_line_error(rc, err, "--out", "--overwrite")
    rc, _, err = cli(capsys, "tune", other, "--out", out, "--trials", 1, "--no-progress", "--overwrite")
    assert rc == 0, err
    assert len(stored_trials(out)) == 1  # a new study: the other one's trial is gone


def test_without_optuna_the_error_names_the_extra(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "optuna", None)  # import optuna -> ImportError
    rc, _, err = cli(capsys, "tune", spec_file(tmp_path), "--out", tmp_path / "out")
    one_line_error(rc, err, "optuna", "uvms[tune]")


def test_a_busy_or_wrong_output_folder_is_refused_before_any_run(tmp_path, capsys):
    """--out held by another uvms process, or a file: one line, exit 2, nothing written."""
    from uvms.files import FolderLock

    spec = spec_file(tmp_path)
    out = tmp_path / "busy"
    held = FolderLock(out, "--out")
    try:
        import subprocess

        p = subprocess.run(
            [sys.executable, "-m", "uvms", "tune", str(spec), "--out", str(out)], capture_output=True, text=True
        )
        one_line_error(p.returncode, p.stderr, "--out", "another uvms process is writing into this folder")
        assert [q.name for q in out.iterdir()] == [".uvms.lock"]
    finally:
        held.release()
    f = tmp_path / "file"
    f.write_text("x")
    rc, _, err = cli(capsys, "tune", spec, "--out", f)
    one_line_error(rc, err, "--out", "is a file")
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    rc, _, err = cli(capsys, "tune", spec, "--out", mine)
    one_line_error(rc, err, "--out", "not a uvms output folder")
    assert [q.name for q in mine.iterdir()] == ["notes.txt"]
