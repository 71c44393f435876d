"""Shared fixtures of the uvms test suite: the shipped model, the single-body fixture, random states."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest

# The suite's own per-user cache (uvms.files.cache_dir, set before uvms is imported): the user's
# ~/.cache/uvms does not fill with entries for the tests' temporary files. One folder per test run:
# the process that starts the run chooses it, its xdist workers inherit it, and it removes it at the end.
_OWN_CACHE = "UVMS_CACHE_DIR" not in os.environ
if _OWN_CACHE:
    os.environ["UVMS_CACHE_DIR"] = tempfile.mkdtemp(prefix="uvms-tests-")

import uvms  # noqa: E402 -- after the cache folder is chosen


def pytest_sessionfinish(session):
    if _OWN_CACHE and not hasattr(session.config, "workerinput"):  # the run's own process, not a worker
        shutil.rmtree(os.environ["UVMS_CACHE_DIR"], ignore_errors=True)


DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="session", autouse=True)
def compiled_kernels():
    """Every compiled kernel loaded (or compiled, once, on a fresh checkout) before any test: the
    CLI's one-line-error tests would otherwise see the "compiling" notice of whichever test
    happens to run first, and a test's own timing would include ~30 s of compilation."""
    from uvms.cli.common import compile_notice

    compile_notice(warm=True)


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


def reference_prescribed(model, data, q0, v0, dt, qj, qdj, qddj, *, wrench=None):
    """Test oracle of ``uvms.simulate_prescribed``: RK4 on the vehicle written on the public API,
    M_vv a_v = w - (M_vj qdd_j + b_v), joints from the samples (every dt / 2); ``w`` the vehicle
    wrench ``wrench(q, v)`` (6) at each step's start, held over the step (default none)."""
    n = (qj.shape[0] - 1) // 2
    q, v = q0.copy(), v0.copy()
    w_step = np.zeros(6)

    def deriv(qv, vv, g):
        qs, vs = qv.copy(), vv.copy()
        qs[7:], vs[6:] = qj[g], qdj[g]
        M = uvms.mass_matrix(model, data, qs)
        b = uvms.bias_forces(model, data, qs, vs)
        av = np.linalg.solve(M[:6, :6], w_step - (M[:6, 6:] @ qddj[g] + b[:6]))
        R = uvms.body_poses(model, data, qs)[0][0]
        x, y, z, w = qs[3:7]
        wx, wy, wz = vs[3:6]
        dq = np.r_[
            R @ vs[:3],
            0.5
            * np.array(
                [
                    w * wx + y * wz - z * wy,
                    w * wy + z * wx - x * wz,
                    w * wz + x * wy - y * wx,
                    -x * wx - y * wy - z * wz,
                ]
            ),
        ]
        return dq, av

    out_q, out_v = [q.copy()], [v.copy()]
    q[7:], v[6:] = qj[0], qdj[0]
    out_q[0], out_v[0] = q.copy(), v.copy()
    for k in range(n):
        g0, g1, g2 = 2 * k, 2 * k + 1, 2 * k + 2
        if wrench is not None:
            w_step[:] = wrench(q, v)
        k1 = deriv(q, v, g0)
        q2, v2 = q.copy(), v.copy()
        q2[:7] += 0.5 * dt * k1[0]
        v2[:6] += 0.5 * dt * k1[1]
        k2 = deriv(q2, v2, g1)
        q3, v3 = q.copy(), v.copy()
        q3[:7] += 0.5 * dt * k2[0]
        v3[:6] += 0.5 * dt * k2[1]
        k3 = deriv(q3, v3, g1)
        q4, v4 = q.copy(), v.copy()
        q4[:7] += dt * k3[0]
        v4[:6] += dt * k3[1]
        k4 = deriv(q4, v4, g2)
        q[:7] += dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v[:6] += dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        q[3:7] /= np.linalg.norm(q[3:7])
        q[7:], v[6:] = qj[g2], qdj[g2]
        out_q.append(q.copy())
        out_v.append(v.copy())
    return np.array(out_q), np.array(out_v)
