"""``uvms demo``: the UVMS settling in still water with no control (uvms.demo.settle)."""
from __future__ import annotations

from uvms.cli import types as T


def add_parser(sub) -> None:
    d = sub.add_parser(
        "demo",
        help="a short simulation of the UVMS settling in water, with no control (CSV and plot)",
        description="Let the nessie-hdt UVMS settle in still water with no control (arm at "
        "q = [0, -0.4, 1.2, 0, -0.8, 0] rad); write the time series (CSV) and a plot (PNG).",
    )
    d.add_argument("--out", default="out/settle", metavar="DIR", help="output directory (default: out/settle)")
    d.add_argument("--duration", type=T.positive_float, default=30.0, metavar="S",
                   help="simulated time in s (default: 30)")
    d.set_defaults(func=cmd_demo)


def cmd_demo(args) -> int:
    from uvms.demo import settle
    from uvms.files import check_output_dir

    from uvms.cli.common import compile_notice

    check_output_dir(args.out, "--out")
    compile_notice(warm=True)  # every kernel once, as every first command does
    settle(args.out, args.duration)
    return 0
