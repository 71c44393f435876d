"""The named structures the compiled kernels take: a model's parameters and a workspace.

:class:`KernelModel` is built once per :class:`~uvms.model.Model` (``model.kernel``) and holds
model quantities only; :class:`Workspace` (in :class:`~uvms.dynamics.Data`) holds scratch
space only. Both are named tuples, which numba compiles as structures: kernels read
``P.parent``, ``W.Rw``, so a swap of two same-shaped arrays cannot go unnoticed.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from uvms.dynamics import kernels as K
from uvms.dynamics.sea import DEFAULT_SURFACE_Z


class KernelModel(NamedTuple):
    """Parameters of the kernels (SI; per body ``nb``, per hydrodynamic element ``ne``, per joint ``nj``)."""

    parent: np.ndarray  # (nb,) int64, -1 for the vehicle; parent[i] < i
    # which coordinate moves body i: q_i = coord_scale[i] q[coord[i] + 1] + coord_offset[i],
    # qd_i = coord_scale[i] v[coord[i]] (coord indexes v); 5 + i, 1, 0 but for mimic followers
    coord: np.ndarray  # (nb,) int64 (row 0 unused)
    coord_scale: np.ndarray  # (nb,)
    coord_offset: np.ndarray  # (nb,)
    mimic: bool  # some body is a mimic follower: the reduced algorithms (CRBA + Cholesky, not the ABA)
    jtype: np.ndarray  # (nb,) int64, K.J_REVOLUTE or K.J_PRISMATIC (row 0 unused)
    R_parent: np.ndarray  # (nb, 3, 3) joint frame in the parent body frame at q = 0
    p_parent: np.ndarray  # (nb, 3)
    axis: np.ndarray  # (nb, 3) unit joint axis in the joint frame
    I6: np.ndarray  # (nb, 6, 6) rigid spatial inertia about the body origin
    MA6: np.ndarray  # (nb, 6, 6) added mass about the body origin (sum of the body's elements)
    IM6: np.ndarray  # (nb, 6, 6) inertia that multiplies the acceleration: I6 (+ MA6 when on)
    rest: np.ndarray  # (nb, 4) [weight - buoyancy (N), r_g weight - r_b buoyancy (N m)]
    elem_start: np.ndarray  # (nb + 1,) int64: elements of body i are elem_start[i]:elem_start[i + 1]
    R_hydro: np.ndarray  # (ne, 3, 3) hydrodynamic frame of each element in its body frame
    p_hydro: np.ndarray  # (ne, 3)
    linear_damping: np.ndarray  # (ne, 6)
    quadratic_damping: np.ndarray  # (ne, 6)
    lift_coefficient: np.ndarray  # (ne,)
    center_of_pressure: np.ndarray  # (ne, 3) in the hydrodynamic frame
    ee_body: int  # body carrying the end-effector frame
    R_ee: np.ndarray  # (3, 3) end-effector frame in its body frame
    p_ee: np.ndarray  # (3,)
    joint_friction: np.ndarray  # (nj,) N m s/rad (N s/m for prismatic joints)
    lower: np.ndarray  # (nj,) position limits (-inf/inf for continuous joints)
    upper: np.ndarray
    velocity_limit: np.ndarray  # (nj,)
    governor_gain: np.ndarray  # (nj,) b_j = M_jj(neutral) / speed-governor time constant
    scalars: np.ndarray  # (K.S_NSCAL,) gravity, density, switches, current, end-stop constants, the sea's
    # surface height (NED z, m) and whether the water moves unevenly (waves, profile, variation)
    sea: (
        np.ndarray
    )  # (nb + nw + m, K.W_N) per body rho V and the CoB, the wave components, the current's profile (K.S_NWAVE)
    shapes: np.ndarray  # (ns, K.SH_N) every link's collision shape: body, kind, pose in the body frame, size


class MimicKernelModel(KernelModel):
    """The :class:`KernelModel` of a model with mimic joints: the same fields, a class of its own,
    so that numba compiles the kernels once more for it, with the mimic paths
    (``kernels.has_mimic``), and once without them for every other model."""

    __slots__ = ()
    HAS_MIMIC = True


class SeaKernelModel(KernelModel):
    """The :class:`KernelModel` of a model in water that moves unevenly (waves, a current profile
    or variation; ``uvms.dynamics.sea``): its own class, as :class:`MimicKernelModel`, so that the
    plant's step in still water compiles none of the sea's code (``kernels.has_sea``)."""

    __slots__ = ()
    HAS_SEA = True


class SeaMimicKernelModel(MimicKernelModel):
    """:class:`SeaKernelModel` for a model with mimic joints."""

    __slots__ = ()
    HAS_SEA = True


class BodyKernelModel(KernelModel):
    """The :class:`KernelModel` a simulator with whole-body contact steps with
    (``Simulator.whole_body``, :func:`with_bodies`): its own class, as :class:`SeaKernelModel`, so
    that the plant's step of every other run compiles none of the collision shapes' code
    (``kernels.has_bodies``)."""

    __slots__ = ()
    HAS_BODIES = True


class BodyMimicKernelModel(MimicKernelModel):
    """:class:`BodyKernelModel` for a model with mimic joints."""

    __slots__ = ()
    HAS_BODIES = True


class BodySeaKernelModel(SeaKernelModel):
    """:class:`BodyKernelModel` in water that moves unevenly."""

    __slots__ = ()
    HAS_BODIES = True


class BodySeaMimicKernelModel(SeaMimicKernelModel):
    """:class:`BodyKernelModel` in water that moves unevenly, for a model with mimic joints."""

    __slots__ = ()
    HAS_BODIES = True


# (mimic joints, moving water, whole-body contact) -> the kernel model's class
_CLASSES = {
    (False, False, False): KernelModel,
    (True, False, False): MimicKernelModel,
    (False, True, False): SeaKernelModel,
    (True, True, False): SeaMimicKernelModel,
    (False, False, True): BodyKernelModel,
    (True, False, True): BodyMimicKernelModel,
    (False, True, True): BodySeaKernelModel,
    (True, True, True): BodySeaMimicKernelModel,
}


def kernel_class(mimic: bool, sea: bool, bodies: bool = False) -> type:
    """The class of a kernel model with mimic joints or not, in water that moves unevenly or not,
    stepped with whole-body contact or not: each its own numba type, so that a kernel compiles
    only the paths its type needs."""
    return _CLASSES[(bool(mimic), bool(sea), bool(bodies))]


def with_bodies(P: KernelModel) -> KernelModel:
    """``P`` (the same arrays, not copied) as the kernel model of a step with whole-body contact:
    the collision shapes' code compiles into that step (``kernels.has_bodies``)."""
    cls = type(P)
    if getattr(cls, "HAS_BODIES", False):
        return P
    return kernel_class(getattr(cls, "HAS_MIMIC", False), getattr(cls, "HAS_SEA", False), True)(*P)


class Workspace(NamedTuple):
    """Scratch space of the kernels. ``Rw``, ``pw`` (world poses) and ``M`` are read outside them."""

    Rl: np.ndarray  # (nb, 3, 3) rotation of each body in its parent (body 0: R_WB)
    Rw: np.ndarray  # (nb, 3, 3) world rotations
    pw: np.ndarray  # (nb, 3) world positions
    vb: np.ndarray  # (nb, 6) body velocities
    ab: np.ndarray  # (nb, 6) body accelerations (ABA: c_i, then a_i)
    fb: np.ndarray  # (nb, 6) body forces (ABA: articulated bias forces pA_i)
    Ic: np.ndarray  # (nb, 6, 6) composite / articulated inertias (upper triangles)
    M: np.ndarray  # (nv, nv) joint-space inertia (crba)
    L: np.ndarray  # (nv, nv) Cholesky factor (ABA: of the vehicle's 6x6 block)
    scr: np.ndarray  # (4, 6) end-effector position, velocity; contact force (RK4 stages); the water's
    # clock and slow current (row K.F_ROW, K.F_*: set by the simulator, the stages' times by rk4_steps)
    zc: np.ndarray  # (nb, 6) world z axis and current velocity in each body frame
    Ub: np.ndarray  # (nb, 6) ABA U_i = IA_i S_i
    Du: np.ndarray  # (nb, 2) ABA [1 / D_i, u_i]
    tq: np.ndarray  # (nv,) generalised force applied by the plant
    rkq: np.ndarray  # (3, nq) RK4 scratch, configuration
    rkv: np.ndarray  # (5, nv) RK4 scratch, velocity; rows 3-4: speed-limit impulse
    pl: np.ndarray  # (nb, 3) position of each body in its parent (prismatic joints move it)
    J: np.ndarray  # (6, nv) Jacobian
    fd: np.ndarray  # (3, nv) forward dynamics of a model with mimics: accelerations, bias, right-hand side
    fe: np.ndarray  # (6,) its end-effector force (world frame, first three entries)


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
    """Added mass of body i about its body-frame origin: sum over its elements of X^T M_A,h X
    (symmetrised: the product is symmetric only to rounding, and the kernels read the upper
    triangle)."""
    MA = np.zeros((6, 6))
    for e in np.flatnonzero(np.asarray(model.element_body) == i):
        X = motion_transform(model.R_hydro[e], model.p_hydro[e])
        MA += X.T @ model.added_mass_h[e] @ X
    return 0.5 * (MA + MA.T)


def c_array(a, dtype=float) -> np.ndarray:
    """A writable C-contiguous copy: every model gives the kernels the same array types (a
    read-only array is another numba type, and would compile the kernels again)."""
    return np.array(a, dtype=dtype, order="C", copy=True)


def shape_rows(shapes) -> np.ndarray:
    """The kernels' shape array (n, K.SH_N) of collision shapes (``uvms.model.collision``): each
    shape's ``row()``."""
    out = np.zeros((len(shapes), K.SH_N))
    for i, s in enumerate(shapes):
        out[i] = s.row()
    return out


def kernel_model(model, governor_gain: np.ndarray | None = None) -> KernelModel:
    """The kernels' parameters of ``model`` (see :class:`KernelModel`).

    ``governor_gain`` is computed from the model's mass matrix at its neutral configuration
    when not given.
    """
    nb, nj = model.nb, model.nj
    I6 = np.array([spatial_inertia(model.mass[i], model.com[i], model.inertia_com[i]) for i in range(nb)])
    MA6 = np.array([added_mass_body(model, i) for i in range(nb)])
    f = model.flags
    IM6 = I6 + MA6 if f.added_mass else I6.copy()
    g = model.gravity
    wg = np.asarray(model.mass, dtype=float) * g
    wb = model.water_density * np.asarray(model.volume, dtype=float) * g
    rest = np.zeros((nb, 4))
    rest[:, 0] = wg - wb
    rest[:, 1:] = np.asarray(model.com) * wg[:, None] - np.asarray(model.cob) * wb[:, None]
    sc = np.zeros(K.S_NSCAL)
    sc[K.S_G] = g
    sc[K.S_RHO] = model.water_density
    sc[K.S_ADDED] = float(f.added_mass)
    sc[K.S_DAMP] = float(f.damping)
    sc[K.S_LIFT] = float(f.lift)
    sc[K.S_REST] = float(f.restoring)
    sc[K.S_JFRIC] = float(f.joint_friction)
    sc[K.S_CX : K.S_CZ + 1] = model.current_W
    sc[K.S_STOPK] = model.joint_stop_stiffness
    sc[K.S_STOPD] = model.joint_stop_damping
    sea = getattr(model, "sea", None)
    sc[K.S_SURF] = sea.surface_z if sea is not None else DEFAULT_SURFACE_Z
    sc[K.S_FLOW] = float(sea is not None and sea.has_flow)
    waves, cprof = sea.kernel_arrays() if sea is not None else (np.zeros((0, K.W_N)), np.zeros((0, 2)))
    sc[K.S_NWAVE] = len(waves)
    sc[K.S_NPROF] = len(cprof)
    sea_rows = np.zeros((nb + len(waves) + len(cprof), K.W_N))
    sea_rows[:nb, 0] = model.water_density * np.asarray(model.volume, dtype=float)
    sea_rows[:nb, 1:4] = np.asarray(model.cob, dtype=float)
    sea_rows[nb : nb + len(waves)] = waves
    sea_rows[nb + len(waves) :, :2] = cprof
    eb = np.asarray(model.element_body, dtype=np.int64)
    start = np.searchsorted(eb, np.arange(nb + 1)).astype(np.int64)
    flow = bool(sc[K.S_FLOW])
    cls = kernel_class(bool(model.mimics), flow)
    P = cls(
        parent=c_array(model.parent, np.int64),
        coord=c_array(np.where(np.arange(nb) > 0, 6 + np.asarray(model.body_coord), 0), np.int64),
        coord_scale=c_array(model.body_multiplier),
        coord_offset=c_array(model.body_offset),
        mimic=bool(model.mimics),
        jtype=c_array(model.jtype, np.int64),
        R_parent=c_array(model.R_parent),
        p_parent=c_array(model.p_parent),
        axis=c_array(model.axis),
        I6=c_array(I6),
        MA6=c_array(MA6),
        IM6=c_array(IM6),
        rest=rest,
        elem_start=start,
        R_hydro=c_array(model.R_hydro).reshape(-1, 3, 3),
        p_hydro=c_array(model.p_hydro).reshape(-1, 3),
        linear_damping=c_array(model.linear_damping).reshape(-1, 6),
        quadratic_damping=c_array(model.quadratic_damping).reshape(-1, 6),
        lift_coefficient=c_array(model.lift_coefficient).reshape(-1),
        center_of_pressure=c_array(model.center_of_pressure).reshape(-1, 3),
        ee_body=int(model.ee_body),
        R_ee=c_array(model.R_ee),
        p_ee=c_array(model.p_ee),
        joint_friction=c_array(model.joint_friction).reshape(nj),
        lower=c_array(model.lower).reshape(nj),
        upper=c_array(model.upper).reshape(nj),
        velocity_limit=c_array(model.velocity_limit).reshape(nj),
        governor_gain=np.zeros(nj) if governor_gain is None else c_array(governor_gain),
        scalars=sc,
        sea=c_array(sea_rows),
        shapes=c_array(shape_rows(getattr(model, "collision", ()))),
    )
    if governor_gain is None and nj:
        W = new_workspace(nb, model.nv)
        K.kinematics(P, W, model.neutral())
        K.crba(P, W)
        b = np.diag(W.M)[6:] / model.speed_governor_time_constant
        P = P._replace(governor_gain=c_array(b))
    return P


def new_workspace(nb: int, nv: int) -> Workspace:
    return Workspace(
        Rl=np.zeros((nb, 3, 3)),
        Rw=np.zeros((nb, 3, 3)),
        pw=np.zeros((nb, 3)),
        vb=np.zeros((nb, 6)),
        ab=np.zeros((nb, 6)),
        fb=np.zeros((nb, 6)),
        Ic=np.zeros((nb, 6, 6)),
        M=np.zeros((nv, nv)),
        L=np.zeros((nv, nv)),
        scr=np.zeros((4, 6)),
        zc=np.zeros((nb, 6)),
        Ub=np.zeros((nb, 6)),
        Du=np.zeros((nb, 2)),
        tq=np.zeros(nv),
        rkq=np.zeros((3, nv + 1)),
        rkv=np.zeros((5, nv)),
        pl=np.zeros((nb, 3)),
        J=np.zeros((6, nv)),
        fd=np.zeros((3, nv)),
        fe=np.zeros(6),
    )
