"""How long the GPU budgets (configs/grid_gpu.yaml) take on this machine: each policy's training
samples/s measured here at its batch size, times the budget's samples, over the benchmark's cells.

    .venv/bin/python benchmarks/gpu_recipe.py [--device auto] [--budgets configs/grid_gpu.yaml]

`--device auto` picks CUDA when present (as `rp1m-bench train` does). Writes
benchmarks/results/gpu_recipe_<device>.json. Training only: evaluation adds about a minute per cell
on CPU workers. Run it on the machine that will train; on a CPU it says why the budgets are for a GPU.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import REPO, provenance  # noqa: E402

from policies import make_config, make_policy  # noqa: E402
from policies.normalizer import Normalizer  # noqa: E402
from rp1m_bench import precision  # noqa: E402
from rp1m_bench.benchmark import load_budgets  # noqa: E402
from rp1m_bench.music.splits import subsets  # noqa: E402
from rp1m_bench.train.loop import pick_device  # noqa: E402


def samples_per_second(name: str, device: str, steps: int) -> tuple[float, int]:
    """Returns (training samples/s, batch size) of one policy's update on `device`, bf16 where it is fast."""
    config = make_config(name)
    ones = torch.ones
    policy = make_policy(name, config, Normalizer(-ones(1144), ones(1144)), Normalizer(-ones(39), ones(39))).to(device)
    b = config.batch_size
    obs = torch.rand(b, config.n_obs_steps, 1144, device=device) * 2 - 1
    actions = torch.rand(b, config.horizon, 39, device=device) * 2 - 1
    policy.fit_data(actions.reshape(-1, 39).cpu(), torch.Generator().manual_seed(0))
    policy.to(device).train()
    opt = torch.optim.AdamW(policy.parameters(), lr=1e-4)
    mode = precision.resolve("auto", device)

    def step():
        with precision.autocast(mode, device):
            loss, _ = policy.compute_loss(obs, actions)
        opt.zero_grad()
        loss.backward()
        opt.step()

    step()
    if device.startswith("cuda"):
        torch.cuda.synchronize()
    start = time.perf_counter()
    for _ in range(steps):
        step()
    if device.startswith("cuda"):
        torch.cuda.synchronize()
    return steps * b / (time.perf_counter() - start), b


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default="auto")
    parser.add_argument("--budgets", type=Path, default=REPO / "configs" / "grid_gpu.yaml")
    parser.add_argument("--steps", type=int, default=3, help="timed updates per policy")
    args = parser.parse_args()
    device = pick_device(args.device)
    torch.set_num_threads(torch.get_num_threads())
    budgets = load_budgets(args.budgets)
    cells = len(subsets())
    rows, total_h = {}, 0.0
    for name, budget in budgets.items():
        rate, batch = samples_per_second(name, device, args.steps)
        seeds = len(budget.seeds or [0])
        hours = budget.steps * batch / rate / 3600
        rows[name] = {"samples_per_second": round(rate, 1), "batch_size": batch, "steps": budget.steps,
                      "seeds": seeds, "hours_per_cell": round(hours, 2), "hours_all_cells": round(hours * cells * seeds, 1)}
        total_h += hours * cells * seeds
        print(f"{name:7s} {rate:10.0f} samples/s  {hours:8.2f} h per cell  {hours * cells * seeds:8.1f} h for "
              f"{cells} song counts x {seeds} seeds")
    print(f"the whole grid: {total_h:.1f} h of training on {device}")
    out = REPO / "benchmarks" / "results" / f"gpu_recipe_{device.split(':')[0]}.json"
    out.write_text(json.dumps({"settings": {"device": device, "budgets": str(args.budgets), "timed_steps": args.steps,
                                            "song_counts": cells, "precision": precision.resolve("auto", device)},
                               "policies": rows, "hours_total": round(total_h, 1), **provenance()}, indent=1) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
