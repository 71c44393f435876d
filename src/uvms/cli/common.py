"""Pieces the subcommands share: model arguments, YAML files, user controllers, the compile notice."""

from __future__ import annotations

import importlib
import importlib.util
import sys
import threading
from pathlib import Path
from typing import Any

from uvms.errors import ConfigError, ModelError
from uvms.model import DEFAULT_MODEL


def _one_line(exc: BaseException) -> str:
    lines = [ln.strip() for ln in str(exc).strip().splitlines() if ln.strip()]
    return lines[0] if lines else type(exc).__name__


#: the log of a run, its table for the CSV and the animation's copy: about three times the log
LOG_COPIES = 3
#: columns a controller's log() adds beside the state, estimated (the built-in ones log ~30)
LOG_EXTRA_COLUMNS = 40


def check_log_memory(model, duration: float, control_rate: float, arg: str = "--duration") -> int:
    """Refuse, before anything is allocated, a run whose log cannot fit in memory: one row per
    control tick of t, q, v, tau, the contact force, the end-effector position and the
    controller's columns, as float64, about :data:`LOG_COPIES` times over, against the free
    physical memory (where the system says; elsewhere the check is skipped). Returns the rows."""
    import math
    import os

    rows = int(math.floor(duration * control_rate + 1e-9)) + 1
    need = rows * 8 * (1 + model.nq + 2 * model.nv + 6 + LOG_EXTRA_COLUMNS) * LOG_COPIES
    try:
        free = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return rows
    if need > free:
        raise ConfigError(
            f"{arg} {duration:g}: the run's log ({rows:.3g} samples at {control_rate:g} Hz) needs "
            f"about {need / 1e9:.3g} GB, more than the {free / 1e9:.3g} GB of free memory; "
            f"choose a shorter duration"
        )
    return rows


class CheckedController:
    """A user's controller, called as the simulator calls it, with every way it can fail turned
    into a :class:`uvms.SimulationError` naming ``spec`` (``--controller``) and the fix: its
    ``reset``/``__call__``/``log`` raising, a command that is not ``nv`` finite numbers, a ``log()``
    that is not a mapping of names to numbers. The run then fails with that reason (one line,
    exit status 1) instead of ending in a traceback."""

    def __init__(self, ctrl, spec: str, nv: int):
        self.ctrl, self.spec, self.nv = ctrl, spec, nv
        self.task = getattr(ctrl, "task", None)

    def _fail(self, what: str, msg: str, exc: BaseException | None = None):
        from uvms.errors import SimulationError

        why = f": {type(exc).__name__}: {_one_line(exc)}" if exc is not None else ""
        return SimulationError(f"controller {self.spec}: {msg}{why}", what=f"controller {what}")

    def reset(self, meas) -> None:
        try:
            self.ctrl.reset(meas)
        except Exception as exc:  # noqa: BLE001 -- the user's code
            raise self._fail("reset", "reset(meas) raised", exc) from None

    def __call__(self, meas):
        import numpy as np

        try:
            tau = self.ctrl(meas)
        except Exception as exc:  # noqa: BLE001 -- the user's code
            raise self._fail("call", "calling it with a measurement raised", exc) from None
        try:
            tau = np.asarray(tau, dtype=float)
        except (TypeError, ValueError):
            raise self._fail(
                "command",
                f"returned {type(tau).__name__}, expected {self.nv} numbers "
                f"(one generalised force per velocity: 6 for the vehicle, then one per joint)",
            ) from None
        if tau.shape != (self.nv,):
            raise self._fail(
                "command",
                f"returned a command of shape {tau.shape}, expected ({self.nv},): one "
                f"generalised force per velocity (6 for the vehicle, then one per joint)",
            )
        return tau

    def log(self) -> dict:
        import numbers

        try:
            out = self.ctrl.log()
        except Exception as exc:  # noqa: BLE001 -- the user's code
            raise self._fail("log", "log() raised", exc) from None
        if out is None:
            return {}
        if not isinstance(out, dict):
            raise self._fail("log", f"log() returned {type(out).__name__}, expected a dict of names to numbers")
        for k, v in out.items():
            if isinstance(v, bool) or not isinstance(v, numbers.Real):
                raise self._fail("log", f"log() value {k!r} is {type(v).__name__} {shown(v)}, expected a number")
        return out


#: the methods of a :class:`uvms.Task` the episode calls while it runs, with their arguments' names
TASK_METHODS = {
    "contacts": "model",
    "initialize_episode": "physics, rng",
    "before_step": "action, physics",
    "get_observation": "physics",
    "get_reward": "physics",
    "get_termination": "physics",
    "log": "physics",
}


def check_task(task, spec: str):
    """A user's task (``--task``), its methods wrapped on the instance so that every way it can
    fail is one line naming ``spec`` and the method, as :class:`CheckedController` does for a
    controller: a method the episode calls while it runs (:data:`TASK_METHODS`) that raises
    raises :class:`uvms.SimulationError` ("task mod:Name: log(physics) raised: ..."), which
    ``uvms run`` reports as a failed run; ``metrics`` or ``verdict`` raising (or returning what
    is not a mapping, or not ``(success, reasons)``) makes the episode a failure with that reason
    (its log is still written); a ``report`` that raises is replaced by :meth:`uvms.Task.report`."""
    from uvms.episode import Task
    from uvms.errors import SimulationError

    failed: list[str] = []

    def why(name, args, exc):
        return f"task {spec}: {name}({args}) raised: {type(exc).__name__}: {_one_line(exc)}"

    def during(name, args):
        method = getattr(task, name)

        def call(*a, **k):
            try:
                return method(*a, **k)
            except SimulationError:
                raise
            except Exception as exc:  # noqa: BLE001 -- the user's code
                raise SimulationError(why(name, args, exc), what=f"task {name}") from None

        return call

    def metrics(result):
        try:
            out = user_metrics(result)
        except Exception as exc:  # noqa: BLE001 -- the user's code
            failed.append(why("metrics", "result", exc))
            return {}
        if not isinstance(out, dict):
            failed.append(
                f"task {spec}: metrics(result) returned {type(out).__name__}, expected a dict of names to values"
            )
            return {}
        return out

    def verdict(result):
        if failed:
            return False, [*result.termination, *failed]
        try:
            out = user_verdict(result)
        except Exception as exc:  # noqa: BLE001 -- the user's code
            return False, [*result.termination, why("verdict", "result", exc)]
        if not (isinstance(out, (tuple, list)) and len(out) == 2 and isinstance(out[1], (list, tuple))):
            return False, [
                *result.termination,
                f"task {spec}: verdict(result) returned {shown(out)}, expected "
                f"(success, reasons): a bool and a list of reasons",
            ]
        return bool(out[0]), [str(r) for r in out[1]]

    def report(result):
        try:
            return str(user_report(result))
        except Exception:  # noqa: BLE001 -- the user's code: the default line says the verdict
            return Task.report(task, result)

    user_metrics, user_verdict, user_report = task.metrics, task.verdict, task.report
    try:
        for name, args in TASK_METHODS.items():
            setattr(task, name, during(name, args))
        task.metrics, task.verdict, task.report = metrics, verdict, report
    except AttributeError:  # a task whose instance takes no attributes (__slots__): left as it is
        pass
    return task


def shown(v) -> str:
    """A value as a user wrote it: NumPy scalars as plain numbers, long values cut."""
    if hasattr(v, "tolist") and type(v).__module__ == "numpy":
        v = v.tolist()
    text = repr(v)
    return text if len(text) <= 40 else text[:37] + "..."


def local_workers(args, default: int | None = None) -> int | None:
    """``--workers`` of a command that also has ``--scheduler``: refused beside it (the Dask
    cluster's workers run the work, a local count would do nothing); else the value given, or
    ``default``."""
    if args.workers is not None and getattr(args, "scheduler", None) is not None:
        raise ConfigError(
            f"--workers {args.workers}: the number of local processes; with --scheduler the "
            f"Dask cluster's workers run everything: leave --workers out"
        )
    return default if args.workers is None else args.workers


def check_model_arg(name: str, arg: str = "--model"):
    """Load the model named by a command-line argument, or raise one clear line naming ``arg``."""
    from uvms.model import load_model

    if Path(name).is_dir():
        raise ConfigError(
            f"{arg} {name}: is a folder; expected a built-in model name ({DEFAULT_MODEL}), a model YAML or a URDF file"
        )
    try:
        return load_model(name)
    except ModelError as exc:
        raise ConfigError(f"{arg}: {_one_line(exc)}") from None
    except OSError as exc:
        raise ConfigError(f"{arg} {name}: cannot read it: {exc.strerror or exc}") from None


def model_inputs(model, arg: str = "--model") -> list[tuple[str, str]]:
    """The files a loaded model was read from (its model file, URDF or xacro and every file
    these include), as ``(argument, path)`` pairs for the output checks of :mod:`uvms.files`."""
    paths = [model.source_path, *(model.sources or {}).get("files", ())]
    return [(arg, p) for p in dict.fromkeys(map(str, paths)) if p]


def recording_inputs(runs, arg: str = "PREFIX") -> list[tuple[str, str]]:
    """The files of recorded runs (path prefixes: PREFIX_mocap.csv, _imu.csv, _joint_states.csv)."""
    return [(arg, f"{p}_{kind}.csv") for p in runs for kind in ("mocap", "imu", "joint_states")]


def module_input(spec, arg: str) -> list[tuple[str, str]]:
    """The file of a ``module:Name`` argument that names a ``.py`` file (none for a module name)."""
    if spec is None:
        return []
    mod = spec[0]
    return [(arg, mod)] if mod.endswith(".py") or "/" in mod or "\\" in mod else []


def import_object(module: str, name: str, arg: str):
    """``module:name`` where ``module`` is an importable module or a ``.py`` file path."""
    try:
        if module.endswith(".py") or "/" in module or "\\" in module:
            path = Path(module)
            if not path.is_file():
                raise ConfigError(f"{arg} {module}:{name}: no such file {path}")
            spec = importlib.util.spec_from_file_location(f"uvms_user_{path.stem}", path)
            if spec is None or spec.loader is None:  # not a Python source file (no loader for its suffix)
                raise ConfigError(f"{arg} {module}:{name}: {path} is not a Python file (.py)")
            mod = importlib.util.module_from_spec(spec)
            sys.modules[spec.name] = mod
            spec.loader.exec_module(mod)
        else:
            mod = importlib.import_module(module)
    except ConfigError:
        raise
    except Exception as exc:  # noqa: BLE001 -- any failure to import the user's code is one line
        raise ConfigError(
            f"{arg} {module}:{name}: cannot import {module}: {type(exc).__name__}: {_one_line(exc)}"
        ) from None
    try:
        return getattr(mod, name)
    except AttributeError:
        raise ConfigError(f"{arg} {module}:{name}: {module} has no attribute {name!r}") from None


NOTICE = "uvms: compiling the dynamics and control kernels it needs, once after an install or a change (about 30 s on 2 cores)..."


def compile_notice(warm: bool = False, strategies: tuple[str, ...] | None = None) -> bool:
    """Say on stderr, in one line, when this process starts compiling a kernel of uvms: numba
    found no valid cache for it (once after an install or a kernel change). The line comes from
    numba's own ``numba:compile`` event, which fires only when a kernel is really compiled (never
    when it loads from the cache), the first time only; so a kernel that is stale but that the
    command never calls does not announce a compilation that does not happen.

    When the dynamics or control kernels are cold (:func:`cold_kernels`; another module's, such as
    the tether's, compile where first called), the compilation is done here, on every core:
    the control kernels of each of ``strategies`` (default: none; with ``warm``: both) in
    processes of their own (:func:`uvms.control.kernels.warm`, by argument types alone, in the
    stages of ``WARM_STAGES``); the dynamics kernels the controllers' estimates and the public
    functions call in one more (:func:`warm_dynamics`, part ``"api"``); the plant's step in this
    one (part ``"step"``) meanwhile; then this waits for them. With ``warm`` the dynamics kernels
    are compiled even with no strategy, so that the worker processes of a sweep load the cache
    instead of each compiling the same kernels. ``uvms run`` names only the strategy it runs: the
    other's kernels compile at its first run. Returns whether one of them was cold."""
    import uvms.control.kernels  # noqa: F401
    import uvms.dynamics.kernels  # noqa: F401 -- importing compiles nothing; the first call does
    import uvms.scenario  # noqa: F401 -- and the controllers' modules

    _announce_compilation()
    strategies = (("coupled", "decoupled") if warm else ()) if strategies is None else tuple(strategies)
    cold = cold_kernels()
    control_cold = any(n.startswith("uvms.control.kernels.") for n in cold)
    dynamics_cold = any(n.startswith("uvms.dynamics.kernels.") for n in cold)
    if not (control_cold or dynamics_cold):
        return False
    stop = threading.Event()
    stagers = [_warm_stages(s, stop) for s in strategies] if control_cold else []
    api = None
    if stagers or ((warm or stagers) and dynamics_cold):
        _ANNOUNCER[0].say()
    try:
        if (warm or stagers) and dynamics_cold:
            _ = _load_default_model().kernel  # the kinematics and the mass matrix, which every part calls: once, first
            api = _warm_thread(((_DYNAMICS_API,),), stop, "uvms-warm-dynamics")
        if warm or stagers:
            warm_dynamics("step" if api is not None else "all")
            if api is not None:
                api.join()
                warm_dynamics("api")  # loads what the process compiled (or compiles what it could not)
    except BaseException:  # Ctrl-C or a failure here: the warm-up processes stop too, at once
        stop.set()
        raise
    finally:
        if api is not None:
            api.join()
        for t in stagers:
            t.join()
    return True


def _warm_stages(strategy: str, stop):
    """A thread that runs ``strategy``'s WARM_STAGES (uvms.control.kernels): each stage's groups in
    processes of their own at once, then the next stage. Below 4 cores, one process for all, in
    the order of WARM_ORDER_FEW_CORES (the dynamics and the other strategy compile meanwhile; more
    processes would only share the same cores). When the event ``stop`` is set (the command was
    interrupted or failed) its processes are ended and no further stage starts."""
    import os

    from uvms.control.kernels import WARM_ORDER_FEW_CORES, WARM_STAGES

    stages: tuple[tuple[tuple[str, ...], ...], ...] = WARM_STAGES[strategy]  # stages of groups of kernels
    if (os.cpu_count() or 1) < 4:
        stages = ((WARM_ORDER_FEW_CORES[strategy],),)
    return _warm_thread(
        tuple(tuple(_control_code(strategy, group) for group in stage) for stage in stages),
        stop,
        f"uvms-warm-{strategy}",
    )


def _warm_thread(stages, stop, name: str):
    """A thread that runs ``stages`` (each a tuple of Python sources): each stage's sources in
    processes of their own at once (:func:`_start_warm`), then the next stage; ``stop`` as in
    :func:`_warm_stages`."""

    def run():
        for stage in stages:
            if stop.is_set():
                return
            procs = [p for p in (_start_warm(code) for code in stage) if p is not None]
            while any(p.poll() is None for p in procs):
                if stop.wait(0.05):
                    for p in procs:
                        if p.poll() is None:
                            p.kill()  # numba writes each cache file whole (through a rename): none is left half written
                    for p in procs:
                        p.wait()
                    return

    t = threading.Thread(target=run, name=name, daemon=True)
    t.start()
    return t


def _control_code(strategy: str, names) -> str:
    """The source a warm-up process runs to compile ``strategy``'s control kernels ``names``."""
    return f"from uvms.control.kernels import warm; warm({strategy!r}, {list(names)!r})"


# the source of the warm-up process that compiles the dynamics kernels besides the plant's step
_DYNAMICS_API = "from uvms.cli.common import warm_dynamics; warm_dynamics('api')"

WARM_NICENESS = 0  # how much lower the warm-up processes run than the command (_start_warm)


def _start_warm(code: str):
    """A process running ``code`` (compiling kernels into numba's cache; None if it cannot start:
    the kernels then compile where they are first called, as without it).

    It runs at the command's priority (``nice`` + WARM_NICENESS, 0): the pieces are the plant's
    step in the command's process, the dynamics the estimates and the public functions call in a
    process, and each strategy's control kernels in another, of 15-25 s of CPU each on a 2-core
    machine; sharing the cores evenly ends them together."""
    import subprocess

    code = f"import os\ntry:\n    os.nice({WARM_NICENESS})\nexcept (AttributeError, OSError):\n    pass\n{code}"
    try:
        return subprocess.Popen(
            [sys.executable, "-c", code], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
    except OSError:
        return None


def warm_dynamics(part: str = "all") -> None:
    """Compile (or load) the dynamics kernels every command calls. Their types are the same for
    every model without mimic joints (uvms.dynamics.params), so one built-in model compiles them
    all; the first model with mimic joints compiles its own (``kernels.has_mimic``). ``part``:

    - ``"step"``: the plant's step (``rk4_steps``, the largest kernel, first), then a 0.2 s
      simulation with a contact plane (the loop of ``uvms run``);
    - ``"api"``: what the loop calls besides the step (the end-effector's state and the contact
      force at the start of an episode), the estimate's task state and the public dynamics
      functions, on a kernel model whose governor gain is not computed (its values do not matter
      to the compilation, its types do), so that a process compiling this part does not compile
      the step's kernels too;
    - ``"all"``: both.

    The public forward dynamics is left to its first call: no command calls it."""
    import numpy as np

    import uvms
    from uvms.control.estimate import ModelView

    if part not in ("all", "step", "api"):
        raise ValueError(f"part: expected 'all', 'step' or 'api', got {part!r}")
    model = _load_default_model()
    q = model.neutral()
    v = np.zeros(model.nv)
    plane = uvms.PlaneContact((2.0, 0.0, -2.0))
    if part in ("all", "step"):
        uvms.Simulator(model, contact=plane).step(q.copy(), v.copy(), v)  # while "api" compiles the rest of the loop
        sim = uvms.Simulator(model, contact=plane)
        uvms.Episode(sim, uvms.StartAt(q), uvms.ZeroController(model.nv)).run(0.2)  # the loop of uvms run
    if part == "step":
        return
    if part == "api":
        model.use_governor_gain(np.zeros(model.nj))  # (unless model.kernel is built already)
    uvms.Simulator(model, contact=plane).initial_contact(q, v)
    ModelView(model).task_state(q, v)
    data = model.create_data()
    uvms.mass_matrix(model, data, q)  # each public function has its own compiled entry (kernels.api_*)
    uvms.inverse_dynamics(model, data, q, v, v)  # these three: the postures a first run computes and caches
    uvms.end_effector_jacobian(model, data, q)
    uvms.end_effector_pose(model, data, q)


def _load_default_model():
    import uvms

    return uvms.load_model(DEFAULT_MODEL)


_ANNOUNCER: list[Any] = []  # the one numba event listener (its class is defined with numba's import)


def _announce_compilation() -> None:
    """Register (once per process) the numba event listener that prints :data:`NOTICE` when the
    first kernel of a ``uvms`` module starts compiling."""
    if _ANNOUNCER:
        return
    from numba.core import event

    from uvms.compilation import is_uvms_kernel

    class Announcer(event.Listener):
        said = False

        def say(self):
            if not self.said:
                self.said = True
                print(NOTICE, file=sys.stderr, flush=True)

        def on_start(self, ev):
            if is_uvms_kernel(ev):
                self.say()

        def on_end(self, ev):
            pass

    _ANNOUNCER.append(Announcer())
    event.register("numba:compile", _ANNOUNCER[0])


def cold_kernels() -> list[str]:
    """Names of the cached numba functions of loaded ``uvms`` modules that the next call compiles:
    those whose cache index exists but is stale (the source changed), and every function of a
    module none of whose functions has a valid cache (a fresh install). Helpers that are only
    ever inlined into other kernels have no cache of their own and are not counted alone."""
    import os

    cold = []
    for modname, mod in list(sys.modules.items()):
        if not modname.startswith("uvms.") or mod is None:
            continue
        names, valid, stale = [], 0, []
        for attr, obj in list(vars(mod).items()):
            cache = getattr(obj, "_cache", None)
            if getattr(obj, "__module__", None) != modname or cache is None or not hasattr(cache, "_cache_file"):
                continue
            try:
                if obj.signatures:  # compiled in this process already
                    valid += 1
                    continue
                names.append(f"{modname}.{attr}")
                if cache._cache_file._load_index():  # empty when missing or stale (source changed)
                    valid += 1
                elif os.path.exists(cache._cache_file._index_path):
                    stale.append(names[-1])
            except Exception:  # noqa: BLE001 -- numba internals: a notice is not worth a failure
                continue
        cold += stale if valid else names
    return cold


def _collect_and_freeze() -> None:
    import gc

    # the young garbage (the command's last objects): its finalizers run, as at any exit; a full
    # collection would walk the ~10^5 long-lived objects too (~50 ms). uvms closes its files
    # itself, and light_exit is only used where no user code runs.
    gc.collect(1)
    gc.freeze()  # the survivors: the interpreter's last collections pass over them


_LIGHT_EXIT: list[bool] = []


def light_exit() -> None:
    """Make this process's exit ~0.2 s quicker (the target: a whole ``uvms run`` within 2 s): at exit
    (``atexit``, once per process), collect the young garbage, then :func:`gc.freeze` what
    survives, so that the interpreter's final garbage collections do not walk the ~10^5 objects
    NumPy, numba and pydantic hold; and when the command leaves through :func:`uvms.cli.entry`
    (the ``uvms`` program), end the process with ``os._exit`` once every atexit handler has run
    and stdout and stderr are flushed, instead of the interpreter's teardown (~40 ms: freeing,
    object by object, memory of NumPy, numba and LLVM that the operating system takes back
    anyway). Nothing that writes is skipped: the young garbage's finalizers run in the collect,
    every atexit handler runs, no thread but daemon ones may still run (else the exit is the
    usual one), and a command's files are closed before it returns. What is skipped is only the
    finalizers of objects still alive at the exit or that become garbage only during the
    teardown: uvms closes its files before that, but a user's code might not (an open file in a
    reference cycle is flushed by the final collection), so commands call this only when no
    user code is loaded (``uvms run`` without ``--controller`` or ``--task``)."""
    if not _LIGHT_EXIT:
        import atexit

        atexit.register(_collect_and_freeze)
        _LIGHT_EXIT.append(True)


class Prefetch:
    """``with Prefetch(modules):`` imports ``modules`` in a thread of their own while the block
    runs, for a command that needs them only after it (``uvms run``: the simulation, then the
    CSV, the rotations of its columns and the animation). The simulation spends most of its time
    in compiled physics that releases the interpreter lock, so on a free second core the imports
    cost the command no wall time; on a machine with no free core they take that time from the
    simulation instead. Leaving the block waits for the imports to finish; a module that does
    not import is left to the command's own import, which then says why. An item that is not a
    module name is a function, called in turn (a result the command reads later from a cache of
    its own, such as the animation's drawing); its errors too are left to the command.

    With ``deferred``, entering the block starts nothing: :meth:`start` does (``uvms run`` calls
    it after the first control period, once numba has loaded the run's kernels: that loading
    holds the interpreter lock most of the time, and beside the imports it took ~2.5x as long,
    while the periods after it leave the lock free for about two thirds of the time). A block
    left before :meth:`start` imports nothing.

    While the thread runs, the interpreter's switch interval is 0.5 ms (default 5 ms): when the
    simulation comes back from its compiled physics it waits at most that long for the lock."""

    SWITCH_INTERVAL_S = 5e-4

    def __init__(self, modules, deferred: bool = False):
        self.modules = tuple(modules)
        self.deferred = deferred
        self._thread: threading.Thread | None = None

    def _work(self) -> None:
        for item in self.modules:
            try:
                item() if callable(item) else importlib.import_module(item)
            except Exception:  # noqa: BLE001 -- the command does it again and reports
                pass

    def start(self) -> None:
        """Start the imports (once; later calls do nothing)."""
        if self._thread is not None:
            return
        self._interval = sys.getswitchinterval()
        sys.setswitchinterval(min(self._interval, self.SWITCH_INTERVAL_S))
        self._thread = threading.Thread(target=self._work, name="uvms-prefetch", daemon=True)
        self._thread.start()

    def __enter__(self):
        if not self.deferred:
            self.start()
        return self

    def __exit__(self, *exc) -> None:
        if self._thread is None:
            return
        self._thread.join()
        sys.setswitchinterval(self._interval)
