"""The paper's experiments (Sec. 4-5): Table 1, the figure cases and the threshold study.

Everything runs through :func:`uvms.experiments.sweep.run_sweep`, so runs are cached by the hash
of their configuration, resumable, and can go to a Dask cluster.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from uvms.extras import require

with require("studies", "uvms.experiments.reproduce"):
    import pandas as pd

from uvms.model import DEFAULT_MODEL

# The paper names two goals; the other eight are ours: spread over directions (ahead, above,
# below, port, starboard) and distances 3.0-5.4 m, all beyond the arm's 0.8 m reach, all ahead of
# the start (+x) so that the end-effector meets the object's face, whose normal is world x.
GOALS: list[tuple[float, float, float]] = [
    (4.0, 2.0, -3.0),  # paper, flexible case
    (2.0, 0.0, -2.0),  # paper, stiff case
    (3.0, 0.0, 0.0),
    (3.0, 1.0, -1.0),
    (2.5, -1.5, -1.0),
    (4.0, -1.0, -2.0),
    (3.5, 2.0, 0.5),
    (3.0, -1.0, 1.0),
    (5.0, 0.0, -1.0),
    (2.5, 1.0, 1.5),
]
TABLE1_STIFFNESS = [1e3, 5e3, 1e4, 5e4]
SENSITIVITY_GAINS = ["k", "c1", "c2", "rho1"]  # Appendix B's position gains, each x0.5 and x2
SENSITIVITY_FACTORS = [0.5, 2.0]
THRESHOLDS = [0.4, 0.5, 0.6, 0.7, 0.9, 1.0]  # with the default 0.8 m (the "stiff" run) and 0.4 m
STRATEGIES = ["decoupled", "coupled"]
FLEXIBLE: dict[str, Any] = dict(goal=(4.0, 2.0, -3.0), stiffness=1e3)
STIFF: dict[str, Any] = dict(goal=(2.0, 0.0, -2.0), stiffness=1e5)
STIFFEST: dict[str, Any] = dict(goal=(2.0, 0.0, -2.0), stiffness=5e5)
# F_des levels of the force-capacity study at the stiff case: up to the paper's 100 N
FORCE_LEVELS = [30.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0]
FORCE_LEVELS_QUICK = [50.0, 70.0, 90.0]

# Table 1 of the paper (docs/sources.md, The paper); relative errors in percent
PAPER_TABLE1 = pd.DataFrame(
    [
        ("decoupled", 1e3, 0.13, 4.6, 1.98, 1.32),
        ("decoupled", 5e3, 0.13, 4.6, 10.25, 6.68),
        ("decoupled", 1e4, 0.13, 4.6, 13.48, 8.66),
        ("decoupled", 5e4, 0.13, 4.6, 47.74, 31.8),
        ("coupled", 1e3, 0.10, 3.54, 2.80, 1.38),
        ("coupled", 5e3, 0.10, 3.54, 4.07, 2.71),
        ("coupled", 1e4, 0.10, 3.54, 8.89, 5.92),
        ("coupled", 5e4, 0.10, 3.54, 39.97, 26.64),
    ],
    columns=[
        "strategy",
        "stiffness",
        "position_grms_m",
        "relative_position_error",
        "force_grms_n",
        "relative_force_error",
    ],
)


def experiment_configs(quick: bool = False, base: dict | None = None) -> list[dict]:
    """The scenario configurations of ``uvms reproduce`` (``quick``: the two paper cases only).

    Each has an ``experiment`` tag outside the scenario keys, removed before running.
    """
    base = dict(base or {})
    runs: list[dict] = []

    def add(experiment, **kw):
        runs.append({"experiment": experiment, "config": {**base, **kw}})

    def paper_literal():
        # the paper's own arrangement along the contact normal: position and force both integrate
        for s in STRATEGIES:
            add("flexible_position_priority", strategy=s, normal_priority="position", **FLEXIBLE)
            add("stiff_position_priority", strategy=s, normal_priority="position", **STIFF)

    def force_capacity(levels):
        # the force each strategy holds still against F_des (the 50 N run is the "stiff" case's)
        for s in STRATEGIES:
            for f in levels:
                add("force_capacity", strategy=s, force_des=f, **STIFF)

    if quick:
        for s in STRATEGIES:
            add("flexible", strategy=s, **FLEXIBLE)
            add("stiff", strategy=s, **STIFF)
        paper_literal()
        force_capacity(FORCE_LEVELS_QUICK)
        return runs
    for s in STRATEGIES:
        for ke in TABLE1_STIFFNESS:
            for g in GOALS:
                add("table1", strategy=s, goal=g, stiffness=ke)
    for s in STRATEGIES:
        add("stiff", strategy=s, **STIFF)
        add("stiffest", strategy=s, **STIFFEST)
    add("threshold", strategy="decoupled", threshold=0.4, **STIFF)
    for L in THRESHOLDS:  # the threshold study, beyond Figs. 13-14: success against L
        add("threshold_sweep", strategy="decoupled", threshold=L, **STIFF)
    add("threshold_sweep", strategy="decoupled", decomposition="reachable", **STIFF)
    # the arm's reference after the switch as a joint-space cycloid to an IK solution (ours)
    add("flexible_joint_path", strategy="decoupled", arm_path="joint", **FLEXIBLE)
    add("stiff_joint_path", strategy="decoupled", arm_path="joint", **STIFF)
    from uvms.control.gains import SMCGains

    nominal = SMCGains()
    for s in STRATEGIES:  # gain sensitivity (paper Sec. 5: c2 is the most sensitive gain)
        for gain in SENSITIVITY_GAINS:
            for f in SENSITIVITY_FACTORS:
                val = [float(x) * f for x in getattr(nominal, gain)]
                add(f"sensitivity_{gain}_x{f:g}", strategy=s, gains={"smc": {gain: val}}, **STIFF)
    for s in STRATEGIES:  # the paper leaves the thrusters out (its Sec. 5): what they change
        add("flexible_thruster_lag", strategy=s, thruster_lag=True, **FLEXIBLE)
        add("stiff_thruster_lag", strategy=s, thruster_lag=True, **STIFF)
    paper_literal()
    force_capacity(FORCE_LEVELS)
    return runs


def table1(runs: pd.DataFrame) -> pd.DataFrame:
    """Our Table 1: per strategy and stiffness, the mean over goals of the per-run metrics.

    Relative errors are in percent, as in the paper. Runs that diverged are counted in ``runs``
    but not in the means."""
    rows = []
    t1 = runs[runs["experiment"] == "table1"]
    for s in STRATEGIES:
        for ke in sorted(t1["stiffness"].unique()):
            g = t1[(t1["strategy"] == s) & (t1["stiffness"] == ke)]
            ok = g[~g["diverged"].astype(bool)] if "diverged" in g else g
            rows.append(
                {
                    "strategy": s,
                    "stiffness": float(ke),
                    "position_grms_m": float(ok["position_grms_m"].mean()),
                    "relative_position_error": 100.0 * float(ok["relative_position_error"].mean()),
                    "force_grms_n": float(ok["force_grms_n"].mean()),
                    "relative_force_error": 100.0 * float(ok["relative_force_error"].mean()),
                    "runs": int(len(g)),
                    "contact_runs": int(g["contact"].astype(bool).sum()),
                }
            )
    return pd.DataFrame(rows)


def case_row(runs: pd.DataFrame, experiment: str, strategy: str):
    r = runs[(runs["experiment"] == experiment) & (runs["strategy"] == strategy)]
    if r.empty and experiment == "flexible":  # in the full set the flexible case is a Table 1 run
        g = FLEXIBLE["goal"]
        r = runs[
            (runs["experiment"] == "table1")
            & (runs["strategy"] == strategy)
            & (runs["stiffness"] == FLEXIBLE["stiffness"])
            & (runs["goal_x"] == g[0])
            & (runs["goal_y"] == g[1])
            & (runs["goal_z"] == g[2])
        ]
    return None if r.empty else r.iloc[0]


def findings(runs: pd.DataFrame) -> list[dict]:
    """The paper's findings, each checked on our runs: ``holds`` True/False/None (not run)."""
    out = []
    have_t1 = (runs["experiment"] == "table1").any()
    if have_t1:
        t = table1(runs)

        # 1. position error independent of stiffness
        def spread(col):
            res = {}
            t1 = runs[runs["experiment"] == "table1"]
            for s in STRATEGIES:
                p = t1[t1["strategy"] == s].groupby("stiffness")[col].mean().to_numpy()
                res[s] = float((p.max() - p.min()) / p.mean()) if len(p) and p.mean() > 0 else math.nan
            return res

        spreads, free = spread("position_grms_m"), spread("position_grms_free_m")
        holds = all(v <= 0.25 for v in spreads.values())
        out.append(
            dict(
                key="position_independent_of_stiffness",
                holds=holds,
                text="Position error is independent of the environment stiffness",
                evidence=", ".join(f"{s}: spread {100 * v:.0f}% of the mean" for s, v in spreads.items())
                + "; before contact only: "
                + ", ".join(f"{s} {100 * v:.0f}%" for s, v in free.items()),
                tolerance="max - min of the position GRMS over Ke within 25% of its mean",
            )
        )
        # 2. coupled better in position
        pc = t[t["strategy"] == "coupled"]["position_grms_m"].mean()
        pd_ = t[t["strategy"] == "decoupled"]["position_grms_m"].mean()
        out.append(
            dict(
                key="coupled_better_position",
                holds=bool(pc < pd_),
                text="The coupled strategy tracks position better",
                evidence=f"mean position GRMS coupled {pc:.3f} m, decoupled {pd_:.3f} m",
                tolerance="coupled < decoupled",
            )
        )
        # 3. force error grows with stiffness
        ev, ok = [], True
        for s in STRATEGIES:
            f = t[t["strategy"] == s].sort_values("stiffness")["force_grms_n"].to_numpy()
            ok &= bool(f[-1] > f[0])
            ev.append(f"{s}: {f[0]:.2f} N at {t['stiffness'].min():g} to {f[-1]:.2f} N at {t['stiffness'].max():g} N/m")
        out.append(
            dict(
                key="force_error_grows_with_stiffness",
                holds=ok,
                text="Force error grows with stiffness",
                evidence="; ".join(ev),
                tolerance="force GRMS at the stiffest Table 1 object > at the softest",
            )
        )
        # 4. coupled better in force except at the softest object
        ev, ok = [], True
        for ke in sorted(t["stiffness"].unique()):
            fc = float(t[(t.strategy == "coupled") & (t.stiffness == ke)]["force_grms_n"].iloc[0])
            fd = float(t[(t.strategy == "decoupled") & (t.stiffness == ke)]["force_grms_n"].iloc[0])
            want = fd <= fc if ke == min(t["stiffness"]) else fc < fd
            ok &= bool(want)
            ev.append(f"Ke {ke:g}: coupled {fc:.2f} N, decoupled {fd:.2f} N")
        out.append(
            dict(
                key="coupled_better_force_except_softest",
                holds=ok,
                text="The coupled strategy regulates force better, except on the softest object",
                evidence="; ".join(ev),
                tolerance="per stiffness, as stated",
            )
        )
    else:  # quick set: the two paper cases
        ev, ok = [], True
        for s in STRATEGIES:
            a, b = case_row(runs, "flexible", s), case_row(runs, "stiff", s)
            if a is None or b is None:
                ok = None
                continue
            ok = ok and bool(b["force_grms_n"] > a["force_grms_n"])
            ev.append(f"{s}: {a['force_grms_n']:.2f} N at 1e3, {b['force_grms_n']:.2f} N at 1e5 N/m")
        out.append(
            dict(
                key="force_error_grows_with_stiffness",
                holds=ok,
                text="Force error grows with stiffness",
                evidence="; ".join(ev),
                tolerance="force GRMS at Ke = 1e5 > at Ke = 1e3",
            )
        )
        ev, ok = [], True
        for exp in ("flexible", "stiff"):
            c, d = case_row(runs, exp, "coupled"), case_row(runs, exp, "decoupled")
            if c is None or d is None:
                continue
            ok = ok and bool(c["position_grms_m"] < d["position_grms_m"])
            ev.append(f"{exp}: coupled {c['position_grms_m']:.3f} m, decoupled {d['position_grms_m']:.3f} m")
        out.append(
            dict(
                key="coupled_better_position",
                holds=ok,
                text="The coupled strategy tracks position better",
                evidence="; ".join(ev),
                tolerance="coupled < decoupled in each case",
            )
        )
    ev, held, missed = [], [], []
    for exp in ("flexible", "stiff"):
        for s in STRATEGIES:
            a, b = case_row(runs, exp, s), case_row(runs, exp + "_position_priority", s)
            if a is None or b is None:
                continue
            fd = float(a["force_des"])
            held.append(abs(a["steady_force_n"] - fd) <= 0.05 * fd)
            missed.append(abs(b["steady_force_n"] - fd) > 0.05 * fd)
            ev.append(
                f"{exp} {s}: {a['steady_force_n']:.1f} N with force priority, "
                f"{b['steady_force_n']:.1f} N with the paper's position priority"
            )
    if ev:
        out.append(
            dict(
                key="force_priority_needed",
                holds=bool(all(held) and any(missed)),
                text="(ours) Along the contact normal the force must have priority for F_des to be "
                "reached; with the paper's arrangement the position integrators hold the force off",
                evidence="; ".join(ev),
                tolerance="steady force within 5% of F_des in every case with force priority, "
                "off by more than 5% in at least one with position priority",
            )
        )
    ev, ok = [], None
    for exp in ("flexible", "stiff"):
        for s in STRATEGIES:
            a, b = case_row(runs, exp, s), case_row(runs, exp + "_thruster_lag", s)
            if a is None or b is None:
                continue
            ok = True if ok is None else ok
            fd = float(a["force_des"])
            ok = ok and bool(abs(b["steady_force_n"] - fd) <= 0.05 * fd and b["max_pitch_deg"] <= 10.0)
            ev.append(
                f"{exp} {s}: steady force {b['steady_force_n']:.1f} N, max pitch {b['max_pitch_deg']:.0f} deg "
                f"(without lag: {a['steady_force_n']:.1f} N, {a['max_pitch_deg']:.0f} deg)"
            )
    if ev:
        out.append(
            dict(
                key="thruster_model_negligible",
                holds=ok,
                text="(paper, Sec. 5) Leaving the thruster model out is a valid simplification",
                evidence="; ".join(ev),
                tolerance="with a 0.55 Hz, one-sample-delay thruster response: steady force within 5% "
                "and pitch under 10 degrees, both strategies, both cases",
            )
        )
    sens = sensitivity(runs)
    if len(sens):
        worst = sens.groupby("gain")["relative_change"].max()
        top = str(worst.idxmax())
        out.append(
            dict(
                key="c2_most_sensitive",
                holds=bool(top == "c2"),
                text="(paper, Sec. 5) c2, the integral gain of the sliding surface, is the most sensitive gain",
                evidence="largest relative change of position or force GRMS when halved or doubled: "
                + ", ".join(f"{g} {100 * v:.0f}%" for g, v in worst.items()),
                tolerance="c2's is the largest, at the stiff case, both strategies",
            )
        )
    thr = case_row(runs, "threshold", "decoupled")
    ref = case_row(runs, "stiff", "decoupled")
    if thr is not None and ref is not None:
        holds = bool((not thr["contact"]) and len(thr["joint_limit_hits"]) > 0 and ref["contact"])
        out.append(
            dict(
                key="threshold_half_arm_fails",
                holds=holds,
                text="With L = half the arm's length the decoupled UVMS drives joints to their limits "
                "and never touches the object; the default L does",
                evidence=f"L = 0.4 m: contact {bool(thr['contact'])}, joints at limits "
                f"{list(thr['joint_limit_hits'])}; default L: contact {bool(ref['contact'])}",
                tolerance="exact (booleans)",
            )
        )
    return out


def force_capacity(runs: pd.DataFrame) -> pd.DataFrame:
    """The force-capacity study: per strategy and F_des, the force held (mean of the last 10 s),
    whether the run holds still (``success``), its excursion and ripple, and the feasible force."""
    cols = [
        "strategy",
        "force_des",
        "steady_force_n",
        "success",
        "tangential_p2p_m",
        "force_ripple_n",
        "max_feasible_force_n",
        "reason",
    ]
    r = runs[runs["experiment"] == "force_capacity"]
    if r.empty or "success" not in r:
        return pd.DataFrame(columns=cols)
    out = r[[c for c in cols if c in r]].copy()
    out["success"] = out["success"].fillna(False).astype(bool)
    return out.sort_values(["strategy", "force_des"]).reset_index(drop=True)


def capacity_limits(strategy: str = "coupled") -> tuple[float, float]:
    """(feasible force with the default reserve, physical maximum) at the stiff case's goal, N."""
    from uvms.model import load_model
    from uvms.scenario.feasibility import DEFAULT_RESERVE, feasible_force

    m = load_model(DEFAULT_MODEL)
    return (
        feasible_force(m, STIFF["goal"], strategy=strategy, reserve=DEFAULT_RESERVE).force_n,
        feasible_force(m, STIFF["goal"], strategy=strategy, reserve=0.0).force_n,
    )


def force_capacity_lines(table: pd.DataFrame) -> list[str]:
    """Markdown: the force-capacity figure's finding and the paper's 100 N."""
    if table.empty:
        return []
    feas, physical_n = capacity_limits()
    lines = [
        "## Which forces can be held (the paper's 100 N)",
        "",
        f"Both strategies at goal (2, 0, -2) m, Ke = 1e5 N/m, F_des from {table.force_des.min():g} to "
        f"{table.force_des.max():g} N (figures/force_capacity.png). The feasible force there is "
        f"**{feas:.1f} N** (`uvms feasible --goal 2 0 -2`: the vehicle, kept level by both strategies, must "
        f"react the whole push in surge; 10% of every actuator limit is kept in reserve)"
        + f", {physical_n:.1f} N with no reserve.",
        "",
    ]
    for s, g in table.groupby("strategy"):
        held = g[g["success"]]
        top = f"{held.force_des.max():g} N" if len(held) else "none"
        bad = g[~g["success"]]
        lines.append(
            f"* {s}: holds still up to {top}; "
            + ("; ".join(f"{r.force_des:g} N: {r.reason}" for r in bad.itertuples()) if len(bad) else "no failure")
            + "."
        )
    lines += [
        "",
        "The paper's F_des = 100 N is above the force a level Nessie can hold (its surge limit is "
        "78.5 N): neither strategy can push that hard without tilting the vehicle so that sway and heave "
        "add to the push (`uvms feasible --strategy free`: up to 117.7 N at 20 deg of tilt), which "
        "neither the paper's controllers nor ours do. Our runs use 50 N.",
        "",
    ]
    return lines


def failure_lines(runs: pd.DataFrame) -> list[str]:
    """Markdown lines flagging every run that failed or does not hold still (summary ``success``
    and ``reason``, uvms.scenario.hold_metrics)."""
    if "success" not in runs:
        return []
    ok = runs["success"].fillna(False).astype(bool)
    lines = ["## Runs that failed or do not hold still", ""]
    if ok.all():
        return lines + [
            f"None: all {len(runs)} runs reach contact, hold F_des and hold still over the last "
            "30 s (tangential excursion <= 1 cm p2p, force ripple <= 5% F_des).",
            "",
        ]
    lines += [
        f"**{int((~ok).sum())} of {len(runs)} runs** (criteria in docs/scenario.md):",
        "",
        "| experiment | strategy | goal | Ke (N/m) | F_des (N) | tangential p2p (cm) | ripple (N) | reason |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for _, r in runs[~ok].iterrows():
        lines.append(
            f"| {r['experiment']} | {r['strategy']} | ({r['goal_x']:g}, {r['goal_y']:g}, {r['goal_z']:g}) | "
            f"{r['stiffness']:g} | {r['force_des']:g} | {100 * r['tangential_p2p_m']:.1f} | "
            f"{r['force_ripple_n']:.1f} | {r['reason']} |"
        )
    return lines + [""]


def sensitivity(runs: pd.DataFrame) -> pd.DataFrame:
    """Relative change of the position and force GRMS when one position gain is halved or doubled,
    against the nominal stiff case, per strategy."""
    rows = []
    for s in STRATEGIES:
        base = case_row(runs, "stiff", s)
        if base is None:
            continue
        for g in SENSITIVITY_GAINS:
            for f in SENSITIVITY_FACTORS:
                r = case_row(runs, f"sensitivity_{g}_x{f:g}", s)
                if r is None:
                    continue
                bad = bool(r.get("diverged")) or not bool(r["contact"])
                dp = abs(r["position_grms_m"] - base["position_grms_m"]) / base["position_grms_m"]
                df_ = abs(r["force_grms_n"] - base["force_grms_n"]) / base["force_grms_n"]
                rows.append(
                    dict(
                        strategy=s,
                        gain=g,
                        factor=f,
                        position_grms_m=r["position_grms_m"],
                        force_grms_n=r["force_grms_n"],
                        steady_force_n=r["steady_force_n"],
                        contact=bool(r["contact"]),
                        relative_change=float("inf") if bad else float(max(dp, df_)),
                    )
                )
    return pd.DataFrame(rows)


def table1_markdown(ours: pd.DataFrame) -> str:
    """Our Table 1 beside the paper's, one row per metric as in the paper."""
    cols = [(s, ke) for s in STRATEGIES for ke in TABLE1_STIFFNESS]
    head = "| Metric | " + " | ".join(f"{s[:3]}. {ke:g}" for s, ke in cols) + " |"
    sep = "|---" * (len(cols) + 1) + "|"
    lines = [head, sep]
    metrics = [
        ("position_grms_m", "Position error (m)", "{:.3f}"),
        ("relative_position_error", "Relative position error (%)", "{:.2f}"),
        ("force_grms_n", "Force error (N)", "{:.2f}"),
        ("relative_force_error", "Relative force error (%)", "{:.2f}"),
    ]
    for key, label, fmt in metrics:
        for who, df in (("ours", ours), ("paper", PAPER_TABLE1)):
            vals = []
            for s, ke in cols:
                r = df[(df["strategy"] == s) & (np.isclose(df["stiffness"], ke))]
                vals.append(fmt.format(float(r[key].iloc[0])) if len(r) and not pd.isna(r[key].iloc[0]) else "-")
            lines.append(f"| {label}, {who} | " + " | ".join(vals) + " |")
    return "\n".join(lines) + "\n"


def run_experiments(
    out, workers=None, scheduler=None, quick: bool = False, progress: bool = True, force: bool = False
) -> dict:
    """Run the paper's experiments (one sweep of :func:`experiment_configs` into ``out/sweep``) and
    write their tables: ``runs.csv`` (a row per run), ``table1.csv``, ``table1.md`` and
    ``findings.json``. Returns ``dict(runs, table1, table1_md, findings)``; drawing them is
    uvms.experiments.report's (``uvms reproduce`` does both)."""
    import json
    from pathlib import Path

    from uvms.experiments.sweep import run_key, run_sweep

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    specs = experiment_configs(quick=quick)
    configs = [s["config"] for s in specs]
    run_sweep(
        configs,
        out / "sweep",
        runner="scenario",
        workers=workers,
        scheduler=scheduler,
        progress=progress,
        name="reproduce",
        force=force,
    )
    rows = []
    for spec, cfg in zip(specs, configs):
        key = run_key(cfg)
        summ = json.loads((out / "sweep" / "runs" / key / "summary.json").read_text())
        g = summ.get("goal") or list(cfg["goal"])
        rows.append(
            {
                **summ,
                "experiment": spec["experiment"],
                "goal_x": g[0],
                "goal_y": g[1],
                "goal_z": g[2],
                "threshold_m": summ.get("threshold_m", cfg.get("threshold")),
                "run_key": key,
                "strategy": cfg["strategy"],
                "stiffness": cfg["stiffness"],
                "decomposition": cfg.get("decomposition", "distance"),
                "normal_priority": cfg.get("normal_priority", "force"),
            }
        )
    runs = pd.DataFrame(rows)
    for col in ("contact", "diverged"):
        if col in runs:
            runs[col] = runs[col].fillna(False).astype(bool)
    if "joint_limit_hits" in runs:
        runs["joint_limit_hits"] = runs["joint_limit_hits"].apply(lambda v: v if isinstance(v, list) else [])
    runs_csv = runs.copy()
    runs_csv["joint_limit_hits"] = runs_csv["joint_limit_hits"].apply(lambda v: ";".join(v))
    runs_csv.drop(columns=["goal"], errors="ignore").to_csv(out / "runs.csv", index=False)

    t1 = (
        table1(runs)
        if (runs["experiment"] == "table1").any()
        else pd.DataFrame(
            columns=[
                "strategy",
                "stiffness",
                "position_grms_m",
                "relative_position_error",
                "force_grms_n",
                "relative_force_error",
                "runs",
                "contact_runs",
            ]
        )
    )
    t1.to_csv(out / "table1.csv", index=False)
    md_table = table1_markdown(t1) if len(t1) else "(Table 1 needs the full run: `uvms reproduce` without --quick)\n"
    (out / "table1.md").write_text(
        "# Table 1: ours beside the paper's\n\nRelative errors in %. Ours: mean over the ten goals.\n\n" + md_table
    )
    finds = findings(runs)
    (out / "findings.json").write_text(json.dumps(finds, indent=2, default=str))
    return {"runs": runs, "table1": t1, "table1_md": md_table, "findings": finds}


def run_sensing_study(
    out,
    workers=None,
    quick: bool = False,
    progress: bool = True,
    scheduler=None,
    force: bool = False,
    sea: bool = False,
):
    """``uvms reproduce --sensing``: the paper's strategies under real sensing
    (uvms.experiments.sensing_study; ``quick``: the default model's stiff case only), on ``scheduler`` (a
    Dask address) when given; with ``sea``, instead, the study with friction and waves into
    ``out/sea``. Returns the path of its Markdown tables (beside them: the runs as CSV and the figure)."""
    from pathlib import Path

    from uvms.experiments.sensing_study import run_sea_study, run_study, sea_configs, sensing_configs

    grid = sea_configs if sea else sensing_configs
    specs = grid(models=(DEFAULT_MODEL,), cases=("stiff",)) if quick else grid()
    if sea:
        run_sea_study(Path(out) / "sea", specs, workers=workers, progress=progress, scheduler=scheduler, force=force)
        return Path(out) / "sea" / "sea.md"
    run_study(out, specs, workers=workers, progress=progress, scheduler=scheduler, force=force)
    return Path(out) / "sensing.md"
