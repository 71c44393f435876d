"""``uvms tune SPEC``: tune a strategy's gains with Optuna (uvms.experiments.tune), then write
``trials.csv``, ``best.yaml`` and ``report.md`` with its figures (uvms.experiments.tune_report).

Exit status: 0 the study ran and its outputs are written, 2 a bad argument or specification,
130 interrupted (the study and every finished run are kept in OUT/study; the same command
resumes where it stopped).
"""

from __future__ import annotations

import sys
from pathlib import Path

from uvms.cli import types as T

#: what ``uvms tune`` writes beside its study folder (``study/``: the journal and the runs)
OUTPUTS = ("trials.csv", "best.yaml", "report.md", "spec.yaml", "figures")


def add_parser(sub):
    p = sub.add_parser(
        "tune",
        help="tune a strategy's gains with Optuna over a set of scenarios",
        description="Tune the gains a specification names with Optuna (TPE by default, or CMA-ES) over its "
        "training scenarios, each run through the sweep engine and cached; then score the paper's and "
        "the best gains on the training and held-out sets. The study is kept in OUT/study: an "
        "interrupted run resumes, a rerun with more --trials continues (pip install 'uvms[tune]').",
    )
    p.add_argument("spec", metavar="SPEC", help="tuning specification (YAML; docs/tuning.md)")
    p.add_argument("--out", metavar="DIR", default=None, help="output folder (default: tunes/<name>)")
    p.add_argument(
        "--trials",
        metavar="N",
        type=T.positive_int,
        default=None,
        help="finished trials (complete or pruned) the study should hold (default: the specification's "
        "trials); more than it holds continues the study",
    )
    p.add_argument(
        "--sampler",
        choices=("tpe", "cmaes"),
        default=None,
        help="Optuna's sampler (default: the specification's sampler, else tpe)",
    )
    p.add_argument(
        "--workers",
        metavar="N",
        type=T.workers,
        default=None,
        help="local worker processes for a trial's scenarios (default 1: in this process; not with --scheduler)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="run the scenarios on a Dask distributed scheduler, e.g. tcp://host:8786 (pip install 'uvms[dask]')",
    )
    p.add_argument("--no-progress", action="store_true", help="no line per trial")
    p.add_argument(
        "--overwrite",
        "--force",
        dest="overwrite",
        action="store_true",
        help="replace the study of another specification or sampler in --out (cached runs are kept)",
    )
    p.set_defaults(func=cmd_tune)
    return p


def cmd_tune(args) -> int:
    import time

    from uvms.cli.common import local_workers
    from uvms.experiments.tune import JOURNAL, STUDY_DIR, load_tune_spec, require_optuna, study_identity
    from uvms.files import RunFolder, check_output_dir

    args.workers = local_workers(args, 1)  # the one rule of every command's --workers
    require_optuna()
    spec = load_tune_spec(args.spec)
    sampler = args.sampler or spec.sampler
    if sampler == "cmaes":
        from uvms.experiments.tune import trial_sampler

        trial_sampler(spec, "cmaes", 0)  # the cmaes package: checked before any work
    out = Path(args.out) if args.out is not None else Path("tunes") / spec.name
    check_output_dir(args.out if args.out is not None else out, "--out")
    identity = {"command": "tune", **study_identity(spec, sampler)}
    folder = RunFolder(
        out,
        identity,
        "--out",
        args.overwrite,
        in_place=True,
        outputs=OUTPUTS,
        keep=STUDY_DIR,
        legacy=f"{STUDY_DIR}/{JOURNAL}",
    )
    try:
        if folder.replaced:
            print(
                f"uvms tune: --overwrite: replacing the study of another specification in {folder.out}", file=sys.stderr
            )
        if args.scheduler is None and args.workers != 1:
            from uvms.cli.common import compile_notice

            compile_notice(warm=True)
        t0 = time.perf_counter()
        try:
            res = _tune(args, spec, folder.out, sampler, identity)
        except KeyboardInterrupt:
            print(
                f"uvms tune: interrupted; the study and its finished runs are kept in {folder.out / STUDY_DIR}, "
                f"rerun the same command to resume",
                file=sys.stderr,
            )
            folder.discard()
            return 130
        wall = time.perf_counter() - t0
        _write_outputs(folder.out, args.spec, spec, res, wall)
        files = folder.commit()
    except BaseException:
        folder.discard()
        raise
    best = res["best"]
    finished = int(res["trials"]["state"].isin(["COMPLETE", "PRUNED"]).sum())
    print(
        f"{spec.name}: {finished} finished trials ({res['ran']} run now); "
        + (f"best trial {best.number}, objective {best.value:.4g}" if best is not None else "no trial completed")
        + f"; wrote {len(files)} files to {folder.out}"
    )
    print(f"report: {folder.out / 'report.md'}")
    return 0


def _tune(args, spec, out, sampler, identity):
    from uvms.experiments.tune import run_tune

    return run_tune(
        spec,
        out,
        n_trials=args.trials,
        sampler=sampler,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=not args.no_progress,
        overwrite=args.overwrite,
        identity=identity,
    )


def _write_outputs(out: Path, spec_path, spec, res, wall) -> None:
    import yaml

    from uvms.experiments.tune import best_config
    from uvms.experiments.tune_report import write_tune_report
    from uvms.files import atomic_write, atomic_write_text

    atomic_write_text(out / "spec.yaml", Path(spec_path).read_text())
    atomic_write(out / "trials.csv", lambda p: res["trials"].to_csv(p, index=False))
    best = res["best"]
    if best is not None:
        cfg = best_config(spec, {p: best.params[p] for p in spec.gains})
        head = (
            f"# uvms tune {spec.name}: trial {best.number}, objective {best.value:.6g} (mean over the training "
            f"set)\n# uvms run --config best.yaml  (flags override its keys: --goal, --stiffness, ...)\n"
        )
        atomic_write_text(out / "best.yaml", head + yaml.safe_dump(cfg, sort_keys=False, default_flow_style=None))
    else:
        (out / "best.yaml").unlink(missing_ok=True)
    write_tune_report(out, spec, res, wall)
