"""What an environment step computes once and reuses (docs/environments.md, "Speed"): the log
row's kinematics are the ones its state's measurement computed, and a task whose log is of the
state alone is logged once per state, the same values in ``info`` and in the recorded row."""
from __future__ import annotations

import numpy as np
import pytest

import uvms
import uvms.envs  # noqa: F401 - registers the environments
from uvms.sim import simulator as S


def test_ensure_kinematics_reuses_the_measurement_and_recomputes_after_a_step(monkeypatch):
    model = uvms.load_model("nessie-hdt")
    sim = uvms.Simulator(model)
    q, v = model.neutral(), np.zeros(model.nv)
    q[7:] = 0.3
    calls = []
    real = S.kinematics
    monkeypatch.setattr(S, "kinematics", lambda data, x: (calls.append(1), real(data, x)))
    sim.sense(0.0, q, v, np.zeros(3))
    sim.ensure_kinematics(q)
    assert len(calls) == 1  # the measurement's kinematics: not computed again
    sim.step(q, v, np.zeros(model.nv))
    sim.ensure_kinematics(q)  # the RK4 stages overwrote them: computed at the new state
    assert len(calls) == 2
    fresh = model.create_data()
    real(fresh, q)
    assert np.array_equal(sim._data.W.pw, fresh.W.pw) and np.array_equal(sim._data.W.Rw, fresh.W.Rw)
    other = q.copy()
    other[7] += 0.1  # another configuration
    sim.ensure_kinematics(other)
    assert len(calls) == 3


@pytest.mark.parametrize("name", ["Reach", "Push"])
def test_log_of_the_state_is_computed_once_and_recorded_as_info_said(name, monkeypatch):
    import gymnasium as gym

    env = gym.make(f"uvms/{name}-v0", model="nessie-hdt").unwrapped
    task = env.task
    assert task.log_of_state
    calls = []
    real = type(task).log
    monkeypatch.setattr(task, "log", lambda ph: (calls.append(ph.tick), real(task, ph))[1])
    env.reset(seed=3)
    infos = []
    for _ in range(4):
        infos.append(env.step(np.full(env.action_space.shape, 0.1))[4])
    assert calls == sorted(set(calls))  # one log per state
    res = env.result()
    cols = [k for k in real(task, env.physics) if not np.isnan(res.extra[k][1:]).all()]
    assert cols
    for k in cols:  # row k + 1 (recorded at the next step) holds what step k's info said
        assert [info[k] for info in infos[:-1]] == list(res.extra[k][1:4])
