"""F1 and CPU cost of each expert on a fixed song sample, as a table.

Usage: .venv/bin/python benchmarks/experts.py [--split id|train|ood] [--subset N] [--actors expert none random]
       [--workers 2] [--json out.json] [--plot out.png]
The default sample is the 12 in-distribution songs. CPU-seconds are the actor's and the
simulation's, per 550-step chunk (shorter songs are scaled up to 550 steps).
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from rp1m_bench.evaluation import evaluate
from rp1m_bench.music.splits import split_songs


def summarise(results) -> dict:
    scored = [r for r in results if r.error is None]
    f1 = np.array([r.metrics["f1"] for r in scored])
    cpu = np.array([r.cpu_seconds * 550 / r.steps for r in scored])
    return {
        "songs": len(results),
        "errors": len(results) - len(scored),
        "mean_f1": float(f1.mean()),
        "median_f1": float(np.median(f1)),
        "share_f1_ge_0.75": float(np.mean(f1 >= 0.75)),
        "share_f1_ge_0.5": float(np.mean(f1 >= 0.5)),
        "mean_onset_f1": float(np.mean([r.metrics["onset_f1"] for r in scored])),
        "cpu_s_per_chunk_median": float(np.median(cpu)),
        "cpu_s_per_chunk_max": float(cpu.max()),
    }


def plot_distribution(per_song: dict[str, list[dict]], path: str, title: str) -> None:
    """Writes a histogram of per-chunk F1 for each actor, with the paper's 0.75 line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.6))
    bins = np.linspace(0, 1, 41)
    for actor, rows in per_song.items():
        f1 = [r["f1"] for r in rows if "error" not in r]
        ax.hist(f1, bins=bins, alpha=0.6, label=f"{actor} (median {np.median(f1):.3f}, n={len(f1)})")
    ax.axvline(0.75, color="k", ls="--", lw=1)
    ax.text(0.755, ax.get_ylim()[1] * 0.9, "paper: 79% of\nspecialists ≥ 0.75", fontsize=8)
    ax.set(xlabel="key-press F1 per chunk", ylabel="chunks", title=title)
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--split", default="id")
    parser.add_argument("--subset", type=int, default=None)
    parser.add_argument("--actors", nargs="+", default=["expert", "none", "random"])
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--disable-fingers", default="")
    parser.add_argument("--json", default=None)
    parser.add_argument("--plot", default=None, help="write a per-chunk F1 histogram PNG here")
    args = parser.parse_args()
    from rp1m_bench.env import EnvConfig, parse_fingers

    config = EnvConfig(disabled_fingers=parse_fingers(args.disable_fingers))
    songs = split_songs(args.split, args.subset)
    rows, per_song = {}, {}
    for actor in args.actors:
        results = evaluate(actor, songs, seed=0, config=config, workers=args.workers)
        rows[actor] = summarise(results)
        per_song[actor] = [r.to_json() for r in results]
    cols = ["mean_f1", "median_f1", "share_f1_ge_0.75", "share_f1_ge_0.5", "mean_onset_f1",
            "cpu_s_per_chunk_median", "cpu_s_per_chunk_max"]
    print(f"{len(songs)} songs of split {args.split!r}" + (f" (first {args.subset})" if args.subset else ""))
    print(f"{'actor':10s} " + " ".join(f"{c:>14s}" for c in cols))
    for actor, row in rows.items():
        print(f"{actor:10s} " + " ".join(f"{row[c]:14.3f}" for c in cols))
    if args.plot:
        plot_distribution(per_song, args.plot, f"{len(songs)} chunks of split {args.split!r}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"summary": rows, "songs": per_song, "split": args.split, "subset": args.subset}, f, indent=2)


if __name__ == "__main__":
    main()
