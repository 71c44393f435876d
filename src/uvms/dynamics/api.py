"""Public dynamics functions, ``f(model, data, q, v, ...)`` in Pinocchio's style.

All quantities are SI. ``q`` (nq = 7 + nj): vehicle position p_WB (NED world), vehicle attitude
quaternion (x, y, z, w), one coordinate per joint (Pinocchio's joint order; a mimic joint has
none, it follows its leader's). ``v`` (nv = 6 + nj): v_B and omega_B (vehicle body frame, FRD),
one rate per joint. ``tau`` (nv): generalised forces in the layout of ``v``. Every input is
checked: a wrong shape or a NaN/Inf raises ValueError naming the argument and the index; finite
inputs whose result is not finite (float64 overflowed: ``v`` of 1e200) raise ValueError naming
the input of the largest magnitude.

Checks cost little on the common path: a float64 C-contiguous array of the right length goes to
the kernel as it is (``uvms.validate.is_f64_vector``), and the compiled entry (``kernels.api_*``) checks finiteness and
the quaternion in the same call that does the work; only when something is wrong do the full
NumPy checks (``uvms.validate``) run, to say which argument and index. The compiled entry checks
its result too (return code 3); the functions that assemble theirs in NumPy check its sum
(``_sum``: finite when every entry is).
"""

from __future__ import annotations

import math

import numpy as np

from uvms.dynamics import kernels as K
from uvms.dynamics.data import Data
from uvms.dynamics.fastcall import Entry
from uvms.errors import plain
from uvms.validate import configuration, is_f64_vector, vector

_EYE4 = np.eye(4)


_FORWARD = Entry(K.api_forward_dynamics, by_model=True)
_MASS = Entry(K.api_mass_matrix, by_model=True)
_INVERSE = Entry(K.api_inverse_dynamics, by_model=True)
_KINEMATICS = Entry(K.api_kinematics, by_model=True)
_JACOBIAN = Entry(K.api_frame_jacobian, by_model=True)


def _diagnose(model, **inputs) -> None:
    """The full checks of ``inputs`` (name -> value; ``q`` is a configuration), in order: raises
    the ValueError naming the first bad argument and index. A kernel refused them, so reaching
    the end (a quaternion too small to square) is also an error."""
    for name, x in inputs.items():
        if name == "q":
            configuration(model, x)
        else:
            vector(name, x, model.nv)
    raise ValueError("q[3:7]: the attitude quaternion (x, y, z, w) is too close to zero")


def _failed(code: int, model, out: np.ndarray, **inputs) -> None:
    """A kernel's non-zero return ``code`` (uvms.dynamics.kernels, "Python API entries"): 1 an
    input is not finite (:func:`_diagnose` names it), 3 the result ``out`` of finite inputs is not
    (:func:`_overflow`)."""
    if code == 3:
        _overflow(out, **inputs)
    _diagnose(model, **inputs)


_sum = np.add.reduce  # a result's check: its sum is finite when every entry is (and cheaper than x.sum())


def _overflow(out: np.ndarray, **inputs) -> None:
    """The result ``out`` of finite ``inputs`` (name -> array) is not finite (float64 overflowed):
    raise the ValueError naming the input of the largest magnitude."""
    if np.isfinite(out).all():
        return
    sizes = {name: float(np.max(np.abs(np.asarray(x, dtype=float)))) for name, x in inputs.items()}
    name = max(sizes, key=lambda k: sizes[k])
    raise ValueError(
        f"{name}: the result is not finite (float64 overflowed) for these finite inputs; {name} "
        f"is the largest, up to {sizes[name]:.3g} in magnitude: expected physically sized values"
    )


def _check(model, data) -> None:
    if type(data) is Data and data._model is model:  # the fast path: this model's own Data
        return
    # what a uvms Model gives the kernels, asked of the object itself: the dynamics do not import
    # the model description (uvms.model builds the dynamics' Data and KernelModel: it imports them)
    if not all(hasattr(model, a) for a in ("kernel", "nq", "nv", "create_data")):
        raise TypeError(f"model: expected a uvms Model (uvms.load_model), got {type(model).__name__}")
    if data is None or not hasattr(data, "check"):
        raise TypeError(f"data: expected the Data of this model (model.create_data()), got {type(data).__name__}")
    data.check(model)


def mass_matrix(model, data, q) -> np.ndarray:
    """Generalised inertia M(q), nv x nv: rigid body plus added mass when the model has it."""
    _check(model, data)
    model.require_dynamics("mass_matrix")  # a kinematic description (no inertials) has none
    W = data.W
    nv = W.tq.shape[0]
    if not is_f64_vector(q, nv + 1):
        q = configuration(model, q)
    M = np.empty((nv, nv))
    code = _MASS.call(data.P, W, q, M)
    if code:
        _failed(code, model, M, q=q)
    return M


def inverse_dynamics(model, data, q, v, a) -> np.ndarray:
    """tau = M(q) a + C(v) v + D(v) v + g(q) (RNEA with all enabled terms)."""
    _check(model, data)
    model.require_dynamics("inverse_dynamics")
    W = data.W
    nv = W.tq.shape[0]
    if not (is_f64_vector(q, nv + 1) and is_f64_vector(v, nv) and is_f64_vector(a, nv)):
        q, v, a = configuration(model, q), vector("v", v, nv), vector("a", a, nv)
    tau = np.empty(nv)
    code = _INVERSE.call(data.P, W, q, v, a, data.zero6, tau)
    if code:
        _failed(code, model, tau, q=q, v=v, a=a)
    return tau


def bias_forces(model, data, q, v) -> np.ndarray:
    """b(q, v) = C(v) v + D(v) v + g(q) with the model's enabled terms (joint friction included)."""
    return inverse_dynamics(model, data, q, v, np.zeros(data.W.tq.shape[0]))


def forward_dynamics(model, data, q, v, tau, f_ee_W=None) -> np.ndarray:
    """Generalised acceleration dv = M^{-1} (tau - b(q, v) + J^T f), f a force at the end-effector.

    ``f_ee_W`` is an optional force (3) applied at the end-effector point, world frame.
    """
    _check(model, data)
    model.require_dynamics("forward_dynamics")
    W = data.W
    nv = W.tq.shape[0]
    if not (is_f64_vector(q, nv + 1) and is_f64_vector(v, nv) and is_f64_vector(tau, nv)):
        q, v, tau = configuration(model, q), vector("v", v, nv), vector("tau", tau, nv)
    fe = np.zeros(6)
    if f_ee_W is not None:
        fe[:3] = vector("f_ee_W", f_ee_W, 3)
    dv = np.empty(nv)
    code = _FORWARD.call(data.P, W, q, v, tau, fe, dv)
    if code == 1:
        _diagnose(model, q=q, v=v, tau=tau)
    if code == 2:
        raise ValueError("q: the mass matrix is not positive definite at this configuration")
    if code:
        _overflow(dv, q=q, v=v, tau=tau, **({} if f_ee_W is None else {"f_ee_W": fe}))
    return dv


def frame_pose(model, data, q, name: str) -> np.ndarray:
    """4x4 homogeneous pose T_WF of the frame ``name`` (any of ``model.frame_names``), world frame."""
    _check(model, data)
    k = model._frame_index(name)
    if not is_f64_vector(q, data.W.tq.shape[0] + 1):
        q = configuration(model, q)
    code = _KINEMATICS.call(data.P, data.W, q)
    if code:
        _failed(code, model, data.W.pw, q=q)
    b = int(model.frame_body[k])
    Rw, pw = data.W.Rw[b], data.W.pw[b]
    T = _EYE4.copy()  # the same NumPy products as ever below: capacity's optimum depends on them to the bit
    T[:3, :3] = Rw @ model.frame_R[k]
    T[:3, 3] = pw + Rw @ model.frame_p[k]
    return T


def frame_jacobian(model, data, q, name: str) -> np.ndarray:
    """6 x nv Jacobian J_WF of the frame ``name``: [linear; angular] velocity of its origin,
    world-aligned (Pinocchio's LOCAL_WORLD_ALIGNED), with ``v`` in uvms' layout."""
    _check(model, data)
    k = model._frame_index(name)
    W = data.W
    if not is_f64_vector(q, W.tq.shape[0] + 1):
        q = configuration(model, q)
    p = model.frame_p[k]
    code = _JACOBIAN.call(data.P, W, q, int(model.frame_body[k]), p[0], p[1], p[2], W.J)
    if code:
        _failed(code, model, W.J, q=q)
    return W.J.copy()


def end_effector_pose(model, data, q) -> np.ndarray:
    """4x4 homogeneous pose T_WE of the end-effector frame in the world frame."""
    return frame_pose(model, data, q, model.ee_frame)


def end_effector_jacobian(model, data, q) -> np.ndarray:
    """6 x nv Jacobian J_WE: [linear; angular] velocity of the end-effector point, world-aligned."""
    return frame_jacobian(model, data, q, model.ee_frame)


def body_poses(model, data, q) -> tuple[np.ndarray, np.ndarray]:
    """World rotations (nb, 3, 3) and positions (nb, 3) of every body frame."""
    _check(model, data)
    q = configuration(model, q)
    K.kinematics(data.P, data.W, q)
    if not math.isfinite(_sum(data.W.pw, None)):
        _overflow(data.W.pw, q=q)
    return data.W.Rw.copy(), data.W.pw.copy()


def kinetic_energy(model, data, q, v) -> float:
    """1/2 v^T M(q) v, rigid body plus fluid (added-mass) kinetic energy, J."""
    M = mass_matrix(model, data, q)
    v = vector("v", v, model.nv)
    with np.errstate(over="ignore", invalid="ignore"):  # said below, naming v
        e = 0.5 * float(v @ M @ v)
    if not math.isfinite(e):
        _overflow(np.array(e), v=v)
    return e


def simulate_prescribed(model, data, q0, v0, dt: float, qj, qdj, qddj, *, max_speed: float = 1e3, tether=None):
    """The vehicle moving freely while the joints follow a prescribed trajectory.

    The joints' positions ``qj``, rates ``qdj`` and accelerations ``qddj`` are sampled every
    ``dt / 2`` (arrays (2 n + 1, nj)); the vehicle, unactuated, moves under the coupled
    dynamics (hybrid forward dynamics in the compiled ABA), integrated by RK4 with step ``dt``
    from the vehicle state of ``q0`` (nq) and ``v0`` (nv; their joint entries are taken from
    the first samples). ``tether``: a :class:`uvms.dynamics.tether.Tether` whose wrench acts on
    the vehicle (held over each step: the module's docstring), or None. Returns ``(q, v)``:
    (n + 1, nq) and (n + 1, nv), every ``dt``.

    Raises ValueError naming the argument for bad inputs, and ``uvms.SimulationError`` when
    the state becomes non-finite or faster than ``max_speed``.
    """
    from uvms.dynamics.tether import NO_TETHER, Tether

    _check(model, data)
    model.require_dynamics("simulate_prescribed")
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt: expected a positive step in s, got {plain(dt)}")
    if tether is not None and not isinstance(tether, Tether):
        raise TypeError(f"tether: expected a uvms.dynamics.tether.Tether or None, got {type(tether).__name__}")
    qj = np.asarray(qj, dtype=float)
    if qj.ndim != 2 or qj.shape[1] != model.nj or qj.shape[0] < 3 or qj.shape[0] % 2 != 1:
        raise ValueError(f"qj: expected an array (2 n + 1, {model.nj}) with n >= 1, got shape {qj.shape}")
    qj = vector("qj", qj, qj.shape)
    qdj = vector("qdj", qdj, qj.shape)
    qddj = vector("qddj", qddj, qj.shape)
    q = configuration(model, q0, "q0").copy()
    v = vector("v0", v0, model.nv).copy()
    n = (qj.shape[0] - 1) // 2
    q_out = np.zeros((n + 1, model.nq))
    v_out = np.zeros((n + 1, model.nv))
    joints = K.PrescribedJoints(qj, qdj, qddj)
    tk = NO_TETHER if tether is None else tether.kernel()
    code = K.rk4_prescribed(data.P, data.W, (q, v), joints, (q_out, v_out), tk, float(dt), float(max_speed))
    if code != 0:
        from uvms.errors import SimulationError

        k = abs(code) - 1
        why = (
            "the mass matrix stopped being positive definite" if code < 0 else "the state became non-finite or too fast"
        )
        raise SimulationError(f"simulate_prescribed: {why} at step {k} (t = {k * dt:.3f} s)")
    return q_out, v_out
