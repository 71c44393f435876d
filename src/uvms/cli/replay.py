"""``uvms replay PREFIX... [--model M] [--out DIR] [--workers N]``: replay recorded pool runs.

Each PREFIX is a run's path prefix (``DATA/traj005-1`` reads ``traj005-1_mocap.csv``,
``_imu.csv``, ``_joint_states.csv`` and ``metadata_005-1.yml``); a folder stands for every
run in it. The arm follows the recording, the vehicle moves freely from the mocap's first
pose and velocity (uvms.experiments.replay, docs/validation.md). Output folder::

    DIR/RUN.csv          time_secs, x_pose, y_pose, z_pose, x_ori, y_ori, z_ori, w_ori: the
                         simulated pose of the tracked body at every mocap time stamp, in the
                         mocap's world frame and conventions
    DIR/summary.csv      per run: RMSE of roll, pitch, yaw (deg) and x, y, z (m) against the mocap,
                         the same for a vehicle that never moves, status and error of failed runs
    DIR/figures/RUN.png  measured against simulated roll, pitch and depth
    DIR/runs/RUN/        the run in uvms conventions, for ``uvms animate DIR/runs/RUN``:
                         timeseries.csv (t, x, y, z, qx, qy, qz, qw, q_<joint>: the simulated
                         UVMS every RK4 step), ghost.csv (t, x, ..., qw: the recorded vehicle
                         pose at the mocap stamps, blank where the tracking failed), config.json
    DIR/report.md, report.html, run.json
                         report.html embeds the 3D view of one run (--animate-run; the first
                         replayed run by default): simulated vehicle and arm, recording as a ghost

A run that cannot be read or simulated is reported (one line on stderr, status "error" in the
summary) and the others go on; the exit status is then 1.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

from uvms.cli import types as T
from uvms.errors import ConfigError

SUMMARY_COLS = [
    "run",
    "status",
    "error",
    "duration_s",
    "samples",
    "samples_touched",
    "rmse_roll_deg",
    "rmse_pitch_deg",
    "rmse_yaw_deg",
    "rmse_x_m",
    "rmse_y_m",
    "rmse_z_m",
    "still_rmse_roll_deg",
    "still_rmse_pitch_deg",
    "still_rmse_yaw_deg",
    "still_rmse_x_m",
    "still_rmse_y_m",
    "still_rmse_z_m",
    "max_roll_deg",
    "max_pitch_deg",
    "max_yaw_deg",
    "max_x_m",
    "max_y_m",
    "max_z_m",
    "joint_fit_rms_deg_max",
    "wall_s",
    "real_time_factor",
    "cleaning",
]


#: worker processes of replay and identify without --workers: 2, or the CPU count if smaller
DEFAULT_WORKERS = min(2, os.cpu_count() or 1)


def add_common(p, default_out: str) -> None:
    p.add_argument(
        "runs", nargs="+", metavar="PREFIX", help="run path prefixes (DATA/traj005-1 ...) or folders holding runs"
    )
    p.add_argument(
        "--model",
        default=None,
        help="built-in model name or model YAML (default: the recordings' rig, "
        "the built-in model whose file names them in its 'recordings')",
    )
    p.add_argument("--out", default=default_out, help=f"output folder (default {default_out})")
    p.add_argument(
        "--workers", type=T.workers, default=None, help="worker processes (default: 2 or the CPU count if smaller)"
    )
    p.add_argument(
        "--overwrite", action="store_true", help="replace a folder that holds another configuration's output"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def add_parser(sub) -> None:
    r = sub.add_parser(
        "replay",
        help="replay recorded pool runs (arm prescribed, vehicle free) and score them against the mocap",
        description="Replay Hinsdale pool runs: the arm follows the recorded joint angles, the vehicle moves "
        "under the model's dynamics with its thrusters off; writes the simulated mocap pose per "
        "run, summary.csv, figures and report.md/html.",
    )
    add_common(r, "out/replay")
    r.add_argument(
        "--replay-config",
        default=None,
        metavar="YAML",
        help="replay parameters (p_BM, rpy_BM, clock_offset, dt, ...; identify writes DIR/replay.yaml); "
        "default: the rig's identified values (uvms.experiments.replay.RIG)",
    )
    r.add_argument("--dt", type=T.positive_float, default=None, help="RK4 step, s (default 0.02)")
    r.add_argument(
        "--animate-run",
        default=None,
        metavar="RUN",
        help="the run whose 3D view report.html embeds (default: the first run replayed)",
    )
    r.add_argument("--no-animation", action="store_true", help="no 3D view in report.html")
    r.set_defaults(func=cmd_replay)


def expand_runs(items) -> list[Path]:
    """Prefixes as given; a folder expands to every run in it. Duplicates are an error."""
    from uvms.recordings.hinsdale import find_runs

    out = []
    for s in items:
        p = Path(s)
        if p.is_dir():
            found = find_runs(p)
            if not found:
                raise ConfigError(f"{s}: the folder holds no run (no *_mocap.csv)")
            out += found
        else:
            out.append(p)
    names = [p.name for p in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ConfigError(f"runs: {', '.join(dup)} given more than once (each run's output is named after it)")
    return out


def replay_config(path: str | None, dt: float | None):
    from uvms.experiments.replay import RIG, ReplayConfig
    from uvms.experiments.sweep import load_yaml_mapping

    cfg = (
        RIG
        if path is None
        else ReplayConfig.from_dict(load_yaml_mapping(path, "--replay-config"), f"--replay-config {path}")
    )
    if dt is not None:
        from dataclasses import replace

        try:
            cfg = replace(cfg, dt=dt)
        except ConfigError as exc:
            raise ConfigError(f"--dt: {exc}") from None
    return cfg


def model_reference(spec: str) -> str:
    """The ``model`` a run folder's config.json names: a built-in name as given, a file by its
    absolute path (so ``uvms animate`` finds it from any working folder)."""
    p = Path(spec)
    return str(p.resolve()) if p.is_file() else spec


def write_run_folder(folder: Path, name: str, motion: dict, config: dict) -> list[Path]:
    """``folder/runs/NAME/``: timeseries.csv, ghost.csv and config.json of one replayed run, in
    the conventions ``uvms animate`` reads (uvms.viz.animate.load_run)."""
    import json

    import numpy as np

    from uvms.extras import require

    with require("studies", "uvms replay"):
        import pandas as pd

    d = folder / "runs" / name
    d.mkdir(parents=True, exist_ok=True)
    pose = ["x", "y", "z", "qx", "qy", "qz", "qw"]
    cols = pose + [f"q_{j}" for j in motion["joint_names"]]
    ts = pd.DataFrame(np.column_stack([motion["t"], motion["q"]]), columns=["t"] + cols)
    ghost = pd.DataFrame(np.column_stack([motion["t_rec"], motion["q_rec"]]), columns=["t"] + pose)
    (d / "config.json").write_text(json.dumps({**config, "run": name}, indent=2) + "\n")
    for df, f in ((ts, "timeseries.csv"), (ghost, "ghost.csv")):  # 10 digits: 0.1 nm, 1e-10 rad; half the size
        df.to_csv(d / f, index=False, float_format="%.10g")
    return [d / "timeseries.csv", d / "ghost.csv", d / "config.json"]


def animation_section(folder: Path, name: str) -> str:
    """The HTML of report.html's 3D view of run ``name`` (read back from its run folder, so it is
    what ``uvms animate`` draws), subsampled as ``uvms animate`` does."""
    from uvms.viz import animate as A

    model, kw = A.load_run(folder / "runs" / name)
    data = A.animation_data(model, autoplay=False, **kw)
    return A.animation_scripts() + A.animation_fragment(data, "replay-view", "520px")


def write_replay_outputs(
    folder: Path,
    results: list[dict],
    title: str,
    settings: dict,
    run_config: dict | None = None,
    animate_run: str | None = None,
) -> list[Path]:
    """RUN.csv, summary.csv, figures, the run folders (``run_config``: their config.json, for results
    that carry the motion) and the report of replay ``results`` into ``folder``; report.html embeds
    the 3D view of ``animate_run`` (default the first run replayed; ``""``: none)."""
    from uvms.extras import require

    with require("studies", "uvms replay"):
        import pandas as pd

    from uvms.files import write_csv
    from uvms.viz import replay_plots as V

    files = []
    (folder / "figures").mkdir(exist_ok=True)
    rows = []
    for r in results:
        m = dict(r["metrics"])
        m["cleaning"] = ";".join(f"{k}={v}" for k, v in (m.get("cleaning") or {}).items())
        rows.append(m)
        if m["status"] != "ok":
            continue
        files.append(write_csv(r["csv"], folder / f"{m['run']}.csv"))
        if run_config is not None and "motion" in r:
            files += write_run_folder(folder, m["run"], r["motion"], run_config)
        files.append(
            V.plot_run(
                r["series"],
                folder / "figures" / f"{m['run']}.png",
                f"{m['run']}: RMSE roll {m['rmse_roll_deg']:.2f} deg, pitch {m['rmse_pitch_deg']:.2f} deg, "
                f"z {m['rmse_z_m']:.3f} m (never-moving: {m['still_rmse_roll_deg']:.2f}, "
                f"{m['still_rmse_pitch_deg']:.2f} deg, {m['still_rmse_z_m']:.3f} m)",
            )
        )
    summ = pd.DataFrame(rows)
    for c in SUMMARY_COLS:
        if c not in summ:
            summ[c] = None
    summ = summ[SUMMARY_COLS]
    summ.to_csv(folder / "summary.csv", index=False)
    files.append(folder / "summary.csv")
    ok = [r for r in rows if r["status"] == "ok"]
    if ok:
        files.append(V.plot_summary(ok, folder / "figures" / "summary.png", title))
    view, name = "", None
    have = [r["run"] for r in ok if (folder / "runs" / r["run"]).is_dir()]
    if animate_run != "" and have:
        name = animate_run or have[0]
        if name in have:
            view = animation_section(folder, name)
    md = replay_markdown(rows, title, settings, animation=name, animated=view != "")
    files += list(V.write_report(md, folder, title, html_parts={"animation": view}))
    return files


def replay_markdown(
    rows: list[dict], title: str, settings: dict, animation: str | None = None, animated: bool = False
) -> str:
    """The report's Markdown; ``animation``: the run whose 3D view report.html embeds (``animated``:
    it could be drawn), at the ``<!-- animation -->`` comment."""
    from uvms.viz import replay_plots as V

    ok = [r for r in rows if r["status"] == "ok"]
    bad = [r for r in rows if r["status"] != "ok"]
    keys = ["rmse_roll_deg", "rmse_pitch_deg", "rmse_yaw_deg", "rmse_x_m", "rmse_y_m", "rmse_z_m"]
    med = V.median_row(ok, keys + ["still_" + k for k in keys])
    lines = [
        f"# {title}",
        "",
        f"{len(ok)} of {len(rows)} runs replayed" + (f"; **{len(bad)} failed** (listed below)." if bad else "."),
        "",
    ]
    lines += [
        "| median RMSE | roll (deg) | pitch (deg) | yaw (deg) | x (m) | y (m) | z (m) |",
        "|---|---|---|---|---|---|---|",
        "| replay | " + " | ".join(f"{med[k]:.3g}" for k in keys) + " |",
        "| vehicle that never moves | " + " | ".join(f"{med['still_' + k]:.3g}" for k in keys) + " |",
        "",
    ]
    if ok:
        sim_s = sum(r["duration_s"] for r in ok)
        wall = sum(r["wall_s"] for r in ok)
        lines += [
            f"Speed: {sim_s:.0f} s of recordings replayed in {wall:.1f} s of worker time "
            f"({sim_s / wall:.0f}x real time per worker; slowest run "
            f"{min(r['real_time_factor'] for r in ok):.0f}x). Recorded joint angles reproduced to "
            f"{max(r['joint_fit_rms_deg_max'] for r in ok):.3f} deg RMS at worst (limit 0.5).",
            "",
        ]
    lines += ["Settings: " + ", ".join(f"{k} = `{v}`" for k, v in settings.items()), ""]
    if ok:
        lines += ["![summary](figures/summary.png)", ""]
    if animation and animated:
        lines += [
            "## 3D animation",
            "",
            f"Run `{animation}`: the simulated vehicle and arm (solid) and the vehicle pose "
            "the mocap recorded (translucent cyan ghost, hidden where the tracking failed); report.html plays it "
            "(drag to orbit, scroll to zoom). `uvms animate DIR/runs/RUN` writes this view of any run as one file.",
            "",
            "<!-- animation -->",
            "",
        ]
    elif animation:
        lines += [f"No 3D view: run `{animation}` was not replayed (it failed).", ""]
    if bad:
        lines += ["## Failed runs", ""] + [f"* `{r['run']}`: {r.get('error', '')}" for r in bad] + [""]
    lines += [
        "## Per run",
        "",
        "RMSE against the mocap over the samples the reader trusted; `still`: a vehicle "
        "that never moves; `touched`: samples the reader removed, filled or held (`cleaning` column of "
        "summary.csv says which).",
        "",
    ]
    cols = [
        ("run", "run"),
        ("duration_s", "s"),
        ("samples_touched", "touched"),
        ("rmse_roll_deg", "roll"),
        ("still_rmse_roll_deg", "still roll"),
        ("rmse_pitch_deg", "pitch"),
        ("still_rmse_pitch_deg", "still pitch"),
        ("rmse_yaw_deg", "yaw"),
        ("rmse_z_m", "z (m)"),
        ("still_rmse_z_m", "still z"),
        ("max_roll_deg", "max roll"),
        ("max_pitch_deg", "max pitch"),
        ("real_time_factor", "x real time"),
    ]
    lines += [V.markdown_table(ok, cols)]
    lines += ["## Figures", ""] + [f"![{r['run']}](figures/{r['run']}.png)" for r in ok] + [""]
    return "\n".join(lines)


def cmd_replay(args) -> int:
    from uvms.extras import check

    check("viz", "uvms replay")  # its tables, figures and report
    from uvms.cli.common import check_model_arg, local_workers, model_inputs, recording_inputs
    from uvms.experiments import replay as RP
    from uvms.files import RunFolder

    t0 = time.perf_counter()
    args.workers = local_workers(args, DEFAULT_WORKERS)
    runs = expand_runs(args.runs)
    if args.animate_run is not None and args.no_animation:
        raise ConfigError(
            f"--animate-run {args.animate_run}: chooses the run report.html shows in 3D; "
            f"--no-animation shows none: give one or the other"
        )
    if args.animate_run is not None and args.animate_run not in {p.name for p in runs}:
        raise ConfigError(
            f"--animate-run {args.animate_run}: not one of the runs given "
            f"({', '.join(p.name for p in runs[:5])}{', ...' if len(runs) > 5 else ''})"
        )
    missing = [p for p in runs if not Path(f"{p}_mocap.csv").is_file()]
    if runs and len(missing) == len(runs):  # nothing to replay: an argument error, before any output
        raise ConfigError(
            f"RUN: {missing[0]}_mocap.csv: no such file"
            + (f" (and none of the other {len(runs) - 1} runs has its mocap file)" if len(runs) > 1 else "")
            + "; expected path prefixes of recordings (PREFIX_mocap.csv, PREFIX_imu.csv, PREFIX_joint_states.csv)"
        )
    args.model = args.model or RP.default_model()
    model = check_model_arg(args.model)
    cfg = replay_config(args.replay_config, args.dt)
    inputs = [*recording_inputs(runs), *model_inputs(model), ("--replay-config", args.replay_config)]
    folder = RunFolder(
        args.out,
        {"command": "replay", "runs": [str(p) for p in runs], "model": args.model, "replay": cfg.as_dict()},
        "--out",
        args.overwrite,
        outputs=(
            "summary.csv",
            "report.md",
            "report.html",
            "figures/summary.png",
            *(f"{p.name}.csv" for p in runs),
            *(f"figures/{p.name}.png" for p in runs),
        ),
        inputs=inputs,
    )
    try:
        if folder.rerun:
            print(f"uvms replay: {folder.out} holds a replay of these runs: replacing its files", file=sys.stderr)
        elif folder.replaced:
            print(
                f"uvms replay: --overwrite: replacing the output of another configuration in {folder.out}",
                file=sys.stderr,
            )
        results = RP.run_replay(runs, args.model, cfg, workers=args.workers, progress=not args.no_progress)
        settings = {"model": args.model, **{k: v for k, v in cfg.as_dict().items()}, "workers": args.workers}
        run_config = {"model": model_reference(args.model), "command": "replay", "replay": cfg.as_dict()}
        files = write_replay_outputs(
            folder.tmp,
            results,
            f"uvms replay: {len(runs)} runs, model {args.model}",
            settings,
            run_config,
            "" if args.no_animation else args.animate_run,
        )
        folder.commit(files)
    except BaseException:
        folder.discard()
        raise
    bad = [r["metrics"] for r in results if r["metrics"]["status"] != "ok"]
    for m in bad:
        print(f"uvms replay: {m['run']}: {m['error']}", file=sys.stderr)
    ok = [r["metrics"] for r in results if r["metrics"]["status"] == "ok"]
    if ok:
        import numpy as np

        med = {
            k: float(np.median([m[k] for m in ok]))
            for k in (
                "rmse_roll_deg",
                "rmse_pitch_deg",
                "rmse_z_m",
                "still_rmse_roll_deg",
                "still_rmse_pitch_deg",
                "still_rmse_z_m",
            )
        }
        print(
            f"replayed {len(ok)} of {len(results)} runs in {time.perf_counter() - t0:.1f} s: median RMSE roll "
            f"{med['rmse_roll_deg']:.2f} deg, pitch {med['rmse_pitch_deg']:.2f} deg, depth {med['rmse_z_m']:.3f} m "
            f"(never-moving vehicle: {med['still_rmse_roll_deg']:.2f} deg, {med['still_rmse_pitch_deg']:.2f} deg, "
            f"{med['still_rmse_z_m']:.3f} m)"
        )
    print(f"report: {Path(args.out) / 'report.html'}")
    return 1 if bad else 0
