"""The reach-and-push task of the paper's Section 4, as the controllers know it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from uvms.rotations import unit_vector


@dataclass(frozen=True)
class ContactGoal:
    """Reach ``goal_W`` along a cycloid, then push on the object with ``force_des``.

    The object is a plane through the goal whose normal ``normal_W`` points into it (world x by
    default, paper Sec. 4). Force control starts once the end-effector is within
    ``force_start_radius`` of the goal (1 cm, paper Sec. 4.1).
    """

    goal_W: tuple[float, float, float]
    force_des: float
    trajectory_time: float = 60.0
    normal_W: tuple[float, float, float] = (1.0, 0.0, 0.0)
    force_start_radius: float = 0.01
    arm_trajectory_time: float = 20.0


def tangent_basis(n: ArrayLike) -> np.ndarray:
    """2 x 3 orthonormal basis of the plane normal to n (the contact plane's axes)."""
    n = unit_vector(n, "n")
    a = np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    t1 = np.cross(n, a)
    t1 /= np.linalg.norm(t1)
    return np.vstack([t1, np.cross(n, t1)])
