"""Does a collection reproduce byte for byte on another CPU? A small fixed collection, hashed.

Usage: .venv/bin/python benchmarks/collect_determinism.py [--songs 2] [--rollouts 2]
       [--json benchmarks/results/collect_determinism_<family>_<model>.json]
Collects the first `--songs` songs of the training pool with `--rollouts` DART rollouts each (5%
executed noise, collect's default expert, one worker, an empty expert cache), once with this
machine's own numeric paths and once pinned to AVX2 (`OPENBLAS_CORETYPE=Haswell`, numpy's AVX-512
dispatch off), and records the dataset's data_sha256 and content_sha256, each episode's F1 and a hash of each
50-step block of its recorded actions, with the machine. Run on two CPU kinds, the files say
whether their collections agree and, where they do not, the first block where an episode's
actions part. The none/random floors (physics alone) reproduced to every digit across AMD
family 25 models 1 and 17 where the table's expert collection did not (README).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import REPO, provenance  # noqa: E402

from rp1m_bench.numerics import NUMPY_AVX512, PORTABLE_ENV  # noqa: E402

MODES = {"native": {}, "avx2": PORTABLE_ENV}  # avx2: what `collect --numerics portable` starts its workers with
# Other numeric paths this machine can take, to measure which ones a collection depends on without a
# second CPU kind: OpenBLAS's AVX kernels without FMA, and numpy's dispatch without AVX2/FMA3.
EMULATED = {"blas-sandybridge": {"OPENBLAS_CORETYPE": "Sandybridge"},
            "numpy-no-avx2": {"NPY_DISABLE_CPU_FEATURES": "AVX2 FMA3 " + NUMPY_AVX512}}
BLOCK = 50


def _hash(array) -> str:
    return hashlib.sha256(array.tobytes()).hexdigest()[:16]


def measure(root: str) -> dict:
    """Returns the hashes of the dataset at `root` (run inside the mode's own process)."""
    import numpy as np
    import threadpoolctl
    from numpy._core._multiarray_umath import __cpu_features__

    from rp1m_bench.dataset import content_sha256, data_sha256, episodes_table, open_dataset
    from rp1m_bench.dataset.frames import read_columns

    ds = open_dataset(Path(root))
    cols = read_columns(ds, ["action", "episode_index"])
    table = episodes_table(Path(root))
    episodes = []
    for row in table.itertuples():
        actions = np.ascontiguousarray(cols["action"][cols["episode_index"] == row.episode_index])
        episodes.append({"song": row.song_id, "episode": int(row.episode_index), "f1": float(row.f1),
                         "numerics": getattr(row, "numerics", None),  # what the collecting process computed with
                         "action_blocks": [_hash(actions[i:i + BLOCK]) for i in range(0, len(actions), BLOCK)]})
    return {"content_sha256": content_sha256(Path(root)), "data_sha256": data_sha256(Path(root)), "episodes": episodes,
            "blas": [{k: i.get(k) for k in ("internal_api", "version", "architecture")}
                     for i in threadpoolctl.threadpool_info()],
            "numpy_avx512": sorted(k for k, v in __cpu_features__.items() if v and k.startswith("AVX512"))}


def run_mode(env: dict, songs: list[str], rollouts: int) -> dict:
    with tempfile.TemporaryDirectory(prefix="rp1m-determinism-") as scratch:
        root = Path(scratch) / "rp1m"
        child = {**os.environ, **env, "RP1M_EXPERT_CACHE": str(Path(scratch) / "cache"), "OMP_NUM_THREADS": "1"}
        # --numerics native: the mode's own paths (portable would start a worker with the pin instead)
        cli = [sys.executable, "-m", "rp1m_bench.cli", "collect", "--songs", *songs, "--rollouts", str(rollouts),
               "--dart-noise", "0.05", "--workers", "1", "--root", str(root), "--numerics", "native", "--json"]
        subprocess.run(cli, env=child, cwd=REPO, check=True, capture_output=True)
        out = subprocess.run([sys.executable, __file__, "--measure", str(root)], env=child, cwd=REPO, check=True,
                             capture_output=True, text=True)
        return json.loads(out.stdout)


def compare(ours: dict, theirs: dict, line: str) -> None:
    """Prints whether two runs made the same dataset (by `data_sha256` where both have it: the files' hash
    also covers the parquet writer's version) and, where not, the first block each episode parts in."""
    kind = "data_sha256" if ours.get("data_sha256") and theirs.get("data_sha256") else "content_sha256"
    same = ours[kind] == theirs[kind]
    print(line.format(f"same {kind} as" if same else f"{kind} differs from"))
    for a, b in zip(ours["episodes"], theirs["episodes"]):
        parted = next((i for i, (x, y) in enumerate(zip(a["action_blocks"], b["action_blocks"])) if x != y), None)
        if parted is not None:
            print(f"  episode {a['episode']} ({a['song']}): actions part in steps {parted * BLOCK}-{(parted + 1) * BLOCK - 1}")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--songs", type=int, default=2)
    parser.add_argument("--rollouts", type=int, default=2)
    parser.add_argument("--json", default=None)
    parser.add_argument("--modes", nargs="+", default=list(MODES), choices=[*MODES, *EMULATED],
                        help="numeric paths to collect under (default: native and avx2)")
    parser.add_argument("--measure", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.measure:
        print(json.dumps(measure(args.measure)))
        return
    from rp1m_bench.atomic import write_json
    from rp1m_bench.music.splits import split_songs

    songs = split_songs("train")[: args.songs]
    record = {"settings": {"songs": songs, "rollouts": args.rollouts, "dart_noise": 0.05, "workers": 1,
                           "block_steps": BLOCK, "modes": {m: {**MODES, **EMULATED}[m] for m in args.modes}},
              **provenance()}
    record["modes"] = {m: run_mode(env, songs, args.rollouts) for m, env in record["settings"]["modes"].items()}
    machine = record["machine"]
    path = Path(args.json or REPO / "benchmarks" / "results" /
                f"collect_determinism_{machine.get('cpu_family')}_{machine.get('cpu_model')}.json")
    first = next(iter(record["modes"]))
    for mode, ours in list(record["modes"].items())[1:]:
        compare(ours, record["modes"][first], f"{mode}: {{}} {first} on this machine")
    for other in sorted(path.parent.glob("collect_determinism_*.json")):
        if other.resolve() == path.resolve():
            continue
        theirs = json.loads(other.read_text())
        for mode, ours in record["modes"].items():
            if mode in theirs["modes"]:
                compare(ours, theirs["modes"][mode], f"{mode}: {{}} {other.name}")
    write_json(path, record)
    print(path, {m: (r["data_sha256"] or "")[:12] for m, r in record["modes"].items()})


if __name__ == "__main__":
    main()
