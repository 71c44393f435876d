"""``uvms export-urdf``: write the rigid-body tree of a model as URDF."""
from __future__ import annotations

import sys


def add_parser(sub) -> None:
    e = sub.add_parser("export-urdf", help="write the rigid-body tree of a model as URDF")
    e.add_argument("model", nargs="?", default="nessie-hdt", help="built-in model name or model YAML path")
    e.add_argument("-o", "--output", default=None, help="output file (default: stdout)")
    e.set_defaults(func=run)


def run(args) -> int:
    from uvms.model import load_model

    text = load_model(args.model).to_urdf()
    if args.output in (None, "-"):
        sys.stdout.write(text)
    else:
        with open(args.output, "w") as fh:
            fh.write(text)
        print(f"wrote {args.output}", file=sys.stderr)
    return 0
