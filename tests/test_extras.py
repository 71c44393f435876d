"""The light core and its extras (uvms.extras): a missing extra is one line naming it, the
extras' table agrees with pyproject.toml, and ``uvms run`` works with every extra missing,
writing the same bytes as with them."""

import importlib.metadata
import re
import subprocess
import sys
from pathlib import Path

import pytest
import tomllib

from uvms.extras import EXTRAS, MissingExtra, check, require

ROOT = Path(__file__).parent.parent
RUN = ["run", "--strategy", "coupled", "--goal", "2", "0", "-2", "--stiffness", "1e5", "--force", "50"]


def _blocked(modules, code: str, tmp_path) -> subprocess.CompletedProcess:
    """``code`` in a fresh interpreter in which ``modules`` cannot be imported (as if the extra
    that brings them were not installed: ``sys.modules[m] = None``)."""
    pre = "import sys\n" + "".join(f"sys.modules[{m!r}] = None\n" for m in modules)
    return subprocess.run([sys.executable, "-c", pre + code], capture_output=True, text=True, timeout=600, cwd=tmp_path)


def _cli(args) -> str:
    return f"from uvms.cli import main\nsys.exit(main({list(args)!r}))\n"


# (extra, the module hidden, the command line, the feature the line names)
CLI_CASES = [
    ("viz", "matplotlib", [*RUN, "--plots", "--out", "o"], "uvms run --plots"),
    ("mcap", "mcap_ros2", [*RUN, "--mcap", "--out", "o"], "uvms run --mcap"),
    ("studies", "pandas", ["sweep", "spec.yaml"], "uvms sweep"),
    ("dask", "distributed", ["sweep", "spec.yaml", "--scheduler", "tcp://127.0.0.1:1"], "uvms sweep --scheduler"),
    ("urdf", "trimesh", ["model-init", "robot.urdf", "-o", "m.yaml"], "uvms model-init"),
    ("bench", "mujoco", ["bench"], "uvms bench"),
    ("viz", "markdown", ["reproduce", "--quick", "--out", "o"], "uvms reproduce"),
]


@pytest.mark.parametrize("extra,module,args,what", CLI_CASES, ids=[f"{c[0]}-{c[3]}" for c in CLI_CASES])
def test_a_missing_extra_is_one_line_naming_it(tmp_path, extra, module, args, what):
    """The command stops before any work with exit status 2 and one line on stderr:
    ``uvms: error: <feature>: install uvms[<extra>] (<module> is not installed)``."""
    p = _blocked([module], _cli(args), tmp_path)
    assert p.returncode == 2, p.stderr
    assert p.stderr.splitlines() == [f"uvms: error: {what}: install uvms[{extra}] ({module} is not installed)"]
    assert not any((tmp_path / "o").glob("*")), "nothing written"


# (extra, the module hidden, Python code that needs it)
API_CASES = [
    ("viz", "matplotlib", "import uvms.viz.plots"),
    ("studies", "pandas", "import uvms.experiments.reproduce"),
    ("studies", "pandas", "from uvms.sim.result import TimeSeries\nTimeSeries.to_pandas(None)"),
    ("gym", "gymnasium", "import uvms.envs\nuvms.envs.register_envs()"),
    ("gym", "gymnasium", "import uvms.envs.vector"),
    ("urdf", "xacro", "from uvms.model.urdf import _expand_xacro\n_expand_xacro('r.xacro', None, {})"),
    ("mcap", "mcap_ros2", "from uvms.viz.mcap import _Out\n_Out(None)"),
    ("dask", "distributed", "from uvms.experiments.sweep import _dask_client\n_dask_client('tcp://x:1')"),
    (
        "rl",
        "stable_baselines3",
        f"import runpy\nrunpy.run_path({str(ROOT / 'examples' / 'train_ppo.py')!r})['main']([])",
    ),
]


@pytest.mark.parametrize("extra,module,code", API_CASES, ids=[f"{c[0]}-{c[2].splitlines()[0]}" for c in API_CASES])
def test_the_api_raises_an_import_error_naming_the_extra(tmp_path, extra, module, code):
    """From Python a missing extra is a MissingExtra: an ImportError (what import-guarding code
    catches) and a uvms.UVMSError, whose one-line message names the extra to install."""
    catch = (
        "import uvms\nfrom uvms.extras import MissingExtra\ntry:\n"
        + "".join(f"    {ln}\n" for ln in code.splitlines())
        + "except MissingExtra as e:\n"
        "    assert isinstance(e, ImportError) and isinstance(e, uvms.UVMSError)\n"
        "    print(e.extra, e.module, e, sep='|')\n"
    )
    p = _blocked([module], catch, tmp_path)
    assert p.returncode == 0, p.stderr
    got_extra, got_module, msg = p.stdout.strip().split("|")
    assert (got_extra, got_module) == (extra, module)
    assert re.fullmatch(rf".+: install uvms\[{extra}\] \({module} is not installed\)", msg), msg


def test_require_passes_other_import_errors_through():
    """Only a missing module of the named extra becomes MissingExtra: a module of no extra (a
    typo, a broken install) is the ImportError it was."""
    with pytest.raises(ModuleNotFoundError) as info:
        with require("viz", "x"):
            import uvms_no_such_module  # noqa: F401
    assert not isinstance(info.value, MissingExtra)
    with pytest.raises(ValueError, match="unknown extra 'vis'"):
        with require("vis", "x"):
            pass
    check("viz", "x", ("matplotlib",))  # installed here: nothing raised
    with pytest.raises(ValueError, match="not a module of uvms"):
        check("viz", "x", ("numpy",))


def _requirement_names(extras: dict, name: str) -> set[str]:
    """The distributions the extra ``name`` installs, self-references (uvms[a,b]) followed."""
    out = set()
    for req in extras[name]:
        m = re.match(r"([A-Za-z0-9_.-]+)(\[([^\]]+)\])?", req)
        dist = m.group(1).lower().replace("_", "-")
        if dist == "uvms":
            for sub in m.group(3).split(","):
                out |= _requirement_names(extras, sub.strip())
        else:
            out.add(dist)
    return out


def test_the_extras_table_is_pyprojects():
    """Each extra of uvms.extras.EXTRAS is an optional-dependencies entry of pyproject.toml that
    installs a distribution of each of its modules (for the modules installed here); no core
    dependency is an extra's; `all` holds every extra."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = project["optional-dependencies"]
    dists = importlib.metadata.packages_distributions()
    core = {re.match(r"[A-Za-z0-9_.-]+", r).group(0).lower() for r in project["dependencies"]}
    for extra, modules in EXTRAS.items():
        names = _requirement_names(extras, extra)
        assert names <= _requirement_names(extras, "all"), extra
        for module in modules:
            provides = {d.lower().replace("_", "-") for d in dists.get(module, [])}
            if provides:  # (one module may come in several distributions: mujoco, mujoco-studio)
                assert provides & names, (extra, module, provides)
                assert not provides & core, (extra, module)


def _without_wall_time(path: Path) -> bytes:
    """summary.json without its one measured entry (``wall_time_s``, the run's wall-clock time)."""
    return re.sub(rb'\n  "wall_time_s": [^\n]*', b"", path.read_bytes())


def test_uvms_run_needs_no_extra_and_writes_the_same_bytes(tmp_path):
    """``uvms run`` at its default options (summary, CSV, animation) with every extra's modules
    missing, as after ``pip install uvms``: it runs, imports none of them, and its timeseries.csv
    (written without pyarrow) and summary.json (but for its wall time) are byte for byte those
    of the run with every extra installed."""
    blocked = sorted({m for ms in EXTRAS.values() for m in ms})
    args = [*RUN, "--duration", "2"]
    code = (
        f"from uvms.cli import main\nrc = main({[*args, '--out', 'core']!r})\n"
        f"print(sorted(m for m in sys.modules if m.partition('.')[0] in {blocked!r} and sys.modules[m]))\n"
        "sys.exit(rc)\n"
    )
    core = _blocked(blocked, code, tmp_path)
    assert core.returncode in (0, 1), core.stderr  # (1: a 2 s run does not reach the goal)
    assert core.stdout.splitlines()[-1] == "[]"
    full = _blocked([], _cli([*args, "--out", "full"]), tmp_path)
    assert full.returncode == core.returncode, full.stderr
    a, b = tmp_path / "core", tmp_path / "full"
    assert (a / "timeseries.csv").read_bytes() == (b / "timeseries.csv").read_bytes()
    assert _without_wall_time(a / "summary.json") == _without_wall_time(b / "summary.json")
    assert b"wall_time_s" not in _without_wall_time(a / "summary.json")
    assert (a / "animation.html").stat().st_size > 0
