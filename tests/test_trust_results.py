"""Trust, second pass: no silent wrong result and no ignored option. Every input uvms cannot use
as given is refused (one line, exit status 2, the folder as it was) instead of giving a number
that means nothing or an output that does not depend on it.

The command line in this process (``uvms.cli.main``) where only the message and the folder are
the subject, in a subprocess where the process is (a scheduler that does not answer); the API
through the API. Short simulations only (0.5 s simulated)."""

from __future__ import annotations

import hashlib
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import uvms
from uvms.cli import main
from uvms.errors import ConfigError, ModelError

RUN = [
    "run",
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
    "--duration",
    "0.5",
]


def cli(capsys, *args):
    """``uvms ARGS`` in this process: (exit status, stdout, stderr)."""
    try:
        rc = main([str(a) for a in args])
    except SystemExit as exc:  # argparse
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err


def refused(rc, err, *words) -> str:
    """Exit status 2 with one line on stderr, no traceback, holding ``words``."""
    lines = [ln for ln in err.splitlines() if ln.strip() and "%|" not in ln]
    assert rc == 2, err
    assert len(lines) == 1 and "Traceback" not in err, err
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


def snapshot(folder: Path) -> dict:
    """Every file and folder under ``folder`` (sha256 of the files): "left as it was" made exact."""
    if not folder.exists():
        return {}
    return {
        p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else "dir"
        for p in sorted(folder.rglob("*"))
        if p.name != ".uvms.lock"
    }


# ====================================================================== a direction is a direction
@pytest.mark.parametrize("scale", [1e160, 1e-300, 3.0])
def test_a_normal_of_any_length_is_its_direction(scale):
    """``--normal 1e160 0 0`` and ``1e-300 0 0`` are ``1 0 0``, bit for bit (no overflow to a
    zero vector, no underflow to a "zero" normal); any direction keeps its unit length."""
    from uvms.rotations import unit_vector
    from uvms.sim import PlaneContact

    np.testing.assert_array_equal(unit_vector((scale, 0.0, 0.0)), [1.0, 0.0, 0.0])
    u = unit_vector((3 * scale, -4 * scale, 0.0))
    np.testing.assert_allclose(u, [0.6, -0.8, 0.0], rtol=1e-15)
    assert abs(np.linalg.norm(u) - 1.0) < 1e-15
    np.testing.assert_array_equal(
        PlaneContact((2.0, 0.0, -2.0), (scale, 0.0, 0.0)).array(),
        PlaneContact((2.0, 0.0, -2.0), (1.0, 0.0, 0.0)).array(),
    )
    for bad in [(0.0, 0.0, 0.0), (math.inf, 0.0, 0.0), (1.0, 0.0)]:
        with pytest.raises(ValueError, match="normal_W"):
            unit_vector(bad, "normal_W")


def test_feasible_force_of_a_huge_normal_is_that_of_its_direction(capsys):
    """The feasible force for ``--normal 1e160 0 0`` is the one for ``1 0 0`` (70.6 N at the
    default goal), not an overflowed 7e30 N."""
    forces = []
    for n in (("1", "0", "0"), ("1e160", "0", "0"), ("1e-300", "0", "0")):
        rc, out, err = cli(capsys, "feasible", "--goal", "2", "0", "-2", "--normal", *n, "--json")
        assert rc == 0 and "Traceback" not in err, err
        forces.append(json.loads(out)["force_n"])
    assert forces[0] == forces[1] == forces[2] and 1.0 < forces[0] < 1e4


# ====================================================================== one validation of a description
BAD_URDF = """<robot name="r">
  <link name="base"><inertial><mass value="10"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><box size="1 0.5 0.4"/></geometry></collision></link>
  <link name="l1">{inertial}
    <collision><geometry><cylinder radius="0.05" length="0.3"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="{lower}" upper="{upper}" effort="10" velocity="1"/></joint>
</robot>
"""
INERTIAL = '<inertial><mass value="{m}"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>'


@pytest.mark.parametrize(
    "case,fields,words",
    [
        ("lower-above-upper", dict(inertial=INERTIAL.format(m=1), lower=1, upper=-1), ["j1", "lower < upper"]),
        ("zero-mass", dict(inertial=INERTIAL.format(m=0), lower=-1, upper=1), ["l1", "has no mass"]),
        ("massless-link", dict(inertial="", lower=-1, upper=1), ["l1", "has no mass"]),
    ],
)
def test_model_init_refuses_what_load_model_refuses(tmp_path, capsys, case, fields, words):
    """model-init writes no model file from a description load_model refuses, and says the same."""
    urdf = tmp_path / f"{case}.urdf"
    urdf.write_text(BAD_URDF.format(**fields))
    with pytest.raises(ModelError) as exc:
        uvms.load_model(urdf)
    out = tmp_path / "model.yaml"
    rc, _, err = cli(capsys, "model-init", urdf, "-o", out)
    line = refused(rc, err, *words)
    assert line == f"uvms: error: {exc.value}"  # the same check, the same words
    assert not out.exists()
    good = tmp_path / "good.urdf"  # the same description made valid is written
    good.write_text(BAD_URDF.format(inertial=INERTIAL.format(m=1), lower=-1, upper=1))
    rc, _, err = cli(capsys, "model-init", good, "-o", out)
    assert rc == 0 and out.is_file(), err


# ====================================================================== a name is a name
@pytest.mark.parametrize("name", ["../../evil", "/abs/path", "a/b", "a\\b", "..", "."])
def test_a_sweep_name_is_never_a_path(tmp_path, capsys, monkeypatch, name):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.yaml").write_text(json.dumps({"name": name, "base": {"duration": 0.5}}))
    before = snapshot(tmp_path)
    rc, _, err = cli(capsys, "sweep", "s.yaml", "--workers", "1", "--no-progress")
    refused(rc, err, "s.yaml", "'name'", "path separator")
    assert snapshot(tmp_path) == before and not Path("/abs/path").exists()


# ====================================================================== options that would do nothing
@pytest.mark.parametrize(
    "extra,words",
    [
        (["--sensor-noise-scale", "2"], ["--sensor-noise-scale", "sensors are off"]),
        (["--sensor-latency", "0.1"], ["--sensor-latency", "sensors are off"]),
        (["--threshold", "0.5"], ["--threshold", "only the decoupled strategy"]),
        (["--arm-path", "joint"], ["--arm-path", "only the decoupled strategy"]),
        (["--controller", "uvms.sim:ZeroController", "--threshold", "0.5"], ["--threshold", "--controller"]),
        (
            ["--controller", "uvms.sim:ZeroController", "--decomposition", "reachable"],
            ["--decomposition", "--controller"],
        ),
    ],
)
def test_run_refuses_options_that_would_do_nothing(tmp_path, capsys, extra, words):
    out = tmp_path / "r"
    rc, _, err = cli(capsys, *RUN, *extra, "--out", out)
    refused(rc, err, *words)
    assert not out.exists()


def test_scenario_keys_that_would_do_nothing_are_refused(tmp_path, capsys):
    """A --config key the run would not use is refused the same way, naming the key."""
    for key, value in (("sensor_seed", 3), ("odometry_hold", False), ("sensor_joint_rates", "encoders")):
        cfg = tmp_path / f"{key}.yaml"
        cfg.write_text(json.dumps({key: value, "duration": 0.5}))
        rc, _, err = cli(capsys, "run", "--config", cfg, "--out", tmp_path / key)
        refused(rc, err, f"--config key '{key}'", "sensors are off")
    cfg.write_text(json.dumps({"thrusters": True, "duration": 0.5}))
    rc, _, err = cli(capsys, "run", "--config", cfg, "--controller", "uvms.sim:ZeroController", "--out", tmp_path / "t")
    refused(rc, err, "'thrusters'", "--controller")


def test_a_sweep_refuses_sensor_parameters_with_the_sensors_off(tmp_path, capsys):
    """A grid over the noise with the sensors off would be three identical runs."""
    spec = tmp_path / "sn.yaml"
    spec.write_text(json.dumps({"name": "sn", "base": {"duration": 0.5}, "grid": {"sensor_noise_scale": [1, 2]}}))
    rc, _, err = cli(capsys, "sweep", spec, "--out", tmp_path / "o", "--workers", "1", "--no-progress")
    refused(rc, err, "run 1", "parameter 'sensor_noise_scale'", "sensors are off")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("strategy", ["coupled", "free"])
def test_feasible_refuses_a_threshold_as_run_does(capsys, strategy):
    """One rule (uvms.scenario.feasibility.decoupled_only): the words of uvms run's refusal."""
    rc, _, err = cli(capsys, "feasible", "--goal", "2", "0", "-2", "--strategy", strategy, "--threshold", "0.5")
    line = refused(rc, err, "--threshold", "only the decoupled strategy uses it", f"the {strategy} strategy")
    if strategy == "coupled":
        rc, _, err = cli(capsys, *RUN, "--threshold", "0.5")
        assert refused(rc, err) == line


@pytest.mark.parametrize(
    "args,words",
    [
        (["animate", "somewhere", "--overwrite"], ["--overwrite", "-o"]),
        (["export-urdf", "--overwrite"], ["--overwrite", "-o"]),
        (["replay", "x", "--animate-run", "x", "--no-animation"], ["--animate-run", "--no-animation"]),
        (["sweep", "s.yaml", "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], ["--workers", "--scheduler"]),
        (["reproduce", "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], ["--workers", "--scheduler"]),
        (
            ["identify", "x", "--params", "p.yaml", "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"],
            ["--workers", "--scheduler"],
        ),
        (["tune", "t.yaml", "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], ["--workers", "--scheduler"]),
        (["benchmark", "--quick", "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], ["--workers", "--scheduler"]),
    ],
)
def test_every_command_refuses_an_option_that_would_do_nothing(tmp_path, capsys, monkeypatch, args, words):
    monkeypatch.chdir(tmp_path)
    before = snapshot(tmp_path)
    rc, _, err = cli(capsys, *args)
    refused(rc, err, *words)
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize(
    "command",
    [
        ["reproduce", "--quick"],
        ["sweep", "s.yaml"],
        ["replay", "x"],
        ["identify", "x", "--params", "p.yaml"],
        ["tune", "t.yaml"],
        ["benchmark", "--quick"],
    ],
)
@pytest.mark.parametrize("n", ["0", "257", "99999", "1.5"])
def test_workers_follow_one_rule_in_every_command(capsys, command, n):
    rc, _, err = cli(capsys, *command, "--workers", n)
    refused(rc, err, "--workers", "from 1 to 256")


def test_workers_follow_the_same_rule_in_the_library(tmp_path):
    from uvms.experiments.pool import MAX_WORKERS, check_workers
    from uvms.experiments.replay import Pool
    from uvms.experiments.sweep import run_sweep

    assert check_workers(MAX_WORKERS) == MAX_WORKERS == 256
    for bad in (0, MAX_WORKERS + 1, True, 2.0):
        with pytest.raises(ConfigError, match="workers: expected a whole number from 1 to 256"):
            run_sweep([{"duration": 0.5}], tmp_path / "s", workers=bad)
        with pytest.raises(ConfigError, match="workers"):
            Pool(bad)
    assert not (tmp_path / "s").exists()


# ====================================================================== the scheduler is used or refused
def _no_scheduler(*args, cwd):
    """``python -m uvms ARGS`` with a scheduler that refuses connections (1 s to give up)."""
    env = {**os.environ, "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "1s"}
    p = subprocess.run(
        [sys.executable, "-m", "uvms", *map(str, args), "--scheduler", "tcp://127.0.0.1:1", "--no-progress"],
        capture_output=True,
        text=True,
        env=env,
        cwd=cwd,
        timeout=600,
    )
    return p.returncode, p.stderr


def test_a_scheduler_that_does_not_answer_leaves_every_folder_as_it_was(tmp_path):
    """sweep and reproduce (with --sensing too) use --scheduler or refuse it: nothing is claimed,
    written or removed (a --force sweep's runs kept) when it cannot be reached."""
    pytest.importorskip("distributed")
    (tmp_path / "a.yaml").write_text(json.dumps({"name": "a", "base": {"duration": 0.5}}))
    (tmp_path / "b.yaml").write_text(json.dumps({"name": "b", "base": {"duration": 0.6}}))
    rc, err = _no_scheduler("sweep", "a.yaml", "--out", "new", cwd=tmp_path)
    refused(rc, err, "--scheduler", "cannot connect")
    assert not (tmp_path / "new").exists()
    assert (
        main(["sweep", str(tmp_path / "a.yaml"), "--out", str(tmp_path / "old"), "--workers", "1", "--no-progress"])
        == 0
    )  # the folder holds sweep a
    before = snapshot(tmp_path / "old")
    rc, err = _no_scheduler("sweep", "b.yaml", "--out", "old", "--force", cwd=tmp_path)
    refused(rc, err, "--scheduler", "cannot connect")
    assert snapshot(tmp_path / "old") == before
    for extra in ([], ["--sensing"]):
        rc, err = _no_scheduler("reproduce", "--quick", *extra, "--out", "rep", cwd=tmp_path)
        refused(rc, err, "--scheduler", "cannot connect")
        assert not (tmp_path / "rep").exists()
    rc, err = _no_scheduler("benchmark", "--quick", "--out", "bench", cwd=tmp_path)
    refused(rc, err, "--scheduler", "cannot connect")
    assert not (tmp_path / "bench").exists()


# ====================================================================== a rerun refused before any work
def test_a_rerun_that_will_be_refused_is_refused_before_the_simulation(tmp_path, capsys):
    """A figure of --plots in the folder that the earlier run did not record: refused before the
    controller is ever built (its module writes a marker when it is)."""
    mod = tmp_path / "marked.py"
    mod.write_text(
        "import numpy as np\nfrom pathlib import Path\n"
        "def zero(meas):\n    Path(__file__).with_name('called').touch()\n    return np.zeros(len(meas.v))\n"
    )
    out = tmp_path / "r"
    args = [*RUN, "--controller", f"{mod}:zero", "--no-animation", "--out", out]
    rc, _, err = cli(capsys, *args)
    assert rc == 1 and (tmp_path / "called").is_file(), err  # 0.5 s: no contact
    (tmp_path / "called").unlink()
    (out / "force.png").write_text("the user's own figure\n")
    before = snapshot(out)
    rc, _, err = cli(capsys, *args, "--plots")
    refused(rc, err, "force.png", "not a file of the earlier run")
    assert not (tmp_path / "called").exists() and snapshot(out) == before


# ====================================================================== the Python API
def test_dynamics_with_an_overflowing_result_raise_naming_the_argument():
    model = uvms.load_model("nessie-hdt")
    data = model.create_data()
    q, zero = model.neutral(), np.zeros(model.nv)
    huge = np.full(model.nv, 1e200)
    with pytest.raises(ValueError, match=r"^v: the result is not finite"):
        uvms.bias_forces(model, data, q, huge)
    with pytest.raises(ValueError, match=r"^v: the result is not finite"):
        uvms.inverse_dynamics(model, data, q, huge, zero)
    with pytest.raises(ValueError, match=r"^tau: the result is not finite"):
        uvms.forward_dynamics(model, data, q, zero, np.full(model.nv, 1e308))
    with pytest.raises(ValueError, match=r"^v: the result is not finite"):
        uvms.kinetic_energy(model, data, q, huge)
    v = np.linspace(-0.3, 0.3, model.nv)  # and a physical state's answer is the unchecked one
    np.testing.assert_array_equal(uvms.bias_forces(model, data, q, v), uvms.inverse_dynamics(model, data, q, v, zero))


def test_package_paths_take_one_path_or_a_list(tmp_path):
    """A string is one folder (searched as a whole), not its characters; a list is searched in turn."""
    urdf = tmp_path / "mesh.urdf"
    urdf.write_text(
        '<robot name="m"><link name="a"><visual><geometry><mesh filename="package://nopkg/a.stl"/>'
        "</geometry></visual></link></robot>"
    )
    meshes = tmp_path / "my meshes"
    meshes.mkdir()
    for paths in (str(meshes), meshes, [str(meshes)]):
        with pytest.raises(ModelError) as exc:
            uvms.load_model(urdf, package_paths=paths)
        assert str(meshes) in str(exc.value) and "nopkg" in str(exc.value)
    for bad in (3, [3]):
        with pytest.raises(TypeError, match="package_paths"):
            uvms.load_model(urdf, package_paths=bad)
    with pytest.raises(TypeError, match="xacro_args"):
        uvms.load_model(urdf, xacro_args="a:=b")


@pytest.mark.parametrize("nv", [-1, 0, 5, True, 12.0, "12"])
def test_zero_controller_needs_a_velocity_count(nv):
    with pytest.raises(ValueError, match="^nv: "):
        uvms.ZeroController(nv)
    assert uvms.ZeroController(np.int64(12))(None).shape == (12,)


# ====================================================================== environments
@pytest.mark.parametrize(
    "kwargs,words",
    [
        (dict(normalize="no"), "normalize: expected True or False"),
        (dict(normalize=1), "normalize: expected True or False"),
        (dict(dt=True), "dt: expected a positive step"),
        (dict(control_rate="10"), "control_rate: expected a positive rate"),
        (dict(randomize={"joint_noise_rad": True}), "joint_noise_rad"),
        (dict(goal_noise_m=True), "goal_noise_m"),
    ],
)
def test_environment_options_are_strictly_typed(kwargs, words):
    import gymnasium as gym

    import uvms.envs  # noqa: F401

    with pytest.raises(ConfigError, match=words):
        gym.make("uvms/Reach-v0", **kwargs)


def test_push_environment_bools_are_strict():
    import gymnasium as gym

    import uvms.envs  # noqa: F401

    with pytest.raises(ConfigError, match="normalize: expected True or False"):
        gym.make("uvms/Push-v0", normalize="no")


def test_reset_refuses_unknown_options():
    import gymnasium as gym

    import uvms.envs  # noqa: F401
    from uvms.envs.env import RESET_OPTIONS

    env = gym.make("uvms/Reach-v0")
    with pytest.raises(ConfigError, match="options: unknown option 'bogus'.*" + ", ".join(RESET_OPTIONS)):
        env.reset(options={"bogus": 1})
    a, _ = env.reset(seed=3, options={})
    b, _ = env.reset(seed=3)
    np.testing.assert_array_equal(a, b)
    venv = gym.make_vec("uvms/Reach-v0", num_envs=2, vectorization_mode="vector_entry_point")
    with pytest.raises(ConfigError, match="options: unknown option 'bogus'"):
        venv.reset(options={"bogus": 1})


# ====================================================================== NEES only where there is noise
def test_no_nees_without_noise():
    """At noise x0 the filter's covariance is its floor: the NEES is NaN (null in summary.json);
    with noise it is a finite, positive figure."""
    from uvms.experiments.sensing_study import study_table
    from uvms.scenario import run_scenario

    base = dict(sensors="nominal", duration=0.5)
    exact = run_scenario({**base, "sensor_noise_scale": 0.0})
    noisy = run_scenario({**base, "sensor_noise_scale": 1.0})
    assert math.isnan(exact.summary["nav_nees_mean"])
    assert np.isnan(np.asarray(exact.result.extra["nav_nees"], dtype=float)).all()
    assert 0.0 < noisy.summary["nav_nees_mean"] < math.inf
    from uvms.files import dumps

    assert json.loads(dumps(exact.summary))["nav_nees_mean"] is None
    df = study_table(
        [{"sensor_noise_scale": 0.0, "nav_nees_mean": 12270.2}, {"sensor_noise_scale": 1.0, "nav_nees_mean": 9.8}]
    )
    assert math.isnan(df["nav_nees_mean"][0]) and df["nav_nees_mean"][1] == 9.8  # a run cached before


@pytest.mark.parametrize(
    "extra,key", [({"robust": "no"}, "robust"), ({"folds": "4"}, "folds"), ({"weights": {"x_m": True}}, "weights.x_m")]
)
def test_identify_spec_values_are_strictly_typed(extra, key):
    """As scenario values: "no" is not false, "4" not 4, true not a weight."""
    from uvms.experiments.identify import parse_spec

    base = {"parameters": {"a": {"path": "x", "bounds": [0, 1]}}}
    assert parse_spec(base).robust is True
    with pytest.raises(ConfigError, match=f"'{key}'"):
        parse_spec({**base, **extra})


@pytest.mark.parametrize("kw", [dict(dt=True), dict(control_rate="10"), dict(control_rate=False)])
def test_simulator_steps_and_rates_are_numbers(kw):
    """True is not a 1 s step, "10" not a rate: refused naming the argument, as the envs' options."""
    model = uvms.load_model("nessie-hdt")
    with pytest.raises(ConfigError, match=f"^{next(iter(kw))}: expected a positive"):
        uvms.Simulator(model, **kw)
    with pytest.raises(ConfigError, match="^duration: expected a positive time"):
        uvms.simulate(uvms.Simulator(model), uvms.ZeroController(model.nv), True)
