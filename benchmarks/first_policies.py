"""A first in-distribution F1 for each policy, trained on a dataset made by `rp1m-bench collect`.

Trains each policy with the budget this 2-core CPU affords (steps and batch below, stated in the
output), then scores the checkpoint with the shared evaluator on the in-distribution songs, beside
the none/random floors. Diffusion policies are scored in the fast mode (DDIM) on all songs and,
on the same checkpoint, in both modes on the first `--both-modes-songs` songs.

Usage: HF_LEROBOT_HOME=... .venv/bin/python benchmarks/first_policies.py [--songs 12] [--out benchmarks/results/first_policies.json]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

BUDGETS = {  # steps, batch: what fits in about an hour of this machine for all four
    "bc-mlp": (5000, 1024),
    "bet": (1500, 512),
    "dp-t": (1500, 256),
    "dp-u": (300, 64),
}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--songs", type=int, default=12)
    parser.add_argument("--policies", nargs="+", default=list(BUDGETS))
    parser.add_argument("--root", type=Path, default=None)
    parser.add_argument("--runs", type=Path, default=Path("runs/first_policies"))
    parser.add_argument("--both-modes-songs", type=int, default=2)
    parser.add_argument("--out", type=Path, default=Path("benchmarks/results/first_policies.json"))
    args = parser.parse_args()

    import torch

    from rp1m_bench.dataset import episodes_table
    from rp1m_bench.evaluation import evaluate, mean_metrics
    from rp1m_bench.music.splits import split_songs
    from rp1m_bench.train import TrainSettings, train

    torch.set_num_threads(2)
    ids = split_songs("id")
    table = episodes_table(args.root)
    report = {"dataset": {"episodes": len(table), "frames": int(table["length"].sum()),
                          "songs": int(table["song_id"].nunique()), "expert_f1_mean": float(table["f1"].mean())},
              "eval_songs": ids, "rows": []}
    out_path = args.out
    out_path.parent.mkdir(parents=True, exist_ok=True)

    def score(actor: str, songs: list[str]) -> dict:
        results = evaluate(actor, songs, seed=0, workers=2, progress=False)
        m = mean_metrics(results)
        return {"f1": m.get("f1"), "onset_f1": m.get("onset_f1"), "songs": len(songs),
                "errors": [r.error for r in results if r.error]}

    for floor in ("none", "random"):
        report["rows"].append({"policy": floor, "mode": "-", **score(floor, ids)})
    for name in args.policies:
        steps, batch = BUDGETS[name]
        start = time.perf_counter()
        result = train(TrainSettings(policy=name, songs=args.songs, steps=steps, batch_size=batch,
                                     out=args.runs / name, root=args.root, eval_songs=0,
                                     wandb_mode="disabled", save_every=max(100, steps // 5)))
        train_s = time.perf_counter() - start
        losses = [h["loss"] for h in result.history if "loss" in h]
        common = {"policy": name, "steps": steps, "batch": batch, "train_seconds": round(train_s),
                  "loss_first": losses[0], "loss_last": losses[-1]}
        ckpt = result.out / "checkpoint"
        if name.startswith("dp"):
            report["rows"].append({**common, "mode": "ddim-10", **score(f"policy:{ckpt},inference=ddim,steps=10", ids)})
            few = ids[: args.both_modes_songs]
            for mode, spec in (("ddim-10", ",inference=ddim,steps=10"), ("ddpm-100", ",inference=ddpm")):
                report["rows"].append({**common, "mode": f"{mode} (first {len(few)} songs)",
                                       **score(f"policy:{ckpt}{spec}", few)})
        else:
            report["rows"].append({**common, "mode": "-", **score(f"policy:{ckpt}", ids)})
        out_path.write_text(json.dumps(report, indent=2) + "\n")
        print(json.dumps(report["rows"][-1]), flush=True)
    out_path.write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
