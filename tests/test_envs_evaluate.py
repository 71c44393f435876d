"""Policy evaluation across processes and on a Dask cluster (uvms.experiments.evaluate)."""

from __future__ import annotations

import pandas as pd
import pytest

pytest.importorskip("gymnasium")

from uvms.errors import ConfigError  # noqa: E402
from uvms.experiments.evaluate import episode_runner, evaluate  # noqa: E402

OPTIONS = {"model": "bluerov2-alpha5", "duration": 1.0, "randomize": {"joint_noise_rad": 0.2, "current_W": 0.1}}
COLUMNS = ["return", "steps", "terminated", "success", "metric.final_distance_m"]


def test_episode_runner_is_one_seeded_episode():
    cfg = {"env": "uvms/Reach-v0", "options": OPTIONS, "policy": "zero", "seed": 3}
    s1, log1 = episode_runner(cfg)
    s2, log2 = episode_runner(cfg)
    assert s1 == s2 and s1["steps"] == 10 and not s1["terminated"]
    pd.testing.assert_frame_equal(log1, log2, check_exact=True)
    assert episode_runner({**cfg, "seed": 4})[0]["return"] != s1["return"]
    with pytest.raises(ConfigError, match="unknown key 'episodes'"):
        episode_runner({**cfg, "episodes": 2})
    with pytest.raises(ConfigError, match="policy 'nowhere:f': cannot import"):
        episode_runner({**cfg, "policy": "nowhere:f"})


def test_dask_local_cluster_equals_one_process(tmp_path):
    distributed = pytest.importorskip("distributed")
    seeds = [0, 1, 2, 3]
    local = evaluate("uvms/Reach-v0", "zero", seeds, OPTIONS, out_dir=tmp_path / "local", workers=1)
    with distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None, silence_logs=50
    ) as cluster:
        dask = evaluate("uvms/Reach-v0", "zero", seeds, OPTIONS, out_dir=tmp_path / "dask", scheduler=cluster)
    assert list(local["status"]) == ["ok"] * 4 and list(dask["status"]) == ["ok"] * 4
    pd.testing.assert_frame_equal(local[COLUMNS], dask[COLUMNS], check_exact=True)
    assert local["return"].nunique() == 4  # per-seed randomisation
