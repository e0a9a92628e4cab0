"""How far an honest re-score moves from a submission's claims: each committed leaderboard
checkpoint scored again on this machine, compared with what its submission claims (made on the
machine that submitted it), per song and per split mean, for every submitted metric.

Usage: .venv/bin/python benchmarks/rescore_spread.py [NAME ...] [--workers 2]
       [--json benchmarks/results/rescore_spread.json]
Contacts are chaotic: a floating-point difference between two CPUs' kernels (MuJoCo's, BLAS's,
torch's) that changes one contact changes the rest of the episode, so a song re-scores either to
the same bits or to a nearby value. The verifier's tolerances (`leaderboard/submission.py`) are set
from this spread.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import REPO, provenance  # noqa: E402

from rp1m_bench.evaluation import SPLITS, SUBMITTED_METRICS, score_splits  # noqa: E402
from rp1m_bench.evaluation.submission import EVAL_SEED  # noqa: E402


def spread(name: str, workers: int) -> dict:
    board = REPO / "leaderboard"
    claimed = json.loads((board / "submissions" / f"{name}.json").read_text())
    measured = score_splits(board / "checkpoints" / name, claimed["inference"], EVAL_SEED, workers)
    out = {}
    for key in SPLITS:
        songs = {s["song"]: s for s in claimed["results"][key]["songs"]}
        rows = measured[key]["songs"]
        out[key] = {"songs": len(rows), "identical_songs": int(sum(
            all(r[m] == songs[r["song"]][m] for m in SUBMITTED_METRICS) for r in rows))}
        for metric in SUBMITTED_METRICS:
            diff = np.array([r[metric] - songs[r["song"]][metric] for r in rows])
            out[key][metric] = {"claimed_mean": claimed["results"][key][metric], "measured_mean": measured[key][metric],
                                "mean_diff": float(measured[key][metric] - claimed["results"][key][metric]),
                                "max_abs_song_diff": float(np.abs(diff).max())}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="committed checkpoints (default: all)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", type=Path, default=REPO / "benchmarks" / "results" / "rescore_spread.json")
    args = parser.parse_args()
    names = args.names or sorted(p.name for p in (REPO / "leaderboard" / "checkpoints").iterdir() if p.is_dir())
    report = {"settings": {"names": names, "workers": args.workers, "eval_seed": EVAL_SEED}, "checkpoints": {}}
    for name in names:
        report["checkpoints"][name] = row = spread(name, args.workers)
        for key, split in row.items():
            worst_mean = max(abs(split[m]["mean_diff"]) for m in split if isinstance(split[m], dict))
            worst_song = max(split[m]["max_abs_song_diff"] for m in split if isinstance(split[m], dict))
            print(f"{name} {key}: {split['identical_songs']}/{split['songs']} songs identical; largest mean "
                  f"difference {worst_mean:.4f}, largest song difference {worst_song:.4f}", flush=True)
    report.update(provenance())
    args.json.write_text(json.dumps(report, indent=1) + "\n")


if __name__ == "__main__":
    main()
