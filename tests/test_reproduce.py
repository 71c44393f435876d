"""`uvms reproduce --quick` end to end (issue 4)."""
from __future__ import annotations

import json

import pandas as pd
import pytest

from uvms.viz.report import reproduce


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    paths = reproduce(out, workers=2, quick=True, progress=False)
    return out, paths


def test_files_exist_and_parse(quick):
    out, _ = quick
    runs = pd.read_csv(out / "runs.csv")
    assert len(runs) == 4
    for col in ("strategy", "stiffness", "position_grms_m", "relative_position_error", "force_grms_n",
                "relative_force_error", "contact", "steady_force_n", "experiment", "goal_x", "goal_y", "goal_z",
                "threshold_m"):
        assert col in runs.columns
    t1 = pd.read_csv(out / "table1.csv")
    assert list(t1.columns) == ["strategy", "stiffness", "position_grms_m", "relative_position_error",
                                "force_grms_n", "relative_force_error", "runs", "contact_runs"]
    assert (out / "table1.md").read_text().startswith("# Table 1")
    figs = sorted(p.name for p in (out / "figures").glob("*.png"))
    assert {"fig05_path_flexible.png", "fig08_force_flexible.png", "fig09_force_stiff.png",
            "fig10_11_tracking_stiff.png"} <= set(figs)
    assert all((out / "figures" / f).stat().st_size > 10_000 for f in figs)
    md = (out / "report.md").read_text()
    for section in ("## What was run", "## Table 1", "## The paper's findings, checked", "## Why our numbers differ"):
        assert section in md
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") == len(figs)


def test_findings_agree_with_runs_csv(quick):
    """The report's verdicts are recomputed here, independently, from runs.csv."""
    out, _ = quick
    runs = pd.read_csv(out / "runs.csv")
    finds = {f["key"]: f for f in json.loads((out / "findings.json").read_text())}

    def case(exp, s):
        return runs[(runs.experiment == exp) & (runs.strategy == s)].iloc[0]

    grows = all(case("stiff", s).force_grms_n > case("flexible", s).force_grms_n for s in ("coupled", "decoupled"))
    assert finds["force_error_grows_with_stiffness"]["holds"] == grows
    better = all(case(e, "coupled").position_grms_m < case(e, "decoupled").position_grms_m for e in ("flexible", "stiff"))
    assert finds["coupled_better_position"]["holds"] == better


def test_paper_findings_hold_on_the_quick_set(quick):
    """Of the paper's findings, those the quick set can show (tolerances: strict inequalities)."""
    out, _ = quick
    runs = pd.read_csv(out / "runs.csv")
    assert runs["contact"].all()

    def case(exp, s):
        return runs[(runs.experiment == exp) & (runs.strategy == s)].iloc[0]

    for s in ("coupled", "decoupled"):  # force error grows with stiffness
        assert case("stiff", s).force_grms_n > case("flexible", s).force_grms_n
    for e in ("flexible", "stiff"):  # coupled better in position
        assert case(e, "coupled").position_grms_m < case(e, "decoupled").position_grms_m
