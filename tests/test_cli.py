"""The ``uvms`` command line (issue 9): value types, output checks before any work, atomic run
folders, strict JSON, flags and scenario files, your own controller, the compile notice.

Short simulations only (1-5 s simulated). In-process calls of ``uvms.cli.main`` where the
behaviour is the same; subprocesses where the process itself is the subject."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import uvms
from uvms.cli import build_parser, main

ROOT = Path(__file__).parent.parent
RUN = ["run", "--strategy", "coupled", "--goal", "2", "0", "-2", "--stiffness", "1e4", "--force", "50"]
# A run of a few seconds makes no contact: a failed run, exit status 1 (docs/conventions.md).


def cli(capsys, *args):
    """``uvms ARGS`` in this process: (exit status, stdout, stderr)."""
    try:
        rc = main([str(a) for a in args])
    except SystemExit as exc:  # argparse
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err


def one_line_error(rc, err, *words):
    assert rc == 2, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    for w in words:
        assert w in lines[0], (w, lines[0])


def strict_json(text):
    return json.loads(text, parse_constant=lambda c: pytest.fail(f"bare {c} in JSON"))


@pytest.fixture
def marker_controller(tmp_path):
    """A controller module whose reset() leaves a file: proof that a simulation started."""
    mod = tmp_path / "marker_ctrl.py"
    flag = tmp_path / "simulation-started"
    mod.write_text(
        "import numpy as np\n"
        f"FLAG = {str(flag)!r}\n"
        "class Marker:\n"
        "    def __init__(self, model, task):\n"
        "        self.nv = model.nv\n"
        "    def reset(self, meas):\n"
        "        open(FLAG, 'w').close()\n"
        "    def __call__(self, meas):\n"
        "        return np.zeros(self.nv)\n"
        "    def log(self):\n"
        "        return {}\n"
        "def zero(meas):\n"
        "    return np.zeros(12)\n"
    )
    return mod, flag


# ---------------------------------------------------------------------- parser, types
def test_version_and_python_m_uvms():
    p = subprocess.run([sys.executable, "-m", "uvms", "--version"], capture_output=True, text=True)
    assert p.returncode == 0 and p.stdout.strip() == f"uvms {uvms.__version__}"
    # --help builds the whole parser without NumPy, pandas, matplotlib, SciPy or Dask
    code = (
        "import sys; from uvms.cli import build_parser; build_parser().format_help(); "
        "print(sorted(m for m in ('numpy', 'pandas', 'matplotlib', 'scipy', 'dask', 'numba') if m in sys.modules))"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 0 and p.stdout.strip() == "[]", p.stdout + p.stderr


def test_one_commands_parser_is_the_whole_parsers(capsys):
    """COMMANDS names every subcommand of the whole parser, in its order; a command line that
    starts with a command builds that command's parser alone, which parses it and prints its help
    as the whole parser does."""
    import argparse

    from uvms.cli import COMMANDS

    def subcommands(p):
        (sub,) = [a for a in p._actions if isinstance(a, argparse._SubParsersAction)]
        return sub.choices

    whole = subcommands(build_parser())
    assert list(whole) == list(COMMANDS)
    for name in COMMANDS:
        one = subcommands(build_parser(name))
        assert list(one) == [name]
        assert one[name].format_help() == whole[name].format_help()
    argv = ["run", "--goal", "1", "0", "-2", "--stiffness", "1e4", "--force", "50", "--strategy", "coupled"]
    assert vars(build_parser("run").parse_args(argv)) == vars(build_parser().parse_args(argv))


def test_scientific_and_negative_numbers_parse():
    a = build_parser().parse_args(
        ["run", "--goal", "1e0", "0", "-2e0", "--current", "-.1", "-1E-1", "0", "--stiffness", "1e4", "--force", "5e1"]
    )
    assert a.goal == [1.0, 0.0, -2.0] and a.current == [-0.1, -0.1, 0.0] and a.stiffness == 1e4


@pytest.mark.parametrize(
    "args, words",
    [
        (["--stiffness", "-1e5"], ["--stiffness", "positive", "-1e5"]),
        (["--goal", "1", "nan", "2"], ["--goal", "finite", "nan"]),
        (["--goal", "1", "2"], ["--goal", "expected 3"]),
        (["--force", "-inf"], ["--force", "finite"]),
        (["--duration", "abc"], ["--duration", "number"]),
        (["--strategy", "fancy"], ["--strategy"]),
        (["--stiff", "1e4"], ["unrecognized", "--stiff"]),  # no abbreviations
    ],
)
def test_bad_values_are_one_line_errors(capsys, args, words):
    base = ["run", "--strategy", "coupled", "--goal", "2", "0", "-2", "--stiffness", "1e4", "--force", "50"]
    rc, _, err = cli(capsys, *base, *args)
    one_line_error(rc, err, *words)


def test_value_types_module():
    import argparse

    from uvms.cli import types as T

    assert T.int_range(1, 3)("2") == 2
    for bad in ("0", "4", "x"):
        with pytest.raises(argparse.ArgumentTypeError, match="from 1 to 3"):
            T.int_range(1, 3)(bad)
    assert T.nonnegative_float("0") == 0.0
    with pytest.raises(argparse.ArgumentTypeError):
        T.nonnegative_float("-1e-3")
    assert T.module_attr("a.b:C") == ("a.b", "C")
    with pytest.raises(argparse.ArgumentTypeError, match="module:Name"):
        T.module_attr("a.b")


# ---------------------------------------------------------------------- output paths before any work
def test_out_is_a_file_fails_before_simulating(capsys, tmp_path, marker_controller):
    mod, flag = marker_controller
    f = tmp_path / "afile"
    f.write_text("x")
    rc, _, err = cli(capsys, *RUN, "--controller", f"{mod}:Marker", "--out", f)
    one_line_error(rc, err, "--out", "is a file")
    assert not flag.exists() and f.read_text() == "x"


def test_unwritable_place_fails_before_simulating(capsys, tmp_path, marker_controller):
    mod, flag = marker_controller
    rc, _, err = cli(capsys, *RUN, "--controller", f"{mod}:Marker", "--out", "/proc/uvms-test/out")
    one_line_error(rc, err, "--out", "/proc/uvms-test/out")
    assert not flag.exists()


def test_export_urdf_missing_parent_and_existing_file(capsys, tmp_path):
    rc, _, err = cli(capsys, "export-urdf", "nessie-hdt", "-o", tmp_path / "missing_dir" / "x.urdf")
    one_line_error(rc, err, "-o", "missing_dir", "does not exist")
    out = tmp_path / "x.urdf"
    out.write_text("keep")
    rc, _, err = cli(capsys, "export-urdf", "nessie-hdt", "-o", out)
    one_line_error(rc, err, "-o", "exists", "--overwrite")
    assert out.read_text() == "keep"
    rc, _, _ = cli(capsys, "export-urdf", "nessie-hdt", "-o", out, "--overwrite")
    assert rc == 0 and out.read_text().startswith("<?xml") and not list(tmp_path.glob(".*.tmp"))


def test_run_folder_rules(capsys, tmp_path):
    """Same configuration: replaced and said so. Another: refused, then --overwrite removes every
    old file (no stale figures). A folder that is not a run: never touched."""
    out = tmp_path / "run"
    short = [*RUN, "--duration", "1", "--out", out]
    rc, _, _ = cli(capsys, *short, "--plots")
    assert rc == 1 and len(list(out.glob("*.png"))) == 6
    manifest = json.loads((out / "run.json").read_text())
    assert set(manifest["files"]) == {p.name for p in out.iterdir()} - {"run.json", ".uvms.lock"}
    assert manifest["uvms_version"] == uvms.__version__

    rc, _, err = cli(capsys, *short)
    assert rc == 1 and "holds a run of this configuration: replacing its files" in err
    assert not list(out.glob("*.png"))  # the rerun wrote no figures: none left from before

    cli(capsys, *short, "--plots")
    other = [*RUN[:-2], "--force", "40", "--duration", "1", "--out", out]
    rc, _, err = cli(capsys, *other)
    one_line_error(rc, err, "--out", "another configuration", "--overwrite")
    assert len(list(out.glob("*.png"))) == 6
    rc, _, _ = cli(capsys, *other, "--overwrite")
    assert rc == 1 and not list(out.glob("*.png"))
    assert json.loads((out / "config.json").read_text())["force_des"] == 40.0
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary folders left

    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    rc, _, err = cli(capsys, *RUN, "--duration", "1", "--out", mine, "--overwrite")
    one_line_error(rc, err, "not a uvms output folder")
    assert [p.name for p in mine.iterdir()] == ["notes.txt"]


# ---------------------------------------------------------------------- answers
def test_json_output_is_strict(capsys, tmp_path):
    rc, out, _ = cli(capsys, *RUN, "--duration", "1", "--out", tmp_path / "r", "--json")
    s = strict_json(out)
    assert rc == 1 and s["contact"] is False and s["force_grms_n"] is None  # NaN -> null
    assert strict_json((tmp_path / "r" / "summary.json").read_text()) == s


def test_files_dumps_refuses_what_strict_json_cannot_hold():
    from uvms.files import dumps

    assert json.loads(dumps({"a": float("nan"), "b": np.float32(np.inf), "c": np.arange(2)})) == {
        "a": None,
        "b": None,
        "c": [0, 1],
    }
    with pytest.raises(TypeError):
        dumps({"x": object()})


@pytest.mark.parametrize(
    "extra, words",
    [
        (["--threshold", "0.5"], ["--threshold", "decoupled"]),
        (["--decomposition", "reachable"], ["--decomposition", "decoupled"]),
        (["--arm-path", "joint"], ["--arm-path", "decoupled"]),
    ],
)
def test_decoupled_only_options_with_coupled_are_errors(capsys, tmp_path, extra, words):
    rc, _, err = cli(capsys, *RUN, *extra, "--duration", "1", "--out", tmp_path / "r")
    one_line_error(rc, err, *words)
    assert not (tmp_path / "r").exists()


def test_bad_models_are_one_line_errors(capsys, tmp_path):
    rc, _, err = cli(capsys, *RUN, "--model", tmp_path, "--out", tmp_path / "r")
    one_line_error(rc, err, "--model", "is a folder")
    rc, _, err = cli(capsys, *RUN, "--model", ROOT / "README.md", "--out", tmp_path / "r")
    one_line_error(rc, err, "--model", "README.md")
    urdf = tmp_path / "m.urdf"
    cli(capsys, "export-urdf", "nessie-hdt", "-o", urdf)
    rc, _, err = cli(capsys, *RUN, "--model", urdf, "--duration", "1", "--out", tmp_path / "r")
    assert rc == 1 and (tmp_path / "r" / "summary.json").exists(), err  # a bare URDF is a dry model
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/>")
    rc, _, err = cli(capsys, *RUN, "--model", bad, "--out", tmp_path / "b")
    one_line_error(rc, err, "--model", "bad.urdf")


# ---------------------------------------------------------------------- scenario flags and files
def test_flags_reach_the_configuration(capsys, tmp_path):
    out = tmp_path / "r"
    rc, _, err = cli(
        capsys,
        "run",
        "--strategy",
        "decoupled",
        "--goal",
        "2",
        "0",
        "-2",
        "--stiffness",
        "1e4",
        "--force",
        "50",
        "--current",
        "0.1",
        "-0.05",
        "0",
        "--thruster-lag",
        "--decomposition",
        "reachable",
        "--arm-path",
        "joint",
        "--duration",
        "1",
        "--out",
        out,
    )
    assert rc == 1, err
    c = json.loads((out / "config.json").read_text())
    assert (c["current_W"], c["thruster_lag"], c["decomposition"], c["arm_path"]) == (
        [0.1, -0.05, 0.0],
        True,
        "reachable",
        "joint",
    )


def test_config_file_with_flags_overriding(capsys, tmp_path):
    scen = tmp_path / "scenario.yaml"
    scen.write_text(
        "strategy: decoupled\ngoal: [2.0, 0.0, -2.0]\nstiffness: 1e3\nforce_des: 40.0\n"
        "duration: 1.0\nthreshold: 0.6\ngains: {smc: {c2: [0.4, 0.1, 0.6]}}\n"
    )
    out = tmp_path / "r"
    rc, _, err = cli(capsys, "run", "--config", scen, "--stiffness", "2e4", "--out", out)
    assert rc == 1, err
    c = json.loads((out / "config.json").read_text())
    assert (c["strategy"], c["stiffness"], c["force_des"], c["threshold"], c["gains"]["smc"]["c2"]) == (
        "decoupled",
        2e4,
        40.0,
        0.6,
        [0.4, 0.1, 0.6],
    )
    bad = tmp_path / "bad.yaml"
    bad.write_text("strategy: coupled\nstifness: 1e3\ngains: {smc: {c2: 0.5}}\n")
    rc, _, err = cli(capsys, "run", "--config", bad, "--out", tmp_path / "b")
    one_line_error(rc, err, "bad.yaml", "unknown key 'stifness'", "gains.smc.c2")
    rc, _, err = cli(capsys, "run", "--goal", "2", "0", "-2", "--out", tmp_path / "b")
    one_line_error(rc, err, "--strategy", "--stiffness", "--force", "--config")


# ---------------------------------------------------------------------- your own controller
def test_controller_option_runs_a_class_and_a_function(capsys, tmp_path, marker_controller):
    mod, flag = marker_controller
    rc, out, err = cli(
        capsys,
        "run",
        "--controller",
        f"{mod}:Marker",
        "--goal",
        "2",
        "0",
        "-2",
        "--stiffness",
        "1e4",
        "--force",
        "50",
        "--duration",
        "1",
        "--out",
        tmp_path / "a",
        "--json",
    )
    s = strict_json(out)
    assert rc == 1 and flag.exists() and s["controller"] == f"{mod}:Marker" and s["strategy"] == "custom"
    assert s["position_grms_m"] is None  # a controller with no reference has no tracking error
    rc, _, err = cli(
        capsys,
        "run",
        "--controller",
        f"{mod}:zero",
        "--goal",
        "2",
        "0",
        "-2",
        "--stiffness",
        "1e4",
        "--force",
        "50",
        "--duration",
        "1",
        "--out",
        tmp_path / "b",
    )
    assert rc == 1, err


@pytest.mark.parametrize(
    "spec, words",
    [
        ("no_such_module_xyz:C", ["--controller", "cannot import", "No module named"]),
        ("uvms.errors:Missing", ["--controller", "has no attribute 'Missing'"]),
        ("uvms.errors:UVMSError", ["--controller", "expected a Controller"]),
        ("nocolon", ["--controller", "module:Name"]),
    ],
)
def test_controller_option_errors(capsys, tmp_path, spec, words):
    rc, _, err = cli(capsys, *RUN, "--controller", spec, "--out", tmp_path / "r")
    one_line_error(rc, err, *words)


def test_simulator_takes_a_function_and_names_a_wrong_controller():
    model = uvms.load_model("nessie-hdt")
    sim = uvms.Simulator(model)
    seen = []
    res = uvms.simulate(sim, lambda meas: (seen.append(meas.t), np.zeros(model.nv))[1], 0.5)
    assert seen == pytest.approx(list(res.t)) and len(res.t) == 6
    ref = uvms.simulate(sim, uvms.ZeroController(model.nv), 0.5)
    np.testing.assert_array_equal(res.q, ref.q)  # the same command gives the same run, bit for bit
    with pytest.raises(TypeError, match="controller: expected a Controller"):
        uvms.simulate(sim, 42, 0.5)
    assert uvms.Controller is uvms.sim.simulator.Controller


def test_example_custom_controller_holds_the_pose():
    """examples/custom_controller.py as a user runs it: the vehicle held within a tenth of its
    uncontrolled drift, the arm within a tenth of its uncontrolled joint error."""
    p = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "custom_controller.py")], capture_output=True, text=True, timeout=300
    )
    assert p.returncode == 0, p.stderr
    import re

    nums = {
        m[0]: (float(m[1]), float(m[2]))
        for m in re.findall(
            r"(\w+): vehicle drift ([\d.]+) m, tilt [\d.]+ deg, largest joint error ([\d.]+) rad", p.stdout
        )
    }
    assert set(nums) == {"held", "uncontrolled"}, p.stdout
    assert nums["held"][0] < 0.1 * nums["uncontrolled"][0] and nums["held"][1] < 0.1 * nums["uncontrolled"][1]


# ---------------------------------------------------------------------- the compile notice
def test_cold_kernel_cache_is_detected(tmp_path):
    code = "import uvms.dynamics.kernels; from uvms.cli.common import cold_kernels; print(len(cold_kernels()))"
    p = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        env={**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "empty-cache")},
    )
    assert p.returncode == 0 and int(p.stdout) > 0, p.stderr
    from uvms.cli.common import cold_kernels

    uvms.simulate(uvms.Simulator(uvms.load_model("nessie-hdt")), uvms.ZeroController(12), 0.2)
    assert [k for k in cold_kernels() if k.endswith(".rk4_steps")] == []  # compiled here or cached


def test_docs_python_api_block_runs(tmp_path):
    """The site's home page's longer Python API example (docs/index.md), literally (model.rigid(), a
    function as controller, a scenario). The README's own example: tests/test_docs.py."""
    import re

    blocks = [
        b
        for b in re.findall(r"```python\n(.*?)```", (ROOT / "docs" / "index.md").read_text(), re.S)
        if "model.rigid()" in b
    ]
    assert len(blocks) == 1 and "model.rigid()" in blocks[0] and "lambda meas" in blocks[0]
    p = subprocess.run([sys.executable, "-c", blocks[0]], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert p.returncode == 0, p.stderr
    assert abs(float(p.stdout.split()[-1]) - 50.0) < 2.5  # the scenario holds F_des = 50 N within 5%


def test_shipped_scenario_file_runs(capsys, tmp_path):
    rc, _, err = cli(
        capsys, "run", "--config", ROOT / "examples" / "scenario.yaml", "--duration", "1", "--out", tmp_path / "r"
    )
    assert rc == 1, err
    c = json.loads((tmp_path / "r" / "config.json").read_text())
    assert (c["strategy"], c["decomposition"], c["current_W"], c["gains"]["smc"]["k"], c["duration"]) == (
        "decoupled",
        "reachable",
        [0.05, 0.0, 0.0],
        [100.0, 50.0, 130.0],
        1.0,
    )


@pytest.mark.parametrize(
    "cmd", [["reproduce", "--quick"], ["sweep", str(ROOT / "examples" / "sweep_stiffness.yaml")], ["demo"]]
)
def test_out_is_a_file_for_every_command(capsys, tmp_path, cmd):
    f = tmp_path / "afile"
    f.write_text("x")
    rc, _, err = cli(capsys, *cmd, "--out", f)
    one_line_error(rc, err, "--out", "is a file")
    assert f.read_text() == "x" and list(tmp_path.iterdir()) == [f]


def test_yaml_errors_are_one_line_with_the_place(capsys, tmp_path):
    dup = tmp_path / "dup.yaml"
    dup.write_text("strategy: coupled\nstrategy: decoupled\n")
    rc, _, err = cli(capsys, "run", "--config", dup)
    one_line_error(rc, err, "dup.yaml", "duplicate key 'strategy'", "line 2")
    broken = tmp_path / "broken.yaml"
    broken.write_text("name: x\ngrid: {a: [1\n")
    rc, _, err = cli(capsys, "sweep", broken, "--out", tmp_path / "o")
    one_line_error(rc, err, "broken.yaml", "not valid YAML", "line 3")


def test_timeseries_csv_reads_back_bit_for_bit(tmp_path):
    import pandas as pd

    from uvms.files import write_csv

    model = uvms.load_model("nessie-hdt")
    df = uvms.simulate(uvms.Simulator(model), uvms.ZeroController(model.nv), 1.0).to_pandas()
    back = pd.read_csv(write_csv(df, tmp_path / "t.csv"))
    assert list(back.columns) == list(df.columns)
    np.testing.assert_array_equal(back.to_numpy(dtype=float), df.to_numpy(dtype=float))


def test_broken_pipe_is_not_a_traceback():
    """``uvms ... | head``: the reader going away ends the command quietly, status 0."""
    import subprocess

    code = (
        "import sys\nfrom uvms.errors import run_handler\n"
        "def f(a):\n    for _ in range(100000):\n        print('x' * 100)\n"
        "sys.exit(run_handler(f, None))\n"
    )
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.read(1000)
    p.stdout.close()
    err = p.stderr.read().decode()
    assert p.wait() == 0 and "Traceback" not in err, err


def test_controller_from_a_file_that_is_not_python_is_one_line(capsys, tmp_path):
    """A path with another suffix than .py has no loader: one line naming it, exit 2, no run."""
    notes = tmp_path / "notes.txt"
    notes.write_text("class Ctrl: pass\n")
    rc, _, err = cli(capsys, *RUN, "--controller", f"{notes}:Ctrl", "--out", tmp_path / "o")
    lines = err.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and "is not a Python file (.py)" in lines[0], err
    assert not (tmp_path / "o").exists()
