"""Opening the RP1M dataset offline, and its per-episode and per-song metadata."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from rp1m_bench.dataset import features as F
from rp1m_bench.dataset.collect import COLLECTION_FILE, SONGS_FILE, default_root
from rp1m_bench.errors import Rp1mError


class DatasetMissing(Rp1mError):
    """No dataset where one was expected."""


def dataset_root(root: Path | None = None, repo_id: str = F.REPO_ID) -> Path:
    """Returns the dataset folder, or raises DatasetMissing saying how to make one."""
    root = Path(root) if root else default_root(repo_id)
    if not (root / "meta" / "info.json").exists():
        raise DatasetMissing(
            f"no RP1M dataset at {root}: make one with `rp1m-bench collect --songs 12 --rollouts 2"
            + ("`" if root == default_root(repo_id) else f" --root {root}`")
        )
    return root


def open_dataset(root: Path | None = None, repo_id: str = F.REPO_ID, **kwargs):
    """Returns `LeRobotDataset(repo_id, root=...)` of a local dataset, never calling the Hub."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    root = dataset_root(root, repo_id)
    check_features(root)
    return LeRobotDataset(repo_id, root=root, **kwargs)


def check_features(root: Path) -> None:
    """Raises when the dataset at `root` lacks the RP1M features or has other shapes (datasets
    collected before `executed_action` was recorded still load)."""
    info = json.loads((root / "meta" / "info.json").read_text())
    have = info.get("features", {})
    for name, spec in F.feature_spec().items():
        if name == "executed_action" and name not in have:
            continue
        if name not in have:
            raise Rp1mError(f"{root}: dataset has no feature {name!r}; it is not an RP1M dataset")
        if tuple(have[name]["shape"]) != tuple(spec["shape"]):
            raise Rp1mError(
                f"{root}: feature {name!r} has shape {tuple(have[name]['shape'])}, RP1M's is {spec['shape']}"
            )


def episodes_table(root: Path | None = None, repo_id: str = F.REPO_ID):
    """Returns a DataFrame with one row per episode: index, length and the rp1m columns."""
    from lerobot.datasets.utils import load_episodes

    root = dataset_root(root, repo_id)
    episodes = load_episodes(root).to_pandas()
    columns = ["episode_index", "length", *[c for c in F.EPISODE_COLUMNS if c in episodes.columns]]
    table = episodes[columns].copy()
    table.columns = [c.removeprefix("rp1m/") for c in columns]
    return table


def song_summary(root: Path | None = None, repo_id: str = F.REPO_ID) -> dict[str, dict]:
    """Returns the per-song F1 summary that collection wrote (song id -> statistics)."""
    return json.loads((dataset_root(root, repo_id) / SONGS_FILE).read_text())


def collection_info(root: Path | None = None, repo_id: str = F.REPO_ID) -> dict:
    """Returns what the collection run was asked for and what it made."""
    path = dataset_root(root, repo_id) / COLLECTION_FILE
    return json.loads(path.read_text()) if path.exists() else {}


def dataset_info(root: Path | None = None, repo_id: str = F.REPO_ID) -> dict:
    """Returns a collection's size, songs, mean episode F1, the numeric paths its expert computed with,
    its data and file hashes, and its collection record (`dataset info`)."""
    ds = open_dataset(root, repo_id)
    table = episodes_table(root, repo_id)
    return {
        "root": str(ds.root), "episodes": ds.num_episodes, "frames": ds.num_frames,
        "songs": int(table["song_id"].nunique()), "f1_mean": float(table["f1"].mean()),
        "numerics": sorted(set(table["numerics"].fillna("")) - {""}) if "numerics" in table else [],
        "data_sha256": data_sha256(ds.root), "content_sha256": content_sha256(ds.root),
        "collection": collection_info(root, repo_id),
    }


def _parquet_files(root: Path) -> list[Path]:
    """A dataset's data parquet files in frame order (chunk-000/file-000, ...)."""
    return sorted((root / "data").rglob("*.parquet"))


def _dataset_files(root: Path) -> list[Path]:
    """The files that hold a dataset's frames: meta/info.json, then the data parquet files."""
    return [root / "meta" / "info.json", *_parquet_files(root)]


_HASHES: dict[tuple, str] = {}  # (kind, root, each file's name and stat) -> hash, within a process


def _memo(kind: str, root: Path, compute) -> str:
    """`compute()`, remembered while the dataset's info and data files are the same files, unchanged
    (name, size, inode, mtime, ctime: a copy that keeps the mtime still gets a new ctime):
    `benchmark` and each cell's `train` ask for the same dataset's hashes (~30 s at 600k frames)."""
    root = root.resolve()
    key = [kind, str(root)]
    for path in _dataset_files(root):
        st = path.stat()
        key.append((path.relative_to(root).as_posix(), st.st_size, st.st_ino, st.st_mtime_ns, st.st_ctime_ns))
    key = tuple(key)
    if key not in _HASHES:
        _HASHES[key] = compute()
    return _HASHES[key]


def content_sha256(root: Path | None = None, repo_id: str = F.REPO_ID) -> str | None:
    """Returns the sha256 of a dataset's info and data files, or None when it is not on this machine."""
    root = Path(root) if root else default_root(repo_id)
    if not (root / "meta" / "info.json").exists():
        return None
    return _memo("files", root, lambda: _content_sha256(root))


def _content_sha256(root: Path) -> str:
    digest = hashlib.sha256()
    for path in _dataset_files(root):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def data_sha256(root: Path | None = None, repo_id: str = F.REPO_ID) -> str | None:
    """Returns the sha256 of a dataset's frames as values, or None when it is not on this machine.

    Each column's values in frame order and the features' dtypes and shapes, not the files' bytes
    (`content_sha256`), which also carry the parquet writer's version (`created_by`) and how the
    merge split the frames into files: the same data written by another pyarrow hashes the same.
    The frames only: the per-episode metadata (meta/episodes: song ids, F1) and tasks are not in it.
    """
    root = Path(root) if root else default_root(repo_id)
    if not (root / "meta" / "info.json").exists():
        return None
    return _memo("data", root, lambda: _data_sha256(root))


def _data_sha256(root: Path) -> str:
    import pyarrow as pa
    import pyarrow.parquet as pq

    info = json.loads((root / "meta" / "info.json").read_text())
    head = {"fps": info.get("fps"), "features": {k: [v.get("dtype"), v.get("shape")] for k, v in sorted(info["features"].items())}}
    columns = {}  # name -> sha256 of its values so far
    for path in _parquet_files(root):
        table = pq.read_table(path)
        for name in table.column_names:
            column = table.column(name).combine_chunks()
            if pa.types.is_fixed_size_list(column.type) or pa.types.is_list(column.type):
                column = column.flatten()
            values = column.to_numpy(zero_copy_only=False)
            if values.dtype == object:  # would hash pointers; the RP1M features are all numbers
                raise Rp1mError(f"{path}: column {name!r} is not numeric ({column.type}); data_sha256 hashes numbers")
            columns.setdefault(name, hashlib.sha256(str(values.dtype).encode())).update(values.tobytes())
    digest = hashlib.sha256(json.dumps(head, sort_keys=True).encode())
    for name in sorted(columns):
        digest.update(f"{name}:{columns[name].hexdigest()}".encode())
    return digest.hexdigest()


def episodes_above(threshold: float, root: Path | None = None, repo_id: str = F.REPO_ID,
                   songs: list[str] | None = None) -> list[int]:
    """Returns the indices of episodes with F1 ≥ threshold (of `songs`, when given)."""
    table = episodes_table(root, repo_id)
    keep = table["f1"] >= threshold
    if songs is not None:
        keep &= table["song_id"].isin(songs)
    return [int(i) for i in table.loc[keep, "episode_index"]]
