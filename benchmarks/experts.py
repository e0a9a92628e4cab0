"""F1 and CPU cost of each expert on a fixed song sample, side by side, as a table.

Usage: .venv/bin/python benchmarks/experts.py [--split id|train|ood] [--subset N]
       [--actors [LABEL=]SPEC ...] [--workers 2] [--disable-fingers F,F] [--json out.json] [--plot out.png]
The default sample is the 12 in-distribution songs. CPU-seconds are the actor's and the
simulation's, per 550-step chunk (shorter songs are scaled up to 550 steps), one process per
core. Beside them, simulated control steps per control step (the env's own and the expert's
one-step search's, `SongResult.simulated_steps`): most of the CPU (`benchmarks/expert_profile.py`)
and, unlike CPU-seconds on a shared virtual machine whose speed drifts from minute to minute, the
same on every machine. Every actor after the first is also compared with the first, song by song
(mean paired F1 difference and its standard error; median per-song CPU and simulation ratios).

Each song is one worker's task: it plays the song with every actor in turn, so an actor's CPU-seconds
and the reference's on a song are measured a minute apart, not a whole sweep of the pool apart (the
VM's speed drifts by up to 2x over an afternoon). Each song starts with the planned expert's
precompute cache empty, so a spec with `cache=off` (or the first of the song's actors with the cache
on) pays the cold cost, and a later actor with the cache on the cost with the song's plan and IK
targets cached, and the re-strike postures the song's earlier actors solved (in memory, as a worker's
later rollouts of a song reuse them; the actor-by-actor sweeps before read the cache from disk, without).
The earlier expert is `expert:search=every,cache=off`:

    benchmarks/experts.py --split train --actors before=expert:search=every,cache=off \
        cold=expert warm=expert --json benchmarks/results/expert_speed_pool.json

`--compare FILE --reference LABEL` compares every actor of an earlier --json result (of an unfinished
one, on the songs it finished) with another of its actors than the first, song by song, and adds the comparison to the file
(`paired_with_<LABEL>`); `--reference OTHER.json:LABEL` takes the reference from another run (pair
across runs only where an actor both ran scored the same on every song, as the README says).

With --json the run resumes: the file is written after every song (`"complete": false` until the
last; an unfinished file holds the songs every actor played, so it compares like a smaller run), and
a run with the same settings at the same commit keeps them, so a killed run loses only the songs in
flight, which start again cold.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import REPO, provenance  # noqa: E402

from rp1m_bench.atomic import write_json
from rp1m_bench.evaluation.evaluator import SongResult, evaluate_song
from rp1m_bench.music.splits import split_songs
from rp1m_bench.parallel import fan_out
from rp1m_bench.progress import progress_bar


def summarise(results) -> dict:
    scored = [r for r in results if r.error is None]
    if not scored:  # an actor that failed on every song played so far
        return {"songs": len(results), "errors": len(results)}
    f1 = np.array([r.metrics["f1"] for r in scored])
    cpu = np.array([r.cpu_seconds * 550 / r.steps for r in scored])
    sims = np.array([r.simulated_steps / r.steps for r in scored if r.simulated_steps])  # none in older results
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
        # control steps simulated per control step (env + search): the cost no machine's speed changes
        "simulations_per_step_mean": float(sims.mean()) if len(sims) else None,
        "simulations_per_step_median": float(np.median(sims)) if len(sims) else None,
    }


def paired(results, reference) -> dict:
    """Returns the mean per-song F1 difference from the reference actor and its standard error."""
    ref = {r.song: r.metrics["f1"] for r in reference if r.error is None}
    diff = np.array([r.metrics["f1"] - ref[r.song] for r in results if r.error is None and r.song in ref])
    ref_cpu = {r.song: r.cpu_seconds for r in reference if r.error is None and r.cpu_seconds > 0}
    cost = np.array([r.cpu_seconds / ref_cpu[r.song] for r in results
                     if r.error is None and r.song in ref_cpu and r.cpu_seconds > 0])
    ref_sims = {r.song: r.simulated_steps for r in reference if r.error is None and r.simulated_steps > 0}
    sims = np.array([r.simulated_steps / ref_sims[r.song] for r in results
                     if r.error is None and r.song in ref_sims and r.simulated_steps > 0])
    ge = lambda rs: np.mean([r.metrics["f1"] >= 0.75 for r in rs if r.error is None and r.song in ref])  # noqa: E731
    return {"songs": len(diff), "mean_f1_diff": float(diff.mean()),
            "mean_f1_diff_se": float(diff.std(ddof=1) / np.sqrt(len(diff))) if len(diff) > 1 else None,
            "share_ge_0.75_diff": float(ge(results) - ge(reference)),
            "songs_better": int(np.sum(diff > 0)), "songs_worse": int(np.sum(diff < 0)),
            "identical_f1": int(np.sum(diff == 0)),  # the same score to the bit
            "identical_simulated_steps": sum(r.error is None and r.song in ref_sims
                                             and r.simulated_steps == ref_sims[r.song] for r in results),
            "cpu_ratio_median": float(np.median(cost)) if len(cost) else None,  # this actor's CPU / the reference's
            "cpu_ratio_quartiles": [float(q) for q in np.percentile(cost, [25, 75])] if len(cost) else None,
            "simulations_ratio_median": float(np.median(sims)) if len(sims) else None}  # the same, simulated steps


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


def plot_cost(per_song: dict[str, list[dict]], path: str, title: str) -> None:
    """Writes per-chunk F1 against CPU-seconds per 550-step chunk, one colour per actor."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.8))
    for actor, rows in per_song.items():
        rows = [r for r in rows if "error" not in r]
        cpu = [r["cpu_seconds"] * 550 / r["steps"] for r in rows]
        f1 = [r["f1"] for r in rows]
        ax.scatter(cpu, f1, s=9, alpha=0.6,
                   label=f"{actor}: median {np.median(cpu):.1f} CPU-s, mean F1 {np.mean(f1):.3f}")
    ax.axvline(5.0, color="k", ls=":", lw=1)
    ax.text(5.1, ax.get_ylim()[0] + 0.02, "5 CPU-s target", fontsize=8)
    ax.set(xlabel="CPU-seconds per 550-step chunk (one process per core)", ylabel="key-press F1", title=title)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def print_comparisons(comparisons: dict, reference: str) -> None:
    for label, c in comparisons.items():
        ratio = f", CPU x{c['cpu_ratio_median']:.2f} (median per song)" if c.get("cpu_ratio_median") else ""
        if c.get("simulations_ratio_median"):
            ratio += f", simulated steps x{c['simulations_ratio_median']:.2f}"
        print(f"{label} - {reference}: F1 {c['mean_f1_diff']:+.4f} ± {c['mean_f1_diff_se'] or 0:.4f} (s.e., paired), "
              f"better on {c['songs_better']}, worse on {c['songs_worse']} of {c['songs']}{ratio}")


def compare(path: Path, reference: str | None) -> None:
    """Adds `paired_with_<reference>` (every other actor against it) to a --json result; of an unfinished
    run, on the songs it finished (its resume rewrites the file without the comparison)."""
    data = json.loads(path.read_text())
    if data.get("complete") is False:
        played = len(next(iter(data["songs"].values()), []))
        print(f"{path}: an unfinished run; comparing the {played} songs it finished")
    results = {label: [SongResult.from_json(r) for r in rows] for label, rows in data["songs"].items()}
    reference = reference or next(iter(results))
    source, label = (reference.rsplit(":", 1) if ".json:" in reference else (None, reference))
    pool = results
    if source is not None:
        other = json.loads(Path(source).read_text())
        pool = {k: [SongResult.from_json(r) for r in rows] for k, rows in other["songs"].items()}
    if label not in pool:
        raise SystemExit(f"{source or path}: no actor {label!r}; it has {', '.join(pool)}")
    comparisons = {k: paired(rs, pool[label]) for k, rs in results.items() if source is not None or k != label}
    print_comparisons(comparisons, reference)
    data["paired_with_" + reference] = comparisons
    write_json(path, data)


def play_song(actors: dict[str, str], song: str, config, cache_root: str) -> dict[str, SongResult]:
    """Plays one song with every actor in turn (a worker's task), from an empty precompute cache."""
    from rp1m_bench.experts import cache

    folder = Path(cache_root) / hashlib.sha1(song.encode()).hexdigest()[:16]
    shutil.rmtree(folder, ignore_errors=True)  # what a killed run left of this song
    os.environ["RP1M_EXPERT_CACHE"] = str(folder)
    cache.clear_memory()
    try:
        return {label: evaluate_song(spec, song, 0, config) for label, spec in actors.items()}
    finally:
        shutil.rmtree(folder, ignore_errors=True)


class Resume:
    """The --json file as the run's state: the songs a killed run finished, each played by every actor."""

    def __init__(self, out: Path, settings: dict) -> None:
        self.out, self.settings = out, settings
        self.commit = provenance()["commit"]
        self.done: dict[str, dict[str, dict]] = {}  # song -> actor -> its row
        earlier = json.loads(out.read_text()) if out.exists() else None
        if earlier is not None and earlier.get("complete") is False:
            if (earlier["settings"] != settings or earlier["commit"] != self.commit or earlier.get("dirty")
                    or earlier.get("mujoco") != provenance()["mujoco"]):
                raise SystemExit(f"{out}: an unfinished run of other settings, another commit, an uncommitted tree "
                                 f"or another MuJoCo release ({earlier['commit']}); delete it to start over")
            for label, rows in earlier["songs"].items():
                for row in rows:
                    self.done.setdefault(row["song"], {})[label] = row

    def write(self, rows: dict, per_song: dict, complete: bool, comparisons: dict | None = None) -> None:
        data = {"summary": rows, **(comparisons or {}), "settings": self.settings, **provenance(),
                "songs": per_song, "split": self.settings["split"], "subset": self.settings["subset"],
                "complete": complete}
        write_json(self.out, data)


def tables(actors: dict[str, str], songs: list[str], done: dict[str, dict[str, dict]]) -> tuple:
    """Returns (summary rows, per-song rows, results) of the songs every actor played, in `songs`' order."""
    played = [s for s in songs if s in done]
    per_song = {label: [done[s][label] for s in played] for label in actors}
    results = {label: [SongResult.from_json(r) for r in rows] for label, rows in per_song.items()}
    rows = {label: {"actor": spec, **summarise(results[label])} for label, spec in actors.items()}
    return rows, per_song, results


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--split", default="id")
    parser.add_argument("--subset", type=int, default=None)
    parser.add_argument("--actors", nargs="+", default=["expert", "none", "random"],
                        help="actor specs, each optionally LABEL=SPEC")
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--disable-fingers", default="")
    parser.add_argument("--json", default=None)
    parser.add_argument("--plot", default=None, help="write a per-chunk F1 histogram PNG here")
    parser.add_argument("--plot-cost", default=None, help="write per-chunk F1 against CPU-seconds here")
    parser.add_argument("--replot", default=None, help="only draw the plots from this earlier --json result")
    parser.add_argument("--compare", default=None, help="only compare the actors of this earlier --json result "
                        "with --reference, and add that to the file")
    parser.add_argument("--reference", default=None, help="the actor --compare compares the others with")
    args = parser.parse_args()
    if args.compare:
        compare(Path(args.compare), args.reference)
        return
    if args.replot:
        data = json.loads(Path(args.replot).read_text())
        title = f"{len(next(iter(data['songs'].values())))} chunks of split {data['split']!r}"
        if args.plot:
            plot_distribution(data["songs"], args.plot, title)
        if args.plot_cost:
            plot_cost(data["songs"], args.plot_cost, title)
        return
    from rp1m_bench.env import EnvConfig, parse_fingers

    config = EnvConfig(disabled_fingers=parse_fingers(args.disable_fingers))
    songs = split_songs(args.split, args.subset)
    actors = dict(a.split("=", 1) if "=" in a.split(":")[0] else (a, a) for a in args.actors)
    settings = {"split": args.split, "subset": args.subset, "actors": actors, "seed": 0,
                "disabled_fingers": list(config.disabled_fingers), "workers": args.workers or os.cpu_count(),
                "schedule": "each song played by every actor in turn"}
    out = Path(args.json) if args.json else None
    state = Resume(out, settings) if out else None
    done = state.done if state else {}
    if done:
        print(f"{len(done)} songs kept from the interrupted run in {out}")
    cache_root = REPO / "runs" / "benchmarks" / out.stem / "cache" if out else Path(tempfile.mkdtemp(prefix="rp1m-expert-"))
    tasks = {s: (actors, s, config, str(cache_root)) for s in songs if s not in done}
    with progress_bar(True, f"{len(actors)} actors per song", len(tasks)) as advance:
        for song, result in fan_out(play_song, tasks, args.workers):
            if isinstance(result, Exception):  # the worker itself died: not kept, a rerun retries the song
                print(f"{song}: its worker died ({result}); rerun the command to play it again")
                continue
            done[song] = {label: r.to_json() for label, r in result.items()}
            if state and len(done) < len(songs):
                state.write(*tables(actors, songs, done)[:2], complete=False)
            advance()
    shutil.rmtree(cache_root, ignore_errors=True)
    rows, per_song, results = tables(actors, songs, done)
    if len(done) < len(songs):
        raise SystemExit(f"{len(songs) - len(done)} songs unplayed; the file keeps the {len(done)} played")
    first = next(iter(actors))
    comparisons = {label: paired(results[label], results[first]) for label in actors if label != first}
    cols = ["mean_f1", "median_f1", "share_f1_ge_0.75", "share_f1_ge_0.5", "mean_onset_f1",
            "cpu_s_per_chunk_median", "cpu_s_per_chunk_max", "simulations_per_step_median"]
    print(f"{len(songs)} songs of split {args.split!r}" + (f" (first {args.subset})" if args.subset else ""))
    print(f"{'actor':10s} " + " ".join(f"{c:>14s}" for c in cols))
    for label, row in rows.items():
        print(f"{label:10s} " + " ".join(f"{row[c]:14.3f}" if row.get(c) is not None else f"{'-':>14s}" for c in cols))
    print_comparisons(comparisons, first)
    if args.plot:
        plot_distribution(per_song, args.plot, f"{len(songs)} chunks of split {args.split!r}")
    if args.plot_cost:
        plot_cost(per_song, args.plot_cost, f"{len(songs)} chunks of split {args.split!r}")
    if state:
        state.write(rows, per_song, complete=True, comparisons={"paired_with_" + first: comparisons})


if __name__ == "__main__":
    main()
