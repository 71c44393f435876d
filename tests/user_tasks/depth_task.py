"""A user's own Task, outside src/: keep the vehicle near its start depth while the built-in
controller works (tests/test_episode_scenario.py runs it through ``uvms run --task``)."""

import numpy as np

import uvms


class KeepDepth(uvms.Task):
    """Start as the scenario does (arm stowed, vehicle level), no object in the water; log the
    depth error; succeed when it stays within ``tolerance_m``."""

    tolerance_m = 0.5

    def initialize_episode(self, physics, rng):
        from uvms.scenario import ReachAndPush

        q0 = ReachAndPush(self.config).initial_q(physics.model)
        self.z0 = q0[2]
        physics.reset(q0)

    def log(self, physics):
        return {"depth_error_m": float(physics.q[2] - self.z0)}

    def metrics(self, result):
        e = result.result.extra["depth_error_m"]
        return {"max_depth_error_m": float(np.max(np.abs(e))), "final_depth_error_m": float(e[-1])}

    def verdict(self, result):
        reasons = list(result.termination)
        if result.max_depth_error_m > self.tolerance_m:
            reasons.append(f"depth off by {result.max_depth_error_m:.2f} m > {self.tolerance_m:g} m")
        return not reasons, reasons
