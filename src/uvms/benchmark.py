"""``uvms benchmark``: a fixed protocol of tasks, held-out cases and baselines (docs/benchmark.md).

The protocol (:data:`FULL`, :data:`QUICK`) names the tasks (:data:`TASKS`), the held-out cases
(:data:`HELD_OUT_GOALS`, :data:`HELD_OUT_SENSOR_SEEDS`, :data:`HELD_OUT_REACH_OFFSETS`,
:data:`HELD_OUT_RECORDINGS`: no tuning default or example uses them, tests/test_benchmark.py
checks it), the tracks (``nominal``: nominal sensing, friction 0.5; ``sea``: the same with
:data:`SEA_STATE`'s waves) and a wall-clock budget per task. :func:`case_configs` turns a
protocol and the entries (:func:`baseline_entries`, :func:`user_entry`) into one JSON
configuration per run; :func:`run_case` (a runner of :func:`uvms.experiments.sweep.run_sweep`)
runs one, and :func:`results_table` gathers the runs into one row per entry, task and track,
with the seeds, the package version and each run's sha256 (of its time series, or of its
summary's metrics where a run has none).
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import inspect
import json
import math
import sys
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import uvms
from uvms.errors import ConfigError
from uvms.scenario import ReachAndPush
from uvms.sim.contact import CylinderContact

PROTOCOL = "uvms-benchmark-1"
FRICTION = 0.5
#: held-out goals of the push tasks (world NED, m): no example or tuning default uses them
HELD_OUT_GOALS: tuple[tuple[float, float, float], ...] = ((2.3, 0.4, -1.6), (1.8, -0.6, -1.8), (2.6, -0.3, -1.2))
#: held-out sensor seeds, one per case
HELD_OUT_SENSOR_SEEDS: tuple[int, ...] = (7301, 7302, 7303)
#: held-out Reach goals: offsets from the end-effector's start in arm lengths (forward, starboard, down)
HELD_OUT_REACH_OFFSETS: tuple[tuple[float, float, float], ...] = (
    (0.35, 0.1, 0.1),
    (0.25, -0.15, 0.2),
    (0.3, 0.2, -0.05),
)
#: held-out pool recordings (StationKeep's arm trajectories, the replays)
HELD_OUT_RECORDINGS: tuple[str, ...] = ("traj012-2", "traj019-1", "traj026-1")
#: the sea track's waves: a JONSWAP sea (docs/sea.md)
SEA_STATE: dict = {"kind": "jonswap", "hs": 0.3, "tp": 5.0, "direction": 30.0, "seed": 7301}
#: a force-control radius no reach comes within: the strategies on contact-free tasks never start force control
NO_FORCE_RADIUS = 1e-9


@dataclass(frozen=True)
class TaskSpec:
    """One task of the benchmark: ``kind`` push, hull, reach, station or replay; ``scenario`` the
    scenario keys of its runs; ``budget_s`` the wall-clock budget of one run of it (a case: an
    entry is over budget on the task when one of its runs is)."""

    name: str
    kind: str
    description: str
    scenario: dict = field(default_factory=dict)
    budget_s: float = 120.0
    metrics: tuple[str, ...] = ()


PUSH_METRICS = (
    "position_grms_m",
    "force_grms_n",
    "tangential_p2p_m",
    "force_ripple_n",
    "max_tilt_deg",
    "saturated_fraction",
)
TASKS: dict[str, TaskSpec] = {
    t.name: t
    for t in (
        TaskSpec("push-stiff", "push", "the paper's push, Ke = 1e5 N/m", {"stiffness": 1e5}, 300.0, PUSH_METRICS),
        TaskSpec("push-flexible", "push", "the paper's push, Ke = 1e3 N/m", {"stiffness": 1e3}, 300.0, PUSH_METRICS),
        TaskSpec(
            "push-hull",
            "hull",
            "push on a hull: a horizontal cylinder (radius 0.5 m, axis east), Ke = 1e4 N/m",
            {"stiffness": 1e4},
            300.0,
            PUSH_METRICS,
        ),
        TaskSpec(
            "reach",
            "reach",
            "the end-effector to a point and hold still (uvms.envs.tasks.Reach), 30 s",
            {"duration": 30.0, "trajectory_time": 10.0, "force_start_radius": NO_FORCE_RADIUS},
            120.0,
            ("final_distance_m", "min_distance_m", "max_tilt_deg"),
        ),
        TaskSpec(
            "station-keep",
            "station",
            "hold the vehicle while the arm follows a pool recording (uvms.envs.tasks.StationKeep), 30 s",
            {"duration": 30.0, "force_start_radius": NO_FORCE_RADIUS},
            120.0,
            ("position_rms_m", "position_max_m", "max_tilt_deg"),
        ),
        TaskSpec(
            "replay",
            "replay",
            "pool replay prediction: a model file's vehicle motion against the recording",
            {},
            120.0,
            ("rmse_roll_deg", "rmse_pitch_deg", "rmse_yaw_deg", "rmse_z_m"),
        ),
    )
}
HULL_RADIUS = 0.5


@dataclass(frozen=True)
class Protocol:
    """Which cases and tracks run: the goals (with one sensor seed each), Reach's offsets, the
    recordings, the tracks and the push's duration (s)."""

    name: str
    goals: tuple = HELD_OUT_GOALS
    sensor_seeds: tuple = HELD_OUT_SENSOR_SEEDS
    reach_offsets: tuple = HELD_OUT_REACH_OFFSETS
    recordings: tuple = HELD_OUT_RECORDINGS
    tracks: tuple = ("nominal", "sea")
    push_duration: float = 150.0
    tasks: tuple = tuple(TASKS)

    def as_dict(self) -> dict:
        return {k: _plain(getattr(self, k)) for k in self.__dataclass_fields__}


FULL = Protocol("full")
QUICK = Protocol(
    "quick", goals=HELD_OUT_GOALS[:1], sensor_seeds=HELD_OUT_SENSOR_SEEDS[:1], reach_offsets=HELD_OUT_REACH_OFFSETS[:1],
    recordings=HELD_OUT_RECORDINGS[:1], tracks=("nominal",),
)  # fmt: skip


def _plain(x):
    if isinstance(x, (tuple, list)):
        return [_plain(v) for v in x]
    return x


# ============================================================================ entries
@dataclass(frozen=True)
class Entry:
    """A row of the table: ``kind`` strategy (a built-in strategy with ``scenario`` keys), controller,
    policy (``ref`` MODULE:NAME or path.py:NAME) or model (``ref`` a model file, the replay task);
    ``unavailable`` says why a baseline has no runs; ``tasks`` limits the tasks it runs (others
    are "n/a")."""

    name: str
    kind: str
    ref: str | None = None
    scenario: dict = field(default_factory=dict)
    unavailable: str | None = None
    tasks: tuple[str, ...] | None = None


def _has_module(name: str) -> bool:
    return importlib.util.find_spec(name) is not None


def tuned_gains(path: str | Path) -> tuple[str, dict]:
    """The strategy and the gains of a ``uvms tune`` best.yaml."""
    from uvms.files import read_yaml

    data = read_yaml(path, "--tuned")
    if not isinstance(data, dict) or data.get("strategy") not in ("coupled", "decoupled") or "gains" not in data:
        raise ConfigError(f"--tuned {path}: expected uvms tune's best.yaml (keys strategy and gains)")
    return data["strategy"], data["gains"]


def contact_navigation_available() -> bool:
    """Whether the scenario accepts the key ``contact_navigation`` (contact-aided navigation)."""
    from uvms.scenario import ScenarioConfig

    return "contact_navigation" in ScenarioConfig.model_fields


CMA_EXAMPLE = "examples/train_cma.py"
#: the PPO example and its committed policy (plain numbers: the entry runs without torch)
PPO_EXAMPLE, PPO_POLICY = "examples/train_ppo.py", "examples/train_ppo_policy.json"


#: the uvms checkout this module runs from (src/uvms/benchmark.py), where the examples are
CHECKOUT = Path(__file__).resolve().parents[2]


def baseline_entries(tuned: tuple[str, ...] = (), root: str | Path = CHECKOUT) -> list[Entry]:
    """The baselines: each strategy with the paper's gains, with ``trajectory: planned``, with the
    tuned gains of ``tuned`` (best.yaml files), with contact-aided navigation, and with it and
    ``tangent_priority: friction`` (the plane left to static friction in contact); the CMA-ES example's
    policy (``examples/train_cma.py`` under ``root``, by default the uvms checkout this module runs
    from, whatever the working folder) and the PPO example's (its committed policy, evaluated in
    numpy: no torch)."""
    out = []
    tuned_by = {}
    for p in tuned:
        s, gains = tuned_gains(p)
        tuned_by[s] = gains
    planned = None if _has_module("toppra") else "not available: trajectory planned needs uvms[plan] (toppra)"
    nav = None if contact_navigation_available() else "not available: the scenario has no key contact_navigation"
    for s in ("coupled", "decoupled"):
        out.append(Entry(s, "strategy", scenario={"strategy": s}))
        out.append(
            Entry(f"{s} planned", "strategy", scenario={"strategy": s, "trajectory": "planned"}, unavailable=planned)
        )
        if s in tuned_by:
            out.append(Entry(f"{s} tuned", "strategy", scenario={"strategy": s, "gains": tuned_by[s]}))
        else:
            out.append(Entry(f"{s} tuned", "strategy", unavailable="not available: no tuned gains (--tuned best.yaml)"))
        out.append(
            Entry(
                f"{s} contact-nav",
                "strategy",
                scenario={"strategy": s, "contact_navigation": True} if nav is None else {},
                unavailable=nav,
            )
        )
        out.append(
            Entry(
                f"{s} nav+friction",
                "strategy",
                scenario={"strategy": s, "contact_navigation": True, "tangent_priority": "friction"}
                if nav is None
                else {},
                unavailable=nav,
            )
        )
    cma = (Path(root) / CMA_EXAMPLE).resolve()
    out.append(
        Entry(
            "cma-es (example)",
            "policy",
            ref=f"{cma}:benchmark_policy" if cma.is_file() else None,
            unavailable=None if cma.is_file() else f"not available: {CMA_EXAMPLE} (a uvms checkout) not found",
            tasks=("station-keep",),
        )
    )
    ppo, ppo_ok = (Path(root) / PPO_EXAMPLE).resolve(), (Path(root) / PPO_POLICY).is_file()
    out.append(
        Entry(
            "ppo (example)",
            "policy",
            ref=f"{ppo}:benchmark_policy" if ppo_ok else None,
            unavailable=None if ppo_ok else f"not available: {PPO_POLICY} (a uvms checkout) not found",
            tasks=("reach",),
        )
    )
    rig = _rig_model()
    out.append(Entry(f"{rig} model file", "model", ref=rig, tasks=("replay",)))
    return out


def load_object(ref: str, arg: str = "--entry") -> Any:
    """``MODULE:NAME`` or ``path/file.py:NAME``: the object; a bad one is a one-line ConfigError."""
    mod, sep, name = ref.rpartition(":")
    if not sep or not mod or not name:
        raise ConfigError(f"{arg} {ref}: expected MODULE:NAME, path/file.py:NAME or a model file (.yaml)")
    try:
        if mod.endswith(".py") or "/" in mod or "\\" in mod:
            path = Path(mod)
            if not path.is_file():
                raise ConfigError(f"{arg} {ref}: no such file {path}")
            key = "uvms_entry_" + hashlib.sha256(str(path.resolve()).encode()).hexdigest()[:12]
            if key not in sys.modules:
                spec = importlib.util.spec_from_file_location(key, path)
                module = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
                sys.modules[key] = module
                spec.loader.exec_module(module)  # type: ignore[union-attr]
            module = sys.modules[key]
        else:
            module = importlib.import_module(mod)
    except ConfigError:
        raise
    except Exception as exc:  # noqa: BLE001 -- any failure to import the entry is one line
        raise ConfigError(f"{arg} {ref}: cannot import {mod}: {type(exc).__name__}: {exc}") from None
    try:
        return getattr(module, name)
    except AttributeError:
        raise ConfigError(f"{arg} {ref}: {mod} has no attribute {name!r}") from None


def _is_policy(obj) -> bool:
    """A policy is built as ``NAME(env)``: a callable whose first parameter is named ``env``."""
    try:
        params = list(inspect.signature(obj).parameters)
    except (TypeError, ValueError):
        return False
    return bool(params) and params[0] == "env"


def user_entry(ref: str) -> Entry:
    """The entry ``--entry`` names: a model file (``.yaml``: the replay task), or MODULE:NAME /
    path.py:NAME of a policy (``NAME(env)``) or a controller (a class ``NAME(model, task)`` or a
    function ``f(meas) -> tau``, as ``uvms run --controller``)."""
    if ref.endswith((".yaml", ".yml")) and ":" not in ref:
        if not Path(ref).is_file():
            raise ConfigError(f"--entry {ref}: no such model file")
        from uvms.model import load_model

        try:
            load_model(ref)
        except (uvms.ModelError, ConfigError) as exc:
            raise ConfigError(f"--entry {ref}: {str(exc).splitlines()[0]}") from None
        return Entry(Path(ref).stem, "model", ref=str(Path(ref).resolve()), tasks=("replay",))
    obj = load_object(ref)
    mod, _, attr = ref.rpartition(":")
    if mod.endswith(".py") or "/" in mod or "\\" in mod:  # a file: named absolutely, for the workers
        ref = f"{Path(mod).resolve()}:{attr}"
    if not callable(obj):
        raise ConfigError(f"--entry {ref}: expected a controller, a policy or a model file, got {type(obj).__name__}")
    name = ref.rpartition(":")[2]
    kind = "policy" if _is_policy(obj) else "controller"
    tasks = getattr(obj, "benchmark_tasks", None)
    return Entry(name, kind, ref=ref, tasks=tuple(tasks) if tasks is not None else None)


# ============================================================================ cases
def _case_scenarios(task: TaskSpec, protocol: Protocol, track: str) -> list[dict]:
    """The scenario keys of each case of ``task`` (goal, sensor seed, waves)."""
    base: dict = {"sensors": "nominal", "friction": FRICTION, **task.scenario}
    if track == "sea":
        base["waves"] = dict(SEA_STATE)
    if task.kind in ("push", "hull"):
        base["duration"] = protocol.push_duration
        return [
            {**base, "goal": list(g), "sensor_seed": s, "case": f"goal {list(g)}, sensor seed {s}"}
            for g, s in zip(protocol.goals, protocol.sensor_seeds)
        ]
    if task.kind == "reach":
        return [
            {**base, "offset": list(o), "sensor_seed": s, "case": f"offset {list(o)} arm lengths, sensor seed {s}"}
            for o, s in zip(protocol.reach_offsets, protocol.sensor_seeds)
        ]
    if task.kind == "station":
        return [
            {**base, "recording": r, "sensor_seed": s, "case": f"recording {r}, sensor seed {s}"}
            for r, s in zip(protocol.recordings, protocol.sensor_seeds)
        ]
    return [{"recording": r, "case": f"recording {r}"} for r in protocol.recordings]  # replay


def applies(entry: Entry, task: TaskSpec, track: str = "nominal") -> str | None:
    """None when ``entry`` runs on ``task``, else why not (the row's status)."""
    if entry.unavailable is not None:
        return entry.unavailable
    if entry.tasks is not None and task.name not in entry.tasks:
        return "n/a: the entry is for " + ", ".join(entry.tasks)
    if (entry.kind == "model") != (task.kind == "replay"):
        return "n/a: replay prediction is for model files" if task.kind == "replay" else "n/a: a model file"
    if entry.kind == "policy" and task.kind == "hull":
        return "n/a: the hull task has no environment"
    if entry.kind == "policy" and track == "sea":
        return "n/a: the environments have no waves"
    return None


def case_configs(protocol: Protocol, entries: list[Entry], data: str | None) -> list[dict]:
    """One JSON configuration per run (:func:`run_case`) of every entry that applies."""
    out = []
    for tname in protocol.tasks:
        task = TASKS[tname]
        if task.kind in ("station", "replay") and data is None:
            continue
        tracks = ("nominal",) if task.kind == "replay" else protocol.tracks
        for track in tracks:
            for e in entries:
                if applies(e, task, track) is not None:
                    continue
                for i, case in enumerate(_case_scenarios(task, protocol, track)):
                    out.append(
                        {
                            "protocol": PROTOCOL,
                            "task": tname,
                            "track": track,
                            "entry": e.name,
                            "kind": e.kind,
                            "ref": e.ref,
                            "case_index": i,
                            "case": {**case, **e.scenario},
                            "data": data,
                        }
                    )
    return out


# ============================================================================ one run
def _series_sha256(result) -> str:
    h = hashlib.sha256()
    for name, col in result.columns().items():
        h.update(name.encode())
        h.update(np.ascontiguousarray(col, dtype=np.float64).tobytes())
    return h.hexdigest()


def _metrics_sha256(metrics: dict) -> str:
    return hashlib.sha256(json.dumps(metrics, sort_keys=True, default=str).encode()).hexdigest()


class HullPushTask(ReachAndPush):
    """The hull task: the scenario's push with the plane replaced by a horizontal cylinder (axis
    east, radius :data:`HULL_RADIUS`) whose surface passes through the goal, its outward normal
    there the push's."""

    def contacts(self, model) -> tuple:
        c = self.config
        n = np.asarray(self.contact_goal.normal_W, dtype=float)
        centre = np.asarray(c.goal, dtype=float) + HULL_RADIUS * n / np.linalg.norm(n)
        hull = CylinderContact(
            tuple(centre), (0.0, 1.0, 0.0), HULL_RADIUS, c.stiffness, c.contact_damping, friction=c.friction_pair
        )
        return (hull,)


SCENARIO_ONLY = ("case", "offset", "recording")


def _scenario(config: dict, model: str | None = None, goal=None) -> dict:
    keys = {k: v for k, v in config["case"].items() if k not in SCENARIO_ONLY}
    if model is not None:
        keys["model"] = model
    if goal is not None:
        keys["goal"] = [float(x) for x in goal]
    return keys


def _rig_model() -> str:
    from uvms.experiments.replay import default_model

    return default_model()


def _recording(config: dict) -> str:
    return str(Path(config["data"]) / config["case"]["recording"])


def _contact_free_task(config: dict, model):
    """The Reach or StationKeep task of a case, and the point the strategies aim at (the goal, or
    the end-effector's start for StationKeep)."""
    from uvms.dynamics.api import end_effector_pose
    from uvms.envs.tasks import JointReference, Reach, StationKeep, start_state

    data = model.create_data()
    if config["task"] == "reach":
        q0 = start_state(model)
        p0 = end_effector_pose(model, data, q0)[:3, 3]
        goal = p0 + np.asarray(config["case"]["offset"], dtype=float) * model.arm_length
        return Reach(goal_W=goal, duration=config["case"]["duration"]), goal
    rec = _recording(config)
    q0 = start_state(model, JointReference.recording(rec, model)(0.0)[0])
    p0 = end_effector_pose(model, data, q0)[:3, 3]
    return StationKeep(recording=rec, duration=config["case"]["duration"]), p0


class _VehicleOnly:
    """A controller whose joint torques are dropped: StationKeep's servo drives the arm."""

    def __init__(self, ctrl):
        self.ctrl = ctrl

    def reset(self, meas) -> None:
        self.ctrl.reset(meas)

    def __call__(self, meas):
        tau = np.array(self.ctrl(meas), dtype=float)
        tau[6:] = 0.0
        return tau

    def log(self) -> dict:
        return self.ctrl.log()


def _controller(config: dict, s):
    """The entry's controller on the setup ``s`` (the estimated model, never the plant)."""
    from uvms.scenario import contact_goal, strategy_controller
    from uvms.sim.simulator import as_controller

    if config["kind"] == "strategy":
        ctrl = strategy_controller(s.config, s.estimate, s.plant)
    else:
        obj = load_object(config["ref"])
        built = inspect.isclass(obj)  # a class NAME(model, task), else a function f(meas) -> tau
        ctrl = as_controller(obj(s.estimate, contact_goal(s.config)) if built else obj)
    return _VehicleOnly(ctrl) if config["task"] == "station-keep" else ctrl


def _episode_run(config: dict):
    from uvms.model import load_model
    from uvms.scenario import run_episode, setup

    kind = TASKS[config["task"]].kind
    if kind in ("push", "hull"):
        cfg = _scenario(config)
        if kind == "hull":
            from uvms.scenario import parse_config

            s = setup(cfg, task=HullPushTask(parse_config(cfg)))
        else:
            s = setup(cfg)
    else:
        model_name = _rig_model() if kind == "station" else uvms.model.DEFAULT_MODEL
        task, goal = _contact_free_task(config, load_model(model_name))
        s = setup(_scenario(config, model=model_name, goal=goal), task=task)
    return run_episode(s, _controller(config, s))


def _policy_run(config: dict):
    """A policy's episode on the task's environment (uvms.envs; the true state observed)."""
    from uvms.envs import make_env
    from uvms.model import load_model

    kind = TASKS[config["task"]].kind
    case = config["case"]
    if kind == "push":
        env = make_env("Push", **_scenario(config, model=None))
    else:
        model_name = _rig_model() if kind == "station" else uvms.model.DEFAULT_MODEL
        task, _ = _contact_free_task(config, load_model(model_name))
        from uvms.envs import UVMSEnv

        env = UVMSEnv(task, model=model_name)
    policy = load_object(config["ref"])(env)
    obs, _ = env.reset(seed=int(case.get("sensor_seed", 0)))
    while True:
        obs, _, terminated, truncated, info = env.step(policy(obs))
        if terminated or truncated:
            break
    return env, info


def _replay_run(config: dict) -> tuple[dict, None]:
    from uvms.experiments.replay import RIG, replay_task

    # the rig's identified replay parameters, as uvms replay's default
    out = replay_task(_recording(config), config["ref"], RIG.as_dict(), keep_series=False)
    m = dict(out["metrics"])
    m.pop("wall_s", None)
    m.pop("real_time_factor", None)
    return m, None


def run_case(config: dict):
    """One run of the benchmark (a :func:`uvms.experiments.sweep.run_sweep` runner):
    ``(summary, timeseries)``, the summary with the task's metrics, ``success`` and ``sha256``
    (of the time series, or of the metrics where there is none)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a FeasibilityWarning of a held-out goal: the verdict says it
        if config["kind"] == "model":
            m, _ = _replay_run(config)
            ok = m.get("status") == "ok"
            summary = {**m, "success": ok, "reason": m.get("error", "") or ""}
            summary["sha256"] = _metrics_sha256(summary)
            return summary, None
        if config["kind"] == "policy":
            env, info = _policy_run(config)
            result = env.unwrapped.result()
            metrics = dict(info.get("metrics", {}))
            success, reason = bool(info.get("success", False)), "; ".join(info.get("reasons", []))
        else:
            ep = _episode_run(config)
            result, metrics = ep.result, dict(ep.metrics)
            success, reason = ep.success, ep.reason
    if result is not None and "max_tilt_deg" not in metrics:
        from uvms.envs.tasks import tilt_deg

        metrics["max_tilt_deg"] = float(max(tilt_deg(q[3:7]) for q in np.asarray(result.q)))
    summary = {k: v for k, v in metrics.items() if k != "wall_time_s"}
    summary.update(success=bool(success), reason=reason)
    summary["sha256"] = _series_sha256(result) if result is not None else _metrics_sha256(summary)
    ts = result.to_pandas() if result is not None else None
    return summary, ts


# ============================================================================ the table
def _number(v) -> float | None:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        return None
    return float(v)


def results_table(protocol: Protocol, entries: list[Entry], configs: list[dict], records: list[dict | None], data):
    """The rows (list of dicts, one per entry, task and track) and the timing rows."""
    from uvms.experiments.sweep import code_version

    by: dict[tuple[str, str, str], list] = {}
    for cfg, rec in zip(configs, records):
        by.setdefault((cfg["entry"], cfg["task"], cfg["track"]), []).append((cfg, rec))
    rows, timing = [], []
    version = code_version()
    for tname in protocol.tasks:
        task = TASKS[tname]
        tracks = ("nominal",) if task.kind == "replay" else protocol.tracks
        for track in tracks:
            for e in entries:
                row: dict[str, Any] = {"task": tname, "track": track, "entry": e.name, "kind": e.kind}
                why = applies(e, task, track)
                if why is None and task.kind in ("station", "replay") and data is None:
                    why = "not available: the pool recordings (--data DIR) not given"
                runs = by.get((e.name, tname, track), [])
                if why is not None:
                    row.update(status=why, runs=0)
                    rows.append(row)
                    continue
                done = [(c, r) for c, r in runs if r is not None and r.get("status") == "ok"]
                errors = [
                    r.get("error", "no record") if r else "no record"
                    for c, r in runs
                    if r is None or r.get("status") != "ok"
                ]
                row["status"] = "ok" if not errors else f"error: {errors[0]}"
                row["runs"] = len(runs)
                row["success"] = f"{sum(bool(r.get('success')) for _, r in done)}/{len(runs)}"
                for k in task.metrics:
                    vals = [x for x in (_number(r.get(k)) for _, r in done) if x is not None]
                    agg = max if k.startswith("max") or k.endswith("_max_m") else (lambda v: sum(v) / len(v))
                    row[k] = agg(vals) if vals else None
                row["seeds"] = ";".join(str(c["case"].get("sensor_seed", "")) for c, _ in runs)
                row["cases"] = " | ".join(c["case"]["case"] for c, _ in runs)
                row["uvms_version"] = version
                row["protocol"] = f"{PROTOCOL} {protocol.name}"
                row["sha256"] = ";".join((r or {}).get("sha256", "") or "" for _, r in runs)
                rows.append(row)
                walls = [float((r or {}).get("wall_time_s", 0.0) or 0.0) for _, r in runs]
                timing.append(
                    {
                        "task": tname,
                        "track": track,
                        "entry": e.name,
                        "wall_s": round(sum(walls), 1),
                        "max_run_wall_s": round(max(walls, default=0.0), 1),
                        "budget_s": task.budget_s,
                        "over_budget": max(walls, default=0.0) > task.budget_s,
                    }
                )
    return rows, timing


CSV_COLUMNS = ("task", "track", "entry", "kind", "status", "runs", "success")
TAIL_COLUMNS = ("seeds", "cases", "uvms_version", "protocol", "sha256")


def csv_columns(protocol: Protocol) -> list[str]:
    metrics = list(dict.fromkeys(k for t in protocol.tasks for k in TASKS[t].metrics))
    return [*CSV_COLUMNS, *metrics, *TAIL_COLUMNS]


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return format(v, ".6g")
    return str(v)


def write_csv(path: Path, protocol: Protocol, rows: list[dict]) -> None:
    import csv

    cols = csv_columns(protocol)
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(cols)
        for r in rows:
            w.writerow([_cell(r.get(c)) for c in cols])


def markdown(protocol: Protocol, rows: list[dict], data_given: bool) -> str:
    """results.md: the protocol, then one table per task and track (no wall times: the file is
    reproducible bit for bit; they are in timing.csv)."""
    from uvms.experiments.sweep import code_version

    lines = [
        f"# uvms benchmark: {PROTOCOL}, {protocol.name} protocol",
        "",
        f"uvms {code_version()}. Every run: nominal sensing (the model file's sensors), friction {FRICTION:g}; "
        f"the sea track adds a JONSWAP sea (Hs {SEA_STATE['hs']} m, Tp {SEA_STATE['tp']} s, towards "
        f"{SEA_STATE['direction']} deg, seed {SEA_STATE['seed']}). Held-out cases only (docs/benchmark.md). "
        "Success: the runs that pass the task's verdict. Each run's sha256 is in results.csv. "
        "Policies run on the Gymnasium environments, which observe the true state (no sensing, no waves): "
        "their rows are not under the sensing the controllers see.",
        "",
    ]
    if not data_given:
        lines += ["The pool recordings were not given (--data): station-keep and replay are not available.", ""]
    for tname in protocol.tasks:
        task = TASKS[tname]
        for track in ("nominal",) if task.kind == "replay" else protocol.tracks:
            sel = [r for r in rows if r["task"] == tname and r["track"] == track]
            lines += [f"## {tname} ({track})", "", task.description + f"; budget {task.budget_s:g} s a run.", ""]
            cols = ["entry", "success", *task.metrics]
            lines.append("| " + " | ".join(cols) + " |")
            lines.append("|" + "---|" * len(cols))
            for r in sel:
                if r["status"] != "ok":
                    lines.append(f"| {r['entry']} | {r['status']} |" + " |" * (len(cols) - 2))
                else:
                    lines.append("| " + " | ".join(_cell(r.get(c)) or "n/a" for c in cols) + " |")
            lines.append("")
    return "\n".join(lines)
