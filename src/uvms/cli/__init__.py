"""The ``uvms`` command line.

Each subcommand lives in its own module, listed in :data:`COMMANDS`; a module provides
``add_parser(subparsers)``, which registers the subcommand and sets ``func`` to its handler.
A bad argument exits with status 2 and one clear message on stderr.
"""
from __future__ import annotations

import argparse
import importlib
import sys

from uvms.errors import run_handler

# one module per subcommand (or group of subcommands), in the order of ``uvms --help``
COMMANDS = (
    "uvms.viz.commands",  # run
    "uvms.viz.report",  # reproduce
    "uvms.experiments.sweep:add_sweep_parser",  # sweep
    "uvms.cli.animate",
    "uvms.cli.export_urdf",
    "uvms.demo",
    "uvms.bench",
)


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one clear line, status 2
        self.exit(2, f"uvms: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="uvms", description="Underwater vehicle-manipulator simulation and control")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for entry in COMMANDS:
        mod, _, fn = entry.partition(":")
        getattr(importlib.import_module(mod), fn or "add_parser")(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    return run_handler(args.func, args)


if __name__ == "__main__":
    sys.exit(main())
