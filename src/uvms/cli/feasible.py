"""``uvms feasible``: the largest contact force a strategy can hold at a goal.

Prints the force, the posture and attitude that hold it and the limit that binds
(uvms.scenario.feasibility, docs/scenario.md "Feasible force").
"""

from __future__ import annotations

import json
import math

from uvms.errors import ConfigError
from uvms.model import DEFAULT_MODEL


def add_parser(sub) -> None:
    p = sub.add_parser("feasible", help="largest normal force a strategy can hold in steady contact at a goal")
    p.add_argument(
        "--goal", nargs=3, type=float, required=True, metavar=("X", "Y", "Z"), help="contact point, world NED, m"
    )
    p.add_argument(
        "--normal",
        nargs=3,
        type=float,
        default=(1.0, 0.0, 0.0),
        metavar=("NX", "NY", "NZ"),
        help="direction of the push, into the object, world NED (default 1 0 0)",
    )
    p.add_argument(
        "--model", default=DEFAULT_MODEL, help=f"built-in model name or model YAML (default {DEFAULT_MODEL})"
    )
    p.add_argument(
        "--strategy",
        default="coupled",
        choices=["coupled", "decoupled", "free"],
        help="what the configuration may be: coupled (posture and position free, level), decoupled "
        "(the vehicle where Algorithm 1 stops it), free (attitude free too, tilt <= 20 deg)",
    )
    p.add_argument("--threshold", type=float, default=None, help="decoupled threshold L, m (default: arm length)")
    p.add_argument(
        "--reserve", type=float, default=None, help="fraction of every actuator limit kept back (default 0.1)"
    )
    p.add_argument(
        "--thrusters",
        action="store_true",
        help="the vehicle's thrusters' polytope instead of its box of generalised force limits",
    )
    p.add_argument(
        "--failed-thrusters",
        nargs="+",
        default=(),
        metavar="NAME",
        help="with --thrusters: thrusters that give no thrust (names from the model file's actuation.thrusters)",
    )
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=cmd_feasible)


def _check(name, values, positive=False):
    for v in values:
        if not math.isfinite(v) or (positive and v <= 0):
            raise ConfigError(
                f"{name}: expected {'positive' if positive else 'finite'} numbers, got "
                f"{' '.join(f'{x:g}' for x in values)}"
            )


def cmd_feasible(args) -> int:
    from uvms.cli.common import check_model_arg
    from uvms.scenario import feasibility as F

    _check("--goal", args.goal)
    _check("--normal", args.normal)
    if not any(args.normal):
        raise ConfigError("--normal: expected a non-zero direction, got 0 0 0")
    big = max(abs(x) for x in args.normal)
    normal = [x / big for x in args.normal]  # a direction: 1e-300 0 0 is 1 0 0 (its norm would underflow)
    if args.threshold is not None:
        _check("--threshold", [args.threshold], positive=True)
    for name, why in F.decoupled_only(args.strategy, {"threshold": args.threshold}):  # uvms run's rule
        raise ConfigError(f"--{name}: {why}")
    reserve = F.DEFAULT_RESERVE if args.reserve is None else args.reserve
    if not (math.isfinite(reserve) and 0.0 <= reserve < 1.0):
        raise ConfigError(f"--reserve: expected a fraction in [0, 1), got {args.reserve:g}")
    model = check_model_arg(args.model, "--model")
    kw = dict(threshold=args.threshold, thrusters=args.thrusters, failed_thrusters=tuple(args.failed_thrusters))
    cap = F.feasible_force(model, args.goal, normal, args.strategy, reserve=reserve, **kw)
    phys = F.feasible_force(model, args.goal, normal, args.strategy, reserve=0.0, **kw) if reserve > 0 else None
    if args.json:

        def finite(x):  # strict JSON: an unbounded force (no actuator limits) is null, its reason in binding
            return x if math.isfinite(x) else None

        out = {
            "force_n": finite(cap.force_n),
            "thrust": None if cap.thrust is None else cap.thrust.tolist(),
            "physical_max_n": finite((phys or cap).force_n),
            "reserve": cap.reserve,
            "strategy": args.strategy,
            "model": model.name,
            "goal": list(args.goal),
            "normal": list(args.normal),
            "posture": dict(zip(cap.joint_names, cap.posture.tolist())),
            "q": cap.q.tolist(),
            "rpy_deg": [math.degrees(a) for a in cap.rpy],
            "tau": cap.tau.tolist(),
            "binding": list(cap.binding),
            "free": list(cap.free),
            "failed_thrusters": list(args.failed_thrusters),
        }
        print(json.dumps(out, indent=2))
    else:
        print(F.describe(cap, args.strategy, phys))
    return 0
