"""Where the training-free expert's time goes, and what its one-step search tries and wins.

Usage: .venv/bin/python benchmarks/expert_profile.py [--split train] [--subset 12]
       [--actors [LABEL=]SPEC ...] [--json benchmarks/results/expert_profile.json] [--plot out.png]
       .venv/bin/python benchmarks/expert_profile.py --replot RESULT.json --plot out.png

One process, one BLAS thread, as `collect` runs a worker. Each song is played twice per actor: the
first pass fills the expert's precompute cache (in memory), the second, the cost of every later
rollout of the song, is measured: process CPU time inside the search's one-step simulations (copy
+ physics), the rest of the search, the tracker, the restrike IK, the env's step (physics, or the
copy of a step the search already simulated, and the reward) and everything else (observations,
the rollout loop). Timing wrappers, not cProfile, so Python-heavy parts are not inflated.

The search is traced (`OneStepRefiner.trace`): simulated candidates per control step, and per
correction how often it was tried and how often it raised an unsettled hand's best score at the
step (a "win") and, of those, how often it raised that hand's F1 too (not only the firmness of
its press: "f1_wins"); trials after a step's last win are the ones a perfect stopping rule would
save; steps that spend the whole budget, and their share of the simulations.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import REPO, provenance  # noqa: E402

from rp1m_bench.actors.expert import make_expert_actor
from rp1m_bench.atomic import write_json
from rp1m_bench.env import EnvConfig, PianoEnv, piano_env
from rp1m_bench.evaluation.metrics import rollout_metrics
from rp1m_bench.experts import planned, refine, tracker
from rp1m_bench.music import load_song
from rp1m_bench.music.splits import split_songs
from rp1m_bench.play import episode_seed, rollout

PARTS = ("search simulations", "search (rest)", "tracker", "restrike IK", "env step", "other")


class Clock:
    """Process CPU time spent inside wrapped functions, by part; nested parts are not double counted."""

    def __init__(self) -> None:
        self.total: Counter = Counter()
        self._stack: list[list] = []  # [part, start, time of inner parts]

    def wrap(self, owner, name: str, part: str) -> None:
        fn = getattr(owner, name)
        clock = self

        def timed(*args, **kwargs):
            clock._stack.append([part, time.process_time(), 0.0])
            try:
                return fn(*args, **kwargs)
            finally:
                _, start, inner = clock._stack.pop()
                spent = time.process_time() - start
                clock.total[part] += spent - inner
                if clock._stack:
                    clock._stack[-1][2] += spent

        setattr(owner, name, timed)


def search_stats(trace: list[dict]) -> dict:
    """Returns per-step trial counts and, per correction, trials and wins (see the module docstring)."""
    tried, wins, f1_wins, after_last = Counter(), Counter(), Counter(), 0
    counts, simulations = [], []  # per step: trials, and simulations (a repeat reuses an outcome)
    searched = 0
    for step in trace:
        trials = step["trials"]
        counts.append(len(trials))
        simulations.append(sum(not name.endswith(refine.REPEAT) for name, *_ in trials))
        best = [list(trials[0][1::2]), list(trials[0][2::2])]  # per hand: its best trial's (score, F1)
        last_win = 0
        for i, (name, *scores) in enumerate(trials):
            tried[name] += 1
            if i == 0:
                continue
            won = raised = False
            for hand in (0, 1):
                score, f1 = scores[hand], scores[2 + hand]
                if score > best[hand][0] + 1e-9:
                    raised |= bool(f1 > best[hand][1] + 1e-9)
                    best[hand], won = [score, f1], True
            if won:
                wins[name] += 1
                f1_wins[name] += raised
                last_win = i
        after_last += len(trials) - 1 - last_win
        searched += len(trials) > 1
    counts, simulations = np.array(counts), np.array(simulations)
    whole_budget = counts == counts.max()  # the steps of the most trials
    return {
        "steps": len(counts),
        "candidates_per_step_mean": float(counts.mean()),  # trials, a repeat of controls included
        "search_simulations_per_step_mean": float(simulations.mean()),
        "steps_searched_share": searched / len(counts),  # steps with any correction after the tracked controls
        "candidates_histogram": {int(k): int(v) for k, v in sorted(Counter(counts.tolist()).items())},
        "trials_after_last_win_share": after_last / max(1, int(counts.sum() - len(counts))),  # of the corrections
        # steps with the most trials (the whole budget) and their share of the simulations
        "steps_at_most_trials_share": float(whole_budget.mean()),
        "simulations_in_steps_at_most_trials_share": float(simulations[whole_budget].sum()
                                                           / max(1, simulations.sum())),
        # per correction: tried, raised a hand's best score ("wins"), and of those raised its F1 too
        "per_correction": {name: {"tried": tried[name], "wins": wins[name], "f1_wins": f1_wins[name],
                                  "win_rate": wins[name] / tried[name] if name != refine.CANDIDATE_NAMES[0] else None}
                           for name in sorted(tried, key=lambda n: -tried[n])},
    }


def profile_actor(spec: str, songs: list[str], clock: Clock) -> dict:
    expert = make_expert_actor(spec.split(":", 1)[1] if ":" in spec else "")
    expert.cache = "memory"
    env = PianoEnv(config=EnvConfig())
    per_song, traces, cpu, steps = [], [], 0.0, 0
    for song_id in songs:
        env.set_song(load_song(song_id))
        seed = episode_seed(0, song_id)
        rollout(env, expert, seed)  # fills the precompute cache
        clock.total.clear()
        expert.trace = trace = []
        start = time.process_time()
        episode = rollout(env, expert, seed)
        expert.trace = None
        spent = time.process_time() - start
        parts = dict(clock.total)
        parts["other"] = spent - sum(parts.values())
        f1 = rollout_metrics(episode)["f1"]
        per_song.append({"song": song_id, "steps": len(episode.actions), "cpu_seconds": spent, "parts": parts,
                         "f1": f1})
        traces += trace
        cpu, steps = cpu + spent, steps + len(episode.actions)
    totals = Counter()
    for row in per_song:
        totals.update(row["parts"])
    return {
        "actor": spec,
        "songs": len(songs),
        "cpu_s_per_chunk_mean": cpu * 550 / steps,  # all songs' time over all their steps
        "ms_per_step": {part: 1000 * totals[part] / steps for part in PARTS},
        "share": {part: totals[part] / cpu for part in PARTS},
        "search": search_stats(traces),
        "per_song": per_song,
    }


def plot(results: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 3.8), gridspec_kw={"width_ratios": [1, 1.4]})
    labels = list(results)
    left = np.zeros(len(labels))
    for part in PARTS:
        ms = np.array([results[k]["ms_per_step"][part] for k in labels])
        ax.barh(labels, ms, left=left, label=part)
        left += ms
    ax.set(xlabel="CPU ms per control step (cached precompute)", title="where the time goes")
    ax.legend(fontsize=7)
    names = sorted({n for k in labels for n in results[k]["search"]["per_correction"]} - {refine.CANDIDATE_NAMES[0]})
    width = 0.8 / len(labels)
    for i, k in enumerate(labels):
        pc = results[k]["search"]["per_correction"]
        steps = results[k]["search"]["steps"]
        bx.bar(np.arange(len(names)) + i * width, [pc.get(n, {"tried": 0})["tried"] / steps for n in names],
               width, alpha=0.35, color=f"C{i}")
        bx.bar(np.arange(len(names)) + i * width, [pc.get(n, {"wins": 0})["wins"] / steps for n in names],
               width, color=f"C{i}", label=f"{k}: tried (pale) / wins (solid) / raised F1 (hatched)")
        if any("f1_wins" in v for v in pc.values()):  # older results have no F1 per trial
            bx.bar(np.arange(len(names)) + i * width, [pc.get(n, {}).get("f1_wins", 0) / steps for n in names],
                   width, color=f"C{i}", hatch="////", edgecolor="k", linewidth=0)
    bx.set_xticks(np.arange(len(names)) + 0.4 - width / 2, names, rotation=45, ha="right", fontsize=7)
    bx.set(ylabel="per control step", title="the search's corrections")
    bx.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--split", default="train")
    parser.add_argument("--subset", type=int, default=12)
    parser.add_argument("--actors", nargs="+", default=["default=expert"])
    parser.add_argument("--json", type=Path, default=REPO / "benchmarks/results/expert_profile.json")
    parser.add_argument("--plot", type=Path)
    parser.add_argument("--replot", type=Path, help="only draw --plot from this earlier --json result")
    args = parser.parse_args()
    if args.replot:
        plot(json.loads(args.replot.read_text())["results"], args.plot)
        return
    songs = split_songs(args.split, args.subset if args.split == "train" else None)
    if args.split != "train":
        songs = songs[: args.subset]
    clock = Clock()
    clock.wrap(refine.OneStepRefiner, "_simulate", "search simulations")
    clock.wrap(refine.OneStepRefiner, "refine", "search (rest)")
    clock.wrap(tracker.ServoTracker, "control", "tracker")
    clock.wrap(planned.PlannedExpert, "_restrike", "restrike IK")
    clock.wrap(piano_env.PianoEnv, "step", "env step")
    results = {}
    for item in args.actors:
        label, spec = item.split("=", 1) if "=" in item.split(":", 1)[0] else (item, item)
        results[label] = profile_actor(spec, songs, clock)
        r = results[label]
        print(f"{label} ({spec}): {r['cpu_s_per_chunk_mean']:.2f} CPU-s per chunk, "
              f"{r['search']['candidates_per_step_mean']:.2f} trials and "
              f"{r['search']['search_simulations_per_step_mean']:.2f} simulations per step; "
              + ", ".join(f"{p} {v:.2f} ms" for p, v in r["ms_per_step"].items()), flush=True)
    data = {"results": results, "settings": vars(args) | {"json": str(args.json), "plot": str(args.plot),
                                                          "songs": songs}, **provenance()}
    write_json(args.json, data)
    if args.plot:
        plot(results, args.plot)


if __name__ == "__main__":
    main()
