"""Command-line subcommands ``run``, ``reproduce`` and ``sweep`` (presentation layer)."""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from uvms.errors import ConfigError


def _finite_float(name):
    def conv(s):
        try:
            x = float(s)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name}: expected a number, got {s!r}") from None
        if not math.isfinite(x):
            raise argparse.ArgumentTypeError(f"{name}: expected a finite number, got {s!r}")
        return x
    return conv


def _positive(name):
    conv = _finite_float(name)

    def pos(s):
        x = conv(s)
        if x <= 0:
            raise argparse.ArgumentTypeError(f"{name}: expected a positive number, got {s!r}")
        return x
    return pos


def add_parser(sub) -> None:
    r = sub.add_parser("run", help="run one reach-and-push scenario and plot it")
    r.add_argument("--strategy", required=True, choices=["coupled", "decoupled"])
    r.add_argument("--goal", nargs=3, required=True, type=_finite_float("--goal"), metavar=("X", "Y", "Z"),
                   help="object centre in the NED world frame, m")
    r.add_argument("--stiffness", required=True, type=_positive("--stiffness"), help="Ke, N/m")
    r.add_argument("--force", required=True, type=_positive("--force"), help="desired force F_des, N")
    r.add_argument("--threshold", type=_positive("--threshold"), default=None, help="decoupled threshold L, m")
    r.add_argument("--duration", type=_positive("--duration"), default=150.0, help="s (default 150)")
    r.add_argument("--model", default="nessie-hdt")
    r.add_argument("--out", default=None, help="output folder (default out/run-<strategy>)")
    r.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    r.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    r.set_defaults(func=cmd_run)


def cmd_run(args) -> int:
    from tqdm import tqdm

    from uvms.experiments.scenario import build, parse_config, run_scenario
    from uvms.viz.outputs import write_run

    cfg = parse_config(dict(strategy=args.strategy, goal=tuple(args.goal), stiffness=args.stiffness,
                            force_des=args.force, threshold=args.threshold, duration=args.duration,
                            model=args.model))
    build(cfg)  # configuration errors (a goal inside the vehicle...) before any output
    out = Path(args.out or f"out/run-{args.strategy}")
    bar = tqdm(total=round(cfg.duration, 1), unit="s sim", desc=f"{cfg.strategy}", file=sys.stderr,
               disable=args.json and not sys.stderr.isatty(), bar_format="{l_bar}{bar}| {n:.1f}/{total:.0f} s [{elapsed}]")

    def progress(t, total):
        bar.n = round(t, 1)
        bar.refresh() if int(t * 10) % 50 == 0 else None

    res = run_scenario(cfg, progress=progress)
    bar.n = bar.total
    bar.close()
    files = write_run(res, out, plots=not args.no_plots)
    if args.json:
        print(json.dumps(res.summary, indent=2, default=_json_default))
    else:
        s = res.summary
        print(f"{s['strategy']}: contact {s['contact']} at {s['contact_time_s']} s, steady force "
              f"{s['steady_force_n']:.1f} N (F_des {s['force_des']} N), position GRMS {s['position_grms_m']:.3f} m, "
              f"force GRMS {s['force_grms_n']:.2f} N, joint limits hit: {s['joint_limit_hits'] or 'none'}, "
              f"wall {s['wall_time_s']:.2f} s; " + ("success" if s.get("success") else f"FAILED: {s.get('reason')}"))
        print(f"wrote {len(files)} files to {out}")
    return 1 if res.summary.get("diverged") else 0


def _json_default(o):
    import numpy as np

    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")
