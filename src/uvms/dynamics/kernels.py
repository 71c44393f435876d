"""Compiled (numba) kernels of the UVMS dynamics: kinematics, RNEA, CRBA, hydrodynamics, RK4.

Spatial algebra in body coordinates, Pinocchio's layout: a motion vector is ``[v (3); w (3)]``
and a force vector ``[f (3); n (3)]``; a transform from a parent frame P to a child frame C is
stored as ``(R_PC, p_PC)``. Every kernel here is checked against Pinocchio in ``tests/``.

The argument ``P`` is the parameter tuple built by :func:`uvms.dynamics.params.kernel_params`,
``W`` the workspace tuple of :class:`uvms.dynamics.data.Data`. Nothing here allocates on the
hot path.

Per body ``i`` the Newton-Euler force balance is (Fossen 2011, Eq. 6.3, applied link by link):

    f_i = (I_i + M_A,i) a_i + v_i x* (I_i v_i) + v_r,i x* (M_A,i v_r,i) - M_A,i a_c,i
          + D_l,i v_r,i + D_q,i |v_r,i| v_r,i + lift_i - g_i(q) - f_ext,i

with ``v_r = v - v_c`` the velocity relative to a uniform current ``v_c`` and ``a_c`` the rate of
change of the current's body-frame components. Added mass therefore sits inside the composite
inertia of the CRBA and is solved implicitly with the rest of ``M``.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

# indices into the scalar array P[-1]
S_G, S_RHO, S_ADDED, S_DAMP, S_LIFT, S_REST, S_JFRIC, S_CX, S_CY, S_CZ = range(10)
S_STOPK, S_STOPD, S_NSCAL = 10, 11, 12
# indices into the contact array
C_ON, C_PX, C_PY, C_PZ, C_NX, C_NY, C_NZ, C_KE, C_KD, C_N = range(10)

_CACHE = True
_FAST = False


@njit(fastmath=_FAST, cache=_CACHE, inline='always')
def quat_to_R(qx, qy, qz, qw, R):
    n = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    qx /= n
    qy /= n
    qz /= n
    qw /= n
    R[0, 0] = 1 - 2 * (qy * qy + qz * qz)
    R[0, 1] = 2 * (qx * qy - qz * qw)
    R[0, 2] = 2 * (qx * qz + qy * qw)
    R[1, 0] = 2 * (qx * qy + qz * qw)
    R[1, 1] = 1 - 2 * (qx * qx + qz * qz)
    R[1, 2] = 2 * (qy * qz - qx * qw)
    R[2, 0] = 2 * (qx * qz - qy * qw)
    R[2, 1] = 2 * (qy * qz + qx * qw)
    R[2, 2] = 1 - 2 * (qx * qx + qy * qy)


@njit(fastmath=_FAST, cache=_CACHE, inline='always')
def axis_angle_R(ax, ang, R):
    x, y, z = ax[0], ax[1], ax[2]
    c = math.cos(ang)
    s = math.sin(ang)
    t = 1.0 - c
    R[0, 0] = t * x * x + c
    R[0, 1] = t * x * y - s * z
    R[0, 2] = t * x * z + s * y
    R[1, 0] = t * x * y + s * z
    R[1, 1] = t * y * y + c
    R[1, 2] = t * y * z - s * x
    R[2, 0] = t * x * z - s * y
    R[2, 1] = t * y * z + s * x
    R[2, 2] = t * z * z + c


@njit(fastmath=_FAST, cache=_CACHE, inline='always')
def motion_to_child(R, p, m, out):
    """out = X m, motion vector m of the parent expressed in the child frame (R, p)."""
    vx = m[0] + m[4] * p[2] - m[5] * p[1]
    vy = m[1] + m[5] * p[0] - m[3] * p[2]
    vz = m[2] + m[3] * p[1] - m[4] * p[0]
    wx, wy, wz = m[3], m[4], m[5]
    out[0] = R[0, 0] * vx + R[1, 0] * vy + R[2, 0] * vz
    out[1] = R[0, 1] * vx + R[1, 1] * vy + R[2, 1] * vz
    out[2] = R[0, 2] * vx + R[1, 2] * vy + R[2, 2] * vz
    out[3] = R[0, 0] * wx + R[1, 0] * wy + R[2, 0] * wz
    out[4] = R[0, 1] * wx + R[1, 1] * wy + R[2, 1] * wz
    out[5] = R[0, 2] * wx + R[1, 2] * wy + R[2, 2] * wz


@njit(fastmath=_FAST, cache=_CACHE, inline='always')
def force_to_parent_add(R, p, f, out):
    """out += X^T f, force f of the child frame (R, p) expressed in the parent frame."""
    fx = R[0, 0] * f[0] + R[0, 1] * f[1] + R[0, 2] * f[2]
    fy = R[1, 0] * f[0] + R[1, 1] * f[1] + R[1, 2] * f[2]
    fz = R[2, 0] * f[0] + R[2, 1] * f[1] + R[2, 2] * f[2]
    nx = R[0, 0] * f[3] + R[0, 1] * f[4] + R[0, 2] * f[5]
    ny = R[1, 0] * f[3] + R[1, 1] * f[4] + R[1, 2] * f[5]
    nz = R[2, 0] * f[3] + R[2, 1] * f[4] + R[2, 2] * f[5]
    out[0] += fx
    out[1] += fy
    out[2] += fz
    out[3] += nx + p[1] * fz - p[2] * fy
    out[4] += ny + p[2] * fx - p[0] * fz
    out[5] += nz + p[0] * fy - p[1] * fx


@njit(fastmath=_FAST, cache=_CACHE, inline='always')
def mat6_vec(A, x, out):
    for r in range(6):
        s = 0.0
        for c in range(6):
            s += A[r, c] * x[c]
        out[r] = s


@njit(fastmath=_FAST, cache=_CACHE, inline='always')
def cross_force_add(v, f, out):
    """out += v x* f (spatial force cross product)."""
    vx, vy, vz, wx, wy, wz = v[0], v[1], v[2], v[3], v[4], v[5]
    out[0] += wy * f[2] - wz * f[1]
    out[1] += wz * f[0] - wx * f[2]
    out[2] += wx * f[1] - wy * f[0]
    out[3] += vy * f[2] - vz * f[1] + wy * f[5] - wz * f[4]
    out[4] += vz * f[0] - vx * f[2] + wz * f[3] - wx * f[5]
    out[5] += vx * f[1] - vy * f[0] + wx * f[4] - wy * f[3]


@njit(fastmath=_FAST, cache=_CACHE)
def kinematics(P, W, q):
    """Poses of every body: local transform (R_l, p_l) in its parent and world pose (R_w, p_w)."""
    (parent, Rp, pp, ax, I6, MA6, mass, com, vol, cob, Rh, ph, Dl, Dq, cl, cp,
     Ree, pee, jfric, lower, upper, vlim, govb, sc) = P
    (Rl, Rw, pw, vb, ab, fb, Ic, M, b, L, Rj, scr, scrn, Icb, Rj2) = W
    nb = parent.shape[0]
    quat_to_R(q[3], q[4], q[5], q[6], Rw[0])
    for k in range(3):
        pw[0, k] = q[k]
        for c in range(3):
            Rl[0, k, c] = Rw[0, k, c]
    for i in range(1, nb):
        axis_angle_R(ax[i], q[6 + i], Rj)
        pi = parent[i]
        for r in range(3):
            for c in range(3):
                s = 0.0
                for k in range(3):
                    s += Rp[i, r, k] * Rj[k, c]
                Rl[i, r, c] = s
        for r in range(3):
            for c in range(3):
                s = 0.0
                for k in range(3):
                    s += Rw[pi, r, k] * Rl[i, k, c]
                Rw[i, r, c] = s
            s = pw[pi, r]
            for k in range(3):
                s += Rw[pi, r, k] * pp[i, k]
            pw[i, r] = s


@njit(fastmath=_FAST, cache=_CACHE)
def rnea(P, W, q, v, a, fext_ee, tau):
    """Inverse dynamics tau = M(q) a + b(q, v) - J_ee^T fext_ee, all enabled terms included.

    ``fext_ee`` is a wrench applied on the end-effector's body at the end-effector point,
    expressed in the world frame (force only is used: [f (3), n (3)]). Call ``kinematics`` first.
    """
    (parent, Rp, pp, ax, I6, MA6, mass, com, vol, cob, Rh, ph, Dl, Dq, cl, cp,
     Ree, pee, jfric, lower, upper, vlim, govb, sc) = P
    (Rl, Rw, pw, vb, ab, fb, Ic, M, b, L, Rj, scr, scrn, Icb, Rj2) = W
    nb = parent.shape[0]
    nj = nb - 1
    added = sc[S_ADDED] > 0.5
    damp = sc[S_DAMP] > 0.5
    cur = sc[S_CX] != 0.0 or sc[S_CY] != 0.0 or sc[S_CZ] != 0.0
    vr = scr[0]
    t1 = scr[1]
    t2 = scr[2]
    fe = scr[3]
    for i in range(nb):
        if i == 0:
            for k in range(6):
                vb[0, k] = v[k]
                ab[0, k] = a[k]
        else:
            pi = parent[i]
            motion_to_child(Rl[i], pp[i], vb[pi], t1)
            motion_to_child(Rl[i], pp[i], ab[pi], t2)
            qd = v[5 + i]
            qdd = a[5 + i]
            for k in range(3):
                vb[i, k] = t1[k]
                vb[i, 3 + k] = t1[3 + k] + ax[i, k] * qd
            # a = X a_p + S qdd + v x (S qd); v x [0; s qd] = [v_lin x s qd; w x s qd]
            sx, sy, sz = ax[i, 0] * qd, ax[i, 1] * qd, ax[i, 2] * qd
            vx, vy, vz, wx, wy, wz = vb[i, 0], vb[i, 1], vb[i, 2], vb[i, 3], vb[i, 4], vb[i, 5]
            ab[i, 0] = t2[0] + vy * sz - vz * sy
            ab[i, 1] = t2[1] + vz * sx - vx * sz
            ab[i, 2] = t2[2] + vx * sy - vy * sx
            ab[i, 3] = t2[3] + ax[i, 0] * qdd + wy * sz - wz * sy
            ab[i, 4] = t2[4] + ax[i, 1] * qdd + wz * sx - wx * sz
            ab[i, 5] = t2[5] + ax[i, 2] * qdd + wx * sy - wy * sx
        # rigid body: I a + v x* I v
        mat6_vec(I6[i], ab[i], fb[i])
        mat6_vec(I6[i], vb[i], t1)
        cross_force_add(vb[i], t1, fb[i])
        # relative velocity to the current
        for k in range(6):
            vr[k] = vb[i, k]
        if cur:
            for k in range(3):
                vr[k] -= Rw[i, 0, k] * sc[S_CX] + Rw[i, 1, k] * sc[S_CY] + Rw[i, 2, k] * sc[S_CZ]
        if added:
            # M_A (a - a_c) + v_r x* (M_A v_r), a_c = [-w x v_cB; 0]
            for k in range(6):
                t2[k] = ab[i, k]
            if cur:
                cx, cy, cz = vb[i, 0] - vr[0], vb[i, 1] - vr[1], vb[i, 2] - vr[2]
                wx, wy, wz = vb[i, 3], vb[i, 4], vb[i, 5]
                t2[0] += wy * cz - wz * cy
                t2[1] += wz * cx - wx * cz
                t2[2] += wx * cy - wy * cx
            mat6_vec(MA6[i], t2, t1)
            for k in range(6):
                fb[i, k] += t1[k]
            mat6_vec(MA6[i], vr, t1)
            cross_force_add(vr, t1, fb[i])
        # hydrodynamic damping, lift and restoring wrench (applied force, body frame) into t1
        for k in range(6):
            t1[k] = 0.0
        if sc[S_REST] > 0.5:
            g = sc[S_G]
            # world z (down) expressed in the body frame: third row of R_WB
            zx, zy, zz = Rw[i, 2, 0], Rw[i, 2, 1], Rw[i, 2, 2]
            wg = mass[i] * g
            wb = sc[S_RHO] * vol[i] * g
            fx = (wg - wb) * zx
            fy = (wg - wb) * zy
            fz = (wg - wb) * zz
            t1[0] += fx
            t1[1] += fy
            t1[2] += fz
            # moments: r_g x (wg z) - r_b x (wb z)
            gx, gy, gz = com[i, 0] * wg - cob[i, 0] * wb, com[i, 1] * wg - cob[i, 1] * wb, com[i, 2] * wg - cob[i, 2] * wb
            t1[3] += gy * zz - gz * zy
            t1[4] += gz * zx - gx * zz
            t1[5] += gx * zy - gy * zx
        lift = sc[S_LIFT] > 0.5 and cl[i] != 0.0
        if damp or lift:
            vh = scr[12]
            motion_to_child(Rh[i], ph[i], vr, vh)
            fh0 = 0.0
            fh1 = 0.0
            fh2 = 0.0
            fh3 = 0.0
            fh4 = 0.0
            fh5 = 0.0
            if damp:
                fh0 = -(Dl[i, 0] + Dq[i, 0] * abs(vh[0])) * vh[0]
                fh1 = -(Dl[i, 1] + Dq[i, 1] * abs(vh[1])) * vh[1]
                fh2 = -(Dl[i, 2] + Dq[i, 2] * abs(vh[2])) * vh[2]
                fh3 = -(Dl[i, 3] + Dq[i, 3] * abs(vh[3])) * vh[3]
                fh4 = -(Dl[i, 4] + Dq[i, 4] * abs(vh[4])) * vh[4]
                fh5 = -(Dl[i, 5] + Dq[i, 5] * abs(vh[5])) * vh[5]
            if lift:
                ly = -cl[i] * vh[0] * vh[1]
                lz = -cl[i] * vh[0] * vh[2]
                fh1 += ly
                fh2 += lz
                # moment of the lift about the hydro origin: r_cp x [0, ly, lz]
                fh3 += cp[i, 1] * lz - cp[i, 2] * ly
                fh4 += -cp[i, 0] * lz
                fh5 += cp[i, 0] * ly
            fh = scr[13]
            fh[0] = fh0
            fh[1] = fh1
            fh[2] = fh2
            fh[3] = fh3
            fh[4] = fh4
            fh[5] = fh5
            force_to_parent_add(Rh[i], ph[i], fh, t1)
        for k in range(6):
            fb[i, k] -= t1[k]
    # external wrench at the end-effector point (world frame) -> end-effector body frame
    ie = nb - 1
    if fext_ee[0] != 0.0 or fext_ee[1] != 0.0 or fext_ee[2] != 0.0:
        for k in range(3):
            fe[k] = Rw[ie, 0, k] * fext_ee[0] + Rw[ie, 1, k] * fext_ee[1] + Rw[ie, 2, k] * fext_ee[2]
        fe[3] = pee[1] * fe[2] - pee[2] * fe[1]
        fe[4] = pee[2] * fe[0] - pee[0] * fe[2]
        fe[5] = pee[0] * fe[1] - pee[1] * fe[0]
        for k in range(6):
            fb[ie, k] -= fe[k]
    # backward pass
    for i in range(nb - 1, 0, -1):
        s = 0.0
        for k in range(3):
            s += ax[i, k] * fb[i, 3 + k]
        tau[5 + i] = s
        force_to_parent_add(Rl[i], pp[i], fb[i], fb[parent[i]])
    for k in range(6):
        tau[k] = fb[0, k]
    if sc[S_JFRIC] > 0.5:
        for j in range(nj):
            tau[6 + j] += jfric[j] * v[6 + j]


@njit(fastmath=_FAST, cache=_CACHE)
def crba(P, W):
    """Joint-space inertia M (rigid + added mass when on) into W's M. Call ``kinematics`` first."""
    (parent, Rp, pp, ax, I6, MA6, mass, com, vol, cob, Rh, ph, Dl, Dq, cl, cp,
     Ree, pee, jfric, lower, upper, vlim, govb, sc) = P
    (Rl, Rw, pw, vb, ab, fb, Ic, M, b, L, Rj, scr, scrn, Icb, Rj2) = W
    nb = parent.shape[0]
    added = sc[S_ADDED] > 0.5
    for i in range(nb):
        for r in range(6):
            for c in range(6):
                Ic[i, r, c] = I6[i, r, c] + (MA6[i, r, c] if added else 0.0)
    F = scr[4]
    G = scr[5]
    tmpb = Icb
    Pm = Rj2
    for i in range(nb - 1, 0, -1):
        # Ic_parent += X^T Ic_i X, by blocks: with A, B, D the blocks of Ic_i rotated into the
        # parent (R . R^T) and P = [p]x, X^T I X = [[A, B - A P], [P A + B^T, D + P B - B^T P - P A P]]
        R = Rl[i]
        p = pp[i]
        ip = parent[i]
        A = Rj  # 3x3 scratch, reused: A, B, D kept in scalars below
        for blk in range(3):
            r0 = 0 if blk == 0 else (0 if blk == 1 else 3)
            c0 = 0 if blk == 0 else 3
            # T = Ic_blk R^T, then out = R T
            for r in range(3):
                for c in range(3):
                    s = 0.0
                    for k in range(3):
                        s += Ic[i, r0 + r, c0 + k] * R[c, k]
                    A[r, c] = s
            for r in range(3):
                for c in range(3):
                    s = 0.0
                    for k in range(3):
                        s += R[r, k] * A[k, c]
                    tmpb[blk, r, c] = s
        px, py, pz = p[0], p[1], p[2]
        # AP = A P, PA = P A, etc. with P = [[0,-pz,py],[pz,0,-px],[-py,px,0]]
        for r in range(3):
            for c in range(3):
                Pm[r, c] = 0.0
        Pm[0, 1] = -pz
        Pm[0, 2] = py
        Pm[1, 0] = pz
        Pm[1, 2] = -px
        Pm[2, 0] = -py
        Pm[2, 1] = px
        for r in range(3):
            for c in range(3):
                ap = 0.0  # (A P)[r, c]
                pa = 0.0  # (P A)[r, c]
                pb = 0.0  # (P B)[r, c]
                btp = 0.0  # (B^T P)[r, c]
                for k in range(3):
                    ap += tmpb[0, r, k] * Pm[k, c]
                    pa += Pm[r, k] * tmpb[0, k, c]
                    pb += Pm[r, k] * tmpb[1, k, c]
                    btp += tmpb[1, k, r] * Pm[k, c]
                tmpb[3, r, c] = ap
                tmpb[4, r, c] = pa
                tmpb[5, r, c] = pb - btp
        for r in range(3):
            for c in range(3):
                pap = 0.0
                for k in range(3):
                    pap += tmpb[4, r, k] * Pm[k, c]
                Ic[ip, r, c] += tmpb[0, r, c]
                Ic[ip, r, 3 + c] += tmpb[1, r, c] - tmpb[3, r, c]
                Ic[ip, 3 + r, c] += tmpb[4, r, c] + tmpb[1, c, r]
                Ic[ip, 3 + r, 3 + c] += tmpb[2, r, c] + tmpb[5, r, c] - pap
    # columns
    for i in range(nb - 1, 0, -1):
        # F = Ic_i S_i, S_i = [0; s]
        for r in range(6):
            s = 0.0
            for k in range(3):
                s += Ic[i, r, 3 + k] * ax[i, k]
            F[r] = s
        ci = 5 + i
        s = 0.0
        for k in range(3):
            s += ax[i, k] * F[3 + k]
        M[ci, ci] = s
        j = i
        while parent[j] > 0:
            for r in range(6):
                G[r] = 0.0
            force_to_parent_add(Rl[j], pp[j], F, G)
            for r in range(6):
                F[r] = G[r]
            j = parent[j]
            s = 0.0
            for k in range(3):
                s += ax[j, k] * F[3 + k]
            M[5 + j, ci] = s
            M[ci, 5 + j] = s
        # to the vehicle (S = identity)
        for r in range(6):
            G[r] = 0.0
        force_to_parent_add(Rl[j], pp[j], F, G)
        for r in range(6):
            M[r, ci] = G[r]
            M[ci, r] = G[r]
    for r in range(6):
        for c in range(6):
            M[r, c] = Ic[0, r, c]


@njit(fastmath=_FAST, cache=_CACHE)
def cholesky_solve(M, L, rhs, out):
    """Solve M x = rhs for symmetric positive-definite M; L is scratch. Returns False if not PD."""
    n = M.shape[0]
    for j in range(n):
        s = M[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if s <= 0.0:
            return False
        d = math.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            s = M[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / d
    for i in range(n):
        s = rhs[i]
        for k in range(i):
            s -= L[i, k] * out[k]
        out[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = out[i]
        for k in range(i + 1, n):
            s -= L[k, i] * out[k]
        out[i] = s / L[i, i]
    return True


@njit(fastmath=_FAST, cache=_CACHE)
def ee_state(P, W, v, p_out, v_out):
    """World position of the end-effector point and its world-frame linear velocity."""
    (parent, Rp, pp, ax, I6, MA6, mass, com, vol, cob, Rh, ph, Dl, Dq, cl, cp,
     Ree, pee, jfric, lower, upper, vlim, govb, sc) = P
    (Rl, Rw, pw, vb, ab, fb, Ic, M, b, L, Rj, scr, scrn, Icb, Rj2) = W
    ie = parent.shape[0] - 1
    for r in range(3):
        s = pw[ie, r]
        for k in range(3):
            s += Rw[ie, r, k] * pee[k]
        p_out[r] = s
    # body velocity (needs vb from rnea); velocity of the point: v + w x p_ee
    lx = vb[ie, 0] + vb[ie, 4] * pee[2] - vb[ie, 5] * pee[1]
    ly = vb[ie, 1] + vb[ie, 5] * pee[0] - vb[ie, 3] * pee[2]
    lz = vb[ie, 2] + vb[ie, 3] * pee[1] - vb[ie, 4] * pee[0]
    for r in range(3):
        v_out[r] = Rw[ie, r, 0] * lx + Rw[ie, r, 1] * ly + Rw[ie, r, 2] * lz


@njit(fastmath=_FAST, cache=_CACHE)
def velocities(P, W, v):
    """Body velocities only (the first half of the RNEA forward pass)."""
    (parent, Rp, pp, ax, I6, MA6, mass, com, vol, cob, Rh, ph, Dl, Dq, cl, cp,
     Ree, pee, jfric, lower, upper, vlim, govb, sc) = P
    (Rl, Rw, pw, vb, ab, fb, Ic, M, b, L, Rj, scr, scrn, Icb, Rj2) = W
    t1 = scr[1]
    for k in range(6):
        vb[0, k] = v[k]
    for i in range(1, parent.shape[0]):
        motion_to_child(Rl[i], pp[i], vb[parent[i]], t1)
        for k in range(3):
            vb[i, k] = t1[k]
            vb[i, 3 + k] = t1[3 + k] + ax[i, k] * v[5 + i]


@njit(fastmath=_FAST, cache=_CACHE)
def contact_force(C, p_ee, v_ee, f_out):
    """Compliant frictionless plane contact, paper Eq. 3: F = Ke * penetration along the normal.

    ``C`` holds [on, point (3), normal (3, into the object), Ke, Kd]. The force on the
    end-effector is -(Ke d + Kd d_dot) n for penetration d > 0, never pulling (no adhesion).
    Returns the penetration d (m).
    """
    for k in range(3):
        f_out[k] = 0.0
    if C[C_ON] < 0.5:
        return 0.0
    d = 0.0
    dd = 0.0
    for k in range(3):
        d += (p_ee[k] - C[C_PX + k]) * C[C_NX + k]
        dd += v_ee[k] * C[C_NX + k]
    if d <= 0.0:
        return d
    mag = C[C_KE] * d + C[C_KD] * dd
    if mag < 0.0:
        mag = 0.0
    for k in range(3):
        f_out[k] = -mag * C[C_NX + k]
    return d


@njit(fastmath=_FAST, cache=_CACHE)
def actuator_torque(P, v, tau_cmd, tau_out):
    """Generalised force the actuators deliver for the command ``tau_cmd``.

    Vehicle: as commanded (limits are the controller's job and are checked on the command).
    Arm joints: a drive at its speed limit cannot push further: above the limit, a command
    that would speed the joint up is replaced by a braking torque -b (qd - qd_max sign qd).
    Joint end stops add a stiff spring-damper beyond the position limits (needs q: see
    ``joint_stop_torque``).
    """
    (parent, Rp, pp, ax, I6, MA6, mass, com, vol, cob, Rh, ph, Dl, Dq, cl, cp,
     Ree, pee, jfric, lower, upper, vlim, govb, sc) = P
    nj = parent.shape[0] - 1
    for k in range(6):
        tau_out[k] = tau_cmd[k]
    for j in range(nj):
        qd = v[6 + j]
        t = tau_cmd[6 + j]
        if abs(qd) > vlim[j] and t * qd > 0.0:
            sgn = 1.0 if qd > 0 else -1.0
            t = -govb[j] * (qd - vlim[j] * sgn)
        tau_out[6 + j] = t


@njit(fastmath=_FAST, cache=_CACHE)
def joint_stop_torque(P, q, v, tau):
    """tau += end-stop spring-damper torques for joints beyond their position limits."""
    (parent, Rp, pp, ax, I6, MA6, mass, com, vol, cob, Rh, ph, Dl, Dq, cl, cp,
     Ree, pee, jfric, lower, upper, vlim, govb, sc) = P
    nj = parent.shape[0] - 1
    K = sc[S_STOPK]
    D = sc[S_STOPD]
    for j in range(nj):
        x = q[7 + j]
        if x > upper[j]:
            t = -K * (x - upper[j]) - D * v[6 + j]
            tau[6 + j] += t if t < 0.0 else 0.0
        elif x < lower[j]:
            t = -K * (x - lower[j]) - D * v[6 + j]
            tau[6 + j] += t if t > 0.0 else 0.0


@njit(fastmath=_FAST, cache=_CACHE)
def forward_dynamics(P, W, q, v, tau, fext_ee, dv):
    """dv = M^{-1} (tau - b(q, v) + J^T fext_ee). Returns False when M is not positive definite."""
    (Rl, Rw, pw, vb, ab, fb, Ic, M, b, L, Rj, scr, scrn, Icb, Rj2) = W
    n = v.shape[0]
    zero = scrn[0]
    for k in range(n):
        zero[k] = 0.0
    kinematics(P, W, q)
    rnea(P, W, q, v, zero, fext_ee, b)
    crba(P, W)
    rhs = scrn[1]
    for k in range(n):
        rhs[k] = tau[k] - b[k]
    return cholesky_solve(M, L, rhs, dv)


@njit(fastmath=_FAST, cache=_CACHE)
def plant_derivative(P, W, C, q, v, tau_cmd, dq, dv, f_contact):
    """State derivative of the simulated plant: actuators, end stops, contact, dynamics.

    ``dq`` is [p_W dot (3), quaternion dot (4), joint rates (6)]. Returns False on a
    non-positive-definite mass matrix.
    """
    (Rl, Rw, pw, vb, ab, fb, Ic, M, b, L, Rj, scr, scrn, Icb, Rj2) = W
    n = v.shape[0]
    tau = scrn[2]
    actuator_torque(P, v, tau_cmd, tau)
    joint_stop_torque(P, q, v, tau)
    kinematics(P, W, q)
    velocities(P, W, v)
    pe = scr[9]
    ve = scr[10]
    ee_state(P, W, v, pe, ve)
    contact_force(C, pe, ve, f_contact)
    fext = scr[11]
    for k in range(3):
        fext[k] = f_contact[k]
        fext[3 + k] = 0.0
    zero = scrn[0]
    for k in range(n):
        zero[k] = 0.0
    rnea(P, W, q, v, zero, fext, b)
    crba(P, W)
    rhs = scrn[1]
    for k in range(n):
        rhs[k] = tau[k] - b[k]
    ok = cholesky_solve(M, L, rhs, dv)
    # configuration rates: p_W dot = R_WB v_B, quaternion dot = 1/2 q (x) [w, 0]
    R = Rw[0]
    for r in range(3):
        dq[r] = R[r, 0] * v[0] + R[r, 1] * v[1] + R[r, 2] * v[2]
    qx, qy, qz, qw = q[3], q[4], q[5], q[6]
    wx, wy, wz = v[3], v[4], v[5]
    dq[3] = 0.5 * (qw * wx + qy * wz - qz * wy)
    dq[4] = 0.5 * (qw * wy + qz * wx - qx * wz)
    dq[5] = 0.5 * (qw * wz + qx * wy - qy * wx)
    dq[6] = 0.5 * (-qx * wx - qy * wy - qz * wz)
    for j in range(n - 6):
        dq[7 + j] = v[6 + j]
    return ok


@njit(fastmath=_FAST, cache=_CACHE)
def rk4_steps(P, W, C, q, v, tau_cmd, dt, nsteps, f_contact_out, max_speed):
    """Advance (q, v) in place by ``nsteps`` RK4 steps of ``dt`` with a constant command.

    The quaternion is integrated in R^4 and renormalised after every step (the error of the
    renormalisation is O(dt^5), so the scheme keeps its fourth order on the unit sphere).
    Returns 0 on success, 1 + k if the state became non-finite or exceeded ``max_speed`` at
    step k, -(1 + k) if the mass matrix stopped being positive definite at step k.
    ``f_contact_out`` receives the contact force (world frame) at the end of the last step.
    """
    nq = q.shape[0]
    nv = v.shape[0]
    k1q = np.empty(nq)
    k2q = np.empty(nq)
    k3q = np.empty(nq)
    k4q = np.empty(nq)
    k1v = np.empty(nv)
    k2v = np.empty(nv)
    k3v = np.empty(nv)
    k4v = np.empty(nv)
    qs = np.empty(nq)
    vs = np.empty(nv)
    fc = np.empty(3)
    h2 = 0.5 * dt
    for step in range(nsteps):
        ok = plant_derivative(P, W, C, q, v, tau_cmd, k1q, k1v, fc)
        for k in range(nq):
            qs[k] = q[k] + h2 * k1q[k]
        for k in range(nv):
            vs[k] = v[k] + h2 * k1v[k]
        ok &= plant_derivative(P, W, C, qs, vs, tau_cmd, k2q, k2v, fc)
        for k in range(nq):
            qs[k] = q[k] + h2 * k2q[k]
        for k in range(nv):
            vs[k] = v[k] + h2 * k2v[k]
        ok &= plant_derivative(P, W, C, qs, vs, tau_cmd, k3q, k3v, fc)
        for k in range(nq):
            qs[k] = q[k] + dt * k3q[k]
        for k in range(nv):
            vs[k] = v[k] + dt * k3v[k]
        ok &= plant_derivative(P, W, C, qs, vs, tau_cmd, k4q, k4v, fc)
        if not ok:
            return -(1 + step)
        s6 = dt / 6.0
        for k in range(nq):
            q[k] += s6 * (k1q[k] + 2.0 * k2q[k] + 2.0 * k3q[k] + k4q[k])
        for k in range(nv):
            v[k] += s6 * (k1v[k] + 2.0 * k2v[k] + 2.0 * k3v[k] + k4v[k])
        n = math.sqrt(q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6])
        bad = not (n > 0.0 and n < 1e300)
        if not bad:
            for k in range(3, 7):
                q[k] /= n
        for k in range(nq):
            if not math.isfinite(q[k]):
                bad = True
        for k in range(nv):
            if not (abs(v[k]) <= max_speed):
                bad = True
        if bad:
            return 1 + step
    # contact force at the final state, for the force sensor
    (Rl, Rw, pw, vb, ab, fb, Ic, M, b, L, Rj, scr, scrn, Icb, Rj2) = W
    pe = scr[9]
    ve = scr[10]
    kinematics(P, W, q)
    velocities(P, W, v)
    ee_state(P, W, v, pe, ve)
    contact_force(C, pe, ve, f_contact_out)
    return 0


@njit(fastmath=_FAST, cache=_CACHE)
def ee_jacobian(P, W, J):
    """6 x nv Jacobian of the end-effector point, world-aligned, [linear; angular].

    Call ``kinematics`` first.
    """
    (parent, Rp, pp, ax, I6, MA6, mass, com, vol, cob, Rh, ph, Dl, Dq, cl, cp,
     Ree, pee, jfric, lower, upper, vlim, govb, sc) = P
    (Rl, Rw, pw, vb, ab, fb, Ic, M, b, L, Rj, scr, scrn, Icb, Rj2) = W
    nb = parent.shape[0]
    ie = nb - 1
    pe = scr[9]
    for r in range(3):
        s = pw[ie, r]
        for k in range(3):
            s += Rw[ie, r, k] * pee[k]
        pe[r] = s
    R0 = Rw[0]
    # vehicle linear velocity (body): world linear = R0 v
    # vehicle angular (body): world w = R0 w; point velocity contribution w_W x (pe - p0)
    for c in range(3):
        for r in range(3):
            J[r, c] = R0[r, c]
            J[3 + r, c] = 0.0
            J[r, 3 + c] = 0.0
            J[3 + r, 3 + c] = R0[r, c]
    d0 = pe[0] - pw[0, 0]
    d1 = pe[1] - pw[0, 1]
    d2 = pe[2] - pw[0, 2]
    for c in range(3):
        wx, wy, wz = R0[0, c], R0[1, c], R0[2, c]
        J[0, 3 + c] = wy * d2 - wz * d1
        J[1, 3 + c] = wz * d0 - wx * d2
        J[2, 3 + c] = wx * d1 - wy * d0
    for i in range(1, nb):
        # joint axis in world: R_w[i] s ; origin pw[i]
        sx = Rw[i, 0, 0] * ax[i, 0] + Rw[i, 0, 1] * ax[i, 1] + Rw[i, 0, 2] * ax[i, 2]
        sy = Rw[i, 1, 0] * ax[i, 0] + Rw[i, 1, 1] * ax[i, 1] + Rw[i, 1, 2] * ax[i, 2]
        sz = Rw[i, 2, 0] * ax[i, 0] + Rw[i, 2, 1] * ax[i, 1] + Rw[i, 2, 2] * ax[i, 2]
        d0 = pe[0] - pw[i, 0]
        d1 = pe[1] - pw[i, 1]
        d2 = pe[2] - pw[i, 2]
        c = 5 + i
        J[0, c] = sy * d2 - sz * d1
        J[1, c] = sz * d0 - sx * d2
        J[2, c] = sx * d1 - sy * d0
        J[3, c] = sx
        J[4, c] = sy
        J[5, c] = sz
