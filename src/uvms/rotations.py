"""Attitude conversions, one place, on :class:`scipy.spatial.transform.Rotation`.

Conventions (docs/conventions.md): quaternions are ``(x, y, z, w)`` as in ``q[3:7]`` (SciPy's
order too) and rotate body (FRD) vectors into the world (NED): ``v_W = R_WB v_B``. Euler
angles are Fossen's roll-pitch-yaw ``(phi, theta, psi)``, ``R_WB = Rz(psi) Ry(theta) Rx(phi)``
(intrinsic z-y'-x'', SciPy's ``"ZYX"`` with the angles reversed). URDF's ``rpy`` attribute is
the same matrix (fixed axes x, y, z = intrinsic z-y-x), so :func:`matrix_from_rpy` serves both.

Every function takes one attitude or a stack (leading axis) and returns the same.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = ["rpy_from_quat", "quat_from_rpy", "matrix_from_rpy", "rpy_from_matrix", "matrix_from_quat",
           "quat_from_matrix", "tilt"]


def _out(a: np.ndarray, single: bool) -> np.ndarray:
    return a[0] if single else a


def rpy_from_quat(quat) -> np.ndarray:
    """Roll, pitch, yaw (rad) of quaternions (x, y, z, w); pitch in [-pi/2, pi/2]."""
    q = np.asarray(quat, dtype=float)
    e = Rotation.from_quat(np.atleast_2d(q)).as_euler("ZYX")[:, ::-1]
    return _out(np.ascontiguousarray(e), q.ndim == 1)


def quat_from_rpy(rpy) -> np.ndarray:
    """Quaternions (x, y, z, w) of roll, pitch, yaw (rad)."""
    a = np.asarray(rpy, dtype=float)
    return _out(Rotation.from_euler("ZYX", np.atleast_2d(a)[:, ::-1]).as_quat(), a.ndim == 1)


def matrix_from_rpy(rpy) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll): Fossen's R_WB, and URDF's ``<origin rpy=...>``."""
    a = np.asarray(rpy, dtype=float)
    return _out(Rotation.from_euler("ZYX", np.atleast_2d(a)[:, ::-1]).as_matrix(), a.ndim == 1)


def rpy_from_matrix(R) -> np.ndarray:
    """Roll, pitch, yaw (rad) of rotation matrices (inverse of :func:`matrix_from_rpy`)."""
    m = np.asarray(R, dtype=float)
    e = Rotation.from_matrix(m.reshape(-1, 3, 3)).as_euler("ZYX")[:, ::-1]
    return _out(np.ascontiguousarray(e), m.ndim == 2)


def matrix_from_quat(quat) -> np.ndarray:
    """R_WB of quaternions (x, y, z, w); a quaternion need not be normalised."""
    q = np.asarray(quat, dtype=float)
    return _out(Rotation.from_quat(np.atleast_2d(q)).as_matrix(), q.ndim == 1)


def quat_from_matrix(R) -> np.ndarray:
    """Quaternions (x, y, z, w) of rotation matrices, w >= 0."""
    m = np.asarray(R, dtype=float)
    return _out(Rotation.from_matrix(m.reshape(-1, 3, 3)).as_quat(canonical=True), m.ndim == 2)


def tilt(quat) -> np.ndarray:
    """Angle (rad) between the body z axis and the world z axis: how far from upright."""
    R = matrix_from_quat(quat)
    return np.arccos(np.clip(np.asarray(R)[..., 2, 2], -1.0, 1.0))
