"""The fast episode writer produces exactly what lerobot's stock save_episode writes."""

import json

import numpy as np
import pyarrow.parquet as pq
import pytest
from lerobot.datasets.compute_stats import get_feature_stats

from rp1m_bench.dataset import features as F
from rp1m_bench.dataset.writer import create_writer, exact_feature_stats
from rp1m_bench.env import split_observation, to_observation


@pytest.mark.parametrize(
    "array",
    [
        np.random.default_rng(0).normal(size=(550, 7)).astype(np.float32),
        np.random.default_rng(1).integers(-1, 88, (300, 10)).astype(np.int16),
        np.random.default_rng(2).random((200, 1)) > 0.9,
        np.zeros((50, 3), np.float32),  # constant columns
        np.arange(123),  # 1-D, like frame_index
        (np.arange(77) / 20).astype(np.float32),
        (np.random.default_rng(3).random((400, 5)) > 0.7).astype(np.float32) * 3 - 1,  # few values
        np.random.default_rng(4).normal(1e3, 1e-3, (100, 4)),  # large offset, tiny spread
    ],
)
def test_stats_equal_lerobots(array):
    expected = get_feature_stats(array, axis=0, keepdims=array.ndim == 1)
    got = exact_feature_stats(array)
    assert set(got) == set(expected)
    for key, value in expected.items():
        # values equal; lerobot's dtype of a quantile varies with its branch, JSON stores both alike
        np.testing.assert_array_equal(got[key].reshape(value.shape), value, err_msg=key)


def _episode(steps, seed):
    r = np.random.default_rng(seed)
    done = np.zeros((steps, 1), bool)
    done[-1] = True
    return {
        "observation.state": r.normal(size=(steps, F.STATE_DIM)).astype(np.float32),
        "observation.environment_state": (r.random((steps, F.ENVIRONMENT_DIM)) > 0.8).astype(np.float32),
        "action": r.normal(size=(steps, F.ACTION_DIM)).astype(np.float32),
        "executed_action": r.normal(size=(steps, F.ACTION_DIM)).astype(np.float32),
        "fingering": r.integers(-1, 88, (steps, 10)).astype(np.int16),
        "next.reward": r.normal(size=(steps, 1)).astype(np.float32),
        "next.done": done,
    }


def test_fast_writes_equal_stock_writes(tmp_path):
    roots = {}
    for fast in (False, True):
        root = tmp_path / f"fast-{fast}"
        writer = create_writer(root)
        for e, steps in enumerate((60, 35, 80)):
            meta = {"rp1m/song_id": f"song{e % 2}", "rp1m/f1": 0.25 * e}
            writer.write_episode(_episode(steps, e), task=f"song{e % 2}", metadata=meta, fast=fast)
        writer.finalize()
        roots[fast] = root
    data = [pq.read_table(roots[f] / "data/chunk-000/file-000.parquet") for f in (False, True)]
    assert data[0].equals(data[1]) and data[0].schema.equals(data[1].schema)
    episodes = [pq.read_table(roots[f] / "meta/episodes/chunk-000/file-000.parquet").to_pandas() for f in (False, True)]
    assert list(episodes[0].columns) == list(episodes[1].columns)
    for column in episodes[0].columns:
        for a, b in zip(episodes[0][column], episodes[1][column]):
            np.testing.assert_array_equal(np.asarray(a), np.asarray(b), err_msg=column)
    stats = [json.loads((roots[f] / "meta/stats.json").read_text()) for f in (False, True)]
    assert stats[0] == stats[1]
    assert list(episodes[1]["rp1m/f1"]) == [0.0, 0.25, 0.5]


def test_observation_split_round_trips():
    obs = np.random.default_rng(0).normal(size=(5, 1144)).astype(np.float32)
    state, env_state = split_observation(obs)
    assert state.shape == (5, 76) and env_state.shape == (5, 1068)
    np.testing.assert_array_equal(to_observation(state, env_state), obs)
    spec = F.feature_spec()
    for name in ("observation.state", "observation.environment_state", "action"):
        assert len(spec[name]["names"]) == spec[name]["shape"][0]
        assert len(set(spec[name]["names"])) == spec[name]["shape"][0]  # unique names
    assert spec["action"]["names"][0] == "rh_A_WRJ2" and spec["action"]["names"][-1] == "sustain"
