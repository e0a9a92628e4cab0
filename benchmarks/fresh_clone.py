"""How long the README's two commands take from a fresh clone: `make setup` (creating `.venv`,
installing everything), then `make test` (or `make demo`), timed apart, on a clone of HEAD.

    .venv/bin/python benchmarks/fresh_clone.py [--target test|demo] [--out benchmarks/results/fresh_clone_test.json]

The clone is of the committed HEAD (uncommitted changes are not in it). The output streams to the
console as it comes; the result records both phases' wall time, pytest's summary (passed, failed,
deselected, its own duration), the exit codes, and the load average sampled every 10 s during the
run (this run alone keeps about as many cores busy as the machine has; more means something else
shared them). `commit` and `dirty` are the clone's (a clone of HEAD is clean); `script_tree_dirty`
says whether the working tree this script ran from had uncommitted changes.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import REPO, provenance  # noqa: E402

from rp1m_bench.atomic import write_json

PYTEST_SUMMARY = re.compile(r"=* ?(?P<counts>\d+ \w+(?:, \d+ \w+)*) in (?P<seconds>[\d.]+)s")


def pytest_summary(output: str) -> dict | None:
    """Returns pytest's last summary line as counts and seconds ("217 passed, 7 deselected in 787.1s")."""
    found = None
    for line in output.splitlines():
        match = PYTEST_SUMMARY.search(line)
        if match:
            found = match
    if found is None:
        return None
    counts = {}
    for part in found["counts"].split(", "):
        n, what = part.split(" ", 1)
        counts[what] = int(n)
    return {"counts": counts, "seconds": float(found["seconds"])}


def timed(command: list[str], cwd: Path, log) -> tuple[int, float, str]:
    """Runs `command`, streaming its output to the console and `log`; returns (rc, wall s, output)."""
    start = time.perf_counter()
    proc = subprocess.Popen(command, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines = []
    for line in proc.stdout:
        sys.stdout.write(line)
        log.write(line)
        lines.append(line)
    rc = proc.wait()
    return rc, time.perf_counter() - start, "".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--target", choices=("test", "demo"), default="test")
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    out = args.out or REPO / f"benchmarks/results/fresh_clone_{args.target}.json"
    info = provenance()
    cache = Path(os.environ.get("PIP_CACHE_DIR") or Path.home() / ".cache/pip")  # a warm one: a faster setup
    pip_cache_mb = round(sum(f.stat().st_size for f in cache.rglob("*") if f.is_file()) / 2**20, 1)
    loads, stop = [], threading.Event()

    def sample() -> None:
        while not stop.wait(10.0):
            loads.append(os.getloadavg()[0])

    with tempfile.TemporaryDirectory(prefix="rp1m-fresh-") as tmp:
        clone = Path(tmp) / "clone"
        subprocess.run(["git", "clone", "-q", str(REPO), str(clone)], check=True)
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=clone, capture_output=True, text=True,
                                check=True).stdout.strip()
        load_before = os.getloadavg()[0]
        sampler = threading.Thread(target=sample, daemon=True)
        sampler.start()
        log_path = out.with_suffix(".log")
        with open(log_path, "w") as log:
            setup_rc, setup_s, _ = timed(["make", "setup"], clone, log)
            rc, target_s, output = timed(["make", args.target], clone, log) if setup_rc == 0 else (None, 0.0, "")
        stop.set()
    result = {
        "settings": {"target": args.target, "clone_of": commit,
                     "pip_cache_mb_before": pip_cache_mb, "pip_find_links": os.environ.get("PIP_FIND_LINKS")},
        "setup": {"rc": setup_rc, "wall_s": round(setup_s, 1)},
        args.target: {"rc": rc, "wall_s": round(target_s, 1),
                      "pytest": pytest_summary(output) if args.target == "test" else None},
        "total_wall_s": round(setup_s + target_s, 1),
        "load_average": {"before": load_before, "during_mean": sum(loads) / len(loads) if loads else None,
                         "during_max": max(loads, default=None)},
        "log": str(log_path.relative_to(REPO)) if log_path.is_relative_to(REPO) else str(log_path),
        **info,
        "commit": commit, "dirty": False, "script_tree_dirty": info["dirty"],
    }
    write_json(out, result)
    print(f"setup {setup_s / 60:.1f} min, make {args.target} {target_s / 60:.1f} min (rc {rc}) -> {out}")
    sys.exit(0 if setup_rc == 0 and rc == 0 else 1)


if __name__ == "__main__":
    main()
