"""The joint trajectories of a pool recording, fitted: a cubic smoothing spline per joint
(:func:`scipy.interpolate.make_smoothing_spline`, penalty ``lam`` on the integrated squared second
derivative), the smoothest of ``lam`` = :data:`JOINT_SMOOTHING`, ``JOINT_SMOOTHING / 3``, ...
(down to 1e-8 s^3) whose RMS misfit to the recording is at most :data:`JOINT_FIT_TARGET_DEG`.
Positions, rates and accelerations come from the spline, held constant (rates and
accelerations zero) outside the record. The replays (:mod:`uvms.experiments.replay`) and the
StationKeep environment's pool trajectories use the same fit."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import make_smoothing_spline

from uvms.recordings import hinsdale as H

JOINT_SMOOTHING = 1.0e-4  # s^3, the smoothest spline tried (accelerations <= ~20 rad/s^2)
JOINT_FIT_TARGET_DEG = 0.25  # RMS misfit aimed at per joint
JOINT_FIT_LIMIT_DEG = 0.5  # the target: the recorded angles are reproduced to 0.5 deg RMS or better


@dataclass(frozen=True)
class JointFit:
    """Smoothing-spline fit of the recorded joint angles, in the model's joint order."""

    names: tuple[str, ...]
    splines: tuple
    t0: float
    t1: float
    rms_deg: np.ndarray  # (nj,) RMS of fit minus recording

    def __call__(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd) at times ``t`` (n,), each (n, nj); held outside the record."""
        t = np.asarray(t, dtype=float)
        tc = np.clip(t, self.t0, self.t1)
        inside = ((t >= self.t0) & (t <= self.t1))[:, None]
        q = np.column_stack([s(tc) for s in self.splines])
        qd = np.column_stack([s(tc, 1) for s in self.splines]) * inside
        qdd = np.column_stack([s(tc, 2) for s in self.splines]) * inside
        return q, qd, qdd


def fit_joints(run: H.Run, joint_names, lam: float = JOINT_SMOOTHING) -> JointFit:
    """Fit every model joint's recorded angle, on the recorder's clock (module docstring)."""
    Q = run.joint_matrix(joint_names)
    t = run.t_joint
    splines, rms = [], []
    for k in range(Q.shape[1]):
        lk = lam
        while True:
            s = make_smoothing_spline(t, Q[:, k], lam=lk)
            e = math.degrees(float(np.sqrt(np.mean((s(t) - Q[:, k]) ** 2))))
            if e <= JOINT_FIT_TARGET_DEG or lk < 1e-8:
                break
            lk /= 3.0
        splines.append(s)
        rms.append(e)
    return JointFit(tuple(joint_names), tuple(splines), float(t[0]), float(t[-1]), np.array(rms))
