"""Policy speed on this CPU, side by side in one run: training samples/s and acting latency.

Training: forward + backward + optimiser step at the paper's batch size (or --batch), paper-size
networks, on the given threads, in float32 and with bfloat16 autocast (`rp1m_bench.precision`). Acting: ms per executed action on one core for 20 Hz control
(budget 50 ms) = one chunk's prediction / n_action_steps, averaged over an episode's worth of
chunks; diffusion in DDPM-100 (the paper's mode) and DDIM-10 (the fast mode).

Usage: .venv/bin/python benchmarks/policy_speed.py [--steps 3] [--threads 2] [--out benchmarks/results/policy_speed.json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import torch

from policies import REGISTRY, make_config, make_policy
from policies.normalizer import Normalizer
from rp1m_bench import precision

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import provenance  # noqa: E402


def build(name: str):
    ones = torch.ones
    config = make_config(name)
    policy = make_policy(name, config, Normalizer(-ones(1144), ones(1144)), Normalizer(-ones(39), ones(39)))
    return policy, config


def training_rate(name: str, steps: int, batch: int | None, mode: str = "fp32") -> tuple[float, int]:
    policy, config = build(name)
    b = batch or config.batch_size
    obs = torch.rand(b, config.n_obs_steps, 1144) * 2 - 1
    actions = torch.rand(b, config.horizon, 39) * 2 - 1
    policy.fit_data(actions.reshape(-1, 39), torch.Generator().manual_seed(0))
    opt = torch.optim.AdamW(policy.parameters(), lr=1e-4)
    policy.train()

    def step():
        with precision.autocast(mode):
            loss, _ = policy.compute_loss(obs, actions)
        opt.zero_grad()
        loss.backward()
        opt.step()

    step()  # warm-up
    start = time.perf_counter()
    for _ in range(steps):
        step()
    return steps * b / (time.perf_counter() - start), b


def action_latency_ms(name: str, mode: str | None, chunks: int) -> float:
    policy, config = build(name)
    policy.fit_data(torch.rand(2000, 39) * 2 - 1, torch.Generator().manual_seed(0))
    policy.eval()
    if mode:
        policy.set_inference(*mode.split("-")[0:1], int(mode.split("-")[1]))
    obs = torch.rand(1, config.n_obs_steps, 1144) * 2 - 1
    g = torch.Generator().manual_seed(0)
    policy.predict_action_chunk(obs, g)
    start = time.perf_counter()
    for _ in range(chunks):
        policy.predict_action_chunk(obs, g)
    return (time.perf_counter() - start) / chunks / config.n_action_steps * 1000


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--steps", type=int, default=3)
    parser.add_argument("--batch", type=int, default=None, help="training batch (default: each policy's)")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--chunks", type=int, default=10)
    parser.add_argument("--out", type=Path, default=Path("benchmarks/results/policy_speed.json"))
    args = parser.parse_args()
    rows = []
    for name in sorted(REGISTRY):
        torch.set_num_threads(args.threads)
        rate, batch = training_rate(name, args.steps, args.batch)
        rate_bf16, _ = training_rate(name, args.steps, args.batch, "bf16")
        torch.set_num_threads(1)
        modes = ["ddpm-100", "ddim-10"] if name.startswith("dp") else [None]
        for mode in modes:
            ms = action_latency_ms(name, mode, args.chunks if mode != "ddpm-100" else max(2, args.chunks // 5))
            rows.append({"policy": name, "params_M": round(sum(p.numel() for p in build(name)[0].parameters()) / 1e6, 2),
                         "train_batch": batch, "train_samples_per_s": round(rate, 1),
                         "train_samples_per_s_bf16": round(rate_bf16, 1), "bf16_speedup": round(rate_bf16 / rate, 2),
                         "inference": mode or "-", "ms_per_action_1_core": round(ms, 2),
                         "real_time_20hz": ms <= 50.0})
            print(json.dumps(rows[-1]))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"threads_training": args.threads, "amx": precision.cpu_has_amx(),
                                    "torch": torch.__version__, "rows": rows,
                                    "settings": {k: str(v) for k, v in vars(args).items()}, **provenance()},
                                   indent=2) + "\n")


if __name__ == "__main__":
    main()
