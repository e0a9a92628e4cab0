"""The training-free expert under two MuJoCo releases, side by side: F1 and CPU per song.

Usage: .venv/bin/python benchmarks/mujoco_versions.py [--versions 4.0.1 4.1.0] [--split train]
       [--subset N] [--json benchmarks/results/mujoco_versions.json] [--plot out.png]
       .venv/bin/python benchmarks/mujoco_versions.py --collect K --subset N [--dart-noise 0.05] [--expert SPEC] --json ...

The physics decides the scores (README, the pinned MuJoCo), and MuJoCo 4.1.0's release notes claim
~2.2x faster stepping on the Shadow Hand. This measures what a release does to this benchmark's
expert: one `benchmarks/experts.py` run per release (`cold=expert warm=expert`, one worker each,
every song in the same order), all releases at once, one per core, so that the virtual machine's
drifting speed reaches each about alike (the faster run ends first; the other's last songs then
run alone). A release other than the installed one is installed with pip into
`runs/mujoco/<version>` (mujoco, mujoco-core, mujoco-studio and the dm-control built for it, no
other dependency) and put first on that run's PYTHONPATH. Reported per release: experts.py's summary
(F1, CPU-s per 550-step chunk of a song's first rollout and of its later ones); paired with the
first release, per song: the F1 difference of the later rollout, how many songs scored the same
bits, and the median ratio of CPU-seconds. Each run resumes as experts.py does, so a killed run
loses only the songs in flight. `--collect K` runs `benchmarks/collect_speed.py` instead (the first
N pool songs, K rollouts each, one worker per release, the expert's cache cold) and pairs the
songs' shard CPU-seconds (and the mean episode F1; collect_speed.py writes its file at the end). `--compare-only` writes the result from the runs' files as they
are (an unfinished run: the songs it played; the pairs: the songs both played).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from experts import paired  # noqa: E402
from record import REPO, package_version, provenance  # noqa: E402

from rp1m_bench.atomic import write_json
from rp1m_bench.evaluation.evaluator import SongResult

DM_CONTROL = {"4.0.1": "1.0.52", "4.1.0": "1.0.53", "4.2.0": "1.0.54"}  # the dm-control built for each


def overlay(version: str) -> Path | None:
    """Returns the folder holding `version` (None: the installed release), installing it first."""
    if version == package_version("mujoco"):
        return None
    if version not in DM_CONTROL:
        raise SystemExit(f"no dm-control known for mujoco {version}; known: {', '.join(DM_CONTROL)}")
    target = REPO / "runs" / "mujoco" / version
    if not (target / f"dm_control-{DM_CONTROL[version]}.dist-info").exists():
        subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(target),
                        f"mujoco=={version}", f"mujoco-core=={version}", f"mujoco-studio=={version}",
                        f"dm-control=={DM_CONTROL[version]}"], check=True)
    return target


def run_all(versions: list[str], args, out_dir: Path) -> dict[str, Path]:
    """Runs experts.py (or collect_speed.py) under every release at once; returns each release's result file.
    A run that fails stops the others (each resumes from its file when started again)."""
    procs, files = [], {}
    with contextlib.ExitStack() as logs:
        try:
            for version in versions:
                path = overlay(version)
                env = dict(os.environ, OMP_NUM_THREADS="1")
                if path:
                    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(path), env.get("PYTHONPATH")]))
                files[version] = out_dir / f"{_kind(args)}_{version}.json"
                if args.collect:
                    cmd = [sys.executable, str(REPO / "benchmarks" / "collect_speed.py"), "--songs", str(args.subset),
                           "--rollouts", str(args.collect), "--workers", "1", "--dart-noise", str(args.dart_noise),
                           "--expert", args.expert]
                else:
                    cmd = [sys.executable, str(REPO / "benchmarks" / "experts.py"), "--split", args.split,
                           "--workers", "1", "--actors", "cold=expert", "warm=expert"] + (
                               ["--subset", str(args.subset)] if args.subset else [])
                cmd += ["--json", str(files[version])]
                log = logs.enter_context(open(out_dir / f"{_kind(args)}_{version}.log", "a"))
                procs.append((version, subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT)))
            running = dict(procs)
            while running:  # the first to fail stops the rest, whichever it is
                for version, proc in list(running.items()):
                    if proc.poll() is None:
                        continue
                    del running[version]
                    if proc.returncode != 0:
                        raise SystemExit(f"the run under mujoco {version} failed; see {out_dir}/{_kind(args)}_{version}.log")
                time.sleep(5)
        finally:
            for _, proc in procs:
                if proc.poll() is None:
                    proc.terminate()
                    proc.wait()
    return files


def _kind(args) -> str:
    return "collect" if args.collect else "experts"


def compare_collections(files: dict[str, Path]) -> dict:
    """Pairs each release's collection with the first's: shard CPU-seconds per song, mean episode F1."""
    runs = _read(files)
    first = next(iter(runs))
    keep = ("mujoco", "settings", "wall_minutes", "episodes", "episode_f1_mean", "episode_f1_median",
            "shard_cpu_seconds_median", "commit", "machine", "date")
    summary = {v: {k: run.get(k) for k in keep} for v, run in runs.items()}
    pairs = {}
    ref = runs[first]["shard_cpu_seconds"]
    for version, run in list(runs.items())[1:]:
        ratio = [cpu / ref[song] for song, cpu in run["shard_cpu_seconds"].items() if song in ref]
        pairs[version] = {"songs": len(ratio), "shard_cpu_ratio_median": float(np.median(ratio)),
                           "shard_cpu_ratio_quartiles": [float(q) for q in np.percentile(ratio, [25, 75])],
                           "wall_ratio": run["wall_seconds"] / runs[first]["wall_seconds"],
                           "episode_f1_mean_diff": run["episode_f1_mean"] - runs[first]["episode_f1_mean"]}
    return {"per_version": summary, "paired_with_" + first: pairs}


def _read(files: dict[str, Path]) -> dict[str, dict]:
    missing = [str(p) for p in files.values() if not p.exists()]
    if missing:
        raise SystemExit(f"no result file yet: {', '.join(missing)}")
    return {v: json.loads(p.read_text()) for v, p in files.items()}


def compare(files: dict[str, Path]) -> dict:
    """Each release's experts.py summary, and each paired with the first's, song by song."""
    runs = _read(files)
    first = next(iter(runs))
    summary = {v: {"mujoco": run.get("mujoco"), "complete": run["complete"], "summary": run["summary"],
                   "commit": run["commit"], "machine": run["machine"], "date": run["date"]} for v, run in runs.items()}
    pairs = {version: {label: _paired(run, runs[first], label) for label in ("cold", "warm")}
             for version, run in list(runs.items())[1:]}
    return {"per_version": summary, "paired_with_" + first: pairs}


def _pairs(run, reference, label):
    ref = {r["song"]: r for r in reference["songs"][label] if "error" not in r}
    return [(r, ref[r["song"]]) for r in run["songs"][label] if r["song"] in ref and "error" not in r]


def _paired(run, reference, label) -> dict:
    """Per song against the reference release (experts.py's pairing): F1 difference, identical scores and
    simulations, CPU ratio; over the songs both runs played."""
    rows = _pairs(run, reference, label)
    if not rows:
        return {"songs": 0}
    return paired([SongResult.from_json(a) for a, _ in rows], [SongResult.from_json(b) for _, b in rows])


def plot(files: dict[str, Path], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = _read(files)
    first, *others = runs
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))
    for version in others:
        rows = _pairs(runs[version], runs[first], "warm")
        cpu = lambda r: r["cpu_seconds"] * 550 / r["steps"]  # noqa: E731
        ax.scatter([cpu(b) for _, b in rows], [cpu(a) for a, _ in rows], s=9, label=f"mujoco {version}")
        bx.scatter([b["f1"] for _, b in rows], [a["f1"] for a, _ in rows], s=9, label=f"mujoco {version}")
    top = max(ax.get_xlim()[1], ax.get_ylim()[1])
    ax.plot([0, top], [0, top], "k:", lw=1)
    ax.axhline(5.0, color="k", ls="--", lw=0.8)
    ax.set(xlabel=f"CPU-s per chunk, mujoco {first}", ylabel="CPU-s per chunk", title="later rollouts, per song")
    bx.plot([0.3, 1], [0.3, 1], "k:", lw=1)
    bx.set(xlabel=f"F1, mujoco {first}", ylabel="F1", title="later rollouts, per song")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--versions", nargs="+", default=["4.0.1", "4.1.0"])
    parser.add_argument("--split", default="train")
    parser.add_argument("--subset", type=int, default=None)
    parser.add_argument("--json", type=Path, default=REPO / "benchmarks/results/mujoco_versions.json")
    parser.add_argument("--plot", type=Path)
    parser.add_argument("--compare-only", action="store_true", help="only compare the runs' files as they are")
    parser.add_argument("--collect", type=int, default=0, metavar="K",
                        help="time collect_speed.py with K rollouts per song of the first --subset pool songs instead")
    parser.add_argument("--dart-noise", type=float, default=0.05, help="--collect's DART noise")
    parser.add_argument("--expert", default="expert:noise=0.01",
                        help="--collect's expert (the default: the one mujoco_versions_collect25_r8.json ran)")
    args = parser.parse_args()
    if args.collect and not args.subset:
        parser.error("--collect needs --subset N (the first N pool songs)")
    out_dir = REPO / "runs" / "benchmarks" / args.json.stem
    out_dir.mkdir(parents=True, exist_ok=True)
    if args.compare_only:
        files = {v: out_dir / f"{_kind(args)}_{v}.json" for v in args.versions}
    else:
        files = run_all(args.versions, args, out_dir)
    if args.collect:
        settings = {"versions": args.versions, "songs": args.subset, "rollouts": args.collect,
                    "dart_noise": args.dart_noise, "workers_per_version": 1,
                    "schedule": "one collect_speed.py run per release, all at once"}
        result = {"settings": settings, **compare_collections(files), "provenance": provenance()}
    else:
        settings = {"versions": args.versions, "split": args.split, "subset": args.subset,
                    "actors": {"cold": "expert", "warm": "expert"}, "workers_per_version": 1,
                    "schedule": "one experts.py run per release, all at once"}
        result = {"settings": settings, **compare(files), "provenance": provenance()}
    write_json(args.json, result)
    if args.plot and not args.collect:
        plot(files, args.plot)
    print(json.dumps({k: v for k, v in result.items() if k.startswith("paired")}, indent=1))


if __name__ == "__main__":
    main()
