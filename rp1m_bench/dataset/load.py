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
    """Returns a collection's size, songs, mean episode F1 and collection record (`dataset info`)."""
    ds = open_dataset(root, repo_id)
    table = episodes_table(root, repo_id)
    return {
        "root": str(ds.root), "episodes": ds.num_episodes, "frames": ds.num_frames,
        "songs": int(table["song_id"].nunique()), "f1_mean": float(table["f1"].mean()),
        "collection": collection_info(root, repo_id),
    }


def content_sha256(root: Path | None = None, repo_id: str = F.REPO_ID) -> str | None:
    """Returns the sha256 of a dataset's info and data files, or None when it is not on this machine."""
    root = dataset_root(root, repo_id)
    if not (root / "meta" / "info.json").exists():
        return None
    digest = hashlib.sha256()
    for path in [root / "meta" / "info.json", *sorted((root / "data").rglob("*.parquet"))]:
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def episodes_above(threshold: float, root: Path | None = None, repo_id: str = F.REPO_ID,
                   songs: list[str] | None = None) -> list[int]:
    """Returns the indices of episodes with F1 ≥ threshold (of `songs`, when given)."""
    table = episodes_table(root, repo_id)
    keep = table["f1"] >= threshold
    if songs is not None:
        keep &= table["song_id"].isin(songs)
    return [int(i) for i in table.loc[keep, "episode_index"]]
