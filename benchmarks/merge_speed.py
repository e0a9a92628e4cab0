"""Merging collection shards: lerobot's default 100 MB data files vs ours, side by side.

Usage: .venv/bin/python benchmarks/merge_speed.py SHARDS_DIR [--shards 150]
Writes benchmarks/results/merge_speed.json. SHARDS_DIR is a collection's `<root>.shards/` folder (e.g. runs/rp1m150.shards after
`rp1m-bench collect --songs 150 --rollouts 1 --root runs/rp1m150`). aggregate_datasets appends
each shard by reading, concatenating and rewriting the open data file, so bigger files cost more.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import tempfile
import time
from pathlib import Path

from rp1m_bench.dataset.collect import MERGED_FILE_MB

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import REPO, provenance  # noqa: E402


def merge_seconds(shards: list[Path], file_mb: float | None) -> tuple[float, int]:
    from lerobot.datasets.aggregate import aggregate_datasets

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "merged"
        start = time.perf_counter()
        aggregate_datasets(repo_ids=["rp1m"] * len(shards), aggr_repo_id="rp1m", roots=shards,
                           aggr_root=out, data_files_size_in_mb=file_mb)
        return time.perf_counter() - start, len(list((out / "data").rglob("*.parquet")))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("shards_dir", type=Path)
    parser.add_argument("--shards", type=int, default=150)
    args = parser.parse_args()
    logging.disable(logging.WARNING)
    shards = sorted(p for p in args.shards_dir.iterdir() if p.is_dir() and not p.name.startswith("."))
    shards = shards[: args.shards]
    info = [json.loads((p / "meta" / "info.json").read_text()) for p in shards]
    load_before = os.getloadavg()[0]
    ours, ours_files = merge_seconds(shards, MERGED_FILE_MB)
    stock, stock_files = merge_seconds(shards, None)
    print(f"{len(shards)} shards: lerobot default files {stock:.1f} s ({stock_files} files), "
          f"{MERGED_FILE_MB:g} MB files {ours:.1f} s ({ours_files} files): {stock / ours:.2f}x")
    out = REPO / "benchmarks" / "results" / "merge_speed.json"
    out.write_text(json.dumps({"settings": {"shards": len(shards), "shards_dir": str(args.shards_dir),
                                            "ours_file_mb": MERGED_FILE_MB},
                               "episodes": sum(i["total_episodes"] for i in info),
                               "frames": sum(i["total_frames"] for i in info),
                               "load_average_1min": {"before": load_before, "after": os.getloadavg()[0]},
                               "lerobot_default_s": stock, "lerobot_default_files": stock_files, "ours_s": ours,
                               "ours_files": ours_files, "speedup": stock / ours, **provenance()}, indent=1) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
