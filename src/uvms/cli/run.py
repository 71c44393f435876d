"""``uvms run``: one reach-and-push scenario, its summary, time series and (on request) figures.

The scenario comes from flags, from ``--config scenario.yaml`` (the keys of
``uvms.scenario.ScenarioConfig``, docs/scenario.md), or both: a flag given on the
command line overrides the file's key. Without ``--config`` (and without ``--task``),
``--strategy``, ``--goal``, ``--stiffness`` and ``--force`` are required.

Output folder (``--out``, default ``out/run-<strategy>``): ``summary.json`` (strict JSON: NaN
and Inf are ``null``), ``config.json``, ``timeseries.csv``, ``animation.html`` (the run in 3D, one
self-contained file; ``--no-animation`` leaves it out) and ``run.json`` (package version,
configuration, sha256 of every file); with ``--plots`` also the six figures. The figures take
longer to draw than the 150 s simulation takes to run, so they are drawn only when asked.
Everything is checked, and the folder locked, before anything compiles or runs; the files are
written into a hidden folder inside ``--out`` and moved into place when complete
(:class:`uvms.files.RunFolder`). A rerun of the same configuration replaces only the files its
earlier run recorded in ``run.json`` (and removes those it does not write again: no stale
figures); anything else in the folder is never touched. A folder holding another
configuration's run is replaced only with ``--overwrite``; a non-empty folder that is not a
uvms output is never written into. Exit status: 0 the summary says success, 1 a failed run
(its reason on the last line), 2 a usage error (docs/conventions.md).

``--controller module:Name`` (or ``path/file.py:Name``) runs your own controller on the
scenario's plant, contact and initial state: a class is instantiated as ``Name(model, task)``
with the controller's estimated model (never the plant) and the
:class:`uvms.control.task.ContactGoal`; a function is used as ``f(meas) -> tau``
(docs/controllers.md). ``--task module:Name`` runs your own :class:`uvms.Task` subclass, built as
``Name(config)`` with the run's validated scenario (or ``Name()`` when its constructor takes no
``config``), in place of the reach-and-push (:class:`uvms.scenario.ReachAndPush`): its
objects, initial state, log columns, metrics, verdict and, unless --duration or the file gives
one, its own ``duration``; a contact-free task without --strategy or --controller runs on a zero
command (docs/tasks.md).

The run is one episode (:class:`uvms.Episode`): this module parses, calls
:func:`uvms.scenario.run_episode` and prints.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from uvms.cli import types as T
from uvms.errors import ConfigError, SimulationError, one_line
from uvms.model import DEFAULT_MODEL

# flag -> ScenarioConfig key; a flag left out keeps the --config file's value (or the default)
FLAGS = {
    "strategy": "strategy",
    "goal": "goal",
    "stiffness": "stiffness",
    "force": "force_des",
    "threshold": "threshold",
    "decomposition": "decomposition",
    "arm_path": "arm_path",
    "trajectory": "trajectory",
    "current": "current_W",
    "thruster_lag": "thruster_lag",
    "duration": "duration",
    "model": "model",
    "strict": "strict_force",
    "sensors": "sensors",
    "sensor_noise_scale": "sensor_noise_scale",
    "sensor_latency": "sensor_latency_s",
    "contact_navigation": "contact_navigation",
    "tangent_priority": "tangent_priority",
    "friction": "friction",
    "collisions": "collisions",
    "waves": "waves",
    "surface_z": "surface_z",
}
REQUIRED_WITHOUT_CONFIG = ("strategy", "goal", "stiffness", "force")


def add_parser(sub) -> None:
    r = sub.add_parser(
        "run",
        help="run one reach-and-push scenario (summary, time series; figures with --plots)",
        description="Run one reach-and-push scenario. Flags override the keys of --config. "
        "Outputs are checked before the simulation starts and written atomically.",
    )
    r.add_argument(
        "--config",
        metavar="YAML",
        default=None,
        help="scenario file (keys of ScenarioConfig, docs/scenario.md); flags override it",
    )
    req = " (required unless --config gives it)"
    r.add_argument(
        "--strategy",
        choices=["coupled", "decoupled"],
        default=None,
        help="the controller of the paper to run" + req[:-1] + " or --controller replaces it)",
    )
    r.add_argument("--goal", **T.VEC3, default=None, help="object centre in the NED world frame, m" + req)
    r.add_argument("--stiffness", type=T.positive_float, default=None, help="object stiffness Ke, N/m" + req)
    r.add_argument("--force", type=T.positive_float, default=None, help="desired contact force F_des, N" + req)
    r.add_argument(
        "--threshold",
        type=T.positive_float,
        default=None,
        help="decoupled only: task-decomposition threshold L, m (default: the arm's length)",
    )
    r.add_argument(
        "--decomposition",
        choices=["distance", "reachable"],
        default=None,
        help="decoupled only: switch on distance (Algorithm 1) or once the goal is reachable",
    )
    r.add_argument(
        "--arm-path",
        dest="arm_path",
        choices=["cartesian", "joint"],
        default=None,
        help="decoupled only: the arm's path after the switch",
    )
    r.add_argument(
        "--trajectory",
        choices=["cycloid", "planned"],
        default=None,
        help="the approach: the paper's cycloids (default) or planned for the whole UVMS under the "
        "thrusters' and joints' limits (TOPP-RA; install uvms[plan])",
    )
    r.add_argument(
        "--strict",
        action="store_true",
        default=None,
        help="F_des above the strategy's feasible force at the goal (uvms feasible) is an error, not a warning",
    )
    r.add_argument("--current", **T.VEC3, default=None, help="water current current_W, NED world frame, m/s")
    r.add_argument(
        "--waves",
        nargs=3,
        type=T.finite_float,
        metavar=("HS", "TP", "DIR_DEG"),
        default=None,
        help="a regular wave: height HS m (crest to trough), period TP s, travelling towards DIR_DEG "
        "degrees from north towards east (NED); the scenario's waves: block gives a JONSWAP sea "
        "(docs/sea.md)",
    )
    r.add_argument(
        "--surface-z",
        dest="surface_z",
        type=T.finite_float,
        default=None,
        help="the sea surface, world NED z, m (default -5: depth = z - surface_z; docs/sea.md)",
    )
    r.add_argument(
        "--friction",
        nargs="+",
        type=T.nonnegative_float,
        metavar=("MU_S", "MU_K"),
        default=None,
        help="Coulomb friction of the contact: static and kinetic coefficients (one value: both; "
        "default 0, frictionless; docs/contact.md)",
    )
    r.add_argument(
        "--collisions",
        choices=("fail", "allow", "off"),
        default=None,
        help="whole-body contact: every link's collision shapes touch the object; 'fail': a contact by a "
        "body other than the end-effector fails the run, 'allow': recorded only; default 'off', the "
        "end-effector point alone (docs/contact.md)",
    )
    r.add_argument(
        "--thruster-lag",
        dest="thruster_lag",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="the model file's thruster response (actuation.thruster_response) on the vehicle's force",
    )
    r.add_argument("--duration", type=T.positive_float, default=None, help="simulated time, s (default 150)")
    r.add_argument("--model", default=None, help=f"built-in model name or model YAML (default {DEFAULT_MODEL})")
    r.add_argument(
        "--controller",
        type=T.module_attr,
        default=None,
        metavar="MODULE:NAME",
        help="your controller: a class Name(model, task) or a function f(meas) -> tau",
    )
    r.add_argument(
        "--sensors",
        choices=["off", "nominal"],
        default=None,
        help="nominal: the controllers see the navigation's estimate from the model's sensors "
        "(docs/sensing.md); off (default): the true state",
    )
    r.add_argument(
        "--sensor-noise-scale",
        dest="sensor_noise_scale",
        type=T.nonnegative_float,
        default=None,
        help="multiplies every sensor noise figure (default 1)",
    )
    r.add_argument(
        "--sensor-latency",
        dest="sensor_latency",
        type=T.nonnegative_float,
        default=None,
        help="every sensor's latency, s (default: the model file's)",
    )
    r.add_argument(
        "--contact-navigation",
        dest="contact_navigation",
        action="store_true",
        default=None,
        help="with --sensors nominal: the arm as a navigation sensor while the end-effector sticks to "
        "the object (docs/sensing.md)",
    )
    r.add_argument(
        "--tangent-priority",
        dest="tangent_priority",
        choices=("position", "friction"),
        default=None,
        help="in contact, the tangent plane: 'friction' leaves it to the static friction (the position law "
        "acts only along the normal; docs/control.md); 'position' (default, the paper's): the law as it is",
    )
    r.add_argument(
        "--mcap",
        action="store_true",
        help="also write run.mcap and metadata.yaml: the run as a rosbag2 bag (sensors, odometry, TF; docs/sensing.md)",
    )
    r.add_argument(
        "--task",
        type=T.module_attr,
        default=None,
        metavar="MODULE:NAME",
        help="your uvms.Task subclass, built as Name(config), in place of the reach-and-push",
    )
    r.add_argument("--out", default=None, help="output folder (default out/run-<strategy>)")
    r.add_argument("--overwrite", action="store_true", help="replace a folder that holds another configuration's run")
    r.add_argument("--plots", action="store_true", help="also draw the six PNG figures (about 2 s more)")
    r.add_argument(
        "--no-animation",
        action="store_true",
        help="do not write animation.html (the 3D view of the run, docs/animation.md)",
    )
    r.add_argument("--json", action="store_true", help="print the summary as strict JSON on stdout")
    r.set_defaults(func=cmd_run)


def scenario_from_args(args):
    """The validated ScenarioConfig of ``--config`` and the flags (flags win)."""
    from pydantic import ValidationError

    if args.config is None and getattr(args, "task", None) is None:  # before any import of the scenario (~1-3 s)
        missing = [
            f"--{f}"
            for f in REQUIRED_WITHOUT_CONFIG
            if getattr(args, f) is None and not (f == "strategy" and args.controller is not None)
        ]
        if missing:
            raise ConfigError(f"{', '.join(missing)}: required (or give a scenario file with --config)")

    from uvms.errors import format_validation_error
    from uvms.scenario import ScenarioConfig, unused_keys

    data = {}
    if args.config is not None:  # (uvms.experiments.sweep, its reader, is imported only for a file)
        from uvms.experiments.sweep import load_yaml_mapping

        data = load_yaml_mapping(args.config, "--config")
    if args.friction is not None:  # MU_S [MU_K]: one value means both
        if len(args.friction) > 2:
            raise ConfigError(f"--friction: expected MU_S [MU_K], got {len(args.friction)} values")
        args.friction = args.friction[0] if len(args.friction) == 1 else args.friction
    if args.waves is not None:  # HS TP DIR_DEG: a regular wave (the file's water_depth, if any, is kept)
        hs, tp, dr = args.waves
        keep = data.get("waves") if isinstance(data.get("waves"), dict) else {}
        args.waves = {
            "kind": "regular",
            "height": hs,
            "period": tp,
            "direction": dr,
            **({"water_depth": keep["water_depth"]} if "water_depth" in keep else {}),
        }
    for flag, key in FLAGS.items():
        val = getattr(args, flag)
        if val is not None:
            data[key] = tuple(val) if isinstance(val, list) else val
    try:
        cfg = ScenarioConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(
            format_validation_error(
                f"--config {args.config}" if args.config else "run", exc, allowed=list(ScenarioConfig.model_fields)
            )
        ) from None
    where = {
        k: f"--{f.replace('_', '-')}" if getattr(args, f) is not None else f"--config key '{k}'"
        for f, k in FLAGS.items()
    }
    file_keys = (
        ()
        if args.config is None
        else tuple(k for k in data if _flag_of(k) is None or getattr(args, _flag_of(k)) is None)
    )
    where["_file_keys"] = file_keys
    for key, why in unused_keys(cfg, controller=args.controller is not None):  # options that would do nothing
        raise ConfigError(f"{where.get(key, f'--config key {key!r}')}: {why}")
    if cfg.trajectory == "planned":
        for key, default in (("decomposition", "distance"), ("arm_path", "cartesian")):
            if getattr(cfg, key) != default:
                raise ConfigError(
                    f"{where[key]}: the planned trajectory has no task decomposition (its path "
                    f"moves the vehicle and the arm together)"
                )
    return cfg, where


def _flag_of(key: str) -> str | None:
    return next((f for f, k in FLAGS.items() if k == key), None)


class _ZeroCommand:
    """The controller of a contact-free ``--task`` without --strategy or --controller: a zero
    command (the vehicle and the arm left to themselves; the task judges the run)."""

    def __init__(self, nv: int):
        import numpy as np

        self._zero = np.zeros(nv)

    def reset(self, meas) -> None:
        pass

    def __call__(self, meas):
        return self._zero.copy()


def _user_controller(spec, est, task):
    """The controller named by ``--controller``: a class built as ``Name(model, task)``, or a function."""
    from uvms.cli.common import CheckedController, import_object
    from uvms.sim.simulator import as_controller

    mod, name = spec
    obj = import_object(mod, name, "--controller")
    if isinstance(obj, type):
        try:
            obj = obj(est, task)
        except Exception as exc:  # noqa: BLE001 -- the user's constructor
            raise ConfigError(
                f"--controller {mod}:{name}: {name}(model, task) failed: {type(exc).__name__}: {exc}"
            ) from None
    try:
        return CheckedController(as_controller(obj), f"{mod}:{name}", est.nv)
    except TypeError as exc:
        raise ConfigError(f"--controller {mod}:{name}: {exc}") from None


def _user_task(spec, cfg):
    """The task named by ``--task``: a :class:`uvms.Task` subclass, built as ``Name(config)`` when
    its constructor takes a ``config`` (as ``uvms.Task``'s does), else as ``Name()`` with its own
    defaults (the run's scenario then in its ``config`` attribute)."""
    import inspect

    from uvms.cli.common import check_task, import_object, shown
    from uvms.episode import Task

    mod, name = spec
    cls = import_object(mod, name, "--task")
    if not (isinstance(cls, type) and issubclass(cls, Task)):
        what = (
            f"class {cls.__name__} is not a subclass of uvms.Task (its bases: "
            f"{', '.join(b.__name__ for b in cls.__bases__)})"
            if isinstance(cls, type)
            else f"{name} is {type(cls).__name__} {shown(cls)}, not a class"
        )
        raise ConfigError(f"--task {mod}:{name}: {what}; expected a subclass of uvms.Task (docs/scenario.md)")
    try:
        takes_config = "config" in inspect.signature(cls).parameters
    except (TypeError, ValueError):
        takes_config = True
    call = f"{name}(config)" if takes_config else f"{name}()"
    try:
        task = cls(cfg) if takes_config else cls()
    except Exception as exc:  # noqa: BLE001 -- the user's constructor
        raise ConfigError(f"--task {mod}:{name}: {call} failed: {type(exc).__name__}: {exc}") from None
    if getattr(task, "config", None) is None:
        task.config = cfg
    return check_task(task, f"{mod}:{name}")


def _task_duration(task, cfg, where, spec):
    """The run's scenario with the task's own ``duration`` (s) unless --duration or the --config
    file gave one."""
    d = getattr(task, "duration", None)
    if d is None or where["duration"] == "--duration" or _config_has(where, "duration"):
        return cfg
    if isinstance(d, bool) or not isinstance(d, (int, float)) or not (d > 0 and d < float("inf")):
        raise ConfigError(f"--task {spec}: its duration: expected a positive time in s, got {d!r}")
    return cfg.model_copy(update={"duration": float(d)})


def _config_has(where, key) -> bool:
    return bool(where.get("_file_keys")) and key in where["_file_keys"]


def cmd_run(args) -> int:
    from uvms.cli.common import light_exit

    gc_pause = None
    if args.controller is None and args.task is None:  # user code may leave a file for the final collection
        light_exit()
        gc_pause = StartupGC()  # (and its start-up may make garbage that needs the collector)
    args._startup_gc = gc_pause
    try:
        return _cmd_run(args)
    finally:
        if gc_pause is not None:
            gc_pause.close()


def _cmd_run(args) -> int:
    from uvms.cli.common import check_log_memory, check_model_arg, compile_notice, model_inputs, module_input
    from uvms.files import RunFolder

    # the cheap checks first: arguments, the extras asked for, the model file, the output folder, the log's size
    cfg, where = scenario_from_args(args)
    if args.plots or args.mcap:
        from uvms.extras import check

        if args.plots:
            check("viz", "uvms run --plots")
        if args.mcap:
            check("mcap", "uvms run --mcap")
    model = check_model_arg(cfg.model, where["model"])
    task = None
    if args.task is not None:  # the user's task, built before anything runs: its duration is the run's
        task = _user_task(args.task, cfg)
        cfg = _task_duration(task, cfg, where, f"{args.task[0]}:{args.task[1]}")
        task.config = cfg if isinstance(getattr(task, "config", None), type(cfg)) else task.config
    args._task_object = task
    check_log_memory(model, cfg.duration, cfg.control_rate, where["duration"])
    spec = f"{args.controller[0]}:{args.controller[1]}" if args.controller else None
    task_spec = f"{args.task[0]}:{args.task[1]}" if args.task else None
    out = args.out if args.out is not None else f"out/run-{cfg.strategy if spec is None else 'custom'}"
    identity = {"config": cfg.model_dump(mode="json"), "controller": spec}
    if task_spec:
        identity["task"] = task_spec
    from uvms.viz.outputs import RUN_FIGURE_NAMES

    inputs = [
        ("--config", args.config),
        *model_inputs(model, where["model"]),
        *module_input(args.controller, "--controller"),
        *module_input(args.task, "--task"),
    ]
    # every name this run will write, the figures too: one the earlier run did not record is refused now
    folder = RunFolder(
        out,
        identity,
        "--out",
        args.overwrite,
        outputs=RUN_FILES + (RUN_FIGURE_NAMES if args.plots else ()),
        inputs=inputs,
    )
    try:
        return _run_in(folder, args, cfg, spec, task_spec, compile_notice, where)
    finally:
        folder.discard()  # after an error, Ctrl-C or a run that could not start: the folder as it was


class StartupGC:
    """The garbage collector paused while ``uvms run`` starts: its imports, the set-up and the
    loading of its kernels make some 10^5 objects that live to the end, and the collections they
    set off (two full ones among them) took ~0.15 s and freed almost nothing. :meth:`settle`
    (at the end of the first control period) freezes what they made (:func:`gc.freeze`: no later
    collection walks them) and turns the collector back on; :meth:`pause` pauses it again;
    :meth:`close` (the command's end) leaves the collector as it was, the objects unfrozen again
    (so that a caller in the same process collects them as usual). A collector the caller had
    turned off is left alone."""

    def __init__(self):
        import gc

        self.active = gc.isenabled()
        self.froze = False
        self._frozen_before = gc.get_freeze_count()
        if self.active:
            gc.disable()

    def settle(self) -> None:
        import gc

        if self.active and not gc.isenabled():
            gc.freeze()
            self.froze = True
            gc.enable()

    def pause(self) -> None:
        import gc

        if self.active:
            gc.disable()

    def close(self) -> None:
        import gc

        if not self.active:
            return
        gc.enable()
        if self.froze and not self._frozen_before:
            gc.unfreeze()


#: the names ``uvms run`` may write into its folder (besides the figures of --plots)
RUN_FILES = ("summary.json", "config.json", "timeseries.csv", "animation.html", "run.mcap", "metadata.yaml")


def _load_model_for(cfg):
    """The scenario's model (its plant's parameters: a task's objects may depend on them)."""
    from uvms.model import load_model

    return load_model(cfg.model)


def _run_in(folder, args, cfg, spec, task_spec, compile_notice, where=None) -> int:
    import warnings

    from uvms import scenario as S

    if getattr(args, "_task_object", None) is None:
        S.check_goal(cfg, _load_model_for(cfg))  # a goal inside the vehicle: one line before compiling anything
    # says so; on every core; the dynamics and the run's own strategy's kernels (the other
    # strategy's compile at its first run, a user's controller needs none)
    gc_pause = getattr(args, "_startup_gc", None)
    if gc_pause is not None:  # a cold kernel's compilation makes garbage: the collector on meanwhile
        gc_pause.settle()
    cold = compile_notice(warm=True, strategies=() if args.controller or not cfg.strategy else (cfg.strategy,))
    if gc_pause is not None and not cold:
        gc_pause.pause()

    task = getattr(args, "_task_object", None)
    zero = False
    if task is not None and args.controller is None and args.strategy is None and not _config_has(where, "strategy"):
        try:
            zero = not tuple(task.contacts(_load_model_for(cfg)))  # a contact-free task: no push controller
        except Exception as exc:  # noqa: BLE001 -- the user's contacts()
            raise ConfigError(f"--task {task_spec}: contacts(model) failed: {type(exc).__name__}: {exc}") from None
    label = spec or ("zero command" if zero else cfg.strategy)
    with warnings.catch_warnings(record=True) as caught:  # F_des above the feasible force: one line
        warnings.simplefilter("always")
        try:
            setup = S.setup(cfg, task)  # a goal inside the vehicle... before any output
            ctrl = (
                _user_controller(args.controller, setup.estimate, S.contact_goal(cfg))
                if args.controller
                else _ZeroCommand(setup.plant.nv)
                if zero
                else S.strategy_controller(setup.config, setup.estimate, setup.plant)
            )
        except ConfigError:
            raise
        except (ValueError, SimulationError) as exc:  # the scenario cannot be run (no posture holds any
            print(f"{label}: FAILED: {one_line(exc)}", file=sys.stderr)  # force; the --task failed): a failed run
            return 1
    for w in caught:
        print(f"uvms run: warning: {w.message}", file=sys.stderr)
    if folder.rerun:
        print(f"uvms run: {folder.out} holds a run of this configuration: replacing its files", file=sys.stderr)
    elif folder.replaced:
        print(f"uvms run: --overwrite: replacing the run of another configuration in {folder.out}", file=sys.stderr)
    try:
        episode = _run(
            cfg,
            setup,
            ctrl,
            label,
            quiet=args.json and not sys.stderr.isatty(),
            animation=not args.no_animation,
            settle=None if gc_pause is None else gc_pause.settle,
        )
    except SimulationError as exc:  # the --task's method raised while the episode ran (common.check_task)
        if not exc.what.startswith("task"):
            raise
        print(f"{label}: FAILED: {one_line(exc)}", file=sys.stderr)
        return 1
    summary = episode.to_dict()
    if spec:
        summary.update(strategy="custom", controller=spec)
    if task_spec:
        summary["task"] = task_spec
    files = write_run_files(folder.tmp, cfg, episode.result, summary, plots=args.plots, animation=not args.no_animation)
    if args.mcap and episode.result is not None:
        from uvms.viz.mcap import write_bag

        files += write_bag(folder.tmp, setup.plant, episode.result, sensing=setup.physics.simulator.sensing)
    files = folder.commit(files)
    _report(summary, setup.task.report(episode), label, files, folder.out, args.json)
    return 0 if episode.success else 1  # docs/conventions.md: exit statuses


#: modules the outputs of a run import (timeseries.csv: pyarrow, its roll-pitch-yaw columns:
#: SciPy's rotations); animation.html also imports uvms.viz.animate and reads its drawing of the
#: model (uvms.viz.animate.drawing: from the cache, or made by Pinocchio)
AFTER_RUN = ("scipy.spatial.transform", "pyarrow", "pyarrow.csv")


def _run(cfg, setup, ctrl, label, quiet, animation=False, settle=None):
    """The scenario's episode, with a progress bar on stderr; ``settle`` (a :meth:`StartupGC.settle`)
    is called at the end of the first control period, once the run's kernels are loaded."""
    import threading

    from tqdm import tqdm

    from uvms.cli.common import Prefetch
    from uvms.scenario import run_episode

    # one process draws this bar: a thread lock rather than tqdm's default one, shared between
    # processes (its multiprocessing import and semaphore cost the command ~0.1 s)
    tqdm.set_lock(threading.RLock())
    bar = tqdm(
        total=round(cfg.duration, 1),
        unit="s sim",
        desc=label,
        file=sys.stderr,
        disable=quiet,
        bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s [{elapsed}]",
        mininterval=0.25,
    )

    # what writing the outputs imports, imported while the run simulates: from the end of the
    # first control period on, when every kernel of the run is loaded (Prefetch, deferred)
    after = AFTER_RUN
    if animation:

        def draw():
            from uvms.viz.animate import drawing

            drawing(setup.plant)

        after += ("uvms.viz.animate", draw)
    prefetch = Prefetch(after, deferred=True)

    def progress(t, total):
        if settle is not None:
            settle()
        prefetch.start()
        if int(t * 10) % 50 == 0:
            bar.n = round(t, 1)
            bar.refresh()

    completed = False
    try:
        with prefetch:
            episode = run_episode(setup, ctrl, progress)
        completed = not episode.error and not episode.termination
    finally:
        if completed:  # a failure or Ctrl-C leaves the bar where the run stopped
            bar.n = bar.total
        bar.close()
    return episode


def write_run_files(
    folder: Path, cfg, result, summary: dict, plots: bool = False, animation: bool = False
) -> list[Path]:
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


def _report(s: dict, line: str, label: str, files, out: Path, as_json: bool) -> None:
    from uvms.files import dumps

    if as_json:
        print(dumps(s))
        return
    print(f"{label}: {line}")
    print(f"wrote {len(files)} files to {out}")
