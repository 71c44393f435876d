"""The metrics of a reach-and-push and its verdict: what counts as a success
(``SuccessCriteria``), the summary's figures and every reason a run fails."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from uvms.control.task import tangent_basis
from uvms.rotations import tilt as tilt_of
from uvms.scenario.config import ScenarioConfig, contact_goal
from uvms.scenario.feasibility import scenario_feasible_force
from uvms.sim import TimeSeries
from uvms.sim.collisions import collision_reason


@dataclass(frozen=True)
class SuccessCriteria:
    """When a run counts as a success (docs/scenario.md): contact, the vehicle upright, no joint
    pinned at a limit, F_des held, not diverged, and holding still over the last ``window_s`` of
    contact (tangential excursion <= 1 cm peak-to-peak, force ripple <= 5% of F_des)."""

    window_s: float = 30.0  # judged over the last 30 s of contact
    max_tilt_deg: float = 20.0  # tilt of the vehicle's z axis from the vertical, whole run (ours: 3x the
    # worst roll of the 80 Table 1 runs, 6.3 deg)
    force_tolerance: float = 0.05  # |steady force - F_des| <= 5% F_des
    tangential_p2p_m: float = 0.01  # end-effector excursion along the contact plane, peak-to-peak
    ripple_ratio: float = 0.05  # force ripple, peak-to-peak, relative to F_des
    pinned_tolerance_rad: float = 0.01  # a joint this close to a limit ...
    pinned_fraction: float = 0.1  # ... for more than this fraction of the window is pinned
    saturation_ratio: float = 0.999  # an actuator at this fraction of its limit is saturated
    # A tangential motion that grows tenfold between the first and the last third of the window
    # is unstable, however small it still is (above a floor of round-off): the decoupled strategy
    # at the paper's stiff goal grows from round-off, 2e-8 m p2p at 150 s, to a 6 cm limit cycle
    # by ~220 s, which the 1 cm bound alone would only see in longer runs.
    growth_ratio: float = 10.0
    growth_floor_m: float = 1e-9


CRITERIA = SuccessCriteria()


def grms(e: np.ndarray) -> float:
    """Generalised root-mean-square error, paper Eq. 22: sqrt(1/N sum |e_k|^2)."""
    e = np.asarray(e, dtype=float)
    if e.size == 0:
        return float("nan")
    if e.ndim == 1:
        return float(np.sqrt(np.mean(e**2)))
    return float(np.sqrt(np.mean(np.sum(e**2, axis=1))))


def push_metrics(
    cfg: ScenarioConfig,
    plant,
    result: TimeSeries | None,
    criteria: SuccessCriteria = CRITERIA,
    navigation: dict | None = None,
) -> dict:
    """Metrics of a run (keys documented in docs/scenario.md; the verdict is :func:`judge`'s).

    * position GRMS over the whole run, end-effector against its reference trajectory;
      relative to the distance from the start of the arm base (the world origin) to the goal,
      the normaliser that reproduces the paper's Table 1 (0.13 m / 2.83 m = 4.6%);
    * force GRMS over the contact phase (from the start of force control), F_des - F;
      relative to F_des.

    ``navigation``: the run's :meth:`uvms.sensing.Sensing.navigation` (with sensors), kept as the
    summary's ``navigation`` block.
    """
    goal = np.asarray(cfg.goal, dtype=float)
    out: dict[str, Any] = {
        "strategy": cfg.strategy,
        "goal": list(cfg.goal),
        "stiffness": cfg.stiffness,
        "force_des": cfg.force_des,
        "duration_s": cfg.duration,
        "threshold_m": cfg.threshold if cfg.threshold is not None else plant.arm_length,
        "position_grms_m": float("nan"),
        "relative_position_error": float("nan"),
        "position_grms_free_m": float("nan"),
        "force_grms_n": float("nan"),
        "relative_force_error": float("nan"),
        "contact": False,
        "contact_time_s": None,
        "force_start_time_s": None,
        "steady_force_n": float("nan"),
        "joint_limit_hits": [],
        "max_roll_deg": float("nan"),
        "max_pitch_deg": float("nan"),
        "max_joint_speed": float("nan"),
        "max_vehicle_force_ratio": float("nan"),
        "switch_time_s": None,
        "tangential_p2p_m": float("nan"),
        "tangential_growth_per_s": float("nan"),
        "force_ripple_n": float("nan"),
        "saturated_fraction": float("nan"),
        "window_s": float("nan"),
        "max_tilt_deg": float("nan"),
        "pinned_joints": [],
        "max_feasible_force_n": float("nan"),
        "force_feasible": None,
        "samples": 0,
    }
    if cfg.failed_thrusters:  # the failed thrusters and when they failed (the feasible force is without them)
        out["failed_thrusters"] = {n: t for n, t in cfg.thruster_failures}
    if cfg.strategy in ("coupled", "decoupled"):
        cap = scenario_feasible_force(cfg)
        out["max_feasible_force_n"] = cap.force_n
        out["force_feasible"] = bool(cfg.force_des <= cap.force_n + 1e-6)
    if result is None or len(result.t) == 0:
        return out
    out["samples"] = len(result.t)
    # from the arrays (the columns of TimeSeries.to_pandas; no pandas import for a summary)
    t = np.asarray(result.t, dtype=float)
    ee = np.asarray(result.p_WE, dtype=float)
    ref = np.column_stack([result.extra[k] for k in ("ref_x", "ref_y", "ref_z")])
    out["position_grms_m"] = grms(ref - ee)
    out["relative_position_error"] = out["position_grms_m"] / float(np.linalg.norm(goal))
    f_n = np.asarray(result.extra["f_n"], dtype=float)  # what the controller measured: the truth without sensors
    if cfg.sensors != "off":  # the controller's f_n is the navigation's filtered estimate: judge the true force
        n_W = np.asarray(contact_goal(cfg).normal_W, dtype=float)
        f_n = np.maximum(0.0, -(np.asarray(result.f_contact_W, dtype=float) @ (n_W / np.linalg.norm(n_W))))
    active = np.asarray(result.extra["force_active"]) > 0.5
    free = ~active if active.any() else np.ones_like(active)
    if active.any():
        free = np.arange(len(t)) < np.argmax(active)
    out["position_grms_free_m"] = grms((ref - ee)[free])
    if active.any():
        out["force_grms_n"] = grms(cfg.force_des - f_n[active])
        out["relative_force_error"] = out["force_grms_n"] / cfg.force_des
        out["force_start_time_s"] = float(t[np.argmax(active)])
    touched = f_n > 0.0
    out["contact"] = bool(touched.any())
    if touched.any():
        out["contact_time_s"] = float(t[np.argmax(touched)])
    last = t >= t[-1] - 10.0
    out["steady_force_n"] = float(np.mean(f_n[last]))
    q = result.q[:, 7:]
    tol = 0.01
    hits = [
        name
        for j, name in enumerate(plant.joint_names)
        if (q[:, j] >= plant.upper[j] - tol).any() or (q[:, j] <= plant.lower[j] + tol).any()
    ]
    out["joint_limit_hits"] = hits
    rpy = result.rpy()
    out["max_roll_deg"] = float(np.degrees(np.max(np.abs(rpy[:, 0]))))
    out["max_pitch_deg"] = float(np.degrees(np.max(np.abs(rpy[:, 1]))))
    out["max_joint_speed"] = float(np.max(np.abs(result.v[:, 6:])))
    lim = plant.vehicle_force_limits
    act = lim > 0
    out["max_vehicle_force_ratio"] = float(np.max(np.abs(result.tau[:, :6][:, act]) / lim[act]))
    if "phase" in result.extra and cfg.strategy == "decoupled":
        ph = np.asarray(result.extra["phase"])
        if (ph > 0.5).any():
            out["switch_time_s"] = float(t[np.argmax(ph > 0.5)])
    out.update(_hold_figures(plant, result, t, ee, f_n, active, criteria, contact_goal(cfg).normal_W))
    if cfg.sensors != "off":  # the navigation's error RMS and NEES (docs/sensing.md)
        from uvms.sensing import nav_metrics

        out.update(nav_metrics(result))
    if navigation is not None:
        out["navigation"] = navigation
    return out


def _growth(t: np.ndarray, tang: np.ndarray, floor: float) -> float:
    """Growth rate (1/s) of the tangential motion's peak-to-peak from the first to the last third
    of the window, the largest of the contact plane's two axes (a growing sway hides under a
    decaying heave); an axis whose last third is below ``floor`` (round-off) counts 0."""
    third = (t[-1] - t[0]) / 3.0 if len(t) >= 6 else 0.0
    if third <= 0.0:
        return 0.0
    a0 = np.ptp(tang[t <= t[0] + third], axis=0)
    a1 = np.ptp(tang[t >= t[-1] - third], axis=0)
    rates = [math.log(b / max(a, 1e-300)) / (2.0 * third) for a, b in zip(a0, a1) if b > floor]
    return max(rates, default=0.0)


def hold_metrics(
    cfg: ScenarioConfig, plant, result: TimeSeries, t, ee, f_n, active, criteria: SuccessCriteria = CRITERIA
) -> dict:
    """Holding-still metrics over the last ``criteria.window_s`` of contact and the run's verdict.

    * ``tangential_p2p_m``: the largest peak-to-peak excursion of the end-effector along the two
      axes of the contact plane;
    * ``force_ripple_n``: peak-to-peak of the normal force;
    * ``saturated_fraction``: fraction of control ticks at which a vehicle axis or a joint
      command is at its limit (``criteria.saturation_ratio``);
    * ``success`` and ``reason`` (every failed criterion, "; "-separated; "" on success, :func:`judge`).
    The window starts at the later of (end - window_s) and the start of force control; a run whose
    contact phase is shorter than the window is judged over what there is and says so."""
    out = _hold_figures(plant, result, t, ee, f_n, active, criteria, contact_goal(cfg).normal_W)
    touched = f_n > 0.0
    seen = {
        "samples": len(t),
        "contact": bool(touched.any()),
        "force_start_time_s": float(t[np.argmax(active)]) if active.any() else None,
        "steady_force_n": float(np.mean(f_n[t >= t[-1] - 10.0])),
    }
    reasons = judge(cfg, {**out, **seen}, criteria)
    out["success"] = not reasons
    out["reason"] = "; ".join(reasons)
    return out


def _hold_figures(plant, result: TimeSeries, t, ee, f_n, active, criteria: SuccessCriteria, normal_W) -> dict:
    """The window's figures of :func:`hold_metrics`, the whole run's tilt and the pinned joints;
    the tangential motion along the axes of the plane normal to the task's ``normal_W``."""
    c = criteria
    out: dict[str, Any] = {}
    if active.any():
        t_on = float(t[np.argmax(active)])
        win = t >= max(t[-1] - c.window_s, t_on)
    else:
        win = t >= t[-1] - c.window_s
    out["window_s"] = float(t[win][-1] - t[win][0]) if win.any() else 0.0
    T = tangent_basis(normal_W)
    tang = ee[win] @ T.T
    out["tangential_p2p_m"] = float(np.max(np.ptp(tang, axis=0))) if win.any() else float("nan")
    out["tangential_growth_per_s"] = _growth(t[win], tang, c.growth_floor_m)
    out["force_ripple_n"] = float(np.ptp(f_n[win])) if win.any() else float("nan")
    lim = np.asarray(plant.vehicle_force_limits, dtype=float)
    act = lim > 0
    tau = result.tau[win]
    sat_v = np.abs(tau[:, :6][:, act]) >= c.saturation_ratio * lim[act]
    eff = np.asarray(plant.effort_limit, dtype=float)
    sat_j = np.abs(tau[:, 6:]) >= c.saturation_ratio * eff
    out["saturated_fraction"] = float(np.mean(sat_v.any(axis=1) | sat_j.any(axis=1))) if win.any() else float("nan")
    q = result.q[win, 7:]
    near = (q >= plant.upper - c.pinned_tolerance_rad) | (q <= plant.lower + c.pinned_tolerance_rad)
    out["pinned_joints"] = [name for j, name in enumerate(plant.joint_names) if near[:, j].mean() > c.pinned_fraction]
    out["max_tilt_deg"] = float(np.degrees(np.max(tilt_of(result.q[:, 3:7]))))
    return out


def judge(cfg: ScenarioConfig, m: dict, criteria: SuccessCriteria = CRITERIA) -> list[str]:
    """Every criterion of docs/scenario.md ("Success and holding still") that the metrics ``m``
    (:func:`push_metrics`) fail, in that order; empty on success."""
    c = criteria
    if not m.get("samples"):
        return ["no samples"]
    started = m["force_start_time_s"] is not None
    reasons = []
    nav = m.get("navigation") or {}
    if nav.get("degraded"):
        reasons.append(f"navigation degraded: {nav['degraded']}")
    if m.get("collisions") and cfg.collisions == "fail":
        reasons.append(collision_reason(m["collisions"]))
    if not started and not m["contact"]:
        reasons.append("no contact")
    elif not started:
        reasons.append("touched the object away from the goal (force control never started)")
    tilt = m["max_tilt_deg"]
    if tilt > c.max_tilt_deg:
        reasons.append(f"attitude beyond {c.max_tilt_deg:g} deg (the vehicle tilted {tilt:.0f} deg)")
    if m["pinned_joints"]:
        reasons.append("joints pinned at limits: " + ", ".join(m["pinned_joints"]))
    if started:
        steady = m["steady_force_n"]
        if abs(steady - cfg.force_des) > c.force_tolerance * cfg.force_des:
            reasons.append(f"force not held ({steady:.1f} N against F_des {cfg.force_des:g} N)")
        short = m["window_s"] < c.window_s - 1e-6
        not_still = []
        if m["tangential_p2p_m"] > c.tangential_p2p_m:
            not_still.append(
                f"tangential excursion {100 * m['tangential_p2p_m']:.1f} cm p2p > {100 * c.tangential_p2p_m:g} cm"
            )
        if m["force_ripple_n"] > c.ripple_ratio * cfg.force_des:
            not_still.append(f"force ripple {m['force_ripple_n']:.1f} N p2p > {100 * c.ripple_ratio:g}% F_des")
        g = m["tangential_growth_per_s"]
        if not short and g > math.log(c.growth_ratio) / (2.0 * c.window_s / 3.0):
            not_still.append(f"unstable: a tangential motion grows e-fold every {1.0 / g:.1f} s")
        if not_still:
            reasons.append("not holding still: " + ", ".join(not_still))
        if short:
            reasons.append(f"contact too short to judge holding still ({m['window_s']:.0f} s < {c.window_s:g} s)")
    return reasons
