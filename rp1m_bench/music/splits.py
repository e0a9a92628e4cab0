"""The benchmark splits, kept as data in configs/splits.yaml.

- `train`: the 150-song training pool, in order; subset N is its first N songs (12 ⊂ 25 ⊂ 50 ⊂
  100 ⊂ 150);
- `id`: the in-distribution evaluation set, the 12-song subset;
- `ood`: 20 out-of-distribution songs from pieces that never appear in the pool.
"""

from __future__ import annotations

import functools
from pathlib import Path

from rp1m_bench.config import configs_dir, read_yaml
from rp1m_bench.errors import Rp1mError

SPLITS = ("train", "id", "ood")


@functools.lru_cache(maxsize=4)
def _load(path: Path) -> dict:
    if not path.is_file():
        raise Rp1mError(f"{path}: split file missing; run `python -m rp1m_bench.music.selection`")
    return read_yaml(path)


def subsets() -> tuple[int, ...]:
    """Returns the nested training-subset sizes."""
    return tuple(_load(configs_dir() / "splits.yaml")["subsets"])


def split_songs(split: str, subset: int | None = None) -> list[str]:
    """Returns the song ids of a split; `subset` N takes the first N songs of the pool."""
    data = _load(configs_dir() / "splits.yaml")
    if split not in SPLITS:
        raise Rp1mError(f"unknown split {split!r}; choose one of {SPLITS}")
    if split == "ood":
        ids = [entry["id"] for entry in data["ood"]]
    else:
        ids = [entry["id"] for entry in data["train"]]
        if split == "id":
            ids = ids[: data["subsets"][0]]
    if subset is not None:
        if split != "train":
            raise Rp1mError("--subset applies to the train split only")
        if subset not in data["subsets"]:
            raise Rp1mError(f"subset must be one of the nested sizes {data['subsets']}, got {subset}")
        ids = ids[:subset]
    return ids
