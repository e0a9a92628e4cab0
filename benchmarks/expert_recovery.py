"""How the training-free expert plays on after being pushed off a song.

Usage: .venv/bin/python benchmarks/expert_recovery.py [--songs ID ...] [--length 20] [--seeds 0 1 2]
       [--json benchmarks/results/expert_recovery.json]
For each song: the expert plays; a third of the way in, `length` steps of uniformly random
actions are executed instead of its own (it is still asked each step, and told what was
executed, as DAgger does); then it plays the rest. Reports key-press F1 over the rest of the
chunk and from 10 steps after the push, against the unpushed rollout over the same steps.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import provenance  # noqa: E402

from rp1m_bench.actors import (
    PushedActor,  # noqa: E402
    make_actor,  # noqa: E402
)
from rp1m_bench.env import PianoEnv  # noqa: E402
from rp1m_bench.evaluation.metrics import key_press_f1  # noqa: E402
from rp1m_bench.play import rollout  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--songs", nargs="+", default=["robopianist:TwinkleTwinkleRousseau#0", "music21:bach/bwv412#0"])
    parser.add_argument("--expert", default="expert")
    parser.add_argument("--length", type=int, default=20)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    rows = []
    for song in args.songs:
        env = PianoEnv(song)
        n, notes = env.song.n_steps, env.song.notes
        start = n // 3
        rest, later = slice(start + args.length, n), slice(start + args.length + 10, n)
        clean = rollout(env, make_actor(args.expert), seed=0)
        row = {"song": song, "steps": n, "push_start": start, "push_steps": args.length,
               "unpushed_rest_f1": key_press_f1(clean.pressed[rest], notes[rest])["f1"],
               "unpushed_later_f1": key_press_f1(clean.pressed[later], notes[later])["f1"], "pushed": []}
        for seed in args.seeds:
            ep = rollout(env, PushedActor(make_actor(args.expert), start, args.length), seed=seed)
            row["pushed"].append({"seed": seed, "rest_f1": key_press_f1(ep.pressed[rest], notes[rest])["f1"],
                                  "later_f1": key_press_f1(ep.pressed[later], notes[later])["f1"]})
        rows.append(row)
        pushed = row["pushed"]
        print(f"{song}: unpushed rest {row['unpushed_rest_f1']:.3f}; pushed rest "
              f"{min(p['rest_f1'] for p in pushed):.3f}-{max(p['rest_f1'] for p in pushed):.3f}, "
              f"from 10 steps after {min(p['later_f1'] for p in pushed):.3f}-{max(p['later_f1'] for p in pushed):.3f}")
    if args.json:
        settings = {"expert": args.expert, "push_steps": args.length, "seeds": args.seeds}
        Path(args.json).write_text(json.dumps({"settings": settings, **provenance(), "songs": rows}, indent=1))


if __name__ == "__main__":
    main()
