"""The scenario of a run: the paper's reach-and-push (Section 4) and what judges it.

One package holds what every run, sweep, study, environment and report shares:

- :mod:`uvms.scenario.config`: the configuration (:class:`ScenarioConfig`, every key of a run,
  validated), the keys a run would not use, the controllers' view of the task
  (:func:`contact_goal`) and the start and working postures;
- :mod:`uvms.scenario.metrics`: the summary's figures and the verdict (:class:`SuccessCriteria`,
  :func:`judge`);
- :mod:`uvms.scenario.push`: the reach-and-push as an episode task (:class:`ReachAndPush`);
- :mod:`uvms.scenario.runs`: a scenario built (:func:`setup`, :class:`Setup`), the built-in
  strategy's controller and one run (:func:`run_scenario`, :class:`ScenarioRun`);
- :mod:`uvms.scenario.feasibility`: the largest force a strategy can hold at a goal, before
  simulating.

The names below are imported on first use (PEP 562), so that ``uvms.scenario.feasibility``
alone does not load the scenario's setup and its controllers.

Example::

    from uvms.scenario import run_scenario

    run = run_scenario({"strategy": "coupled", "goal": [2, 0, -2], "stiffness": 1e5, "force_des": 50})
    print(run.summary["success"], run.summary["force_grms_n"])
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from uvms.lazy import lazy_names

if TYPE_CHECKING:  # the names for type checkers and the reference; at run time, __getattr__
    from uvms.scenario.config import (
        BUILT_IN_KEYS,
        SENSOR_KEYS,
        CurrentVariation,
        Mismatch,
        ScenarioConfig,
        WavesConfig,
        contact_goal,
        model_defaults,
        parse_config,
        postures,
        unused_keys,
    )
    from uvms.scenario.metrics import CRITERIA, SuccessCriteria, grms, hold_metrics, judge, push_metrics
    from uvms.scenario.push import NO_REFERENCE, ReachAndPush
    from uvms.scenario.runs import (
        ScenarioRun,
        Setup,
        build,
        check_goal,
        run_episode,
        run_scenario,
        setup,
        strategy_controller,
    )

_WHERE = {
    **dict.fromkeys(
        (
            "BUILT_IN_KEYS",
            "SENSOR_KEYS",
            "CurrentVariation",
            "Mismatch",
            "ScenarioConfig",
            "WavesConfig",
            "contact_goal",
            "model_defaults",
            "parse_config",
            "postures",
            "unused_keys",
        ),
        "uvms.scenario.config",
    ),
    **dict.fromkeys(
        ("CRITERIA", "SuccessCriteria", "grms", "hold_metrics", "judge", "push_metrics"), "uvms.scenario.metrics"
    ),
    **dict.fromkeys(("NO_REFERENCE", "ReachAndPush"), "uvms.scenario.push"),
    **dict.fromkeys(
        ("ScenarioRun", "Setup", "build", "check_goal", "run_episode", "run_scenario", "setup", "strategy_controller"),
        "uvms.scenario.runs",
    ),
}

__all__ = [
    "BUILT_IN_KEYS",
    "CRITERIA",
    "CurrentVariation",
    "Mismatch",
    "NO_REFERENCE",
    "ReachAndPush",
    "SENSOR_KEYS",
    "ScenarioConfig",
    "ScenarioRun",
    "Setup",
    "SuccessCriteria",
    "WavesConfig",
    "build",
    "check_goal",
    "contact_goal",
    "grms",
    "hold_metrics",
    "judge",
    "model_defaults",
    "parse_config",
    "postures",
    "push_metrics",
    "run_episode",
    "run_scenario",
    "setup",
    "strategy_controller",
    "unused_keys",
]


__getattr__, __dir__ = lazy_names("uvms.scenario", globals(), _WHERE)
