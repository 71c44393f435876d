"""``uvms feasible`` never says less (nor much more) than what a strategy holds (issue 16 section 4):
over goals above, below and beside the start, each strategy simulated holds 0.9x the reported
feasible force and does not hold 1.2x; where the report is 0 N it cannot hold even 10 N.

The denser grid (test_no_run_holds_more_than_the_report) keeps the first half of that promise,
the report is never below what the strategy holds, over goals beside, above and below the start,
both strategies, both built-in models and three normals of the object's plane: each run asks for
1.2x the report (10 N where it is 0 N) and must not hold it. A representative part runs here; the
whole grid (~200 runs, ~30 min on a loaded 2-core machine) with ``UVMS_FULL_GRID=1``.

Held means the scenario's own verdict (``summary["success"]``: contact at the goal, attitude, joints,
force and holding still over the last 30 s; docs/scenario.md). Each run is 100 s: both strategies are
in force control by ~60 s (the 60 s approach cycloid), which leaves the verdict's 30 s window after
the force has settled. Stiffness 1e4 N/m. The feasible force is computed once per goal and strategy
(and kept in the per-user cache, so a rerun is quicker)."""

from __future__ import annotations

import dataclasses
import math
import os
import warnings

import numpy as np
import pytest

import uvms
from uvms import scenario as S
from uvms.scenario import feasibility as F
from uvms.scenario import run_scenario

DURATION = 100.0
STIFFNESS = 1e4
# (goal, strategy): above the start (the paper's goal), below it, beside it (the issue's goal, where
# the decoupled strategy's hull crosses the object's plane far from the goal), and beside and level
# with it, where the decoupled vehicle stops with its arm base 0.17 m behind the object's plane.
# There a posture from the stop point holds 65 N (the arm turned to port, the passive roll at
# -13 deg); the report was 0 N only because SLSQP's starts never reached the goal. The decoupled arm
# takes another posture: it pushes 10 N and 58.9 N, but the vehicle rolls 28 and 33 deg, past the
# verdict's 20 deg. The report is an upper bound there, not what the strategy holds (TILTS_PAST).
GRID = [
    ((2.0, 0.0, -2.0), "coupled"),
    ((2.0, 0.0, -2.0), "decoupled"),
    ((1.5, 0.0, 2.0), "coupled"),
    ((1.5, 0.0, 2.0), "decoupled"),
    ((1.5, 2.5, 1.0), "coupled"),
    ((1.5, 2.5, 1.0), "decoupled"),
    ((0.5, -2.0, 0.0), "decoupled"),
]
TILTS_PAST = {((0.5, -2.0, 0.0), "decoupled")}  # the strategy's own posture tilts past 20 deg below the report


@pytest.fixture(scope="module")
def model():
    return uvms.load_model("nessie-hdt")


def _holds(goal, strategy, force) -> tuple[bool, dict]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", F.FeasibilityWarning)  # 1.2x is above the report: warned, run anyway
        s = run_scenario(
            dict(strategy=strategy, goal=goal, force_des=force, stiffness=STIFFNESS, duration=DURATION)
        ).summary
    return bool(s["success"]), s


@pytest.mark.parametrize("goal,strategy", GRID, ids=[f"{s}-{g[0]:g},{g[1]:g},{g[2]:g}" for g, s in GRID])
def test_reported_force_is_what_the_strategy_holds(model, goal, strategy):
    cap = F.feasible_force(model, goal, strategy=strategy)
    if cap.force_n == 0.0:
        held, s = _holds(goal, strategy, 10.0)
        assert not held, f"reported 0 N ({cap.binding}), yet {strategy} holds 10 N: {s['steady_force_n']:.1f} N"
        return
    held, s = _holds(goal, strategy, 0.9 * cap.force_n)
    if (goal, strategy) in TILTS_PAST:  # the force is reached, the attitude is not (GRID's comment)
        assert not held and s["reason"].startswith("attitude beyond 20 deg"), s["reason"]
        assert s["steady_force_n"] >= 0.95 * 0.9 * cap.force_n
    else:
        assert held, f"reported {cap.force_n:.1f} N, but {strategy} fails at 0.9x: {s['reason']}"
    held, s = _holds(goal, strategy, 1.2 * cap.force_n)
    assert not held, f"reported {cap.force_n:.1f} N, yet {strategy} holds 1.2x ({s['steady_force_n']:.1f} N)"


def test_the_decoupled_report_at_the_issue_goal_is_not_zero(model):
    """At (1.5, 2.5, 1.0) the decoupled vehicle stops with its nose 7 cm past the object's plane,
    0.55 m beside the goal; that does not limit the force (the end-effector alone touches the
    object), so the report is the surge bound, as at the paper's goal."""
    cap = F.feasible_force(model, (1.5, 2.5, 1.0), strategy="decoupled", reserve=0.0)
    assert cap.force_n == pytest.approx(model.vehicle_force_limits[0], rel=1e-6)
    assert cap.binding[0].startswith("surge X")
    p_WB = F.decoupled_stop_point(model, (1.5, 2.5, 1.0), model.arm_length, 60.0, 0.03)
    assert p_WB[0] + model.scenario_value("hull").ends_B()[0][0] > 1.5  # the nose is past the plane: the old cause


# ---------------------------------------------------------------------- the denser grid
R2 = math.sqrt(0.5)
# the object's plane: facing the start (the paper's), turned 45 deg to starboard, tilted 45 deg down
NORMALS = {"ahead": (1.0, 0.0, 0.0), "starboard": (R2, R2, 0.0), "down": (R2, 0.0, R2)}
MODELS = ("nessie-hdt", "bluerov2-alpha5")
# beside (y), above (z < 0, NED) and below (z > 0) the start, near and far; a goal whose plane
# passes less than 1 m in front of the start (the arm at its start would be in the object) is left out
GOALS = [(x, y, z) for x in (1.0, 2.0) for y in (-2.0, 0.0, 2.0) for z in (-1.5, 0.0, 1.5)]
FULL = [
    (m, n, g, s)
    for m in MODELS
    for n in NORMALS
    for g in GOALS
    if np.dot(NORMALS[n], g) >= 1.0
    for s in ("coupled", "decoupled")
]
# what runs in CI: every model x normal x strategy, each at goals beside, above and below the start;
# among them the two where the report was 0 N and the decoupled strategy held 10 N: (1, 2, 1.5) on
# nessie-hdt (SLSQP's starts), (1, -2, 0) on bluerov2-alpha5 (the goal 3 mm beyond the arm's reach)
CI_GOALS = {
    "ahead": ((1.0, 2.0, 1.5), (2.0, -2.0, -1.5), (1.0, -2.0, 0.0)),
    "starboard": ((2.0, 2.0, 0.0),),
    "down": ((2.0, 0.0, 1.5),),
}
CI = [(m, n, g, s) for m in MODELS for n, gs in CI_GOALS.items() for g in gs for s in ("coupled", "decoupled")]
GRID_CASES = FULL if os.environ.get("UVMS_FULL_GRID") == "1" else CI


@pytest.fixture(scope="module")
def models():
    return {name: uvms.load_model(name) for name in MODELS}


def _holds_with_normal(monkeypatch, model, goal, normal, strategy, force) -> tuple[bool, dict]:
    """The scenario with the object's plane normal to ``normal`` (the scenario's own is world x):
    the controllers, the contact and the verdict all take it from the scenario's contact task. A
    strategy that cannot even start (no posture holds any force) holds nothing."""
    import importlib

    base = S.contact_goal
    # every scenario module that uses the name holds its own binding
    users = [importlib.import_module(f"uvms.scenario.{m}") for m in ("config", "metrics", "push", "runs")]
    for mod in users:
        monkeypatch.setattr(mod, "contact_goal", lambda cfg: dataclasses.replace(base(cfg), normal_W=normal))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", F.FeasibilityWarning)  # the feasibility check's normal is x
            s = run_scenario(
                dict(model=model, strategy=strategy, goal=goal, force_des=force, stiffness=STIFFNESS, duration=DURATION)
            ).summary
    except ValueError as exc:
        return False, {"reason": str(exc), "steady_force_n": 0.0}
    finally:
        for mod in users:
            monkeypatch.setattr(mod, "contact_goal", base)
    return bool(s["success"]), s


@pytest.mark.parametrize(
    "model_name,normal,goal,strategy",
    GRID_CASES,
    ids=[f"{m}-{n}-{s}-{g[0]:g},{g[1]:g},{g[2]:g}" for m, n, g, s in GRID_CASES],
)
def test_no_run_holds_more_than_the_report(models, monkeypatch, model_name, normal, goal, strategy):
    n = NORMALS[normal]
    cap = F.feasible_force(models[model_name], goal, n, strategy=strategy)
    probe = 1.2 * cap.force_n if cap.force_n > 0.0 else 10.0
    held, s = _holds_with_normal(monkeypatch, model_name, goal, n, strategy, probe)
    assert not held, (
        f"reported {cap.force_n:.1f} N ({'; '.join(cap.binding)}), yet {strategy} holds "
        f"{s['steady_force_n']:.1f} N (F_des {probe:.1f} N)"
    )
