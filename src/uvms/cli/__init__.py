"""The ``uvms`` command line.

Each subcommand lives in its own module, listed in :data:`COMMANDS`; a module provides
``add_parser(subparsers)``, which registers the subcommand and sets ``func`` to its handler.
A bad argument exits with status 2 and one clear message on stderr. Only argparse and the
modules of :data:`COMMANDS` are imported to build the parser: NumPy, pandas, matplotlib,
SciPy and Dask are imported by the handlers that need them, so ``uvms --help`` is quick.
"""

from __future__ import annotations

import importlib
import sys

import uvms
from uvms.cli.types import Parser
from uvms.compilation import use_program_opt_level
from uvms.errors import run_handler

# each subcommand and the module that registers it, in the order of ``uvms --help``
COMMANDS = {
    "run": "uvms.cli.run",
    "feasible": "uvms.cli.feasible",
    "reproduce": "uvms.cli.reproduce",
    "sweep": "uvms.cli.sweep",
    "tune": "uvms.cli.tune",
    "animate": "uvms.cli.animate",
    "export-urdf": "uvms.cli.export_urdf",
    "demo": "uvms.cli.demo",
    "bench": "uvms.cli.bench",
    "benchmark": "uvms.cli.benchmark",
    "replay": "uvms.cli.replay",
    "identify": "uvms.cli.identify",
    "model-init": "uvms.cli.model_init",
}


def build_parser(command: str | None = None) -> Parser:
    """The ``uvms`` parser; with ``command`` (a name of :data:`COMMANDS`), that subcommand's
    alone (only its module imported): what it parses and prints is the same as the whole
    parser's for a command line that starts with ``command``."""
    p = Parser(prog="uvms", description="Underwater vehicle-manipulator simulation and control")
    p.add_argument("--version", action="version", version=f"uvms {uvms.__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=Parser)
    for mod in dict.fromkeys(COMMANDS.values()) if command is None else (COMMANDS[command],):
        importlib.import_module(mod).add_parser(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    # a command line naming its subcommand first builds that subcommand's parser alone (~10 ms
    # of imports less); any other (--help, --version, a misspelt command) the whole parser
    parser = build_parser(argv[0] if argv and argv[0] in COMMANDS else None)
    if argv and argv[0].startswith("-") and argv[0] not in ("-h", "--help", "--version"):
        # an option before any command (``uvms --bogus``): argparse would only say a command is required
        parser.error(
            f"unknown option {argv[0]!r}: the command comes first (uvms COMMAND [options]); "
            f"commands: {', '.join(COMMANDS)}"
        )
    args = parser.parse_args(argv)
    return run_handler(args.func, args)


def entry() -> None:
    """The ``uvms`` program (console script and ``python -m uvms``): :func:`main`, then exit with its
    status. An interrupted command (130) leaves at once with status 130, its output folder already
    restored and its std streams flushed: the interpreter's own exit would instead end the process
    by SIGINT (status -2 to a parent that is not a shell) whenever the Ctrl-C had landed while a C
    extension was running Python code of its own (CPython keeps that KeyboardInterrupt's mark even
    though uvms caught it), so the status a script sees would depend on where the Ctrl-C fell."""
    program = _is_program(sys._getframe(1))
    use_program_opt_level()  # before anything compiled is imported (uvms.compilation)
    rc = main()
    if rc == 130:
        _flush_and_exit(130)
    if program:
        _light_exit(rc)
    sys.exit(rc)


def _is_program(caller) -> bool:
    """Whether :func:`entry` runs as the program itself: called by module-level code (the console
    script, ``python -m uvms``) with nothing but runpy above it, and no profiler or tracer set.
    Under a tool that runs the program and then acts (``python -m cProfile -m uvms``, coverage, a
    debugger, a function calling ``entry``) the exit is the interpreter's own."""
    if sys.gettrace() is not None or sys.getprofile() is not None:
        return False
    f = caller
    while f is not None:
        code = f.f_code
        if (
            code.co_name != "<module>"
            and code.co_filename != "<frozen runpy>"
            and not code.co_filename.endswith(("/runpy.py", "\\runpy.py"))
        ):
            return False
        f = f.f_back
    return True


def _light_exit(rc) -> None:
    """End the process now, without the interpreter's teardown, when the command asked for a light
    exit (:func:`uvms.cli.common.light_exit`), its status is a number and no thread but daemon
    ones runs: every atexit handler first (in the interpreter's order, whoever registered it),
    then the flushed std streams. Otherwise return (the interpreter ends as usual)."""
    import atexit
    import threading

    common = sys.modules.get("uvms.cli.common")
    run_exitfuncs = getattr(atexit, "_run_exitfuncs", None)
    if (
        common is None
        or not common._LIGHT_EXIT
        or run_exitfuncs is None
        or not isinstance(rc, int)
        or isinstance(rc, bool)
    ):
        return
    if any(t.is_alive() and not t.daemon for t in threading.enumerate() if t is not threading.main_thread()):
        return  # the interpreter waits for them before its atexit handlers: so does the usual exit
    run_exitfuncs()
    _flush_and_exit(rc)


def _flush_and_exit(rc: int) -> None:
    import os

    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError, AttributeError):
            pass
    os._exit(rc)


if __name__ == "__main__":
    entry()
