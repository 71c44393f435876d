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


def study_table(rows: list[dict]) -> pd.DataFrame:
    """One row per run of the study, the columns of COLUMNS (from the runs' summaries)."""
    df = pd.DataFrame(rows)
    for c in COLUMNS:
        if c not in df:
            df[c] = float("nan")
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

    from uvms.experiments.sweep import run_key, run_sweep

    out = Path(out)
    specs = sensing_configs() if specs is None else specs
    configs = [s["config"] for s in specs]
    run_sweep(
        configs,
        out / "sweep",
        runner="scenario",
        workers=workers,
        scheduler=scheduler,
        progress=progress,
        name="sensing",
        force=force,
    )
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for spec, cfg in zip(specs, configs):
        summ = json.loads((out / "sweep" / "runs" / run_key(cfg) / "summary.json").read_text())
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
    """Position GRMS, force GRMS and the true end-effector's tangential excursion (the hold-still
    metric, its 1 cm bound dashed) against the noise scale and the latency, one line per model,
    case and strategy; a failed run is an open marker."""
    with require("viz", "the sensing study's figure"):
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

    from uvms.scenario import CRITERIA

    metrics = {
        "position_grms_m": "position GRMS (m)",
        "force_grms_n": "force GRMS (N)",
        "tangential_p2p_m": "tangential excursion p2p (m)",
    }
    fig, axes = plt.subplots(len(metrics), 2, figsize=(11, 10.5), sharex="col")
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
            ax.set_yscale("log")
            ax.grid(True, which="both", alpha=0.3)
        axes[-1, col].set_xlabel(label)
        axes[2, col].axhline(CRITERIA.tangential_p2p_m, color="k", ls=":", lw=1)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(
        "The paper's strategies under real sensing (filled: success, open: failed; dotted: the 1 cm hold-still bound)",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
