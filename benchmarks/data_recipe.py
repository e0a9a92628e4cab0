"""Which data teaches: a policy (BC-MLP) at 12 songs trained on collections that differ in one thing each —
noisy labels vs DART's clean labels, rollouts per song, transposed rollouts — scored on both splits.

    .venv/bin/python benchmarks/data_recipe.py [--arms dart-k4 noisy-k4 ...] [--steps 10000]
        [--policy dp-t --set lr_warmup_steps=200 inference=ddim inference_steps=10
         --runs runs/dpt_curve --out benchmarks/results/dpt_curve_12.json]   # one policy per --out

Each arm collects its dataset (`collect`, resumable) under `--runs/<arm>/rp1m`, trains the policy
(BC-MLP unless `--policy`; `train`, resumable; in-distribution F1 every `--eval-every` steps for
the learning curve, acting as the config and `--set` say), then
scores the checkpoint on the in-distribution and out-of-distribution splits. Results are written
after every arm to benchmarks/results/data_recipe_12.json (a killed run resumes where it was), and
drawn in data_recipe_12.png (`--songs 150 --out .../data_recipe_150.json` for the whole pool).
`--dataset ROOT` trains on an existing collection instead (the nested subset of its first `--songs`
songs; one arm, which must be the collection's recipe), e.g. a 150-song collection for a 12-song run.
Redraw a report's figure without running anything: `--plot-only`. `--partial` records, for each arm
whose training has not reached `--steps` (a run in flight or stopped), its learning curve so far and
the scores of its last checkpoint (`--curve-only`: not scored, None), marked `"complete": false`; the
same command without it resumes.
Each write re-reads `--out` and replaces only its own arm, so a `--partial` beside a running
command keeps the other's finished arms.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import REPO, expert_cpu_seconds, provenance  # noqa: E402

from rp1m_bench.atomic import write_json

# arm -> (expert spec, rollouts per song, DART noise, transposition limit in semitones)
ARMS = {
    "noisy-k1": ("expert:noise=0.05", 1, 0.0, 0),
    "noisy-k4": ("expert:noise=0.05", 4, 0.0, 0),
    "dart-k1": ("expert", 1, 0.05, 0),
    "dart-k4": ("expert", 4, 0.05, 0),
    "dart-k4-transpose": ("expert", 4, 0.05, 6),
    "dart-k8": ("expert", 8, 0.05, 0),
    "dart-k16": ("expert", 16, 0.05, 0),
}


def arm_record(arm: str, args, checkpoint: Path, history: list, train: dict, collect_s: float | None,
               score: bool = True) -> dict:
    """Returns an arm's record: its dataset, `train`, the learning curve in `history` and the
    checkpoint's scores on both splits (None for each without `score`)."""
    from rp1m_bench.dataset import episodes_table
    from rp1m_bench.evaluation import score_splits
    from rp1m_bench.music.splits import split_songs

    expert, rollouts, dart, transpose = ARMS[arm]
    root = arm_root(arm, args)
    table = episodes_table(root)
    songs = split_songs("train", args.songs)
    table = table[table["song_id"].isin(songs)]
    nothing = {"f1": None, "onset_f1": None}
    scores = (score_splits(checkpoint, None, 0, args.workers) if score
              else {"in_distribution": nothing, "out_of_distribution": nothing})
    evals = [h for h in history if "eval_f1" in h]
    eval_steps = {h["step"] for h in evals}
    return {
        "arm": arm, "expert": expert, "rollouts_per_song": rollouts, "dart_noise": dart, "transpose": transpose,
        "dataset": {"episodes": len(table), "frames": int(table["length"].sum()),
                    "episode_f1_mean": float(table["f1"].mean()),
                    "collect_wall_s": None if collect_s is None else round(collect_s, 1),
                    "expert_cpu_s": round(expert_cpu_seconds(root, songs), 1),  # the subset's songs' shards
                    **({"root": str(args.dataset), "collection_songs": collection_songs(root)} if args.dataset else {})},
        "train": {"batch_size": args.batch_size, **train},
        "id_f1_by_step": [{"step": h["step"], "f1": h["eval_f1"]} for h in evals],
        # the training loss as logged (mean over the log interval) at each evaluation's step: how well the labels fit
        "loss_by_step": [{"step": h["step"], "loss": h["loss"]} for h in history
                         if "loss" in h and h["step"] in eval_steps],
        "id_f1": scores["in_distribution"]["f1"], "ood_f1": scores["out_of_distribution"]["f1"],
        "id_onset_f1": scores["in_distribution"]["onset_f1"], "ood_onset_f1": scores["out_of_distribution"]["onset_f1"],
    }


def arm_root(arm: str, args) -> Path:
    """Returns the dataset an arm trains on: `--dataset`, or its own collection under `--runs`."""
    return args.dataset if args.dataset else args.runs / arm / "rp1m"


def collection_songs(root: Path) -> int:
    from rp1m_bench.dataset.load import collection_info

    return len(collection_info(root)["request"]["songs"])


def check_dataset(arm: str, args) -> None:
    """Exits unless `--dataset` is a finished collection of `arm`'s recipe (the expert, rollouts, DART
    noise and transposition, the seed `collect` defaults to, no DAgger round) that holds episodes of
    each of the first `--songs` training songs."""
    from dataclasses import asdict

    from rp1m_bench.dataset import episodes_table
    from rp1m_bench.dataset.collect import Request
    from rp1m_bench.dataset.load import collection_info
    from rp1m_bench.music.splits import split_songs

    info = collection_info(args.dataset)
    if "request" not in info:
        sys.exit(f"--dataset {args.dataset}: no finished collection there")
    if info.get("errors"):
        sys.exit(f"--dataset {args.dataset}: its collection failed on {len(info['errors'])} songs")
    expert, rollouts, dart, transpose = ARMS[arm]
    asked = asdict(Request([], rollouts, expert, 0, dart, transpose))
    found = {k: v for k, v in asdict(Request.from_json(info["request"])).items() if k not in ("songs", "numerics")}
    if found != {k: v for k, v in asked.items() if k not in ("songs", "numerics")}:  # the recipe, not the CPU paths
        sys.exit(f"--dataset {args.dataset} was collected with {found}, not arm {arm}'s recipe {asked}")
    missing = set(split_songs("train", args.songs)) - set(episodes_table(args.dataset)["song_id"])
    if missing:
        sys.exit(f"--dataset {args.dataset} lacks {len(missing)} of the first {args.songs} training songs")


def run_arm(arm: str, args) -> dict:
    from rp1m_bench.dataset import collect
    from rp1m_bench.music.splits import split_songs
    from rp1m_bench.train import TrainSettings, train

    expert, rollouts, dart, transpose = ARMS[arm]
    root = arm_root(arm, args)
    started = time.perf_counter()
    if args.dataset:
        collect_s = None
    else:
        collected = collect(split_songs("train", args.songs), rollouts, expert, root=root, workers=args.workers,
                            dart_noise=dart, transpose=transpose, progress=False)
        if collected.errors:
            raise RuntimeError(f"{arm}: collection failed: {collected.errors}")
        collect_s = time.perf_counter() - started
    started = time.perf_counter()
    run = train(TrainSettings(policy=args.policy, songs=args.songs, steps=args.steps, seed=args.seed, root=root,
                              out=args.runs / arm / f"{args.policy}-s{args.seed}", eval_every=args.eval_every,
                              eval_songs=12, eval_workers=args.workers, wandb_mode="disabled", progress=False,
                              overrides=args.overrides))
    train_s = time.perf_counter() - started
    return arm_record(arm, args, run.out / "checkpoint", run.history,
                      {"steps": run.step, "samples_per_second": round(run.samples_per_second, 1),
                       "wall_s": round(train_s, 1)}, collect_s)


def partial_arm(arm: str, args) -> dict | None:
    """Returns an arm's record from its run folder as it stands: the learning curve up to the last
    checkpoint (its training state's history, written with it) and that checkpoint's scores; None
    when no checkpoint exists yet or training has reached `--steps` (then the full command finishes
    the arm)."""
    from rp1m_bench.train.loop import TRAINING_STATE_JSON

    checkpoint = args.runs / arm / f"{args.policy}-s{args.seed}" / "checkpoint"
    if not (checkpoint / TRAINING_STATE_JSON).exists():
        return None
    state = json.loads((checkpoint / TRAINING_STATE_JSON).read_text())
    if state["step"] >= args.steps:
        return None
    train = {"steps": state["step"], "samples_per_second": None, "wall_s": None}
    return {**arm_record(arm, args, checkpoint, state["history"], train, None, score=not args.curve_only),
            "complete": False}


def _f1(value: float | None) -> float:
    """A recorded score, NaN for one not scored (a `--curve-only` record)."""
    return float("nan") if value is None else value


def plot(report: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (curve, bars) = plt.subplots(1, 2, figsize=(10, 3.6))
    for row in report["arms"].values():
        pts = row["id_f1_by_step"]
        curve.plot([p["step"] for p in pts], [p["f1"] for p in pts], marker="o", label=row["arm"])
    policy = report["settings"].get("policy", "bc-mlp").upper()
    batches = sorted({row["train"]["batch_size"] for row in report["arms"].values()})
    curve.set(xlabel=f"training steps (batch {', '.join(map(str, batches))})", ylabel="in-distribution F1",
              title=f"{policy}, {report['settings']['songs']} songs")
    curve.grid(alpha=0.3)
    curve.legend(frameon=False, fontsize=8)
    names = list(report["arms"])
    x = range(len(names))
    bars.bar([i - 0.2 for i in x], [_f1(report["arms"][n]["id_f1"]) for n in names], 0.4, label="in-distribution")
    bars.bar([i + 0.2 for i in x], [_f1(report["arms"][n]["ood_f1"]) for n in names], 0.4,
             label="out-of-distribution")
    bars.set_xticks(list(x), [f"{n}\n{report['arms'][n]['train']['steps']} steps" for n in names], fontsize=8)
    bars.set(ylabel="key-press F1", title="at the last checkpoint")
    bars.legend(frameon=False, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arms", nargs="+", default=["dart-k4", "noisy-k4", "dart-k4-transpose", "dart-k16"],
                        choices=list(ARMS))
    parser.add_argument("--songs", type=int, default=12)
    parser.add_argument("--steps", type=int, default=10_000)
    parser.add_argument("--eval-every", type=int, default=2500)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--policy", default="bc-mlp", help="bc-mlp, bet, dp-u or dp-t")
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="override the policy's config")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--runs", type=Path, default=REPO / "runs" / "data_recipe")
    parser.add_argument("--out", type=Path, default=REPO / "benchmarks" / "results" / "data_recipe_12.json")
    parser.add_argument("--dataset", type=Path, default=None,
                        help="train on this collection (its first --songs songs) instead of collecting")
    parser.add_argument("--plot-only", action="store_true", help="redraw --out's figure from its JSON")
    parser.add_argument("--partial", action="store_true",
                        help="record unfinished arms as they stand (curve so far, last checkpoint's scores)")
    parser.add_argument("--curve-only", action="store_true",
                        help="with --partial: the curve only, the checkpoint not scored (its scores None)")
    args = parser.parse_args()
    if args.curve_only and not args.partial:
        parser.error("--curve-only needs --partial (without it the arms train to --steps and are scored)")
    report = json.loads(args.out.read_text()) if args.out.exists() else {"arms": {}}
    if args.plot_only:
        plot(report, args.out.with_suffix(".png"))
        return
    from policies import make_config
    from rp1m_bench.config import parse_overrides  # the CLI's --set: yaml values

    args.overrides = parse_overrides(args.set)
    # the policy's config: a bad policy or --set key fails here, before any collection
    args.batch_size = make_config(args.policy, args.overrides).batch_size
    before = report.get("settings", {})
    dataset = str(args.dataset) if args.dataset else None
    trained = (before.get("policy", "bc-mlp"), before.get("overrides", {}), before.get("dataset"))
    if report["arms"] and trained != (args.policy, args.overrides, dataset):
        sys.exit(f"{args.out} holds {trained[0]} arms trained with overrides {trained[1]} on dataset "
                 f"{trained[2] or 'of their own collections'}; for {args.policy} with {args.overrides} on "
                 f"{dataset or 'their own'} use another --out and --runs")
    if args.dataset:
        if len(args.arms) != 1:
            sys.exit("--dataset trains one arm: name the collection's recipe with --arms")
        check_dataset(args.arms[0], args)
    report["settings"] = {"policy": args.policy, "overrides": args.overrides, "songs": args.songs,
                          "steps": args.steps, "seed": args.seed,
                          "eval_every": args.eval_every, "eval_seed": 0,
                          **({"dataset": str(args.dataset)} if args.dataset else {}), "arms": {a: ARMS[a] for a in args.arms}}
    for arm in args.arms:
        done = report["arms"].get(arm)
        if done and done["train"]["steps"] == args.steps and done.get("complete", True):
            continue
        if args.partial:
            row = partial_arm(arm, args)
            if row is None:
                continue
            report["arms"][arm] = row
        else:
            print(f"{arm}: collecting, training, scoring", flush=True)
            report["arms"][arm] = run_arm(arm, args)
        if args.out.exists():  # another command may have finished an arm meanwhile: keep it
            on_disk = json.loads(args.out.read_text())["arms"]
            report["arms"] = {**on_disk, arm: report["arms"][arm]}
        report.update(provenance())
        write_json(args.out, report)
        plot(report, args.out.with_suffix(".png"))
        row = report["arms"][arm]
        print(f"{arm}: ID {_f1(row['id_f1']):.3f}  OOD {_f1(row['ood_f1']):.3f}  "
              f"(expert episodes F1 {row['dataset']['episode_f1_mean']:.3f})"
              + (f", partial: {row['train']['steps']} of {args.steps} steps" if args.partial else ""), flush=True)


if __name__ == "__main__":
    main()
