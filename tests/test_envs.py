"""uvms.envs: the Gymnasium environments (docs/environments.md)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import uvms.envs  # noqa: E402,F401  (registers the ids)
from uvms.envs import make_env  # noqa: E402
from uvms.errors import ConfigError  # noqa: E402

ROBOTS = ("nessie-hdt", "bluerov2-alpha5")
ACTIONS = ("generalized", "thrusters")


def _rollout(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    rewards = []
    for a in actions:
        obs, r, te, tr, _ = env.step(a)
        out.append(obs)
        rewards.append(r)
        if te or tr:
            break
    return np.array(out), np.array(rewards)


@pytest.mark.parametrize("task", ["Reach", "StationKeep"])
@pytest.mark.parametrize("model", ROBOTS)
@pytest.mark.parametrize("action_type", ACTIONS)
def test_check_env(task, model, action_type):
    from gymnasium.utils.env_checker import check_env

    env = gym.make(f"uvms/{task}-v0", model=model, action_type=action_type, duration=2.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # float32 spaces within finite bounds: no warning
        check_env(env.unwrapped, skip_render_check=True)
    layout = env.unwrapped.observation_layout
    assert list(layout)[:4] == ["t", "q", "v", "wrench_E"]
    assert sum(s.stop - s.start for s in layout.values()) == env.observation_space.shape[0]


def test_make_without_import_and_unknown_options():
    env = gym.make("uvms.envs:uvms/Reach-v0", model="bluerov2-alpha5")
    assert env.unwrapped.plant.name == "bluerov2-alpha5"
    with pytest.raises(ConfigError, match="action_type"):
        make_env("Reach", action_type="torques")
    with pytest.raises(ConfigError, match="weights: unknown term 'distanc'"):
        make_env("Reach", weights={"distanc": 1.0})
    with pytest.raises(ConfigError, match="randomize: unknown key"):
        make_env("Reach", randomize={"currents": 0.1})
    with pytest.raises(ConfigError, match="mismatch.*mass_scale") as err:
        make_env("Reach", mismatch={"mass_scale": -1.0})
    assert "\n" not in str(err.value)
    with pytest.raises(ConfigError, match="Reach: .*unexpected keyword"):
        make_env("Reach", goal=(1, 0, 0))


def test_same_seed_same_episode_and_randomisation_draws():
    rand = dict(
        mismatch={"damping_scale": [0.7, 1.3], "mass_scale": [0.95, 1.05]},
        current_W=[0.2, 0.2, 0.0],
        joint_noise_rad=0.1,
        position_noise_m=0.05,
    )
    actions = np.random.default_rng(3).uniform(-0.3, 0.3, (15, 10))
    a = make_env("Reach", model="bluerov2-alpha5", randomize=rand, goal_noise_m=0.05)
    b = make_env("Reach", model="bluerov2-alpha5", randomize=rand, goal_noise_m=0.05)
    oa, ra = _rollout(a, 11, actions)
    ob, rb = _rollout(b, 11, actions)
    assert np.array_equal(oa, ob) and np.array_equal(ra, rb)
    plant_a, goal_a, current_a = a.plant, a.task.goal.copy(), a.plant.current_W.copy()
    oc, _ = _rollout(b, 12, actions)
    assert not np.array_equal(oa[0], oc[0])  # another seed, another initial state
    assert not np.array_equal(goal_a, b.task.goal) and not np.array_equal(current_a, b.plant.current_W)
    # the draw is within its ranges and the policies' estimate does not follow it
    s = plant_a.linear_damping[plant_a.linear_damping > 0] / a.nominal.linear_damping[a.nominal.linear_damping > 0]
    assert np.allclose(s, s[0]) and 0.7 <= s[0] <= 1.3
    assert np.all(np.abs(current_a[:2]) <= 0.2) and current_a[2] == 0.0
    assert np.allclose(a.estimate.linear_damping, a.nominal.linear_damping * 1.25)


def test_generalized_action_is_scaled_by_the_model_limits():
    env = make_env("Reach", model="nessie-hdt")
    m = env.nominal
    tau = env.actuation(np.ones(m.nv))
    assert np.array_equal(tau, np.concatenate([m.vehicle_force_limits, m.effort_limit]))
    assert tau[3] == 0.0  # Nessie has no roll authority: the axis is in the space and gives nothing
    assert np.array_equal(env.actuation(5 * np.ones(m.nv)), tau)  # clipped to the space
    raw = make_env("Reach", model="nessie-hdt", normalize=False, dtype="float64")
    assert np.array_equal(raw.action_space.high, tau)
    assert np.array_equal(
        make_env("Reach", model="nessie-hdt", normalize=False).action_space.high, tau.astype(np.float32)
    )  # the float32 space: the limits rounded
    x = np.linspace(-1, 1, m.nv) * tau
    assert np.array_equal(raw.actuation(x), x)


def test_thruster_action_follows_the_geometry_and_the_response():
    from uvms.control.allocation import thruster_set

    env = make_env("Reach", model="nessie-hdt", action_type="thrusters")
    T = thruster_set(env.nominal)
    act = env.actuation
    a = np.zeros(T.n + env.nominal.nj)
    a[0] = 1.0  # the first thruster at full forward thrust, held
    a[T.n] = -0.5
    alpha = np.exp(-2 * np.pi * T.cutoff_hz * 0.1)
    delay = T.delay_ticks(0.1)
    assert delay == 1  # Nessie: one sample, then 0.55 Hz
    u = 0.0
    for k in range(6):
        tau = act(a)
        u = alpha * u + (1 - alpha) * (T.max_thrust[0] if k >= delay else 0.0)
        assert np.allclose(tau[:6], T.matrix[:, 0] * u, rtol=1e-12, atol=1e-12)
        assert tau[6] == -0.5 * env.nominal.effort_limit[0]
    act.reset()
    assert np.all(act(a)[:6] == 0.0)  # the response starts at rest again


def _vector_against_singles(task, n, steps, **opts):
    ve = gym.make_vec(f"uvms/{task}-v0", num_envs=n, vectorization_mode="vector_entry_point", **opts)
    assert isinstance(ve, gym.vector.VectorEnv)
    actions = np.random.default_rng(0).uniform(-0.5, 0.5, (steps, n, ve.single_action_space.shape[0]))
    obs, _ = ve.reset(seed=5)
    vo, vr, vdone = [obs], [], []
    for a in actions:
        obs, r, te, tr, info = ve.step(a)
        vo.append(obs)
        vr.append(r)
        vdone.append(te | tr)
    vo, vr, vdone = np.array(vo), np.array(vr), np.array(vdone)
    for i in range(n):
        env = make_env(task, **opts)
        o, _ = env.reset(seed=5 + i)
        so, sr, done = [o], [], False
        for a in actions:
            if done:
                o, _ = env.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, _ = env.step(a[i])
            so.append(o)
            sr.append(r)
            done = te or tr
        assert np.array_equal(vo[:, i], np.array(so)) and np.array_equal(vr[:, i], np.array(sr))
    assert not np.array_equal(vo[0, 0], vo[0, 1])  # per-environment randomisation
    return ve, vr, vdone


def test_vector_env_equals_single_envs():
    # randomised plants: one model per environment, stepped one after the other
    n = 3
    ve, vr, vdone = _vector_against_singles(
        "Reach",
        n,
        14,
        model="bluerov2-alpha5",
        duration=1.0,
        randomize=dict(joint_noise_rad=0.1, mismatch={"damping_scale": [0.8, 1.2]}, current_W=0.1),
    )
    assert not ve.batched
    assert vdone[:10].any(axis=0).all()  # 1 s at 10 Hz: every episode ended by step 10 ...
    first = np.argmax(vdone, axis=0)
    assert np.all(vr[first + 1, np.arange(n)] == 0.0)  # ... and reset at the next step (NEXT_STEP)


def test_batched_vector_env_equals_single_envs():
    # one plant, objects and initial states drawn per environment: one compiled call per period
    ve, _, vdone = _vector_against_singles(
        "Push",
        4,
        13,
        model="nessie-hdt",
        duration=1.0,
        randomize=dict(object_offset_m=0.3, stiffness=[1e3, 1e5], joint_noise_rad=0.2),
    )
    assert ve.batched and ve.unwrapped._batched_task is not None and vdone.any()  # the batched Python too
    goals = [e.contacts[0].point_W for e in ve.envs]
    assert len(set(goals)) == 4


def test_same_step_autoreset():
    opts = dict(model="bluerov2-alpha5", duration=0.3)
    ve = gym.make_vec(
        "uvms/Reach-v0", num_envs=2, vectorization_mode="vector_entry_point", autoreset_mode="same_step", **opts
    )
    assert ve.metadata["autoreset_mode"] == gym.vector.AutoresetMode.SAME_STEP
    first, _ = ve.reset(seed=1)
    a = np.zeros((2, ve.single_action_space.shape[0]))
    for _ in range(3):
        obs, r, te, tr, info = ve.step(a)
    assert tr.all() and info["_final_obs"].all()
    single = make_env("Reach", **opts)
    single.reset(seed=1)
    for _ in range(3):
        last, r1, *_ = single.step(a[0])
    assert np.array_equal(info["final_obs"][0], last) and r[0] == r1
    assert np.array_equal(obs[0][1:], first[0][1:])  # the next episode's start (no randomisation: the same)
    assert "metrics" in info["final_info"]


def test_truncation_termination_and_metrics():
    env = make_env("StationKeep", model="bluerov2-alpha5", duration=0.5)
    env.reset(seed=0)
    for _ in range(5):
        _, _, te, tr, info = env.step(np.zeros(env.action_space.shape))
    assert tr and not te and set(info["metrics"]) == {"position_rms_m", "position_max_m"}
    with pytest.raises(gym.error.ResetNeeded):
        env.step(np.zeros(env.action_space.shape))
    # a vehicle thrown off its pose terminates with the reason
    env = make_env("StationKeep", model="bluerov2-alpha5", max_position_error_m=0.05)
    env.reset(seed=0)
    a = np.zeros(env.action_space.shape)
    a[0] = 1.0
    for _ in range(50):
        _, _, te, tr, info = env.step(a)
        if te:
            break
    assert te and not tr and "drifted" in info["reason"] and not info["success"]


def test_station_keep_follows_a_pool_recording():
    from pathlib import Path

    rec = Path("/work/shared/data/hinsdale-2023/traj005-1")
    if not Path(f"{rec}_joint_states.csv").exists():
        pytest.skip("pool recordings not available")
    env = make_env("StationKeep", model="bluerov2-alpha5", recording=str(rec), duration=20.0)
    obs, _ = env.reset(seed=0)
    L = env.observation_layout
    errs = []
    for _ in range(200):
        obs, *_ = env.step(np.zeros(env.action_space.shape))
        errs.append(np.max(np.abs(obs[L["q_ref"]] - obs[L["q"]][7:])))
    ref = env.task.reference
    assert ref.source == "recording traj005-1"
    q0, _ = ref(0.0)
    assert np.array_equal(env.result().q[0, 7:], q0)  # the arm starts on the recording
    assert np.ptp([ref(t)[0] for t in np.arange(0, 3, 0.1)], axis=0).max() > 0.3  # it moves
    assert max(errs) < 0.1  # the arm's servo follows it within 0.1 rad (6 deg; measured 0.066)


def test_render_html(tmp_path):
    path = tmp_path / "episode.html"
    env = gym.make("uvms/Reach-v0", model="bluerov2-alpha5", duration=0.5, render_mode="html", render_path=path)
    env.reset(seed=0)
    for _ in range(5):
        env.step(np.zeros(env.action_space.shape))
    text = path.read_text()
    assert text.startswith("<!doctype html>") and "UVMS.view" in text
    assert env.render() == text
    ve = gym.make_vec(
        "uvms/Reach-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        model="bluerov2-alpha5",
        duration=0.2,
        render_mode="html",
        render_path=path,
    )
    ve.reset(seed=0)
    for _ in range(2):
        ve.step(np.zeros((2, ve.single_action_space.shape[0])))
    assert (tmp_path / "episode-0.html").exists() and (tmp_path / "episode-1.html").exists()


def test_a_users_task_outside_src_runs_through_the_environment():
    """The env half of issue 14's check: tests/user_tasks/depth_task.py (also run by
    ``uvms run --task``, tests/test_episode_scenario.py) as a Gymnasium environment."""
    import sys
    from pathlib import Path

    from gymnasium.utils.env_checker import check_env

    from uvms.envs import UVMSEnv
    from uvms.scenario import parse_config

    sys.path.insert(0, str(Path(__file__).parent / "user_tasks"))
    try:
        from depth_task import KeepDepth
    finally:
        sys.path.pop(0)
    env = UVMSEnv(KeepDepth(parse_config({"model": "bluerov2-alpha5"})), model="bluerov2-alpha5", duration=2.0)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*Box observation space (minimum|maximum) value is")
        check_env(env, skip_render_check=True)
    env.reset(seed=0)
    a = np.zeros(env.action_space.shape)
    a[2] = 0.5  # push the vehicle down (+z, NED) at half the heave limit
    for _ in range(20):
        _, _, te, tr, info = env.step(a)
    assert tr and not te
    assert info["metrics"]["max_depth_error_m"] > 0.1 and info["metrics"]["final_depth_error_m"] > 0.1
    assert info["success"] == (info["metrics"]["max_depth_error_m"] <= KeepDepth.tolerance_m)


def test_the_documented_task_example_runs():
    """docs/environments.md, "Your own task": the block as written (at most 40 lines)."""
    import re
    from pathlib import Path

    from gymnasium.utils.env_checker import check_env

    text = (Path(__file__).resolve().parents[1] / "docs" / "environments.md").read_text()
    section = text.split("## Your own task", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    assert len(code.strip().splitlines()) <= 40
    ns: dict = {}
    exec(compile(code, "docs/environments.md", "exec"), ns)
    env = ns["env"]
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*Box observation space (minimum|maximum) value is")
        check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    err0 = obs[env.observation_layout["depth_error"]][0]
    assert 0.4 <= err0 <= 0.6 and env.max_steps == 100
    a = np.zeros(env.action_space.shape)
    a[2] = 0.3  # down (NED +z) at 30% of the heave limit: the error shrinks, so does the cost
    rewards = [env.step(a)[1] for _ in range(20)]
    assert rewards[-1] > rewards[0]


def test_reach_success_terminates_with_its_bonus():
    """A hand-written hold (joints servoed through their friction, the vehicle on a PD) keeps the
    end-effector at its start: Reach with the goal there succeeds after hold_s and ends."""
    from uvms.rotations import matrix_from_quat

    env = make_env("Reach", model="bluerov2-alpha5", offset=(0, 0, 0), radius=0.05, hold_s=1.0)
    obs, _ = env.reset(seed=0)
    L, m = env.observation_layout, env.nominal
    q0, integral = obs[L["q"]].copy(), np.zeros(m.nj)
    lim = np.concatenate([m.vehicle_force_limits, m.effort_limit])
    for k in range(60):  # noqa: B007 -- k, the steps taken, is read after the loop
        q, v = obs[L["q"]], obs[L["v"]]
        e = q0[7:] - q[7:]
        integral += 0.1 * e
        tau = np.zeros(m.nv)
        tau[6:] = m.joint_friction * (e + integral) / 0.2
        tau[:3] = 3.0 * lim[:3] * (matrix_from_quat(q[3:7]).T @ (q0[:3] - q[:3]) - v[:3])
        tau[3:6] = -0.3 * lim[3:6] * (q[3:6] / 0.15 + v[3:6])
        obs, r, te, tr, info = env.step(np.clip(tau / lim, -1, 1))
        if te or tr:
            break
    assert te and not tr and info["success"] and info["reasons"] == []
    assert r > env.task.weights.success - 0.1  # the bonus, less this period's small costs
    assert k + 1 >= 10 and info["metrics"]["final_distance_m"] <= 0.05


def test_a_model_file_path_and_its_defaults():
    from pathlib import Path

    import uvms

    path = Path(uvms.__file__).parent / "model" / "data" / "bluerov2_alpha5.yaml"
    env = gym.make("uvms/Reach-v0", model=str(path))
    u = env.unwrapped
    assert u.plant.name == "bluerov2-alpha5" and u.dt == 5e-4  # its file's uvms run step
    assert make_env("Reach", model="nessie-hdt").dt == 1e-3
    with pytest.raises(uvms.ModelError, match="no_such_robot.yaml: no such model file"):
        make_env("Reach", model=str(path.with_name("no_such_robot.yaml")))


def test_batched_reach_vector_equals_single_envs_and_a_bad_action_steps_nothing():
    """Three batched environments of Reach (no contact) equal the single environments bit for bit;
    a bad action in the last one raises the action's error and steps no environment."""
    ve, _, _ = _vector_against_singles(
        "Reach", 3, 4, model="bluerov2-alpha5", duration=1.0, randomize=dict(joint_noise_rad=0.1)
    )
    assert ve.batched
    t = [e.physics.t for e in ve.unwrapped.envs]
    q = [e.physics.q.copy() for e in ve.unwrapped.envs]
    bad = np.zeros((3, ve.single_action_space.shape[0]))
    bad[2, 0] = np.nan
    with pytest.raises(ValueError, match="action"):
        ve.step(bad)
    assert [e.physics.t for e in ve.unwrapped.envs] == t
    assert all(np.array_equal(e.physics.q, qi) for e, qi in zip(ve.unwrapped.envs, q))
    ve.close()


def test_station_keep_compiled_errors_equal_rotation_bit_for_bit():
    """StationKeep's compiled pose errors (uvms.envs.kernels.pose_errors) are those of the public
    ``scipy.spatial.transform.Rotation`` chain, bit for bit, over seeded random poses (tiny and
    large rotations, unnormalised quaternions, the start attitude itself), and a known case: a
    yaw of 0.3 rad; a zero quaternion is refused as Rotation refuses it."""
    from scipy.spatial.transform import Rotation

    from uvms.envs.tasks import pose_errors, pose_errors_scipy

    rng = np.random.default_rng(31)
    for k in range(3000):
        q = rng.normal(size=13)
        q[3:7] *= 10.0 ** rng.uniform(-1, 1)
        if k % 3 == 0:
            q[3:7] = [1e-5 * rng.normal(), 1e-5 * rng.normal(), 1e-6 * rng.normal(), 1.0]
        p0, quat0 = rng.normal(size=3), rng.normal(size=4)
        if k % 5 == 1:
            quat0 = q[3:7].copy()
        fast, public = pose_errors(q, p0, quat0), pose_errors_scipy(q, p0, quat0)
        assert np.array_equal(fast[0], public[0]) and np.array_equal(fast[1], public[1]), k
    q = np.zeros(13)
    q[3:7] = Rotation.from_rotvec([0.0, 0.0, 0.3]).as_quat()
    e_p, e_R = pose_errors(q, np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 0.0, 1.0]))
    np.testing.assert_allclose(e_R, [0.0, 0.0, -0.3], atol=1e-15)
    np.testing.assert_allclose(e_p, [np.cos(0.3), -np.sin(0.3), 0.0], atol=1e-15)
    with pytest.raises(ValueError, match="quat"):
        pose_errors(np.zeros(13), np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]))
    with pytest.raises(ValueError, match="quat"):
        Rotation.from_quat(np.zeros(4))


def test_compiled_task_quantities_equal_the_numpy_expressions_bit_for_bit():
    """The environments' compiled per-state quantities (uvms.envs.kernels) against the NumPy
    expressions they replace, bit for bit, over seeded random inputs: the norms (x.dot(x)),
    the tilt, Reach's and StationKeep's states, the effort term (np.mean of the squares: NumPy's
    pairwise sum, every length to 40) and its rows, the joint servo, the normalised actuation,
    the sweep reference at one time against its array form, and the end-effector's motion in
    one call against the two kernels."""
    import uvms
    from uvms.dynamics import kernels as K
    from uvms.envs import kernels as EK
    from uvms.envs.actions import GeneralizedActuation, _clip
    from uvms.envs.tasks import Effort, JointReference, norm, pose_errors, tilt_deg

    rng = np.random.default_rng(5)
    same = np.array_equal
    for k in range(2000):
        scale = 10.0 ** rng.uniform(-3, 2)
        q, v = rng.normal(size=13) * scale, rng.normal(size=12) * scale
        p, u, goal = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
        error = np.empty(3)
        d, s, tilt = EK.reach_state(q, p, u, goal, error)
        assert same(error, goal - p) and d == norm(goal - p) and s == norm(u) and tilt == tilt_deg(q[3:7]), k
        p0, quat0, q_ref = rng.normal(size=3), rng.normal(size=4), rng.normal(size=6)
        e_p, e_R = np.empty(3), np.empty(3)
        n_p, n_R, n_v, tilt, arm, rc = EK.station_state(q, v, p0, quat0, q_ref, e_p, e_R)
        ref_p, ref_R = pose_errors(q, p0, quat0)
        assert rc == 0 and same(e_p, ref_p) and same(e_R, ref_R)
        assert (n_p, n_R, n_v, tilt) == (norm(ref_p), norm(ref_R), norm(v[:6]), tilt_deg(q[3:7])), k
        assert arm == float(np.max(np.abs(q_ref - q[7:])))
    for n in range(1, 41):  # the effort's sum: NumPy's pairwise order at every length
        idx, lim, work = np.arange(n), rng.uniform(0.5, 100.0, n), np.empty(n)
        for _ in range(50):
            tau = rng.normal(size=n) * 10.0 ** rng.uniform(-3, 3)
            assert EK.effort(tau, idx, lim, work) == float(np.mean((tau / lim) ** 2)), n
    for name in ("nessie-hdt", "bluerov2-alpha5"):
        model = uvms.load_model(name)
        one, two = model.create_data(), model.create_data()  # velocities + ee_state fused, and apart
        for _ in range(300):
            q = model.neutral()
            q[:3], q[3:7], q[7:] = rng.normal(size=3), rng.normal(size=4), rng.uniform(-3, 3, model.nj)
            q[3:7] /= np.linalg.norm(q[3:7])
            v = rng.normal(size=model.nv) * 10.0 ** rng.uniform(-3, 1)
            p1, u1, p2, u2 = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)
            for data in (one, two):
                K.kinematics(data.P, data.W, q)
            K.velocities(one.P, one.W, v)
            K.ee_state(one.P, one.W, v, p1, u1)
            EK.ee_motion(two.P, two.W, v, p2, u2)
            assert same(p1, p2) and same(u1, u2) and same(one.W.vb, two.W.vb)
        effort = Effort(model)
        lim = np.concatenate([model.vehicle_force_limits, model.effort_limit])
        taus = rng.normal(size=(20, model.nv)) * lim
        rows = effort.rows(taus)
        for r, tau in zip(rows, taus):
            e = (tau[effort.actuated] / effort.limits) ** 2
            assert effort(tau) == r == float(e.sum() / e.size)
        act = GeneralizedActuation(model, 0.1)
        for _ in range(200):
            a = rng.uniform(-1.5, 1.5, model.nv)
            assert same(act.checked(a), _clip(a, act.low, act.high) * act.limits)
        a[3] = np.nan
        assert act.checked(a) is None
        # the joint servo, as StationKeep.before_step computed it with NumPy
        nj, b = model.nj, np.asarray(model.joint_friction, dtype=float)
        integral, expected_integral = rng.normal(size=nj), None
        expected_integral = integral.copy()
        for _ in range(50):
            action, q = rng.normal(size=model.nv) * lim, rng.normal(size=model.nq)
            q_ref, qd_ref = rng.normal(size=nj), rng.normal(size=nj)
            e = q_ref - q[7:]
            expected_integral += e * 0.1
            servo = b * (qd_ref + e / 0.2 + expected_integral / (0.2 * 1.5))
            want = np.array(action)
            want[6:] = _clip(want[6:] + servo, -model.effort_limit, model.effort_limit)
            got = EK.joint_servo(
                action,
                q,
                q_ref,
                qd_ref,
                integral,
                EK.JointServo(b, -model.effort_limit, model.effort_limit, 0.1, 0.2, 0.2 * 1.5),
                np.empty(model.nv),
            )
            assert same(got, want) and same(integral, expected_integral)
        ref = JointReference.sweep(model, period_s=7.0)
        for t in rng.uniform(0, 60, 50):
            q1, qd1 = ref._at(t)
            qa, qda = ref.fn(np.array([t]))
            assert same(q1, qa[0]) and same(qd1, qda[0])


@pytest.mark.parametrize(
    "opts",
    [
        dict(radius=10.0, speed_tolerance=10.0, hold_s=0.1),  # success at once
        dict(max_tilt_deg=0.05),
    ],
)  # failure within a few periods
def test_batched_reach_success_and_failure_equal_single_envs(opts):
    """Reach's batched observation and reward (its success bonus, its failure's cost) equal the
    single environments bit for bit, through autoreset."""
    ve, vr, vdone = _vector_against_singles(
        "Reach", 2, 5, model="bluerov2-alpha5", duration=1.0, randomize=dict(joint_noise_rad=0.1), **opts
    )
    assert ve.unwrapped._batched_task is not None and vdone.any(axis=0).all()
    bonus = "hold_s" in opts
    assert (vr[vdone] > 5.0).all() if bonus else (vr[vdone] < -10.0).all()
    ve.close()


def _outputs_equal(a, b) -> bool:
    """Bit-identical: the same types, and arrays (and floats) of the same bytes, dicts in the same order."""
    if type(a) is not type(b):
        return False
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    if isinstance(a, float):
        return np.float64(a).tobytes() == np.float64(b).tobytes()
    if isinstance(a, dict):
        return list(a) == list(b) and all(_outputs_equal(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(_outputs_equal(x, y) for x, y in zip(a, b))
    return a == b


@pytest.mark.parametrize("task", ["Reach", "StationKeep", "Push"])
def test_step_equals_the_episode_steps_outcome_bit_for_bit(task):
    """UVMSEnv.step (the episode's period, then the observation and reward, no StepOutcome) gives
    what concluding the episode's own step gives (Episode.step, then UVMSEnv.conclude), bit for
    bit: observations, rewards, flags, info (metrics at each episode's end) and the log, over
    seeded random actions with the domain randomisation on."""
    opts = dict(
        model="bluerov2-alpha5",
        duration=3.0,
        randomize=dict(
            mismatch={"mass_scale": [0.9, 1.1]},
            current_W=0.1,
            joint_noise_rad=0.1,
            position_noise_m=0.05,
            **({"object_offset_m": 0.05} if task == "Push" else {}),
        ),
    )
    fast, ref = make_env(task, **opts), make_env(task, **opts)
    actions = np.random.default_rng(5).uniform(-1.0, 1.0, (80, fast.action_space.shape[0]))
    assert _outputs_equal(fast.reset(seed=4), ref.reset(seed=4))
    ends = 0
    for a in actions:
        out = fast.step(a)
        assert _outputs_equal(out, ref.conclude(ref.episode.step(command=ref.command(a))))
        if out[2] or out[3]:
            ends += 1
            assert "metrics" in out[4]
            assert _outputs_equal(fast.result().columns(), ref.result().columns())
            assert _outputs_equal(fast.reset(seed=ends), ref.reset(seed=ends))
    assert ends >= 2
    assert _outputs_equal(fast.result().columns(), ref.result().columns())


def test_task_metrics_equal_the_numpy_expressions_bit_for_bit():
    """Reach's and StationKeep's metrics (row norms and the RMS without np.linalg.norm's and
    np.mean's wrappers) are those NumPy expressions' numbers."""
    for name in ("Reach", "StationKeep"):
        env = make_env(name, model="nessie-hdt", duration=2.0, randomize=dict(joint_noise_rad=0.2))
        env.reset(seed=1)
        rng = np.random.default_rng(1)
        while True:
            _, _, te, tr, info = env.step(rng.uniform(-1.0, 1.0, env.action_space.shape))
            if te or tr:
                break
        res, task = env.result(), env.task
        if name == "Reach":
            d = np.linalg.norm(res.p_WE - task.goal, axis=1)
            expected = {"final_distance_m": float(d[-1]), "min_distance_m": float(d.min())}
        else:
            e = np.linalg.norm(res.q[:, :3] - task.p0, axis=1)
            expected = {"position_rms_m": float(np.sqrt(np.mean(e**2))), "position_max_m": float(e.max())}
        assert _outputs_equal(info["metrics"], expected)
