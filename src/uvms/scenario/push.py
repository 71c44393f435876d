"""The paper's reach-and-push (Section 4) as an episode task."""

from __future__ import annotations

import numpy as np

from uvms.episode import EpisodeResult, Physics, Task
from uvms.model import Model, load_model
from uvms.scenario.config import ScenarioConfig, contact_goal, parse_config, postures
from uvms.scenario.metrics import CRITERIA, SuccessCriteria, judge, push_metrics
from uvms.sim import PlaneContact

NO_REFERENCE = {"ref_x": float("nan"), "ref_y": float("nan"), "ref_z": float("nan")}


class ReachAndPush(Task):
    """The paper's reach-and-push (Section 4) as a :class:`uvms.Task`, built from a
    :class:`ScenarioConfig`: the contact plane through the goal (normal ``contact_goal.normal_W``,
    stiffness ``stiffness``, damping ``contact_damping``), the start posture (``initial_q``), the
    columns every run logs (``f_n``, ``force_active``, ``ref_x``, ``ref_y``, ``ref_z``: a
    controller that logs them keeps its own; for one that does not, the contact force along the
    normal, force control "active" while in contact, and no reference, NaN), the metrics of
    docs/scenario.md and the verdict with every reason (``criteria``, :class:`SuccessCriteria`).
    The episode ends early only when it diverges."""

    def __init__(self, config: ScenarioConfig | dict, criteria: SuccessCriteria = CRITERIA):
        super().__init__(parse_config(config))
        self.criteria = criteria
        self.contact_goal = contact_goal(self.config)
        n = np.asarray(self.contact_goal.normal_W, dtype=float)
        self._n_W = n / np.linalg.norm(n)
        self._model: Model | None = None

    def contacts(self, model) -> tuple:
        """The object: a plane through the goal with the scenario's normal, stiffness and damping."""
        cfg = self.config
        return (
            PlaneContact(
                tuple(cfg.goal),
                self.contact_goal.normal_W,
                cfg.stiffness,
                cfg.contact_damping,
                friction=cfg.friction_pair,
            ),
        )

    def initial_q(self, model) -> np.ndarray:
        """The vehicle level and at rest with the arm base at the world origin, the arm at its
        start posture (:func:`postures`)."""
        start, _ = postures(self.config, model)
        q0 = model.neutral()
        q0[:3] = -model.arm_base_B
        q0[7:] = start
        return q0

    def initialize_episode(self, physics: Physics, rng) -> None:
        """Put the UVMS at rest at :meth:`initial_q` (``rng`` is not used: the start is
        deterministic)."""
        self._model = physics.model
        self._sensing = getattr(physics.simulator, "sensing", None)
        self._collisions = getattr(physics.simulator, "collisions", None)  # whole-body contact's record
        physics.reset(self.initial_q(physics.model))

    def log(self, physics: Physics) -> dict[str, float]:
        """The task's columns: the normal force ``f_n``, ``force_active`` (in contact) and no
        reference (NaN; a built-in controller logs its own)."""
        f_n = float(self._n_W @ physics.f_W)
        return {"f_n": f_n, "force_active": float(f_n > 0.0), **NO_REFERENCE}

    def metrics(self, result: EpisodeResult) -> dict:
        """The figures of docs/scenario.md (:func:`push_metrics`)."""
        sensing = getattr(self, "_sensing", None)
        out = push_metrics(
            self.config,
            self._model or load_model(self.config.model),
            result.result,
            self.criteria,
            navigation=sensing.navigation() if sensing is not None else None,
        )
        record = getattr(self, "_collisions", None)
        if record is not None and self.config.whole_body:
            out["collisions"] = record()
        return out

    def verdict(self, result: EpisodeResult) -> tuple[bool, list[str]]:
        """Every failed criterion (:func:`judge`), after the termination's (a divergence)."""
        reasons = list(result.termination) + judge(self.config, result.metrics, self.criteria)
        return not reasons, reasons

    def report(self, result: EpisodeResult) -> str:
        """The lines ``uvms run`` prints for ``result``: contact, force, errors, holding still, the
        verdict."""
        m = result.metrics

        def num(x, fmt):
            return "n/a" if x is None or x != x else format(x, fmt)

        from uvms.files import seconds

        verdict = "success" if result.success else f"FAILED: {result.reason or 'see summary.json'}"
        contact = f"contact at {seconds(m['contact_time_s'])}" if m.get("contact") else "no contact"
        hits = m.get("collisions")  # whole-body contact: the bodies that touched, also when allowed
        where = [f"{c['body']} at {c['first_time_s']:.2f} s" for c in hits or ()]
        touched = f", collisions: {', '.join(where)}" if where else ""
        return (
            f"{contact}, steady force {num(m['steady_force_n'], '.1f')} N "
            f"(F_des {m['force_des']:g} N), position GRMS {num(m['position_grms_m'], '.3f')} m, force GRMS "
            f"{num(m['force_grms_n'], '.2f')} N, joint limits hit: {', '.join(m['joint_limit_hits']) or 'none'}"
            f"{touched}, wall {seconds(result.wall_time_s)}; {verdict}"
        )
