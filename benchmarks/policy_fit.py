"""How well each policy fits the expert's actions on the expert's own states (open loop), beside
its closed-loop key-press scores: whether a policy's error is in fitting the labels or in the
states it drifts to (the error DAgger can address).

    .venv/bin/python benchmarks/policy_fit.py runs/data_recipe150/dart-k8/rp1m \
        --checkpoints bc-mlp-12-dart-k4 bc-mlp-150-dart-k4 bc-mlp-150-dart-k8 bc-mlp-150-dagger-r2 \
        --json benchmarks/results/policy_fit.json

Each name is a committed checkpoint (`leaderboard/checkpoints/NAME`) with its verification record
(`leaderboard/verified/NAME.json`). For each, on the dataset at ROOT: the policy's action (the first
of its predicted chunk, from the observation history the dataset holds) against the recorded expert
action, on the frames of the 12 in-distribution songs and on up to `--frames` frames drawn from its
own training songs: R² (1 − residual / total sum of squares per action dimension, the mean over
the dimensions the expert moves).
The closed-loop numbers (ID precision, recall, F1; OOD F1) are the verification record's. A policy
trained on another collection of the same songs and expert (another K, or DAgger's aggregate) is
scored on ROOT's episodes of its songs: the same states' distribution, not its exact frames.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import REPO, provenance  # noqa: E402

from policies.checkpoint import load_policy
from rp1m_bench.dataset.frames import OBSERVATION_KEYS, FrameStore, Horizons
from rp1m_bench.dataset.load import episodes_table, open_dataset
from rp1m_bench.music.splits import split_songs

LEADERBOARD = REPO / "leaderboard"


def fit(policy, store: FrameStore, rows: np.ndarray, batch: int = 8192) -> dict:
    """Returns R² of the policy's current action against the recorded one."""
    c = policy.config
    predicted, recorded = [], []
    for start in range(0, len(rows), batch):
        sample = store.batch(rows[start:start + batch])
        obs = torch.cat([sample[k] for k in OBSERVATION_KEYS], dim=-1)
        predicted.append(policy.predict_action_chunk(obs, torch.Generator().manual_seed(0))[:, 0])
        recorded.append(sample["action"][:, c.n_obs_steps - 1])
    pred, true = torch.cat(predicted).double().numpy(), torch.cat(recorded).double().numpy()
    var = true.var(axis=0)
    keep = var > 1e-12  # a dimension the expert never moves has no variance to explain
    mse = ((pred - true) ** 2).mean(axis=0)
    return {"frames": len(rows), "r2": float(np.mean(1 - mse[keep] / var[keep])), "dims": int(keep.sum())}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", type=Path, help="the dataset whose frames are scored")
    parser.add_argument("--checkpoints", nargs="+", required=True, help="names under leaderboard/checkpoints")
    parser.add_argument("--frames", type=int, default=100_000, help="frames drawn from each policy's training songs")
    parser.add_argument("--json", type=Path, required=True)
    args = parser.parse_args()
    torch.set_grad_enabled(False)
    dataset = open_dataset(args.root)
    table = episodes_table(args.root)
    id_songs = split_songs("id")
    rng = np.random.default_rng(0)
    stores: dict[tuple, tuple[FrameStore, np.ndarray]] = {}  # the 150-song policies share one read of their frames
    out = {}
    for name in args.checkpoints:
        policy, meta = load_policy(LEADERBOARD / "checkpoints" / name)
        c = policy.config
        record = json.loads((LEADERBOARD / "verified" / f"{name}.json").read_text())["results"]
        row = {"songs": len(meta["training_songs"]), "training_frames": meta.get("frames"),
               "closed_loop": {"id_precision": record["in_distribution"]["precision"],
                               "id_recall": record["in_distribution"]["recall"],
                               "id_f1": record["in_distribution"]["f1"],
                               "ood_f1": record["out_of_distribution"]["f1"]}}
        for label, songs in (("id_songs", id_songs), ("own_songs", meta["training_songs"])):
            key = (tuple(sorted(songs)), c.n_obs_steps, c.horizon)
            if key not in stores:
                episodes = [int(e) for e in table.loc[table["song_id"].isin(songs), "episode_index"]]
                store = FrameStore(dataset, Horizons(c.n_obs_steps, c.horizon), episodes)
                rows = np.arange(len(store))
                if len(rows) > args.frames:
                    rows = np.sort(rng.choice(rows, args.frames, replace=False))
                stores[key] = store, rows
            row[label] = fit(policy, *stores[key])
        out[name] = row
        print(f"{name:24s} {row['songs']:4d} songs  R² ID songs {row['id_songs']['r2']:.3f}  "
              f"own songs {row['own_songs']['r2']:.3f}  |  closed loop ID P {row['closed_loop']['id_precision']:.2f} "
              f"R {row['closed_loop']['id_recall']:.2f} F1 {row['closed_loop']['id_f1']:.3f}", flush=True)
    args.json.write_text(json.dumps({"root": str(args.root), "frames_cap": args.frames, "policies": out,
                                     **provenance()}, indent=1) + "\n")


if __name__ == "__main__":
    main()
