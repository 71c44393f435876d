"""Reference trajectories. The paper's cycloid (Eq. 21) and its derivatives."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from uvms.errors import plain


@dataclass(frozen=True)
class Cycloid:
    """p(t) = p0 + Delta / (2 pi) [w (t - t0) - sin(w (t - t0))], w = 2 pi / T (paper Eq. 21).

    Starts at rest at ``p0`` at time ``t0`` and arrives at rest at ``p1`` at ``t0 + T``; before
    ``t0`` it is at ``p0``, after ``t0 + T`` at ``p1``. Peak speed 2 |Delta| / T at mid-time.
    """

    p0: np.ndarray
    p1: np.ndarray
    T: float
    t0: float = 0.0
    _p0: np.ndarray = field(init=False, repr=False, compare=False)  # p0 as floats
    _d: np.ndarray = field(init=False, repr=False, compare=False)  # p1 - p0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.T) and self.T > 0):
            raise ValueError(f"cycloid duration T: expected a positive time in s, got {plain(self.T)}")
        p0 = np.asarray(self.p0, dtype=float)
        object.__setattr__(self, "_p0", p0)
        object.__setattr__(self, "_d", np.asarray(self.p1, dtype=float) - p0)

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at time t."""
        p0, d = self._p0, self._d
        tau = t - self.t0
        if tau <= 0.0:
            return p0.copy(), np.zeros_like(p0), np.zeros_like(p0)
        if tau >= self.T:
            return p0 + d, np.zeros_like(p0), np.zeros_like(p0)
        w = 2.0 * math.pi / self.T
        p = p0 + d / (2.0 * math.pi) * (w * tau - math.sin(w * tau))
        v = d / self.T * (1.0 - math.cos(w * tau))
        a = d / self.T * w * math.sin(w * tau)
        return p, v, a
