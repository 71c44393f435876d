"""The report of ``uvms reproduce``: the paper's figures beside ours, Table 1, the findings (drawing only:
the runs and tables come from uvms.experiments.reproduce.run_experiments)."""

from __future__ import annotations

import base64
import html
import os
import re
from pathlib import Path

from uvms.experiments import reproduce as R
from uvms.extras import require
from uvms.model import DEFAULT_MODEL

with require("viz", "uvms.experiments.report"):
    import pandas as pd


def write_report(
    out: Path, runs: pd.DataFrame, t1: pd.DataFrame, md_table: str, finds: list[dict], quick: bool, wall: float
) -> dict:
    """The figures, ``report.md`` and ``report.html`` of the paper's experiments (their runs,
    Table 1 and findings from uvms.experiments.reproduce.run_experiments)."""
    out = Path(out)
    figs = _figures(out, runs, t1)
    md = _report_md(runs, t1, md_table, finds, figs, out, quick, wall)
    (out / "report.md").write_text(md)
    (out / "report.html").write_text(_to_html(md, out, _animations(out, runs)))
    return {"report_md": out / "report.md", "report_html": out / "report.html"}


def _ts(out: Path, runs: pd.DataFrame, experiment: str, strategy: str):
    r = runs[(runs.experiment == experiment) & (runs.strategy == strategy)]
    if r.empty:
        return None
    p = out / "sweep" / "runs" / r.iloc[0]["run_key"] / "timeseries.parquet"
    return pd.read_parquet(p) if p.exists() else None


def _figures(out: Path, runs: pd.DataFrame, t1: pd.DataFrame) -> list[Path]:
    from uvms.model import load_model
    from uvms.viz import plots

    model = load_model(DEFAULT_MODEL)
    base_meta = {
        "joint_names": list(model.joint_names),
        "joint_lower": model.lower.tolist(),
        "joint_upper": model.upper.tolist(),
        "force_des": 50.0,
    }
    cases = []

    def pair(exp, exp_coupled=None):
        dfs = {}
        for s in R.STRATEGIES:
            df = _ts(out, runs, exp if s == "decoupled" or exp_coupled is None else exp_coupled, s)
            if df is not None:
                dfs[s] = df
        return dfs

    flex = pair("flexible")
    if (runs.experiment == "table1").any():  # the flexible case lives in the Table 1 set
        flex = {}
        for s in R.STRATEGIES:
            r = runs[
                (runs.experiment == "table1")
                & (runs.strategy == s)
                & (runs.stiffness == 1e3)
                & (runs.goal_x == 4.0)
                & (runs.goal_y == 2.0)
                & (runs.goal_z == -3.0)
            ]
            if len(r):
                p = out / "sweep" / "runs" / r.iloc[0]["run_key"] / "timeseries.parquet"
                if p.exists():
                    flex[s] = pd.read_parquet(p)
    stiff = pair("stiff")
    meta_f = {**base_meta, "goal": list(R.FLEXIBLE["goal"]), "stiffness": R.FLEXIBLE["stiffness"], "strategy": "both"}
    meta_s = {**base_meta, "goal": list(R.STIFF["goal"]), "stiffness": R.STIFF["stiffness"], "strategy": "both"}
    if flex:
        cases += [
            dict(name="fig05_path_flexible", kind="path3d", dfs=flex, meta=meta_f),
            dict(name="fig06_07_tracking_flexible", kind="tracking", dfs=flex, meta=meta_f),
            dict(name="fig08_force_flexible", kind="force", dfs=flex, meta=meta_f),
        ]
    if stiff:
        cases += [
            dict(name="fig09_force_stiff", kind="force", dfs=stiff, meta=meta_s),
            dict(name="fig10_11_tracking_stiff", kind="tracking", dfs=stiff, meta=meta_s),
            dict(name="fig12_path_stiff", kind="path3d", dfs=stiff, meta=meta_s),
        ]
    thr = _ts(out, runs, "threshold", "decoupled")
    if thr is not None:
        dfs = {"decoupled, L = 0.4 m": thr}
        if "coupled" in stiff:
            dfs["coupled"] = stiff["coupled"]
        meta_t = {**meta_s, "threshold_m": 0.4}
        cases += [
            dict(name="fig13_joints_threshold", kind="joints", dfs=dfs, meta=meta_t),
            dict(name="fig14_errors_threshold", kind="errors", dfs=dfs, meta=meta_t),
        ]
    stiffest = pair("stiffest")
    if stiffest:
        meta_x = {
            **base_meta,
            "goal": list(R.STIFFEST["goal"]),
            "stiffness": R.STIFFEST["stiffness"],
            "strategy": "both",
        }
        cases.append(dict(name="fig_force_stiffest_5e5", kind="force", dfs=stiffest, meta=meta_x))
    fig_dir = out / "figures"
    paths = plots.save_paper_figures(cases, fig_dir) if cases else []
    study = (
        runs[
            (runs.experiment.isin(["threshold_sweep", "threshold"]))
            | ((runs.experiment == "stiff") & (runs.strategy == "decoupled"))
        ]
        .drop_duplicates("run_key")
        .copy()
    )
    if (runs.experiment == "threshold_sweep").any():
        study.loc[study["decomposition"] == "reachable", "threshold_m"] = float("nan")
        p = fig_dir / "threshold_study.png"
        plots.plot_threshold_study(study, path=p)
        paths.append(p)
    cap = R.force_capacity(runs)
    if len(cap):
        p = fig_dir / "force_capacity.png"
        plots.plot_force_capacity(cap, *R.capacity_limits(), case="goal (2, 0, -2) m, Ke = 1e5 N/m", path=p)
        paths.append(p)
    if len(t1):
        p = fig_dir / "table1.png"
        plots.plot_table1(t1, R.PAPER_TABLE1, path=p)
        paths.append(p)
    return list(paths)


def _report_md(runs, t1, md_table, finds, figs, out, quick, wall) -> str:
    n = len(runs)
    div = int(runs["diverged"].sum()) if "diverged" in runs else 0
    quick_note = " (quick set: the paper's two cases)" if quick else ""
    lines = (
        [
            "# uvms reproduction of Barbalata, Dunnigan & Petillot (2018)",
            "",
            "## What was run",
            "",
            f"Model `{DEFAULT_MODEL}` (the paper's UVMS, docs/model.md), physics RK4 at 1 ms, "
            f"controllers at 10 Hz with zero-order hold, estimated model with the default mismatch "
            f"(docs/scenario.md), F_des = 50 N (the paper's 100 N exceeds the vehicle's 78.5 N surge authority), "
            f"150 s per run. {n} runs{quick_note}, "
            f"{div} diverged. Wall time {wall:.0f} s.",
            "",
            "Goals: " + ", ".join(str(g) for g in R.GOALS) + " (the first two are the paper's).",
            "",
        ]
        + R.failure_lines(runs)
        + [
            "## Table 1",
            "",
            md_table,
            "",
            "## The paper's findings, checked",
            "",
            "| finding | holds here | evidence | test |",
            "|---|---|---|---|",
        ]
    )
    for f in finds:
        mark = {True: "yes", False: "**no**", None: "not run"}[f["holds"]]
        lines.append(f"| {f['text']} | {mark} | {f['evidence']} | {f['tolerance']} |")
    sens = R.sensitivity(runs)
    if len(sens):
        lines += [
            "",
            "## Gain sensitivity (stiff case)",
            "",
            "| strategy | gain | factor | position GRMS (m) | force GRMS (N) | steady force (N) | change |",
            "|---|---|---|---|---|---|---|",
        ]
        for _, r in sens.iterrows():
            lines.append(
                f"| {r['strategy']} | {r['gain']} | x{r['factor']:g} | {r['position_grms_m']:.4f} | "
                f"{r['force_grms_n']:.2f} | {r['steady_force_n']:.1f} | {100 * r['relative_change']:.0f}% |"
            )
    lines += [""] + R.force_capacity_lines(R.force_capacity(runs))
    lines += [
        "",
        "## Why our numbers differ",
        "",
        WHY,
        "",
        "## Runs",
        "",
        "| experiment | strategy | goal | Ke (N/m) | L (m) | contact at (s) | steady force (N) | position GRMS (m) | force GRMS (N) | max pitch (deg) | joints at limits |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for _, r in runs.iterrows():
        if r["experiment"] == "table1" and not (
            r["goal_x"] == 4.0 and r["goal_y"] == 2.0 or r["goal_x"] == 2.0 and r["goal_z"] == -2.0
        ):
            continue
        ct = (
            "-" if pd.isna(r.get("contact_time_s")) or r.get("contact_time_s") is None else f"{r['contact_time_s']:.1f}"
        )
        lines.append(
            f"| {r['experiment']} | {r['strategy']} | ({r['goal_x']:g}, {r['goal_y']:g}, {r['goal_z']:g}) | "
            f"{r['stiffness']:g} | {_L(r)} | {ct} | {r['steady_force_n']:.1f} | {r['position_grms_m']:.3f} | "
            f"{r['force_grms_n']:.2f} | {r['max_pitch_deg']:.1f} | {', '.join(r['joint_limit_hits']) or '-'} |"
        )
    lines += ["", "All runs are in `runs.csv`; Table 1 in `table1.csv`.", "", "## Figures", ""]
    for p in figs:
        rel = os.path.relpath(p, out)
        lines += [f"### {Path(p).stem}", "", f"![{Path(p).stem}]({rel})", ""]
    return "\n".join(lines) + "\n"


WHY = """\
* **Model.** The paper's Nessie model and HDT arm parameters are not published. Ours uses the
  lab's open Nessie model (mass, centres, quadratic damping, thrust limits) and an arm whose
  geometry, masses and joint limits are estimates (docs/model.md). Absolute errors depend on these.
* **Force.** F_des is 50 N, not 100 N: in steady contact the vehicle must react the whole force
  and its surge authority is 78.5 N. Relative force errors are relative to F_des; the paper's
  imply a normaliser of about 150 N (docs/scenario.md).
* **Force priority along the normal.** Our position loop yields along the contact normal once
  force control is on (docs/control.md); in the paper both integrators act there. This is why our
  steady force sits at F_des, and why our position error includes the object's deflection
  F_des / Ke along the normal.
* **Force error against stiffness.** The paper's force error grows with stiffness because of the
  overshoot at contact, which it attributes to the position loop's priority along the normal.
  With force priority and the F_des feed-forward our steady force is within 0.01 N of F_des at
  every stiffness, and the force GRMS is dominated by the ramp from 0 to F_des at the start of
  contact (1 s coupled, 3 s decoupled), which does not depend on the stiffness: the finding does
  not hold here, and the runs with the paper's position priority (`*_position_priority`) show
  the other side of the trade: the force is held off F_des instead.
* **Position error against stiffness.** Our position GRMS runs over the whole run against the
  reference, which ends on the object's surface; in contact the end-effector sits F_des / Ke
  inside the surface (5 cm at 1e3 N/m, 1 mm at 5e4), for the last ~90 s of the run. That
  deflection, not tracking, makes our position error depend on stiffness; before contact it does
  not (see the "before contact only" spread above). The paper's position error (0.10-0.13 m)
  is 3-10 times ours: its cycloid and its decoupled switch (a jump in the requested trajectory,
  its Fig. 6c) are not reproduced exactly; ours starts the arm's reference where the end-effector
  is at the switch, so no step is ever requested.
* **Coupled against decoupled in force.** Our coupled strategy has the lower force error at every
  stiffness, the softest included, because the decoupled strategy ramps its force reference over
  3 s against 1 s (the arm alone, pushed back with the vehicle, needs the slower rise to stay
  under its drives' speed limit) and the ramp dominates the force GRMS.
* **Thrusters.** The paper leaves the thruster model out as valid at low speed. With Nessie's
  thruster response (0.55 Hz low-pass after one sample, `*_thruster_lag` runs) the decoupled
  strategy, whose PILIM has no model to be wrong about, still holds the force; the coupled one,
  which linearises the vehicle's dynamics assuming its force is applied at once, loses the
  vehicle's attitude. The coupled strategy's advantage rests on that assumption.
* **Gain sensitivity.** The paper finds c2 the most sensitive gain: small changes gave
  oscillation and loss of stability, with its position integrators acting through the contact.
  Here, with force priority along the normal and anti-windup of the sliding-mode integrators, c2
  only shapes free-space tracking, and the coupled strategy is most sensitive to k and rho1
  (halving either lets the estimate's buoyancy error pull the end-effector off its reference by
  decimetres). The same table is a tuning hint: doubling k improves the coupled position error
  fourfold at this case; `uvms sweep` over `gains.smc.*` explores that further.
* **Contact times.** Both strategies touch the object at 55-65 s; the paper's decoupled UVMS
  touches at about 90 s, after settling its overshoot. Our PILIM feeds the reference velocity
  forward and brakes at the switch, so it hardly overshoots.
"""


def _L(r) -> str:
    if r.get("strategy") != "decoupled":
        return "-"
    if r.get("decomposition") == "reachable":
        return "reachable"
    return f"{r['threshold_m']:.2f}"


def _animations(out: Path, runs: pd.DataFrame) -> str:
    """3D views of the paper's two cases, both strategies, for report.html (uvms.viz.animate)."""
    from uvms.errors import UVMSError
    from uvms.viz import animate as A

    views = []
    for exp in ("flexible", "stiff"):
        for s in R.STRATEGIES:
            r = R.case_row(runs, exp, s)
            if r is None:
                continue
            try:
                model, kw = A.load_run(out / "sweep" / "runs" / r["run_key"])
            except UVMSError:  # a failed run without a time series has no view
                continue
            data = A.animation_data(model, autoplay=False, **kw)
            views.append(f"<div><h3>{exp} case, {s}</h3>{A.animation_fragment(data, f'anim-{exp}-{s}', '420px')}</div>")
    if not views:
        return ""
    return (
        "<h2>3D animation</h2><p>The paper's two cases (docs/animation.md): play, drag to orbit, scroll to "
        "zoom. <code>uvms animate DIR</code> writes the same view of any run as one file.</p>"
        + A.animation_scripts()
        + "<div style='display:grid;grid-template-columns:1fr 1fr;gap:10px'>"
        + "".join(views)
        + "</div>"
    )


def _to_html(md: str, out: Path, animations: str = "") -> str:
    """A small Markdown-to-HTML conversion with the figures embedded as base64 PNG, and the
    ``animations`` HTML before the figures."""
    body = []
    in_table = False
    for line in md.splitlines():
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            if all(re.fullmatch(r"-+", c) for c in cells):
                continue
            if not in_table:
                body.append("<table>")
                in_table = True
                body.append("<tr>" + "".join(f"<th>{_inline(c)}</th>" for c in cells) + "</tr>")
            else:
                body.append("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in cells) + "</tr>")
            continue
        if in_table:
            body.append("</table>")
            in_table = False
        m = re.match(r"!\[(.*)\]\((.*)\)", line)
        if m:
            data = base64.b64encode((out / m.group(2)).read_bytes()).decode()
            body.append(
                f'<img alt="{html.escape(m.group(1))}" src="data:image/png;base64,{data}" style="max-width:100%">'
            )
        elif line.startswith("#"):
            k = len(line) - len(line.lstrip("#"))
            if line == "## Figures" and animations:
                body.append(animations)
                animations = ""
            body.append(f"<h{k}>{_inline(line[k:].strip())}</h{k}>")
        elif line.startswith("* "):
            body.append(f"<li>{_inline(line[2:])}</li>")
        elif line.startswith("  ") and body and body[-1].startswith("<li>"):
            body[-1] = body[-1][:-5] + " " + _inline(line.strip()) + "</li>"
        elif line.strip():
            body.append(f"<p>{_inline(line)}</p>")
    if in_table:
        body.append("</table>")
    body.append(animations)
    css = (
        "body{font-family:sans-serif;max-width:1100px;margin:auto;padding:1em}table{border-collapse:collapse;"
        "font-size:90%}td,th{border:1px solid #ccc;padding:3px 6px}th{background:#eee}"
    )
    return f"<!doctype html><html><head><meta charset='utf-8'><title>uvms reproduction</title><style>{css}</style></head><body>{''.join(body)}</body></html>\n"


def _inline(s: str) -> str:
    s = html.escape(s)
    s = re.sub(r"\*\*(.+?)\*\*", r"<b>\1</b>", s)
    s = re.sub(r"`(.+?)`", r"<code>\1</code>", s)
    return s
