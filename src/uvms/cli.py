"""The ``uvms`` command line.

Subcommands: ``export-urdf``, ``demo``, ``bench``, ``run``, ``reproduce``, ``sweep``.
A bad argument exits with status 2 and one clear message on stderr.
"""
from __future__ import annotations

import argparse
import sys

from uvms.errors import run_handler


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one clear line, status 2
        self.exit(2, f"uvms: error: {message}\n")


def _export_urdf(args) -> int:
    from uvms.model import load_model

    text = load_model(args.model).to_urdf()
    if args.output in (None, "-"):
        sys.stdout.write(text)
    else:
        with open(args.output, "w") as fh:
            fh.write(text)
        print(f"wrote {args.output}", file=sys.stderr)
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="uvms", description="Underwater vehicle-manipulator simulation and control")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    e = sub.add_parser("export-urdf", help="write the rigid-body tree of a model as URDF")
    e.add_argument("model", nargs="?", default="nessie-hdt", help="built-in model name or model YAML path")
    e.add_argument("-o", "--output", default=None, help="output file (default: stdout)")
    e.set_defaults(func=_export_urdf)

    from uvms import bench, demo
    from uvms.viz import commands

    demo.add_parser(sub)
    bench.add_parser(sub)
    commands.add_parsers(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    return run_handler(args.func, args)


if __name__ == "__main__":
    sys.exit(main())
