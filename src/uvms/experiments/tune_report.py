"""The report of ``uvms tune``: ``report.md`` and its figures, from :func:`uvms.experiments.tune.run_tune`."""

from __future__ import annotations

import math
from pathlib import Path

FIGURES = ("figures/history.png", "figures/importances.png", "figures/sensitivity.png")


def _num(x, fmt: str) -> str:
    return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, fmt)


def _label(cfg: dict) -> str:
    g = cfg.get("goal")
    bits = [f"goal {list(g)}" if g is not None else "goal (default)"]
    if "stiffness" in cfg:
        bits.append(f"Ke {cfg['stiffness']:g}")
    if "force_des" in cfg:
        bits.append(f"F_des {cfg['force_des']:g} N")
    if cfg.get("sensors", "off") != "off":
        bits.append(f"sensors {cfg['sensors']} (seed {cfg.get('sensor_seed', 0)})")
    return ", ".join(bits)


def _mean(recs) -> float:
    return sum(r["score"] for r in recs) / len(recs) if recs else float("nan")


def _verdict(r) -> str:
    if r["diverged"]:
        return "diverged: " + str(r.get("reason") or "")[:60]
    return "success" if not r["failed"] else "FAILED: " + str(r.get("reason") or "")[:80]


def _rows(which: str, scenarios: list[dict], res: dict) -> list[str]:
    lines = []
    for i, s in enumerate(scenarios):
        for who in ("paper", "tuned"):
            if res[who] is None:
                continue
            r = res[who][which][i]
            p2p = r["tangential_p2p_m"]
            lines.append(
                f"| {which} {i}: {_label(s)} | {who} | {_num(r['score'], '.4g')} | "
                f"{_num(r['position_grms_m'], '.4f')} | {_num(r['force_grms_n'], '.2f')} | "
                f"{_num(None if p2p is None else 100 * p2p, '.2f')} | {_num(r['force_ripple_n'], '.2f')} | "
                f"{_num(r['saturated_fraction'], '.3f')} | {_verdict(r)} |"
            )
    return lines


def _history(ax, trials, best_value):
    import numpy as np

    done = trials[trials["state"] == "COMPLETE"]
    pruned = trials[trials["state"] == "PRUNED"]
    ax.plot(done["number"], done["objective"], "o", color="C0", label="complete")
    if len(pruned):
        ax.plot(pruned["number"], pruned["objective"], "x", color="C3", label="pruned (running mean at the pruning)")
    if len(done):
        order = done.sort_values("number")
        ax.step(
            order["number"],
            np.minimum.accumulate(order["objective"].to_numpy(dtype=float)),
            where="post",
            color="C2",
            label="best so far",
        )
    ax.set_xlabel("trial")
    ax.set_ylabel("objective (mean over the training set)")
    vals = trials["objective"].dropna().to_numpy(dtype=float)
    if len(vals) and vals.min() > 0 and vals.max() / vals.min() > 30:
        ax.set_yscale("log")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)


def write_tune_report(out: str | Path, spec, res: dict, wall_s: float | None = None) -> list[Path]:
    """``out/report.md`` and ``out/figures/*.png`` of a study (``res``: :func:`run_tune`'s
    result). Returns the files written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from uvms.experiments.tune import scenario_configs

    out = Path(out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    trials, best = res["trials"], res["best"]
    files = []

    fig, ax = plt.subplots(figsize=(7, 4))
    _history(ax, trials, best.value if best is not None else None)
    ax.set_title(f"{spec.name}: optimisation history ({res['sampler']})")
    fig.tight_layout()
    fig.savefig(out / FIGURES[0], dpi=110)
    plt.close(fig)
    files.append(out / FIGURES[0])

    fig, ax = plt.subplots(figsize=(7, max(2.4, 0.8 + 0.45 * len(spec.gains))))
    imp = res["importances"]
    if imp is not None:
        names = list(imp)[::-1]
        ax.barh(names, [imp[n] for n in names], color="C0")
        ax.set_xlabel("importance (normalised)")
    else:
        ax.text(0.5, 0.5, res["importances_note"], ha="center", va="center", transform=ax.transAxes, fontsize=9)
        ax.set_axis_off()
    ax.set_title("gain importances")
    fig.tight_layout()
    fig.savefig(out / FIGURES[1], dpi=110)
    plt.close(fig)
    files.append(out / FIGURES[1])

    sens = res["sensitivity"]
    fig, ax = plt.subplots(figsize=(7, 4))
    if sens:
        for k, path in enumerate(dict.fromkeys(p["path"] for p in sens)):
            pts = [p for p in sens if p["path"] == path]
            xs = [p["value"] for p in pts]
            ys = [p["objective"] for p in pts]
            ax.plot(xs, ys, "-", color=f"C{k}", label=path)
            for p in pts:
                ax.plot(p["value"], p["objective"], "o" if p["failed"] == 0 else "x", color=f"C{k}", ms=7)
            centre = (
                next(p["value"] for p in pts if p["factor"] == 1.0) if any(p["factor"] == 1.0 for p in pts) else None
            )
            if centre is not None:
                ax.axvline(centre, color=f"C{k}", ls=":", lw=1)
            paper = res["paper_values"].get(path)
            if paper is not None:
                ax.axvline(paper, color=f"C{k}", ls="--", lw=1, alpha=0.6)
        ax.set_xscale("log")
        ax.set_xlabel(f"{spec.sensitivity.path} component (best: dotted; paper, when tuned: dashed)")
        ax.set_ylabel("objective (mean over the training set)")
        ax.set_title("sensitivity around the best trial (o: every run succeeded, x: some failed)")
        vals = [p["objective"] for p in sens]
        if min(vals) > 0 and max(vals) / min(vals) > 30:
            ax.set_yscale("log")
        ax.grid(True, alpha=0.3, which="both")
        ax.legend(fontsize=8)
    else:
        ax.text(
            0.5,
            0.5,
            "no sensitivity study (no complete trial, or sensitivity: null)",
            ha="center",
            va="center",
            transform=ax.transAxes,
        )
        ax.set_axis_off()
    fig.tight_layout()
    fig.savefig(out / FIGURES[2], dpi=110)
    plt.close(fig)
    files.append(out / FIGURES[2])

    md = _markdown(spec, res, wall_s, scenario_configs)
    (out / "report.md").write_text(md)
    files.append(out / "report.md")
    return files


def _markdown(spec, res, wall_s, scenario_configs) -> str:
    trials, best = res["trials"], res["best"]
    counts = trials["state"].value_counts().to_dict()
    w = spec.objective
    L = [f"# Gain tuning: {spec.name}", ""]
    L.append(
        f"Strategy **{spec.strategy}**, sampler **{res['sampler']}** (seed {spec.seed}), "
        f"{len(trials)} trials: {counts.get('COMPLETE', 0)} complete, {counts.get('PRUNED', 0)} pruned "
        f"(prune: {spec.prune}), {counts.get('FAIL', 0)} failed (interrupted)."
        + (f" This call ran {res['ran']} trials in {wall_s:.0f} s." if wall_s is not None else "")
    )
    L += [
        "",
        "Objective (minimised): the mean over the training scenarios of",
        "",
        f"    J_s = {w.position:g} position_GRMS/|goal| + {w.force:g} force_GRMS/F_des "
        f"+ {w.hold:g} max(0, max(p2p/1 cm, ripple/5% F_des) - 1) + {w.saturation:g} saturated_fraction "
        f"+ {w.failure:g} [failed]",
        "",
        f"capped at {w.divergence:g}, the score of a run that diverged or has no figures.",
        "",
    ]
    L += ["| gain | range | paper | best |", "|---|---|---|---|"]
    for p, r in spec.gains.items():
        bv = best.params[p] if best is not None else None
        L.append(
            f"| `{p}` | [{r.low:g}, {r.high:g}]{' log' if r.log else ''} | {_num(res['paper_values'][p], '.4g')} "
            f"| {_num(bv, '.4g')} |"
        )
    L.append("")
    if best is None:
        L += [
            "**No trial completed**: every trial was pruned or failed, so there are no tuned gains. "
            "The paper's gains are scored below; widen the ranges, or prune less (`prune: diverged`).",
            "",
        ]
    else:
        L += [
            f"Best: trial {best.number}, objective {best.value:.4g} (`best.yaml`: `uvms run --config best.yaml`).",
            "",
        ]
    L += [
        "## Paper gains against tuned gains",
        "",
        "Lower objective is better. p2p: the end-effector's tangential excursion over the last 30 s of "
        "contact (holding still: <= 1 cm); ripple: the normal force's peak-to-peak (<= 5% F_des).",
        "",
        "| scenario | gains | objective | position GRMS (m) | force GRMS (N) | p2p (cm) | ripple (N) | "
        "saturated | verdict |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for which in ("training", "held_out"):
        L += _rows(which, scenario_configs(spec, {}, which), res)
    L.append("")
    L += ["| set | paper | tuned | tuned better |", "|---|---|---|---|"]
    for which in ("training", "held_out"):
        if not getattr(spec, which):
            continue
        pm = _mean(res["paper"][which])
        tm = _mean(res["tuned"][which]) if res["tuned"] is not None else float("nan")
        ps = sum(not r["failed"] for r in res["paper"][which])
        ts = sum(not r["failed"] for r in res["tuned"][which]) if res["tuned"] is not None else 0
        n = len(res["paper"][which])
        better = "n/a" if res["tuned"] is None else ("yes" if tm < pm else "no")
        L.append(f"| {which} | {pm:.4g} ({ps}/{n} succeed) | {_num(tm, '.4g')} ({ts}/{n} succeed) | {better} |")
    if spec.held_out and res["tuned"] is not None:
        pm, tm = _mean(res["paper"]["held_out"]), _mean(res["tuned"]["held_out"])
        n = len(spec.held_out)
        ps = sum(not r["failed"] for r in res["paper"]["held_out"])
        ts = sum(not r["failed"] for r in res["tuned"]["held_out"])
        L += [
            "",
            f"On the held-out set the tuned gains score {tm:.4g} against the paper's {pm:.4g} "
            f"({'better' if tm < pm else 'not better'}; lower is better) and succeed in {ts} of {n} scenarios "
            f"against the paper's {ps}.",
        ]
    L += [
        "",
        "## Optimisation history",
        "",
        "![history](figures/history.png)",
        "",
        "## Gain importances",
        "",
        f"{res['importances_note']}.",
        "",
        "![importances](figures/importances.png)",
        "",
    ]
    if res["importances"] is not None:
        L += ["| gain | importance |", "|---|---|"] + [f"| `{p}` | {v:.3f} |" for p, v in res["importances"].items()]
        L.append("")
    L += ["## Sensitivity around the best", ""]
    if res["sensitivity"]:
        L += [
            f"Each component of `{spec.sensitivity.path}` scaled by the factors below around the best trial, "
            f"the other gains held; objective and failed runs over the training set.",
            "",
            "![sensitivity](figures/sensitivity.png)",
            "",
            "| component | factor | value | objective | failed runs |",
            "|---|---|---|---|---|",
        ]
        for p in res["sensitivity"]:
            L.append(
                f"| `{p['path']}` | {p['factor']:g} | {p['value']:.4g} | {p['objective']:.4g} | "
                f"{p['failed']}/{p['runs']} |"
            )
        L += ["", *_sensitivity_lines(res["sensitivity"])]
    else:
        L.append("None: no complete trial, or `sensitivity: null`.")
    L.append("")
    return "\n".join(L)


def _sensitivity_lines(sens: list[dict]) -> list[str]:
    """One sentence per component: the factors around the best that keep the objective within
    1.5 x its value there, and the worst objective beyond them."""
    out = []
    for path in dict.fromkeys(p["path"] for p in sens):
        pts = sorted((p for p in sens if p["path"] == path), key=lambda p: p["factor"])
        centre = next((p for p in pts if p["factor"] == 1.0), None)
        if centre is None:
            continue
        ok = [p for p in pts if p["objective"] <= 1.5 * centre["objective"]]
        i = pts.index(centre)
        lo = hi = i
        while lo > 0 and pts[lo - 1] in ok:
            lo -= 1
        while hi < len(pts) - 1 and pts[hi + 1] in ok:
            hi += 1
        beyond = pts[:lo] + pts[hi + 1 :]
        line = (
            f"`{path}`: the objective stays within 1.5 x its best ({centre['objective']:.4g}) for factors "
            f"{pts[lo]['factor']:g} to {pts[hi]['factor']:g} of the best value {centre['value']:.4g}"
        )
        if beyond:
            worst = max(beyond, key=lambda p: p["objective"])
            line += (
                f"; beyond, it reaches {worst['objective']:.4g} (factor {worst['factor']:g}, "
                f"{worst['failed']}/{worst['runs']} runs failed)."
            )
        else:
            line += " (every factor tried)."
        out.append(line)
    return out
