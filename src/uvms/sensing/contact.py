"""The arm as a navigation sensor: contact-aided navigation (docs/sensing.md).

While the end-effector sticks to a fixed object the contact point does not move, and the joint
encoders and the attitude give the vehicle's position relative to it. The navigation's filters
then carry the contact point as three more error states (:meth:`VehicleEKF.contact_enter
<uvms.sensing.navigation.VehicleEKF.contact_enter>`) and take every encoder reading as the
measurement ``r_B = R_WB^T (c_W - p_W)``, the tool point in the vehicle frame by the arm's
forward kinematics (:class:`ArmKinematics`), with the noise of the encoders' resolution through
the arm's Jacobian and the model file's kinematic sigma.

:class:`StickDetector` says when: from the wrist force sensor's tared, filtered reading (the
normal force, the ratio of tangential to normal force, the normal force's rate) and the
end-effector's speed by the encoders and the estimate; never from the plant. It enters after
every condition has held for the model file's dwell, and releases at lift-off, at a tangential
force beyond the slip ratio, at a tangential speed beyond the bound, or when the filter's gate
has rejected ``release_rejections`` contact measurements in a row (the point has moved).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from uvms.dynamics import api


class ContactFigures(NamedTuple):
    """The model file's ``sensors.contact`` block as plain numbers (uvms.model.schema.ContactAidBlock)."""

    kinematic_sigma_m: float
    point_random_walk_m_sqrt_s: float
    stick_force_n: float
    release_force_n: float
    stick_ratio: float
    slip_ratio: float
    max_force_rate_n_s: float
    max_speed_mps: float
    dwell_s: float
    slip_speed_mps: float
    slip_window_s: float
    release_rejections: int

    @classmethod
    def of(cls, block) -> ContactFigures:
        """From the schema block (every figure's ``value``)."""
        return cls(*(getattr(block, k).value for k in cls._fields))


class ArmKinematics:
    """The tool point in the vehicle frame from the joint angles: ``p_BE(q_joint)``, its 3 x nj
    Jacobian and the tool frame's axes ``R_BE``, on the controller's estimated model (the vehicle
    at the origin, level: world and body axes agree)."""

    def __init__(self, model):
        self.model, self.data = model, model.create_data()
        self._q = np.zeros(model.nq)
        self._q[6] = 1.0  # the identity quaternion (x, y, z, w)

    def pose(self, q_joint) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(p_BE, J_BE, R_BE)`` at the joint angles ``q_joint``."""
        self._q[7:] = q_joint
        T = api.end_effector_pose(self.model, self.data, self._q)
        J = api.end_effector_jacobian(self.model, self.data, self._q)
        return T[:3, 3].copy(), J[:3, 6:].copy(), T[:3, :3].copy()

    def covariance(self, J_BE: np.ndarray, sigma_joint: float, sigma_kin: float) -> np.ndarray:
        """The measurement's covariance, vehicle axes: the joints' noise ``sigma_joint`` (rad, each)
        through the Jacobian, plus ``sigma_kin`` (m) per axis."""
        return sigma_joint**2 * (J_BE @ J_BE.T) + np.eye(3) * sigma_kin**2


class StickState(NamedTuple):
    """The detector at one tick: whether the contact is stuck (the aiding on) and its inputs."""

    stuck: bool
    f_n: float  # normal force, N (the push)
    ratio: float  # tangential over normal force (inf without a push)
    f_rate: float  # the normal force's rate over the dwell, N/s
    speed: float  # the end-effector's estimated speed, m/s
    v_t: float  # its unaided tangential velocity's mean over the slip window, m/s
    why: str  # why the last release happened ("" before any)


class StickDetector:
    """Stick and slip from the wrist force and the end-effector's estimated velocity (module
    docstring). ``normal_W`` the object's normal as the controllers know it (the task's: the
    direction of the push into the object); ``figures`` the model file's ContactFigures.

    :meth:`update` at every control tick; :attr:`intervals` the stick intervals ``[start, end)``
    (``end`` None while stuck) the filters take contact measurements in."""

    def __init__(self, normal_W, figures: ContactFigures):
        n = np.asarray(normal_W, dtype=float)
        self.n_W = n / np.linalg.norm(n)
        self.fig = figures
        self.history: list[tuple[float, float, bool]] = []  # (t, f_n, the conditions) over the dwell
        self.slip: list[tuple[float, np.ndarray]] = []  # (t, the unaided tangential velocity) over the slip window
        self.stuck = False
        self.intervals: list[list] = []  # [start, end or None]
        self.why = ""
        self.release_log: list[str] = []  # why each release happened, in order
        self.rejections = 0  # consecutive contact measurements rejected by the gate (either filter)

    def update(self, t: float, f_W, v_WE, v_WE_unaided=None) -> StickState:
        """Take the tick ``t``: ``f_W`` the wrist force (the environment's on the end-effector,
        world axes, from the tared filtered reading and the estimated attitude), ``v_WE`` the
        end-effector's estimated velocity (world), ``v_WE_unaided`` the same from readings the
        contact aiding does not touch (the DVL's, the gyro's and the drives'; default ``v_WE``):
        the aided estimate holds the point still even as it slips."""
        fig = self.fig
        f_W = np.asarray(f_W, dtype=float)
        f_n = -float(f_W @ self.n_W)  # the object pushes back against the push direction
        f_t = float(np.linalg.norm(f_W + f_n * self.n_W))
        ratio = f_t / f_n if f_n > 0.0 else math.inf
        v = np.asarray(v_WE, dtype=float)
        speed = float(np.linalg.norm(v))
        ok = f_n > fig.stick_force_n and ratio <= fig.stick_ratio and speed <= fig.max_speed_mps
        self.history = [h for h in self.history if h[0] >= t - fig.dwell_s - 1e-9] + [(t, f_n, ok)]
        u = v if v_WE_unaided is None else np.asarray(v_WE_unaided, dtype=float)
        self.slip = [h for h in self.slip if h[0] >= t - fig.slip_window_s - 1e-9] + [
            (t, u - (u @ self.n_W) * self.n_W)
        ]
        t0, f0 = self.history[0][:2]
        # the tangential velocity's mean over the window: the point's drift, not the readings' noise
        v_t = float(np.linalg.norm(np.mean([h[1] for h in self.slip], axis=0)))
        full = t - self.slip[0][0] >= fig.slip_window_s - 1e-9
        span = t - t0
        rate = (f_n - f0) / span if span > 0 else 0.0
        if self.stuck:
            why = ""
            if f_n < fig.release_force_n:
                why = "lift-off"
            elif ratio > fig.slip_ratio:
                why = "tangential force"
            elif v_t > fig.slip_speed_mps and full:
                why = "tangential speed"
            elif self.rejections >= fig.release_rejections:
                why = "gate"
            if why:
                self.release(t, why)
        elif (
            span >= fig.dwell_s - 1e-9
            and all(h[2] for h in self.history)
            and abs(rate) <= fig.max_force_rate_n_s
            and not (full and v_t > fig.slip_speed_mps)  # not while it slides
        ):
            self.stuck, self.rejections = True, 0
            self.intervals.append([t, None])
        return StickState(self.stuck, f_n, ratio, rate, speed, v_t, self.why)

    def release(self, t: float, why: str) -> None:
        """End the stick interval at ``t``, for ``why``."""
        if self.stuck:
            self.stuck, self.why = False, why
            self.release_log.append(why)
            self.intervals[-1][1] = t
            self.history = []

    def active_at(self, stamp: float) -> bool:
        """Whether ``stamp`` lies in a stick interval (the filters' delayed time)."""
        for start, end in reversed(self.intervals):
            if stamp >= start:
                return end is None or stamp < end
        return False

    def gated(self, taken: bool) -> None:
        """A contact measurement taken (``taken``) or rejected by a filter's gate."""
        self.rejections = 0 if taken else self.rejections + 1
