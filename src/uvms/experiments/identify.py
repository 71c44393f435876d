"""Identify model and replay parameters from pool recordings (``uvms identify``).

Parameters named in a spec (YAML, validated; unknown keys are errors)::

    parameters:                                  # name -> where it enters, bounds, optional initial
      cob_z:    {path: links.vehicle_frame.center_of_buoyancy.2, bounds: [-0.06, 0.0]}
      volume:   {path: links.vehicle_frame.volume, bounds: [0.0125, 0.0140]}
      heave:    {scale: links.vehicle_frame.linear_damping.2, bounds: [0.2, 5.0]}
      arm_vol:  {scale: "links.r5m_*.volume", bounds: [0.5, 2.0]}
      mocap_z:  {path: replay.p_BM.2, bounds: [-0.3, 0.3]}
      clock:    {path: replay.clock_offset, bounds: [-0.3, 0.3]}
    weights: {roll_deg: 0.5, pitch_deg: 0.5, yaw_deg: 2.0, x_m: 0.2, y_m: 0.2, z_m: 0.05}
    robust: true
    residual_rate_hz: 10
    folds: 4
    max_iterations: 30

* ``path`` sets one value of the model file (dotted keys into its mapping; a ``{value, source}``
  entry is entered transparently; a number indexes a list; a ballast or thruster is picked by
  its ``name``), or of the replay (``replay.p_BM.0..2``, ``replay.rpy_BM.0..2``,
  ``replay.clock_offset``). Its initial value is the model's (or the replay's) unless given.
* ``scale`` multiplies every value it matches (``*``, ``?`` and ``[34]`` match link names,
  entry names and list indices); initial 1.
* The residual of a run is, at ``residual_rate_hz`` on the mocap samples the reader trusted,
  ``(replay - mocap) / weight`` per channel: the weights are the errors one would accept
  (by default the issue's targets, 0.5 deg and 5 cm, with yaw and horizontal position 4x
  looser as nothing restores them). With ``robust`` (default) each sample's residual r is
  replaced by sign(r) sqrt(2 (sqrt(1 + r^2) - 1)) (SciPy's soft-L1 loss at the weight's scale):
  an error beyond the weight counts linearly, so a disturbed stretch of one run (a push, a
  tether) does not bend the fit. Each run's residuals are divided by the square root of its
  sample count, so every run weighs the same whatever its length.

The fit is :func:`scipy.optimize.least_squares` (trust-region reflective, within the bounds;
the Jacobian by forward differences, all perturbed replays of all runs in parallel). The
uncertainties are the square roots of the diagonal of ``s^2 (J^T J)^-1`` at the solution,
``s^2`` the residual variance: residuals at 10 Hz are correlated in time, so they are lower
bounds. Cross-validation: the runs are grouped by trajectory (``traj005-0``, ``traj005-1`` and
``traj005-3`` are one group; ``traj003-0-test`` goes with ``traj003``) and the groups dealt
into ``folds`` folds; every run is scored by the fit that never saw its group.
"""

from __future__ import annotations

import copy
import fnmatch
import math
import re
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from uvms.errors import ConfigError, SimulationError
from uvms.experiments import replay as RP
from uvms.experiments.replay import Pool
from uvms.recordings import hinsdale as H

__all__ = [
    "ParamSpec",
    "IdentifySpec",
    "load_spec",
    "parse_spec",
    "apply_parameters",
    "initial_values",
    "run_groups",
    "make_folds",
    "Fit",
    "fit",
    "identify",
    "residual_task",
    "WEIGHT_KEYS",
    "Pool",
]

WEIGHT_KEYS = ("roll_deg", "pitch_deg", "yaw_deg", "x_m", "y_m", "z_m")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ParamSpec(_Strict):
    path: str | None = None
    scale: str | None = None
    bounds: tuple[float, float]
    initial: float | None = Field(None, strict=True)

    @model_validator(mode="after")
    def _one(self):
        if (self.path is None) == (self.scale is None):
            raise ValueError("give exactly one of 'path' (set a value) or 'scale' (multiply values)")
        lo, hi = self.bounds
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(f"bounds: expected finite [low, high] with low < high, got {list(self.bounds)}")
        if self.initial is not None and not (lo <= self.initial <= hi):
            raise ValueError(f"initial {self.initial} is outside the bounds {list(self.bounds)}")
        return self


class Weights(_Strict):
    roll_deg: float = Field(0.5, ge=0, strict=True)
    pitch_deg: float = Field(0.5, ge=0, strict=True)
    yaw_deg: float = Field(2.0, ge=0, strict=True)
    x_m: float = Field(0.2, ge=0, strict=True)
    y_m: float = Field(0.2, ge=0, strict=True)
    z_m: float = Field(0.05, ge=0, strict=True)


class IdentifySpec(_Strict):
    parameters: dict[str, ParamSpec] = Field(min_length=1)
    weights: Weights = Weights()
    # strict: a number is a number and a flag true or false, as in a scenario ("no" is not false)
    residual_rate_hz: float = Field(10.0, gt=0, le=200, strict=True)
    folds: int = Field(4, ge=0, le=20, strict=True)
    max_iterations: int = Field(30, ge=1, le=1000, strict=True)
    dt: float = Field(0.02, gt=0, le=0.1, strict=True)
    robust: bool = Field(True, strict=True)

    @field_validator("parameters")
    @classmethod
    def _names(cls, v):
        for k in v:
            if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", k):
                raise ValueError(f"parameter name {k!r}: use letters, digits and _")
        return v


def parse_spec(raw: Any, where: str = "spec") -> IdentifySpec:
    if not isinstance(raw, dict):
        raise ConfigError(f"{where}: expected a mapping with 'parameters', got {type(raw).__name__}")
    try:
        return IdentifySpec.model_validate(raw)
    except ValidationError as exc:
        e = exc.errors()[0]
        loc = ".".join(str(x) for x in e["loc"])
        kind = "unknown key" if e["type"] == "extra_forbidden" else ("missing key" if e["type"] == "missing" else "")
        if kind:
            msg = f"{kind} '{loc}'"
        else:  # in the words of the other files' messages (uvms.errors.format_validation_error)
            from uvms.errors import format_validation_error

            msg = format_validation_error("", exc).split("; ")[0].removeprefix(": ")
        more = f" (and {len(exc.errors()) - 1} more)" if len(exc.errors()) > 1 else ""
        raise ConfigError(f"{where}: {msg}{more}") from None


def load_spec(path: str | Path) -> IdentifySpec:
    from uvms.experiments.sweep import load_yaml_mapping

    return parse_spec(load_yaml_mapping(path, "--params"), f"--params {path}")


# ---------------------------------------------------------------------- parameter paths
def _descend(node, seg: str, where: str):
    """Children of ``node`` matched by one path segment (a list: globs match several)."""
    if isinstance(node, dict) and "value" in node and "source" in node and seg not in node:
        node = node["value"]
    if isinstance(node, dict):
        keys = [k for k in node if fnmatch.fnmatchcase(str(k), seg)]
        if not keys:
            raise ConfigError(f"{where}: no key matching {seg!r} (have {', '.join(map(str, node))})")
        return [(node, k) for k in keys]
    if isinstance(node, list):
        if re.fullmatch(r"\d+", seg):
            i = int(seg)
            if i >= len(node):
                raise ConfigError(f"{where}: index {i} out of range (length {len(node)})")
            return [(node, i)]
        if re.fullmatch(r"[\d\[\]*?!-]+", seg):  # a glob over indices, e.g. [34]
            idx = [i for i in range(len(node)) if fnmatch.fnmatchcase(str(i), seg)]
            if not idx:
                raise ConfigError(f"{where}: no index matching {seg!r} (length {len(node)})")
            return [(node, i) for i in idx]
        named = [i for i, x in enumerate(node) if isinstance(x, dict) and fnmatch.fnmatchcase(str(x.get("name")), seg)]
        if not named:
            raise ConfigError(f"{where}: no list entry named {seg!r}")
        return [(node, i) for i in named]
    raise ConfigError(f"{where}: {seg!r} goes below a number")


def _targets(root, path: str, where: str) -> list:
    """(container, key) pairs addressed by ``path`` (dotted, with globs)."""
    segs = path.split(".")
    level: list[tuple] = [(None, None, root)]
    for seg in segs:
        nxt = []
        for _, _, node in level:
            for cont, k in _descend(node, seg, where):
                nxt.append((cont, k, cont[k]))
        level = nxt
    out = []
    for cont, k, node in level:
        if isinstance(node, dict) and "value" in node and "source" in node:
            out.append((node, "value"))
        else:
            out.append((cont, k))
    return out


def sourced_parents(root, path: str):
    """The ``{value, source}`` entries a path goes through (to rewrite their sources)."""
    segs = path.split(".")
    level = [root]
    found = []
    for seg in segs:
        nxt = []
        for node in level:
            if isinstance(node, dict) and "value" in node and "source" in node and seg not in node:
                found.append(node)
                node = node["value"]
            try:
                for cont, k in _descend(node, seg, path):
                    nxt.append(cont[k])
            except ConfigError:
                continue
        level = nxt
    for node in level:
        if isinstance(node, dict) and "value" in node and "source" in node:
            found.append(node)
    uniq: list[dict] = []
    for f in found:
        if all(f is not u for u in uniq):
            uniq.append(f)
    return uniq


def _scale(x, s):
    if isinstance(x, list):
        return [_scale(v, s) for v in x]
    if isinstance(x, dict):
        return {k: (_scale(v, s) if k not in ("name",) else v) for k, v in x.items()}
    if isinstance(x, (int, float)) and not isinstance(x, bool):
        return float(x) * s
    return x


def split_parameter(path: str) -> tuple[str, str]:
    head, _, rest = path.partition(".")
    return ("replay", rest) if head == "replay" else ("model", path)


def apply_parameters(spec: IdentifySpec, theta, model_doc: dict, replay_doc: dict) -> tuple[dict, dict]:
    """Copies of the model file mapping and the replay mapping with ``theta`` applied."""
    md, rd = copy.deepcopy(model_doc), copy.deepcopy(replay_doc)
    for (name, p), x in zip(spec.parameters.items(), theta):
        where = f"parameter {name}"
        kind, path = split_parameter(str(p.path or p.scale))  # (exactly one is given)
        root = rd if kind == "replay" else md
        for cont, k in _targets(root, path, f"{where}: {p.path or p.scale}"):
            if p.path is not None:
                if not isinstance(cont[k], (int, float)) or isinstance(cont[k], bool):
                    raise ConfigError(f"{where}: {p.path} is not a single number (use an index, or 'scale')")
                cont[k] = float(x)
            else:
                cont[k] = _scale(cont[k], float(x))
    return md, rd


def initial_values(spec: IdentifySpec, model_doc: dict, replay_doc: dict) -> np.ndarray:
    out = []
    for name, p in spec.parameters.items():
        if p.initial is not None:
            out.append(p.initial)
            continue
        if p.scale is not None:
            kind, path = split_parameter(p.scale)
            _targets(replay_doc if kind == "replay" else model_doc, path, f"parameter {name}: {p.scale}")
            out.append(1.0)
            continue
        kind, path = split_parameter(str(p.path))  # (no scale: the path)
        t = _targets(replay_doc if kind == "replay" else model_doc, path, f"parameter {name}: {p.path}")
        v = t[0][0][t[0][1]]
        if len(t) != 1 or not isinstance(v, (int, float)) or isinstance(v, bool):
            raise ConfigError(f"parameter {name}: {p.path} does not address a single number")
        lo, hi = p.bounds
        if not lo <= v <= hi:
            raise ConfigError(
                f"parameter {name}: the model's value {v} is outside the bounds {list(p.bounds)}; "
                f"widen them or give 'initial'"
            )
        out.append(float(v))
    return np.array(out)


# ---------------------------------------------------------------------- residuals
def residual_indices(run: H.Run, rate_hz: float) -> np.ndarray:
    """Trusted mocap samples nearest to a ``rate_hz`` grid (fixed per run)."""
    grid = np.arange(run.t[0], run.t[-1], 1.0 / rate_hz)
    ok = np.flatnonzero(run.valid)
    j = np.clip(np.searchsorted(run.t[ok], grid), 0, len(ok) - 1)
    return np.unique(ok[j])


def residual_task(
    prefix: str,
    model_doc: dict,
    replay_doc: dict,
    weights: dict,
    rate_hz: float,
    full: bool = False,
    robust: bool = False,
) -> dict:
    """Weighted residual vector of one run under one parameter set (in a worker); with
    ``full`` also the replay's metrics over every sample."""
    name = H.run_name(prefix)
    try:
        run = RP.cached_run(prefix)
        model = RP.model_from(model_doc)
        idx = residual_indices(run, rate_hz)
        res = RP.replay_run(run, model, RP.ReplayConfig.from_dict(replay_doc), at=None if full else idx)
    except (ConfigError, SimulationError) as exc:
        return {"run": name, "status": "error", "error": str(exc).splitlines()[0]}
    except Exception as exc:  # noqa: BLE001 -- a failed run says so
        return {"run": name, "status": "error", "error": f"{type(exc).__name__}: {exc}".splitlines()[0]}
    e = RP.pose_errors(run, res.p_WM, res.quat_WM)[idx] if full else RP.pose_errors(run, res.p_WM, res.quat_WM, at=idx)
    w = np.array([weights[k] for k in WEIGHT_KEYS])
    use = w > 0
    r = e[:, use] / w[use]
    if robust:  # soft-L1 per sample: r'^2 = 2 (sqrt(1 + r^2) - 1), quadratic below the weight, linear above
        r = np.sign(r) * np.sqrt(2.0 * (np.sqrt(1.0 + r * r) - 1.0))
    r = r / math.sqrt(len(idx))
    return {"run": name, "status": "ok", "residual": r.ravel(), "metrics": res.metrics if full else None}


# ---------------------------------------------------------------------- folds
def run_groups(names) -> list[str]:
    """Trajectory of each run: ``traj005-1`` -> ``traj005``, ``traj003-0-test`` -> ``traj003``,
    ``traj_alt_001-0`` -> ``traj_alt_001``; a baseline is its own group."""
    out = []
    for n in names:
        m = re.match(r"^(traj.*?\d+)-\d+", n)
        out.append(m.group(1) if m else n)
    return out


def make_folds(names, k: int) -> list[int]:
    """Fold of each run: groups sorted by name, dealt round-robin into ``k`` folds (deterministic)."""
    groups = run_groups(names)
    uniq = sorted(set(groups))
    if k > len(uniq):
        raise ConfigError(f"folds: {k} folds need at least {k} trajectories, the runs have {len(uniq)}")
    gf = {g: i % k for i, g in enumerate(uniq)}
    return [gf[g] for g in groups]


# ---------------------------------------------------------------------- the fit
@dataclass
class Fit:
    theta: np.ndarray
    sigma: np.ndarray
    cost: float
    nfev: int
    njev: int
    status: int
    message: str
    runs: list
    metrics: list  # per run, at the solution
    wall_s: float


class _Evaluator:
    """Residuals of many runs for many parameter vectors, in parallel on one pool."""

    def __init__(self, spec, model_doc, replay_doc, prefixes, pool, progress_cb=None) -> None:
        self.spec, self.model_doc, self.replay_doc = spec, model_doc, replay_doc
        self.prefixes = [str(p) for p in prefixes]
        self.pool = pool
        self.progress_cb = progress_cb
        self.weights = spec.weights.model_dump()
        self.cache: dict = {}
        self.full_cache: dict = {}

    def evaluate(self, thetas, full: bool = False) -> list[list[dict]]:
        todo = []
        keys = [tuple(np.round(np.asarray(th, dtype=float), 15)) for th in thetas]
        cache = self.full_cache if full else self.cache
        for key in dict.fromkeys(keys):
            if key in cache:
                continue
            md, rd = apply_parameters(self.spec, key, self.model_doc, self.replay_doc)
            for p in self.prefixes:
                todo.append((key, (p, md, rd, self.weights, self.spec.residual_rate_hz, full, self.spec.robust)))
        results: dict = {}
        for i, r in self.pool.map(residual_task, [t for _, t in todo]):
            if isinstance(r, BaseException):
                r = {"run": H.run_name(todo[i][1][0]), "status": "error", "error": f"worker died ({type(r).__name__})"}
            results.setdefault(todo[i][0], {})[todo[i][1][0]] = r
            if self.progress_cb:
                self.progress_cb()
        for key, d in results.items():
            cache[key] = [d[p] for p in self.prefixes]
        return [cache[k] for k in keys]

    def vector(self, rows, sizes=None) -> np.ndarray:
        parts = []
        for k, r in enumerate(rows):
            if r["status"] == "ok":
                parts.append(r["residual"])
            else:  # a run that fails under these parameters: a large, flat penalty of the run's size
                n = sizes[k] if sizes is not None else 60
                parts.append(np.full(n, 10.0 / math.sqrt(n)))
        return np.concatenate(parts) if parts else np.zeros(0)


def fit(spec: IdentifySpec, model_doc: dict, replay_doc: dict, prefixes, pool, progress_cb=None, theta0=None) -> Fit:
    """Least-squares fit of ``spec``'s parameters over ``prefixes`` (see the module docstring)."""
    from scipy.optimize import least_squares

    t0 = time.perf_counter()
    ev = _Evaluator(spec, model_doc, replay_doc, prefixes, pool, progress_cb)
    x0 = initial_values(spec, model_doc, replay_doc) if theta0 is None else np.asarray(theta0, dtype=float)
    lo = np.array([p.bounds[0] for p in spec.parameters.values()])
    hi = np.array([p.bounds[1] for p in spec.parameters.values()])
    x0 = np.clip(x0, lo, hi)
    first = ev.evaluate([x0])[0]
    bad = [r for r in first if r["status"] != "ok"]
    if bad:
        raise ConfigError(f"run {bad[0]['run']}: cannot be replayed with the initial parameters: {bad[0]['error']}")
    sizes = [len(r["residual"]) for r in first]
    steps = 1e-4 * (hi - lo)

    def fun(x):
        return ev.vector(ev.evaluate([x])[0], sizes)

    def jac(x):
        xs = [x]
        hs = []
        for j in range(len(x)):
            h = steps[j] if x[j] + steps[j] <= hi[j] else -steps[j]
            xj = x.copy()
            xj[j] += h
            xs.append(xj)
            hs.append(h)
        rows = ev.evaluate(xs)
        f0 = ev.vector(rows[0], sizes)
        return np.column_stack([(ev.vector(rows[j + 1], sizes) - f0) / hs[j] for j in range(len(x))])

    sol = least_squares(
        fun,
        x0,
        jac=jac,
        bounds=(lo, hi),
        method="trf",
        x_scale=hi - lo,
        max_nfev=spec.max_iterations,
        xtol=1e-6,
        ftol=1e-8,
        gtol=1e-8,
    )
    J = sol.jac
    m, n = J.shape
    s2 = 2.0 * sol.cost / max(m - n, 1)
    try:
        cov = np.linalg.pinv(J.T @ J) * s2
        sigma = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    except np.linalg.LinAlgError:
        sigma = np.full(n, np.nan)
    rows = ev.evaluate([sol.x], full=True)[0]
    return Fit(
        sol.x,
        sigma,
        float(sol.cost),
        int(sol.nfev),
        int(sol.njev or 0),
        int(sol.status),
        str(sol.message),
        [H.run_name(p) for p in prefixes],
        [r.get("metrics", {"run": r["run"], "status": "error", "error": r.get("error", "")}) for r in rows],
        time.perf_counter() - t0,
    )


def evaluate_all(spec, model_doc, replay_doc, prefixes, theta, pool, progress_cb=None) -> list[dict]:
    """Metrics of every run under ``theta`` (no fit)."""
    ev = _Evaluator(spec, model_doc, replay_doc, prefixes, pool, progress_cb)
    return [
        r.get("metrics", {"run": r["run"], "status": "error", "error": r.get("error", "")})
        for r in ev.evaluate([np.asarray(theta, dtype=float)], full=True)[0]
    ]


# ---------------------------------------------------------------------- the whole identification
def identify(
    spec: IdentifySpec,
    model_doc: dict,
    replay_doc: dict,
    prefixes,
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool = True,
) -> dict:
    """Fit on all runs, cross-validate over runs (``spec.folds``), and score the initial
    (published) parameters; returns everything the outputs need."""
    import sys

    from tqdm import tqdm

    prefixes = [str(p) for p in prefixes]
    names = [H.run_name(p) for p in prefixes]
    folds = make_folds(names, spec.folds) if spec.folds >= 2 else [0] * len(names)
    k = spec.folds if spec.folds >= 2 else 0
    bar = tqdm(desc="identify", unit="replay", disable=not progress, file=sys.stderr, dynamic_ncols=True)
    cb = bar.update
    t0 = time.perf_counter()
    out: dict = {"names": names, "folds": folds}
    try:
        with Pool(workers, scheduler) as pool:
            theta0 = initial_values(spec, model_doc, replay_doc)
            out["theta0"] = theta0
            bar.set_description("identify: published values")
            out["published"] = evaluate_all(spec, model_doc, replay_doc, prefixes, theta0, pool, cb)
            bad = [m for m in out["published"] if m["status"] != "ok"]
            if bad:
                raise ConfigError(f"run {bad[0]['run']}: {bad[0]['error']}")
            bar.set_description("identify: all runs")
            out["fit"] = fit(spec, model_doc, replay_doc, prefixes, pool, cb)
            held = [None] * len(names)
            out["fold_fits"] = []
            for f in range(k):
                bar.set_description(f"identify: fold {f + 1}/{k}")
                train = [p for p, g in zip(prefixes, folds) if g != f]
                test = [p for p, g in zip(prefixes, folds) if g == f]
                ff = fit(spec, model_doc, replay_doc, train, pool, cb)
                out["fold_fits"].append(ff)
                for p, m in zip(test, evaluate_all(spec, model_doc, replay_doc, test, ff.theta, pool, cb)):
                    held[prefixes.index(p)] = m
            out["held_out"] = held if k else None
    finally:
        bar.close()
    out["wall_s"] = time.perf_counter() - t0
    return out
