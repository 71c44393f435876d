"""The log of one simulation run, sampled at the control rate."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

STATE_COLUMNS_Q = ["x", "y", "z", "qx", "qy", "qz", "qw"]
STATE_COLUMNS_V = ["u", "v", "w", "p", "q", "r"]
TAU_COLUMNS = ["X", "Y", "Z", "K", "M", "N"]


@dataclass
class TimeSeries:
    """Time series of a run. Columns of :meth:`to_pandas` (SI units):

    ``t``; vehicle pose ``x, y, z`` (p_WB, NED, m) and ``qx, qy, qz, qw``; ``roll, pitch, yaw``
    (rad, ZYX); body velocities ``u, v, w, p, q, r``; joints ``q_<joint>``, ``qd_<joint>``;
    commands ``tau_X .. tau_N`` (vehicle, body frame) and ``tau_<joint>``; contact force on
    the end-effector ``fx, fy, fz`` (world); end-effector position ``ee_x, ee_y, ee_z`` (world);
    then whatever the controller logged.
    """

    model_name: str
    joint_names: tuple[str, ...]
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    f_contact_W: np.ndarray
    p_WE: np.ndarray
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    dt: float = 1e-3
    control_rate: float = 10.0

    def rpy(self) -> np.ndarray:
        """Vehicle roll, pitch, yaw (ZYX Euler angles, rad) at each sample."""
        from uvms.rotations import rpy_from_quat

        return rpy_from_quat(self.q[:, 3:7]).reshape(-1, 3)

    def columns(self) -> dict[str, np.ndarray]:
        """The columns of :meth:`to_pandas` as a dict of 1-D arrays, in order (no pandas needed)."""
        cols: dict[str, np.ndarray] = {"t": self.t}
        for i, c in enumerate(STATE_COLUMNS_Q):
            cols[c] = self.q[:, i]
        rpy = self.rpy()
        for i, c in enumerate(["roll", "pitch", "yaw"]):
            cols[c] = rpy[:, i]
        for i, c in enumerate(STATE_COLUMNS_V):
            cols[c] = self.v[:, i]
        for j, name in enumerate(self.joint_names):
            cols[f"q_{name}"] = self.q[:, 7 + j]
        for j, name in enumerate(self.joint_names):
            cols[f"qd_{name}"] = self.v[:, 6 + j]
        for i, c in enumerate(TAU_COLUMNS):
            cols[f"tau_{c}"] = self.tau[:, i]
        for j, name in enumerate(self.joint_names):
            cols[f"tau_{name}"] = self.tau[:, 6 + j]
        for i, c in enumerate("xyz"):
            cols[f"f{c}"] = self.f_contact_W[:, i]
        for i, c in enumerate("xyz"):
            cols[f"ee_{c}"] = self.p_WE[:, i]
        for k, a in self.extra.items():
            cols[k] = a
        return cols

    def to_pandas(self):
        """The time series as a :class:`pandas.DataFrame` (columns: see the class docstring)."""
        from uvms.extras import require

        with require("studies", "TimeSeries.to_pandas"):
            import pandas as pd

        return pd.DataFrame(self.columns())

    def to_csv(self, path: str | Path) -> Path:
        """Write :meth:`to_pandas` to ``path`` as CSV (no index); returns the path."""
        path = Path(path)
        self.to_pandas().to_csv(path, index=False)
        return path

    def to_parquet(self, path: str | Path) -> Path:
        """Write :meth:`to_pandas` to ``path`` as Parquet (no index); returns the path."""
        path = Path(path)
        self.to_pandas().to_parquet(path, index=False)
        return path


class Recorder:
    """Pre-allocated log of one run at the control rate: :meth:`record` a row per control tick,
    :meth:`result` the :class:`TimeSeries` of the rows recorded so far."""

    def __init__(self, model, n: int):
        self.model = model
        self.t = np.zeros(n)
        self.q = np.zeros((n, model.nq))
        self.v = np.zeros((n, model.nv))
        self.tau = np.zeros((n, model.nv))
        self.f = np.zeros((n, 3))
        self.p_ee = np.zeros((n, 3))
        self.extra: dict[str, np.ndarray] = {}
        self.n = 0
        self.ie, self.r_ee = model.ee_body, np.asarray(model.p_ee, dtype=float)
        self._W = self._pw = self._Rw = None  # the end-effector body's rows of the last workspace recorded from

    def record(self, k, t, q, v, tau, f_W, data, extra):
        """Row k; ``data`` holds the kinematics at q (Simulator.sense computed them)."""
        self.t[k], self.q[k], self.v[k], self.tau[k], self.f[k] = t, q, v, tau, f_W
        W = data.W
        if W is not self._W:  # (the kernels write the kinematics into W's arrays in place: these rows stay theirs)
            self._W, self._pw, self._Rw = W, W.pw[self.ie], W.Rw[self.ie]
        np.add(self._pw, self._Rw @ self.r_ee, out=self.p_ee[k])  # (into the row: no temporary)
        cols = self.extra
        for key, val in extra.items():
            arr = cols.get(key)
            if arr is None:
                arr = cols[key] = np.full(len(self.t), np.nan)
            arr[k] = val
        self.n = k + 1

    def result(self, dt, control_rate) -> TimeSeries:
        n = self.n
        return TimeSeries(
            model_name=self.model.name,
            joint_names=self.model.joint_names,
            t=self.t[:n],
            q=self.q[:n],
            v=self.v[:n],
            tau=self.tau[:n],
            f_contact_W=self.f[:n],
            p_WE=self.p_ee[:n],
            extra={k: a[:n] for k, a in self.extra.items()},
            dt=dt,
            control_rate=control_rate,
        )
