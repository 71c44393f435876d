"""Shared fixtures of the uvms test suite: the shipped model, the single-body fixture, random states."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import uvms

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="session")
def nessie():
    """The shipped Nessie VII + 6R arm model, every hydrodynamic term on."""
    return uvms.load_model("nessie-hdt")


@pytest.fixture(scope="session")
def single_body():
    """A lone vehicle (nb = 1): neutrally buoyant, CoG at the origin, CoB 5 cm above it."""
    return uvms.load_model(DATA / "single_body.yaml")


def random_q(model, rng: np.random.Generator, margin: float = 0.1) -> np.ndarray:
    """Random configuration: position in a 4 m box, uniform random unit quaternion, joints
    uniformly inside their limits (``margin`` away from the stops; continuous joints in
    [-pi, pi])."""
    q = np.empty(model.nq)
    q[:3] = rng.uniform(-2.0, 2.0, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    span = model.upper - model.lower
    m = np.minimum(margin, 0.25 * span)  # short (prismatic) ranges keep a quarter each side
    lo = np.where(np.isfinite(model.lower), model.lower + m, -np.pi)  # continuous joints
    hi = np.where(np.isfinite(model.upper), model.upper - m, np.pi)
    q[7:] = rng.uniform(lo, hi)
    return q


def random_v(model, rng: np.random.Generator, scale: float = 0.5) -> np.ndarray:
    return scale * rng.normal(size=model.nv)


@pytest.fixture
def rand_state():
    """``rand_state(model, seed) -> (q, v, a)``: a seeded random state."""

    def make(model, seed: int):
        rng = np.random.default_rng(seed)
        return random_q(model, rng), random_v(model, rng), rng.normal(size=model.nv)

    return make
