"""Writes whole episodes into a LeRobotDataset with lerobot's own API, fast, with rp1m's episode columns.

Stock `add_frame`/`save_episode` writes a 1144+39-dim state-only stream at ~800 frames/s; three parts
of `save_episode` do per-row or per-dimension Python work that a state-only dataset does not need:
`embed_images` (a per-row `datasets.map` that embeds image bytes: a no-op without images),
`compute_episode_stats` (a 5000-bin histogram per dimension, in a Python loop) and
`datasets.Dataset.from_dict` (encodes each row's arrays as Python lists). `fast_writes()` swaps them,
for the duration of one `save_episode`, for versions that produce the same bytes: a table built
column-wise with the same Arrow schema, the same histogram quantiles computed for all dimensions at
once. `tests/test_dataset_writer.py` pins the written parquet tables and statistics to the stock path.

Per-episode columns (`features.EPISODE_COLUMNS`) ride in the `episode_metadata` dict that
`LeRobotDataset.save_episode` passes to `LeRobotDatasetMetadata.save_episode`; lerobot has no public
argument for them, but they load back in `meta.episodes` and `aggregate_datasets` keeps them.
"""

from __future__ import annotations

import contextlib
import types
import uuid
from pathlib import Path

import numpy as np

from rp1m_bench.dataset import features as F


def exact_feature_stats(array: np.ndarray, quantiles=(0.01, 0.10, 0.50, 0.90, 0.99),
                        bins: int = 5000) -> dict[str, np.ndarray]:
    """Returns lerobot's `get_feature_stats(array, axis=0)` for a 2-D array, vectorized over dimensions.

    Same statistics and the same histogram-interpolated quantiles as lerobot 0.4.4's
    `RunningQuantileStats` on one batch (5000 bins between min and max), without its per-dimension
    loops: a quantile only needs the bin of the value of the right rank and the counts around it.
    """
    x = array.reshape(len(array), -1)
    n, dims = x.shape
    lo, hi = np.min(x, axis=0), np.max(x, axis=0)
    mean = np.mean(x, axis=0)
    mean_sq = np.mean(x**2, axis=0)
    stats = {
        "min": lo, "max": hi, "mean": mean,
        "std": np.sqrt(np.maximum(0, mean_sq - mean**2)), "count": np.array([n]),
    }
    edges = np.linspace(lo - 1e-10, hi + 1e-10, bins + 1, axis=1)  # (dims, bins+1), as per-dim linspace
    # Bin of each value as np.histogram with explicit edges: edges[k] <= v < edges[k+1], last closed.
    xs = np.sort(x, axis=0).T.astype(np.float64)  # (dims, n), sorted per dimension
    width = (edges[:, -1] - edges[:, 0]) / bins
    guess = np.floor((xs - edges[:, :1]) / np.where(width > 0, width, 1)[:, None])
    idx = np.clip(guess, 0, bins - 1).astype(np.int64)
    rows = np.arange(dims)[:, None]
    for _ in range(8):  # correct the arithmetic guess against the real edges
        down = xs < edges[rows, idx]
        up = (xs >= edges[rows, idx + 1]) & (idx < bins - 1)
        if not (down.any() or up.any()):
            break
        idx = idx - down + up
    for q in quantiles:
        target = q * n
        rank = max(int(np.ceil(target)), 1) - 1  # cumsum[k] >= target first at the bin of this value
        k = idx[:, rank]
        before = (idx < k[:, None]).sum(axis=1).astype(np.float64)  # cumsum[k - 1]
        in_bin = (idx == k[:, None]).sum(axis=1).astype(np.float64)
        r = np.arange(dims)
        value = edges[r, k] + (target - before) / in_bin * (edges[r, k + 1] - edges[r, k])
        stats[f"q{int(q * 100):02d}"] = np.where(k == 0, edges[:, 0], value)
    return stats


def _fast_episode_stats(episode_data: dict, features: dict, quantile_list=None) -> dict:
    from lerobot.datasets.compute_stats import compute_episode_stats

    if quantile_list is not None or any(ft["dtype"] in ("image", "video") for ft in features.values()):
        return compute_episode_stats(episode_data, features, quantile_list)
    out = {}
    for key, data in episode_data.items():
        if features[key]["dtype"] == "string":
            continue
        data = np.asarray(data)
        if len(data) < 2:
            return compute_episode_stats(episode_data, features, quantile_list)
        stats = exact_feature_stats(data)
        if data.ndim == 1:  # lerobot keeps dims for 1-D features
            stats = {k: v if k == "count" else v.reshape(1) for k, v in stats.items()}
        out[key] = stats
    return out


def _arrow_table(mapping: dict, hf_features):
    """Returns the Arrow table `datasets.Dataset.from_dict(mapping, features)` builds, column-wise."""
    import pyarrow as pa

    schema = hf_features.arrow_schema
    columns = []
    for field in schema:
        values = np.asarray(mapping[field.name])
        if pa.types.is_fixed_size_list(field.type) or pa.types.is_list(field.type):
            flat = pa.array(values.reshape(-1), type=field.type.value_type)
            if pa.types.is_fixed_size_list(field.type):
                columns.append(pa.FixedSizeListArray.from_arrays(flat, field.type.list_size))
            else:
                offsets = pa.array(np.arange(0, values.size + 1, values.shape[1], dtype=np.int32))
                columns.append(pa.ListArray.from_arrays(offsets, flat, type=field.type))
        else:
            columns.append(pa.array(values.reshape(len(values)), type=field.type))
    return pa.Table.from_arrays(columns, schema=schema)


class _FastDatasets(types.ModuleType):
    """`datasets` as lerobot's writer sees it, with a column-wise `Dataset.from_dict`."""

    def __init__(self, real) -> None:
        super().__init__("datasets")
        self._real = real

        class Dataset(real.Dataset):
            @classmethod
            def from_dict(cls, mapping, features=None, info=None, split=None, **kwargs):
                if features is None or kwargs:
                    return real.Dataset.from_dict(mapping, features, info, split, **kwargs)
                info = real.DatasetInfo() if info is None else info
                info.features = features
                # an in-memory episode table: a fresh fingerprint instead of hashing every byte
                return real.Dataset(_arrow_table(mapping, features), info=info, split=split,
                                    fingerprint=uuid.uuid4().hex)

        self.Dataset = Dataset

    def __getattr__(self, name):
        return getattr(self._real, name)


@contextlib.contextmanager
def fast_writes(dataset):
    """Within the block, `dataset.save_episode` of a state-only dataset skips lerobot's per-row work."""
    import lerobot.datasets.lerobot_dataset as ld

    if dataset.meta.image_keys or dataset.meta.video_keys:
        yield
        return
    saved = ld.embed_images, ld.compute_episode_stats, ld.datasets
    ld.embed_images = lambda ds: ds  # embeds image bytes; there are none
    ld.compute_episode_stats = _fast_episode_stats
    ld.datasets = _FastDatasets(saved[2])
    meta = dataset.meta
    lookup = meta.get_task_index  # a pandas row lookup per frame; an episode has one or two tasks
    memo: dict = {}
    meta.get_task_index = lambda task: memo[task] if task in memo else memo.setdefault(task, lookup(task))
    try:
        yield
    finally:
        ld.embed_images, ld.compute_episode_stats, ld.datasets = saved
        del meta.get_task_index


def _writer_class():
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    class EpisodeWriter(LeRobotDataset):
        """A LeRobotDataset that saves whole episodes at once, with extra per-episode columns."""

        _extra: dict | None = None

        def _save_episode_data(self, episode_buffer: dict) -> dict:
            metadata = super()._save_episode_data(episode_buffer)
            metadata.update(self._extra or {})
            return metadata

        def write_episode(self, arrays: dict[str, np.ndarray], task: str,
                          metadata: dict | None = None, fast: bool = True) -> int:
            """Saves one episode (`arrays`: feature -> (T, ...) array) and returns its index."""
            steps = len(arrays["action"])
            index = self.meta.total_episodes
            buffer = {
                "size": steps, "task": [task] * steps, "episode_index": index, "index": None,
                "task_index": None, "frame_index": np.arange(steps),
                "timestamp": (np.arange(steps) / self.fps).astype(np.float32), **arrays,
            }
            self._extra = dict(metadata or {})
            try:
                with fast_writes(self) if fast else contextlib.nullcontext():
                    self.save_episode(episode_data=buffer)
            finally:
                self._extra = None
            return index

    return EpisodeWriter


def create_writer(root: Path, repo_id: str = F.REPO_ID):
    """Returns an empty EpisodeWriter at `root` (which must not exist) with the RP1M features."""
    return _writer_class().create(
        repo_id=repo_id, fps=F.FPS, features=F.feature_spec(), root=root, robot_type=F.ROBOT_TYPE,
        use_videos=False,
    )
