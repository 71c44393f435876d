"""Compiled hot paths of the controllers' tick (issue 9): one call into numba where the tick made
several (each call from Python into a kernel costs a few microseconds of dispatch, more than the
kernel's own work for this tree). The arithmetic is the kernels', in the same order, so results
are bit-identical to calling them one by one (tests/test_speed_paths.py)."""
from __future__ import annotations

from numba import njit

from uvms.dynamics import kernels as K


@njit(cache=True)
def tick_terms(P, W, q, q_next, v, zero_nv, zero6, J6, J_next, J, M, b, g):
    """The estimated model's terms of one tick, into the given arrays: ``J_next``, ``J`` (3 x nv
    linear end-effector Jacobians at ``q_next`` and ``q``), ``M`` = M(q), ``b`` = b(q, v) and ``g``
    = b(q, 0) (weight and buoyancy); ``J6`` (6 x nv) is scratch. Leaves the workspace's kinematics
    at ``q``."""
    K.kinematics(P, W, q_next)
    K.ee_jacobian(P, W, J6)
    J_next[:, :] = J6[:3]
    K.kinematics(P, W, q)
    K.ee_jacobian(P, W, J6)
    J[:, :] = J6[:3]
    K.crba(P, W)
    M[:, :] = W.M
    K.rnea(P, W, q, v, zero_nv, zero6, b)
    K.kinematics(P, W, q)
    K.rnea(P, W, q, zero_nv, zero_nv, zero6, g)
