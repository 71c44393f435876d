"""``uvms reproduce``: the paper's Table 1 and Figures 5-14 with a report: the experiments
(uvms.experiments.reproduce.run_experiments), then their report (uvms.experiments.report.write_report)."""

from __future__ import annotations

from pathlib import Path

from uvms.cli import types as T


def add_parser(sub) -> None:
    p = sub.add_parser("reproduce", help="reproduce the paper's Table 1 and Figures 5-14")
    p.add_argument("--out", default="out/reproduce", help="output folder (default out/reproduce)")
    p.add_argument("--workers", type=T.workers, default=None, help="local worker processes (default: CPU count)")
    p.add_argument(
        "--scheduler", default=None, help="Dask scheduler address tcp://host:port (pip install 'uvms[dask]')"
    )
    p.add_argument("--quick", action="store_true", help="only the paper's two cases, both strategies")
    p.add_argument(
        "--force",
        "--overwrite",
        dest="force",
        action="store_true",
        help="replace the runs of another reproduction (quick or full) in --out; shared runs are kept",
    )
    p.add_argument(
        "--sensing",
        action="store_true",
        help="instead: the strategies under real sensing (noise x0-x5, latency 0-200 ms, both models; "
        "docs/sensing.md) into OUT/sensing; with --quick the stiff case of the default model only",
    )
    p.add_argument(
        "--sea",
        action="store_true",
        help="with --sensing: instead, friction 0/0.5 and waves off/on (JONSWAP Hs 0.5 m, Tp 6 s) at noise x1 "
        "(x0 too on the default model) into OUT/sensing/sea",
    )
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=cmd_reproduce)


#: what ``uvms reproduce`` writes beside its sweep store (uvms.experiments.reproduce, uvms.experiments.report)
OUTPUTS = ("runs.csv", "table1.csv", "table1.md", "findings.json", "report.md", "report.html", "figures", "sensing")


def cmd_reproduce(args) -> int:
    from uvms.cli.common import local_workers
    from uvms.errors import ConfigError
    from uvms.extras import check
    from uvms.files import RunFolder

    if args.sea and not args.sensing:
        raise ConfigError("--sea: the sensing study's sea variant: give it with --sensing")
    check("viz", "uvms reproduce")
    if args.scheduler is not None:
        check("dask", "uvms reproduce --scheduler")
    local_workers(args)  # not beside --scheduler

    # the output folder follows `uvms run`'s rules (uvms.files.RunFolder); its sweep store keeps its
    # own run.json per run and is left to the sweep (cached runs are reused)
    folder = RunFolder(
        args.out,
        {"command": "reproduce"},
        "--out",
        args.force,
        in_place=True,
        outputs=OUTPUTS,
        keep="sweep",
        legacy="sweep/sweep.json",
    )
    try:
        from uvms.cli.common import compile_notice

        compile_notice(warm=args.scheduler is None)  # once here, not once per worker
        if args.sensing:
            from uvms.experiments.reproduce import run_sensing_study

            md = run_sensing_study(
                folder.out / "sensing",
                workers=args.workers,
                quick=args.quick,
                progress=not args.no_progress,
                scheduler=args.scheduler,
                force=args.force,
                sea=args.sea,
            )
            folder.commit()
            print(f"report: {md}")
            return 0
        paths = reproduce(
            folder.out,
            workers=args.workers,
            scheduler=args.scheduler,
            quick=args.quick,
            progress=not args.no_progress,
            force=args.force,
        )
        folder.commit()
    except BaseException:
        folder.discard()
        raise
    print(f"report: {paths['report_md']}")
    print(f"        {paths['report_html']}")
    return 0


def reproduce(
    out: Path, workers=None, scheduler=None, quick: bool = False, progress: bool = True, force: bool = False
) -> dict:
    """Run the paper's experiments into ``out`` and write their report. Returns the paths of
    ``report.md`` and ``report.html``, the runs, Table 1, the findings and the wall time."""
    import time

    from uvms.experiments.report import write_report
    from uvms.experiments.reproduce import run_experiments

    t0 = time.perf_counter()
    res = run_experiments(out, workers=workers, scheduler=scheduler, quick=quick, progress=progress, force=force)
    wall = time.perf_counter() - t0
    paths = write_report(Path(out), res["runs"], res["table1"], res["table1_md"], res["findings"], quick, wall)
    return {**paths, "runs": res["runs"], "table1": res["table1"], "findings": res["findings"], "wall_time_s": wall}
