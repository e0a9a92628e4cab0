"""Where the training-free expert loses F1: its missed and wrong key-steps, by cause.

Usage: .venv/bin/python benchmarks/expert_misses.py [--songs 6] [--steps 550] [--split id]
Writes benchmarks/results/expert_misses.json.

For each due key-step the expert did not press: the plan gave it no finger; the IK left it out
(the finger could not reach); it is in the first steps of the note (a late strike); the key was
down earlier in the note (released early); or it was never pressed. Wrong presses are counted
beside a due key (within two keys) or elsewhere. Also the miss rate of each planned finger.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from rp1m_bench.env import EnvConfig, PianoEnv
from rp1m_bench.experts import PlannedExpert
from rp1m_bench.music import load_song
from rp1m_bench.music.splits import split_songs
from rp1m_bench.play import episode_seed, rollout

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import REPO, provenance  # noqa: E402

FINGERS = ("thumb", "index", "middle", "ring", "little")


def note_age(goal: np.ndarray) -> np.ndarray:
    """Returns (T, 88): steps since each due key's note began (0 at its first step)."""
    age = np.zeros(goal.shape, dtype=int)
    for t in range(1, len(goal)):
        age[t] = np.where(goal[t] & goal[t - 1], age[t - 1] + 1, 0)
    return age


def causes(goal, pressed, finger_of_key, left_out) -> dict[str, int]:
    """Returns counts of missed key-steps by cause, wrong key-steps, and per-finger misses."""
    age = note_age(goal)
    miss = goal & ~pressed
    held = np.zeros_like(goal)  # due, and the key was down at some earlier step of this note
    for t in range(1, len(goal)):
        held[t] = goal[t] & (age[t] > 0) & (held[t - 1] | pressed[t - 1])
    planned = finger_of_key >= 0
    out = {"due": goal.sum(), "missed": miss.sum()}
    out["missed: no finger in the plan"] = (miss & ~planned).sum()
    out["missed: left out by the IK"] = (miss & planned & left_out).sum()
    rest = miss & planned & ~left_out
    out["missed: first 2 steps of the note"] = (rest & (age < 2)).sum()
    out["missed: released early"] = (rest & (age >= 2) & held).sum()
    out["missed: never pressed"] = (rest & (age >= 2) & ~held).sum()
    wrong = pressed & ~goal
    near = np.zeros_like(goal)
    for shift in (-2, -1, 1, 2):
        near |= np.roll(goal, shift, axis=1)
    out["wrong"] = wrong.sum()
    out["wrong: within 2 keys of a due key"] = (wrong & near).sum()
    for f, name in enumerate(FINGERS):
        mine = goal & planned & ~left_out & (finger_of_key % 5 == f)
        out[f"{name}: planned"] = mine.sum()
        out[f"{name}: missed"] = (mine & ~pressed).sum()
    return {k: int(v) for k, v in out.items()}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--split", default="id")
    parser.add_argument("--songs", type=int, default=6)
    parser.add_argument("--steps", type=int, default=550)
    args = parser.parse_args()
    env = PianoEnv(config=EnvConfig())
    total: dict[str, int] = {}
    for song_id in split_songs(args.split)[: args.songs]:
        env.set_song(load_song(song_id))
        expert = PlannedExpert()
        episode = rollout(env, expert, episode_seed(0, song_id), max_steps=args.steps)
        steps = len(episode.pressed)
        counts = causes(env.song.notes[:steps].astype(bool), episode.pressed,
                        expert.plan.finger_of_key[:steps], expert.skipped_keys[:steps])
        for k, v in counts.items():
            total[k] = total.get(k, 0) + v
        print(f"{song_id:50s} missed {counts['missed']:5d} of {counts['due']:5d} due, wrong {counts['wrong']:5d}")
    print()
    for k, v in total.items():
        if ":" in k and k.split(":")[0] in FINGERS:
            continue
        base = total["due"] if k.startswith("missed") else total["wrong"] if k.startswith("wrong") else total["due"]
        print(f"{k:40s} {v:7d}  ({v / max(base, 1):.1%})")
    for name in FINGERS:
        planned, missed = total[f"{name}: planned"], total[f"{name}: missed"]
        print(f"{name + ' misses of its planned key-steps':40s} {missed:7d}  ({missed / max(planned, 1):.1%} of {planned})")
    out = REPO / "benchmarks" / "results" / "expert_misses.json"
    out.write_text(json.dumps({"settings": vars(args), "counts": total, **provenance()}, indent=1) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
