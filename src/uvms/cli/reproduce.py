"""``uvms reproduce``: the paper's Table 1 and Figures 5-14 with a report (uvms.viz.report.reproduce)."""
from __future__ import annotations

from pathlib import Path

from uvms.cli import types as T


def add_parser(sub) -> None:
    p = sub.add_parser("reproduce", help="reproduce the paper's Table 1 and Figures 5-14")
    p.add_argument("--out", default="out/reproduce", help="output folder (default out/reproduce)")
    p.add_argument("--workers", type=T.positive_int, default=None, help="local worker processes (default: CPU count)")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address tcp://host:port (pip install 'uvms[dask]')")
    p.add_argument("--quick", action="store_true", help="only the paper's two cases, both strategies")
    p.add_argument("--force", "--overwrite", dest="force", action="store_true",
                   help="replace the runs of another reproduction (quick or full) in --out; shared runs are kept")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=cmd_reproduce)


def cmd_reproduce(args) -> int:
    from uvms.files import check_output_dir

    out = check_output_dir(Path(args.out), "--out")
    from uvms.cli.common import compile_notice
    from uvms.viz.report import reproduce

    compile_notice(warm=args.scheduler is None)  # once here, not once per worker

    paths = reproduce(out, workers=args.workers, scheduler=args.scheduler, quick=args.quick,
                      progress=not args.no_progress, force=args.force)
    print(f"report: {paths['report_md']}")
    print(f"        {paths['report_html']}")
    return 0
