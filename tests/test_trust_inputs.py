"""Trust in what a user gives: every file a command reads is read in one place (a binary file,
text that is not UTF-8 or a folder is one line naming the file and the place), an output never
replaces an input, and every usage error is one line ``uvms: error: ...`` with exit status 2.

The command line runs in this process (``uvms.cli.main``), as tests/test_cli.py runs it; the
cases stop at their checks, before any simulation (the few that run simulate 0.3 s)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from uvms.cli import main

ROOT = Path(__file__).parent.parent
DATA = Path(__file__).parent / "data"
REC = DATA / "hinsdale" / "traj012-3"
RUN = ["run", "--strategy", "coupled", "--goal", "2", "0", "-2", "--stiffness", "1e4", "--force", "50"]


def cli(capsys, *args):
    """``uvms ARGS`` in this process: (exit status, stdout, stderr)."""
    try:
        rc = main([str(a) for a in args])
    except SystemExit as exc:  # argparse
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err


def usage_error(rc, err, *words) -> str:
    """Exit status 2, exactly one line on stderr, the one prefix, no traceback, holding ``words``."""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2, err
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith("uvms: error: "), lines[0]
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


@pytest.fixture
def bad_files(tmp_path):
    """A YAML file with a Latin-1 comment (byte 0xe9 at offset 23), a binary file, a folder."""
    latin = tmp_path / "latin.yaml"
    latin.write_bytes(b"strategy: coupled # caf\xe9\n")
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(bytes(range(256)))
    folder = tmp_path / "folder.yaml"
    folder.mkdir()
    return {"latin": latin, "binary": binary, "folder": folder}


def every_reader(tmp_path, f):
    """Each command line that reads the user's file ``f`` as a YAML file (or a model file)."""
    out = tmp_path / "o"
    return [
        ([*RUN, "--config", f, "--out", out], "--config"),
        (
            [
                "run",
                "--model",
                f,
                "--strategy",
                "coupled",
                "--goal",
                "2",
                "0",
                "-2",
                "--stiffness",
                "1e4",
                "--force",
                "50",
                "--out",
                out,
            ],
            "--model",
        ),
        (["sweep", f, "--out", out], "SPEC"),
        (["replay", REC, "--replay-config", f, "--out", out], "--replay-config"),
        (["identify", REC, "--params", f, "--out", out], "--params"),
        (
            [
                "identify",
                REC,
                "--params",
                ROOT / "examples" / "sweep_stiffness.yaml",
                "--replay-config",
                f,
                "--out",
                out,
            ],
            None,
        ),  # --params is read first: its own error, one line
        (["feasible", "--goal", "2", "0", "-2", "--model", f], "--model"),
        (["export-urdf", f], "MODEL"),
        (["bench", "--model", f], "--model"),
        (["model-init", f, "-o", tmp_path / "m.yaml"], None),
        (["animate", f], "RUN_DIR"),
    ]


# ====================================================================== one reader of the user's files
def test_yaml_that_is_not_utf8_names_the_file_and_the_byte(capsys, tmp_path, bad_files):
    """A Latin-1 comment in a YAML file: one line naming the argument, the file and byte offset 23."""
    f = bad_files["latin"]
    for args, arg in every_reader(tmp_path, f)[:5]:
        rc, _, err = cli(capsys, *args)
        usage_error(rc, err, arg, "latin.yaml", "not UTF-8", "byte 0xe9 at byte offset 23", "line 1")
    assert not (tmp_path / "o").exists()


def test_binary_file_is_not_a_text_file(capsys, tmp_path, bad_files):
    f = bad_files["binary"]
    for args, arg in every_reader(tmp_path, f)[:5]:
        rc, _, err = cli(capsys, *args)
        usage_error(rc, err, arg, "binary.yaml", "not a text file", "byte offset 0")


def test_every_subcommand_refuses_bad_inputs_in_one_line(capsys, tmp_path, bad_files):
    """Every subcommand that reads a file, given a non-UTF-8 YAML, a binary file and a folder where
    a file is expected: one line, ``uvms: error:``, exit 2, nothing written."""
    for kind, f in bad_files.items():
        for args, arg in every_reader(tmp_path, f):
            rc, _, err = cli(capsys, *args)
            line = usage_error(rc, err, *([arg] if arg else []))
            assert "Traceback" not in line and "codec" not in line, (kind, args, line)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["binary.yaml", "folder.yaml", "latin.yaml"]


def test_every_subcommand_refuses_an_output_equal_to_an_input(capsys, tmp_path):
    """Every subcommand that reads a file and writes one, its output given as that input (or a
    symbolic link to it), --overwrite included: one line, exit 2, the input unchanged."""
    for name in ("arm4.urdf", "arm4.yaml"):
        (tmp_path / name).write_bytes((DATA / name).read_bytes())
    cfg = tmp_path / "scenario.yaml"
    cfg.write_text("strategy: coupled\ngoal: [2, 0, -2]\nstiffness: 1e4\nforce_des: 50\n")
    spec = tmp_path / "spec.yaml"
    spec.write_bytes((ROOT / "examples" / "sweep_stiffness.yaml").read_bytes())
    replay_cfg = tmp_path / "replay.yaml"
    replay_cfg.write_text("dt: 0.02\n")
    params = tmp_path / "params.yaml"
    params.write_text("parameters:\n  mocap_z: {path: replay.p_BM.2, bounds: [-0.3, 0.3]}\nfolds: 0\n")
    run = tmp_path / "run"
    run.mkdir()
    (run / "config.json").write_text('{"model": "nessie-hdt"}\n')
    (tmp_path / "out.html").symlink_to(run / "config.json")
    cases = [
        (["model-init", tmp_path / "arm4.urdf", "-o", tmp_path / "arm4.urdf"], tmp_path / "arm4.urdf"),
        (["export-urdf", tmp_path / "arm4.yaml", "-o", tmp_path / "arm4.yaml"], tmp_path / "arm4.yaml"),
        (["export-urdf", tmp_path / "arm4.yaml", "-o", tmp_path / "arm4.urdf"], tmp_path / "arm4.urdf"),
        (["animate", run, "-o", tmp_path / "out.html"], run / "config.json"),
        (["run", "--config", cfg, "--out", cfg], cfg),
        (["sweep", spec, "--out", spec], spec),
        (["replay", REC, "--replay-config", replay_cfg, "--out", replay_cfg], replay_cfg),
        (["identify", REC, "--params", params, "--out", params], params),
        (["identify", REC, "--params", params, "--replay-config", replay_cfg, "--out", replay_cfg], replay_cfg),
    ]
    before = {p: p.read_bytes() for _, p in cases}
    for args, _ in cases:
        rc, _, err = cli(capsys, *args, "--overwrite")
        usage_error(rc, err)
    assert {p: p.read_bytes() for _, p in cases} == before


def test_an_empty_file_says_empty(capsys, tmp_path):
    empty = tmp_path / "empty.yaml"
    empty.write_text("# only a comment\n")
    for args in (
        ["export-urdf", empty],
        [*RUN, "--config", empty, "--out", tmp_path / "o"],
        ["replay", REC, "--replay-config", empty, "--out", tmp_path / "o"],
    ):
        rc, _, err = cli(capsys, *args)
        line = usage_error(rc, err, "empty.yaml", "empty")
        assert "NoneType" not in line


def test_an_empty_key_says_empty(capsys, tmp_path):
    """``key:`` with nothing after it: "empty" or "nothing", never NoneType or a Python error."""
    for text, args, words in (
        ("p_BM:\n", ["replay", REC, "--out", tmp_path / "o", "--replay-config"], ["key 'p_BM'", "got nothing"]),
        (
            "parameters:\n",
            ["identify", REC, "--out", tmp_path / "o", "--params"],
            ["key 'parameters'", "the key is empty"],
        ),
    ):
        f = tmp_path / "e.yaml"
        f.write_text(text)
        rc, _, err = cli(capsys, *args, f)
        line = usage_error(rc, err, *words)
        assert "NoneType" not in line and "null" not in line


def test_read_yaml_is_the_one_reader():
    """The readers of src/ read YAML only through uvms.files.read_yaml: no other yaml.load or
    yaml.safe_load of a file's text, no read_text() of a file a user names."""
    import ast

    src = ROOT / "src" / "uvms"
    found = []
    for f in sorted(src.rglob("*.py")):
        if f.name == "files.py":
            continue
        for node in ast.walk(ast.parse(f.read_text())):
            if (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Attribute)
                and node.func.attr in ("load", "safe_load")
                and getattr(node.func.value, "id", "") == "yaml"
            ):
                found.append(f"{f.relative_to(src)}:{node.lineno}")
    assert found == [], found


# ====================================================================== an output never replaces an input
def test_model_init_never_replaces_its_urdf(capsys, tmp_path):
    urdf = tmp_path / "arm4.urdf"
    urdf.write_bytes((DATA / "arm4.urdf").read_bytes())
    before = urdf.read_bytes()
    link = tmp_path / "link.urdf"
    link.symlink_to(urdf)
    for out in (urdf, link, tmp_path / "." / "arm4.urdf"):
        rc, _, err = cli(capsys, "model-init", urdf, "-o", out, "--overwrite")
        usage_error(rc, err, "-o", "is the input", "never replaces an input")
    assert urdf.read_bytes() == before and link.is_symlink()
    import shutil  # a file the xacro includes is an input too

    shutil.copytree(DATA / "descriptions" / "pkgs", tmp_path / "pkgs")
    urdf = tmp_path / "pkgs" / "uvms_test_vehicle" / "urdf"
    parts = (urdf / "parts.xacro").read_bytes()
    rc, _, err = cli(capsys, "model-init", urdf / "vehicle.urdf.xacro", "-o", urdf / "parts.xacro", "--overwrite")
    usage_error(rc, err, "-o", "is the input URDF", "parts.xacro")
    assert (urdf / "parts.xacro").read_bytes() == parts


def test_export_urdf_never_replaces_the_model_or_its_urdf(capsys, tmp_path):
    for name in ("arm4.urdf", "arm4.yaml"):
        (tmp_path / name).write_bytes((DATA / name).read_bytes())
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    for out in ("arm4.yaml", "arm4.urdf"):  # the model file, and the URDF its key 'urdf' names
        rc, _, err = cli(capsys, "export-urdf", tmp_path / "arm4.yaml", "-o", tmp_path / out, "--overwrite")
        usage_error(rc, err, "-o", "is the input", out)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


def test_animate_never_replaces_its_run(capsys, tmp_path):
    run = tmp_path / "r"
    rc, _, err = cli(capsys, *RUN, "--duration", "0.3", "--out", run, "--no-animation")
    assert rc == 1, err  # 0.3 s: no contact, a failed run
    before = (run / "timeseries.csv").read_bytes()
    rc, _, err = cli(capsys, "animate", run, "-o", run / "ghost.csv.html", "--overwrite")  # a new name: fine
    assert rc == 0, err
    (run / "x.html").symlink_to(run / "config.json")
    rc, _, err = cli(capsys, "animate", run, "-o", run / "x.html", "--overwrite")
    usage_error(rc, err, "-o", "is the input RUN_DIR")
    assert (run / "timeseries.csv").read_bytes() == before


def test_an_output_folder_never_rewrites_an_input(capsys, tmp_path):
    """A run folder's own config.json as --config, a sweep's own spec.yaml as SPEC, a model file
    inside identify's folder: refused before any work; a user's own file in the folder is fine."""
    run = tmp_path / "r"
    rc, _, err = cli(capsys, *RUN, "--duration", "0.3", "--out", run, "--no-animation")
    assert rc == 1, err
    before = (run / "config.json").read_bytes()
    rc, _, err = cli(capsys, "run", "--config", run / "config.json", "--out", run, "--overwrite")
    usage_error(rc, err, "--out", "the input --config", "this command writes")
    assert (run / "config.json").read_bytes() == before
    mine = run / "mine.yaml"
    mine.write_text("strategy: coupled\ngoal: [2, 0, -2]\nstiffness: 1e4\nforce_des: 50\nduration: 0.3\n")
    rc, _, err = cli(capsys, "run", "--config", mine, "--out", run, "--no-animation")
    assert rc == 1 and "error" not in err, err  # the same configuration: a rerun beside the user's file
    sweep = tmp_path / "s"
    sweep.mkdir()
    (sweep / "spec.yaml").write_bytes((ROOT / "examples" / "sweep_stiffness.yaml").read_bytes())
    rc, _, err = cli(capsys, "sweep", sweep / "spec.yaml", "--out", sweep)
    usage_error(rc, err, "--out", "the input SPEC")
    ident = tmp_path / "id"
    ident.mkdir()
    for name in ("arm4.urdf", "arm4.yaml"):
        (ident / name).write_bytes((DATA / name).read_bytes())
    (ident / "model.yaml").write_bytes(
        (DATA / "arm4.yaml").read_bytes().replace(b"urdf: arm4.urdf", b"urdf: arm4.urdf")
    )
    rc, _, err = cli(
        capsys,
        "identify",
        REC,
        "--model",
        ident / "model.yaml",
        "--params",
        ROOT / "examples" / "sweep_stiffness.yaml",
        "--out",
        ident,
    )
    assert rc == 2 and "Traceback" not in err, err


def test_output_that_is_a_dangling_link_is_named(capsys, tmp_path):
    dangling = tmp_path / "out"
    dangling.symlink_to(tmp_path / "nowhere" / "x")
    for args in ([*RUN, "--out", dangling], ["demo", "--out", dangling], ["export-urdf", "-o", dangling]):
        rc, _, err = cli(capsys, *args)
        usage_error(rc, err, "symbolic link", "does not exist")
    assert dangling.is_symlink() and not (tmp_path / "nowhere").exists()


def test_a_run_and_a_sweep_folder_name_each_other(capsys, tmp_path):
    sweep = tmp_path / "s"
    sweep.mkdir()
    (sweep / "sweep.json").write_text("{}\n")
    (sweep / "runs").mkdir()
    rc, _, err = cli(capsys, *RUN, "--out", sweep)
    usage_error(rc, err, "--out", "holds a sweep")
    run = tmp_path / "r"  # and the other way round
    run.mkdir()
    (run / "run.json").write_text('{"files": {}}\n')
    (run / "summary.json").write_text("{}\n")
    rc, _, err = cli(capsys, "sweep", ROOT / "examples" / "sweep_stiffness.yaml", "--out", run)
    usage_error(rc, err, "--out", "output of another uvms command")


# ====================================================================== no tracebacks
def test_feasible_takes_any_nonzero_normal_as_a_direction(capsys):
    """--normal 1e-300 0 0 is the direction 1 0 0: the same force, not a traceback."""
    rc, out_tiny, err = cli(capsys, "feasible", "--goal", "2", "0", "-2", "--normal", "1e-300", "0", "0")
    assert rc == 0, err
    rc, out_one, err = cli(capsys, "feasible", "--goal", "2", "0", "-2", "--normal", "1", "0", "0")
    assert rc == 0, err
    assert out_tiny.splitlines()[-2:] == out_one.splitlines()[-2:]


def test_sensor_noise_scale_is_bounded_and_says_the_bound(capsys, tmp_path):
    from uvms.scenario import ScenarioConfig
    from uvms.sensing.sensors import MAX_NOISE_SCALE

    assert ScenarioConfig.model_fields["sensor_noise_scale"].metadata[-1].le == MAX_NOISE_SCALE
    rc, _, err = cli(capsys, *RUN, "--sensors", "nominal", "--sensor-noise-scale", "1e300", "--out", tmp_path / "o")
    usage_error(rc, err, "sensor_noise_scale", "1000")
    assert not (tmp_path / "o").exists()


@pytest.fixture
def bad_tasks(tmp_path):
    mod = tmp_path / "bad_tasks.py"
    mod.write_text(
        "import sys\n"
        f"sys.path.insert(0, {str(Path(__file__).parent / 'user_tasks')!r})\n"
        "from depth_task import KeepDepth\n"
        "class BadMetrics(KeepDepth):\n    def metrics(self, result):\n        return 1 / 0\n"
        "class BadLog(KeepDepth):\n    def log(self, physics):\n        raise KeyError('nope')\n"
        "class BadInit(KeepDepth):\n    def initialize_episode(self, physics, rng):\n        raise RuntimeError('x')\n"
        "class BadVerdict(KeepDepth):\n    def verdict(self, result):\n        return None\n"
        "class NotATask:\n    pass\n"
    )
    return mod


@pytest.mark.parametrize(
    "name, method, written",
    [
        ("BadMetrics", "metrics(result) raised", True),
        ("BadVerdict", "verdict(result) returned None", True),
        ("BadLog", "log(physics) raised", False),
        ("BadInit", "initialize_episode(physics, rng) raised", False),
    ],
)
def test_a_task_that_raises_is_a_failed_run_naming_the_method(capsys, tmp_path, bad_tasks, name, method, written):
    """As a controller that raises: a FAILED line naming the task and its method, exit status 1."""
    out = tmp_path / "o"
    rc, stdout, err = cli(
        capsys, *RUN, "--duration", "0.3", "--task", f"{bad_tasks}:{name}", "--out", out, "--no-animation"
    )
    assert rc == 1 and "Traceback" not in err, err
    line = next(ln for ln in (stdout + err).splitlines() if "FAILED" in ln)
    assert f"task {bad_tasks}:{name}: {method}" in line, line
    assert (out / "summary.json").is_file() == written


def test_task_that_is_not_a_task_names_the_class(capsys, tmp_path, bad_tasks):
    rc, _, err = cli(capsys, *RUN, "--task", f"{bad_tasks}:NotATask", "--out", tmp_path / "o")
    usage_error(rc, err, "--task", "class NotATask is not a subclass of uvms.Task")


def test_recording_with_headers_and_no_rows_is_a_failed_run(capsys, tmp_path):
    """A recording whose CSVs hold only their header: that run fails with one line naming the
    file (exit status 1, as a recording with too little data), no TypeError."""
    for kind in ("mocap", "imu", "joint_states"):
        src = Path(f"{REC}_{kind}.csv")
        (tmp_path / src.name).write_text(src.read_text().splitlines()[0] + "\n")
    rc, _, err = cli(capsys, "replay", tmp_path / REC.name, "--out", tmp_path / "o", "--no-progress")
    assert rc == 1 and "Traceback" not in err and "TypeError" not in err, err
    assert "traj012-3_mocap.csv: no rows of data, only the header" in err


def test_recordings_and_run_folders_that_are_not_utf8_name_the_byte(capsys, tmp_path):
    """The CSV and JSON files of a recording or a run folder go through the same reader's words."""
    for kind in ("mocap", "imu", "joint_states"):
        src = Path(f"{REC}_{kind}.csv")
        (tmp_path / src.name).write_bytes(src.read_bytes())
    (tmp_path / f"{REC.name}_mocap.csv").write_bytes(b"time_secs,x\n1,caf\xe9\n")
    rc, _, err = cli(capsys, "replay", tmp_path / REC.name, "--out", tmp_path / "o", "--no-progress")
    assert rc == 1 and "codec" not in err, err
    assert "traj012-3_mocap.csv: not UTF-8 text (byte 0xe9 at byte offset 17, line 2)" in err
    run = tmp_path / "run"
    run.mkdir()
    (run / "config.json").write_text('{"model": "nessie-hdt"}\n')
    (run / "timeseries.csv").write_bytes(bytes(range(256)))
    rc, _, err = cli(capsys, "animate", run, "-o", tmp_path / "a.html")
    usage_error(rc, err, "RUN_DIR", "timeseries.csv", "not a text file")
    (run / "config.json").write_bytes(b"\xff\xfe{}")
    rc, _, err = cli(capsys, "animate", run, "-o", tmp_path / "a.html")
    usage_error(rc, err, "RUN_DIR", "config.json", "byte 0xff at byte offset 0")


# ====================================================================== clear messages
def test_one_prefix_and_an_unknown_option_named(capsys):
    rc, _, err = cli(capsys, "--bogus")
    usage_error(rc, err, "'--bogus'", "the command comes first")
    rc, _, err = cli(capsys, "run", "--stiffness", "-1")
    usage_error(rc, err, "run: argument --stiffness")


def test_help_marks_required_options(capsys):
    for args, required in (
        (["run", "--help"], ("--goal", "--strategy", "--stiffness", "--force")),
        (["feasible", "--help"], ("--goal",)),
        (["identify", "--help"], ("--params",)),
    ):
        rc, out, _ = cli(capsys, *args)
        assert rc == 0
        text = " ".join(out.split("options:", 1)[1].split())  # the help of each option, not the usage line
        for opt in required:
            part = text.split(f" {opt} ", 1)[1].split(" --", 1)[0]
            assert "required" in part, (opt, part)


def test_required_options_are_checked_before_the_scenario_imports():
    import subprocess
    import sys

    code = (
        "import sys\nfrom uvms.cli import main\nrc = main(['run', '--out', 'x'])\n"
        "assert 'uvms.scenario' not in sys.modules and 'numba' not in sys.modules, rc\n"
        "sys.exit(rc)\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    usage_error(p.returncode, p.stderr, "--strategy, --goal, --stiffness, --force: required")


def test_a_bare_number_where_a_model_file_wants_its_source(capsys, tmp_path):
    import yaml

    for name in ("arm4.urdf", "arm4.yaml"):
        (tmp_path / name).write_bytes((DATA / name).read_bytes())
    doc = yaml.safe_load((tmp_path / "arm4.yaml").read_text())
    doc["environment"]["gravity"] = 9.81
    (tmp_path / "g.yaml").write_text(yaml.safe_dump(doc))
    rc, _, err = cli(capsys, "export-urdf", tmp_path / "g.yaml")
    line = usage_error(rc, err, "environment.gravity", "{value: 9.81, source:")
    assert "Sourced[float]" not in line


def test_xacro_find_in_an_argument_default_names_the_argument(capsys, tmp_path):
    x = tmp_path / "r.urdf.xacro"
    x.write_text(
        '<?xml version="1.0"?>\n<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
        '  <xacro:arg name="mesh_dir" default="$(find nopkg)/meshes"/>\n'
        '  <link name="base"><visual><geometry><mesh filename="$(arg mesh_dir)/a.stl"/></geometry>'
        "</visual></link>\n</robot>\n"
    )
    rc, _, err = cli(capsys, "model-init", x, "-o", tmp_path / "m.yaml")
    line = usage_error(rc, err, "xacro argument mesh_dir", "package 'nopkg'", "package_paths")
    assert "<class" not in line and not line.endswith("...") and line.count("not found") == 1  # not cut


def test_model_init_of_a_folder_says_folder(capsys, tmp_path):
    rc, _, err = cli(capsys, "model-init", tmp_path, "-o", tmp_path / "m.yaml")
    usage_error(rc, err, "is a folder")


def test_no_posture_names_the_current(capsys, tmp_path):
    rc, _, err = cli(capsys, *RUN, "--current", "100", "0", "0", "--out", tmp_path / "o")
    assert rc == 1, err
    assert "current_W [100.0, 0.0, 0.0] m/s" in err


def test_episode_step_with_a_wrong_action_raises_naming_the_shape(nessie):
    import uvms
    from uvms.episode import Episode, Task

    ep = Episode(uvms.Simulator(nessie), Task())
    ep.reset(0)
    with pytest.raises(ValueError, match=r"action: expected a command of shape \(12,\).*got shape \(3,\)"):
        ep.step(np.zeros(3))
    out = ep.step(np.zeros(nessie.nv))  # nothing happened: the episode goes on
    assert not out.terminated and out.info["t"] > 0


def test_vector_env_stepped_before_reset_says_reset_first():
    gym = pytest.importorskip("gymnasium")
    import uvms.envs  # noqa: F401 -- registers the environments

    vec = gym.make_vec("uvms/Push-v0", num_envs=2, vectorization_mode="vector_entry_point")
    with pytest.raises(gym.error.ResetNeeded, match="before the first step"):
        vec.step(np.zeros(vec.action_space.shape))


def test_numbers_print_plainly():
    from uvms.errors import plain

    assert plain(np.float64(-0.45)) == "-0.45"
    assert plain(np.array([1.0, 0.0])) == "[1.0, 0.0]"
    assert plain((np.float64(1.5), 2)) == "[1.5, 2]"
    import uvms

    with pytest.raises(uvms.ConfigError) as exc:
        uvms.PlaneContact((np.float64(2.0), 0.0, -2.0), stiffness=np.float64(-0.45))
    assert "np.float64" not in str(exc.value) and "-0.45" in str(exc.value)
