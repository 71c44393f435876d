"""``uvms run``: one reach-and-push scenario, its summary, time series and (on request) figures.

The scenario comes from flags, from ``--config scenario.yaml`` (the keys of
``uvms.experiments.scenario.ScenarioConfig``, docs/scenario.md), or both: a flag given on the
command line overrides the file's key. Without ``--config``, ``--strategy``, ``--goal``,
``--stiffness`` and ``--force`` are required.

Output folder (``--out``, default ``out/run-<strategy>``): ``summary.json`` (strict JSON: NaN
and Inf are ``null``), ``config.json``, ``timeseries.csv``, ``animation.html`` (the run in 3D, one
self-contained file; ``--no-animation`` leaves it out) and ``run.json`` (package version,
configuration, sha256 of every file); with ``--plots`` also the six figures. The figures take
longer to draw than the 150 s simulation takes to run, so they are drawn only when asked.
Everything is checked before the simulation starts, written into a hidden folder beside
``--out`` and moved into place when complete. A rerun of the same configuration replaces that
run's files; a folder holding another configuration's run is replaced only with
``--overwrite`` (all its files go: no stale figures beside new data); a non-empty folder that
is not a uvms run is never touched.

``--controller module:Name`` (or ``path/file.py:Name``) runs your own controller on the
scenario's plant, contact and initial state: a class is instantiated as ``Name(model, task)``
with the controller's estimated model (never the plant) and the
:class:`uvms.control.task.ContactTask`; a function is used as ``f(meas) -> tau``
(docs/controllers.md).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from uvms.cli import types as T
from uvms.errors import ConfigError

# flag -> ScenarioConfig key; a flag left out keeps the --config file's value (or the default)
FLAGS = {
    "strategy": "strategy", "goal": "goal", "stiffness": "stiffness", "force": "force_des",
    "threshold": "threshold", "decomposition": "decomposition", "arm_path": "arm_path",
    "current": "current_W", "thruster_lag": "thruster_lag", "duration": "duration", "model": "model",
    "strict": "strict_force", "sensors": "sensors", "sensor_noise_scale": "sensor_noise_scale",
    "sensor_latency": "sensor_latency_s",
}
REQUIRED_WITHOUT_CONFIG = ("strategy", "goal", "stiffness", "force")


def add_parser(sub) -> None:
    r = sub.add_parser(
        "run", help="run one reach-and-push scenario (summary, time series; figures with --plots)",
        description="Run one reach-and-push scenario. Flags override the keys of --config. "
                    "Outputs are checked before the simulation starts and written atomically.")
    r.add_argument("--config", metavar="YAML", default=None,
                   help="scenario file (keys of ScenarioConfig, docs/scenario.md); flags override it")
    r.add_argument("--strategy", choices=["coupled", "decoupled"], default=None)
    r.add_argument("--goal", **T.VEC3, default=None, help="object centre in the NED world frame, m")
    r.add_argument("--stiffness", type=T.positive_float, default=None, help="object stiffness Ke, N/m")
    r.add_argument("--force", type=T.positive_float, default=None, help="desired contact force F_des, N")
    r.add_argument("--threshold", type=T.positive_float, default=None,
                   help="decoupled only: task-decomposition threshold L, m (default: the arm's length)")
    r.add_argument("--decomposition", choices=["distance", "reachable"], default=None,
                   help="decoupled only: switch on distance (Algorithm 1) or once the goal is reachable")
    r.add_argument("--arm-path", dest="arm_path", choices=["cartesian", "joint"], default=None,
                   help="decoupled only: the arm's path after the switch")
    r.add_argument("--strict", action="store_true", default=None,
                   help="F_des above the strategy's feasible force at the goal (uvms feasible) is an error, not a warning")
    r.add_argument("--current", **T.VEC3, default=None, help="water current current_W, NED world frame, m/s")
    r.add_argument("--thruster-lag", dest="thruster_lag", action=argparse.BooleanOptionalAction, default=None,
                   help="the model's thruster response on the vehicle's force (Nessie: 0.55 Hz after one sample)")
    r.add_argument("--duration", type=T.positive_float, default=None, help="simulated time, s (default 150)")
    r.add_argument("--model", default=None, help="built-in model name or model YAML (default nessie-hdt)")
    r.add_argument("--controller", type=T.module_attr, default=None, metavar="MODULE:NAME",
                   help="your controller: a class Name(model, task) or a function f(meas) -> tau")
    r.add_argument("--sensors", choices=["off", "nominal"], default=None,
                   help="nominal: the controllers see the navigation's estimate from the model's sensors "
                   "(docs/sensing.md); off (default): the true state")
    r.add_argument("--sensor-noise-scale", dest="sensor_noise_scale", type=T.nonnegative_float, default=None,
                   help="multiplies every sensor noise figure (default 1)")
    r.add_argument("--sensor-latency", dest="sensor_latency", type=T.nonnegative_float, default=None,
                   help="every sensor's latency, s (default: the model file's)")
    r.add_argument("--mcap", action="store_true",
                   help="also write run.mcap: the run as ROS 2 messages (sensors, odometry, TF; docs/sensing.md)")
    r.add_argument("--out", default=None, help="output folder (default out/run-<strategy>)")
    r.add_argument("--overwrite", action="store_true",
                   help="replace a folder that holds another configuration's run")
    r.add_argument("--plots", action="store_true", help="also draw the six PNG figures (about 2 s more)")
    r.add_argument("--no-animation", action="store_true",
                   help="do not write animation.html (the 3D view of the run, docs/animation.md)")
    r.add_argument("--json", action="store_true", help="print the summary as strict JSON on stdout")
    r.set_defaults(func=cmd_run)


def scenario_from_args(args):
    """The validated ScenarioConfig of ``--config`` and the flags (flags win)."""
    from pydantic import ValidationError

    from uvms.cli.common import load_yaml_mapping
    from uvms.errors import format_validation_error
    from uvms.experiments.scenario import ScenarioConfig

    data = load_yaml_mapping(args.config, "--config") if args.config else {}
    if not args.config:
        missing = [f"--{f}" for f in REQUIRED_WITHOUT_CONFIG if getattr(args, f) is None
                   and not (f == "strategy" and args.controller is not None)]
        if missing:
            raise ConfigError(f"{', '.join(missing)}: required (or give a scenario file with --config)")
    for flag, key in FLAGS.items():
        val = getattr(args, flag)
        if val is not None:
            data[key] = tuple(val) if isinstance(val, list) else val
    try:
        cfg = ScenarioConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(f"--config {args.config}" if args.config else "run", exc,
                                                  allowed=list(ScenarioConfig.model_fields))) from None
    where = {k: f"--{f.replace('_', '-')}" if getattr(args, f) is not None else f"--config key '{k}'"
             for f, k in FLAGS.items()}
    if cfg.strategy == "coupled" and args.controller is None:
        for key, default in (("threshold", None), ("decomposition", "distance"), ("arm_path", "cartesian")):
            if getattr(cfg, key) != default:
                raise ConfigError(f"{where[key]}: only the decoupled strategy uses it; the coupled strategy "
                                  f"has no task decomposition")
    if cfg.decomposition == "reachable" and cfg.threshold is not None:
        raise ConfigError(f"{where['threshold']}: the reachable decomposition uses no threshold")
    return cfg, where


def _user_controller(spec, est, ctrl):
    """The controller named by ``--controller``: a class built as ``Name(model, task)``, or a function."""
    from uvms.cli.common import import_object
    from uvms.sim.simulator import as_controller

    mod, name = spec
    obj = import_object(mod, name, "--controller")
    if isinstance(obj, type):
        try:
            obj = obj(est, ctrl.task)
        except Exception as exc:  # noqa: BLE001 -- the user's constructor
            raise ConfigError(f"--controller {mod}:{name}: {name}(model, task) failed: "
                              f"{type(exc).__name__}: {exc}") from None
    try:
        return as_controller(obj)
    except TypeError as exc:
        raise ConfigError(f"--controller {mod}:{name}: {exc}") from None


def cmd_run(args) -> int:
    from uvms.cli.common import check_model_arg, compile_notice, light_exit
    from uvms.files import RunFolder

    if args.controller is None:  # a user's controller may leave a file for the final collection to flush
        light_exit()

    cfg, where = scenario_from_args(args)
    check_model_arg(cfg.model, where["model"])
    compile_notice(strategies=() if args.controller is not None else (cfg.strategy,))  # says so; on every core

    from uvms.experiments.scenario import build

    import warnings

    with warnings.catch_warnings(record=True) as caught:  # F_des above the feasible force: one line
        warnings.simplefilter("always")
        plant, est, sim, ctrl, q0 = build(cfg)  # a goal inside the vehicle... before any output
    for w in caught:
        print(f"uvms run: warning: {w.message}", file=sys.stderr)
    spec = f"{args.controller[0]}:{args.controller[1]}" if args.controller else None
    if args.controller:
        ctrl = _user_controller(args.controller, est, ctrl)
    label = spec or cfg.strategy
    out = Path(args.out or f"out/run-{cfg.strategy if spec is None else 'custom'}")
    folder = RunFolder(out, {"config": cfg.model_dump(mode="json"), "controller": spec}, "--out", args.overwrite)
    try:
        if folder.rerun:
            print(f"uvms run: {out} holds a run of this configuration: replacing its files", file=sys.stderr)
        elif folder.replaced:
            print(f"uvms run: --overwrite: replacing the run of another configuration in {out}", file=sys.stderr)
        res, summary = _simulate(cfg, plant, sim, ctrl, q0, label, quiet=args.json and not sys.stderr.isatty())
        if spec:
            summary.update(strategy="custom", controller=spec)
        files = write_run_files(folder.tmp, cfg, res, summary, plots=args.plots,
                                animation=not args.no_animation)
        if args.mcap and res is not None:
            from uvms.viz.mcap import write_mcap

            files.append(write_mcap(folder.tmp / "run.mcap", plant, res, sensing=sim.sensing))
        files = folder.commit(files)
    except BaseException:
        folder.discard()
        raise
    _report(summary, files, out, args.json)
    return 1 if summary.get("diverged") else 0


def _simulate(cfg, plant, sim, ctrl, q0, label, quiet):
    from tqdm import tqdm

    from uvms.errors import SimulationError
    from uvms.experiments.scenario import summarize

    bar = tqdm(total=round(cfg.duration, 1), unit="s sim", desc=label, file=sys.stderr, disable=quiet,
               bar_format="{l_bar}{bar}| {n:.1f}/{total:.0f} s [{elapsed}]", mininterval=0.25)

    def progress(t, total):
        if int(t * 10) % 50 == 0:
            bar.n = round(t, 1)
            bar.refresh()

    t0 = time.perf_counter()
    error = None
    try:
        result = sim.run(ctrl, cfg.duration, q0=q0, progress=progress)
    except SimulationError as exc:
        result, error = getattr(exc, "result", None), exc
    finally:
        bar.n = bar.total if error is None else bar.n
        bar.close()
    wall = time.perf_counter() - t0
    if result is not None:
        _fill_task_columns(result, ctrl)
    summary = summarize(cfg, plant, result, wall)
    if error is not None:
        summary.update(diverged=True, error=str(error), error_type=type(error).__name__, success=False,
                       reason=f"diverged: {error}")
    return result, summary


def _fill_task_columns(result, ctrl) -> None:
    """A user controller need not log the scenario's columns: the normal force f_n is the contact
    force along the object's normal, force control is 'active' while in contact, and the
    reference (unknown) is NaN, so that its position error is null, not invented."""
    import numpy as np

    ex = result.extra
    n = len(result.t)
    if "f_n" not in ex:
        normal = np.asarray(getattr(getattr(ctrl, "task", None), "normal_W", (1.0, 0.0, 0.0)), dtype=float)
        ex["f_n"] = result.f_contact_W @ (normal / np.linalg.norm(normal))
    if "force_active" not in ex:
        ex["force_active"] = (ex["f_n"] > 0).astype(float)
    for c in "xyz":
        ex.setdefault(f"ref_{c}", np.full(n, np.nan))


def write_run_files(folder: Path, cfg, result, summary: dict, plots: bool = False,
                    animation: bool = False) -> list[Path]:
    """``summary.json``, ``config.json``, ``timeseries.csv`` (and the figures, the animation) into ``folder``."""
    from uvms.files import dumps

    folder = Path(folder)
    files = [folder / "summary.json", folder / "config.json"]
    files[0].write_text(dumps(summary) + "\n")
    files[1].write_text(cfg.model_dump_json(indent=2) + "\n")
    if result is not None:
        from uvms.files import write_csv

        cols = result.columns()  # arrays: the CSV and the animation need no pandas (its import is ~0.3 s)
        files.append(write_csv(cols, folder / "timeseries.csv"))
        if animation:
            from uvms.model import load_model
            from uvms.viz.animate import animation_html, run_kwargs

            model = load_model(cfg.model)
            files.append(folder / "animation.html")
            files[-1].write_text(animation_html(model, **run_kwargs(cols, cfg.model_dump(mode="json"), model)))
        if plots:
            from uvms.model import load_model
            from uvms.viz.outputs import run_meta
            from uvms.viz.plots import save_run_figures

            files += save_run_figures(result.to_pandas(), run_meta(cfg, load_model(cfg.model)), folder)
    return files


def _report(s: dict, files, out: Path, as_json: bool) -> None:
    from uvms.files import dumps

    if as_json:
        print(dumps(s))
        return

    def num(x, fmt):
        return "n/a" if x is None or x != x else format(x, fmt)

    verdict = "success" if s.get("success") else f"FAILED: {s.get('reason') or 'see summary.json'}"
    print(f"{s.get('controller', s['strategy'])}: contact {s['contact']} at {s['contact_time_s']} s, steady force "
          f"{num(s['steady_force_n'], '.1f')} N (F_des {s['force_des']} N), position GRMS "
          f"{num(s['position_grms_m'], '.3f')} m, force GRMS {num(s['force_grms_n'], '.2f')} N, joint limits hit: "
          f"{', '.join(s['joint_limit_hits']) or 'none'}, wall {s['wall_time_s']:.2f} s; {verdict}")
    print(f"wrote {len(files)} files to {out}")
