"""A collection's identity, to compare across machines and installs: its data and file hashes.

Usage: .venv/bin/python benchmarks/dataset_hashes.py --root DATASET --json benchmarks/results/<name>.json
Records the dataset's `data_sha256` (its frames as values) and `content_sha256` (its files, which
also carry the parquet writer's version), the numeric paths its episodes were computed with, its
counts, episode F1 mean and median and the collection request, with the pyarrow that wrote the
files and the machine. Two collections of one request are the same data when their `data_sha256`
agree, whatever their `content_sha256`.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import package_version, provenance  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--root", required=True, type=Path)
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    from rp1m_bench.dataset import dataset_info, episodes_table

    start = time.perf_counter()
    info = dataset_info(args.root)
    f1 = episodes_table(args.root)["f1"]
    out = {"settings": {"root": str(args.root)}, **provenance(), "pyarrow": package_version("pyarrow"),
           "seconds": round(time.perf_counter() - start, 1),
           **{k: info[k] for k in ("episodes", "frames", "songs", "numerics", "data_sha256", "content_sha256")},
           "episode_f1_mean": float(f1.mean()), "episode_f1_median": float(f1.median()),
           "request": info["collection"].get("request"), "collected_under": info["collection"].get("settings")}
    print(json.dumps({k: out[k] for k in ("episodes", "frames", "data_sha256", "content_sha256", "episode_f1_mean")}))
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
