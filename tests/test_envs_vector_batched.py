"""The vector environment's batched Python: its infos are Gymnasium's own, key for key."""

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import uvms.envs  # noqa: E402,F401  (registers the ids)
from uvms.envs.vector import UVMSVectorEnv  # noqa: E402


def _same(a, b) -> bool:
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return a.dtype == b.dtype and a.shape == b.shape and all((x is y) or np.array_equal(x, y) for x, y in zip(a, b))


def test_gathered_infos_equal_gymnasiums_add_info_per_environment():
    ve = UVMSVectorEnv("Reach", 4, model="bluerov2-alpha5", duration=0.3)
    env_infos = [
        {"t": 0.1, "distance_m": 0.5, "reason": "", "n": 3, "ok": True},
        None,
        {
            "t": 0.2,
            "reason": "tilted",
            "metrics": {"final_distance_m": 0.25},
            "success": False,
            "flag": np.float32(2.0),
        },
        {"t": 0.3, "distance_m": 1, "ok": False, "n": 7},
    ]
    final = [None, {"final_obs": np.arange(3.0), "final_info": {"t": 0.1, "x": 1.0}}, None, None]
    reference: dict = {}
    for i in range(4):
        for d in (final[i], env_infos[i]):
            if d is not None:
                reference = ve._add_info(reference, d, i)
    got = ve._gather_infos(env_infos, ve._gather_infos(final))
    assert _same(got, reference)
    same_keys = [{"t": 0.1 * i, "reason": "", "ok": i % 2 == 0} for i in range(4)]  # the usual step's infos
    reference = {}
    for i, d in enumerate(same_keys):
        reference = ve._add_info(reference, d, i)
    assert _same(ve._gather_infos(same_keys), reference) and ve._gather_infos([None] * 4) == {}
    assert got["distance_m"].dtype == np.float64 and got["distance_m"][3] == 1.0 and not got["_distance_m"][2]
    ve.close()


def _equal(a, b) -> bool:
    """Byte for byte: the same keys, dtypes, shapes and numbers (NaN equal to NaN)."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_equal(a[k], b[k]) for k in a)
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype != b.dtype or a.shape != b.shape:
        return False
    if a.dtype == object:
        return all(_equal(x, y) if isinstance(x, (dict, np.ndarray)) else x == y for x, y in zip(a.ravel(), b.ravel()))
    return a.tobytes() == b.tobytes()


def _same_logs(vector, sync) -> bool:
    """Every environment's log so far (its episode's rows: uvms.Episode) byte for byte."""
    for a, b in zip(vector.unwrapped.envs, sync.envs):
        ra, rb = a.result(), b.result()
        if not (_equal(ra.extra, rb.extra) and ra.extra.keys() == rb.extra.keys()):
            return False
        if not all(_equal(getattr(ra, k), getattr(rb, k)) for k in ("t", "q", "v", "tau", "f_contact_W", "p_WE")):
            return False
    return True


def _counting_steps_in_arrays(vector) -> list:
    """The vector's steps in arrays (UVMSVectorEnv._step_all), counted into the list returned."""
    u = vector.unwrapped
    counted: list = []
    step_all = u._step_all

    def counting(*args):
        counted.append(1)
        return step_all(*args)

    u._step_all = counting
    return counted


@pytest.mark.parametrize("mode", ["next_step", "same_step"])
def test_batched_push_vector_equals_gymnasiums_sync_vector_of_single_envs(mode):
    # the batched vector (one compiled call, the batched observation and reward) against
    # Gymnasium's own SyncVectorEnv of single environments of the same seeds, with random actions
    # over episodes that end and reset: observations, rewards, flags and infos byte for byte
    from uvms.envs import make_env

    n, steps = 12, 13
    opts = dict(duration=0.4, randomize=dict(object_offset_m=0.2, stiffness=[1e3, 1e5], joint_noise_rad=0.2))
    ve = gym.make_vec("uvms/Push-v0", num_envs=n, vectorization_mode="vector_entry_point", autoreset_mode=mode, **opts)
    assert ve.unwrapped.batched and ve.unwrapped._batched_task is not None
    modes = {"next_step": gym.vector.AutoresetMode.NEXT_STEP, "same_step": gym.vector.AutoresetMode.SAME_STEP}
    sync = gym.vector.SyncVectorEnv([lambda: make_env("Push", **opts) for _ in range(n)], autoreset_mode=modes[mode])
    in_arrays = _counting_steps_in_arrays(ve)
    o1, i1 = ve.reset(seed=3)
    o2, i2 = sync.reset(seed=3)
    assert _equal(o1, o2) and _equal(i1, i2)
    rng = np.random.default_rng(1)
    ended, ordinary, resetting = 0, 0, False
    for _ in range(steps):
        a = rng.uniform(-1.0, 1.0, ve.action_space.shape).astype(ve.action_space.dtype)
        got, ref = ve.step(a), sync.step(a)
        for x, y in zip(got, ref):
            assert _equal(x, y)
        assert _same_logs(ve, sync)
        ends = bool(np.any(got[2] | got[3]))
        ordinary += int(not ends and not resetting)  # a step in arrays: none ends, none resets
        resetting = ends and mode == "next_step"
        ended += int(np.sum(got[2] | got[3]))
    assert ended >= n  # every environment's episode ended (4 periods of 0.4 s) and it was reset
    assert len(in_arrays) == ordinary >= steps // 2
    assert not np.array_equal(o1[0], o1[1])  # per-environment randomisation
    ve.close()
    sync.close()


def test_batched_push_vector_in_contact_equals_single_envs():
    # the object's plane through the end-effector's start: environments push, leave and touch
    # again (the wrist wrench, f_n, the force term), over steps in arrays and an episode's end
    from uvms.envs import make_env

    n, opts = 6, dict(duration=1.0, randomize=dict(stiffness=[1e3, 1e5], joint_noise_rad=0.2))
    probe = make_env("Push", **opts)
    o, _ = probe.reset(seed=3)
    goal = o[probe.observation_layout["p_WE"]].astype(float).tolist()
    ve = gym.make_vec("uvms/Push-v0", num_envs=n, vectorization_mode="vector_entry_point", **opts)
    sync = gym.vector.SyncVectorEnv([lambda: make_env("Push", **opts) for _ in range(n)])
    in_arrays = _counting_steps_in_arrays(ve)
    got0, ref0 = ve.reset(seed=3, options={"goal_W": goal}), sync.reset(seed=3, options={"goal_W": goal})
    assert all(_equal(x, y) for x, y in zip(got0, ref0))
    rng = np.random.default_rng(1)
    touching = apart = wrenched = 0
    wrench = ve.unwrapped.observation_layout["wrench_E"]
    for _ in range(13):
        a = rng.uniform(-1.0, 1.0, ve.action_space.shape).astype(ve.action_space.dtype)
        got, ref = ve.step(a), sync.step(a)
        for x, y in zip(got, ref):
            assert _equal(x, y)
        assert _same_logs(ve, sync)
        if "f_n" in got[4]:
            touching += int(np.sum(got[4]["f_n"] > 0))
            apart += int(np.sum(got[4]["f_n"] <= 0))
        wrenched += int(np.sum(np.any(got[0][:, wrench] != 0, axis=1)))
    assert touching > 10 and apart > 10 and wrenched > 10
    assert len(in_arrays) >= 9  # (the episode's last period and the reset are each environment's own)
    ve.close()
    sync.close()
