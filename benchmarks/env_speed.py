"""Control steps per second: ours vs raw MuJoCo (10 x mj_step) vs stock robopianist, one run.

The three run interleaved in rounds on the same song and action sequence, one core; the script
prints medians and the ratios to raw physics and writes benchmarks/results/env_speed.json.
Usage: .venv/bin/python benchmarks/env_speed.py [--rounds 5]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import warnings
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
warnings.filterwarnings("ignore")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
sys.path.insert(0, str(Path(__file__).resolve().parent))
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from record import REPO, provenance  # noqa: E402

from rp1m_bench.env import EnvConfig, PianoEnv  # noqa: E402
from rp1m_bench.env.scene import N_SUBSTEPS  # noqa: E402

SONG = "robopianist:TwinkleTwinkleRousseau#0"  # the piece the stock robopianist env plays too
STOCK_PIECE = "TwinkleTwinkleRousseau"


def actions_for(env: PianoEnv, steps: int) -> np.ndarray:
    spec = env.action_spec()
    rng = np.random.default_rng(0)
    mid = (spec.minimum + spec.maximum) / 2
    walk = np.cumsum(rng.normal(0, 0.05, (steps, 39)), axis=0) * (spec.maximum - spec.minimum)
    return np.clip(mid + walk, spec.minimum, spec.maximum)


def time_ours(env: PianoEnv, actions: np.ndarray) -> float:
    env.reset(seed=0)
    start = time.perf_counter()
    for a in actions:
        env.step(a)
    return len(actions) / (time.perf_counter() - start)


def time_raw(model: mujoco.MjModel, actuators: np.ndarray, actions: np.ndarray) -> float:
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    start = time.perf_counter()
    for a in actions:
        data.ctrl[actuators] = a[:-1]
        mujoco.mj_step(model, data, N_SUBSTEPS)
    return len(actions) / (time.perf_counter() - start)


def time_stock(env, actions: np.ndarray) -> float:
    env.reset()
    start = time.perf_counter()
    for a in actions:
        env.step(a)
    return len(actions) / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()

    from robopianist_reference import stock_env

    ours = PianoEnv(SONG, EnvConfig())
    actions = actions_for(ours, ours.song.n_steps)
    raw_model = ours.scene.model  # the very model our env steps
    stock = stock_env(STOCK_PIECE, our_solver=False)  # as robopianist runs it (mujoco's constraint islands on)
    stock_actions = actions[: stock.task._notes.__len__()]
    assert len(stock_actions) == len(actions), "ours and stock play the same song, the same steps"
    rates = {"raw": [], "ours": [], "ours (no OT)": [], "stock": []}
    no_ot = PianoEnv(SONG, EnvConfig(fingering_reward="none"), scene=ours.scene)
    for _ in range(args.rounds):
        rates["raw"].append(time_raw(raw_model, ours.scene.hand_actuators, actions))
        rates["ours"].append(time_ours(ours, actions))
        rates["ours (no OT)"].append(time_ours(no_ot, actions))
        rates["stock"].append(time_stock(stock, stock_actions))
    raw = float(np.median(rates["raw"]))
    print(f"{'':16s} {'steps/s':>9s} {'x raw':>7s}   (median of {args.rounds} interleaved rounds, 1 core)")
    for name, values in rates.items():
        median = float(np.median(values))
        print(f"{name:16s} {median:9.0f} {median / raw:7.2f}")
    print(f"\nratio ours/raw = {np.median(rates['ours']) / raw:.2f} (target >= 0.85); "
          f"stock/raw = {np.median(rates['stock']) / raw:.2f}; ours/stock = "
          f"{np.median(rates['ours']) / np.median(rates['stock']):.2f}")
    out = REPO / "benchmarks" / "results" / "env_speed.json"
    out.write_text(json.dumps({
        "settings": {"song": SONG, "steps": len(actions), "rounds": args.rounds, "threads": 1},
        "steps_per_second": {k: {"median": float(np.median(v)), "runs": [round(x, 1) for x in v]} for k, v in rates.items()},
        "ratio_to_raw": {k: float(np.median(v)) / raw for k, v in rates.items()}, **provenance()}, indent=1) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
