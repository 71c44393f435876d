"""What a controller computes from measurements with its own estimated model.

Controllers never see the plant's model: they are given an estimate (by default the nominal
model with documented parameter errors, see ``uvms.experiments.scenario.Mismatch``) and the
sensor readings of :class:`uvms.sim.Measurement`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uvms.dynamics import kernels as K


def quat_to_R(qx, qy, qz, qw) -> np.ndarray:
    R = np.zeros((3, 3))
    K.quat_to_R(qx, qy, qz, qw, R)
    return R


def rpy_from_R(R: np.ndarray) -> np.ndarray:
    """ZYX Euler angles (roll, pitch, yaw) of R_WB, rad."""
    pitch = -math.asin(max(-1.0, min(1.0, R[2, 0])))
    roll = math.atan2(R[2, 1], R[2, 2])
    yaw = math.atan2(R[1, 0], R[0, 0])
    return np.array([roll, pitch, yaw])


def euler_rate_to_body(rpy: np.ndarray) -> np.ndarray:
    """T^{-1}(Theta): body angular velocity = T^{-1} d(rpy)/dt (Fossen 2011, Eq. 2.29)."""
    phi, theta = rpy[0], rpy[1]
    cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
    return np.array([[1.0, 0.0, -st], [0.0, cf, ct * sf], [0.0, -sf, ct * cf]])


def sigmoid(x, width):
    """Smooth replacement of sign(x) (paper Sec. 3.2): tanh(x / width), elementwise."""
    return np.tanh(np.asarray(x) / width)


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
    R_WE: np.ndarray
    rpy: np.ndarray  # vehicle roll, pitch, yaw
    p_WA: np.ndarray  # arm base point
    f_W: np.ndarray  # measured contact force on the end-effector, world frame


class ModelView:
    """Kinematics and dynamics of the controller's estimated model at measured states."""

    def __init__(self, model):
        self.model = model
        self.data = model.create_data()
        self._J6 = np.zeros((6, model.nv))

    def _jac(self, q: np.ndarray) -> np.ndarray:
        P, W = self.data.P, self.data.W
        K.kinematics(P, W, q)
        K.ee_jacobian(P, W, self._J6)
        return self._J6[:3].copy()

    def integrate(self, q: np.ndarray, v: np.ndarray, h: float) -> np.ndarray:
        """q (+) h v on the configuration manifold (first order, for finite differences)."""
        out = q.copy()
        qx, qy, qz, qw = q[3:7]
        wx, wy, wz = v[3:6]
        R = quat_to_R(qx, qy, qz, qw)
        out[:3] += h * (R @ v[:3])
        out[3:7] += (0.5 * h) * np.array([qw * wx + qy * wz - qz * wy, qw * wy + qz * wx - qx * wz,
                                          qw * wz + qx * wy - qy * wx, -qx * wx - qy * wy - qz * wz])
        out[3:7] /= math.sqrt(out[3] ** 2 + out[4] ** 2 + out[5] ** 2 + out[6] ** 2)
        out[7:] += h * v[6:]
        return out

    def restoring(self, q: np.ndarray) -> np.ndarray:
        """g(q): the generalised weight and buoyancy (bias forces at rest)."""
        m = self.model
        P, W = self.data.P, self.data.W
        g = np.zeros(m.nv)
        K.kinematics(P, W, q)
        K.rnea(P, W, q, np.zeros(m.nv), np.zeros(m.nv), np.zeros(6), g)
        return g

    def snapshot(self, q: np.ndarray, v: np.ndarray, wrench_E: np.ndarray) -> Snapshot:
        m = self.model
        P, W = self.data.P, self.data.W
        h = 1e-4
        J_next = self._jac(self.integrate(q, v, h))
        J = self._jac(q)  # leaves the kinematics at q
        Rw, pw = W.Rw, W.pw
        ie = m.ee_body
        R_WB = Rw[0].copy()
        R_WE = Rw[ie] @ m.R_ee
        p_WE = pw[ie] + Rw[ie] @ m.p_ee
        p_WA = pw[0] + R_WB @ m.p_parent[1]
        M = np.zeros((m.nv, m.nv))
        K.crba(P, W)
        M[:] = W.M
        b = np.zeros(m.nv)
        K.rnea(P, W, q, v, np.zeros(m.nv), np.zeros(6), b)
        return Snapshot(
            p_WE=p_WE, v_WE=J @ v, J=J, Jdot_v=(J_next - J) @ v / h, M=M, b=b, R_WB=R_WB,
            R_WE=R_WE, rpy=rpy_from_R(R_WB), p_WA=p_WA, f_W=R_WE @ np.asarray(wrench_E[:3]),
        )
