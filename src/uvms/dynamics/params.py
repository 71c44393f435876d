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
    """Added mass of body i about its body-frame origin: X^T M_A,h X (symmetrised: the
    product is symmetric only to rounding, and the kernels read the upper triangle)."""
    X = motion_transform(model.R_hydro[i], model.p_hydro[i])
    MA = X.T @ model.added_mass_h[i] @ X
    return 0.5 * (MA + MA.T)


def kernel_params(model, govb: np.ndarray | None = None) -> tuple:
    nb = model.nb
    I6 = np.array([spatial_inertia(model.mass[i], model.com[i], model.inertia_com[i]) for i in range(nb)])
    MA6 = np.array([added_mass_body(model, i) for i in range(nb)])
    f = model.flags
    # the inertia that multiplies the acceleration: rigid + added mass when on
    IM6 = I6 + MA6 if f.added_mass else I6.copy()
    # restoring constants per body: [weight - buoyancy, r_g weight - r_b buoyancy] (N, N m)
    g = model.gravity
    wg = np.asarray(model.mass, dtype=float) * g
    wb = model.water_density * np.asarray(model.volume, dtype=float) * g
    rest = np.zeros((nb, 4))
    rest[:, 0] = wg - wb
    rest[:, 1:] = np.asarray(model.com) * wg[:, None] - np.asarray(model.cob) * wb[:, None]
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
        c(govb, dtype=float), c(IM6), rest, sc,
    )


def new_workspace(nb: int, nv: int) -> tuple:
    """Workspace W of the kernels. Positions 1 (Rw), 2 (pw) and 7 (M) are read outside them."""
    return (
        np.zeros((nb, 3, 3)),  # 0 Rl: rotation of each body in its parent (body 0: R_WB)
        np.zeros((nb, 3, 3)),  # 1 Rw: world rotations
        np.zeros((nb, 3)),  # 2 pw: world positions
        np.zeros((nb, 6)),  # 3 vb: body velocities
        np.zeros((nb, 6)),  # 4 ab: body accelerations (ABA: c_i, then a_i)
        np.zeros((nb, 6)),  # 5 fb: body forces (ABA: articulated bias forces pA_i)
        np.zeros((nb, 6, 6)),  # 6 Ic: composite / articulated inertias (upper triangles)
        np.zeros((nv, nv)),  # 7 M: joint-space inertia (crba)
        np.zeros((nv, nv)),  # 8 L: Cholesky factor (ABA: of the vehicle's 6x6 block)
        np.zeros((3, 6)),  # 9 scr: end-effector position, velocity; contact force (RK4 stages)
        np.zeros((nb, 6)),  # 10 zc: world z axis and current velocity in each body frame
        np.zeros((nb, 6)),  # 11 Ub: ABA U_i = IA_i S_i
        np.zeros((nb, 2)),  # 12 Du: ABA [1 / D_i, u_i]
        np.zeros(nv),  # 13 tq: generalised force applied by the plant
        np.zeros((3, nv + 1)),  # 14 rkq: RK4 scratch, configuration (nq = nv + 1)
        np.zeros((5, nv)),  # 15 rkv: RK4 scratch, velocity; rows 3-4: speed-limit impulse
    )
