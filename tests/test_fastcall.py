"""uvms.dynamics.fastcall: a kernel bound to its argument types is the dispatcher's machine code
(bit-identical results), and vectors from outside reach it as float64 C arrays."""

from __future__ import annotations

import numpy as np
import pytest

from uvms.dynamics import kernels as K
from uvms.dynamics.fastcall import bind, f64, is_f64
from uvms.sim import PlaneContact, Simulator


def test_bound_rk4_is_bit_identical_to_the_dispatcher(nessie):
    sim = Simulator(nessie, contact=PlaneContact((0.9, 0.0, 0.4), stiffness=1e5))
    P, W, C = sim.data.P, sim.data.W, sim._C
    rng = np.random.default_rng(3)
    q0 = nessie.neutral()
    q0[7:] = rng.uniform(-0.5, 0.5, nessie.nj)
    v0 = rng.normal(0.0, 0.1, nessie.nv)
    tau = rng.normal(0.0, 5.0, nessie.nv)
    out = []
    steps = K.RK4Step(1e-3, 100, 100.0)
    for fn in (K.rk4_steps, bind(K.rk4_steps, P, W, C, (q0.copy(), v0.copy()), tau, steps, np.zeros(3))):
        q, v, f = q0.copy(), v0.copy(), np.zeros(3)
        assert fn(P, W, C, (q, v), tau, steps, f) == 0
        out.append(np.concatenate([q, v, f]))
    assert out[0].tobytes() == out[1].tobytes()


def test_simulator_step_takes_other_arrays_through_the_dispatcher(nessie):
    """q and v are advanced in place: a float32 or strided state goes the dispatcher's way (and
    gives what the float64 state gives, to float32 rounding)."""
    sim = Simulator(nessie)
    q64, v64 = nessie.neutral(), np.zeros(nessie.nv)
    sim.step(q64, v64, np.zeros(nessie.nv))
    buf = np.zeros((nessie.nq, 2))
    buf[:, 0] = nessie.neutral()
    q_strided = buf[:, 0]
    assert not is_f64(q_strided)
    sim.step(q_strided, np.zeros(nessie.nv), np.zeros(nessie.nv))
    np.testing.assert_array_equal(q_strided, q64)


def test_f64_passes_float64_vectors_through_and_converts_others():
    a = np.arange(4.0)
    assert f64(a) is a
    b = f64([1, 2, 3])
    assert b.dtype == np.float64 and b.flags.c_contiguous and b.tolist() == [1.0, 2.0, 3.0]
    ro = np.arange(3.0)
    ro.flags.writeable = False
    assert f64(ro) is not ro and f64(ro).flags.writeable
    with pytest.raises(ValueError, match="q: expected a 1-D array"):
        f64(np.zeros((2, 2)), "q")


def test_a_controller_fed_lists_gives_the_same_command(nessie):
    """A measurement built by hand (lists, not arrays) reaches the bound tick converted."""
    from uvms.control.coupled import CoupledController
    from uvms.control.gains import Gains, sized_gains
    from uvms.control.task import ContactGoal
    from uvms.sim import Measurement

    task = ContactGoal(goal_W=(2.0, 0.0, -2.0), force_des=50.0)
    q = nessie.neutral()
    q[7:] = (0.0, -0.6, 1.1, 0.0, -0.5, 0.0)
    taus = []
    for conv in (np.asarray, list):
        c = CoupledController(nessie, task, sized_gains(Gains(), nessie, 0.1), 0.1, posture=q[7:])
        c.reset(Measurement(t=0.0, q=q.copy(), v=np.zeros(nessie.nv), wrench_E=np.zeros(6)))
        m = Measurement(t=0.1, q=conv(q), v=conv(np.zeros(nessie.nv)), wrench_E=conv(np.zeros(6)))
        taus.append(np.asarray(c(m)))
    assert taus[0].tobytes() == taus[1].tobytes() and np.any(taus[0] != 0.0)
