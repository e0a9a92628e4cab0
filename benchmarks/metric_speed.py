"""Key-press F1: our vectorized metric vs robopianist's per-step scikit-learn loop, one run.

Usage: .venv/bin/python benchmarks/metric_speed.py [--episodes 20]; writes benchmarks/results/metric_speed.json.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from sklearn.metrics import precision_recall_fscore_support

from rp1m_bench.evaluation.metrics import key_press_f1

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import REPO, provenance  # noqa: E402

warnings.filterwarnings("ignore")


def sklearn_loop(pressed: np.ndarray, target: np.ndarray) -> dict[str, float]:
    """robopianist's MidiEvaluationWrapper computation, step by step."""
    p, r, f = [], [], []
    for y_true, y_pred in zip(target.astype(float), pressed.astype(float)):
        a, b, c, _ = precision_recall_fscore_support(y_true, y_pred, average="binary", zero_division=1)
        p.append(a), r.append(b), f.append(c)
    return {"precision": float(np.mean(p)), "recall": float(np.mean(r)), "f1": float(np.mean(f))}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--episodes", type=int, default=20)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    episodes = []
    for _ in range(args.episodes):
        target = rng.random((550, 88)) < 0.03
        pressed = (target & (rng.random((550, 88)) < 0.8)) | (rng.random((550, 88)) < 0.01)
        episodes.append((pressed, target))

    start = time.perf_counter()
    reference = [sklearn_loop(p, t) for p, t in episodes]
    t_sklearn = time.perf_counter() - start
    start = time.perf_counter()
    repeats = 20
    for _ in range(repeats):
        ours = [key_press_f1(p, t) for p, t in episodes]
    t_ours = (time.perf_counter() - start) / repeats
    diff = max(abs(a[k] - b[k]) for a, b in zip(ours, reference) for k in a)
    print(f"{args.episodes} episodes x 550 steps x 88 keys")
    print(f"scikit-learn per-step loop: {t_sklearn * 1e3:9.1f} ms")
    print(f"vectorized:                 {t_ours * 1e3:9.2f} ms")
    print(f"speed-up: {t_sklearn / t_ours:.0f}x (target >= 50x); max |difference| = {diff:.1e}")
    out = REPO / "benchmarks" / "results" / "metric_speed.json"
    out.write_text(json.dumps({"settings": {"episodes": args.episodes, "steps": 550, "keys": 88},
                               "sklearn_loop_ms": t_sklearn * 1e3, "vectorized_ms": t_ours * 1e3,
                               "speedup": t_sklearn / t_ours, "max_abs_difference": diff, **provenance()}, indent=1) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
