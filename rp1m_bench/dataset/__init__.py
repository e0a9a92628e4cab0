"""The RP1M LeRobotDataset: features, the fast episode writer, collection and loading."""

from rp1m_bench.dataset.collect import DEFAULT_EXPERT, collect, default_root, resolve_songs
from rp1m_bench.dataset.features import FPS, REPO_ID, episode_arrays, feature_spec
from rp1m_bench.dataset.load import (
    DatasetMissing,
    collection_info,
    content_sha256,
    data_sha256,
    dataset_info,
    dataset_root,
    episodes_above,
    episodes_table,
    open_dataset,
    song_summary,
)
from rp1m_bench.env import split_observation, to_observation  # the features' split, re-exported

__all__ = [
    "DEFAULT_EXPERT", "FPS", "REPO_ID", "DatasetMissing", "collect", "collection_info", "content_sha256", "data_sha256",
    "dataset_info", "dataset_root", "default_root", "episode_arrays", "episodes_above", "episodes_table",
    "feature_spec", "open_dataset", "resolve_songs", "song_summary", "split_observation",
    "to_observation",
]
