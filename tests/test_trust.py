"""Trust at the edges (issue 16): a folder uvms writes into holds only what uvms wrote there, the
cheap checks come first and nothing ends in a traceback, nothing is accepted that the user did
not mean, and the exit statuses are those of docs/conventions.md (0 success, 1 a run that failed,
2 a usage error, 130 interrupted).

Written as a user meets each category: the command line through subprocesses (``python -m
uvms``), the API through the API. Short simulations only (0.5-2 s simulated)."""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

RUN = ["run", "--strategy", "coupled", "--goal", "2", "0", "-2", "--stiffness", "1e4", "--force", "50"]


def cli(*args, env=None, timeout=600):
    """``python -m uvms ARGS`` as a user runs it: (exit status, stdout, stderr)."""
    p = subprocess.run(
        [sys.executable, "-m", "uvms", *map(str, args)],
        capture_output=True,
        text=True,
        env=None if env is None else {**os.environ, **env},
        timeout=timeout,
    )
    return p.returncode, p.stdout, p.stderr


def one_line(rc, err, status, *words):
    """Exit ``status`` with exactly one line on stderr holding ``words``, no traceback."""
    lines = [ln for ln in err.splitlines() if ln.strip() and "%|" not in ln]  # progress bars aside
    assert rc == status, err
    assert len(lines) == 1 and "Traceback" not in err, err
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


def snapshot(folder: Path) -> dict:
    """Every file under ``folder`` with its sha256 and mtime: "left as it was" made exact (uvms's
    lock file aside: taking the lock is what a command does first)."""
    return {
        p.relative_to(folder).as_posix(): (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns)
        for p in sorted(folder.rglob("*"))
        if p.is_file() and p.name != ".uvms.lock"
    }


def users_files(folder: Path) -> None:
    (folder / "notes.txt").write_text("my notes\n")
    (folder / "analysis").mkdir()
    (folder / "analysis" / "fit.py").write_text("print('mine')\n")


def slow_controller(tmp_path: Path) -> str:
    """A function controller that commands nothing and takes 0.05 s per tick (``PAUSE`` in the
    environment: another pause), so that a run lasts long enough to be interrupted or raced."""
    mod = tmp_path / "slow_ctrl.py"
    mod.write_text(
        "import os, time\nimport numpy as np\nPAUSE = float(os.environ.get('PAUSE', '0.05'))\n"
        "def slow(meas):\n    time.sleep(PAUSE)\n    return np.zeros(len(meas.v))\n"
    )
    return f"{mod}:slow"


def wait_for_run(p, folder: Path, timeout=300):
    """Until the run in process ``p`` writes into ``folder`` (its hidden working folder exists)."""
    deadline = time.monotonic() + timeout
    while not (folder.is_dir() and any(d.name.startswith(".uvms.tmp.") for d in folder.iterdir())):
        assert p.poll() is None and time.monotonic() < deadline, p.communicate()
        time.sleep(0.05)


# ====================================================================== 1. the user's files
def test_rerun_replaces_only_the_files_its_run_recorded(tmp_path):
    out = tmp_path / "run"
    rc, _, err = cli(*RUN, "--duration", "1", "--out", out, "--plots")
    assert rc == 1 and "Traceback" not in err  # 1 s: no contact, a failed run (exit 1)
    assert len(list(out.glob("*.png"))) == 6
    users_files(out)
    mine = {k: v for k, v in snapshot(out).items() if k in ("notes.txt", "analysis/fit.py")}

    rc, stdout, err = cli(*RUN, "--duration", "1", "--out", out)  # the same configuration, no figures
    assert rc == 1 and "replacing its files" in err, err
    assert not list(out.glob("*.png"))  # the earlier run's figures: its files, removed
    assert {k: v for k, v in snapshot(out).items() if k in mine} == mine  # the user's: untouched
    recorded = set(json.loads((out / "run.json").read_text())["files"])
    assert recorded == {"summary.json", "config.json", "timeseries.csv", "animation.html"}
    assert f"wrote {len(recorded) + 1} files to {out}" in stdout  # run.json counted

    rc, _, err = cli(*RUN[:-2], "--force", "40", "--duration", "1", "--out", out)
    one_line(rc, err, 2, "--out", "another", "--overwrite")
    rc, _, err = cli(*RUN[:-2], "--force", "40", "--duration", "1", "--out", out, "--overwrite")
    assert rc == 1, err
    assert json.loads((out / "config.json").read_text())["force_des"] == 40.0
    assert {k: v for k, v in snapshot(out).items() if k in mine} == mine


def test_a_folder_of_the_users_or_of_another_command_is_refused(tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    users_files(mine)
    before = snapshot(mine)
    for cmd in (RUN + ["--duration", "0.5"], ["demo", "--duration", "0.5"], ["reproduce", "--quick"]):
        rc, _, err = cli(*cmd, "--out", mine)
        one_line(rc, err, 2, "--out", "not a uvms output folder")
        assert snapshot(mine) == before
    spec = tmp_path / "s.yaml"
    spec.write_text("name: s\nrunner: settle\nbase: {duration: 0.5}\n")
    rc, _, err = cli("sweep", spec, "--out", mine, "--workers", "1")
    one_line(rc, err, 2, "--out", "not a sweep folder")
    assert snapshot(mine) == before
    run = tmp_path / "run"
    assert cli(*RUN, "--duration", "0.5", "--out", run)[0] == 1
    before = snapshot(run)
    for cmd in (["demo", "--duration", "0.5"], ["reproduce", "--quick"]):
        rc, _, err = cli(*cmd, "--out", run)
        one_line(rc, err, 2, "--out", "another command", "--overwrite")
        assert snapshot(run) == before


def test_demo_rerun_and_other_duration(tmp_path):
    out = tmp_path / "settle"
    rc, stdout, err = cli("demo", "--duration", "0.5", "--out", out)
    assert rc == 0, err
    users_files(out)
    rc, stdout, err = cli("demo", "--duration", "0.5", "--out", out)
    assert rc == 0 and "replacing its files" in stdout, stdout + err
    rc, _, err = cli("demo", "--duration", "0.7", "--out", out)  # another run: not without a flag
    one_line(rc, err, 2, "--out", "--overwrite")
    rc, _, err = cli("demo", "--duration", "0.7", "--out", out, "--overwrite")
    assert rc == 0, err
    assert {p.name for p in out.iterdir()} == {
        "settle.csv",
        "settle.png",
        "run.json",
        "notes.txt",
        "analysis",
        ".uvms.lock",
    }


def test_replay_rerun_keeps_the_users_files(tmp_path):
    """``uvms replay`` removed every other file of its folder on a rerun, without a word."""
    excerpt = Path(__file__).parent / "data" / "hinsdale" / "traj012-3"
    out = tmp_path / "replay"
    args = ["replay", excerpt, "--out", out, "--workers", "1", "--no-progress", "--no-animation"]
    rc, _, err = cli(*args)
    assert rc == 0, err
    users_files(out)
    mine = {k: v for k, v in snapshot(out).items() if k in ("notes.txt", "analysis/fit.py")}
    rc, _, err = cli(*args)
    assert rc == 0 and "replacing its files" in err, err
    assert {k: v for k, v in snapshot(out).items() if k in mine} == mine
    assert (out / "traj012-3.csv").is_file() and (out / "report.md").is_file()


def test_two_processes_into_one_folder(tmp_path):
    """The second process gets one line and exit 2; the first one's run is complete."""
    out = tmp_path / "run"
    first = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "uvms",
            *RUN,
            "--duration",
            "20",
            "--controller",
            slow_controller(tmp_path),
            "--out",
            str(out),
            "--no-animation",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        wait_for_run(first, out)
        rc, _, err = cli(*RUN, "--duration", "0.5", "--out", out)
        one_line(rc, err, 2, "--out", "another uvms process is writing into this folder")
        _, err1 = first.communicate(timeout=300)
    finally:
        if first.poll() is None:
            first.kill()
    assert first.returncode in (0, 1) and "Traceback" not in err1, err1
    manifest = json.loads((out / "run.json").read_text())
    assert manifest["identity"]["controller"].endswith(":slow") and manifest["identity"]["config"]["duration"] == 20.0


def test_every_command_respects_the_lock(tmp_path):
    """While another process holds an output folder's lock, every command that writes into it
    says so in one line (exit 2) and leaves it as it was."""
    from uvms.files import FolderLock

    out = tmp_path / "busy"
    spec = tmp_path / "s.yaml"
    spec.write_text("name: s\nrunner: settle\nbase: {duration: 0.5}\n")
    excerpt = Path(__file__).parent / "data" / "hinsdale" / "traj012-3"
    held = FolderLock(out, "--out")
    try:
        for cmd in (
            RUN + ["--duration", "0.5"],
            ["demo", "--duration", "0.5"],
            ["reproduce", "--quick"],
            ["sweep", spec, "--workers", "1"],
            ["replay", excerpt, "--workers", "1"],
        ):
            rc, _, err = cli(*cmd, "--out", out)
            one_line(rc, err, 2, "--out", "another uvms process is writing into this folder")
            assert [p.name for p in out.iterdir()] == [".uvms.lock"], cmd
    finally:
        held.release()
    assert not out.exists()


@pytest.mark.parametrize("rerun", [False, True])
def test_ctrl_c_leaves_the_folder_as_it_was(tmp_path, rerun):
    out = tmp_path / "run"
    ctrl = slow_controller(tmp_path)
    args = [*RUN, "--duration", "20", "--controller", ctrl, "--out", str(out), "--no-animation"]
    if rerun:
        assert cli(*args, env={"PAUSE": "0"})[0] in (0, 1)
        users_files(out)
    before = snapshot(out) if rerun else None
    p = subprocess.Popen(
        [sys.executable, "-m", "uvms", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        wait_for_run(p, out)
        time.sleep(0.5)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=120)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130 and "interrupted" in err, err
    assert "100%" not in err  # the progress bar stops where the run stopped
    if rerun:
        assert snapshot(out) == before
        assert not [d for d in out.iterdir() if d.name.startswith(".uvms.tmp.")]
    else:
        assert not out.exists() and list(tmp_path.iterdir()) == [tmp_path / "slow_ctrl.py"]


def test_folder_lock_api(tmp_path):
    """The lock through the API: another process's FolderLock on a held folder is a ConfigError
    naming the argument; in this process it is re-entrant (a command and the library function it
    calls); released, a folder the lock made and nothing filled goes, a filled one stays."""
    from uvms.files import FolderLock

    other = (
        "import sys\nfrom uvms.errors import ConfigError\nfrom uvms.files import FolderLock\n"
        "try:\n    FolderLock(sys.argv[1], 'out_dir').release()\nexcept ConfigError as e:\n"
        "    print(e); sys.exit(2)\n"
    )
    a = FolderLock(tmp_path / "x", "out_dir")
    p = subprocess.run([sys.executable, "-c", other, str(tmp_path / "x")], capture_output=True, text=True)
    assert p.returncode == 2 and "out_dir" in p.stdout and "another uvms process" in p.stdout, p.stdout + p.stderr
    again = FolderLock(tmp_path / "x", "out_dir")  # re-entrant here
    assert again is a
    again.release()
    assert subprocess.run([sys.executable, "-c", other, str(tmp_path / "x")]).returncode == 2  # still held
    a.release()
    assert not (tmp_path / "x").exists()
    b = FolderLock(tmp_path / "x", "out_dir")
    (tmp_path / "x" / "kept.txt").write_text("1")
    b.release()
    assert (tmp_path / "x" / "kept.txt").exists()
    assert subprocess.run([sys.executable, "-c", other, str(tmp_path / "x")]).returncode == 0


def test_folder_lock_and_filelock_exclude_each_other(tmp_path):
    """The folder's lock (uvms.files.os_lock: fcntl.flock without importing filelock, on POSIX)
    and filelock's, which an older uvms takes: either held, the other is refused at once; both
    free again once released. A lock file unlinked by its releasing holder is not locked again."""
    from filelock import FileLock, Timeout

    from uvms.files import LockHeld, os_lock

    path = tmp_path / ".uvms.lock"
    theirs = FileLock(path, timeout=0)
    theirs.acquire()
    with pytest.raises(LockHeld):
        os_lock(path).acquire()
    theirs.release()
    mine = os_lock(path)
    mine.acquire()
    with pytest.raises(Timeout):
        FileLock(path, timeout=0).acquire()
    with pytest.raises(LockHeld):
        os_lock(path).acquire()
    path.unlink()  # as FolderLock.release does for a folder it made and left empty
    mine.release()
    again = os_lock(path)
    again.acquire()
    assert path.exists()
    again.release()
    theirs.acquire()
    theirs.release()


def test_bad_out_is_refused_before_anything_compiles_or_runs(tmp_path):
    """A wrong --out (a file, an empty string) and an impossible log size: one line, exit 2, and no
    compile notice nor simulation on the way (the compile notice would be printed before it)."""
    f = tmp_path / "file"
    f.write_text("x")
    for out, words in ((f, ["--out", "is a file"]), ("", ["--out", "empty"])):
        rc, _, err = cli(*RUN, "--duration", "0.5", "--out", out)
        one_line(rc, err, 2, *words)
    for cmd in (RUN, ["demo"]):
        rc, _, err = cli(*cmd, "--duration", "1e12", "--out", tmp_path / "big")
        one_line(rc, err, 2, "--duration", "GB", "free memory")
        assert not (tmp_path / "big").exists()


def test_user_controller_failures_are_failed_runs(tmp_path):
    mod = tmp_path / "bad_ctrl.py"
    mod.write_text(
        "import numpy as np\n"
        "def raises(meas):\n    if meas.t > 0.25:\n        raise RuntimeError('boom')\n    return np.zeros(len(meas.v))\n"
        "def shape(meas):\n    return np.zeros(3)\n"
        "def no_args():\n    return 0\n"
        "class BadLog:\n"
        "    def __init__(self, model, task):\n        self.nv = model.nv\n"
        "    def reset(self, meas):\n        pass\n"
        "    def __call__(self, meas):\n        return np.zeros(self.nv)\n"
        "    def log(self):\n        return {'e': 'high'}\n"
    )
    for name, words in (
        ("raises", ["raised", "RuntimeError: boom"]),
        ("shape", ["shape (3,)", "expected (12,)"]),
        ("no_args", ["calling it with a measurement raised", "TypeError"]),
        ("BadLog", ["log() value 'e'", "expected a number"]),
    ):
        out = tmp_path / name
        rc, stdout, err = cli(*RUN, "--duration", "0.5", "--controller", f"{mod}:{name}", "--out", out)
        assert rc == 1 and "Traceback" not in err, err
        line = [ln for ln in stdout.splitlines() if "FAILED" in ln]
        assert len(line) == 1 and all(w in line[0] for w in words) and "diverged" not in line[0], stdout
        s = json.loads((out / "summary.json").read_text())
        assert s["success"] is False and s["diverged"] is False and all(w in s["reason"] for w in words)


def test_no_feasible_posture_is_a_failed_run(tmp_path):
    """A very buoyant vehicle (3.4x its volume: ~1.4 kN up against 61 N of heave thrust): no posture
    holds any force. One line naming the reason and exit 1, not a traceback; nothing written."""
    import uvms.model

    data = Path(uvms.model.__file__).parent / "data"
    text = (data / "nessie_hdt.yaml").read_text()
    assert "volume: {value: 0.058637," in text and "\nurdf: nessie_hdt.urdf" in text
    model = tmp_path / "buoyant.yaml"
    model.write_text(
        text.replace("volume: {value: 0.058637,", "volume: {value: 0.2,").replace(
            "\nurdf: nessie_hdt.urdf", f"\nurdf: {data / 'nessie_hdt.urdf'}"
        )
    )
    rc, _, err = cli(*RUN, "--model", model, "--duration", "0.5", "--out", tmp_path / "r")
    one_line(rc, err, 1, "FAILED", "no posture holds any force")
    assert not (tmp_path / "r").exists()


def test_writing_where_the_user_may_not(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:  # root writes into a folder of mode 0500 anyway; /sys refuses everyone
        for target in ("/sys/x.urdf",) + ((ro / "x.urdf",) if os.geteuid() != 0 else ()):
            rc, _, err = cli("export-urdf", "nessie-hdt", "-o", target)
            one_line(rc, err, 2, "-o", str(target))
    finally:
        ro.chmod(0o700)


def test_sweep_store_whose_run_is_a_file(tmp_path):
    spec = tmp_path / "s.yaml"
    spec.write_text("name: s\nrunner: settle\nbase: {duration: 0.5}\ngrid: {duration: [0.5, 0.6]}\n")
    out = tmp_path / "sw"
    rc, _, err = cli("sweep", spec, "--out", out, "--workers", "1", "--no-progress")
    assert rc == 0, err
    key = sorted(d.name for d in (out / "runs").iterdir())[0]
    (out / "runs" / key / "summary.json").unlink()  # the run to be redone...
    for p in (out / "runs" / key).iterdir():
        p.unlink()
    (out / "runs" / key).rmdir()
    (out / "runs" / key).write_text("not a folder")  # ... is a file
    rc, _, err = cli("sweep", spec, "--out", out, "--workers", "1", "--no-progress")
    one_line(rc, err, 2, "--out", f"runs/{key} is a file")
    assert (out / "runs" / key).read_text() == "not a folder"


def test_animate_a_sweep_run_written_with_yaml_1_1_floats(tmp_path):
    """``stiffness: 1.0e4`` (YAML 1.1 reads it as a string) is a number: the sweep runs it, its
    config.json holds a number, and ``uvms animate`` of the run works."""
    spec = tmp_path / "s.yaml"
    spec.write_text(
        "name: s\nbase: {strategy: coupled, goal: [2.0, 0.0, -2.0], duration: 0.5, force_des: 50.0}\n"
        "grid: {stiffness: [1.0e4]}\n"
    )
    out = tmp_path / "sw"
    rc, _, err = cli("sweep", spec, "--out", out, "--workers", "1", "--no-progress")
    assert rc == 0 and "Traceback" not in err, err  # the run completed (a scenario's verdict is in its summary)
    (run,) = (out / "runs").iterdir()
    assert json.loads((run / "config.json").read_text())["stiffness"] == 1e4
    rc, _, err = cli("animate", run, "-o", tmp_path / "a.html")
    assert rc == 0 and (tmp_path / "a.html").stat().st_size > 0, err


# ====================================================================== 3. strictly typed values
@pytest.mark.parametrize(
    "text, words",
    [
        ("force_des: true\n", ["force_des", "expected a number", "true"]),
        ("force_des: '50'\n", ["force_des", "expected a number", "without quotes"]),
        ("thruster_lag: 'yes'\n", ["thruster_lag", "expected true or false"]),
        ("gains: {smc: {k: [50.0, .nan, 130.0]}}\n", ["gains.smc.k.1", "finite"]),
        ("", ["empty"]),
        ("# only a comment\n", ["empty"]),
    ],
)
def test_scenario_values_are_strictly_typed(tmp_path, text, words):
    cfg = tmp_path / "s.yaml"
    cfg.write_text(
        "strategy: coupled\nstiffness: 1.0e4\nduration: 0.5\n" + text
        if text.strip() and not text.startswith("#")
        else text
    )
    rc, _, err = cli("run", "--config", cfg, "--out", tmp_path / "r")
    line = one_line(rc, err, 2, "--config", *words)
    assert "np.float64" not in line and "Input should be" not in line
    assert not (tmp_path / "r").exists()


def test_empty_names_and_files_are_usage_errors(tmp_path):
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    excerpt = Path(__file__).parent / "data" / "hinsdale" / "traj012-3"
    for args, words in (
        (["sweep", "", "--out", tmp_path / "s"], ["SPEC", "empty string"]),
        (["sweep", empty, "--out", tmp_path / "s"], ["empty.yaml", "empty"]),
        ([*RUN, "--config", "", "--out", tmp_path / "r"], ["--config", "empty string"]),
        (["replay", excerpt, "--out", ""], ["--out", "empty string"]),
        (["demo", "--out", ""], ["--out", "empty string"]),
        (["reproduce", "--quick", "--out", ""], ["--out", "empty string"]),
        (["export-urdf", "-o", ""], ["-o", "empty string"]),
    ):
        rc, _, err = cli(*args)
        one_line(rc, err, 2, *words)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty.yaml"]


def test_api_refuses_what_the_user_did_not_mean():
    from uvms.errors import ConfigError
    from uvms.scenario import parse_config

    for bad, words in (
        ({"force_des": True}, "force_des"),
        ({"force_des": "50"}, "force_des"),
        ({"thruster_lag": "yes"}, "thruster_lag"),
        ({"gains": {"smc": {"rho2": float("nan")}}}, "gains.smc.rho2"),
    ):
        with pytest.raises(ConfigError, match=words):
            parse_config(bad)
    assert parse_config({"stiffness": 100000, "goal": [2, 0, -2]}) == parse_config(
        {"stiffness": 1e5, "goal": (2.0, 0.0, -2.0)}
    )


def test_one_number_written_two_ways_is_one_run(tmp_path):
    from uvms.experiments.sweep import expand, load_spec, run_key, yaml_loader

    for text in ("1.0e5", "1e5", "100000.0", "100000", "1.0E+5", ".1e6"):
        assert yaml.load(f"x: {text}", Loader=yaml_loader())["x"] == 1e5
    keys = set()
    for text in ("1.0e5", "100000.0", "100000"):
        spec = tmp_path / f"s{len(keys)}.yaml"
        spec.write_text(f"name: s\nbase: {{strategy: coupled, duration: 0.5}}\ngrid: {{stiffness: [{text}]}}\n")
        keys |= {run_key(c) for c in expand(load_spec(spec))}
    assert len(keys) == 1


def test_times_print_as_times():
    from uvms.files import seconds

    assert seconds(55.300000000000004) == "55.3 s" and seconds(0.125) == "0.125 s" and seconds(None) == "n/a"
    assert seconds(2.0) == "2 s"


# ====================================================================== 6. words that match the code
#: the layers of the package, top to bottom (docs/design/architecture.md); the leaves
#: (errors, extras, files, lazy, rotations, validate) and the package's own __init__ (uvms.__version__) sit outside
LAYERS = {
    "cli": 10,
    "bench": 9,
    "benchmark": 9,
    "demo": 8,
    "experiments": 8,
    "policies": 8,
    "envs": 7,
    "viz": 6,
    "scenario": 5,
    "episode": 4,
    "sensing": 4,
    "control": 3,
    "sim": 3,
    "model": 2,
    "recordings": 2,
    "dynamics": 1,
}
LEAVES = {"errors", "extras", "files", "lazy", "rotations", "validate"}


def test_imports_point_one_way():
    """Every import between the package's parts, lazy ones inside functions too, points down the
    layers: a real edge that points up (or sideways between two parts) fails, naming the file."""
    import ast

    src = Path(__file__).parent.parent / "src" / "uvms"
    up = []
    for f in sorted(src.rglob("*.py")):
        part = f.relative_to(src).parts[0].removesuffix(".py")
        if part not in LAYERS:
            continue
        for node in ast.walk(ast.parse(f.read_text())):
            names = (
                [a.name for a in node.names]
                if isinstance(node, ast.Import)
                else [node.module]
                if isinstance(node, ast.ImportFrom) and node.module and node.level == 0
                else []
            )
            for name in names:
                bits = name.split(".")
                if bits[0] != "uvms" or len(bits) < 2 or bits[1] in LEAVES or bits[1] == part:
                    continue
                if bits[1] in LAYERS and LAYERS[bits[1]] >= LAYERS[part]:
                    up.append(f"{f.relative_to(src)}:{node.lineno} imports {name}")
    assert up == [], up


def test_the_packages_type_checking_names_are_its_lazy_names():
    """``uvms``'s names for the type checker (its ``if TYPE_CHECKING:`` imports) are the names
    ``__getattr__`` imports on first use, each from the same module, and each is the object it gives."""
    import ast
    import importlib

    import uvms

    tree = ast.parse((Path(uvms.__file__)).read_text())
    block = next(n for n in tree.body if isinstance(n, ast.If) and getattr(n.test, "id", "") == "TYPE_CHECKING")
    checked = {a.name: n.module for n in block.body if isinstance(n, ast.ImportFrom) for a in n.names}
    assert checked == uvms._WHERE
    for name, mod in checked.items():
        assert getattr(uvms, name) is getattr(importlib.import_module(mod), name), name
    assert "TYPE_CHECKING" not in dir(uvms)


def test_dynamics_take_a_model_without_importing_it():
    """The public dynamics functions name a wrong ``model`` argument (they ask the object, they do
    not import uvms.model), and a real model's answer is unchanged."""
    import numpy as np

    import uvms

    model = uvms.load_model("nessie-hdt")
    data = model.create_data()
    q, v = model.neutral(), np.zeros(model.nv)
    with pytest.raises(TypeError, match="model: expected a uvms Model"):
        uvms.forward_dynamics(object(), data, q, v, v)
    a = uvms.forward_dynamics(model, data, q, v, v)
    tau = uvms.inverse_dynamics(model, data, q, v, a)
    np.testing.assert_allclose(tau, v, atol=1e-9)  # the inverse of the forward dynamics


def test_an_interrupted_first_run_resumes_where_its_cache_is_kept(tmp_path):
    """A command that keeps a cache in its folder (a sweep store), interrupted before its first
    manifest, leaves the folder holding only that cache: the same command resumes there (the
    docs' promise for ``uvms benchmark`` and ``uvms reproduce``), and anything else beside the
    cache still makes the folder foreign."""
    from uvms.errors import ConfigError
    from uvms.files import RunFolder

    out = tmp_path / "out"
    identity = {"command": "x", "n": 1}
    first = RunFolder(out, identity, in_place=True, keep="store")
    (out / "store").mkdir()
    (out / "store" / "sweep.json").write_text("{}")
    first.discard()  # Ctrl-C: no manifest was written
    again = RunFolder(out, identity, in_place=True, keep="store")  # resumes
    (out / "result.csv").write_text("a\n1\n")
    again.commit()
    assert (out / "run.json").is_file() and (out / "store" / "sweep.json").is_file()

    other = tmp_path / "other"
    (other / "store").mkdir(parents=True)
    (other / "store" / "sweep.json").write_text("{}")
    (other / "notes.txt").write_text("mine")
    with pytest.raises(ConfigError, match="not a uvms output folder"):
        RunFolder(other, identity, in_place=True, keep="store")
    bare = tmp_path / "bare"
    (bare / "store").mkdir(parents=True)
    (bare / "store" / "data.bin").write_text("x")  # a folder named like the cache, not a store
    with pytest.raises(ConfigError, match="not a uvms output folder"):
        RunFolder(bare, identity, in_place=True, keep="store")
    without_keep = tmp_path / "nokeep"
    (without_keep / "store").mkdir(parents=True)
    (without_keep / "store" / "sweep.json").write_text("{}")
    with pytest.raises(ConfigError, match="not a uvms output folder"):
        RunFolder(without_keep, identity, in_place=True)
