"""How far every body's collision geometry stays from a task's plane, at a configuration.

The feasibility check's optimiser keeps the link origins and the hull's nose and tail behind the
object's plane (:mod:`uvms.control.capacity`); :func:`body_gaps` measures the bodies themselves:
the distance of each body's collision shapes (``Model.collision``) from the plane, by the compiled
plant's own geometry (``uvms.dynamics.kernels.shape_depths``). The end-effector's body is left
out: it is the one meant to touch.
"""

from __future__ import annotations

import numpy as np

from uvms.dynamics import kernels as K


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


def too_close(model, q, point_W, normal_W, clearance: float) -> list[tuple[str, float]]:
    """(body, gap m) of the bodies of :func:`body_gaps` nearer the plane than ``clearance``,
    nearest first."""
    gaps = body_gaps(model, q, point_W, normal_W)
    return sorted(((b, g) for b, g in gaps.items() if g < clearance), key=lambda x: x[1])
