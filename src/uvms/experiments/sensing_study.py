"""The paper's strategies under real sensing (docs/sensing.md, docs/results/sensing.md).

Both strategies at the paper's two cases (flexible: goal (4, 2, -3), Ke 1e3; stiff: goal
(2, 0, -2), Ke 1e5) with the model file's sensors: the noise scaled x0, x1, x2, x5 at the
sensors' own latencies, and every sensor's latency set to 0, 50, 100, 200 ms at the nominal noise.
The paper's model (:data:`uvms.model.DEFAULT_MODEL`) as the paper runs it, with its vehicle's
generalised force limits; every other built-in model (:func:`uvms.model.builtin_models`) through
its thrusters. ``uvms reproduce`` runs them with the
rest (experiment tags ``sensing_noise`` and ``sensing_latency``).
"""

from __future__ import annotations

from uvms.extras import require

with require("studies", "uvms.experiments.sensing_study"):
    import pandas as pd

from uvms.model import DEFAULT_MODEL, builtin_models

NOISE_SCALES = [0.0, 1.0, 2.0, 5.0]
LATENCIES_S = [0.0, 0.05, 0.1, 0.2]
CASES = {"stiff": dict(goal=(2.0, 0.0, -2.0), stiffness=1e5), "flexible": dict(goal=(4.0, 2.0, -3.0), stiffness=1e3)}
MODELS = {DEFAULT_MODEL: {}, **{m: {"thrusters": True} for m in builtin_models() if m != DEFAULT_MODEL}}
COLUMNS = [
    "model",
    "case",
    "strategy",
    "sensor_noise_scale",
    "sensor_latency_s",
    "position_grms_m",
    "force_grms_n",
    "tangential_p2p_m",
    "force_ripple_n",
    "max_tilt_deg",
    "saturated_fraction",
    "success",
    "reason",
    "nav_position_rms_m",
    "nav_attitude_rms_deg",
    "nav_velocity_rms_mps",
    "nav_nees_mean",
]


def sensing_configs(
    models=tuple(MODELS),
    cases=tuple(CASES),
    strategies=("coupled", "decoupled"),
    noise_scales=NOISE_SCALES,
    latencies=LATENCIES_S,
) -> list[dict]:
    """``[{"experiment", "case", "config"}]`` of the study: for each model, case and strategy, the
    noise sweep at the model file's latencies and the latency sweep at the nominal noise."""
    out = []
    for model in models:
        for case in cases:
            for s in strategies:
                base = dict(strategy=s, model=model, sensors="nominal", **CASES[case], **MODELS[model])
                for n in noise_scales:
                    out.append(
                        {"experiment": "sensing_noise", "case": case, "config": {**base, "sensor_noise_scale": n}}
                    )
                for lat in latencies:
                    out.append(
                        {"experiment": "sensing_latency", "case": case, "config": {**base, "sensor_latency_s": lat}}
                    )
    return out


#: the sea's factors (docs/sensing.md, "The study at sea"): the contact's Coulomb friction
#: coefficient (static = kinetic) and the waves, off or a JONSWAP sea of Hs 0.5 m, Tp 6 s
#: travelling north, along the push into the object (seeded, as the sensors)
FRICTIONS = [0.0, 0.5]
WAVES: dict[str, dict | None] = {
    "off": None,
    "on": {"kind": "jonswap", "hs": 0.5, "tp": 6.0, "gamma": 3.3, "direction": 0.0, "seed": 0},
}
#: noise levels of the sea's grid: x1 on every model, x0 (exact readings) on these models only
SEA_NOISE_SCALES = [0.0, 1.0]
SEA_EXACT_MODELS = (DEFAULT_MODEL,)


def sea_configs(
    models=tuple(MODELS),
    cases=tuple(CASES),
    strategies=("coupled", "decoupled"),
    noise_scales=SEA_NOISE_SCALES,
    frictions=FRICTIONS,
    waves=tuple(WAVES),
    exact_models=SEA_EXACT_MODELS,
) -> list[dict]:
    """``[{"experiment", "case", "friction", "waves", "config"}]`` of the study at sea: for each
    model, case and strategy, every friction coefficient and wave state (:data:`FRICTIONS`,
    :data:`WAVES`) at each noise scale at the model file's latencies (noise 0 on ``exact_models``
    only). Friction 0 and no waves add no key: those configurations are
    :func:`sensing_configs`' own (the same runs)."""
    out = []
    for model in models:
        for case in cases:
            for s in strategies:
                base = dict(strategy=s, model=model, sensors="nominal", **CASES[case], **MODELS[model])
                for n in noise_scales:
                    if n == 0 and model not in exact_models:
                        continue
                    for mu in frictions:
                        for w in waves:
                            cfg = {**base, "sensor_noise_scale": n}
                            if mu:
                                cfg["friction"] = mu
                            sea = WAVES[w]
                            if sea is not None:
                                cfg["waves"] = dict(sea)
                            out.append(
                                {"experiment": "sensing_sea", "case": case, "friction": mu, "waves": w, "config": cfg}
                            )
    return out


def study_table(rows: list[dict]) -> pd.DataFrame:
    """One row per run of the study, the columns of COLUMNS (from the runs' summaries)."""
    df = pd.DataFrame(rows)
    for c in COLUMNS:
        if c not in df:
            df[c] = float("nan")
    text = ("model", "case", "strategy", "success", "reason")
    df = df.astype({c: float for c in COLUMNS if c not in text})  # a null figure (no contact): NaN
    df.loc[df["sensor_noise_scale"] == 0, "nav_nees_mean"] = float("nan")  # no noise, no NEES (runs cached before)
    return df[COLUMNS + [c for c in ("experiment",) if c in df]]


def study_markdown(df: pd.DataFrame) -> str:
    """The study as Markdown tables, one per model, case and sweep."""
    lines = []
    fmt = lambda x, f: "-" if x != x else format(x, f)  # noqa: E731
    for (model, case, exp), g in df.groupby(["model", "case", "experiment"], sort=False):
        key = "sensor_noise_scale" if exp == "sensing_noise" else "sensor_latency_s"
        lines += [
            f"### {model}, {case} case, {'noise scale' if exp == 'sensing_noise' else 'latency (s)'}",
            "",
            f"| strategy | {key} | position GRMS (m) | force GRMS (N) | tangential p2p (m) | ripple (N) | "
            "tilt (deg) | nav pos RMS (m) | nav NEES | success | reason |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for _, r in g.sort_values(["strategy", key]).iterrows():
            lines.append(
                f"| {r['strategy']} | {fmt(r[key], 'g')} | {fmt(r['position_grms_m'], '.3f')} | "
                f"{fmt(r['force_grms_n'], '.2f')} | {fmt(r['tangential_p2p_m'], '.4f')} | "
                f"{fmt(r['force_ripple_n'], '.2f')} | {fmt(r['max_tilt_deg'], '.1f')} | "
                f"{fmt(r['nav_position_rms_m'], '.3f')} | "
                f"{fmt(r['nav_nees_mean'], '.1f')} | {bool(r['success'])} | {r['reason'] or ''} |"
            )
        lines.append("")
    return "\n".join(lines)


def _sweep(specs: list[dict], store, name: str, **options) -> list:
    """Run the ``specs``' configurations as one cached scenario sweep into ``store``
    (:func:`uvms.experiments.sweep.run_sweep` with ``options``: workers, progress, scheduler,
    force); the run folders, in the order of ``specs``."""
    from uvms.experiments.sweep import run_key, run_sweep

    configs = [s["config"] for s in specs]
    run_sweep(configs, store, runner="scenario", name=name, **options)
    return [store / "runs" / run_key(c) for c in configs]


def run_study(
    out,
    specs: list[dict] | None = None,
    workers: int | None = None,
    progress: bool = True,
    scheduler=None,
    force: bool = False,
) -> pd.DataFrame:
    """Run the study's ``specs`` (default: all of :func:`sensing_configs`) as one cached sweep into
    ``out/sweep`` (on ``scheduler``, a Dask address, when given; ``force`` replaces a sweep of other
    runs there, as :func:`uvms.experiments.sweep.run_sweep`) and write ``out/sensing_runs.csv``,
    ``out/sensing.md`` and ``out/sensing.png``."""
    import json
    from pathlib import Path

    out = Path(out)
    specs = sensing_configs() if specs is None else specs
    folders = _sweep(
        specs, out / "sweep", "sensing", workers=workers, progress=progress, scheduler=scheduler, force=force
    )
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for spec, d in zip(specs, folders):
        cfg = spec["config"]
        summ = json.loads((d / "summary.json").read_text())
        rows.append(
            {
                "sensor_noise_scale": 1.0,
                "sensor_latency_s": float("nan"),
                "model": DEFAULT_MODEL,
                **{k: v for k, v in cfg.items() if k != "goal"},
                **summ,
                "experiment": spec["experiment"],
                "case": spec["case"],
            }
        )
    df = study_table(rows)
    df.to_csv(out / "sensing_runs.csv", index=False)
    (out / "sensing.md").write_text(study_markdown(df))
    plot_study(df, out / "sensing.png")
    return df


def plot_study(df: pd.DataFrame, path) -> None:
    """Position GRMS, force GRMS and the two hold-still metrics, the true end-effector's
    tangential excursion and the true force's ripple over F_des (:func:`ripple_fraction`; each
    with its bound dotted, ``CRITERIA``), against the noise scale and the latency, one line per
    model, case and strategy; a failed run is an open marker."""
    with require("viz", "the sensing study's figure"):
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

    from uvms.scenario import CRITERIA

    df = df.assign(ripple_fraction=ripple_fraction(df).where(lambda r: r > 0))  # no force held: no ripple drawn
    metrics = {
        "position_grms_m": "position GRMS (m)",
        "force_grms_n": "force GRMS (N)",
        "tangential_p2p_m": "tangential excursion p2p (m)",
        "ripple_fraction": "force ripple p2p / F_des",
    }
    fig, axes = plt.subplots(len(metrics), 2, figsize=(11, 13.5), sharex="col")
    groups = sorted({(m, c, s) for m, c, s in zip(df["model"], df["case"], df["strategy"])})
    color = {g: f"C{i}" for i, g in enumerate(groups)}  # one colour per line in every panel
    for col, (exp, key, label) in enumerate(
        (
            ("sensing_noise", "sensor_noise_scale", "noise scale (x nominal)"),
            ("sensing_latency", "sensor_latency_s", "latency of every sensor (s)"),
        )
    ):
        sub = df[df["experiment"] == exp]
        for (model, case, strategy), g in sub.groupby(["model", "case", "strategy"]):
            g = g.sort_values(key)
            c = color[(model, case, strategy)]
            ls = "-" if strategy == "coupled" else "--"
            ok = g["success"].astype(bool)
            for row, metric in enumerate(metrics):
                ax = axes[row, col]
                ax.plot(g[key], g[metric], ls, color=c, label=f"{model} {case} {strategy}")
                ax.plot(g[key][ok], g[metric][ok], "o", color=c)
                ax.plot(g[key][~ok], g[metric][~ok], "o", mfc="none", color=c)
        for row, metric in enumerate(metrics):
            ax = axes[row, col]
            ax.set_ylabel(metrics[metric])
            if (sub[metric] > 0).any():  # a log axis needs one positive figure (a short run may have none)
                ax.set_yscale("log")
            ax.grid(True, which="both", alpha=0.3)
        axes[-1, col].set_xlabel(label)
        axes[2, col].axhline(CRITERIA.tangential_p2p_m, color="k", ls=":", lw=1)
        axes[3, col].axhline(CRITERIA.ripple_ratio, color="k", ls=":", lw=1)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(
        "The paper's strategies under real sensing (filled: success, open: failed; dotted: the hold-still "
        f"bounds, {100 * CRITERIA.tangential_p2p_m:g} cm and {100 * CRITERIA.ripple_ratio:g}% of F_des)",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def force_des(model: str, case: str) -> float:
    """F_des of the study's runs of ``model`` at ``case``: the scenario's, from its model file."""
    from uvms.scenario import parse_config

    return float(parse_config(dict(model=model, **CASES[case], **MODELS[model])).force_des)


def ripple_fraction(df: pd.DataFrame) -> pd.Series:
    """Each run's force ripple (peak-to-peak, the summaries' ``force_ripple_n``) over its F_des:
    the figures' ripple panel, against the criterion's ``ripple_ratio`` (5%; a run that holds no
    force, ripple 0, is left out of the log-scale panel)."""
    f = {k: force_des(*k) for k in set(zip(df["model"], df["case"]))}
    return df["force_ripple_n"] / pd.Series([f[k] for k in zip(df["model"], df["case"])], index=df.index)


def shallowest_depth(ts: pd.DataFrame, hull, surface_z: float) -> float:
    """The smallest depth below ``surface_z`` (m) over a run's time series ``ts`` of the
    vehicle's hull (``hull``: the model file's :class:`uvms.model.schema.Hull`, at each tick's
    pose; its origin without one) and of the end-effector."""
    from uvms.rotations import matrix_from_quat

    p = ts[["x", "y", "z"]].to_numpy()
    top = p[:, 2]
    if hull is not None:
        top = hull.top_z(p, matrix_from_quat(ts[["qx", "qy", "qz", "qw"]].to_numpy()))
    return float(min(top.min(), ts["ee_z"].min()) - surface_z)


SEA_COLUMNS = [
    "model",
    "case",
    "strategy",
    "sensor_noise_scale",
    "friction",
    "waves",
    "position_grms_m",
    "force_grms_n",
    "steady_force_n",
    "force_des",
    "tangential_p2p_m",
    "force_ripple_n",
    "max_tilt_deg",
    "saturated_fraction",
    "success",
    "reason",
    "nav_position_rms_m",
    "nav_velocity_rms_mps",
    "nav_nees_mean",
    "min_depth_m",
    "experiment",
]


def sea_markdown(df: pd.DataFrame) -> str:
    """The study at sea as Markdown tables, one per model and case."""
    lines = []
    fmt = lambda x, f: "-" if x != x else format(x, f)  # noqa: E731
    for (model, case), g in df.groupby(["model", "case"], sort=False):
        lines += [
            f"### {model}, {case} case",
            "",
            "| strategy | noise | friction | waves | tangential p2p (m) | ripple (N) | force GRMS (N) | "
            "steady force (N) | tilt (deg) | shallowest (m) | success | reason |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for _, r in g.sort_values(["strategy", "sensor_noise_scale", "friction", "waves"]).iterrows():
            lines.append(
                f"| {r['strategy']} | {r['sensor_noise_scale']:g} | {r['friction']:g} | {r['waves']} | "
                f"{fmt(r['tangential_p2p_m'], '.4f')} | {fmt(r['force_ripple_n'], '.2f')} | "
                f"{fmt(r['force_grms_n'], '.2f')} | {fmt(r['steady_force_n'], '.1f')} | "
                f"{fmt(r['max_tilt_deg'], '.1f')} | {fmt(r['min_depth_m'], '.2f')} | {bool(r['success'])} | "
                f"{r['reason'] or ''} |"
            )
        lines.append("")
    return "\n".join(lines)


def run_sea_study(
    out,
    specs: list[dict] | None = None,
    workers: int | None = None,
    progress: bool = True,
    scheduler=None,
    force: bool = False,
) -> pd.DataFrame:
    """Run the study at sea's ``specs`` (default: all of :func:`sea_configs`) as one cached sweep
    into ``out/sweep`` (as :func:`run_study`) and write ``out/sea_runs.csv``, ``out/sea.md`` and
    ``out/sea.png``; each run's shallowest depth (:func:`shallowest_depth`) from its time series."""
    import json
    from pathlib import Path

    from uvms.model import load_model
    from uvms.scenario import parse_config

    out = Path(out)
    specs = sea_configs() if specs is None else specs
    folders = _sweep(
        specs, out / "sweep", "sensing_sea", workers=workers, progress=progress, scheduler=scheduler, force=force
    )
    hulls = {m: load_model(m).scenario_value("hull") for m in {s["config"]["model"] for s in specs}}
    rows = []
    for spec, d in zip(specs, folders):
        cfg = spec["config"]
        summ = json.loads((d / "summary.json").read_text())
        ts = pd.read_parquet(d / "timeseries.parquet", columns=["x", "y", "z", "qx", "qy", "qz", "qw", "ee_z"])
        depth = shallowest_depth(ts, hulls[cfg["model"]], parse_config(cfg).surface_z)
        rows.append(
            {
                **{k: cfg[k] for k in ("model", "strategy", "sensor_noise_scale")},
                **summ,
                "friction": spec["friction"],
                "waves": spec["waves"],
                "min_depth_m": depth,
                "experiment": spec["experiment"],
                "case": spec["case"],
            }
        )
    df = pd.DataFrame(rows)[SEA_COLUMNS]
    text = ("model", "case", "strategy", "waves", "success", "reason", "experiment")
    df = df.astype({c: float for c in SEA_COLUMNS if c not in text})  # a null figure (no contact): NaN
    df.loc[df["sensor_noise_scale"] == 0, "nav_nees_mean"] = float("nan")
    df.to_csv(out / "sea_runs.csv", index=False)
    (out / "sea.md").write_text(sea_markdown(df))
    plot_sea(df, out / "sea.png")
    return df


def sea_states(df: pd.DataFrame) -> pd.Series:
    """The x axis of the sea's figure: 0-3 for friction 0 and 0.5 (:data:`FRICTIONS`), each without
    and with waves (:data:`WAVES`)."""
    mu = {m: i for i, m in enumerate(FRICTIONS)}
    w = {k: i for i, k in enumerate(WAVES)}
    return pd.Series([len(WAVES) * mu[a] + w[b] for a, b in zip(df["friction"], df["waves"])], index=df.index)


def plot_sea(df: pd.DataFrame, path) -> None:
    """Every criterion of holding still and holding the force against the sea state (friction,
    waves), one column per noise scale, one line per model, case and strategy, each bound dotted
    (``CRITERIA``); a failed run is an open marker."""
    with require("viz", "the sensing study's figure"):
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

    from uvms.scenario import CRITERIA

    df = df.assign(
        x=sea_states(df),
        ripple_fraction=ripple_fraction(df).where(lambda r: r > 0),
        force_error=(df["steady_force_n"] - df["force_des"]).abs() / df["force_des"],
    )
    metrics = {
        "tangential_p2p_m": ("tangential excursion p2p (m)", CRITERIA.tangential_p2p_m),
        "ripple_fraction": ("force ripple p2p / F_des", CRITERIA.ripple_ratio),
        "force_error": ("|steady force - F_des| / F_des", CRITERIA.force_tolerance),
        "max_tilt_deg": ("largest tilt (deg)", CRITERIA.max_tilt_deg),
    }
    noises = sorted(df["sensor_noise_scale"].unique())
    fig, axes = plt.subplots(len(metrics), len(noises), figsize=(5.5 * len(noises), 13), sharex=True, squeeze=False)
    groups = sorted({(m, c, s) for m, c, s in zip(df["model"], df["case"], df["strategy"])})
    color = {g: f"C{i}" for i, g in enumerate(groups)}
    for col, n in enumerate(noises):
        for (model, case, strategy), g in df[df["sensor_noise_scale"] == n].groupby(["model", "case", "strategy"]):
            g = g.sort_values("x")
            c = color[(model, case, strategy)]
            ok = g["success"].astype(bool)
            for row, metric in enumerate(metrics):
                ax = axes[row, col]
                ax.plot(
                    g["x"],
                    g[metric],
                    "-" if strategy == "coupled" else "--",
                    color=c,
                    label=f"{model} {case} {strategy}",
                )
                ax.plot(g["x"][ok], g[metric][ok], "o", color=c)
                ax.plot(g["x"][~ok], g[metric][~ok], "o", mfc="none", color=c)
        for row, (label, bound) in enumerate(metrics.values()):
            ax = axes[row, col]
            ax.axhline(bound, color="k", ls=":", lw=1)
            ax.set_ylabel(label)
            if row < 3 and (df.loc[df["sensor_noise_scale"] == n, list(metrics)[row]] > 0).any():
                ax.set_yscale("log")
            ax.grid(True, which="both", alpha=0.3)
        axes[0, col].set_title(f"sensor noise x{n:g}", fontsize=10)
        axes[-1, col].set_xticks(range(len(FRICTIONS) * len(WAVES)))
        axes[-1, col].set_xticklabels([f"mu {m:g}\nwaves {w}" for m in FRICTIONS for w in WAVES], fontsize=8)
    handles: dict[str, object] = {}
    for ax in axes.ravel():
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    axes[0, -1].legend(handles.values(), handles.keys(), fontsize=7)
    fig.suptitle(
        "The strategies under real sensing, with friction and waves (JONSWAP Hs 0.5 m, Tp 6 s; filled: success, "
        "open: failed; dotted: each criterion's bound)",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
