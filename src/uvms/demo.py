"""``uvms demo``: a short, self-contained run of the simulator.

For now the demo lets the default model's UVMS settle in still water with no control
(:func:`settle`): the vehicle starts level at the origin, the arm at its model's rest posture
(:meth:`uvms.Model.rest_posture`: the model file's working posture), everything at rest, and drifts under its own
weight, buoyancy, hydrodynamics and joint friction. It writes the time series (CSV) and a
plot (PNG) into the output directory.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from uvms.errors import ConfigError, plain
from uvms.model import DEFAULT_MODEL

MODEL = DEFAULT_MODEL
CSV_NAME = "settle.csv"
PNG_NAME = "settle.png"


def _make_dir(out_dir) -> Path:
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out {out}: cannot create the output directory: {exc.strerror or exc}") from None
    return out


def settle(out_dir="out/settle", duration: float = 30.0, progress: bool = True, verbose: bool = True) -> dict:
    """Simulate the UVMS settling in water with :class:`uvms.ZeroController`.

    Writes ``settle.csv`` (columns of :meth:`uvms.TimeSeries.to_pandas`) and ``settle.png``
    (vehicle position, attitude and arm joint angles against time) into ``out_dir``, prints a
    summary when ``verbose`` and returns it as a dict (with the :class:`uvms.TimeSeries` under
    ``"result"``, the file paths under ``"csv"`` and ``"png"``).
    """
    import uvms

    if not (np.isfinite(duration) and duration > 0):
        raise ConfigError(f"duration: expected a positive time in s, got {plain(duration)}")
    out = _make_dir(out_dir)
    model = uvms.load_model(MODEL)
    q0 = model.neutral()
    q0[7:] = model.rest_posture()
    episode = uvms.Episode(uvms.Simulator(model), uvms.StartAt(q0), uvms.ZeroController(model.nv))
    episode.run(0.1)  # load the compiled kernels before the clock starts

    bar = None
    cb = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(
            total=duration,
            unit="s",
            desc="settling",
            file=sys.stderr,
            bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} s simulated [{elapsed}<{remaining}]",
        )

        def cb(t, total):
            bar.update(min(t, total) - bar.n)

    t0 = time.perf_counter()
    try:
        ran = episode.run(duration, progress=cb)
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - t0
    if ran.error is not None:  # (settling without control does not diverge; if it does, say so)
        raise ran.error
    res = ran.result
    assert res is not None  # (a run that did not fail recorded its final row)

    from uvms.files import atomic_write

    csv_path = atomic_write(out / CSV_NAME, res.to_csv)  # written beside, then moved into place
    png_path = atomic_write(out / PNG_NAME, lambda p: plot_settle(res, p))

    rpy = np.degrees(res.rpy()[-1])
    q_end = np.degrees(res.q[-1, 7:])
    summary = dict(
        model=model.name,
        duration_s=float(res.t[-1]),
        depth_change_m=float(res.q[-1, 2] - res.q[0, 2]),
        position_change_m=[float(x) for x in res.q[-1, :3] - res.q[0, :3]],
        roll_deg=float(rpy[0]),
        pitch_deg=float(rpy[1]),
        yaw_deg=float(rpy[2]),
        q_arm_start_deg=[float(x) for x in np.degrees(res.q[0, 7:])],
        q_arm_end_deg=[float(x) for x in q_end],
        wall_s=wall,
        realtime_factor=float(res.t[-1]) / wall,
        csv=str(csv_path),
        png=str(png_path),
        result=res,
    )
    if verbose:
        print(format_summary(summary, model.joint_names))
    return summary


def format_summary(s: dict, joint_names) -> str:
    dz = s["depth_change_m"]
    dp = s["position_change_m"]
    joints = ", ".join(f"{n} {a:+.1f}" for n, a in zip(joint_names, s["q_arm_end_deg"]))
    joints0 = ", ".join(f"{a:+.1f}" for a in s["q_arm_start_deg"])
    return "\n".join(
        [
            f"settling of {s['model']!r} in still water, no control, {s['duration_s']:g} s simulated:",
            f"  depth change        {dz:+.3f} m ({'sank' if dz > 0 else 'rose'}; NED, z down); "
            f"drift x {dp[0]:+.3f} m, y {dp[1]:+.3f} m",
            f"  final attitude      roll {s['roll_deg']:+.2f} deg, pitch {s['pitch_deg']:+.2f} deg, yaw {s['yaw_deg']:+.2f} deg",
            f"  arm joints (deg)    {joints}",
            f"                      (started at {joints0})",
            f"  wall time           {s['wall_s']:.2f} s, real-time factor {s['realtime_factor']:.0f}x",
            f"wrote {s['csv']}",
            f"wrote {s['png']}",
        ]
    )


def plot_settle(res, path) -> Path:
    """PNG of vehicle position, attitude and arm joint angles against time."""
    from uvms.extras import require

    with require("viz", "uvms demo"):
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

    path = Path(path)
    t = res.t
    rpy = np.degrees(res.rpy())
    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True, constrained_layout=True)
    ax = axes[0]
    for i, lab in enumerate(["x (north)", "y (east)", "z (down)"]):
        ax.plot(t, res.q[:, i] - res.q[0, i], label=lab)
    ax.set_ylabel("position change (m)")
    ax.set_title(f"{res.model_name}: settling in still water, no control")
    ax.legend(loc="best", fontsize="small")
    ax = axes[1]
    for i, lab in enumerate(["roll", "pitch", "yaw"]):
        ax.plot(t, rpy[:, i], label=lab)
    ax.set_ylabel("vehicle attitude (deg)")
    ax.legend(loc="best", fontsize="small")
    ax = axes[2]
    for j, name in enumerate(res.joint_names):
        ax.plot(t, np.degrees(res.q[:, 7 + j]), label=name)
    ax.set_ylabel("arm joint angle (deg)")
    ax.set_xlabel("time (s)")
    ax.legend(loc="best", fontsize="small", ncol=2)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.savefig(path, dpi=110, format="png")
    plt.close(fig)
    return path
