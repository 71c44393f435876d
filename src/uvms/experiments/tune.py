"""Gain tuning: an Optuna study of a strategy's gains over a training set of scenarios.

Specification (YAML, validated strictly; an unknown key is an error)::

    name: coupled-stiff            # required
    seed: 1                        # required: seeds the sampler (same specification, same trials)
    strategy: coupled              # coupled | decoupled
    base: {duration: 60.0, trajectory_time: 20.0}   # scenario keys of every scenario
    gains:                         # the tuned gains: dotted paths into the scenario's gains
      gains.smc.c2.0: {low: 0.05, high: 5.0, log: true}
      gains.smc.k.0: {low: 10.0, high: 200.0, log: true}
    training:                      # the scenarios a trial is scored on, in this order
      - {goal: [2.0, 0.0, -2.0], stiffness: 1.0e5, force_des: 50.0}
      - {goal: [2.0, 0.0, -2.0], stiffness: 1.0e5, sensors: nominal, sensor_seed: 1}
    held_out:                      # scored for the report only (paper gains against the best)
      - {goal: [3.0, 1.0, -2.0], stiffness: 1.0e5, sensors: nominal, sensor_seed: 7}
    objective: {position: 10.0, force: 1.0, hold: 1.0, saturation: 1.0, failure: 1.0, divergence: 100.0}
    sampler: tpe                   # tpe (default) | cmaes; uvms tune --sampler overrides
    trials: 20                     # trials the study ends with; uvms tune --trials overrides
    startup_trials: 5              # TPE: random trials before the model takes over
    start_from_paper: true         # trial 0 is the paper's gains (their values must lie in the ranges)
    prune: failed                  # failed | diverged | never: what prunes a trial at once
    sensitivity: {path: gains.smc.c2, factors: [0.25, 0.5, 1.0, 2.0, 4.0]}   # or null: none

A scenario is ``base``, then the scenario's own keys (nested mappings merged key by key), then
``strategy``, then the trial's gains (:func:`scenario_configs`); each is a ``ScenarioConfig``
(docs/scenario.md) and runs through :func:`uvms.experiments.sweep.run_sweep`, so every run is
cached by its configuration's hash and reused (by a rerun, another trial, the report).

The objective of a trial is the mean over the training scenarios of (:func:`scenario_score`)::

    J_s = position * position_grms_m / |goal| + force * force_grms_n / F_des
          + hold * max(0, max(tangential_p2p_m / 1 cm, force_ripple_n / (5% F_des)) - 1)
          + saturation * saturated_fraction + failure * (the run failed a criterion)

capped at ``divergence``, which is also the score of a run that diverged, raised, or has no
figure (no contact). Minimised. After each scenario the running mean is reported to Optuna and
:class:`FailurePruner` prunes the trial when that scenario failed (``prune: failed``) or
diverged (``prune: diverged``): the scenarios after it are not run.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import sys
import warnings
from pathlib import Path
from typing import Any, Literal, cast

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, ValidationError, field_validator, model_validator

from uvms.errors import ConfigError, format_validation_error
from uvms.experiments.sweep import (
    ParamPath,
    get_path,
    load_yaml_mapping,
    run_key,
    run_sweep,
    set_path,
    validate_configs,
)
from uvms.scenario import CRITERIA

__all__ = [
    "TuneSpec",
    "GainRange",
    "Objective",
    "Sensitivity",
    "load_tune_spec",
    "parse_tune_spec",
    "scenario_configs",
    "paper_configs",
    "paper_values",
    "scenario_score",
    "FailurePruner",
    "open_study",
    "run_trials",
    "evaluate_set",
    "sensitivity_runs",
    "trials_table",
    "best_config",
    "require_optuna",
    "JOURNAL",
    "STUDY_DIR",
    "STORE",
    "run_tune",
    "importances",
    "best_trial",
    "study_identity",
    "NOT_IDENTITY",
]

#: the study's folder inside the output folder: the sweep store of every scenario run and the journal
STUDY_DIR = "study"
#: the Optuna journal (JournalStorage's file backend) inside :data:`STUDY_DIR`
JOURNAL = "optuna.journal"
#: the sweep store of every scenario run inside :data:`STUDY_DIR` (uvms.experiments.sweep's layout)
STORE = "sweep"
_STUDY_NAME = "uvms-tune"


def require_optuna():
    """The ``optuna`` module, or a :class:`uvms.extras.MissingExtra` naming the extra that installs it."""
    from uvms.extras import require

    with require("tune", "uvms tune"):
        import optuna
    return optuna


# ============================================================================ specification
def _finite(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


class GainRange(BaseModel):
    """One tuned gain: ``{low: 0.05, high: 5.0, log: true}`` (``log``: sampled on a log scale)."""

    model_config = ConfigDict(extra="forbid", strict=True)
    low: float
    high: float
    log: bool = False

    @field_validator("low", "high", mode="before")
    @classmethod
    def _number(cls, v):
        if not _finite(v):
            raise ValueError(f"expected a finite number, got {v!r}")
        return float(v)

    @model_validator(mode="after")
    def _order(self):
        if not self.low < self.high:
            raise ValueError(f"expected low < high, got low {self.low:g}, high {self.high:g}")
        if self.log and self.low <= 0:
            raise ValueError(f"log: true needs 0 < low, got low {self.low:g}")
        return self


class Objective(BaseModel):
    """The weights of :func:`scenario_score` (module docstring), each >= 0."""

    model_config = ConfigDict(extra="forbid", strict=True)
    position: float = Field(10.0, ge=0, allow_inf_nan=False, description="x position GRMS / |goal|")
    force: float = Field(1.0, ge=0, allow_inf_nan=False, description="x force GRMS / F_des")
    hold: float = Field(1.0, ge=0, allow_inf_nan=False, description="x excess over the holding-still bounds")
    saturation: float = Field(1.0, ge=0, allow_inf_nan=False, description="x saturated fraction of the window")
    failure: float = Field(1.0, ge=0, allow_inf_nan=False, description="a run that failed a criterion")
    divergence: float = Field(
        100.0, gt=0, allow_inf_nan=False, description="the score of a run that diverged or has no figures; the cap"
    )


class Sensitivity(BaseModel):
    """The report's sensitivity study: each tuned component of the gain ``path`` (every component
    when none is tuned) multiplied by each of ``factors`` around the best trial, the others held."""

    model_config = ConfigDict(extra="forbid", strict=True)
    path: ParamPath = "gains.smc.c2"
    factors: list[float] = Field(default_factory=lambda: [0.25, 0.5, 0.71, 1.0, 1.41, 2.0, 4.0])

    @field_validator("factors", mode="before")
    @classmethod
    def _factors(cls, v):
        if not isinstance(v, list) or not v or not all(_finite(x) and x > 0 for x in v):
            raise ValueError(f"expected a non-empty list of positive numbers, got {v!r}")
        return [float(x) for x in v]


Scenario = dict[str, Any]


class TuneSpec(BaseModel):
    """A tuning specification (see the module docstring). ``source`` is the file it came from."""

    model_config = ConfigDict(extra="forbid")
    name: str = Field(strict=True, min_length=1)
    seed: int = Field(strict=True, ge=0)
    strategy: Literal["coupled", "decoupled"]
    base: Scenario = Field(default_factory=dict)
    gains: dict[ParamPath, GainRange]
    training: list[Scenario]
    held_out: list[Scenario] = Field(default_factory=list)
    objective: Objective = Objective()
    sampler: Literal["tpe", "cmaes"] = "tpe"
    trials: int = Field(20, strict=True, ge=1)
    startup_trials: int = Field(5, strict=True, ge=0)
    start_from_paper: bool = Field(True, strict=True)
    prune: Literal["failed", "diverged", "never"] = "failed"
    sensitivity: Sensitivity | None = Sensitivity()
    _source: str = PrivateAttr(default="<spec>")

    @property
    def source(self) -> str:
        return self._source

    @field_validator("gains", mode="before")
    @classmethod
    def _gains(cls, v):
        if not isinstance(v, dict) or not v:
            raise ValueError(f"expected a mapping of gain paths to {{low, high, log}}, got {v!r}")
        for path in v:
            if not isinstance(path, str) or not path.startswith("gains."):
                raise ValueError(
                    f"gain path {path!r}: expected a path into the scenario's gains, such as 'gains.smc.c2.0'"
                )
        paths = list(v)
        for a in paths:
            for b in paths:
                if a != b and b.startswith(a + "."):
                    raise ValueError(f"gain paths {a!r} and {b!r} overlap: tune the whole value or its parts, not both")
        return v

    @field_validator("base", mode="before")
    @classmethod
    def _base(cls, v):
        if v is None:
            return {}
        if not isinstance(v, dict):
            raise ValueError(f"expected a mapping of scenario keys, got {v!r}")
        if "strategy" in v:
            raise ValueError("the strategy is the top-level key 'strategy', not a scenario key here")
        return v

    @field_validator("training", "held_out", mode="before")
    @classmethod
    def _scenarios(cls, v, info):
        if v is None and info.field_name == "held_out":
            return []
        if not isinstance(v, list) or (not v and info.field_name == "training"):
            raise ValueError(f"expected a non-empty list of scenarios (mappings of scenario keys), got {v!r}")
        for i, s in enumerate(v):
            if not isinstance(s, dict):
                raise ValueError(f"scenario {i}: expected a mapping of scenario keys, got {s!r}")
            if "strategy" in s:
                raise ValueError(f"scenario {i}: the strategy is the top-level key 'strategy', not a scenario key")
        return v


def parse_tune_spec(data: Any, source: str = "<spec>") -> TuneSpec:
    """Validate a tuning specification already loaded as Python data, then every scenario it
    builds (training and held-out, at the paper's gains and at each range's ends); errors are
    one line naming ``source`` and the key."""
    if not isinstance(data, dict):
        raise ConfigError(
            f"{source}: expected a mapping at the top level (name, seed, strategy, gains, training, ...), got {data!r}"
        )
    try:
        spec = TuneSpec.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(
            format_validation_error(source, exc, allowed=list(TuneSpec.model_fields), keyed=("gains",))
        ) from None
    spec._source = source
    for which in ("training", "held_out"):
        for values in ({}, {p: r.low for p, r in spec.gains.items()}, {p: r.high for p, r in spec.gains.items()}):
            validate_configs(scenario_configs(spec, values, which), "scenario", source=f"{source}: {which}")
    if spec.start_from_paper:
        for path, value in paper_values(spec).items():
            r = spec.gains[path]
            if not (isinstance(value, (int, float)) and r.low <= value <= r.high):
                raise ConfigError(
                    f"{source}: gains['{path}']: the paper's value {value!r} lies outside "
                    f"[{r.low:g}, {r.high:g}]; widen the range or set start_from_paper: false"
                )
    if spec.sensitivity is not None:
        base = scenario_configs(spec, {}, "training")[0]
        value = get_path(_resolved(base), spec.sensitivity.path.split("."))
        if not (_finite(value) or (isinstance(value, list) and value and all(_finite(x) for x in value))):
            raise ConfigError(
                f"{source}: sensitivity.path '{spec.sensitivity.path}': expected a gain that is a "
                f"number or a list of numbers, got {type(value).__name__ if isinstance(value, (dict, list)) else repr(value)}"
            )
    return spec


def load_tune_spec(path: str | Path) -> TuneSpec:
    """Read and validate a tuning specification YAML file (the sweep's reader: ``1e-3`` a number,
    a repeated key an error); a mistake is a :class:`uvms.ConfigError` in one line."""
    return parse_tune_spec(load_yaml_mapping(path, "SPEC"), source=str(path))


# ============================================================================ scenarios
def _merge(a: dict, b: dict) -> dict:
    out = copy.deepcopy(a)
    for k, v in b.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else copy.deepcopy(v)
    return out


def _resolved(config: dict) -> dict:
    """The scenario with every default (its model's included), as JSON data."""
    from uvms.scenario import parse_config

    return parse_config(config).model_dump(mode="json")


def scenario_configs(spec: TuneSpec, values: dict[str, Any], which: str = "training") -> list[dict]:
    """The scenarios of the set ``which`` ("training" or "held_out") with the gains ``values``
    (path -> value; a path left out keeps its scenario's value: the paper's)."""
    out = []
    for s in getattr(spec, which):
        cfg = _merge(_merge(spec.base, s), {"strategy": spec.strategy})
        if values:
            try:
                defaults = _resolved(cfg)
            except ConfigError:
                defaults = None  # reported, naming the key, when the configuration is validated
            for path, value in values.items():
                set_path(cfg, path, value, spec.source, defaults)
        out.append(cfg)
    return out


def paper_configs(spec: TuneSpec, which: str = "training") -> list[dict]:
    """The scenarios of the set ``which`` with each tuned gain written out at its scenario's own
    untuned value: the runs of the paper's gains, the same configurations (so the same cached
    runs) as the trial that ``start_from_paper`` enqueues."""
    out = []
    for cfg in scenario_configs(spec, {}, which):
        try:
            defaults = _resolved(cfg)
        except ConfigError:
            out.append(cfg)  # reported, naming the key, when it is validated
            continue
        for path in spec.gains:
            set_path(cfg, path, get_path(defaults, path.split(".")), spec.source, defaults)
        out.append(cfg)
    return out


def paper_values(spec: TuneSpec) -> dict[str, Any]:
    """The value of each tuned gain in the first training scenario without tuning (the paper's
    Appendix B, or the model file's defaults, or the specification's own)."""
    base = _resolved(scenario_configs(spec, {}, "training")[0])
    return {p: get_path(base, p.split(".")) for p in spec.gains}


# ============================================================================ scoring
def scenario_score(summary: dict | None, config: dict, weights: Objective) -> dict:
    """The score of one run (module docstring) and its parts: ``score``, ``failed``,
    ``diverged`` and the figures it was made of. ``summary`` is the run's ``summary.json``
    (the sweep store's record: ``status`` "ok" or "error")."""
    w = weights
    s = summary or {}
    diverged = s.get("status") != "ok" or bool(s.get("diverged"))
    resolved = {} if s.get("force_des") and s.get("goal") else _resolved(config)  # (read only when needed)
    f_des = float(s.get("force_des") or resolved["force_des"])
    goal = s.get("goal") or resolved["goal"]
    norm = math.sqrt(sum(float(x) ** 2 for x in goal)) or 1.0
    pos, frc = s.get("position_grms_m"), s.get("force_grms_n")
    p2p, ripple, sat = s.get("tangential_p2p_m"), s.get("force_ripple_n"), s.get("saturated_fraction")
    out: dict[str, Any] = {
        "failed": not bool(s.get("success")),
        "diverged": diverged,
        "reason": s.get("error") if diverged else s.get("reason"),
        "position_grms_m": pos,
        "force_grms_n": frc,
        "tangential_p2p_m": p2p,
        "force_ripple_n": ripple,
        "saturated_fraction": sat,
    }
    figures = (pos, frc, p2p, ripple, sat)
    if diverged or not all(_finite(x) for x in figures):
        out["score"] = w.divergence
        out["failed"] = True
        return out
    pos, frc, p2p, ripple, sat = cast("tuple[float, ...]", figures)  # (all finite)
    still = max(p2p / CRITERIA.tangential_p2p_m, ripple / (CRITERIA.ripple_ratio * f_des))
    score = (
        w.position * pos / norm
        + w.force * frc / f_des
        + w.hold * max(0.0, still - 1.0)
        + w.saturation * sat
        + w.failure * float(out["failed"])
    )
    out["score"] = min(w.divergence, float(score))
    return out


def _records(store: Path, configs: list[dict]) -> list[dict | None]:
    out = []
    for cfg in configs:
        try:
            out.append(json.loads((store / "runs" / run_key(cfg) / "summary.json").read_text()))
        except (OSError, ValueError):
            out.append(None)
    return out


def evaluate_set(
    store: str | Path,
    configs: list[dict],
    weights: Objective,
    workers: int = 1,
    scheduler: Any = None,
    progress: bool = False,
) -> list[dict]:
    """Run ``configs`` into the shared sweep store ``store`` (cached runs reused) and score each
    (:func:`scenario_score`, with ``run_key``)."""
    store = Path(store)
    if configs:
        run_sweep(
            configs,
            store,
            runner="scenario",
            workers=max(1, min(workers, len(configs))),
            scheduler=scheduler,
            progress=progress,
            name="tune",
            shared=True,
        )
    return [
        {**scenario_score(rec, cfg, weights), "run_key": run_key(cfg)}
        for rec, cfg in zip(_records(store, configs), configs)
    ]


# ============================================================================ the study
class FailurePruner:
    """An Optuna pruner (the interface of ``optuna.pruners.BasePruner``) that prunes a trial once
    a scenario it reported failed (``policy`` "failed": any criterion, or diverged) or diverged
    (``policy`` "diverged"); "never" prunes nothing. A scenario's outcome is the trial's user
    attribute ``scenario_<step>`` (:func:`run_trials` sets it before reporting the step)."""

    def __init__(self, policy: str = "failed"):
        if policy not in ("failed", "diverged", "never"):
            raise ConfigError(f"prune: expected failed, diverged or never, got {policy!r}")
        self.policy = policy

    def prune(self, study, trial) -> bool:
        step = trial.last_step
        if step is None or self.policy == "never":
            return False
        rec = trial.user_attrs.get(f"scenario_{step}") or {}
        return bool(rec.get("diverged") if self.policy == "diverged" else rec.get("failed"))


def _sub_seed(seed: int, index: int) -> int:
    """The sampler's seed for the ``index``-th trial: a resumed study samples what the
    uninterrupted one would have."""
    return int.from_bytes(hashlib.sha256(f"uvms-tune:{seed}:{index}".encode()).digest()[:4], "little")


def trial_sampler(spec: TuneSpec, name: str, index: int):
    optuna = require_optuna()
    seed = _sub_seed(spec.seed, index)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        if name == "cmaes":
            try:
                import cmaes  # noqa: F401
            except ImportError:
                raise ConfigError(
                    "--sampler cmaes: needs the cmaes package, which is not installed; pip install 'uvms[tune]'"
                ) from None
            return optuna.samplers.CmaEsSampler(seed=seed, n_startup_trials=max(1, spec.startup_trials))
        return optuna.samplers.TPESampler(seed=seed, n_startup_trials=spec.startup_trials, multivariate=True)


def _distributions(spec: TuneSpec) -> dict:
    optuna = require_optuna()
    return {p: optuna.distributions.FloatDistribution(r.low, r.high, log=r.log) for p, r in spec.gains.items()}


#: the keys of a specification that do not decide its trials: a rerun that changes only them
#: continues the study (and rescored the report: another held-out set, another sensitivity study)
NOT_IDENTITY = ("name", "trials", "held_out", "sensitivity")


def study_identity(spec: TuneSpec, sampler: str) -> dict:
    """What decides a study's trials: the specification but :data:`NOT_IDENTITY`, and the sampler."""
    return {"spec": spec.model_dump(mode="json", exclude=set(NOT_IDENTITY)), "sampler": sampler}


def open_study(study_dir: str | Path, spec: TuneSpec, sampler: str, identity: dict, overwrite: bool = False):
    """The study stored in ``study_dir/optuna.journal`` (made when missing). A journal of another
    ``identity`` (specification and sampler) is refused unless ``overwrite``, which starts anew.
    Trials a killed process left running are marked failed (they are evaluated again)."""
    optuna = require_optuna()
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend, JournalFileOpenLock

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study_dir = Path(study_dir)
    study_dir.mkdir(parents=True, exist_ok=True)
    path = study_dir / JOURNAL
    ident = json.dumps(identity, sort_keys=True, default=str)

    def storage():
        return JournalStorage(JournalFileBackend(str(path), lock_obj=JournalFileOpenLock(str(path))))

    if path.exists() and path.stat().st_size:
        try:
            old = optuna.load_study(study_name=_STUDY_NAME, storage=storage())
            same = old.user_attrs.get("identity") == ident
        except Exception as exc:  # noqa: BLE001 -- a damaged journal: one line
            raise ConfigError(
                f"--out: {path} is not a readable Optuna journal ({type(exc).__name__}); move it "
                f"away or use --overwrite to start a new study"
            ) from None
        if not same and not overwrite:
            raise ConfigError(
                f"--out: {path} holds the study of another specification or sampler; use --overwrite "
                f"to start a new study (cached runs are kept), or choose another --out"
            )
        if same:
            # a trial a killed process left running: failed, and its gains asked again next (the
            # sampler would draw them again from the same history and seed)
            for t in old.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
                old.tell(t.number, state=optuna.trial.TrialState.FAIL)
                old.enqueue_trial(dict(t.params))
            old.pruner = FailurePruner(spec.prune)
            return old
        path.unlink()
    study = optuna.create_study(
        study_name=_STUDY_NAME,
        storage=storage(),
        direction="minimize",
        sampler=trial_sampler(spec, sampler, 0),
        pruner=FailurePruner(spec.prune),
    )
    study.set_user_attr("identity", ident)
    if spec.start_from_paper:
        study.enqueue_trial(paper_values(spec))
    return study


def _finished(study) -> list:
    optuna = require_optuna()
    S = optuna.trial.TrialState
    return study.get_trials(deepcopy=False, states=(S.COMPLETE, S.PRUNED))


def run_trials(
    study,
    spec: TuneSpec,
    store: str | Path,
    n_trials: int,
    sampler: str,
    workers: int = 1,
    scheduler: Any = None,
    progress: bool = True,
) -> int:
    """Run trials until the study has ``n_trials`` finished ones (complete or pruned); returns
    how many this call ran. A trial's scenarios run in order: the first alone, then the rest in
    groups of ``workers`` (all at once on a Dask ``scheduler``), each group's scores reported
    to Optuna before the next starts, so a pruned trial stops at the group that failed."""
    optuna = require_optuna()
    dists = _distributions(spec)
    ran = 0
    while len(_finished(study)) < n_trials:
        index = len(_finished(study))
        study.sampler = trial_sampler(spec, sampler, index)
        trial = study.ask(dists)  # interrupted before the try below: left running, see open_study
        values = {p: trial.params[p] for p in spec.gains}
        scores: list[float] = []
        pruned = False
        try:
            configs = scenario_configs(spec, values, "training")
            size = len(configs) if scheduler is not None else max(1, workers)
            groups = [[0]] + [list(range(i, min(i + size, len(configs)))) for i in range(1, len(configs), size)]
            for group in groups:
                recs = evaluate_set(store, [configs[i] for i in group], spec.objective, workers, scheduler)
                for i, rec in zip(group, recs):
                    scores.append(rec["score"])
                    trial.set_user_attr(f"scenario_{i}", _jsonable_rec(rec))
                    trial.report(sum(scores) / len(scores), step=i)
                    if trial.should_prune():
                        pruned = True
                        break
                if pruned:
                    break
        except BaseException:  # Ctrl-C, or a store that cannot be written: the trial is tried again first
            study.tell(trial, state=optuna.trial.TrialState.FAIL)
            study.enqueue_trial(values)
            raise
        if pruned:
            study.tell(trial, state=optuna.trial.TrialState.PRUNED)
        else:
            study.tell(trial, sum(scores) / len(scores))
        ran += 1
        if progress:
            best = _best(study)
            state = "pruned" if pruned else "complete"
            print(
                f"uvms tune: trial {trial.number} ({index + 1}/{n_trials}) {state}, objective "
                f"{sum(scores) / len(scores):.4g}" + (f"; best {best.value:.4g} (trial {best.number})" if best else ""),
                file=sys.stderr,
            )
    return ran


def _jsonable_rec(rec: dict) -> dict:
    from uvms.files import jsonable

    return jsonable(rec)


def _best(study):
    optuna = require_optuna()
    done = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    return min(done, key=lambda t: (t.value, t.number)) if done else None


def best_trial(study):
    """The complete trial of the lowest objective (the first of equals), or None."""
    return _best(study)


# ============================================================================ results
def trials_table(study, spec: TuneSpec):
    """One row per trial: ``number``, ``state``, the gains (one column per path), ``objective``
    (a pruned trial: its last reported running mean), ``scenarios_run``, ``best`` and the times."""
    import pandas as pd

    best = _best(study)
    rows = []
    for t in study.get_trials(deepcopy=False):
        row = {"number": t.number, "state": t.state.name}
        for p in spec.gains:
            row[p] = t.params.get(p)
        row["objective"] = t.value
        row["scenarios_run"] = len(t.intermediate_values)
        row["best"] = best is not None and t.number == best.number
        row["datetime_start"] = t.datetime_start.isoformat() if t.datetime_start else None
        row["datetime_complete"] = t.datetime_complete.isoformat() if t.datetime_complete else None
        rows.append(row)
    return pd.DataFrame(
        rows,
        columns=[
            "number",
            "state",
            *spec.gains,
            "objective",
            "scenarios_run",
            "best",
            "datetime_start",
            "datetime_complete",
        ],
    )


def best_config(spec: TuneSpec, values: dict[str, Any]) -> dict:
    """A scenario file for ``uvms run --config``: ``base`` and the strategy with the gains
    ``values`` (the scenario's other keys are ``uvms run``'s flags or defaults)."""
    cfg = _merge(spec.base, {"strategy": spec.strategy})
    first = scenario_configs(spec, {}, "training")[0]
    defaults = _resolved(first)
    for path, value in values.items():
        set_path(cfg, path, value, spec.source, defaults)
    return cfg


def sensitivity_runs(spec: TuneSpec, values: dict[str, Any]) -> list[dict]:
    """The sensitivity study's points: for each component of ``spec.sensitivity.path`` (the
    tuned ones, or every one when none is tuned) and each factor, ``{"path", "factor",
    "value", "values"}`` with ``values`` the gains of the training scenarios' runs."""
    sens = spec.sensitivity
    if sens is None:
        return []
    base = _resolved(scenario_configs(spec, values, "training")[0])
    here = get_path(base, sens.path.split("."))
    if isinstance(here, list):
        comps = [p for p in spec.gains if p.startswith(sens.path + ".")] or [
            f"{sens.path}.{i}" for i in range(len(here))
        ]
    else:
        comps = [sens.path]
    out = []
    for comp in comps:
        centre = values.get(comp, get_path(base, comp.split(".")))
        for f in sens.factors:
            out.append({"path": comp, "factor": f, "value": centre * f, "values": {**values, comp: centre * f}})
    return out


def importances(study, params: list[str]) -> tuple[dict | None, str]:
    """The gains' importances by Optuna's PED-ANOVA (``optuna.importance``; no scikit-learn,
    which fANOVA needs), over the complete trials: ``(importances, how)``, or ``(None, why
    not)`` when there are too few trials."""
    optuna = require_optuna()
    done = [t for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))]
    if len(params) < 2:
        return {params[0]: 1.0}, "one tuned gain: all of the importance"
    if len(done) < 4:
        return None, f"{len(done)} complete trials: too few to rank the gains (4 at least)"
    from optuna.importance import PedAnovaImportanceEvaluator

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            imp = optuna.importance.get_param_importances(
                study, evaluator=PedAnovaImportanceEvaluator(), params=params, normalize=True
            )
        except (ValueError, RuntimeError, ZeroDivisionError) as exc:
            return None, f"PED-ANOVA could not rank the gains: {exc}"
    return {p: float(imp.get(p, 0.0)) for p in params}, (
        f"PED-ANOVA (optuna.importance.PedAnovaImportanceEvaluator, defaults) over {len(done)} complete trials"
    )


def run_tune(
    spec: TuneSpec,
    out: str | Path,
    n_trials: int | None = None,
    *,
    sampler: str | None = None,
    workers: int = 1,
    scheduler: Any = None,
    progress: bool = True,
    overwrite: bool = False,
    identity: dict | None = None,
) -> dict:
    """Run (or continue) the study of ``spec`` in ``out/study`` to ``n_trials`` finished trials
    (default ``spec.trials``), then score the paper's gains and the best trial's on the training
    and held-out sets and run the sensitivity study (all through the sweep store, cached).
    Returns the pieces of the outputs: ``study``, ``trials`` (:func:`trials_table`), ``best``
    (the best complete trial or None), ``paper`` and ``tuned`` (``{"training": [...],
    "held_out": [...]}`` of :func:`evaluate_set` records), ``sensitivity`` (points with their
    mean training score and how many runs failed), ``importances`` and their note,
    ``paper_values``, ``ran`` (trials run by this call)."""
    out = Path(out)
    sampler = sampler or spec.sampler
    n_trials = spec.trials if n_trials is None else n_trials
    identity = identity if identity is not None else study_identity(spec, sampler)
    study = open_study(out / STUDY_DIR, spec, sampler, identity, overwrite=overwrite)
    store = out / STUDY_DIR / STORE
    ran = run_trials(study, spec, store, n_trials, sampler, workers=workers, scheduler=scheduler, progress=progress)
    best = _best(study)
    w = spec.objective
    paper = {
        which: evaluate_set(store, paper_configs(spec, which), w, workers, scheduler)
        for which in ("training", "held_out")
    }
    tuned, sens = None, []
    if best is not None:
        values = {p: best.params[p] for p in spec.gains}
        tuned = {
            which: evaluate_set(store, scenario_configs(spec, values, which), w, workers, scheduler)
            for which in ("training", "held_out")
        }
        points = sensitivity_runs(spec, values)
        configs = [c for pt in points for c in scenario_configs(spec, pt["values"], "training")]
        recs = evaluate_set(store, configs, w, workers, scheduler, progress=progress)
        n = len(spec.training)
        for i, pt in enumerate(points):
            mine = recs[i * n : (i + 1) * n]
            sens.append(
                {
                    "path": pt["path"],
                    "factor": pt["factor"],
                    "value": pt["value"],
                    "objective": sum(r["score"] for r in mine) / n,
                    "failed": sum(bool(r["failed"]) for r in mine),
                    "runs": n,
                }
            )
    imp, imp_note = importances(study, list(spec.gains))
    return {
        "study": study,
        "trials": trials_table(study, spec),
        "best": best,
        "paper": paper,
        "tuned": tuned,
        "sensitivity": sens,
        "importances": imp,
        "importances_note": imp_note,
        "paper_values": paper_values(spec),
        "ran": ran,
        "sampler": sampler,
        "n_trials": n_trials,
    }
