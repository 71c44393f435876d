"""Parameter sweeps: expand a YAML specification into runs, execute them in parallel, keep the results.

Specification (YAML, validated; an unknown key is an error)::

    name: gain-robustness          # required
    runner: scenario               # "scenario" (default: uvms.scenario) or "settle"
    base:                          # the scenario every run starts from (ScenarioConfig keys)
      strategy: coupled
      goal: [2.0, 0.0, -2.0]
      duration: 150.0
    grid:                          # cartesian product, in the order written (last key fastest)
      gains.smc.c2.0: [0.25, 0.5, 1.0]       # one element of a list, even one not in base
      goal: [[2, 0, -2], [4, 2, -3]]         # or the whole list
      stiffness: [1.0e3, 1.0e5]              # dotted path into nested mappings
    random:                        # Monte-Carlo draws, combined with every grid point
      samples: 20
      seed: 1
      parameters:
        mismatch.damping_scale: {uniform: [0.7, 1.3]}
        current_W.0: {normal: [0.0, 0.05]}
        gains.smc.k.2: {loguniform: [60.0, 260.0]}
        normal_priority: {choice: [force, position]}

A path names a key of the runner's configuration (``ScenarioConfig`` for the scenario runner,
docs/scenario.md); a list element (``gains.smc.c2.0``) that the base leaves out starts from the
configuration's default list, so only that element changes. A 3-vector such as
``gains.smc.c2`` takes three numbers, not one.

Random draws use ``numpy.random.default_rng(seed)``: sample by sample, and inside a sample one
draw per parameter in sorted path order, so the first N samples never change when ``samples``
grows. With both ``grid`` and ``random`` the runs are grid-major: every grid point gets the same
``samples`` draws (common random numbers).

Each run is keyed by :func:`run_key`, a hash of its full expanded configuration. Output::

    DIR/sweep.json                     name, runner and the run keys in expansion order
    DIR/spec.yaml                      the specification (``uvms sweep``)
    DIR/runs/<key>/config.json         the expanded configuration
    DIR/runs/<key>/timeseries.parquet  the run's time series (when the runner returned one)
    DIR/runs/<key>/run.json            package version and sha256 of every file of the run
    DIR/runs/<key>/summary.json        the runner's summary + run_key, status ("ok" | "error"),
                                       error, error_type, wall_time_s -- moved in last
    DIR/summary.csv                    one row per run in expansion order, rewritten at the end

Every file is written to a temporary name and moved into place with ``os.replace``, so a killed
sweep never leaves a half-written file. A rerun skips runs that are cached: ``summary.json``
present and every file matching the sha256 in ``run.json``, written by the same code
(``uvms.__version__`` plus a digest of the package's source and model files); finished runs (status ok) always, failed runs unless ``retry_failed``.
A cached run that fails this check (a corrupt parquet, a deleted config.json, older code) is
run again and reported. A folder that holds another sweep (other run keys) is refused unless
``force``, which removes the runs the new sweep does not share (uvms's run folders only). The
folder is locked while a sweep runs (:class:`uvms.files.FolderLock`): a second process into it
is refused; a ``runs`` or ``runs/<key>`` that is a file is refused, not removed. Run keys read
whole numbers as floats: ``1.0e5``, ``100000.0`` and ``100000`` are one run. A run that raises is
recorded as an error and the sweep goes on; a worker process that dies (segfault, ``os._exit``,
out-of-memory kill) costs only the run it was executing ("worker died"), the other runs are
resubmitted on a fresh pool.

Runners are top-level functions ``runner(config: dict) -> (summary: dict, timeseries)`` where
``timeseries`` is a :class:`pandas.DataFrame`, an object with ``to_pandas()`` or ``None``.
"""

from __future__ import annotations

import copy
import functools
import hashlib
import importlib.util
import itertools
import json
import math
import os
import re
import sys
import time
import uuid
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import yaml
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PrivateAttr,
    ValidationError,
    field_validator,
    model_validator,
)

from uvms.errors import ConfigError, format_validation_error
from uvms.experiments.pool import MAX_WORKERS, check_workers, kill_pool, process_pool
from uvms.files import (
    MANIFEST,
    FolderLock,
    atomic_write,
    check_output_dir,
    is_empty_dir,
    read_yaml,
    sha256,
    verify_manifest,
    yaml_error,
)
from uvms.model import DEFAULT_MODEL

__all__ = [
    "SweepSpec",
    "RandomSpec",
    "Distribution",
    "load_spec",
    "parse_spec",
    "expand",
    "run_key",
    "run_sweep",
    "summary_table",
    "flatten_config",
    "default_runner",
    "settle_runner",
    "RUNNERS",
    "resolve_runner",
    "validate_configs",
    "canonical_json",
    "SettleConfig",
    "yaml_loader",
    "yaml_error",
    "EXECUTION_LOG_ENV",
    "load_yaml_mapping",
    "check_sweep_folder",
]

#: Environment variable: when set, :func:`settle_runner` appends the run key of every run it
#: starts to this file (one line each). A testing aid to count executions across processes.
EXECUTION_LOG_ENV = "UVMS_SWEEP_EXECUTION_LOG"

WORKER_DIED = "WorkerDied"
_KEY_LEN = 16


# ============================================================================ YAML
class _SpecLoader(yaml.SafeLoader):
    """Safe YAML with two fixes: every number in exponent notation is a float, as in YAML 1.2 and
    Python (YAML 1.1 reads ``1e-3``, ``1.0e5`` and ``.5e3`` as strings: it wants a dot and a signed
    exponent), so ``1.0e5`` and ``100000.0`` are one value; and a key that appears twice in one
    mapping is an error instead of silently keeping the last value."""


_SpecLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?([0-9][0-9_]*(\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+.0123456789"),
)


def _construct_mapping(loader, node):
    loader.flatten_mapping(node)
    seen = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=True)
        try:
            dup = key in seen
            seen.add(key)
        except TypeError:
            continue
        if dup:
            raise yaml.constructor.ConstructorError(
                "while constructing a mapping", node.start_mark, f"found duplicate key {key!r}", key_node.start_mark
            )
    return loader.construct_mapping(node, deep=True)


_SpecLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def yaml_loader() -> type:
    """The YAML loader of specifications and scenario files: safe, ``1e-3`` a float, no repeated keys."""
    return _SpecLoader


def load_yaml_mapping(path: str | Path, arg: str) -> dict:
    """A YAML file holding one mapping (``1e-3`` read as a number, a repeated key an error)."""
    data = read_yaml(path, arg, "a YAML file", loader=yaml_loader())
    if data is None:  # an empty file (or only comments): not a silent run on the defaults
        raise ConfigError(f"{arg} {path}: the file is empty; expected a mapping of keys")
    if not isinstance(data, dict):
        raise ConfigError(f"{arg} {path}: expected a mapping of keys, got {type(data).__name__}")
    return data


# ============================================================================ spec
_DISTRIBUTIONS = {
    "uniform": "{uniform: [lo, hi]}",
    "normal": "{normal: [mean, std]}",
    "choice": "{choice: [a, b, ...]}",
    "loguniform": "{loguniform: [lo, hi]} with 0 < lo",
}
_PATH_RE = re.compile(r"^[^.\s]+(\.[^.\s]+)*$")


def _check_path(path: Any) -> str:
    if not isinstance(path, str) or not _PATH_RE.match(path):
        raise ValueError(f"parameter path {path!r}: expected dotted keys such as 'gains.c2' or 'goal.0'")
    return path


def _check_values(v: Any) -> list:
    if not isinstance(v, list):
        raise ValueError(f"expected a list of values, got {v!r}")
    if not v:
        raise ValueError("expected a non-empty list of values")
    return v


ParamPath = Annotated[str, BeforeValidator(_check_path)]
GridValues = Annotated[list[Any], BeforeValidator(_check_values)]


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


class Distribution(BaseModel):
    """One random parameter: ``{uniform: [lo, hi]}``, ``{normal: [mean, std]}``,
    ``{choice: [a, b, ...]}`` or ``{loguniform: [lo, hi]}``."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    kind: Literal["uniform", "normal", "choice", "loguniform"]
    args: tuple[Any, ...]

    @model_validator(mode="before")
    @classmethod
    def _one_key(cls, data):
        if isinstance(data, Distribution):
            return data
        expected = "expected one of " + ", ".join(_DISTRIBUTIONS.values())
        if not isinstance(data, dict) or len(data) != 1:
            raise ValueError(f"{expected}; got {data!r}")
        ((kind, args),) = data.items()
        if kind not in _DISTRIBUTIONS:
            raise ValueError(f"unknown distribution {kind!r}: {expected}")
        if not isinstance(args, list):
            raise ValueError(f"{kind}: expected {_DISTRIBUTIONS[kind]}, got {args!r}")
        if kind == "choice":
            if not args:
                raise ValueError("choice: expected a non-empty list of values")
        else:
            if len(args) != 2 or not all(_is_number(a) for a in args):
                raise ValueError(f"{kind}: expected {_DISTRIBUTIONS[kind]} with two finite numbers, got {args!r}")
            a, b = args
            if kind in ("uniform", "loguniform") and a > b:
                raise ValueError(f"{kind}: expected lo <= hi, got [{a}, {b}]")
            if kind == "loguniform" and a <= 0:
                raise ValueError(f"loguniform: expected 0 < lo, got lo = {a}")
            if kind == "normal" and b < 0:
                raise ValueError(f"normal: expected std >= 0, got {b}")
        return {"kind": kind, "args": tuple(args)}

    def draw(self, rng: np.random.Generator) -> Any:
        a = self.args
        if self.kind == "uniform":
            return float(rng.uniform(a[0], a[1]))
        if self.kind == "normal":
            return float(rng.normal(a[0], a[1]))
        if self.kind == "loguniform":
            return float(math.exp(rng.uniform(math.log(a[0]), math.log(a[1]))))
        return copy.deepcopy(a[int(rng.integers(len(a)))])


class RandomSpec(BaseModel):
    """``random:`` block: ``samples`` draws with ``numpy.random.default_rng(seed)``."""

    model_config = ConfigDict(extra="forbid")
    samples: int = Field(strict=True, ge=1)
    seed: int = Field(strict=True, ge=0)
    parameters: dict[ParamPath, Distribution]

    @field_validator("parameters", mode="before")
    @classmethod
    def _params(cls, v):
        if not isinstance(v, dict) or not v:
            raise ValueError(f"expected a non-empty mapping of parameter paths to distributions, got {v!r}")
        return v


class SweepSpec(BaseModel):
    """A sweep specification (see the module docstring). ``source`` is the file it came from."""

    model_config = ConfigDict(extra="forbid")
    name: str = Field(strict=True, min_length=1)
    runner: str = "scenario"
    base: dict[str, Any] = Field(default_factory=dict)
    grid: dict[ParamPath, GridValues] = Field(default_factory=dict)
    random: RandomSpec | None = None
    _source: str = PrivateAttr(default="<spec>")

    @property
    def source(self) -> str:
        return self._source

    @field_validator("name")
    @classmethod
    def _name(cls, v):  # the default output folder is sweeps/<name>: a name, never a path
        if v.strip() in ("", ".", "..") or any(c in v for c in "/\\\0") or Path(v).is_absolute():
            raise ValueError(
                "expected a name, without a path separator and not '.' or '..' (the default "
                "output folder is sweeps/<name>; --out gives another)"
            )
        return v

    @field_validator("runner")
    @classmethod
    def _runner(cls, v):
        if v not in RUNNERS:
            raise ValueError(f"unknown runner {v!r}: expected one of {', '.join(sorted(RUNNERS))}")
        return v

    @field_validator("base", mode="before")
    @classmethod
    def _base(cls, v):
        if v is None:
            return {}
        if not isinstance(v, dict):
            raise ValueError(f"expected a mapping (the scenario every run starts from), got {v!r}")
        return v

    @field_validator("grid", mode="before")
    @classmethod
    def _grid(cls, v):
        if v is None:
            return {}
        if not isinstance(v, dict):
            raise ValueError(f"expected a mapping of parameter paths to lists of values, got {v!r}")
        return v

    @model_validator(mode="after")
    def _no_overlap(self) -> SweepSpec:
        paths = list(self.grid) + (list(self.random.parameters) if self.random else [])
        seen: dict[str, str] = {}
        for p in paths:
            if p in seen:
                raise ValueError(f"parameter {p!r} is varied both in grid and in random")
            seen[p] = p
        for a in paths:
            for b in paths:
                if a != b and b.startswith(a + "."):
                    raise ValueError(f"parameters {a!r} and {b!r} overlap: vary the whole value or its parts, not both")
        return self


def parse_spec(data: Any, source: str = "<spec>") -> SweepSpec:
    """Validate a specification already loaded as Python data; errors name ``source``."""
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected a mapping at the top level (name, base, grid, random), got {data!r}")
    try:
        spec = SweepSpec.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(
            format_validation_error(source, exc, allowed=list(SweepSpec.model_fields), keyed=("grid", "parameters"))
        ) from None
    spec._source = source
    return spec


def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate a sweep specification YAML file.

    Raises :class:`uvms.ConfigError` naming the file, the key and what was expected.
    """
    data = read_yaml(path, "SPEC", "a sweep specification (YAML)", loader=_SpecLoader)
    if data is None:
        raise ConfigError(f"{path}: the file is empty; expected a sweep specification (name, base, grid, random)")
    return parse_spec(data, source=str(path))


# ============================================================================ expansion
def get_path(tree: Any, parts: list[str]) -> Any:
    for part in parts:
        if isinstance(tree, dict):
            tree = tree.get(part)
        elif isinstance(tree, list) and part.isdigit() and int(part) < len(tree):
            tree = tree[int(part)]
        else:
            return None
    return tree


def set_path(config: dict, path: str, value: Any, where: str, defaults: dict | None = None) -> None:
    """Set ``config[<dotted path>] = value``, creating missing mappings; list elements by index.
    A list the path indexes into that ``config`` leaves out starts as a copy of the one in
    ``defaults`` (the runner's default configuration), so only the named element changes."""
    parts = path.split(".")
    node: Any = config
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        here = ".".join(parts[: depth + 1])
        if isinstance(node, dict):
            if last:
                node[part] = copy.deepcopy(value)
            else:
                if node.get(part) is None:
                    default = get_path(defaults, parts[: depth + 1]) if defaults is not None else None
                    node[part] = copy.deepcopy(default) if isinstance(default, list) else {}
                elif isinstance(node[part], tuple):
                    node[part] = list(node[part])
                node = node[part]
        elif isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise ConfigError(
                    f"{where}: parameter '{path}': '{here}' indexes a list of {len(node)} elements; "
                    f"expected an index 0..{len(node) - 1}"
                )
            if last:
                node[int(part)] = copy.deepcopy(value)
            else:
                node = node[int(part)]
        else:
            parent = ".".join(parts[:depth])
            raise ConfigError(
                f"{where}: parameter '{path}': '{parent}' is {node!r} in the base scenario, "
                f"not a mapping or a list, so '{here}' cannot be set"
            )


def expand(spec: SweepSpec, validate: bool = True) -> list[dict]:
    """All run configurations of ``spec`` in deterministic order (grid-major, then samples).

    With ``validate`` every configuration is checked against the runner's configuration model
    (``ScenarioConfig`` for the scenario runner when that layer is installed) so that an unknown
    parameter path fails here, naming the file and the key, before anything runs.
    """
    src = spec.source
    grid_keys = list(spec.grid)
    grid_points = list(itertools.product(*(spec.grid[k] for k in grid_keys))) if grid_keys else [()]
    draws: list[dict] = [{}]
    if spec.random is not None:
        rng = np.random.default_rng(spec.random.seed)
        keys = sorted(spec.random.parameters)
        draws = [{k: spec.random.parameters[k].draw(rng) for k in keys} for _ in range(spec.random.samples)]
    defaults = _default_config(spec.runner)
    configs = []
    for point in grid_points:
        for draw in draws:
            cfg = copy.deepcopy(spec.base)
            for k, v in zip(grid_keys, point):
                set_path(cfg, k, v, src, defaults)
            for k, v in draw.items():
                set_path(cfg, k, v, src, defaults)
            configs.append(cfg)
    if validate:
        validate_configs(configs, spec.runner, source=src)
    return configs


# ============================================================================ keys
def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, Path):
        return str(x)
    return x


def _json_default(x: Any):
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, Path):
        return str(x)
    if isinstance(x, BaseModel):
        return x.model_dump(mode="json")
    raise TypeError(f"{type(x).__name__} is not JSON serialisable")


def canonical_json(config: dict) -> str:
    """Sorted-key, compact JSON of ``config`` (tuples as lists, numpy scalars as Python numbers)."""
    try:
        return json.dumps(
            _jsonable(config), sort_keys=True, separators=(",", ":"), ensure_ascii=False, default=_json_default
        )
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"run configuration is not JSON serialisable: {exc}") from None


def _numbers_as_floats(x: Any) -> Any:
    """``x`` with every whole number (not a bool) as a float: ``100000``, ``100000.0`` and ``1.0e5``
    are one value, so one run key."""
    if isinstance(x, dict):
        return {k: _numbers_as_floats(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_numbers_as_floats(v) for v in x]
    if isinstance(x, int) and not isinstance(x, bool):
        return float(x)
    return x


def run_key(config: dict) -> str:
    """First 16 hex characters of the sha256 of the canonical JSON of ``config``, whole numbers
    read as floats (a number written two ways is one run)."""
    text = canonical_json(_numbers_as_floats(_jsonable(config)))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:_KEY_LEN]


# ============================================================================ runners
def _scenario_available() -> bool:
    try:
        return importlib.util.find_spec("uvms.scenario") is not None
    except (ImportError, ValueError):
        return False


def _validate_scenario(config: dict):
    if not _scenario_available():
        return None  # scenario layer not installed yet: nothing to validate against
    from uvms.scenario import ScenarioConfig, unused_keys

    cfg = ScenarioConfig.model_validate(config)
    for key, why in unused_keys(cfg, strategy=False):  # a run that would ignore its own parameter
        raise ConfigError(f"parameter '{key}': {why}")
    return cfg


def _default_config(runner: str | Callable | None) -> dict | None:
    """The runner's default configuration as JSON data (``default_config`` of the runner), or None."""
    fn = resolve_runner(runner)
    make = getattr(fn, "default_config", None)
    return make() if make is not None else None


def _scenario_defaults() -> dict | None:
    if not _scenario_available():
        return None
    from uvms.scenario import ScenarioConfig

    return ScenarioConfig().model_dump(mode="json")


def default_runner(config: dict):
    """Run one scenario: validate ``config`` into ``ScenarioConfig``, call ``run_scenario``.

    Returns ``(summary, timeseries)`` with ``summary = output.summary`` and the time series of
    ``output.result`` as a DataFrame.
    """
    from uvms.scenario import ScenarioConfig, run_scenario

    cfg = config if isinstance(config, ScenarioConfig) else ScenarioConfig.model_validate(config)
    out = run_scenario(cfg)
    result = getattr(out, "result", None)
    ts = result.to_pandas() if result is not None else None
    return dict(out.summary), ts


default_runner.validate_config = _validate_scenario  # type: ignore[attr-defined]
default_runner.default_config = _scenario_defaults  # type: ignore[attr-defined]


class SettleConfig(BaseModel):
    """Configuration of :func:`settle_runner`.

    ``fail`` is a testing aid: ``"raise"`` makes the run raise ``RuntimeError("requested
    failure")``; ``"exit"`` kills the process executing it with ``os._exit(3)`` (like a segfault);
    do not use ``"exit"`` with ``workers=1``, which runs in the calling process.
    """

    model_config = ConfigDict(extra="forbid")
    model: str = DEFAULT_MODEL
    duration: float = Field(gt=0, allow_inf_nan=False)
    dt: float = Field(default=1e-3, gt=0, allow_inf_nan=False)
    current_W: tuple[float, float, float] | None = None
    fail: Literal["raise", "exit"] | None = None


def _validate_settle(config: dict) -> SettleConfig:
    return SettleConfig.model_validate(config)


def _log_execution(config: dict) -> None:
    path = os.environ.get(EXECUTION_LOG_ENV)
    if not path:
        return
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, f"{run_key(config)} {os.getpid()}\n".encode())  # one small O_APPEND write: atomic
    finally:
        os.close(fd)


def settle_runner(config: dict):
    """A real, light run: the uncontrolled UVMS settling under its restoring forces.

    Loads ``config["model"]`` (default :data:`uvms.model.DEFAULT_MODEL`), optionally in a constant current
    ``current_W`` (m/s, NED), and simulates ``duration`` s at physics step ``dt`` (default 1 ms)
    with :class:`uvms.ZeroController`. Summary: final depth, roll, pitch, the vehicle's final
    speed and the wall time of the simulation. Honours ``fail`` (see :class:`SettleConfig`).
    If ``$UVMS_SWEEP_EXECUTION_LOG`` is set, appends ``<run key> <pid>`` to that file first.
    """
    import uvms

    cfg = _validate_settle(config)
    _log_execution(config)
    if cfg.fail == "raise":
        raise RuntimeError("requested failure")
    if cfg.fail == "exit":
        os._exit(3)
    model = uvms.load_model(cfg.model)
    if cfg.current_W is not None:
        model = model.with_current(cfg.current_W)
    sim = uvms.Simulator(model, dt=cfg.dt)
    t0 = time.perf_counter()
    result = uvms.simulate(sim, uvms.ZeroController(model.nv), cfg.duration)  # (an episode from rest)
    wall = time.perf_counter() - t0
    rpy = result.rpy()[-1]
    summary = {
        "final_depth_m": float(result.q[-1, 2]),
        "final_roll_rad": float(rpy[0]),
        "final_pitch_rad": float(rpy[1]),
        "final_speed_m_s": float(np.linalg.norm(result.v[-1, :3])),
        "n_samples": int(len(result.t)),
        "sim_wall_time_s": wall,
    }
    return summary, result.to_pandas()


settle_runner.validate_config = _validate_settle  # type: ignore[attr-defined]

#: Runners by name, as written in a specification's ``runner:`` key.
RUNNERS: dict[str, Callable] = {"scenario": default_runner, "settle": settle_runner}


def resolve_runner(runner: str | Callable | None) -> Callable:
    """A runner callable from a name in :data:`RUNNERS`, ``"package.module:function"``, a
    callable (returned as is) or ``None`` (the scenario runner)."""
    if runner is None:
        return default_runner
    if callable(runner):
        return runner
    if isinstance(runner, str):
        if runner in RUNNERS:
            return RUNNERS[runner]
        if ":" in runner:
            mod, _, attr = runner.partition(":")
            try:
                fn = getattr(importlib.import_module(mod), attr)
            except (ImportError, AttributeError) as exc:
                raise ConfigError(f"runner {runner!r}: cannot import it: {exc}") from None
            if callable(fn):
                return fn
    raise ConfigError(
        f"runner {runner!r}: expected one of {', '.join(sorted(RUNNERS))}, 'package.module:function' or a callable"
    )


def _runner_name(fn: Callable) -> str:
    for name, f in RUNNERS.items():
        if f is fn:
            return name
    named = getattr(fn, "runner_name", None)
    if isinstance(named, str):  # a variant of a named runner (uvms sweep --mcap)
        return named
    return f"{getattr(fn, '__module__', '?')}:{getattr(fn, '__qualname__', repr(fn))}"


def validate_configs(configs: list[dict], runner: str | Callable | None, source: str = "sweep") -> None:
    """Check every configuration with the runner's ``validate_config`` (if it has one).

    Raises :class:`uvms.ConfigError` naming ``source``, the run index and the offending key.
    """
    fn = resolve_runner(runner)
    validator = getattr(fn, "validate_config", None)
    for i, cfg in enumerate(configs):
        if not isinstance(cfg, dict):
            raise ConfigError(f"{source}: run {i}: expected a configuration mapping, got {type(cfg).__name__}")
        canonical_json(cfg)
        if validator is None:
            continue
        try:
            validator(cfg)
        except ValidationError as exc:
            raise ConfigError(format_validation_error(f"{source}: run {i}", exc, noun="parameter")) from None
        except ConfigError as exc:
            raise ConfigError(f"{source}: run {i}: {exc}") from None


# ============================================================================ execution
def _execute(runner: Callable, config: dict) -> dict:
    """Run one configuration (in a worker); an exception becomes an error outcome."""
    t0 = time.perf_counter()
    files: dict = {}
    try:
        out = runner(config)
        summary, ts = out[0], out[1]
        if len(out) > 2:  # a runner's extra files, {name: bytes} (the MCAP of uvms sweep --mcap)
            files = dict(out[2] or {})
    except (Exception, SystemExit) as exc:  # noqa: BLE001 -- recorded, the sweep goes on
        return {
            "summary": {},
            "timeseries": None,
            "status": "error",
            "error": str(exc) or type(exc).__name__,
            "error_type": type(exc).__name__,
            "wall_time_s": time.perf_counter() - t0,
        }
    wall = time.perf_counter() - t0
    if ts is not None and not hasattr(ts, "to_parquet") and hasattr(ts, "to_pandas"):
        ts = ts.to_pandas()
    summary = dict(summary or {})
    status, error, error_type = "ok", None, None
    if summary.get("diverged"):
        status = "error"
        err = summary.get("error")
        error = err if isinstance(err, str) and err else "simulation diverged"
        error_type = summary.get("error_type") if isinstance(summary.get("error_type"), str) else "SimulationError"
    return {
        "summary": summary,
        "timeseries": ts,
        "status": status,
        "error": error,
        "error_type": error_type,
        "wall_time_s": wall,
        "files": files,
    }


def _died_outcome(detail: str) -> dict:
    return {
        "summary": {},
        "timeseries": None,
        "status": "error",
        "error": f"worker died: {detail}",
        "error_type": WORKER_DIED,
        "wall_time_s": None,
    }


def _outcome_of(fut) -> dict:
    """The outcome of a finished future; an exception that escaped :func:`_execute` (the result
    could not be sent back, e.g. not picklable) is an error of that run."""
    from concurrent.futures import CancelledError

    try:
        return fut.result()
    except CancelledError:
        raise
    except Exception as exc:  # noqa: BLE001
        return {
            "summary": {},
            "timeseries": None,
            "status": "error",
            "error": str(exc) or type(exc).__name__,
            "error_type": type(exc).__name__,
            "wall_time_s": None,
        }


_RESERVED = ("run_key", "status", "error", "error_type", "wall_time_s")


def _write_text(path: Path, text: str) -> None:
    atomic_write(path, lambda p: p.write_text(text))


def _dump_json(obj: Any) -> str:
    from uvms.files import dumps

    return dumps(obj) + "\n"  # strict JSON: NaN and Inf are null


@functools.lru_cache(maxsize=1)
def _version() -> str:
    """The package version plus a digest of the package's own source and model files: a cached
    run is reused only by the same code, also between two releases (an edited checkout)."""
    import uvms

    root = Path(uvms.__file__).parent
    h = hashlib.sha256()
    for f in sorted(p for p in root.rglob("*") if p.suffix in (".py", ".yaml", ".urdf") and p.is_file()):
        h.update(f.relative_to(root).as_posix().encode())
        h.update(f.read_bytes())
    return f"{uvms.__version__}+src.{h.hexdigest()[:12]}"


#: the version a run records (the package version plus its sources' digest; uvms benchmark's rows)
code_version = _version


class _Store:
    """The on-disk layout of one sweep directory."""

    def __init__(self, out_dir: str | Path):
        self.root = Path(out_dir)
        self.runs = self.root / "runs"
        self.runs.mkdir(parents=True, exist_ok=True)

    def run_dir(self, key: str) -> Path:
        return self.runs / key

    def read_summary(self, key: str) -> dict | None:
        try:
            rec = json.loads((self.run_dir(key) / "summary.json").read_text())
        except (OSError, ValueError):
            return None
        return rec if isinstance(rec, dict) else None

    def cached(self, key: str) -> tuple[dict | None, str | None]:
        """``(summary, None)`` for a run whose files all verify against its ``run.json`` and that
        was made by this package version; ``(None, reason)`` for a run folder that does not
        verify; ``(None, None)`` when there is nothing (or only an unfinished run)."""
        d = self.run_dir(key)
        if not (d / "summary.json").exists():  # never finished (or never started)
            return None, None
        ok, reason = verify_manifest(d, _version())
        if not ok:
            return None, reason
        rec = self.read_summary(key)
        if rec is None:
            return None, "summary.json is not valid JSON"
        return rec, None

    def write_run(self, key: str, config: dict, outcome: dict) -> dict:
        d = self.run_dir(key)
        d.mkdir(parents=True, exist_ok=True)
        for stale in d.glob(".*.tmp"):  # left by a kill between write and replace
            stale.unlink(missing_ok=True)
        (d / "summary.json").unlink(missing_ok=True)  # a retried run is pending until rewritten
        _write_text(d / "config.json", _dump_json(_jsonable(config)))
        files = [d / "config.json"]
        ts = outcome.get("timeseries")
        if ts is not None:
            atomic_write(d / "timeseries.parquet", lambda p: ts.to_parquet(p, index=False))
            files.append(d / "timeseries.parquet")
        else:
            (d / "timeseries.parquet").unlink(missing_ok=True)
        for fname, data in (outcome.get("files") or {}).items():  # a runner's extra files (run.mcap)
            if Path(fname).name != fname or fname in (MANIFEST, "summary.json", "config.json", "timeseries.parquet"):
                raise ValueError(f"runner file {fname!r}: expected a plain file name of its own")

            def write(p: Path, b: bytes = data) -> None:
                Path(p).write_bytes(b)

            atomic_write(d / fname, write)
            files.append(d / fname)
        rec: dict = {
            "run_key": key,
            "status": outcome["status"],
            "error": outcome["error"],
            "error_type": outcome["error_type"],
            "wall_time_s": outcome["wall_time_s"],
        }
        for k, v in outcome["summary"].items():
            rec[f"runner_{k}" if k in _RESERVED else k] = _jsonable(v)
        # summary.json last: the manifest is written with its hash first, so a summary present
        # always has its manifest
        tmp = d / f".summary.json.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp"
        try:
            tmp.write_text(_dump_json(rec))
            digests = {f.name: sha256(f) for f in files}
            digests["summary.json"] = sha256(tmp)
            _write_text(d / MANIFEST, _dump_json({"uvms_version": _version(), "run_key": key, "files": digests}))
            os.replace(tmp, d / "summary.json")
        finally:
            tmp.unlink(missing_ok=True)
        return rec


def _recomputed_line(recomputed: list[tuple[str, str]], shown: int = 3) -> str:
    """One line on the cached runs that do not verify: how many, for each reason how many (an
    upgrade invalidates them all for one reason), and the first few keys."""
    by_reason: dict[str, list[str]] = {}
    for key, reason in recomputed:
        by_reason.setdefault(reason, []).append(key)
    parts = [
        f"{len(keys)} {reason}" + (f" ({', '.join(keys[:shown])}{', ...' if len(keys) > shown else ''})")
        for reason, keys in by_reason.items()
    ]
    return f"uvms sweep: {len(recomputed)} cached runs do not verify and are run again: " + "; ".join(parts)


def _run_local_pool(todo: list, runner: Callable, workers: int, done: Callable) -> None:
    """Process pool with at most ``workers`` runs in flight. When the pool breaks, the runs in
    flight are suspects: one suspect is the culprit; several are re-run each in its own pool."""
    queue = list(reversed(todo))
    while queue:
        suspects: list = []
        n = min(workers, len(queue))
        pool = process_pool(n)
        try:
            inflight: dict = {}
            broken = False
            while (queue or inflight) and not broken:
                while queue and len(inflight) < n:
                    key, cfg = queue.pop()
                    try:
                        inflight[pool.submit(_execute, runner, cfg)] = (key, cfg)
                    except BrokenProcessPool:  # a worker died since the last wait: not this run
                        queue.append((key, cfg))
                        break
                if not inflight:
                    break
                finished, _ = wait(inflight, return_when=FIRST_COMPLETED)
                if any(isinstance(f.exception(), BrokenProcessPool) for f in finished):
                    broken = True
                    wait(inflight)  # the rest of the in-flight runs resolve promptly
                    finished = set(inflight)
                for fut in [f for f in inflight if f in finished]:
                    key, cfg = inflight.pop(fut)
                    exc = fut.exception()
                    if isinstance(exc, BrokenProcessPool):
                        suspects.append((key, cfg))
                    else:
                        done(key, cfg, _outcome_of(fut))
        except BaseException:
            kill_pool(pool)
            raise
        pool.shutdown(wait=True)
        if len(suspects) == 1:
            done(*suspects[0], _died_outcome("the process running this configuration exited abruptly"))
        elif suspects:
            _isolate(suspects, runner, done)


def _isolate(suspects: list, runner: Callable, done: Callable) -> None:
    """Re-run each suspect of a broken pool in a pool of its own: only the culprit dies again."""
    pools = [process_pool(1) for _ in suspects]
    try:
        futs = {p.submit(_execute, runner, cfg): (key, cfg) for p, (key, cfg) in zip(pools, suspects)}
        pending = set(futs)
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in sorted(finished, key=lambda f: futs[f][0]):
                key, cfg = futs[fut]
                exc = fut.exception()
                if isinstance(exc, BrokenProcessPool):
                    done(key, cfg, _died_outcome("the process running this configuration exited abruptly"))
                else:
                    done(key, cfg, _outcome_of(fut))
    except BaseException:
        for p in pools:
            kill_pool(p)
        raise
    for p in pools:
        p.shutdown(wait=True)


def _dask_client(scheduler: Any):
    """``(client, own)``: the Dask client of ``scheduler`` (an address, a ``Client`` or a cluster),
    connected, and the one to close afterwards (None for the caller's own ``Client``). A scheduler
    that cannot be reached is a :class:`uvms.ConfigError`, raised before a sweep writes anything."""
    from uvms.extras import require

    with require("dask", "--scheduler"):
        from distributed import Client
    if isinstance(scheduler, Client):
        return scheduler, None
    if isinstance(scheduler, str) or hasattr(scheduler, "scheduler_address"):
        try:
            client = Client(scheduler)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ConfigError(f"--scheduler {scheduler!r}: cannot connect to the Dask scheduler: {exc}") from None
        return client, client
    raise ConfigError(
        f"scheduler: expected an address such as 'tcp://host:8786', a distributed.Client or a cluster, "
        f"got {scheduler!r}"
    )


def _run_dask(todo: list, runner: Callable, client: Any, done: Callable) -> None:
    from distributed import as_completed

    futures: dict = {}
    try:
        token = uuid.uuid4().hex[:8]
        for key, cfg in todo:
            futures[client.submit(_execute, runner, cfg, key=f"uvms-run-{key}-{token}", pure=False)] = (key, cfg)
        for fut in as_completed(list(futures)):
            key, cfg = futures.pop(fut)
            try:
                outcome = fut.result()
            except Exception as exc:  # noqa: BLE001
                if type(exc).__name__ == "KilledWorker":
                    outcome = _died_outcome(
                        f"every Dask worker that ran this configuration died ({type(exc).__name__})"
                    )
                else:
                    outcome = _outcome_of(fut)  # cancellations propagate, other failures are the run's
            fut.release()
            done(key, cfg, outcome)
    except BaseException:
        if futures:
            try:
                client.cancel(list(futures))
            except Exception:  # noqa: BLE001
                pass
        raise


# ============================================================================ table
def flatten_config(config: dict, prefix: str = "") -> dict:
    """Flat columns of a configuration: nested keys dotted (``gains.c2``), a list of 3 numbers
    as ``<name>_x, <name>_y, <name>_z`` (``goal_x``), other lists by index (``waypoints.0``)."""
    out: dict = {}
    for k, v in config.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flatten_config(v, prefix=f"{name}."))
        elif isinstance(v, (list, tuple)) and len(v) == 3 and all(_is_number(x) or isinstance(x, float) for x in v):
            for c, x in zip("xyz", v):
                out[f"{name}_{c}"] = x
        elif isinstance(v, (list, tuple)):
            out.update(flatten_config({str(i): x for i, x in enumerate(v)}, prefix=f"{name}."))
        else:
            out[name] = v
    return out


def summary_table(configs: list[dict], out_dir: str | Path):
    """The summary DataFrame of ``configs`` from ``out_dir/runs/*/summary.json``: one row per
    configuration in the given order: ``run_index, run_key, status``, the flattened configuration,
    the runner's summary keys, then ``error, error_type, wall_time_s``."""
    from uvms.extras import require

    with require("studies", "the sweep's table"):
        import pandas as pd

    store = _Store(out_dir)
    heads, cfg_rows, sum_rows, tails = [], [], [], []
    for i, cfg in enumerate(configs):
        key = run_key(cfg)
        rec = store.read_summary(key) or {
            "run_key": key,
            "status": "missing",
            "error": None,
            "error_type": None,
            "wall_time_s": None,
        }
        heads.append({"run_index": i, "run_key": key, "status": rec.get("status")})
        cfg_rows.append(flatten_config(_jsonable(cfg)))
        sum_rows.append(flatten_config({k: v for k, v in rec.items() if k not in _RESERVED}))
        tails.append({k: rec.get(k) for k in ("error", "error_type", "wall_time_s")})
    cfg_cols = list(dict.fromkeys(k for r in cfg_rows for k in r))
    taken = set(cfg_cols) | {"run_index", "run_key", "status", "error", "error_type", "wall_time_s"}
    sum_cols = list(dict.fromkeys(k for r in sum_rows for k in r))
    rename = {k: f"summary.{k}" for k in sum_cols if k in taken}
    rows = [
        {**h, **c, **{rename.get(k, k): v for k, v in s_.items()}, **t}
        for h, c, s_, t in zip(heads, cfg_rows, sum_rows, tails)
    ]
    order = [
        "run_index",
        "run_key",
        "status",
        *cfg_cols,
        *(rename.get(k, k) for k in sum_cols),
        "error",
        "error_type",
        "wall_time_s",
    ]
    return pd.DataFrame(rows, columns=order)


# ============================================================================ run_sweep
def _check_store(root: Path, keys: list[str]) -> None:
    """A sweep folder whose ``runs`` or ``runs/<key>`` is not a folder cannot hold the runs: one
    line naming it (nothing is removed; it is not uvms's to remove)."""
    runs = root / "runs"
    bad = (
        [runs]
        if runs.exists() and not runs.is_dir()
        else [runs / k for k in dict.fromkeys(keys) if (runs / k).exists() and not (runs / k).is_dir()]
    )
    if bad:
        raise ConfigError(
            f"--out {root}: {bad[0].relative_to(root).as_posix()} is a file, where the sweep keeps "
            f"a run's folder; move it away or choose another --out"
        )


def check_sweep_folder(
    out_dir: str | Path, configs: list[dict], runner: str | Callable | None = None, force: bool = False
) -> None:
    """The checks :func:`run_sweep` makes of ``out_dir`` before it runs anything (a folder that is
    not a sweep's, another sweep's without ``force``, a run folder that is a file), made alone and
    changing nothing, so that a command can make them before any kernel compiles."""
    _claim(Path(out_dir), [run_key(c) for c in configs], None, _runner_name(resolve_runner(runner)), force, dry=True)


def _claim(
    root: Path, keys: list[str], name: str | None, runner: str, force: bool, dry: bool = False, shared: bool = False
) -> list[str]:
    """Check, before anything is written, that ``root`` may hold this sweep: missing, empty, or
    a sweep folder with the same run keys (a resume). Another sweep's folder is refused unless
    ``force``, which removes its runs that this sweep does not share (returned; ``dry``: nothing
    is removed). A ``shared`` store (:func:`run_sweep`) takes any runs of its runner."""
    check_output_dir(root, "--out")
    if not root.exists() or is_empty_dir(root):
        return []
    _check_store(root, keys)
    try:
        old = json.loads((root / "sweep.json").read_text())
    except OSError:
        if (root / MANIFEST).is_file():  # a folder of uvms run, replay, identify...: say so
            raise ConfigError(
                f"--out {root}: holds the output of another uvms command ({MANIFEST}), not a sweep "
                f"(no sweep.json); choose a new or empty folder"
            ) from None
        raise ConfigError(
            f"--out {root}: the folder is not empty and is not a sweep folder (no sweep.json); "
            f"choose a new or empty folder"
        ) from None
    except ValueError:
        old = {}
    if isinstance(old, dict) and old.get("runs") == keys and old.get("runner") == runner:
        return []
    if shared and isinstance(old, dict) and old.get("shared") is True and old.get("runner") == runner:
        return []
    if not force:
        what = (
            f"sweep {old.get('name')!r} ({old.get('n_runs')} runs)"
            if isinstance(old, dict) and old.get("runs")
            else "a sweep whose sweep.json is unreadable"
        )
        raise ConfigError(
            f"--out {root}: holds {what}, not this specification's runs; use --force to replace it "
            f"(runs both share are kept) or choose another --out"
        )
    if dry:
        return []
    import shutil

    keep = set(keys)
    removed = []
    runs = root / "runs"
    for d in sorted(runs.iterdir()) if runs.is_dir() else []:
        if d.is_dir() and d.name not in keep and ((d / MANIFEST).exists() or (d / "config.json").exists()):
            shutil.rmtree(d)
            removed.append(d.name)
    for f in ("summary.csv", "spec.yaml", "sweep.json"):
        (root / f).unlink(missing_ok=True)
    return removed


def run_sweep(
    configs: list[dict],
    out_dir: str | Path,
    runner: str | Callable | None = None,
    *,
    workers: int | None = None,
    scheduler: Any = None,
    progress: bool = True,
    retry_failed: bool = False,
    name: str | None = None,
    force: bool = False,
    spec_text: str | None = None,
    require_files: tuple[str, ...] = (),
    shared: bool = False,
):
    """Run ``configs`` (e.g. from :func:`expand`) and return the summary table.

    Parameters
    ----------
    runner : name (``"scenario"``, ``"settle"``, ``"pkg.module:function"``), callable or None
        ``runner(config) -> (summary, timeseries)``, a top-level function (it is pickled).
        ``None`` runs scenarios (:func:`default_runner`).
    workers : int, optional
        Size of the local process pool, 1 to ``MAX_WORKERS`` (256; default ``os.cpu_count()``);
        ``1`` runs in this process.
    scheduler : str, distributed.Client or cluster, optional
        Run on Dask distributed instead (``"tcp://host:8786"``, a ``Client`` or a ``LocalCluster``);
        ``workers`` is then ignored.
    retry_failed : bool
        Re-run configurations recorded as errors (finished runs are always skipped).
    force : bool
        Replace a sweep of other run keys in ``out_dir`` (without it: :class:`uvms.ConfigError`);
        the runs both share are kept, the others are removed.
    spec_text : str, optional
        Written to ``out_dir/spec.yaml`` once the folder is claimed.
    require_files : names of files every run's folder must hold (a runner that returns
        ``(summary, timeseries, {name: bytes})`` writes them; ``uvms sweep --mcap``: ``run.mcap``, ``metadata.yaml``):
        a cached run without one is run again.
    shared : bool
        ``out_dir`` is a store that many calls add runs to (``uvms tune``: each trial's scenarios):
        a store of the same runner is taken whatever runs it already holds, and nothing of it is
        removed; its ``sweep.json`` lists every run it holds (``"shared": true``), and its
        ``summary.csv`` is not written (the table returned is this call's runs').

    Files are written under ``out_dir`` as described in the module docstring; the returned
    DataFrame is also written to ``out_dir/summary.csv``.
    """
    fn = resolve_runner(runner)
    if fn is default_runner and not _scenario_available():
        raise ConfigError(
            "runner 'scenario' needs uvms.scenario, which is not available; "
            "use runner 'settle' or give a runner callable"
        )
    if workers is None:
        workers = min(os.cpu_count() or 1, MAX_WORKERS)
    check_workers(workers)
    configs = [_jsonable(c) for c in configs]
    validate_configs(configs, fn, source=name or "sweep")
    keys = [run_key(c) for c in configs]
    check_output_dir(out_dir, "--out")
    lock = FolderLock(out_dir, "--out")  # a second sweep into the same folder: refused
    try:
        return _run_claimed(
            configs,
            keys,
            out_dir,
            fn,
            workers=workers,
            scheduler=scheduler,
            progress=progress,
            retry_failed=retry_failed,
            name=name,
            force=force,
            spec_text=spec_text,
            require_files=tuple(require_files),
            shared=shared,
        )
    finally:
        lock.release()


def _run_claimed(
    configs,
    keys,
    out_dir,
    fn,
    *,
    workers,
    scheduler,
    progress,
    retry_failed,
    name,
    force,
    spec_text,
    require_files=(),
    shared=False,
):
    client = own = None
    if scheduler is not None:  # the folder may hold this sweep, then the scheduler answers: only then a claim
        _claim(Path(out_dir), keys, name, _runner_name(fn), force, dry=True, shared=shared)
        client, own = _dask_client(scheduler)
    try:
        return _run_connected(
            configs,
            keys,
            out_dir,
            fn,
            workers=workers,
            client=client,
            progress=progress,
            retry_failed=retry_failed,
            name=name,
            force=force,
            spec_text=spec_text,
            require_files=require_files,
            shared=shared,
        )
    finally:
        if own is not None:
            own.close()


def _run_connected(
    configs,
    keys,
    out_dir,
    fn,
    *,
    workers,
    client,
    progress,
    retry_failed,
    name,
    force,
    spec_text,
    require_files,
    shared=False,
):
    removed = _claim(Path(out_dir), keys, name, _runner_name(fn), force, shared=shared)
    if removed:
        print(f"uvms sweep: --force: removed {len(removed)} runs of the previous sweep in {out_dir}", file=sys.stderr)
    store = _Store(out_dir)
    if shared:  # every run the store holds, these included
        held = sorted({d.name for d in store.runs.iterdir() if d.is_dir()} | set(keys))
        _write_text(
            store.root / "sweep.json",
            _dump_json({"name": name, "runner": _runner_name(fn), "shared": True, "n_runs": len(held), "runs": held}),
        )
    else:
        _write_text(
            store.root / "sweep.json",
            _dump_json({"name": name, "runner": _runner_name(fn), "n_runs": len(keys), "runs": keys}),
        )
    if spec_text is not None:
        _write_text(store.root / "spec.yaml", spec_text)

    todo, seen, recomputed = [], set(), []
    for key, cfg in zip(keys, configs):
        if key in seen:
            continue
        seen.add(key)
        rec, reason = store.cached(key)
        if reason is not None:
            recomputed.append((key, reason))
        missing = (
            rec is not None
            and rec.get("status") == "ok"
            and any(not (store.run_dir(key) / f).is_file() for f in require_files)
        )
        if (
            rec is not None
            and not missing
            and (rec.get("status") == "ok" or (rec.get("status") == "error" and not retry_failed))
        ):
            continue
        todo.append((key, cfg))
    if recomputed:
        print(_recomputed_line(recomputed), file=sys.stderr)

    from tqdm import tqdm

    bar = tqdm(
        total=len(seen),
        initial=len(seen) - len(todo),
        desc=name or "sweep",
        unit="run",
        disable=not progress,
        file=sys.stderr,
        dynamic_ncols=True,
    )
    failed = 0

    def done(key: str, cfg: dict, outcome: dict) -> None:
        nonlocal failed
        store.write_run(key, cfg, outcome)
        if outcome["status"] != "ok":
            failed += 1
            bar.set_postfix(failed=failed)
        bar.update(1)

    try:
        if not todo:
            pass
        elif client is not None:
            _run_dask(todo, fn, client, done)
        elif workers == 1:
            for key, cfg in todo:
                done(key, cfg, _execute(fn, cfg))
        else:
            _run_local_pool(todo, fn, workers, done)
    finally:
        bar.close()

    table = summary_table(configs, store.root)
    if not shared:
        atomic_write(store.root / "summary.csv", lambda p: table.to_csv(p, index=False))
    table.attrs["recomputed"] = recomputed
    return table
