"""Public dynamics functions, ``f(model, data, q, v, ...)`` in Pinocchio's style.

All quantities are SI. ``q`` (13): vehicle position p_WB (NED world), vehicle attitude quaternion
(x, y, z, w), 6 joint angles. ``v`` (12): v_B and omega_B (vehicle body frame, FRD), 6 joint
rates. ``tau`` (12): generalised forces in the layout of ``v``.
"""
from __future__ import annotations

import numpy as np

from uvms.dynamics import kernels as K


def _arr(name: str, x, n: int) -> np.ndarray:
    a = np.ascontiguousarray(x, dtype=float)
    if a.shape != (n,):
        raise ValueError(f"{name}: expected a vector of length {n}, got shape {a.shape}")
    return a


def _q(model, q) -> np.ndarray:
    q = _arr("q", q, model.nq)
    n = np.linalg.norm(q[3:7])
    if not n > 0:
        raise ValueError("q[3:7]: the attitude quaternion (x, y, z, w) must be non-zero")
    return q


def mass_matrix(model, data, q) -> np.ndarray:
    """Generalised inertia M(q), nv x nv: rigid body plus added mass when the model has it."""
    data.check(model)
    K.kinematics(data.P, data.W, _q(model, q))
    K.crba(data.P, data.W)
    return data.W[7].copy()


def inverse_dynamics(model, data, q, v, a) -> np.ndarray:
    """tau = M(q) a + C(v) v + D(v) v + g(q) (RNEA with all enabled terms)."""
    data.check(model)
    q = _q(model, q)
    tau = np.zeros(model.nv)
    K.kinematics(data.P, data.W, q)
    K.rnea(data.P, data.W, q, _arr("v", v, model.nv), _arr("a", a, model.nv), data.zero6, tau)
    return tau


def bias_forces(model, data, q, v) -> np.ndarray:
    """b(q, v) = C(v) v + D(v) v + g(q) with the model's enabled terms (joint friction included)."""
    return inverse_dynamics(model, data, q, v, np.zeros(model.nv))


def forward_dynamics(model, data, q, v, tau, f_ee_W=None) -> np.ndarray:
    """Generalised acceleration dv = M^{-1} (tau - b(q, v) + J^T f), f a force at the end-effector.

    ``f_ee_W`` is an optional force (3) applied at the end-effector point, world frame.
    """
    data.check(model)
    q = _q(model, q)
    fe = np.zeros(6)
    if f_ee_W is not None:
        fe[:3] = _arr("f_ee_W", f_ee_W, 3)
    dv = np.zeros(model.nv)
    ok = K.forward_dynamics(data.P, data.W, q, _arr("v", v, model.nv), _arr("tau", tau, model.nv), fe, dv)
    if not ok:
        raise ValueError("forward_dynamics: the mass matrix is not positive definite at this q")
    return dv


def end_effector_pose(model, data, q) -> np.ndarray:
    """4x4 homogeneous pose T_WE of the end-effector frame in the world frame."""
    data.check(model)
    K.kinematics(data.P, data.W, _q(model, q))
    Rw, pw = data.W[1], data.W[2]
    ie = model.ee_body
    T = np.eye(4)
    T[:3, :3] = Rw[ie] @ model.R_ee
    T[:3, 3] = pw[ie] + Rw[ie] @ model.p_ee
    return T


def end_effector_jacobian(model, data, q) -> np.ndarray:
    """6 x nv Jacobian J_WE: [linear; angular] velocity of the end-effector point, world-aligned."""
    data.check(model)
    K.kinematics(data.P, data.W, _q(model, q))
    K.ee_jacobian(data.P, data.W, data.J)
    return data.J.copy()


def body_poses(model, data, q) -> tuple[np.ndarray, np.ndarray]:
    """World rotations (nb, 3, 3) and positions (nb, 3) of every body frame."""
    data.check(model)
    K.kinematics(data.P, data.W, _q(model, q))
    return data.W[1].copy(), data.W[2].copy()


def kinetic_energy(model, data, q, v) -> float:
    """1/2 v^T M(q) v, rigid body plus fluid (added-mass) kinetic energy, J."""
    M = mass_matrix(model, data, q)
    v = _arr("v", v, model.nv)
    return 0.5 * float(v @ M @ v)
