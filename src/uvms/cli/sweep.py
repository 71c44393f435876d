"""``uvms sweep SPEC``: run a parameter sweep from a YAML specification (uvms.experiments.sweep).

Exit status: 0 every run ok, 1 some runs failed, 2 a bad argument or specification, 130
interrupted (finished runs are kept; the same command resumes).
"""

from __future__ import annotations

import sys
from pathlib import Path

from uvms.cli import types as T


def add_parser(sub):
    p = sub.add_parser(
        "sweep",
        help="run a parameter sweep from a YAML specification",
        description="Expand a sweep specification into runs and execute them in parallel. Rerunning the "
        "same command resumes: cached runs that verify are skipped, the others run again.",
    )
    p.add_argument("spec", metavar="SPEC", help="sweep specification (YAML)")
    p.add_argument("--out", metavar="DIR", default=None, help="output directory (default: sweeps/<name>)")
    p.add_argument(
        "--workers",
        metavar="N",
        type=T.workers,
        default=None,
        help="local worker processes (default: number of CPUs; 1 runs in-process)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="run on a Dask distributed scheduler, e.g. tcp://host:8786 (pip install 'uvms[dask]')",
    )
    p.add_argument(
        "--mcap",
        action="store_true",
        help="also write each run's run.mcap and metadata.yaml (a rosbag2 bag, as uvms run --mcap; "
        "docs/sensing.md); "
        "scenario runner only",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--retry-failed", action="store_true", help="re-run runs recorded as errors")
    p.add_argument(
        "--force",
        "--overwrite",
        dest="force",
        action="store_true",
        help="replace a sweep of another specification in --out (the runs both share are kept)",
    )
    p.set_defaults(func=cmd_sweep)
    return p


#: what a sweep writes into its folder (a name ending in / : the whole subfolder)
SWEEP_WRITES = ("sweep.json", "spec.yaml", "summary.csv", "runs/")


def cmd_sweep(args) -> int:
    from uvms.extras import check

    check("studies", "uvms sweep")
    if args.scheduler is not None:
        check("dask", "uvms sweep --scheduler")
    if args.mcap:
        check("mcap", "uvms sweep --mcap")
    from uvms.cli.common import local_workers
    from uvms.experiments.sweep import check_sweep_folder, expand, load_spec, run_sweep, validate_configs
    from uvms.files import check_output_dir

    local_workers(args)  # not beside --scheduler
    spec = load_spec(args.spec)
    if args.mcap and spec.runner != "scenario":
        from uvms.errors import ConfigError

        raise ConfigError(
            f"--mcap: writes the scenario runner's runs as MCAP; the specification's runner is {spec.runner!r}"
        )
    configs = expand(spec)
    out = Path(args.out) if args.out is not None else Path("sweeps") / spec.name
    check_output_dir(args.out if args.out is not None else out, "--out")
    from uvms.files import check_inputs_outside

    check_inputs_outside(out, "--out", [("SPEC", args.spec)], SWEEP_WRITES)
    validate_configs(configs, spec.runner, source=spec.name)  # cheap checks first: before any kernel compiles
    check_sweep_folder(out, configs, spec.runner, args.force)
    from uvms.files import FolderLock

    lock = FolderLock(out, "--out")  # held from here (run_sweep takes it again)
    try:
        return _run(args, spec, configs, out, run_sweep)
    finally:
        lock.release()


def _run(args, spec, configs, out, run_sweep) -> int:
    from uvms.files import read_text

    if spec.runner == "scenario":  # F_des above the feasible force: one line each (or an error, strict_force)
        import warnings

        from uvms.scenario import parse_config
        from uvms.scenario.feasibility import FeasibilityWarning, check_sweep

        for msg in check_sweep([parse_config(c) for c in configs]):
            print(f"uvms sweep: warning: {msg}", file=sys.stderr)
        warnings.simplefilter("ignore", FeasibilityWarning)  # said once here, not once per run
    if args.scheduler is None and args.workers != 1:
        from uvms.cli.common import compile_notice

        compile_notice(warm=True)  # once here, not once per worker
    runner, extra = spec.runner, {}
    if getattr(args, "mcap", False):
        from uvms.viz.mcap import scenario_mcap_runner

        runner, extra = scenario_mcap_runner, {"require_files": ("run.mcap", "metadata.yaml")}
    try:
        table = run_sweep(
            configs,
            out,
            runner=runner,
            workers=args.workers,
            scheduler=args.scheduler,
            progress=not args.no_progress,
            retry_failed=args.retry_failed,
            name=spec.name,
            force=args.force,
            spec_text=read_text(args.spec, "SPEC"),
            **extra,
        )
    except KeyboardInterrupt:
        print(
            f"uvms sweep: interrupted; finished runs are kept in {out}, rerun the same command to resume",
            file=sys.stderr,
        )
        return 130
    n_err = int((table["status"] != "ok").sum())
    print(
        f"{spec.name}: {len(table)} runs, {len(table) - n_err} ok, {n_err} failed -> {out / 'summary.csv'}",
        file=sys.stderr,
    )
    return 1 if n_err else 0
