"""The planned expert's whole-song IK precompute with each solver, side by side, song by song.

Usage: .venv/bin/python benchmarks/ik_speed.py [--split train|id|ood] [--subset N] [--json out.json]

For every song the precompute (`PlannedExpert.reset` with the cache off: the plan and every
step's IK targets) runs with `expert:ik=scipy` (`scipy.optimize.least_squares` itself) and the
default `expert:ik=trf` (`rp1m_bench.experts.trf.solve`), alternating which goes first, in one
process on one BLAS thread. It records the CPU seconds of each (scaled to a 550-step chunk) and
whether the two gave the same targets and left-out notes to the bit.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import provenance  # noqa: E402

from rp1m_bench.atomic import write_json
from rp1m_bench.experts import PlannedExpert
from rp1m_bench.music.library import load_song
from rp1m_bench.music.splits import split_songs
from rp1m_bench.play import worker_env
from rp1m_bench.progress import progress_bar

SOLVERS = ("scipy", "trf")


def precompute(env, ik: str) -> tuple[float, np.ndarray, np.ndarray]:
    env.reset(seed=0)
    expert = PlannedExpert(cache="off", ik=ik)
    start = time.process_time()
    expert.reset(env, 0)
    return time.process_time() - start, expert._targets, expert.skipped_keys


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--split", default="train")
    parser.add_argument("--subset", type=int, default=None, help="the first N songs of the split")
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    songs = split_songs(args.split)[: args.subset]
    env = worker_env()
    rows = []
    with threadpool_limits(limits=1), progress_bar(True, "IK precompute", len(songs)) as advance:
        for i, song_id in enumerate(songs):
            env.set_song(load_song(song_id))
            order = SOLVERS if i % 2 == 0 else SOLVERS[::-1]
            out = {ik: precompute(env, ik) for ik in order}
            scale = 550 / env.song.n_steps
            rows.append({
                "song": song_id, "steps": env.song.n_steps,
                **{f"cpu_s_per_chunk_{ik}": out[ik][0] * scale for ik in SOLVERS},
                "identical": bool(np.array_equal(out["scipy"][1], out["trf"][1])
                                  and np.array_equal(out["scipy"][2], out["trf"][2])),
                "max_abs_difference": float(np.abs(out["scipy"][1] - out["trf"][1]).max()),
            })
            advance()
    cpu = {ik: np.array([r[f"cpu_s_per_chunk_{ik}"] for r in rows]) for ik in SOLVERS}
    ratio = cpu["scipy"] / cpu["trf"]
    summary = {
        "songs": len(rows),
        "identical_songs": sum(r["identical"] for r in rows),
        **{f"cpu_s_per_chunk_median_{ik}": float(np.median(cpu[ik])) for ik in SOLVERS},
        "speedup_median": float(np.median(ratio)),
        "speedup_range": [float(ratio.min()), float(ratio.max())],
    }
    print(json.dumps(summary, indent=1))
    if args.json:
        result = {"benchmark": "ik_speed", "settings": vars(args) | {"json": str(args.json)},
                  **provenance(), "summary": summary, "songs": rows}
        write_json(args.json, result)


if __name__ == "__main__":
    main()
