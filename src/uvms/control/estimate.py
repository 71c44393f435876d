"""What a controller computes from measurements with its own estimated model.

Controllers never see the plant's model: they are given an estimate (by default the nominal
model with documented parameter errors, see ``uvms.scenario.Mismatch``) and the
sensor readings of :class:`uvms.sim.Measurement`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from uvms.control import kernels as CK
from uvms.control.kernels import TaskState
from uvms.dynamics import kernels as K
from uvms.dynamics.fastcall import bind, f64


@dataclass
class Snapshot:
    """Estimated quantities at one control tick (world-aligned unless a name says otherwise)."""

    p_WE: np.ndarray  # end-effector position
    v_WE: np.ndarray  # end-effector linear velocity
    J: np.ndarray  # 3 x nv linear end-effector Jacobian
    Jdot_v: np.ndarray  # dJ/dt v, 3
    M: np.ndarray  # nv x nv
    b: np.ndarray  # nv bias forces C v + D v + g
    R_WB: np.ndarray
    rpy: np.ndarray  # vehicle roll, pitch, yaw
    p_WA: np.ndarray  # arm base point
    f_W: np.ndarray  # measured contact force on the end-effector, world frame


class ModelView:
    """Kinematics and dynamics of the controller's estimated model at measured states."""

    FD_STEP = 1e-4  # s, of J_dot v by a forward difference along v

    def __init__(self, model):
        self.model = model
        self.data = model.create_data()
        self._J6 = np.zeros((6, model.nv))
        nq, nv = model.nq, model.nv
        self._scratch = K.TaskScratch(qh=np.zeros(nq), zero_v=np.zeros(nv), zero6=np.zeros(6), J6=self._J6)
        self._task_state = None
        self._ts = TaskState(
            J=np.zeros((3, nv)),
            Jn=np.zeros((3, nv)),
            M=np.zeros((nv, nv)),
            b=np.zeros(nv),
            g=np.zeros(nv),
            h=self.FD_STEP,
            R_ee=np.array(model.R_ee, dtype=float),
            p_ee=np.array(model.p_ee, dtype=float),
            Rw=self.data.W.Rw,
            pw=self.data.W.pw,
            ee_body=int(model.ee_body),
        )

    def task_state(self, q: np.ndarray, v: np.ndarray) -> TaskState:
        """J, J at q (+) h v, M, b and g at (q, v) in one compiled call; leaves the kinematics at q
        (``self.data.W``, whose world poses the TaskState holds too). The returned buffers are
        overwritten by the next call."""
        ts = self._ts
        args = (self.data.P, self.data.W, f64(q), f64(v), self._scratch, ts)
        if self._task_state is None:  # bound to the first call's types (uvms.dynamics.fastcall)
            self._task_state = bind(K.task_state, *args)
        self._task_state(*args)
        return ts

    def _jac(self, q: np.ndarray) -> np.ndarray:
        P, W = self.data.P, self.data.W
        K.kinematics(P, W, q)
        K.ee_jacobian(P, W, self._J6)
        return self._J6[:3].copy()

    def snapshot(self, q: np.ndarray, v: np.ndarray, wrench_E: np.ndarray) -> Snapshot:
        """Everything at (q, v) and the wrist reading as arrays of their own (the compiled ticks
        read task_state's buffers instead)."""
        m = self.model
        ts = self.task_state(q, v)
        W = self.data.W
        p_WE, v_WE, Jdot_v, R_WB, rpy, f_W = CK.ee_quantities(ts, v, np.asarray(wrench_E, dtype=float))
        return Snapshot(
            p_WE=p_WE,
            v_WE=v_WE,
            J=ts.J.copy(),
            Jdot_v=Jdot_v,
            M=ts.M.copy(),
            b=ts.b.copy(),
            R_WB=R_WB,
            rpy=rpy,
            p_WA=W.pw[0] + R_WB @ m.p_parent[1],
            f_W=f_W,
        )


class OdometryHold:
    """Where a controller holds still in contact (REP 105's map and odom frames).

    With sensing on, the measurement carries two estimates of the vehicle: ``q``/``v`` on the map
    (with the absolute position fixes: bounded error, but it jumps and wanders with every 1 Hz
    fix) and ``q_odom``/``v_odom`` on the odometry (no fixes: continuous, drifting slowly). The
    approach uses the map, to find the goal. From the first tick in contact on, the map-to-odom
    offset is frozen and the controller sees the odometry shifted by it: the same pose at that
    tick, then the odometry's smooth motion, so its references are held still in the odom frame.
    The offset is a translation: both estimates take the same attitude readings (the AHRS), and
    the fixes are positions only. ``enabled=False`` (or a measurement without odometry) passes the
    map estimate through."""

    def __init__(self, enabled: bool = True):
        self.enabled = bool(enabled)
        self.offset_W: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the frozen offset: the next contact freezes a new one."""
        self.offset_W = None

    @property
    def active(self) -> bool:
        return self.offset_W is not None

    def __call__(self, meas, in_contact: bool):
        """The measurement the controller acts on: ``meas`` itself before contact, afterwards the
        odometry shifted by the offset frozen at the first tick with ``in_contact``."""
        if not self.enabled or getattr(meas, "q_odom", None) is None:
            return meas
        if self.offset_W is None:
            if not in_contact:
                return meas
            self.offset_W = meas.q[:3] - meas.q_odom[:3]
        q = np.array(meas.q_odom, dtype=float)
        q[:3] += self.offset_W
        return dataclasses.replace(meas, q=q, v=np.array(meas.v_odom, dtype=float))
