"""``uvms identify PREFIX... --model M --params SPEC.yaml --out DIR [--workers N] [--scheduler ADDR]``.

Fits the parameters named in SPEC (uvms.experiments.identify: model-file values, scales of
groups of values, the mocap body's pose, a clock offset) by least squares over the replays
of the given runs, cross-validates over runs, and writes::

    DIR/model.yaml          the model file with the fitted values; each carries its source
                            ("identified from runs ..., RMSE ...; 1 sigma ...; published: ...")
    DIR/<urdf>              a copy of the model's URDF (and the LICENSE files beside it)
    DIR/replay.yaml         the fitted replay parameters (uvms replay --replay-config)
    DIR/parameters.csv      published, identified and per-fold values, 1-sigma uncertainties
    DIR/summary.csv         per run: fold, RMSE with the published values, of the final fit
                            (training) and held out (the fit of the folds without its trajectory)
    DIR/figures/*.png, DIR/report.md, report.html, run.json
"""

from __future__ import annotations

import math
import shutil
import time
from pathlib import Path

from uvms.cli.replay import DEFAULT_WORKERS, add_common, expand_runs
from uvms.errors import ConfigError

METRIC_KEYS = ("rmse_roll_deg", "rmse_pitch_deg", "rmse_yaw_deg", "rmse_x_m", "rmse_y_m", "rmse_z_m")


def add_parser(sub) -> None:
    p = sub.add_parser(
        "identify",
        help="fit model and replay parameters to pool runs (least squares, cross-validated)",
        description="Identify the parameters a spec names from recorded pool runs: least squares over the "
        "replays' attitude and position errors, within bounds; cross-validation over runs.",
    )
    add_common(p, "out/identify")
    p.add_argument("--params", required=True, metavar="SPEC.yaml", help="parameters to fit, bounds, weights, folds")
    p.add_argument(
        "--replay-config",
        default=None,
        metavar="YAML",
        help="initial replay parameters (default: the rig's, uvms.experiments.replay.RIG)",
    )
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT", help="run the replays on this Dask cluster")
    p.set_defaults(func=cmd_identify)


def identify_outputs(runs, model_doc: dict) -> tuple[str, ...]:
    """The names ``uvms identify`` writes into its folder (write_outputs): checked before any fit."""
    urdf = Path(model_doc["urdf"])
    return (
        "model.yaml",
        "replay.yaml",
        "parameters.csv",
        "summary.csv",
        "report.md",
        "report.html",
        urdf.name,
        *(lic.name for lic in urdf.parent.glob("LICENSE*")),
        "figures/summary.png",
        *(f"figures/{p.name}.png" for p in runs),
    )


def model_document(model_arg: str) -> tuple[dict, Path]:
    """The model file as a mapping with its URDF path made absolute, and the file's path."""
    from uvms.cli.common import check_model_arg
    from uvms.files import read_yaml
    from uvms.model import model as M

    check_model_arg(model_arg)
    path = M.resolve_model_path(model_arg)
    doc = read_yaml(path, "--model", "a model file (YAML)")
    if not isinstance(doc, dict) or "urdf" not in doc:
        raise ConfigError(f"--model {model_arg}: identify needs a model file (YAML with a 'urdf' key), not a bare URDF")
    doc["urdf"] = str((Path(path).parent / doc["urdf"]).resolve())
    return doc, Path(path)


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def fitted_document(
    spec, model_doc: dict, replay_doc: dict, *, theta, sigma, theta0, runs, train_med: dict, urdf_name: str
) -> tuple[dict, dict]:
    """Model and replay mappings with the fitted values and their sources."""
    from uvms.experiments import identify as I

    md, rd = I.apply_parameters(spec, theta, model_doc, replay_doc)
    ident = (
        f"identified from {len(runs)} runs ({runs[0]} ... {runs[-1]}) by uvms identify, "
        f"training median RMSE roll {train_med['rmse_roll_deg']:.2f} deg, pitch {train_med['rmse_pitch_deg']:.2f} deg, "
        f"depth {train_med['rmse_z_m']:.3f} m"
    )
    notes: dict = {}
    for (name, p), x, s, x0 in zip(spec.parameters.items(), theta, sigma, theta0):
        kind, path = I.split_parameter(p.path or p.scale)
        if kind == "replay":
            continue
        what = (
            f"{name} = {_fmt(x)} +- {_fmt(s)} (1 sigma; published {_fmt(x0)})"
            if p.path
            else f"{name}: x {_fmt(x)} +- {_fmt(s)} (1 sigma) on the published values"
        )
        for node in I.sourced_parents(md, path):
            notes.setdefault(id(node), (node, []))[1].append(what)
    for node, whats in notes.values():
        node["source"] = f"{ident}: {'; '.join(whats)}. Published: {node['source']}"
    md["urdf"] = urdf_name
    return md, rd


def cmd_identify(args) -> int:
    import numpy as np

    from uvms.extras import check

    check("viz", "uvms identify")  # its tables and figures
    if args.scheduler is not None:
        check("dask", "uvms identify --scheduler")

    from uvms.cli.common import local_workers
    from uvms.cli.replay import replay_config
    from uvms.experiments import identify as I
    from uvms.files import RunFolder

    t0 = time.perf_counter()
    args.workers = local_workers(args, DEFAULT_WORKERS)
    runs = expand_runs(args.runs)
    spec = I.load_spec(args.params)
    if args.model is None:  # the recordings' rig
        from uvms.experiments.replay import default_model

        args.model = default_model()
    model_doc, model_path = model_document(args.model)
    rcfg = replay_config(args.replay_config, None)
    replay_doc = {**rcfg.as_dict(), "dt": spec.dt}
    theta0 = I.initial_values(spec, model_doc, replay_doc)  # checks every path before any work
    I.apply_parameters(spec, theta0, model_doc, replay_doc)
    if spec.folds >= 2:
        I.make_folds([p.name for p in runs], spec.folds)
    from uvms.cli.common import check_model_arg, model_inputs, recording_inputs

    inputs = [
        *recording_inputs(runs),
        *model_inputs(check_model_arg(args.model)),
        ("--params", args.params),
        ("--replay-config", args.replay_config),
    ]
    folder = RunFolder(
        args.out,
        {
            "command": "identify",
            "runs": [str(p) for p in runs],
            "model": args.model,
            "spec": spec.model_dump(mode="json"),
            "replay": replay_doc,
        },
        "--out",
        args.overwrite,
        outputs=identify_outputs(runs, model_doc),
        inputs=inputs,
    )
    try:
        res = I.identify(spec, model_doc, replay_doc, runs, args.workers, args.scheduler, not args.no_progress)
        files = write_outputs(folder.tmp, spec, res, model_doc, model_path, replay_doc, runs, args)
        folder.commit(files)
    except BaseException:
        folder.discard()
        raise
    f = res["fit"]
    held = res["held_out"]

    def med(rows, k):  # over the runs that replayed (nan when none did)
        v = [r[k] for r in rows if r and r.get("status") == "ok"]
        return float(np.median(v)) if v else float("nan")

    print(
        f"identified {len(spec.parameters)} parameters on {len(runs)} runs in {time.perf_counter() - t0:.0f} s "
        f"({f.nfev} evaluations of the final fit): median RMSE roll/pitch/depth published "
        f"{med(res['published'], 'rmse_roll_deg'):.2f} deg / {med(res['published'], 'rmse_pitch_deg'):.2f} deg / "
        f"{med(res['published'], 'rmse_z_m'):.3f} m, training {med(f.metrics, 'rmse_roll_deg'):.2f} / "
        f"{med(f.metrics, 'rmse_pitch_deg'):.2f} / {med(f.metrics, 'rmse_z_m'):.3f}"
        + (
            f", held out {med(held, 'rmse_roll_deg'):.2f} / {med(held, 'rmse_pitch_deg'):.2f} / "
            f"{med(held, 'rmse_z_m'):.3f}"
            if held
            else ""
        )
    )
    print(f"report: {Path(args.out) / 'report.html'}")
    # a run that the final fit or its held-out fold could not replay: the identification did not
    # do what was asked for that run (exit status 1, docs/conventions.md); the results are kept
    failed = sorted({m["run"] for m in list(f.metrics) + list(held or []) if m and m.get("status") != "ok"})
    if failed:
        print(
            f"FAILED: {len(failed)} of {len(runs)} runs could not be replayed with the fitted parameters: "
            f"{', '.join(failed)} (see summary.csv)"
        )
        return 1
    if f.status <= 0:
        print(
            f"note: the final fit stopped at its evaluation limit ({spec.max_iterations}) before converging: "
            f"raise max_iterations in {args.params}"
        )
    return 0


def write_outputs(
    out: Path, spec, res: dict, model_doc: dict, model_path: Path, replay_doc: dict, runs, args
) -> list[Path]:
    import numpy as np
    import yaml

    from uvms.extras import require

    with require("studies", "uvms identify"):
        import pandas as pd

    from uvms.experiments import identify as I
    from uvms.experiments import replay as RP
    from uvms.viz import replay_plots as V

    files: list[Path] = []
    names = res["names"]
    f = res["fit"]

    def med(rows, k):  # over the runs that replayed (nan when none did)
        v = [r[k] for r in rows if r and r.get("status") == "ok"]
        return float(np.median(v)) if v else float("nan")

    train_med = {k: med(f.metrics, k) for k in METRIC_KEYS}
    # the URDF (and licences) beside the fitted model file
    urdf = Path(model_doc["urdf"])
    shutil.copy(urdf, out / urdf.name)
    files.append(out / urdf.name)
    for lic in urdf.parent.glob("LICENSE*"):
        shutil.copy(lic, out / lic.name)
        files.append(out / lic.name)
    md, rd = fitted_document(
        spec,
        model_doc,
        replay_doc,
        theta=f.theta,
        sigma=f.sigma,
        theta0=res["theta0"],
        runs=names,
        train_med=train_med,
        urdf_name=urdf.name,
    )
    header = (
        f"# uvms model fitted by `uvms identify` to {len(names)} pool runs (report.md beside this file).\n"
        f"# Every fitted value's source says so and keeps the published value and its source.\n"
    )
    (out / "model.yaml").write_text(header + yaml.safe_dump(md, sort_keys=False, width=1000, allow_unicode=True))
    (out / "replay.yaml").write_text(
        "# replay parameters fitted by uvms identify (uvms replay --replay-config)\n"
        + yaml.safe_dump(rd, sort_keys=False)
    )
    files += [out / "model.yaml", out / "replay.yaml"]
    # parameters
    prow = []
    for j, (name, p) in enumerate(spec.parameters.items()):
        row = {
            "parameter": name,
            "enters": p.path or f"scale {p.scale}",
            "low": p.bounds[0],
            "high": p.bounds[1],
            "published": res["theta0"][j],
            "identified": f.theta[j],
            "sigma": f.sigma[j],
            "at_bound": bool(
                min(f.theta[j] - p.bounds[0], p.bounds[1] - f.theta[j]) < 1e-6 * (p.bounds[1] - p.bounds[0])
            ),
        }
        for k, ff in enumerate(res["fold_fits"]):
            row[f"fold{k}"] = ff.theta[j]
        prow.append(row)
    pd.DataFrame(prow).to_csv(out / "parameters.csv", index=False)
    files.append(out / "parameters.csv")
    # per run
    rows = []
    for i, n in enumerate(names):
        r: dict[str, object] = {"run": n, "fold": res["folds"][i]}
        for tag, src in (
            ("published", res["published"][i]),
            ("trained", f.metrics[i]),
            ("held_out", res["held_out"][i] if res["held_out"] else None),
        ):
            for key in METRIC_KEYS + ("max_roll_deg", "max_pitch_deg"):
                r[f"{tag}_{key}"] = src.get(key, math.nan) if src and src.get("status") == "ok" else math.nan
        r["still_rmse_roll_deg"] = res["published"][i].get("still_rmse_roll_deg", math.nan)
        r["still_rmse_pitch_deg"] = res["published"][i].get("still_rmse_pitch_deg", math.nan)
        r["still_rmse_z_m"] = res["published"][i].get("still_rmse_z_m", math.nan)
        rows.append(r)
    pd.DataFrame(rows).to_csv(out / "summary.csv", index=False)
    files.append(out / "summary.csv")
    # figures: each run with the published values and with the fit that never saw it
    (out / "figures").mkdir(exist_ok=True)
    thetas = [f.theta if not res["held_out"] else res["fold_fits"][res["folds"][i]].theta for i in range(len(names))]
    tasks = []
    for i, p in enumerate(runs):
        for th in (res["theta0"], thetas[i]):
            mdi, rdi = I.apply_parameters(spec, th, model_doc, replay_doc)
            tasks.append((str(p), mdi, rdi))
    series: list = [None] * len(tasks)
    for i, rec in RP.parallel_map(
        RP.replay_task, tasks, args.workers, args.scheduler, not args.no_progress, desc="identify: figures"
    ):
        series[i] = rec
    label = "held out" if res["held_out"] else "identified"
    for i, n in enumerate(names):
        a, b = series[2 * i], series[2 * i + 1]
        if not (isinstance(a, dict) and isinstance(b, dict) and "series" in a and "series" in b):
            continue
        mb, ma = b["metrics"], a["metrics"]
        files.append(
            V.plot_run(
                b["series"],
                out / "figures" / f"{n}.png",
                f"{n}: RMSE roll/pitch/z {label} {mb['rmse_roll_deg']:.2f} deg / {mb['rmse_pitch_deg']:.2f} deg / "
                f"{mb['rmse_z_m']:.3f} m; published {ma['rmse_roll_deg']:.2f} / {ma['rmse_pitch_deg']:.2f} / "
                f"{ma['rmse_z_m']:.3f}",
                other=a["series"],
                other_label="published values",
            )
        )
    ho = res["held_out"] or f.metrics
    files.append(
        V.plot_summary(
            [m for m in ho if m],
            out / "figures" / "summary.png",
            f"RMSE per run: {label} fit (red), published values (green), never-moving (grey)",
            other=res["published"],
            other_label="published values",
        )
    )
    md_text = report_markdown(spec, res, prow, rows, train_med, args, label)
    files += list(V.write_report(md_text, out, "uvms identify"))
    return files


def report_markdown(spec, res, prow, rows, train_med, args, label) -> str:
    import numpy as np

    from uvms.viz import replay_plots as V

    f = res["fit"]

    def med(tag, k):
        v = [r[f"{tag}_{k}"] for r in rows if np.isfinite(r[f"{tag}_{k}"])]
        return float(np.median(v)) if v else math.nan

    lines = [
        "# uvms identify",
        "",
        f"{len(rows)} runs; {len(spec.parameters)} parameters; least squares (trust-region reflective) over "
        f"the replays' errors weighted by {spec.weights.model_dump()} (residual = error / weight at "
        f"{spec.residual_rate_hz:g} Hz on trusted samples, each run weighing the same); "
        + (
            f"{spec.folds}-fold cross-validation over trajectories (runs of one trajectory share a fold)."
            if res["held_out"]
            else "no cross-validation (folds < 2)."
        ),
        "",
        f"Wall time {res['wall_s']:.0f} s with {args.workers} worker(s); final fit: {f.nfev} evaluations, "
        f"status {f.status} ({f.message}).",
        "",
        "| median RMSE over runs | roll (deg) | pitch (deg) | yaw (deg) | depth z (m) |",
        "|---|---|---|---|---|",
    ]
    for tag, lab in (
        ("published", "published values"),
        ("trained", "identified, training (all runs)"),
        ("held_out", "identified, held out (cross-validation)"),
    ):
        if tag == "held_out" and not res["held_out"]:
            continue
        lines.append(
            f"| {lab} | {med(tag, 'rmse_roll_deg'):.3f} | {med(tag, 'rmse_pitch_deg'):.3f} | "
            f"{med(tag, 'rmse_yaw_deg'):.3f} | {med(tag, 'rmse_z_m'):.4f} |"
        )
    still = [np.median([r[k] for r in rows]) for k in ("still_rmse_roll_deg", "still_rmse_pitch_deg")]
    lines += [
        f"| vehicle that never moves | {still[0]:.3f} | {still[1]:.3f} | - | "
        f"{np.median([r['still_rmse_z_m'] for r in rows]):.4f} |",
        "",
        "Targets: held-out median RMSE of roll and pitch <= 0.5 deg, depth <= 5 cm.",
        "",
        "## Parameters",
        "",
        "1 sigma from the Jacobian at the solution (residuals correlated in time: lower bounds). "
        "`fold k`: the fit without fold k's trajectories.",
        "",
    ]
    cols = [
        ("parameter", "parameter"),
        ("enters", "enters"),
        ("low", "low"),
        ("high", "high"),
        ("published", "published"),
        ("identified", "identified"),
        ("sigma", "1 sigma"),
        ("at_bound", "at bound"),
    ]
    cols += [(f"fold{k}", f"fold {k}") for k in range(len(res["fold_fits"]))]
    lines += [
        V.markdown_table(prow, cols),
        "![summary](figures/summary.png)",
        "",
        "## Per run",
        "",
        "RMSE with the published values, the final fit (training) and the fit that never saw the run's "
        "trajectory (held out).",
        "",
    ]
    rc = [("run", "run"), ("fold", "fold")]
    for k, lab in (("rmse_roll_deg", "roll"), ("rmse_pitch_deg", "pitch"), ("rmse_z_m", "z (m)")):
        rc += [
            (f"published_{k}", f"{lab} pub."),
            (f"trained_{k}", f"{lab} train"),
            (f"held_out_{k}", f"{lab} held out"),
        ]
    lines += [V.markdown_table(rows, rc), "## Figures", ""]
    lines += [f"![{r['run']}](figures/{r['run']}.png)" for r in rows]
    return "\n".join(lines) + "\n"
