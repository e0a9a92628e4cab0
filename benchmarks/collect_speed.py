"""Wall-clock time of `rp1m-bench collect` on this machine, with the dataset's episode F1.

Usage: .venv/bin/python benchmarks/collect_speed.py [--songs 150] [--rollouts 1] [--workers 2]
       [--expert SPEC] [--root DIR] [--json benchmarks/results/collect_speed.json]
Collects into a fresh folder (removed afterwards unless --root is given) with the expert's
precompute cache empty, so that the time is what a user regenerating the dataset waits. The
JSON keeps the settings, the code commit, the machine, and per song the shard's CPU-seconds.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import provenance  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--songs", default="150")
    parser.add_argument("--rollouts", type=int, default=1)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--expert", default=None, help="expert spec (default: collect's own)")
    parser.add_argument("--root", default=None, help="keep the dataset here (default: a temporary folder)")
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    from rp1m_bench.dataset.collect import DEFAULT_EXPERT, collect, resolve_songs

    expert = args.expert or DEFAULT_EXPERT
    songs = resolve_songs([args.songs])
    scratch = None if args.root else Path(tempfile.mkdtemp(prefix="rp1m-collect-"))
    root = Path(args.root) if args.root else scratch / "rp1m"
    os.environ["RP1M_EXPERT_CACHE"] = tempfile.mkdtemp(prefix="rp1m-expert-cache-")  # start cold
    start = time.perf_counter()
    result = collect(songs, rollouts=args.rollouts, expert=expert, root=root, workers=args.workers)
    wall = time.perf_counter() - start
    summary = json.loads((root / "meta" / "rp1m_songs.json").read_text())
    shards = sorted(root.with_name(root.name + ".shards").glob("*/rp1m_shard.json"))
    cpu = {m["song"]: m["cpu_seconds"] for m in (json.loads(p.read_text()) for p in shards)}
    f1 = np.array([s["f1_mean"] for s in summary.values()])
    out = {
        "settings": {"songs": len(songs), "rollouts": args.rollouts, "workers": args.workers, "expert": expert},
        **provenance(),
        "wall_seconds": round(wall, 1), "wall_minutes": round(wall / 60, 2),
        "episodes": result.episodes, "frames": result.frames, "errors": result.errors,
        "reused_songs": len(result.reused),
        "episode_f1_mean": float(f1.mean()), "episode_f1_median": float(np.median(f1)),
        "shard_cpu_seconds_median": float(np.median(list(cpu.values()))) if cpu else None,
        "shard_cpu_seconds": cpu,
    }
    print(f"collect {len(songs)} songs x {args.rollouts} ({expert}, {args.workers} workers): "
          f"{wall / 60:.1f} min, {result.episodes} episodes, {result.frames} frames, "
          f"episode F1 mean {f1.mean():.3f}")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))
    if scratch is not None:
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    main()
