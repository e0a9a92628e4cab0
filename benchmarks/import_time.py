"""Seconds to import each stage of the package in a fresh interpreter: why the CLI imports each
command's library only when that command runs (`rp1m-bench songs` should not load torch and lerobot).

    .venv/bin/python benchmarks/import_time.py [--repeats 5]

Writes benchmarks/results/import_time.json (median and all repeats per module).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import REPO, provenance  # noqa: E402

MODULES = (
    "rp1m_bench.cli", "rp1m_bench.music", "rp1m_bench.env", "rp1m_bench.play", "rp1m_bench.experts",
    "rp1m_bench.actors", "policies", "rp1m_bench.evaluation", "rp1m_bench.dataset", "rp1m_bench.render",
    "rp1m_bench.train", "rp1m_bench.benchmark", "rp1m_bench.leaderboard",
)
CODE = "import time; t = time.perf_counter(); import {m}; print(time.perf_counter() - t)"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--out", type=Path, default=REPO / "benchmarks" / "results" / "import_time.json")
    args = parser.parse_args()
    results = {}
    for module in MODULES:
        times = []
        for _ in range(args.repeats):  # interleaving would mix the OS file cache; each module warms its own
            out = subprocess.run([sys.executable, "-c", CODE.format(m=module)], cwd=REPO, capture_output=True,
                                 text=True, check=True)
            times.append(float(out.stdout.strip().splitlines()[-1]))
        results[module] = {"median_s": round(statistics.median(times), 3), "runs_s": [round(t, 3) for t in times]}
        print(f"{module:28s} {results[module]['median_s']:6.2f} s")
    args.out.write_text(json.dumps({"settings": {"repeats": args.repeats}, "imports": results, **provenance()},
                                   indent=1) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
