"""Flatten a :class:`~uvms.model.Model` into the array tuple the compiled kernels take."""
from __future__ import annotations

import numpy as np

from uvms.dynamics import kernels as K


def skew(p) -> np.ndarray:
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def motion_transform(R, p) -> np.ndarray:
    """6x6 X mapping a motion vector of frame A to frame B, where B sits at (R, p) in A."""
    X = np.zeros((6, 6))
    X[:3, :3] = R.T
    X[:3, 3:] = -R.T @ skew(p)
    X[3:, 3:] = R.T
    return X


def spatial_inertia(m, c, I_c) -> np.ndarray:
    """6x6 spatial inertia about the frame origin, [linear; angular] layout."""
    C = skew(c)
    out = np.zeros((6, 6))
    out[:3, :3] = m * np.eye(3)
    out[:3, 3:] = -m * C
    out[3:, :3] = m * C
    out[3:, 3:] = I_c - m * C @ C
    return out


def added_mass_body(model, i: int) -> np.ndarray:
    """Added mass of body i about its body-frame origin: X^T M_A,h X."""
    X = motion_transform(model.R_hydro[i], model.p_hydro[i])
    return X.T @ model.added_mass_h[i] @ X


def kernel_params(model, govb: np.ndarray | None = None) -> tuple:
    nb = model.nb
    I6 = np.array([spatial_inertia(model.mass[i], model.com[i], model.inertia_com[i]) for i in range(nb)])
    MA6 = np.array([added_mass_body(model, i) for i in range(nb)])
    f = model.flags
    sc = np.zeros(K.S_NSCAL)
    sc[K.S_G] = model.gravity
    sc[K.S_RHO] = model.water_density
    sc[K.S_ADDED] = float(f.added_mass)
    sc[K.S_DAMP] = float(f.damping)
    sc[K.S_LIFT] = float(f.lift)
    sc[K.S_REST] = float(f.restoring)
    sc[K.S_JFRIC] = float(f.joint_friction)
    sc[K.S_CX:K.S_CZ + 1] = model.current_W
    sc[K.S_STOPK] = model.joint_stop_stiffness
    sc[K.S_STOPD] = model.joint_stop_damping
    if govb is None:
        govb = np.zeros(model.nj)
    c = np.ascontiguousarray
    return (
        c(model.parent, dtype=np.int64), c(model.R_parent), c(model.p_parent), c(model.axis),
        c(I6), c(MA6), c(model.mass), c(model.com), c(model.volume), c(model.cob),
        c(model.R_hydro), c(model.p_hydro), c(model.linear_damping), c(model.quadratic_damping),
        c(model.lift_coefficient), c(model.center_of_pressure), c(model.R_ee), c(model.p_ee),
        c(model.joint_friction), c(model.lower), c(model.upper), c(model.velocity_limit),
        c(govb, dtype=float), sc,
    )


def new_workspace(nb: int, nv: int) -> tuple:
    return (
        np.zeros((nb, 3, 3)), np.zeros((nb, 3, 3)), np.zeros((nb, 3)), np.zeros((nb, 6)),
        np.zeros((nb, 6)), np.zeros((nb, 6)), np.zeros((nb, 6, 6)), np.zeros((nv, nv)),
        np.zeros(nv), np.zeros((nv, nv)), np.zeros((3, 3)), np.zeros((16, 6)), np.zeros((4, nv)),
        np.zeros((6, 3, 3)), np.zeros((3, 3)),
    )
