"""Wall-clock time of `rp1m-bench collect` on this machine, with the dataset's episode F1.

Usage: .venv/bin/python benchmarks/collect_speed.py [--songs 150] [--rollouts 1] [--workers 2]
       [--expert SPEC] [--dart-noise 0.05] [--root DIR] [--json benchmarks/results/collect_speed.json]
Collects into a fresh folder (removed afterwards unless --root is given) with the expert's
precompute cache empty, so that the time is what a user regenerating the dataset waits. The
JSON keeps the settings, the code commit, the machine, and per song the shard's CPU-seconds.
`--partial SHARDS_DIR --started ISO_TIME` reports another run's shards (one stopped before the end,
or one `collect` made for something else, as `data_recipe.py` does): the songs finished (the
shards' own marks and modification times), their rate, and the time the whole request would take
at that rate (the merge not included).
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
    parser.add_argument("--dart-noise", type=float, default=0.0, help="collect's DART noise (0: none)")
    parser.add_argument("--root", default=None, help="keep the dataset here (default: a temporary folder)")
    parser.add_argument("--json", default=None)
    parser.add_argument("--partial", default=None, help="another run's <root>.shards folder (stopped or finished)")
    parser.add_argument("--started", default=None, help="when that run started (ISO time, UTC)")
    args = parser.parse_args()
    if args.partial:
        report_partial(args)
        return
    from rp1m_bench.dataset import dataset_info
    from rp1m_bench.dataset.collect import collect, default_expert, resolve_songs

    expert = args.expert or default_expert(args.dart_noise)
    songs = resolve_songs([args.songs])
    scratch = None if args.root else Path(tempfile.mkdtemp(prefix="rp1m-collect-"))
    root = Path(args.root) if args.root else scratch / "rp1m"
    os.environ["RP1M_EXPERT_CACHE"] = tempfile.mkdtemp(prefix="rp1m-expert-cache-")  # start cold
    start = time.perf_counter()
    result = collect(songs, rollouts=args.rollouts, expert=expert, root=root, workers=args.workers,
                     dart_noise=args.dart_noise)
    wall = time.perf_counter() - start
    summary = json.loads((root / "meta" / "rp1m_songs.json").read_text())
    shards = sorted(root.with_name(root.name + ".shards").glob("*/rp1m_shard.json"))
    cpu = {m["song"]: m["cpu_seconds"] for m in (json.loads(p.read_text()) for p in shards)}
    f1 = np.array([s["f1_mean"] for s in summary.values()])
    out = {
        "settings": {"songs": len(songs), "rollouts": args.rollouts, "workers": args.workers, "expert": expert,
                     "dart_noise": args.dart_noise},
        **provenance(),
        "wall_seconds": round(wall, 1), "wall_minutes": round(wall / 60, 2),
        "merge_seconds": round(result.merge_seconds, 1),  # of wall_seconds, after the last shard
        "episodes": result.episodes, "frames": result.frames, "errors": result.errors,
        "reused_songs": len(result.reused),
        "episode_f1_mean": float(f1.mean()), "episode_f1_median": float(np.median(f1)),
        "shard_cpu_seconds_median": float(np.median(list(cpu.values()))) if cpu else None,
        "shard_cpu_seconds": cpu,
        **{k: v for k, v in dataset_info(root).items() if k in ("data_sha256", "content_sha256", "numerics")},
    }
    print(f"collect {len(songs)} songs x {args.rollouts} ({expert}, {args.workers} workers): "
          f"{wall / 60:.1f} min (merge {result.merge_seconds / 60:.1f} min), {result.episodes} episodes, {result.frames} frames, "
          f"episode F1 mean {f1.mean():.3f}")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))
    if scratch is not None:
        shutil.rmtree(scratch, ignore_errors=True)


def report_partial(args) -> None:
    """Writes what a stopped collection had finished, and the rate it went at."""
    import datetime

    from rp1m_bench.dataset.collect import default_expert, resolve_songs

    started = datetime.datetime.fromisoformat(args.started).timestamp()
    marks = sorted(Path(args.partial).glob("*/rp1m_shard.json"), key=lambda p: p.stat().st_mtime)
    done = [json.loads(p.read_text()) for p in marks]
    last = marks[-1].stat().st_mtime if marks else started
    minutes = (last - started) / 60
    total = len(resolve_songs([args.songs]))
    f1 = np.array([e["f1"] for m in done for e in m["episodes"]])
    cpu_total = sum(m["cpu_seconds"] for m in done)
    # the expert the shards record (the command line's only when none finished)
    expert = done[0]["episodes"][0]["expert"] if done else args.expert or default_expert(args.dart_noise)
    out = {
        "settings": {"songs": total, "rollouts": args.rollouts, "workers": args.workers, "expert": expert,
                     "dart_noise": args.dart_noise},
        **provenance(), "stopped_early": len(done) < total,
        "songs_finished": len(done), "minutes_to_last_finished": round(minutes, 2),
        "songs_per_minute": round(len(done) / minutes, 3) if minutes > 0 else None,
        "projected_minutes_for_all_songs_without_merge": round(total * minutes / len(done), 1) if done else None,
        "episodes": len(f1), "episode_f1_mean": float(f1.mean()) if len(f1) else None,
        "shard_cpu_seconds_median": float(np.median([m["cpu_seconds"] for m in done])) if done else None,
        "shard_cpu_seconds_total": round(cpu_total, 1),
        "cpu_seconds_per_episode": round(cpu_total / len(f1), 2) if len(f1) else None,
        "shard_cpu_seconds": {m["song"]: m["cpu_seconds"] for m in done},
    }
    print(f"{len(done)} of {total} songs x {args.rollouts} in {minutes:.1f} min: "
          f"{out['songs_per_minute']} songs/min, all {total} in ~{out['projected_minutes_for_all_songs_without_merge']} "
          "min before the merge")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
