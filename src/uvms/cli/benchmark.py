"""``uvms benchmark``: the benchmark's protocol on the baselines and your entries
(uvms.benchmark; docs/benchmark.md). Writes ``results.csv`` and ``results.md`` (one
row per entry, task and track, reproducible bit for bit), ``timing.csv`` (wall times against
each task's budget) and ``protocol.json``; the runs are kept in OUT/store (a rerun reuses them).

Exit status: 0 the table is written (whatever each entry's verdict), 1 some run could not be
completed (recorded as an error in its row), 2 a bad argument, 130 interrupted.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from uvms.cli import types as T

OUTPUTS = ("results.csv", "results.md", "timing.csv", "protocol.json")
STORE = "store"


def add_parser(sub):
    p = sub.add_parser(
        "benchmark",
        help="run the benchmark's tasks on the baselines and your entries",
        description="Run the benchmark's protocol (held-out goals, sensor seeds and recordings; nominal "
        "sensing, friction 0.5; a sea-state track with waves) on the paper's strategies, their planned, "
        "tuned and contact-aided variants, the learned baselines and every --entry, through the sweep "
        "engine; then write results.csv and results.md (docs/benchmark.md).",
    )
    p.add_argument("--quick", action="store_true", help="one case per task, the nominal track only (minutes)")
    p.add_argument(
        "--out", metavar="DIR", default=None, help="output folder (default: benchmarks/quick or benchmarks/full)"
    )
    p.add_argument(
        "--entry",
        metavar="REF",
        action="append",
        default=[],
        help="an entry: MODULE:NAME or path/file.py:NAME (a controller NAME(model, task), a function "
        "f(meas) -> tau, or a policy NAME(env)), or a model file (.yaml; the replay task); repeatable",
    )
    p.add_argument("--no-baselines", action="store_true", help="only the --entry rows")
    p.add_argument(
        "--data",
        metavar="DIR",
        default=None,
        help="the Hinsdale pool recordings' folder (docs/sources.md): the station-keep and replay tasks",
    )
    p.add_argument(
        "--tuned",
        metavar="FILE",
        action="append",
        default=[],
        help="a uvms tune best.yaml: the tuned rows of its strategy",
    )
    p.add_argument("--workers", metavar="N", type=T.workers, default=None, help="local worker processes (default 1)")
    p.add_argument(
        "--scheduler", metavar="ADDRESS", default=None, help="run on a Dask distributed scheduler, e.g. tcp://host:8786"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--overwrite", action="store_true", help="replace a benchmark of another protocol or entries in --out"
    )
    p.set_defaults(func=cmd_benchmark)
    return p


def _inputs(args) -> list[tuple[str, str]]:
    out = [("--tuned", f) for f in args.tuned]
    for ref in args.entry:
        mod = ref.rpartition(":")[0] if ":" in ref else ref
        if mod.endswith((".py", ".yaml", ".yml")) or "/" in mod:
            out.append(("--entry", mod))
    if args.data is not None:
        out.append(("--data", args.data))
    return out


def cmd_benchmark(args) -> int:
    from uvms.cli.common import local_workers
    from uvms.errors import ConfigError
    from uvms.extras import check

    check("studies", "uvms benchmark")
    if args.scheduler is not None:
        check("dask", "uvms benchmark --scheduler")
    args.workers = local_workers(args, 1)
    if args.data is not None and not Path(args.data).is_dir():
        raise ConfigError(f"--data {args.data}: not a folder (the pool recordings' folder)")
    from uvms import benchmark as B
    from uvms.files import RunFolder, check_output_dir

    protocol = B.QUICK if args.quick else B.FULL
    entries = [] if args.no_baselines else B.baseline_entries(tuple(args.tuned))
    names = {e.name for e in entries}
    for ref in args.entry:
        e = B.user_entry(ref)
        if e.name in names:
            raise ConfigError(f"--entry {ref}: the name {e.name!r} is already an entry's; rename it")
        names.add(e.name)
        entries.append(e)
    if not entries:
        raise ConfigError("--no-baselines: give at least one --entry")
    data = str(Path(args.data).resolve()) if args.data is not None else None
    configs = B.case_configs(protocol, entries, data)
    out = Path(args.out) if args.out is not None else Path("benchmarks") / protocol.name
    check_output_dir(args.out if args.out is not None else out, "--out")
    import dataclasses

    entries_id = [dataclasses.asdict(e) for e in entries]
    identity = {"command": "benchmark", "protocol": protocol.as_dict(), "entries": entries_id, "configs": configs}
    folder = RunFolder(
        out, identity, "--out", args.overwrite, in_place=True, outputs=OUTPUTS, keep=STORE, inputs=_inputs(args)
    )
    try:
        from uvms.experiments.sweep import run_key, run_sweep

        try:
            if configs:
                run_sweep(
                    configs,
                    folder.out / STORE,
                    runner=B.run_case,
                    workers=args.workers,
                    scheduler=args.scheduler,
                    progress=not args.no_progress,
                    name="benchmark",
                    force=True,
                )
        except KeyboardInterrupt:
            print(f"uvms benchmark: interrupted; finished runs are kept in {folder.out / STORE}", file=sys.stderr)
            folder.discard()
            return 130
        records = []
        for c in configs:
            try:
                records.append(json.loads((folder.out / STORE / "runs" / run_key(c) / "summary.json").read_text()))
            except (OSError, ValueError):
                records.append(None)
        rows, timing = B.results_table(protocol, entries, configs, records, data)
        B.write_csv(folder.out / "results.csv", protocol, rows)
        (folder.out / "results.md").write_text(B.markdown(protocol, rows, data is not None), encoding="utf-8")
        _write_timing(folder.out / "timing.csv", timing)
        (folder.out / "protocol.json").write_text(
            json.dumps({"protocol": B.PROTOCOL, **protocol.as_dict(), "entries": [e.name for e in entries]}, indent=1)
            + "\n"
        )
        files = folder.commit()
    except BaseException:
        folder.discard()
        raise
    over = [t for t in timing if t["over_budget"]]
    for t in over:
        print(
            f"over budget: {t['entry']} on {t['task']} ({t['track']}): a run took {t['max_run_wall_s']:g} s "
            f"> {t['budget_s']:g} s"
        )
    failed = [r for r in rows if str(r.get("status", "")).startswith("error")]
    runs = f"{len(configs)} run{'s' if len(configs) != 1 else ''}"
    print(f"benchmark {protocol.name}: {runs}, {len(rows)} rows; wrote {len(files)} files to {folder.out}")
    return 1 if failed else 0


def _write_timing(path: Path, timing: list[dict]) -> None:
    import csv

    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(
            f, ["task", "track", "entry", "wall_s", "max_run_wall_s", "budget_s", "over_budget"], lineterminator="\n"
        )
        w.writeheader()
        w.writerows(timing)
