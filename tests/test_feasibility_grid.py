"""``uvms feasible`` never says less (nor much more) than what a strategy holds (issue 16 section 4):
over goals above, below and beside the start, each strategy simulated holds 0.9x the reported
feasible force and does not hold 1.2x; where the report is 0 N it cannot hold even 10 N.

Held means the scenario's own verdict (``summary["success"]``: contact at the goal, attitude, joints,
force and holding still over the last 30 s; docs/scenario.md). Each run is 100 s: both strategies are
in force control by ~60 s (the 60 s approach cycloid), which leaves the verdict's 30 s window after
the force has settled. Stiffness 1e4 N/m. The feasible force is computed once per goal and strategy
(and kept in the per-user cache, so a rerun is quicker)."""
from __future__ import annotations

import warnings

import pytest

import uvms
from uvms.experiments import feasibility as F
from uvms.experiments.scenario import run_scenario

DURATION = 100.0
STIFFNESS = 1e4
# (goal, strategy): above the start (the paper's goal), below it, beside it (the issue's goal, where
# the decoupled strategy's hull crosses the object's plane far from the goal), and beside and level
# with it, where the decoupled vehicle stops with its arm base 0.17 m behind the object's plane
# and no posture from there holds a force (reported 0 N; simulated at 10 N it tilts 28 deg).
GRID = [
    ((2.0, 0.0, -2.0), "coupled"), ((2.0, 0.0, -2.0), "decoupled"),
    ((1.5, 0.0, 2.0), "coupled"), ((1.5, 0.0, 2.0), "decoupled"),
    ((1.5, 2.5, 1.0), "coupled"), ((1.5, 2.5, 1.0), "decoupled"),
    ((0.5, -2.0, 0.0), "decoupled"),
]


@pytest.fixture(scope="module")
def model():
    return uvms.load_model("nessie-hdt")


def _holds(goal, strategy, force) -> tuple[bool, dict]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", F.FeasibilityWarning)  # 1.2x is above the report: warned, run anyway
        s = run_scenario(dict(strategy=strategy, goal=goal, force_des=force, stiffness=STIFFNESS,
                              duration=DURATION)).summary
    return bool(s["success"]), s


@pytest.mark.parametrize("goal,strategy", GRID, ids=[f"{s}-{g[0]:g},{g[1]:g},{g[2]:g}" for g, s in GRID])
def test_reported_force_is_what_the_strategy_holds(model, goal, strategy):
    cap = F.feasible_force(model, goal, strategy=strategy)
    if cap.force_n == 0.0:
        held, s = _holds(goal, strategy, 10.0)
        assert not held, f"reported 0 N ({cap.binding}), yet {strategy} holds 10 N: {s['steady_force_n']:.1f} N"
        return
    held, s = _holds(goal, strategy, 0.9 * cap.force_n)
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
    assert p_WB[0] + F.HULL_LENGTH["nessie-hdt"] / 2 > 1.5  # the nose is past the plane: the old cause
