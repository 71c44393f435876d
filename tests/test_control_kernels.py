"""The compiled controller ticks (uvms.control.kernels) against the NumPy implementation of the
same laws (tests/reference_control.py): the same measurement stream goes to both, tick by tick,
through reach, contact and the force phase; every command and every logged quantity must agree.
"""

from __future__ import annotations

import numpy as np
import pytest

import reference_control as REF
import uvms
from uvms.scenario import ScenarioConfig, build

STIFF = dict(goal=(2.0, 0.0, -2.0), stiffness=1e5)
RTOL = 1e-9  # relative to 1 + |reference|: round-off of two implementations over ~700 ticks


class _Both:
    """Runs the compiled controller in the loop and the reference beside it on the same inputs."""

    def __init__(self, fast, ref):
        self.fast, self.ref = fast, ref
        self.worst_tau = self.worst_log = 0.0
        self.where = None
        self.force_ticks = 0

    def reset(self, meas):
        self.fast.reset(meas)
        self.ref.reset(meas)

    def __call__(self, meas):
        a, b = self.fast(meas), self.ref(meas)
        d = float(np.max(np.abs(a - b) / (1.0 + np.abs(b))))
        if d > self.worst_tau:
            self.worst_tau, self.where = d, (meas.t, int(np.argmax(np.abs(a - b))))
        la, lb = self.fast.log(), self.ref.log()
        assert set(la) == set(lb), set(la) ^ set(lb)
        for k, x in lb.items():
            self.worst_log = max(self.worst_log, abs(la[k] - x) / (1.0 + abs(x)))
        self.force_ticks += int(lb["force_active"] > 0)
        return a

    def log(self):
        return self.fast.log()


def _compare(cfg: ScenarioConfig):
    plant, est, sim, ctrl, q0 = build(cfg)
    if cfg.strategy == "coupled":
        ref = REF.CoupledController(
            est, ctrl.task, ctrl.gains, ctrl.period, normal_priority=cfg.normal_priority, posture=ctrl.posture
        )
    else:
        ref = REF.DecoupledController(
            est,
            ctrl.task,
            cfg.gains,
            ctrl.period,
            threshold=ctrl.L,
            normal_priority=cfg.normal_priority,
            posture=ctrl.posture,
            decomposition=cfg.decomposition,
            arm_path=cfg.arm_path,
        )
    both = _Both(ctrl, ref)
    res = uvms.simulate(sim, both, cfg.duration, q0=q0)
    return both, res


@pytest.mark.parametrize("strategy", ["coupled", "decoupled"])
def test_compiled_tick_commands_what_the_numpy_law_commands(strategy):
    """The paper's stiff case until 12 s into force control."""
    both, res = _compare(ScenarioConfig(strategy=strategy, force_des=50.0, duration=72.0, **STIFF))
    assert both.force_ticks > 50, "the run must reach force control"
    assert np.max(np.abs(res.f_contact_W[-20:, 0])) > 40.0  # and push
    assert both.worst_tau < RTOL, (both.worst_tau, both.where)
    assert both.worst_log < RTOL


def test_compiled_coupled_with_the_weights_metric_and_position_priority():
    """The other branches of the coupled tick: the weighted inverse, the paper's literal
    position priority along the normal."""
    cfg = ScenarioConfig(
        strategy="coupled",
        force_des=50.0,
        duration=65.0,
        normal_priority="position",
        gains={"coupled": {"metric": "weights"}},
        **STIFF,
    )
    both, _ = _compare(cfg)
    assert both.worst_tau < RTOL, (both.worst_tau, both.where)
    assert both.worst_log < RTOL


def test_compiled_decoupled_joint_path_and_reachability_switch():
    cfg = ScenarioConfig(
        strategy="decoupled", force_des=50.0, duration=70.0, arm_path="joint", decomposition="reachable", **STIFF
    )
    both, _ = _compare(cfg)
    assert both.force_ticks > 0
    assert both.worst_tau < RTOL, (both.worst_tau, both.where)
    assert both.worst_log < RTOL


def test_task_state_is_the_public_api_at_q_and_q_plus_hv(nessie):
    """What the compiled ticks start from (uvms.dynamics.kernels.task_state, one call) against
    the public functions: the Jacobian at q and at q (+) h v, M, b and the restoring forces."""
    import uvms
    from conftest import random_q
    from uvms.control.estimate import ModelView

    rng = np.random.default_rng(7)
    view, data = ModelView(nessie), nessie.create_data()
    for _ in range(5):
        q, v = random_q(nessie, rng), rng.normal(size=nessie.nv)
        ts = view.task_state(q, v)
        qh = q.copy()
        R = uvms.body_poses(nessie, data, q)[0][0]
        qh[:3] += ts.h * R @ v[:3]
        x, y, z, w = q[3:7]
        wx, wy, wz = v[3:6]
        qh[3:7] += (
            0.5
            * ts.h
            * np.array(
                [
                    w * wx + y * wz - z * wy,
                    w * wy + z * wx - x * wz,
                    w * wz + x * wy - y * wx,
                    -x * wx - y * wy - z * wz,
                ]
            )
        )
        qh[3:7] /= np.linalg.norm(qh[3:7])
        qh[7:] += ts.h * v[6:]
        np.testing.assert_allclose(ts.J, uvms.end_effector_jacobian(nessie, data, q)[:3], atol=1e-12)
        np.testing.assert_allclose(ts.Jn, uvms.end_effector_jacobian(nessie, data, qh)[:3], atol=1e-12)
        np.testing.assert_allclose(ts.M, uvms.mass_matrix(nessie, data, q), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(ts.b, uvms.bias_forces(nessie, data, q, v), rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(ts.g, uvms.bias_forces(nessie, data, q, np.zeros(nessie.nv)), rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("strategy", ["coupled", "decoupled"])
def test_warm_up_compiles_the_signatures_a_run_uses(strategy):
    """uvms.control.kernels.warm compiles each kernel for the argument types of example_args, in
    a process that never builds a model (the parallel warm-up). Those must be exactly the types
    a real run passes, or the run would compile the kernel again: after a run, each example
    signature is one the kernel was called with."""
    from numba import typeof

    from uvms.control import kernels as CK
    from uvms.scenario import run_scenario

    run_scenario(dict(strategy=strategy, duration=65.0, **STIFF))  # to contact
    checked = set()
    for name, args in CK.example_args(strategy).items():
        sigs = getattr(CK, name).signatures
        if not sigs:  # not called by this run (arm_torque, ee_quantities: when the approach bound binds)
            continue
        assert tuple(typeof(a) for a in args) in sigs, (name, sigs)
        assert len(sigs) == 1, (name, sigs)  # and the run used no other
        checked.add(name)
    assert checked >= ({"coupled_tick"} if strategy == "coupled" else {"decoupled_tick", "smc_reset"})


@pytest.mark.parametrize("strategy", ["coupled", "decoupled"])
def test_the_few_core_warm_up_order_compiles_every_staged_kernel_once(strategy):
    """Below 4 cores the warm-up compiles a strategy in one process in WARM_ORDER_FEW_CORES; that
    order must hold every kernel of its WARM_STAGES, each once, and put each stage's callers
    after what they call (coupled_tick and decoupled_tick last)."""
    from uvms.control import kernels as CK

    order = CK.WARM_ORDER_FEW_CORES[strategy]
    staged = [n for stage in CK.WARM_STAGES[strategy] for group in stage for n in group]
    assert sorted(order) == sorted(staged)
    assert order[-1] == f"{strategy}_tick"
    assert set(order) <= set(CK.example_args(strategy))


@pytest.mark.parametrize(
    "friction",
    [[2.0, 0.5, 1.5, 0.8], [2.0, 0.0, 1.5, 0.0], [0.0, 0.0, 0.0, 0.0]],
    ids=["all-positive", "two-frictionless", "no-friction"],
)
def test_discrete_inertia_is_the_exact_held_torque_map(friction):
    """kernels.discrete_inertia(M, F, T) is the torque per unit mean acceleration over a period T
    of M qdd + F qdot = tau held from rest: tau = M_T (v(T) - v0) / T. The independent value comes
    from the matrix exponential (Van Loan): v(T) = Gamma M^-1 tau, Gamma = int_0^T exp(-M^-1 F s) ds,
    so M_T = T M Gamma^-1, valid for frictionless joints too (a bare URDF names no friction; the
    kernel divided by zero there)."""
    from scipy.linalg import expm

    from uvms.control.kernels import discrete_inertia

    rng = np.random.default_rng(3)
    B = rng.normal(size=(4, 4))
    M = B @ B.T + 0.5 * np.eye(4)
    F, T = np.diag(friction), 0.1
    A = np.linalg.solve(M, F)
    E = expm(np.block([[-A, np.eye(4)], [np.zeros((4, 4)), np.zeros((4, 4))]]) * T)
    expect = T * M @ np.linalg.inv(E[:4, 4:])
    got = discrete_inertia(M, np.asarray(friction, dtype=float), T)
    np.testing.assert_allclose(got, expect, rtol=1e-8, atol=1e-10 * np.abs(M).max())


@pytest.mark.parametrize("strategy", ["coupled", "decoupled"])
def test_a_run_resolves_no_kernel_after_its_first_second(strategy, monkeypatch):
    """After a 1 s run has loaded the strategy's kernels, a run to contact (the approach bound
    binding, force control starting) goes through numba's dispatcher for no new signature: every
    kernel it calls was bound or resolved in the first second. (The decoupled tick once finished
    the approach bound's correction through arm_torque's own entry point, which the run then
    loaded from the cache mid-run, ~25-40 ms.)"""
    from numba.core import dispatcher

    from uvms.scenario import run_scenario

    run_scenario(dict(strategy=strategy, duration=1.0, **STIFF))
    resolved = []
    original = dispatcher.Dispatcher._compile_for_args

    def record(self, *args, **kws):
        resolved.append(self.py_func.__qualname__)
        return original(self, *args, **kws)

    monkeypatch.setattr(dispatcher.Dispatcher, "_compile_for_args", record)
    out = run_scenario(dict(strategy=strategy, duration=65.0, **STIFF))
    assert out.result.extra["force_active"].max() == 1.0  # the run got to force control
    assert resolved == []
