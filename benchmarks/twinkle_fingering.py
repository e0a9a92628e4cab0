"""The paper's specialist claim at reduced scale: OT vs human vs no fingering reward on
TwinkleTwinkleRousseau, same steps and seed; F1 curves to a PNG and the numbers as JSON.

Usage: .venv/bin/python benchmarks/twinkle_fingering.py --steps 200000 [--out runs/twinkle] [--eval-every 10000]
Runs resume from their checkpoints, so the command can be rerun to go further.
Reference (RoboPianist PR #24, 3M steps): F1 0.976 (OT), 0.994 (human), 0.29 (none).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

SONG = "robopianist:TwinkleTwinkleRousseau#0"
REWARDS = ("ot", "human", "none")
REFERENCE = {"ot": 0.976, "human": 0.994, "none": 0.29}  # RoboPianist PR #24, F1 at 3M steps


def _train(args: tuple) -> list[dict]:
    reward, steps, out, eval_every, seed = args
    from rp1m_bench.train.specialist import train_specialist

    result = train_specialist(SONG, steps, Path(out) / reward, seed=seed, fingering_reward=reward,
                              eval_every=eval_every, checkpoint_every=eval_every, progress=False, threads=1)
    return result.history


def plot(histories: dict[str, list[dict]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for reward, history in histories.items():
        line, = ax.plot([h["step"] for h in history], [h["f1"] for h in history], marker="o", label=reward)
        ax.axhline(REFERENCE[reward], color=line.get_color(), linestyle="--", linewidth=0.8,
                   label=f"{reward}: reference at 3M steps")
    ax.set_xlabel("environment steps")
    ax.set_ylabel("key-press F1")
    ax.set_title("DroQ specialists on TwinkleTwinkleRousseau, by fingering reward")
    ax.set_ylim(0, 1)
    ax.legend(fontsize=7, loc="lower right", bbox_to_anchor=(1.0, 0.1))
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--steps", type=int, default=None, help="train to this many steps (required unless --report)")
    parser.add_argument("--out", type=Path, default=Path("runs/twinkle"))
    parser.add_argument("--eval-every", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--report", action="store_true", help="only plot what the runs have so far")
    args = parser.parse_args()
    if args.report:
        histories = {}
        for r in REWARDS:
            state = args.out / r / "checkpoint" / "state.json"
            if state.is_file():
                histories[r] = json.loads(state.read_text())["history"]
        return report(histories, args.out)
    if args.steps is None:
        parser.error("--steps is required unless --report")
    jobs = [(r, args.steps, args.out, args.eval_every, args.seed) for r in REWARDS]
    with ProcessPoolExecutor(len(jobs), mp_context=multiprocessing.get_context("spawn")) as pool:
        histories = dict(zip(REWARDS, pool.map(_train, jobs)))
    report(histories, args.out)


def report(histories: dict[str, list[dict]], out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "twinkle_fingering.json").write_text(json.dumps(histories, indent=2))
    plot(histories, out / "twinkle_fingering.png")
    for reward, history in histories.items():
        if history:
            last = history[-1]
            print(f"{reward:6s} step {last['step']:8d}  F1 {last['f1']:.3f}  best {max(h['f1'] for h in history):.3f}")


if __name__ == "__main__":
    main()
