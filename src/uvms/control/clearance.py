"""How far every body's collision geometry stays from a task's plane.

The feasibility check's optimiser keeps the link origins and the hull's nose and tail behind the
object's plane (:mod:`uvms.control.capacity`); with ``body_shapes`` it keeps
:func:`shape_points` there too, each collision shape's deepest point along the plane's normal.
:func:`body_gaps` measures each body's distance from the plane at a configuration, by the
compiled plant's own geometry (``uvms.dynamics.kernels.shape_depths``). The end-effector's body
is left out of both: it is the one meant to touch.
"""

from __future__ import annotations

import numpy as np

from uvms.dynamics import kernels as K


def shape_points(model, R, p, normal_W, bodies) -> np.ndarray:
    """(k, 3) the deepest point along the unit ``normal_W`` of every collision shape on a body i
    with ``bodies[i]`` but the end-effector's, the bodies at the world poses (R, p) (the
    kernels' support point, ``kernels._support``: what whole-body contact pushes on)."""
    S = model.kernel.shapes
    n = tuple(float(x) for x in normal_W)
    out = []
    for s, sh in enumerate(model.collision):
        if sh.body == model.ee_body or not bodies[sh.body]:
            continue
        Rs, c = R[sh.body] @ sh.R_B, p[sh.body] + R[sh.body] @ sh.p_B
        out.append(K.support_point(S, s, tuple(Rs.ravel()), tuple(c), n))
    return np.array(out, dtype=float).reshape(-1, 3)


def body_gaps(model, q, point_W, normal_W) -> dict[str, float]:
    """Per body but the end-effector's, with collision shapes: its smallest distance (m) from the
    plane through ``point_W`` with the unit ``normal_W`` pointing into the object, at ``q``;
    negative: that far inside. Empty for a model without collision shapes."""
    shapes = getattr(model, "collision", ())
    if not shapes:
        return {}
    n = np.asarray(normal_W, dtype=float)
    C = np.zeros((1, K.C_N))
    C[0, K.C_TYPE] = K.CT_PLANE
    C[0, K.C_PX : K.C_PZ + 1] = point_W
    C[0, K.C_NX : K.C_NZ + 1] = n / np.linalg.norm(n)
    C[0, K.C_KE] = 1.0
    data = model.create_data()
    K.kinematics(data.P, data.W, np.ascontiguousarray(q, dtype=float))
    D = np.zeros((len(shapes), 1))
    K.shape_depths(data.P, data.W, C, D)
    out: dict[str, float] = {}
    for sh, d in zip(shapes, D[:, 0]):
        if sh.body == model.ee_body:
            continue
        name = model.body_names[sh.body]
        out[name] = min(out.get(name, np.inf), float(-d))
    return out
