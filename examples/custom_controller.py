"""A complete controller of your own, run in an episode (``uvms.Episode``, the loop of ``uvms run``).

``HoldPose`` keeps the vehicle where it starts (position and attitude) and the arm at its
starting joint angles: a PD law on each, plus the weight and buoyancy its own model predicts
(``uvms.bias_forces`` at zero velocity is g(q)), clipped to the thrusters' and drives' limits.
It sees only what a real controller sees: the measurement (``uvms.Measurement``: time, q, v,
the wrist force sensor) and the model it is given, which need not be the plant's.

Run it::

    python examples/custom_controller.py            # 20 s held, next to 20 s uncontrolled
    uvms run --controller examples/custom_controller.py:HoldPose --goal 2 0 -2 --stiffness 1e4 --force 50 --duration 20

With ``uvms run`` the class is built as ``HoldPose(model, task)``: the scenario's estimated
model and its contact task (goal, normal, F_des), which this controller ignores.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

import uvms


class HoldPose:
    """Hold the vehicle's initial pose and the arm's initial joint angles (a ``uvms.Controller``)."""

    def __init__(
        self, model, task=None, kp_lin=200.0, kd_lin=300.0, kp_ang=150.0, kd_ang=100.0, kp_joint=40.0, kd_joint=8.0
    ):
        self.model = model
        self.data = model.create_data()
        self.gains = (kp_lin, kd_lin, kp_ang, kd_ang, kp_joint, kd_joint)
        self.lim = np.concatenate(
            [np.asarray(model.vehicle_force_limits, float), np.asarray(model.effort_limit, float)]
        )
        self.lim[self.lim <= 0] = 0.0  # an unactuated axis (roll) gets nothing
        self._err = 0.0

    def reset(self, meas: uvms.Measurement) -> None:
        """Called once with the first measurement: the pose to hold."""
        self.p0_W = meas.q[:3].copy()
        self.R0_WB = Rotation.from_quat(meas.q[3:7])  # x, y, z, w: SciPy's order too
        self.q0_arm = meas.q[7:].copy()

    def __call__(self, meas: uvms.Measurement) -> np.ndarray:
        kp_lin, kd_lin, kp_ang, kd_ang, kp_joint, kd_joint = self.gains
        q, v = meas.q, meas.v
        R_WB = Rotation.from_quat(q[3:7])
        e_W = self.p0_W - q[:3]
        tau = np.zeros(self.model.nv)
        tau[:3] = R_WB.inv().apply(kp_lin * e_W) - kd_lin * v[:3]  # body-frame force
        tau[3:6] = kp_ang * (R_WB.inv() * self.R0_WB).as_rotvec() - kd_ang * v[3:6]
        tau[6:] = kp_joint * (self.q0_arm - q[7:]) - kd_joint * v[6:]
        tau += uvms.bias_forces(self.model, self.data, q, np.zeros(self.model.nv))  # g(q) of our model
        self._err = float(np.linalg.norm(e_W))
        return np.clip(tau, -self.lim, self.lim)

    def log(self) -> dict[str, float]:
        """Scalars recorded at every tick (columns of ``TimeSeries.to_pandas()``)."""
        return {"hold_error_m": self._err}


def main(duration: float = 20.0) -> dict:
    plant = uvms.load_model("nessie-hdt")
    model = plant.perturbed(mass_scale=1.03, volume_scale=1.01)  # the controller's own estimate
    q0 = plant.neutral()
    q0[7:] = [0.0, -0.4, 1.2, 0.0, -0.8, 0.0]
    sim = uvms.Simulator(plant, dt=1e-3, control_rate=10.0)
    out = {}
    for name, ctrl in (("held", HoldPose(model)), ("uncontrolled", uvms.ZeroController(plant.nv))):
        res = uvms.Episode(sim, uvms.StartAt(q0), ctrl).run(duration).result  # the log (uvms.TimeSeries)
        out[name] = {
            "drift_m": float(np.linalg.norm(res.q[-1, :3] - q0[:3])),
            "tilt_deg": float(np.degrees(Rotation.from_quat(res.q[-1, 3:7]).magnitude())),
            "arm_error_rad": float(np.max(np.abs(res.q[-1, 7:] - q0[7:]))),
        }
    for name, r in out.items():
        print(
            f"{name:>12}: vehicle drift {r['drift_m']:.3f} m, tilt {r['tilt_deg']:.2f} deg, "
            f"largest joint error {r['arm_error_rad']:.3f} rad after {duration:g} s"
        )
    return out


if __name__ == "__main__":
    main()
