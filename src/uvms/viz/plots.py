"""Figures of simulation runs and of the paper reproduction (Barbalata et al. 2018).

Every function takes plain data, one :class:`pandas.DataFrame` per run with the columns of
:meth:`uvms.TimeSeries.to_pandas` (plus the optional controller columns ``ref_x, ref_y, ref_z,
f_n, f_des, force_active, phase``), and a small metadata dict; it returns a
:class:`matplotlib.figure.Figure` and, when ``path`` is given, also writes it as a PNG.
Nothing here depends on the controllers or the experiments: presentation depends on data only.

Metadata keys: ``strategy`` ("coupled" / "decoupled"), ``goal`` (3 floats, m), ``stiffness``
(N/m), ``force_des`` (N), ``joint_names``, ``joint_lower``, ``joint_upper`` (rad), and the
optional ``threshold_m`` (m) and ``label``. A missing required key raises :class:`ValueError`
naming it. A missing optional column only drops its trace.

The world frame is NED (z down). Time series show z as logged (axis label "z (m, down)");
3D paths flip the z axis so that up is up, and say so in the axis label.

Figures are drawn with the Agg canvas (no screen, no pyplot global state) and saved at
:data:`DPI` dots per inch.

Single runs: :func:`plot_path_3d`, :func:`plot_tracking`, :func:`plot_force`,
:func:`plot_joints`, :func:`plot_vehicle`, :func:`plot_errors`, :func:`save_run_figures`.
Strategy comparisons (the paper's paired figures): :func:`compare_path_3d`,
:func:`compare_tracking`, :func:`compare_force`, :func:`compare_joints`,
:func:`compare_errors`, :func:`save_paper_figures`. Table 1: :func:`plot_table1`.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import cast

import numpy as np

from uvms.extras import require

with require("viz", "uvms.viz.plots"):
    import matplotlib as mpl
    from cycler import cycler
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the "3d" projection)

from uvms.viz.outputs import RUN_FIGURE_NAMES

__all__ = [
    "DPI",
    "STYLE",
    "COLORS",
    "strategy_color",
    "plot_path_3d",
    "plot_tracking",
    "plot_force",
    "plot_joints",
    "plot_vehicle",
    "plot_errors",
    "save_run_figures",
    "RUN_FIGURES",
    "compare_path_3d",
    "compare_tracking",
    "compare_force",
    "compare_joints",
    "compare_errors",
    "save_paper_figures",
    "PAPER_KINDS",
    "plot_table1",
    "plot_threshold_study",
    "plot_force_capacity",
]

DPI = 120

COLORS = {
    "ee": "#1f77b4",  # measured end-effector
    "ref": "#222222",  # reference (dashed)
    "goal": "#2ca02c",
    "start": "#9467bd",
    "vehicle": "#8c8c8c",  # vehicle path (faint)
    "force": "#d62728",  # measured normal force
    "fdes": "#222222",  # desired force (dashed)
    "limit": "#555555",  # joint limits
    "contact": "#ffbb78",  # shaded contact period
    "phase": "#9467bd",  # decoupled phase switch
}

_STRATEGY_COLORS = {"decoupled": "#1f77b4", "coupled": "#d62728"}
_FALLBACK_COLORS = ["#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22"]

STYLE = {
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.labelsize": 9,
    "figure.titlesize": 11,
    "legend.fontsize": 8,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.6,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "lines.linewidth": 1.4,
    "legend.framealpha": 0.9,
    "legend.edgecolor": "#cccccc",
    "figure.dpi": DPI,
    "savefig.dpi": DPI,
    "savefig.facecolor": "white",
    "axes.prop_cycle": cycler(color=["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"]),
}

AXES = ("x", "y", "z")
_AXIS_LABEL = {"x": "x (m)", "y": "y (m)", "z": "z (m, down)"}
_AXIS_LABEL_FLIPPED = {"x": "x (m)", "y": "y (m)", "z": "z (m, down; axis flipped, up is up)"}
_SUB = "abcdefghijklmnopqrstuvwxyz"


# --------------------------------------------------------------------------- helpers
def _styled(fn: Callable) -> Callable:
    """Build (and save) the figure under :data:`STYLE`; ``path=`` saves a PNG at :data:`DPI`."""

    @functools.wraps(fn)
    def wrapper(*args, path: str | Path | None = None, **kwargs):
        with mpl.rc_context(STYLE):  # type: ignore[arg-type]  # (matplotlib's stubs: the keys as literals)
            fig = fn(*args, **kwargs)
            if path is not None:
                _save(fig, path)  # draws once, with the style active
            else:
                fig.draw_without_rendering()  # create ticks and texts while the style is active
        return fig

    return wrapper


def _figure(figsize: tuple[float, float]) -> Figure:
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI, format="png", facecolor="white")
    return path


def strategy_color(label: str, i: int = 0) -> str:
    """The colour of a strategy: decoupled blue, coupled red, anything else from a fallback cycle."""
    s = str(label).lower()
    if "decoupled" in s:
        return _STRATEGY_COLORS["decoupled"]
    if "coupled" in s:
        return _STRATEGY_COLORS["coupled"]
    return _FALLBACK_COLORS[i % len(_FALLBACK_COLORS)]


def _pretty_label(label: str) -> str:
    s = str(label)
    if s.lower() in _STRATEGY_COLORS:
        return f"{s.capitalize()} strategy"
    return s


_BASE_KEYS = ("strategy", "goal", "stiffness")
_COMPARE_KEYS = ("goal", "stiffness")
_JOINT_KEYS = ("joint_names", "joint_lower", "joint_upper")


def _check_meta(meta: Mapping, keys: Iterable[str]) -> dict:
    """Validate the metadata; a missing or malformed key raises ValueError naming it."""
    if not isinstance(meta, Mapping):
        raise ValueError(f"meta: expected a dict of run metadata, got {type(meta).__name__}")
    for k in keys:
        if k not in meta or meta[k] is None:
            raise ValueError(f"meta: missing required key {k!r}")
    m = dict(meta)
    if "goal" in m and m["goal"] is not None:
        try:
            g = np.asarray(m["goal"], dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ValueError(f"meta['goal']: expected 3 numbers (m), got {m['goal']!r}") from None
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise ValueError(f"meta['goal']: expected 3 finite numbers (m), got {m['goal']!r}")
        m["goal"] = g
    for k in ("stiffness", "force_des", "threshold_m"):
        if k in m and m[k] is not None:
            try:
                m[k] = float(m[k])
            except (TypeError, ValueError):
                raise ValueError(f"meta[{k!r}]: expected a number, got {m[k]!r}") from None
    if "strategy" in m and m["strategy"] is not None:
        m["strategy"] = str(m["strategy"])
    if all(k in m and m[k] is not None for k in _JOINT_KEYS):
        names = [str(n) for n in m["joint_names"]]
        lo = np.asarray(m["joint_lower"], dtype=float).reshape(-1)
        hi = np.asarray(m["joint_upper"], dtype=float).reshape(-1)
        if len(lo) != len(names):
            raise ValueError(f"meta['joint_lower']: expected {len(names)} values (one per joint), got {len(lo)}")
        if len(hi) != len(names):
            raise ValueError(f"meta['joint_upper']: expected {len(names)} values (one per joint), got {len(hi)}")
        m["joint_names"], m["joint_lower"], m["joint_upper"] = names, lo, hi
    return m


def _check_df(df, required: Sequence[str], what: str = "df"):
    if not hasattr(df, "columns"):
        raise ValueError(f"{what}: expected a pandas DataFrame, got {type(df).__name__}")
    if len(df) == 0:
        raise ValueError(f"{what}: the run has no samples")
    missing = [c for c in required if c not in df.columns]
    if missing:
        raise ValueError(f"{what}: missing required column(s) {', '.join(repr(c) for c in missing)}")


def _check_dfs(dfs, required: Sequence[str]) -> dict:
    if not isinstance(dfs, Mapping) or len(dfs) == 0:
        raise ValueError("dfs: expected a non-empty dict {label: DataFrame}")
    for label, df in dfs.items():
        _check_df(df, required, what=f"dfs[{label!r}]")
    return dict(dfs)


def _col(df, name: str) -> np.ndarray | None:
    if name not in df.columns:
        return None
    a = np.asarray(df[name], dtype=float)
    return None if not np.any(np.isfinite(a)) else a


def _fmt_num(x: float) -> str:
    return f"{x:.10g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.3g}"


def _fmt_sci(x: float) -> str:
    """1000 -> $10^{3}$, 50000 -> $5\\times10^{4}$, 1234 -> 1234 (mathtext)."""
    if x > 0 and math.isfinite(x):
        e = math.floor(math.log10(x) + 1e-12)
        mant = x / 10**e
        if e >= 3 and abs(mant - round(mant, 2)) < 1e-9:
            m = round(mant, 2)
            return rf"$10^{{{e}}}$" if m == 1 else rf"${m:g}\times10^{{{e}}}$"
    return _fmt_num(x)


def _goal_str(goal) -> str:
    """(4.0, 2.0, -3.0) m; up to 3 decimals, at least one."""

    def one(g):
        s = f"{g:.3f}".rstrip("0")
        return s + "0" if s.endswith(".") else s

    return "(" + ", ".join(one(float(g)) for g in goal) + ") m"


def _case_str(meta: dict, strategy: bool = True) -> str:
    bits = []
    if strategy and meta.get("strategy"):
        s = meta["strategy"]
        if meta.get("threshold_m") is not None and "decoupled" in s.lower():
            s += f" (threshold {meta['threshold_m']:g} m)"
        bits.append(_pretty_label(s) if s.lower() in _STRATEGY_COLORS else s)
    if meta.get("goal") is not None:
        bits.append(f"goal {_goal_str(meta['goal'])}")
    if meta.get("stiffness") is not None:
        bits.append(rf"$K_e$ = {_fmt_sci(meta['stiffness'])} N/m")
    if meta.get("force_des") is not None:
        bits.append(rf"$F_{{des}}$ = {meta['force_des']:g} N")
    s = ", ".join(bits)
    if meta.get("label"):
        s = f"{meta['label']}: {s}"
    return s


def _contact_mask(df) -> np.ndarray | None:
    """True where the end-effector is in contact: f_n > 0, else |(fx, fy, fz)| > 0."""
    fn = _contact_force(df)
    if fn is None:
        return None
    return np.nan_to_num(fn, nan=0.0) > 0.0


def _contact_force(df) -> np.ndarray | None:
    fn = _col(df, "f_n")
    if fn is not None:
        return fn
    fs = [_col(df, c) for c in ("fx", "fy", "fz")]
    if all(f is not None for f in fs):
        x2, y2, z2 = (np.nan_to_num(cast(np.ndarray, f)) ** 2 for f in fs)
        return np.sqrt(x2 + y2 + z2)  # (squares: 0 + x2 is x2, the sum's start changes nothing)
    return None


def _spans(t: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    """Intervals [t_start, t_end] of consecutive True samples (held until the next sample)."""
    if mask is None or not np.any(mask):
        return []
    m = np.concatenate([[False], mask.astype(bool), [False]])
    d = np.diff(m.astype(int))
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1)  # ends: index after last True
    out = []
    for s, e in zip(starts, ends):
        t0 = t[s]
        t1 = t[e] if e < len(t) else t[-1]
        out.append((float(t0), float(t1)))
    return out


def _shade_contact(ax, t, mask) -> bool:
    spans = _spans(t, mask)
    for t0, t1 in spans:
        ax.axvspan(t0, t1, color=COLORS["contact"], alpha=0.35, lw=0, zorder=0)
    return bool(spans)


def _first_contact(t, mask) -> float | None:
    if mask is None or not np.any(mask):
        return None
    return float(t[int(np.argmax(mask))])


def _phase_switches(df) -> list[float]:
    """Times at which the decoupled phase goes from 0 (vehicle moves) to 1 (arm moves)."""
    ph = _col(df, "phase")
    if ph is None:
        return []
    t = np.asarray(df["t"], dtype=float)
    ph = np.nan_to_num(ph, nan=-1.0)
    idx = np.flatnonzero((ph[:-1] == 0) & (ph[1:] == 1)) + 1
    return [float(t[i]) for i in idx]


def _mark_phase(ax, times) -> bool:
    for ts in times:
        ax.axvline(ts, color=COLORS["phase"], ls=":", lw=1.1, zorder=1)
    return bool(times)


def _fig_legend(fig, handles, ncols=None):
    handles = [h for h in handles if h is not None]
    if not handles:
        return
    fig.legend(handles=handles, loc="outside lower center", ncols=ncols or min(len(handles), 6), frameon=False)


def _h_line(color, ls="-", label="", lw=1.4, marker=None, **kw):
    return Line2D([], [], color=color, ls=ls, lw=lw, marker=marker, label=label, **kw)


def _h_contact():
    return Patch(facecolor=COLORS["contact"], alpha=0.6, lw=0, label=r"contact ($f_n$ > 0)")


def _no_data(ax, text):
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", color="#888888", fontsize=8)


def _time_limits(axes, dfs) -> None:
    """A tight time axis spanning all runs."""
    ts = [np.asarray(df["t"], dtype=float) for df in dfs]
    t0 = min(float(np.nanmin(t)) for t in ts)
    t1 = max(float(np.nanmax(t)) for t in ts)
    if np.isfinite(t0) and np.isfinite(t1) and t1 > t0:
        for ax in axes:
            ax.set_xlim(t0, t1)


def _joint_title(i: int, name: str) -> str:
    return f"Joint {i + 1} ({name.replace('_', ' ')})"


# --------------------------------------------------------------------------- 3D paths
def _path_points(df, meta) -> np.ndarray:
    pts = [np.column_stack([df[f"ee_{a}"] for a in AXES])]
    ref = [_col(df, f"ref_{a}") for a in AXES]
    if all(r is not None for r in ref):
        pts.append(np.column_stack(cast(list[np.ndarray], ref)))
    if all(a in df.columns for a in AXES):
        pts.append(np.column_stack([df[a] for a in AXES]))
    if meta.get("goal") is not None:
        pts.append(np.asarray(meta["goal"], dtype=float)[None, :])
    P = np.vstack(pts).astype(float)
    return P[np.all(np.isfinite(P), axis=1)]


def _cube_limits(P: np.ndarray, min_half: float = 0.25):
    lo, hi = P.min(axis=0), P.max(axis=0)
    c = 0.5 * (lo + hi)
    h = max(0.5 * float(np.max(hi - lo)) * 1.08, min_half)
    return [(ci - h, ci + h) for ci in c]


def _draw_path_3d(ax, df, meta, limits, color, invert_z=True, show_vehicle=True):
    handles = []
    ee = np.column_stack([np.asarray(df[f"ee_{a}"], dtype=float) for a in AXES])
    if show_vehicle and all(a in df.columns for a in AXES):
        veh = np.column_stack([np.asarray(df[a], dtype=float) for a in AXES])
        ax.plot(*veh.T, color=COLORS["vehicle"], lw=1.0, alpha=0.45)
        handles.append(_h_line(COLORS["vehicle"], lw=1.0, alpha=0.45, label="vehicle path"))
    ax.computed_zorder = False  # draw in call order: the dashed reference stays visible on the path
    ax.plot(*ee.T, color=color, lw=1.8)
    handles.append(_h_line(color, lw=1.8, label="end-effector"))
    ref = [_col(df, f"ref_{a}") for a in AXES]
    if all(r is not None for r in ref):
        ax.plot(*ref, color=COLORS["ref"], ls="--", lw=1.0)
        handles.insert(-1, _h_line(COLORS["ref"], "--", lw=1.0, label="reference"))
    ax.scatter(*ee[0], color=COLORS["start"], marker="o", s=30, depthshade=False, zorder=5)
    handles.append(_h_line(COLORS["start"], "", marker="o", label="start"))
    if meta.get("goal") is not None:
        g = meta["goal"]
        ax.scatter(*g, color=COLORS["goal"], marker="*", s=120, depthshade=False, zorder=6)
        handles.append(_h_line(COLORS["goal"], "", marker="*", markersize=10, label="goal"))
    (xl, yl, zl) = limits
    ax.set_xlim(*xl)
    ax.set_ylim(*yl)
    ax.set_zlim(*(zl[::-1] if invert_z else zl))
    ax.set_box_aspect((1, 1, 1))
    labels = _AXIS_LABEL_FLIPPED if invert_z else _AXIS_LABEL
    ax.set_xlabel(labels["x"], labelpad=2)
    ax.set_ylabel(labels["y"], labelpad=2)
    ax.set_zlabel(labels["z"], labelpad=4)
    ax.tick_params(labelsize=7, pad=0)
    ax.view_init(elev=22, azim=-60)
    return handles


@_styled
def plot_path_3d(df, meta, *, invert_z: bool = True, show_vehicle: bool = True) -> Figure:
    """End-effector 3D path (solid), reference (dashed), start and goal markers, vehicle path
    (faint). Equal scaling on the three axes; the NED z axis is flipped so up is up."""
    m = _check_meta(meta, _BASE_KEYS)
    _check_df(df, ["t", "ee_x", "ee_y", "ee_z"])
    fig = _figure((6.4, 5.6))
    ax = fig.add_subplot(projection="3d")
    lim = _cube_limits(_path_points(df, m))
    handles = _draw_path_3d(ax, df, m, lim, COLORS["ee"], invert_z, show_vehicle)
    _fig_legend(fig, handles)
    fig.suptitle(f"End-effector 3D path\n{_case_str(m)}")
    return fig


@_styled
def compare_path_3d(dfs, meta, *, invert_z: bool = True, show_vehicle: bool = True) -> Figure:
    """Side-by-side 3D end-effector paths, one per strategy (paper Figs. 5 and 12), on the same
    axis limits."""
    m = _check_meta(meta, _COMPARE_KEYS)
    dfs = _check_dfs(dfs, ["t", "ee_x", "ee_y", "ee_z"])
    n = len(dfs)
    fig = _figure((5.0 * n + 0.6, 5.4))
    lim = _cube_limits(np.vstack([_path_points(df, m) for df in dfs.values()]))
    handles: list = []
    for i, (label, df) in enumerate(dfs.items()):
        ax = fig.add_subplot(1, n, i + 1, projection="3d")
        h = _draw_path_3d(ax, df, m, lim, strategy_color(label, i), invert_z, show_vehicle)
        ax.set_title(f"({_SUB[i]}) {_pretty_label(label)}")
        handles = h if len(h) > len(handles) else handles
    # the end-effector entry in neutral colour: each panel has its own strategy colour
    handles = [(_h_line("#444444", label="end-effector") if h.get_label() == "end-effector" else h) for h in handles]
    _fig_legend(fig, handles)
    fig.suptitle(f"End-effector 3D position\n{_case_str(m, strategy=False)}")
    return fig


# --------------------------------------------------------------------------- tracking
def _draw_tracking(axs, df, meta, color, show_goal=True):
    """Rows x, y, z: measured ee vs reference; contact shading; decoupled phase switches."""
    t = np.asarray(df["t"], dtype=float)
    mask = _contact_mask(df)
    phases = _phase_switches(df)
    have = {"ref": False, "contact": False, "phase": False, "goal": False}
    for k, a in enumerate(AXES):
        ax = axs[k]
        have["contact"] |= _shade_contact(ax, t, mask)
        have["phase"] |= _mark_phase(ax, phases)
        if show_goal and meta.get("goal") is not None:
            ax.axhline(meta["goal"][k], color=COLORS["goal"], ls=":", lw=1.0, zorder=1)
            have["goal"] = True
        ref = _col(df, f"ref_{a}")
        if ref is not None:
            ax.plot(t, ref, color=COLORS["ref"], ls="--", lw=1.2, zorder=3)
            have["ref"] = True
        ax.plot(t, np.asarray(df[f"ee_{a}"], dtype=float), color=color, zorder=2)
        ax.set_ylabel(_AXIS_LABEL[a])
    axs[-1].set_xlabel("t (s)")
    return have


def _tracking_handles(have, ee_color, ee_label="end-effector"):
    hs = [_h_line(ee_color, label=ee_label)]
    if have["ref"]:
        hs.append(_h_line(COLORS["ref"], "--", lw=1.2, label="reference"))
    if have["goal"]:
        hs.append(_h_line(COLORS["goal"], ":", lw=1.0, label="goal"))
    if have["contact"]:
        hs.append(_h_contact())
    if have["phase"]:
        hs.append(_h_line(COLORS["phase"], ":", lw=1.1, label="arm phase starts"))
    return hs


@_styled
def plot_tracking(df, meta, *, show_goal: bool = True) -> Figure:
    """Three stacked panels x, y, z of the end-effector against its reference, with the contact
    period (f_n > 0) shaded (paper Figs. 6, 7, 10, 11)."""
    m = _check_meta(meta, _BASE_KEYS)
    _check_df(df, ["t", "ee_x", "ee_y", "ee_z"])
    fig = _figure((7.0, 6.4))
    axs = fig.subplots(3, 1, sharex=True)
    have = _draw_tracking(axs, df, m, COLORS["ee"], show_goal)
    for k, a in enumerate(AXES):
        axs[k].set_title(f"({_SUB[k]}) {a}-position", loc="left")
    _time_limits(axs, [df])
    _fig_legend(fig, _tracking_handles(have, COLORS["ee"]))
    fig.suptitle(f"End-effector position tracking\n{_case_str(m)}")
    return fig


@_styled
def compare_tracking(dfs, meta, *, show_goal: bool = True) -> Figure:
    """Rows x, y, z; one column per strategy (paper Figs. 6/7 and 10/11 side by side)."""
    m = _check_meta(meta, _COMPARE_KEYS)
    dfs = _check_dfs(dfs, ["t", "ee_x", "ee_y", "ee_z"])
    n = len(dfs)
    fig = _figure((4.2 * n + 0.8, 6.6))
    axs = fig.subplots(3, n, sharex=True, sharey="row", squeeze=False)
    have = {"ref": False, "contact": False, "phase": False, "goal": False}
    ee_handles = []
    for j, (label, df) in enumerate(dfs.items()):
        c = strategy_color(label, j)
        h = _draw_tracking(axs[:, j], df, m, c, show_goal)
        have = {k: have[k] or h[k] for k in have}
        ee_handles.append(_h_line(c, label=f"end-effector, {label}"))
        for k, a in enumerate(AXES):
            axs[k, j].set_title(f"({_SUB[k]}) {a}-position, {label}", loc="left")
            if j > 0:
                axs[k, j].set_ylabel("")
    _time_limits(axs.ravel(), dfs.values())
    hs = ee_handles + _tracking_handles(have, "#000000")[1:]
    _fig_legend(fig, hs)
    fig.suptitle(f"End-effector position tracking\n{_case_str(m, strategy=False)}")
    return fig


# --------------------------------------------------------------------------- force
def _draw_force(ax, df, meta, color):
    t = np.asarray(df["t"], dtype=float)
    fn = _contact_force(df)
    mask = _contact_mask(df)
    hs = []
    if meta.get("force_des") is not None:
        ax.axhline(meta["force_des"], color=COLORS["goal"], ls=":", lw=1.0, zorder=1)
        hs.append(_h_line(COLORS["goal"], ":", lw=1.0, label=rf"$F_{{des}}$ = {meta['force_des']:g} N"))
    fdes = _col(df, "f_des")
    if fdes is not None:
        ax.plot(t, fdes, color=COLORS["fdes"], ls="--", lw=1.2, zorder=3, drawstyle="steps-post")
        hs.append(_h_line(COLORS["fdes"], "--", lw=1.2, label=r"desired force $f_{des}$"))
    if fn is not None:
        ax.plot(t, fn, color=color, zorder=2)
        src = "$f_n$" if _col(df, "f_n") is not None else r"$|f|$"
        hs.insert(0, _h_line(color, label=f"measured normal force {src}"))
    else:
        _no_data(ax, "no contact force logged")
        top = meta.get("force_des") or 1.0
        ax.set_ylim(0.0, 1.25 * abs(top))
    tc = _first_contact(t, mask)
    if tc is not None:
        ax.axvline(tc, color=COLORS["start"], ls="-.", lw=1.0, zorder=1)
        ax.plot([tc], [0.0], marker="v", color=COLORS["start"], ms=7, zorder=4, clip_on=False)
        hs.append(_h_line(COLORS["start"], "-.", lw=1.0, marker="v", label=f"contact starts (t = {tc:.1f} s)"))
    ax.set_ylabel("force (N)")
    ax.set_xlabel("t (s)")
    if t[-1] > t[0]:
        ax.set_xlim(t[0], t[-1])
    return hs, tc


@_styled
def plot_force(df, meta) -> Figure:
    """Measured normal contact force f_n against the desired force f_des, the F_des level and a
    marker at the start of contact (paper Figs. 8, 9)."""
    m = _check_meta(meta, _BASE_KEYS + ("force_des",))
    _check_df(df, ["t"])
    fig = _figure((7.0, 3.8))
    ax = fig.subplots()
    hs, _ = _draw_force(ax, df, m, COLORS["force"])
    _fig_legend(fig, hs, ncols=min(len(hs), 4))
    fig.suptitle(f"Interaction with the environment\n{_case_str(m)}")
    return fig


@_styled
def compare_force(dfs, meta) -> Figure:
    """Contact force, one panel per strategy, shared force axis (paper Figs. 8 and 9)."""
    m = _check_meta(meta, _COMPARE_KEYS + ("force_des",))
    dfs = _check_dfs(dfs, ["t"])
    n = len(dfs)
    fig = _figure((4.6 * n + 0.6, 4.0))
    axs = fig.subplots(1, n, sharey=True, squeeze=False)[0]
    legend: dict[str, Line2D] = {}
    for j, (label, df) in enumerate(dfs.items()):
        c = strategy_color(label, j)
        hs, tc = _draw_force(axs[j], df, m, c)
        when = f", contact at t = {tc:.1f} s" if tc is not None else ", no contact"
        axs[j].set_title(f"({_SUB[j]}) {_pretty_label(label)}{when}", loc="left")
        if j > 0:
            axs[j].set_ylabel("")
        for h in hs:
            lab = h.get_label()
            if lab.startswith("measured"):
                h.set_label(f"{lab}, {label}")
            elif lab.startswith("contact starts"):
                h.set_label("contact starts")
            legend.setdefault(h.get_label(), h)
    hs = sorted(legend.values(), key=lambda h: not h.get_label().startswith("measured"))
    _fig_legend(fig, hs, ncols=min(len(hs), 4))
    fig.suptitle(f"Interaction with the environment\n{_case_str(m, strategy=False)}")
    return fig


# --------------------------------------------------------------------------- joints
def _joint_grid(fig, n):
    ncols = 2 if n > 1 else 1
    nrows = int(math.ceil(n / ncols))
    axs = fig.subplots(nrows, ncols, sharex=True, squeeze=False).ravel()
    for ax in axs[n:]:
        fig.delaxes(ax)
    return list(axs[:n]), ncols


def _draw_limits(ax, lo, hi) -> bool:
    drew = False
    for v in (lo, hi):
        if np.isfinite(v):
            ax.axhline(v, color=COLORS["limit"], ls="--", lw=1.0, zorder=1)
            drew = True
    return drew


def _joints_figure(dfs: dict, m: dict, title: str) -> Figure:
    names, lo, hi = m["joint_names"], m["joint_lower"], m["joint_upper"]
    n = len(names)
    fig = _figure((8.0, 2.0 * int(math.ceil(n / 2)) + 1.2))
    axs, ncols = _joint_grid(fig, n)
    limits = False
    handles = []
    for j, label in enumerate(dfs):
        c = strategy_color(label, j) if len(dfs) > 1 or label in _STRATEGY_COLORS else COLORS["ee"]
        handles.append(_h_line(c, label=str(label)))
    for i, name in enumerate(names):
        ax = axs[i]
        limits |= _draw_limits(ax, lo[i], hi[i])
        plotted = False
        for j, df in enumerate(dfs.values()):
            qv = _col(df, f"q_{name}")
            if qv is None:
                continue
            ax.plot(np.asarray(df["t"], dtype=float), qv, color=handles[j].get_color(), zorder=2)
            plotted = True
        if not plotted:
            _no_data(ax, f"q_{name} not logged")
        ax.set_title(f"({_SUB[i]}) {_joint_title(i, name)}", loc="left")
        if i % ncols == 0:
            ax.set_ylabel("angle (rad)")
        if i >= n - ncols:
            ax.set_xlabel("t (s)")
            ax.xaxis.set_tick_params(labelbottom=True)
    _time_limits(axs, dfs.values())
    if limits:
        handles.append(_h_line(COLORS["limit"], "--", lw=1.0, label="joint limits"))
    _fig_legend(fig, handles)
    fig.suptitle(title)
    return fig


@_styled
def plot_joints(df, meta) -> Figure:
    """One panel per joint: angle against its lower/upper limits (paper Fig. 13)."""
    m = _check_meta(meta, _BASE_KEYS + _JOINT_KEYS)
    _check_df(df, ["t"])
    return _joints_figure({m["strategy"]: df}, m, f"Joint positions\n{_case_str(m)}")


@_styled
def compare_joints(dfs, meta) -> Figure:
    """One panel per joint with both strategies overlaid and the joint limits (paper Fig. 13)."""
    m = _check_meta(meta, _COMPARE_KEYS + _JOINT_KEYS)
    dfs = _check_dfs(dfs, ["t"])
    return _joints_figure(dfs, m, f"Joint positions\n{_case_str(m, strategy=False)}")


# --------------------------------------------------------------------------- vehicle
@_styled
def plot_vehicle(df, meta) -> Figure:
    """Vehicle position x, y, z (m, NED) and attitude roll, pitch, yaw (deg)."""
    m = _check_meta(meta, _BASE_KEYS)
    _check_df(df, ["t"])
    fig = _figure((8.0, 5.8))
    axs = fig.subplots(3, 2, sharex=True)
    t = np.asarray(df["t"], dtype=float)
    mask = _contact_mask(df)
    phases = _phase_switches(df)
    contact = phase = False
    labels = [
        ("x", "x (m)"),
        ("roll", "roll (deg)"),
        ("y", "y (m)"),
        ("pitch", "pitch (deg)"),
        ("z", "z (m, down)"),
        ("yaw", "yaw (deg)"),
    ]
    for k, (c, lab) in enumerate(labels):
        ax = axs.ravel()[k]
        contact |= _shade_contact(ax, t, mask)
        phase |= _mark_phase(ax, phases)
        v = _col(df, c)
        if v is None:
            _no_data(ax, f"{c} not logged")
        else:
            if c in ("roll", "pitch", "yaw"):
                v = np.degrees(v)
            ax.plot(t, v, color=COLORS["ee"] if k % 2 == 0 else "#ff7f0e")
        ax.set_ylabel(lab)
        ax.set_title(f"({_SUB[k]}) vehicle {c}", loc="left")
    for ax in axs[-1]:
        ax.set_xlabel("t (s)")
    _time_limits(axs.ravel(), [df])
    hs = [_h_line(COLORS["ee"], label="position (NED)"), _h_line("#ff7f0e", label="attitude (ZYX Euler)")]
    if contact:
        hs.append(_h_contact())
    if phase:
        hs.append(_h_line(COLORS["phase"], ":", lw=1.1, label="arm phase starts"))
    _fig_legend(fig, hs)
    fig.suptitle(f"Vehicle motion\n{_case_str(m)}")
    return fig


# --------------------------------------------------------------------------- errors
def _errors_figure(dfs: dict, m: dict, title: str) -> Figure:
    fig = _figure((7.0, 6.0))
    axs = fig.subplots(3, 1, sharex=True)
    handles = []
    contact = False
    for j, (label, df) in enumerate(dfs.items()):
        c = strategy_color(label, j) if len(dfs) > 1 or label in _STRATEGY_COLORS else COLORS["ee"]
        t = np.asarray(df["t"], dtype=float)
        got = False
        for k, a in enumerate(AXES):
            ref = _col(df, f"ref_{a}")
            if ref is None:
                continue
            axs[k].plot(t, ref - np.asarray(df[f"ee_{a}"], dtype=float), color=c, zorder=2)
            got = True
        if len(dfs) == 1:
            for ax in axs:
                contact |= _shade_contact(ax, t, _contact_mask(df))
        if got:
            handles.append(_h_line(c, label=str(label)))
    for k, a in enumerate(AXES):
        ax = axs[k]
        ax.axhline(0.0, color="#444444", lw=0.8, zorder=1)
        ax.set_ylabel(rf"$e_{a}$ (m)")
        ax.set_title(f"({_SUB[k]}) {a}-axis error " + r"($p_{ref} - p_{ee}$)", loc="left")
        if not handles:
            _no_data(ax, "no reference (ref_x, ref_y, ref_z) logged")
    axs[-1].set_xlabel("t (s)")
    _time_limits(axs, dfs.values())
    if contact:
        handles.append(_h_contact())
    _fig_legend(fig, handles)
    fig.suptitle(title)
    return fig


@_styled
def plot_errors(df, meta) -> Figure:
    """End-effector position error ref - ee per axis (paper Fig. 14)."""
    m = _check_meta(meta, _BASE_KEYS)
    _check_df(df, ["t", "ee_x", "ee_y", "ee_z"])
    return _errors_figure({m["strategy"]: df}, m, f"End-effector position errors\n{_case_str(m)}")


@_styled
def compare_errors(dfs, meta) -> Figure:
    """x, y, z end-effector errors with the strategies overlaid (paper Fig. 14)."""
    m = _check_meta(meta, _COMPARE_KEYS)
    dfs = _check_dfs(dfs, ["t", "ee_x", "ee_y", "ee_z"])
    return _errors_figure(dfs, m, f"End-effector position errors\n{_case_str(m, strategy=False)}")


# --------------------------------------------------------------------------- batch savers
RUN_FIGURES = dict(
    zip(RUN_FIGURE_NAMES, (plot_path_3d, plot_tracking, plot_force, plot_joints, plot_vehicle, plot_errors))
)


def save_run_figures(df, meta, out_dir: str | Path) -> list[Path]:
    """Write path3d.png, tracking.png, force.png, joints.png, vehicle.png and errors.png of one
    run into ``out_dir`` (created if needed); return their paths."""
    _check_meta(meta, _BASE_KEYS + ("force_des",) + _JOINT_KEYS)
    _check_df(df, ["t", "ee_x", "ee_y", "ee_z"])
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fn in RUN_FIGURES.items():
        p = out / name
        fn(df, meta, path=p)
        paths.append(p)
    return paths


PAPER_KINDS = {
    "path3d": compare_path_3d,
    "tracking": compare_tracking,
    "force": compare_force,
    "joints": compare_joints,
    "errors": compare_errors,
}


def save_paper_figures(cases: Sequence[Mapping], out_dir: str | Path) -> list[Path]:
    """Write one comparison figure per case as ``<name>.png`` in ``out_dir``; return the paths.

    Each case is ``{"name": "fig05_path_flexible", "kind": "path3d" | "tracking" | "force" |
    "joints" | "errors", "dfs": {label: DataFrame}, "meta": {...}}``.
    """
    cases = list(cases)
    for i, case in enumerate(cases):  # validate everything before writing anything
        if not isinstance(case, Mapping):
            raise ValueError(f"cases[{i}]: expected a dict, got {type(case).__name__}")
        for k in ("name", "kind", "dfs", "meta"):
            if k not in case:
                raise ValueError(f"cases[{i}]: missing required key {k!r}")
        if case["kind"] not in PAPER_KINDS:
            raise ValueError(
                f"cases[{i}] ({case['name']!r}): unknown kind {case['kind']!r}; "
                f"expected one of {', '.join(PAPER_KINDS)}"
            )
        name = str(case["name"])
        if not name or "/" in name or "\\" in name:
            raise ValueError(f"cases[{i}]: name must be a plain file stem, got {name!r}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for case in cases:
        name = str(case["name"])
        p = out / (name if name.endswith(".png") else f"{name}.png")
        PAPER_KINDS[case["kind"]](case["dfs"], case["meta"], path=p)
        paths.append(p)
    return paths


# --------------------------------------------------------------------------- Table 1
_TABLE_METRICS = [
    ("position_grms_m", "position GRMS (m)", True),
    ("force_grms_n", "force GRMS (N)", True),
    ("relative_position_error", "relative position error ({u})", False),
    ("relative_force_error", "relative force error ({u})", False),
]


def _table_groups(table, col):
    """{strategy: (stiffness, mean, min, max)} over the rows with a finite value in ``col``."""
    out = {}
    if table is None or col not in table.columns:
        return out
    d = table[["strategy", "stiffness", col]].copy()
    d["stiffness"] = d["stiffness"].astype(float)
    d[col] = d[col].astype(float)
    d = d[np.isfinite(d[col]) & np.isfinite(d["stiffness"])]
    for s, g in d.groupby("strategy", sort=False):
        a = g.groupby("stiffness")[col].agg(["mean", "min", "max"]).sort_index()
        out[str(s)] = (a.index.to_numpy(float), a["mean"].to_numpy(), a["min"].to_numpy(), a["max"].to_numpy())
    return out


@_styled
def plot_table1(ours, paper=None, *, relative_unit: str = "%", title: str | None = None) -> Figure:
    """Our GRMS errors against the paper's Table 1, per stiffness (log axis) and strategy.

    ``ours`` and ``paper`` have the columns ``strategy, stiffness, position_grms_m,
    force_grms_n`` and optionally ``relative_position_error, relative_force_error`` (both tables
    in the same unit, ``relative_unit``; the paper's Table 1 gives them in %). Panels: the two
    GRMS errors, plus one per relative error present. Several rows of ``ours`` for the same
    strategy and stiffness (e.g. several goals) are averaged, with their min-max range as an
    error bar. Ours: solid lines, filled circles; paper: dashed lines, open squares.
    """
    _check_df(ours, ["strategy", "stiffness", "position_grms_m", "force_grms_n"], what="ours")
    if paper is not None:
        _check_df(paper, ["strategy", "stiffness"], what="paper")
    metrics = [
        (c, lab.format(u=relative_unit))
        for c, lab, req in _TABLE_METRICS
        if req or c in ours.columns or (paper is not None and c in paper.columns)
    ]
    ncols = 2
    nrows = int(math.ceil(len(metrics) / ncols))
    fig = _figure((8.4, 3.2 * nrows + 0.9))
    axs = fig.subplots(nrows, ncols, squeeze=False).ravel()
    for ax in axs[len(metrics) :]:
        fig.delaxes(ax)
    strategies: list[str] = []
    for tab in (ours, paper):
        if tab is not None:
            for s in tab["strategy"].astype(str):
                if s not in strategies:
                    strategies.append(s)
    colors = {s: strategy_color(s, i) for i, s in enumerate(strategies)}
    for k, (col, lab) in enumerate(metrics):
        ax = axs[k]
        for s, (kx, mean, lo, hi) in _table_groups(ours, col).items():
            yerr = np.vstack([mean - lo, hi - mean])
            ax.errorbar(
                kx,
                mean,
                yerr=yerr if np.any(yerr > 0) else None,
                color=colors[s],
                marker="o",
                ms=5,
                lw=1.5,
                capsize=3,
                zorder=3,
            )
        for s, (kx, mean, _, _) in _table_groups(paper, col).items():
            ax.plot(kx, mean, color=colors[s], ls="--", marker="s", ms=5, mfc="white", lw=1.2, zorder=2)
        ax.set_xscale("log")
        ax.set_xlabel(r"environment stiffness $K_e$ (N/m)")
        ax.set_ylabel(lab)
        ax.set_ylim(bottom=0)
        ax.set_title(f"({_SUB[k]}) {lab.split(' (')[0]}", loc="left")
    hs = []
    for s in strategies:
        hs.append(_h_line(colors[s], marker="o", ms=5, label=f"{s} (ours)"))
        if paper is not None:
            hs.append(_h_line(colors[s], "--", marker="s", ms=5, mfc="white", lw=1.2, label=f"{s} (paper)"))
    _fig_legend(fig, hs, ncols=min(len(hs), 4))
    fig.suptitle(title or "Table 1: tracking errors against environment stiffness (ours vs paper)")
    return fig


@_styled
def plot_threshold_study(study) -> Figure:
    """The decoupled strategy's success against the task-decomposition threshold L.

    ``study``: one row per run with ``threshold_m`` (NaN for the reachability switch),
    ``steady_force_n``, ``force_des``, ``contact`` and ``position_grms_m``. Bars: the steady force
    per L; a hatched bar: the reachability-based switch (no threshold).
    """
    _check_df(study, ["threshold_m", "steady_force_n", "contact", "position_grms_m"], what="study")
    df = study.copy()
    fixed = df[df["threshold_m"].notna()].sort_values("threshold_m")
    auto = df[df["threshold_m"].isna()]
    labels = [f"{L:.1f}" for L in fixed["threshold_m"]] + (["reachable"] if len(auto) else [])
    force = list(fixed["steady_force_n"]) + list(auto["steady_force_n"])
    contact = list(fixed["contact"].astype(bool)) + list(auto["contact"].astype(bool))
    pos = list(fixed["position_grms_m"]) + list(auto["position_grms_m"])
    fig = _figure((8.4, 3.6))
    ax1, ax2 = fig.subplots(1, 2)
    x = np.arange(len(labels))
    colors = [strategy_color("decoupled") if c else "#bbbbbb" for c in contact]
    bars = ax1.bar(x, force, color=colors)
    if len(auto):
        bars[-1].set_hatch("//")
    if "force_des" in df:
        ax1.axhline(float(df["force_des"].iloc[0]), color="k", ls="--", lw=1, label=r"$F_{des}$")
    ax1.set_xticks(x, labels)
    ax1.set_xlabel("threshold L (m)")
    ax1.set_ylabel("steady contact force (N)")
    ax1.set_title("(a) force over the last 10 s (grey: no contact)", loc="left")
    ax2.bar(x, pos, color=colors)
    ax2.set_xticks(x, labels)
    ax2.set_xlabel("threshold L (m)")
    ax2.set_ylabel("position GRMS (m)")
    ax2.set_title("(b) end-effector position error", loc="left")
    fig.suptitle("Decoupled strategy: threshold study at goal (2, 0, -2) m, Ke = 1e5 N/m")
    return fig


@_styled
def plot_force_capacity(
    table, feasible_n: float, physical_n: float | None = None, paper_n: float | None = 100.0, case: str = ""
) -> Figure:
    """The force each strategy holds against F_des, with the feasible force marked.

    ``table``: one row per run with ``strategy``, ``force_des``, ``steady_force_n`` (mean of the last
    10 s), ``success`` (held still: see docs/scenario.md), ``tangential_p2p_m`` and ``force_ripple_n``.
    (a) the force held (filled: holds still; open: fails), the line F = F_des, the feasible force
    ``feasible_n``, the physical maximum ``physical_n`` and the paper's ``paper_n``;
    (b) the tangential excursion and the force ripple relative to F_des over the last 30 s, with
    the 1 cm and 5% criteria.
    """
    _check_df(
        table,
        ["strategy", "force_des", "steady_force_n", "success", "tangential_p2p_m", "force_ripple_n"],
        what="table",
    )
    fig = _figure((9.6, 3.8))
    ax1, ax2 = fig.subplots(1, 2)
    top = float(max(table["force_des"].max(), paper_n or 0.0)) * 1.08
    ax1.plot([0, top], [0, top], color="#999999", lw=1, ls=":", label=r"$F = F_{des}$")
    for i, (s, g) in enumerate(table.groupby("strategy")):
        c = strategy_color(s, i)
        g = g.sort_values("force_des")
        ok = g["success"].astype(bool).to_numpy()
        ax1.plot(g["force_des"], g["steady_force_n"], color=c, lw=1.2, alpha=0.6)
        ax1.scatter(g["force_des"][ok], g["steady_force_n"][ok], color=c, s=30, zorder=3, label=f"{s}: holds still")
        ax1.scatter(
            g["force_des"][~ok],
            g["steady_force_n"][~ok],
            facecolors="white",
            edgecolors=c,
            s=36,
            zorder=3,
            label=f"{s}: fails",
        )
        floor = 1e-3  # log axis: values below it are drawn at it
        ax2.plot(
            g["force_des"],
            np.maximum(100 * g["tangential_p2p_m"], floor),
            color=c,
            marker="o",
            ms=4,
            label=f"{s}: excursion (cm)",
        )
        ax2.plot(
            g["force_des"],
            np.maximum(100 * g["force_ripple_n"] / g["force_des"], floor),
            color=c,
            marker="s",
            ms=4,
            ls="--",
            mfc="white",
            label=f"{s}: ripple (% F_des)",
        )
    for x, lab, ls in ((feasible_n, "feasible", "-"), (physical_n, "physical max", "--"), (paper_n, "paper", ":")):
        if x is not None:
            for ax in (ax1, ax2):
                ax.axvline(x, color="k", lw=1, ls=ls)
            ax1.text(x, 0.02 * top, f" {lab} {x:.1f} N", rotation=90, va="bottom", ha="right", fontsize=8)
    ax1.set_xlim(0, top)
    ax1.set_ylim(0, top)
    ax1.set_xlabel(r"desired force $F_{des}$ (N)")
    ax1.set_ylabel("force held, last 10 s (N)")
    ax1.set_title("(a) force held against F_des", loc="left")
    ax1.legend(fontsize=7, loc="upper left")
    ax2.axhline(1.0, color="#cc3333", lw=1, ls="-")
    ax2.axhline(5.0, color="#cc3333", lw=1, ls="--")
    ax2.set_yscale("log")
    ax2.set_ylim(bottom=1e-3)
    ax2.set_xlabel(r"desired force $F_{des}$ (N)")
    ax2.set_ylabel("last 30 s, peak-to-peak (floor 1e-3)")
    ax2.set_title("(b) excursion (limit 1 cm) and ripple (limit 5%)", loc="left")
    ax2.legend(fontsize=7, loc="upper left")
    fig.suptitle("Force capacity" + (f": {case}" if case else ""))
    return fig
