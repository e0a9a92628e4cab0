"""Dataset throughput, side by side in one run: writing episodes and feeding training batches.

Write: lerobot's stock `add_frame` + `save_episode` vs rp1m's `EpisodeWriter.write_episode` (same
lerobot writer, per-row work swapped for column-wise equivalents; tests pin identical bytes), on the
same 550-step RP1M episodes (1144-dim observation + 39-dim action + fingering, reward, done).
Read: `LeRobotDataset.__getitem__` with Diffusion Policy windows (obs 1, actions 4) vs `FrameStore`
batches of 1024 with the same windows.

Usage: .venv/bin/python benchmarks/dataset_speed.py [--episodes 8] [--out benchmarks/results/dataset_speed.json]
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

warnings.filterwarnings("ignore")

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import provenance  # noqa: E402


def episode(steps: int, seed: int) -> dict[str, np.ndarray]:
    from rp1m_bench.dataset import features as F

    r = np.random.default_rng(seed)
    done = np.zeros((steps, 1), bool)
    done[-1] = True
    env_state = np.concatenate([r.random((steps, 89)), r.random((steps, 979)) < 0.05], axis=1)
    return {
        "observation.state": r.normal(size=(steps, F.STATE_DIM)).astype(np.float32),
        "observation.environment_state": env_state.astype(np.float32),
        "action": r.normal(size=(steps, F.ACTION_DIM)).astype(np.float32),
        "executed_action": r.normal(size=(steps, F.ACTION_DIM)).astype(np.float32),
        "fingering": r.integers(-1, 88, (steps, 10)).astype(np.int16),
        "next.reward": r.normal(size=(steps, 1)).astype(np.float32),
        "next.done": done,
    }


def write_stock(root: Path, episodes: list[dict]) -> float:
    from rp1m_bench.dataset.writer import create_writer

    ds = create_writer(root)
    start = time.perf_counter()
    for i, ep in enumerate(episodes):
        for t in range(len(ep["action"])):
            ds.add_frame({**{k: v[t] for k, v in ep.items()}, "task": f"song{i % 4}"})
        ds.save_episode()
    ds.finalize()
    return time.perf_counter() - start


def write_fast(root: Path, episodes: list[dict]) -> float:
    from rp1m_bench.dataset.writer import create_writer

    ds = create_writer(root)
    start = time.perf_counter()
    for i, ep in enumerate(episodes):
        ds.write_episode(ep, task=f"song{i % 4}")
    ds.finalize()
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--episodes", type=int, default=8)
    parser.add_argument("--steps", type=int, default=550)
    parser.add_argument("--read-samples", type=int, default=2000)
    parser.add_argument("--out", type=Path, default=Path("benchmarks/results/dataset_speed.json"))
    args = parser.parse_args()

    import torch

    from rp1m_bench.dataset import open_dataset
    from rp1m_bench.dataset.frames import FrameStore, Horizons

    torch.set_num_threads(1)
    episodes = [episode(args.steps, i) for i in range(args.episodes)]
    frames = args.episodes * args.steps
    tmp = Path(tempfile.mkdtemp())
    try:
        stock_s = write_stock(tmp / "stock", episodes)
        fast_s = write_fast(tmp / "fast", episodes)
        horizons = Horizons(obs=1, pred=4)
        ds = open_dataset(tmp / "fast", delta_timestamps=horizons.delta_timestamps(20))
        rng = np.random.default_rng(0)
        idx = rng.integers(0, len(ds), args.read_samples)
        start = time.perf_counter()
        for i in idx:
            ds[int(i)]
        stock_read = args.read_samples / (time.perf_counter() - start)
        start = time.perf_counter()
        store = FrameStore(ds, horizons)
        load_s = time.perf_counter() - start
        batches = max(20, 200_000 // 1024)
        start = time.perf_counter()
        for _ in range(batches):
            store.batch(torch.randint(0, len(store), (1024,)))
        fast_read = batches * 1024 / (time.perf_counter() - start)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    result = {
        "frames_written": frames,
        "write_stock_frames_per_s": round(frames / stock_s),
        "write_rp1m_frames_per_s": round(frames / fast_s),
        "write_ratio": round(stock_s / fast_s, 2),
        "read_stock_getitem_samples_per_s": round(stock_read),
        "read_framestore_samples_per_s": round(fast_read),
        "read_ratio": round(fast_read / stock_read, 1),
        "framestore_load_s": round(load_s, 3),
        "windows": "obs 1, actions 4 (Diffusion Policy)",
        "settings": {k: str(v) for k, v in vars(args).items()}, **provenance(),
    }
    print(json.dumps(result, indent=2))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
