"""DAgger with the training-free expert against the same expert time spent on offline rollouts,
BC-MLP at 12 songs.

    .venv/bin/python benchmarks/dagger_vs_offline.py --recipe-runs runs/data_recipe

Both start from the data recipe's `dart-k4` arm (48 DART episodes, BC-MLP trained 10k steps;
benchmarks/data_recipe.py). DAgger: rounds 1-4, one labelled episode per song per round (48 more
expert episodes), β = 0.5 halving per round, 2,500 training steps per round (20k in all). Offline:
`dart-k8` (96 DART episodes: the same 48 + 48 more expert episodes), 20k steps. Writes
benchmarks/results/dagger_vs_offline_12.json and .png (per-round DAgger F1 beside the offline
arm's). The expert's CPU time per arm is measured from the collections' shard marks.

At 150 songs the two runs are too long for one session, so they are run apart and compared from
their records (nothing is run):

    .venv/bin/python benchmarks/dagger_vs_offline.py --from-records benchmarks/results/dagger_150_rounds.json \
        benchmarks/results/data_recipe_150_k8.json --round0 benchmarks/results/data_recipe_150.json \
        --result benchmarks/results/dagger_vs_offline_150.json

The offline arm's in-distribution curve (every `--eval-every` steps) is set beside each DAgger
round at the same training step.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import REPO, expert_cpu_seconds, provenance  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--recipe-runs", type=Path, default=REPO / "runs" / "data_recipe")
    parser.add_argument("--out", type=Path, default=REPO / "runs" / "dagger12")
    parser.add_argument("--result", type=Path, default=REPO / "benchmarks" / "results" / "dagger_vs_offline_12.json")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--from-records", nargs=2, type=Path, metavar=("DAGGER_JSON", "RECIPE_JSON"),
                        help="compare a `dagger_record.py` record with a `data_recipe.py` one; run nothing")
    parser.add_argument("--round0", type=Path, default=None,
                        help="with --from-records: the data_recipe record of the DAgger run's round-0 collection")
    parser.add_argument("--arm", default="dart-k8", help="with --from-records: the offline arm in RECIPE_JSON")
    args = parser.parse_args()
    if args.from_records:
        compare_records(*args.from_records, args.round0, args.arm, args.result)
    else:
        run_at_12(args)


def run_at_12(args) -> None:
    from rp1m_bench.train import DaggerSettings, run_dagger

    base = args.recipe_runs / "dart-k4"
    if not (args.out / "policy").exists():  # round 0 is the recipe's dart-k4 run: same data, config, seed, steps
        shutil.copytree(base / "bc-mlp-s0", args.out / "policy")
    settings = DaggerSettings(policy="bc-mlp", songs=12, rounds=4, root=base / "rp1m", out=args.out, beta=0.5,
                              beta_decay=0.5, rollouts=1, expert="expert", steps=10_000, steps_per_round=2500,
                              workers=args.workers, progress=False)
    report = run_dagger(settings)
    subprocess.run([sys.executable, str(REPO / "benchmarks" / "data_recipe.py"), "--arms", "dart-k8", "--steps",
                    "20000", "--runs", str(args.recipe_runs), "--out", str(args.result.with_name("data_recipe_k8_20k.json")),
                    "--workers", str(args.workers)], check=True)
    offline = json.loads(args.result.with_name("data_recipe_k8_20k.json").read_text())["arms"]["dart-k8"]
    dagger_cpu = expert_cpu_seconds(base / "rp1m") + sum(
        expert_cpu_seconds(args.out / f"round-{r}" / "rp1m") for r in range(1, settings.rounds + 1))
    out = {"dagger": {"rounds": report["rounds"], "expert_episodes": 48 + 12 * settings.rounds,
                      "expert_cpu_s": round(dagger_cpu, 1)},
           "offline": {"arm": "dart-k8", "expert_episodes": 96, "steps": offline["train"]["steps"],
                       "id_f1": offline["id_f1"], "ood_f1": offline["ood_f1"],
                       "expert_cpu_s": round(expert_cpu_seconds(args.recipe_runs / "dart-k8" / "rp1m"), 1)},
           "settings": {k: str(v) if isinstance(v, Path) else v for k, v in settings.__dict__.items()},
           **provenance()}
    args.result.write_text(json.dumps(out, indent=1) + "\n")
    plot(out, args.result.with_suffix(".png"), f"BC-MLP, 12 songs (DAgger round every {settings.steps_per_round:,} steps)")
    print(json.dumps({"dagger": [(r["round"], r["id_f1"], r["ood_f1"]) for r in report["rounds"]],
                      "offline": (offline["id_f1"], offline["ood_f1"])}))


def compare_records(dagger_path: Path, recipe_path: Path, round0_path: Path | None, arm: str, result: Path) -> None:
    """Writes the comparison of a recorded DAgger run with a recorded offline arm (and its plot)."""
    dagger = json.loads(dagger_path.read_text())
    recipe = json.loads(recipe_path.read_text())
    offline = recipe["arms"][arm]
    rounds = dagger["rounds"]
    labelled_cpu = sum(r.get("expert_cpu_s", 0.0) for r in rounds)
    round0 = json.loads(round0_path.read_text())["arms"]["dart-k4"]["dataset"] if round0_path else {}
    # the round-0 collection's expert time, when its record has it; else at most its wall time on
    # both cores (an upper bound: the merge and idle tail are in it)
    round0_cpu = round0.get("expert_cpu_s")
    round0_bound = round(2 * round0["collect_wall_s"], 1) if round0_cpu is None and "collect_wall_s" in round0 else None
    curve = {p["step"]: p["f1"] for p in offline["id_f1_by_step"]}
    out = {
        "dagger": {"record": dagger_path.name, "rounds": rounds, "expert_episodes": rounds[-1]["episodes"],
                   "labelled_expert_cpu_s": round(labelled_cpu, 1), "round0_expert_cpu_s": round0_cpu,
                   "round0_expert_cpu_s_upper_bound": round0_bound, "run_commit": dagger.get("run_commit", dagger.get("commit"))},
        "offline": {"record": recipe_path.name, "arm": arm, "expert_episodes": offline["dataset"]["episodes"],
                    "steps": offline["train"]["steps"], "id_f1": offline["id_f1"], "ood_f1": offline["ood_f1"],
                    "id_f1_by_step": offline["id_f1_by_step"], "expert_cpu_s": offline["dataset"].get("expert_cpu_s"),
                    "collect_wall_s": offline["dataset"]["collect_wall_s"], "commit": recipe.get("commit")},
        # in-distribution F1 of each DAgger round beside the offline arm's at the same training step
        "same_step_id": [{"round": r["round"], "step": r["step"], "dagger_id_f1": r["id_f1"],
                          "offline_id_f1": curve.get(r["step"])} for r in rounds],
        **provenance(),
    }
    result.write_text(json.dumps(out, indent=1) + "\n")
    songs = dagger["settings"]["songs"]
    plot(out, result.with_suffix(".png"), f"BC-MLP, {songs} songs (DAgger round every "
         f"{dagger['settings']['steps_per_round']:,} steps)", curve=offline["id_f1_by_step"])
    print(json.dumps(out["same_step_id"]))


def plot(out: dict, path: Path, title: str, curve: list[dict] | None = None) -> None:
    """DAgger's F1 per round against training steps, the offline arm's final F1 dashed (and its
    in-distribution curve, when recorded)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.4))
    rounds, offline = out["dagger"]["rounds"], out["offline"]
    for key, label, colour in (("id_f1", "in-distribution", "C0"), ("ood_f1", "out-of-distribution", "C1")):
        ax.plot([r["step"] for r in rounds], [r[key] for r in rounds], marker="o", color=colour, label=f"DAgger {label}")
        ax.axhline(offline[key], color=colour, linestyle="--", linewidth=1, label=f"offline {offline['arm']} {label}")
    if curve:
        ax.plot([p["step"] for p in curve], [p["f1"] for p in curve], color="C0", linestyle=":", marker=".",
                linewidth=1, label=f"offline {offline['arm']} in-distribution, during training")
    ax.set(xlabel="training steps", ylabel="key-press F1", title=title)
    ax.grid(alpha=0.3)
    ax.legend(frameon=False, fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
