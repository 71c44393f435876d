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
from uvms.errors import run_handler

# one module per subcommand (or group of subcommands), in the order of ``uvms --help``
COMMANDS = (
    "uvms.cli.run",
    "uvms.cli.feasible",
    "uvms.cli.reproduce",
    "uvms.cli.sweep",
    "uvms.cli.animate",
    "uvms.cli.export_urdf",
    "uvms.cli.demo",
    "uvms.cli.bench",
    "uvms.cli.replay",
    "uvms.cli.identify",
    "uvms.cli.model_init",
)


def build_parser() -> Parser:
    p = Parser(prog="uvms", description="Underwater vehicle-manipulator simulation and control")
    p.add_argument("--version", action="version", version=f"uvms {uvms.__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=Parser)
    for entry in COMMANDS:
        mod, _, fn = entry.partition(":")
        getattr(importlib.import_module(mod), fn or "add_parser")(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    return run_handler(args.func, args)


def entry() -> None:
    """The ``uvms`` program (console script and ``python -m uvms``): :func:`main`, then exit with its
    status. An interrupted command (130) leaves at once with status 130, its output folder already
    restored and its std streams flushed: the interpreter's own exit would instead end the process
    by SIGINT (status -2 to a parent that is not a shell) whenever the Ctrl-C had landed while a C
    extension was running Python code of its own (CPython keeps that KeyboardInterrupt's mark even
    though uvms caught it), so the status a script sees would depend on where the Ctrl-C fell."""
    rc = main()
    if rc == 130:
        import os

        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
        os._exit(130)
    sys.exit(rc)


if __name__ == "__main__":
    entry()
