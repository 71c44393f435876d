"""What ``uvms run`` writes without pandas (issue 9, "a fast uvms run"): ``timeseries.csv`` from the
TimeSeries's arrays is byte for byte the file of ``TimeSeries.to_pandas()`` through the same writer; the
animation drawn from the arrays is the one ``uvms animate`` draws from the file read back; the
whole command imports neither pandas nor the optimisers (nor matplotlib, Pinocchio, MuJoCo,
Gymnasium, other subcommands) and its output is complete after its (quicker) exit;
a tool running the program keeps the usual exit. No timings are asserted."""

from __future__ import annotations

import json
import subprocess
import sys
import types

import numpy as np
import pandas as pd
import pytest

import uvms
import uvms.cli.run as run_cli
from uvms.cli import main
from uvms.cli.common import NOTICE, compile_notice
from uvms.files import verify_manifest, write_csv

RUN = ["run", "--strategy", "coupled", "--goal", "2", "0", "-2", "--stiffness", "1e5", "--force", "50"]


@pytest.fixture
def captured(monkeypatch):
    """The TimeSeries each ``uvms run`` in this process hands to write_run_files."""
    got = []
    orig = run_cli.write_run_files

    def spy(folder, cfg, result, *a, **k):
        got.append(result)
        return orig(folder, cfg, result, *a, **k)

    monkeypatch.setattr(run_cli, "write_run_files", spy)
    return got


def test_write_csv_of_arrays_is_the_dataframes_file(tmp_path):
    """Every dtype a TimeSeries's columns can have: NaN (an empty field, as pandas' null), Inf, -0,
    integers, booleans, float32 and strided views."""
    rng = np.random.default_rng(3)
    x = rng.normal(size=40) * 10.0 ** rng.integers(-12, 12, 40)
    x[[1, 5]] = np.nan
    x[2], x[3], x[4] = np.inf, -np.inf, -0.0
    cols = {
        "t": np.arange(40) * 0.1,
        "x": x,
        "i": np.arange(40),
        "b": x > 0,
        "f32": x.astype(np.float32),
        "view": np.arange(80.0)[::2],
        "u8": np.arange(40, dtype=np.uint8),
        "all_nan": np.full(40, np.nan),
    }
    a = write_csv(cols, tmp_path / "a.csv").read_bytes()
    assert a == write_csv(pd.DataFrame(cols), tmp_path / "b.csv").read_bytes()
    assert a.splitlines()[2].split(b",")[1] == b""  # the NaN of row 1
    with pytest.raises(ValueError, match="'m'"):
        write_csv({"m": np.zeros((3, 2))}, tmp_path / "c.csv")


def test_run_timeseries_and_animation_as_before(tmp_path, capsys, captured):
    """The CSV ``uvms run`` writes is the one of ``TimeSeries.to_pandas()`` (the writer's DataFrame
    path, what the command wrote before), it reads back bit for bit, and ``uvms animate`` of the
    folder (pandas reading that file) redraws the run's animation.html byte for byte."""
    from uvms.viz.animate import write_animation

    out = tmp_path / "run"
    assert main([*RUN, "--duration", "3", "--out", str(out)]) == 1  # no contact yet: a failed run
    capsys.readouterr()
    (res,) = captured
    df = res.to_pandas()
    csv = (out / "timeseries.csv").read_bytes()
    assert csv == write_csv(df, tmp_path / "df.csv").read_bytes()
    back = pd.read_csv(out / "timeseries.csv")
    assert list(back.columns) == list(df.columns) == list(res.columns())
    np.testing.assert_array_equal(back.to_numpy(dtype=float), df.to_numpy(dtype=float))
    again, _ = write_animation(out, tmp_path / "again.html")
    assert again.read_bytes() == (out / "animation.html").read_bytes()


def test_user_controller_run_nan_columns(tmp_path, capsys, captured):
    """A user controller's run has NaN reference columns: empty fields in the CSV, as before."""
    mod = tmp_path / "zero_ctrl.py"
    mod.write_text("import numpy as np\ndef zero(meas):\n    return np.zeros(12)\n")
    out = tmp_path / "run"
    rc = main([*RUN, "--duration", "2", "--controller", f"{mod}:zero", "--out", str(out)])
    capsys.readouterr()
    assert rc == 1
    (res,) = captured
    assert np.isnan(res.extra["ref_x"]).all()
    assert (out / "timeseries.csv").read_bytes() == write_csv(res.to_pandas(), tmp_path / "df.csv").read_bytes()


def test_run_imports_no_pandas_nor_optimisers(tmp_path):
    """The whole ``uvms run`` (default outputs: summary, config, CSV, animation) with its start-up
    optimisations cached loads neither pandas nor scipy.optimize nor matplotlib, and everything it
    printed and wrote is there after the process exited (its exit freezes the garbage collector)."""
    import os

    env = {**os.environ, "UVMS_CACHE_DIR": str(tmp_path / "cache")}
    env.pop("UVMS_NO_CACHE", None)
    out = tmp_path / "run"
    code = (
        "import sys\nfrom uvms.cli import main\n"
        f"rc = main({[*RUN, '--duration', '1', '--out', str(out)]!r})\n"
        "print('MODULES', sorted(m for m in ('pandas', 'scipy.optimize', 'matplotlib')"
        " if m in sys.modules))\n"
        "sys.exit(rc)\n"
    )
    first = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600)
    assert first.returncode == 1, first.stderr  # fills the cache (SciPy's optimisers ran)
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600)
    assert p.returncode == 1, p.stderr
    lines = p.stdout.splitlines()
    assert lines[-1] == "MODULES []", p.stdout + p.stderr
    assert lines[-2] == f"wrote 5 files to {out}", p.stdout  # the report, complete, after exit
    assert NOTICE not in p.stderr  # every kernel it calls loads from the cache (conftest compiled them)
    assert verify_manifest(out, uvms.__version__) == (True, "ok")
    assert json.loads((out / "summary.json").read_text())["duration_s"] == 1.0
    # the same through the console script, as a user runs it (python -m uvms)
    p = subprocess.run(
        [sys.executable, "-m", "uvms", *RUN, "--duration", "1", "--out", str(out), "--json"],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    assert p.returncode == 1, p.stderr
    assert json.loads(p.stdout)["duration_s"] == 1.0


def test_run_program_imports_only_what_its_outputs_use(tmp_path):
    """The ``uvms`` program's run, as a user runs it (:func:`uvms.cli.entry`), its drawing of the
    model kept from a first run: it imports none of the modules it does not use (plots, pandas,
    the optimisers, Pinocchio, MuJoCo, Gymnasium), other subcommands' modules neither;
    its light exit still runs an exit handler registered before it (here the one that reports
    the modules) and leaves with the run's status, its report complete."""
    import os

    env = {**os.environ, "UVMS_CACHE_DIR": str(tmp_path / "cache")}
    env.pop("UVMS_NO_CACHE", None)
    out = tmp_path / "run"
    unused = (
        "matplotlib",
        "pandas",
        "scipy.optimize",
        "pinocchio",
        "mujoco",
        "gymnasium",
        "uvms.cli.sweep",
        "uvms.cli.replay",
        "uvms.experiments.sweep",
    )
    code = (
        "import atexit, sys\n"
        f"atexit.register(lambda: print('MODULES', sorted(m for m in {unused!r} if m in sys.modules)))\n"
        f"sys.argv = ['uvms', *{[*RUN, '--duration', '1', '--out', str(out)]!r}]\n"
        "from uvms.cli import entry\nentry()\n"
    )
    for _ in range(2):  # the first fills the caches (optimisations, the drawing)
        p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600)
        assert p.returncode == 1, p.stderr  # 1 s makes no contact: a failed run
    lines = p.stdout.splitlines()
    assert lines[-2:] == [f"wrote 5 files to {out}", "MODULES []"], p.stdout + p.stderr
    assert verify_manifest(out, uvms.__version__) == (True, "ok")


def test_a_tool_running_the_program_gets_the_usual_exit(tmp_path):
    """Under a tool that runs ``uvms`` and acts after it (here ``python -m cProfile -o``, which
    writes its profile once the program has returned), the light exit is not taken: the run's
    folder is complete and the profile is written."""
    import pstats

    prof, out = tmp_path / "run.prof", tmp_path / "run"
    p = subprocess.run(
        [sys.executable, "-m", "cProfile", "-o", str(prof), "-m", "uvms", *RUN, "--duration", "1", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert p.returncode == 0, p.stderr  # cProfile's own status: it catches the program's SystemExit
    assert verify_manifest(out, uvms.__version__) == (True, "ok")
    assert pstats.Stats(str(prof)).total_calls > 0


def test_compile_notice_says_so_once_when_a_uvms_kernel_really_compiles(capsys):
    """The notice comes from numba's compile event: a kernel of a ``uvms.`` module compiling (a
    cache miss) prints it once per process; other modules' kernels and later compilations do not."""
    import numba

    from uvms.cli import common

    compile_notice()
    announcer = common._ANNOUNCER[0]
    said, announcer.said = announcer.said, False
    try:
        numba.njit(lambda x: x + 1)(1)  # not a uvms kernel
        assert NOTICE not in capsys.readouterr().err
        probe = types.ModuleType("uvms._notice_probe")
        exec("import numba\n@numba.njit\ndef twice(x):\n    return 2 * x\n", probe.__dict__)
        assert probe.twice(2) == 4 and probe.twice(2) == 4 and probe.twice(1.5) == 3.0  # two compilations
        assert capsys.readouterr().err.count(NOTICE) == 1
        compile_notice()  # registering again adds no second listener
        exec("import numba\n@numba.njit\ndef thrice(x):\n    return 3 * x\n", probe.__dict__)
        announcer.said = False
        probe.thrice(1)
        assert capsys.readouterr().err.count(NOTICE) == 1
    finally:
        announcer.said = said


def test_warm_up_runs_only_for_cold_dynamics_or_control_kernels(monkeypatch):
    """A module the warm-up does not compile (the tether's, never called by a run without one)
    left cold on disk does not start it: the warm-up (a 0.2 s simulation and the public functions,
    five kernels more loaded) runs only when a dynamics or control kernel is cold."""
    from uvms.cli import common

    ran = []
    monkeypatch.setattr(common, "warm_dynamics", lambda part="all": ran.append(part))
    monkeypatch.setattr(common, "_warm_stages", lambda strategy, stop: ran.append(strategy) or _Joined())
    monkeypatch.setattr(common, "_announce_compilation", lambda: None)
    monkeypatch.setattr(common, "cold_kernels", lambda: ["uvms.dynamics.tether.catenary"])
    assert compile_notice(warm=True, strategies=("coupled",)) is False and ran == []
    monkeypatch.setattr(common, "_ANNOUNCER", [types.SimpleNamespace(say=lambda: None)])
    monkeypatch.setattr(common, "cold_kernels", lambda: ["uvms.control.kernels.coupled_tick"])
    assert compile_notice(warm=True, strategies=("coupled",)) is True and ran == ["coupled", "all"]


class _Joined:
    def join(self):
        pass


def test_run_pauses_the_collector_while_it_starts_then_restores_it(tmp_path, capsys):
    """``uvms run`` starts with the garbage collector paused: no collection runs before what the
    start-up made is frozen (every collection sees more frozen objects than before the command),
    and when the command returns the collector is on and nothing it froze stays frozen."""
    import gc

    frozen = gc.get_freeze_count()
    seen = []

    def watch(phase, info):
        if phase == "start":
            seen.append(gc.get_freeze_count())

    from uvms.cli import build_parser

    args = build_parser("run").parse_args([*RUN, "--duration", "1", "--out", str(tmp_path / "run")])
    thresholds = gc.get_threshold()
    gc.set_threshold(100, 10, 10)  # collections every few hundred objects: some in any stretch of the run
    gc.collect()  # (none due before the command starts)
    gc.callbacks.append(watch)
    try:
        assert run_cli.cmd_run(args) == 1  # no contact yet
    finally:
        gc.callbacks.remove(watch)
        gc.set_threshold(*thresholds)
    capsys.readouterr()
    assert gc.isenabled() and gc.get_freeze_count() == frozen
    assert seen and min(seen) > frozen, seen[:5]


def test_user_code_keeps_the_normal_exit(tmp_path):
    """With ``--controller`` the exit is the interpreter's own: a file the user's module left open
    in a reference cycle (flushed only by the final garbage collection) still gets its data. (The
    light exit of a built-in strategy would leave it empty: it is not used with user code.)"""
    log = tmp_path / "log.txt"
    mod = tmp_path / "cyc_ctrl.py"
    mod.write_text(
        "import numpy as np\nclass Keep:\n    pass\nK = Keep()\nK.me = K\n"
        f"K.f = open({str(log)!r}, 'w')\nK.f.write('controller loaded\\n')\n"
        "def zero(meas):\n    return np.zeros(12)\n"
    )
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "uvms",
            *RUN,
            "--duration",
            "1",
            "--controller",
            f"{mod}:zero",
            "--out",
            str(tmp_path / "run"),
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert p.returncode == 1, p.stderr
    assert log.read_text() == "controller loaded\n"
